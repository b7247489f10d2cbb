//! Another back end for an [`Evaluator`]'s blocks: a run-time compiler turns a whole block — its
//! tapes, factorisations, solves, matrix products and the blocks it calls — into one native
//! function that computes exactly what the interpreter does ([`BlockView`] is what it reads).
//!
//! Compilation is per block and lazy: a block is compiled the first time it is evaluated after
//! it has run `hot_after` times interpreted ([`Evaluator::set_compiler`]), so a command pays only
//! for the blocks it calls often enough to repay the compile. Native code and interpreter give
//! the same bits, so where the switch happens does not show in any result.

use super::{BlockInputs, Compiled, EvalError, Evaluator, Op, PIVOT_TOLERANCE, Source};
use crate::plan::{BlockKind, InputGroup};
use nhpid_sym::Tape;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, OnceLock};

/// One compiled block: reads the block's input groups, writes its outputs; the same values and
/// the same errors (a group of the wrong length, a singular factorisation) as
/// [`Evaluator::eval`]'s interpreter. The groups are passed as they are, so nothing is copied on
/// the way in. (`Any`: a caller that knows the back end may take its concrete type, to call it
/// without this trait.)
pub trait BlockKernel: std::any::Any + Send + Sync {
    /// Evaluates into `outputs` (the block's output length).
    fn eval(&self, inputs: &BlockInputs, outputs: &mut [f64]) -> Result<(), EvalError>;
}

/// Compiles one block ([`Evaluator::block_view`]); `None` when it cannot (the block then stays
/// interpreted).
pub trait KernelCompiler: Send + Sync {
    /// The native code of `block`.
    fn compile(&self, block: &BlockView) -> Option<Arc<dyn BlockKernel>>;

    /// How many times `block` is interpreted before it is compiled (`0`: on first use): the
    /// compiler knows what its compile costs against what a native call saves.
    fn hot_after(&self, block: &BlockView) -> u32;
}

/// A block as the interpreter runs it. Its register file holds the inputs in `inputs`' order
/// (slots `0..`), then each step's results in step order; every step reads slots written
/// before it.
pub struct BlockView<'a> {
    /// The block.
    pub kind: BlockKind,
    /// The input groups read, in slot order, with their lengths.
    pub inputs: &'a [(InputGroup, usize)],
    /// Size of the register file.
    pub slots: usize,
    /// The steps, in evaluation order.
    pub steps: Vec<StepView<'a>>,
    /// The outputs: reads `slots[..outputs.input_len()]`.
    pub outputs: &'a Tape,
    /// How many of the outputs make up the block's first output (`v_dot` of the rhs, whose
    /// second is `z_dot`): a caller may want the two parts in buffers of their own.
    pub first_output_len: usize,
    /// A pivot is singular when `!(|pivot| > pivot_tolerance · max |entry|)`.
    pub pivot_tolerance: f64,
}

/// One step of a [`BlockView`].
pub enum StepView<'a> {
    /// `slots[first..first + tape.output_len()] = tape(slots[reads[0]], slots[reads[1]], …)`.
    Tape {
        /// The straight-line code.
        tape: &'a Tape,
        /// The slots its inputs are read from: the tape's input `i` is slot `reads[i]`.
        reads: &'a [usize],
        /// Its first result slot.
        first: usize,
    },
    /// LU with partial pivoting (in the interpreter's order: the first row of largest
    /// magnitude pivots, rows swap whole, a zero multiplier skips its row update) of the
    /// `dim × dim` row-major `entries`, kept as factorisation `id`; singular: `Err(what)`.
    Factor {
        /// The factorisation's number within the block.
        id: usize,
        /// The matrix dimension.
        dim: usize,
        /// The entries, row-major.
        entries: &'a [Source],
        /// The matrix named in the error.
        what: &'static str,
    },
    /// `slots[first..first + dim] = M⁻¹ rhs` with factorisation `id`: permute, forward and
    /// back substitution.
    Solve {
        /// The factorisation.
        id: usize,
        /// The right-hand side.
        rhs: &'a [Source],
        /// Its first result slot.
        first: usize,
    },
    /// Binds the `rows × cols` row-major `entries` as matrix `id`.
    Matrix {
        /// The matrix's number within the block.
        id: usize,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// The entries, row-major.
        entries: &'a [Source],
    },
    /// `slots[first..] = M vector` (or `Mᵀ vector`), each entry a sum from `0.0` in column
    /// order.
    Apply {
        /// The matrix.
        id: usize,
        /// Multiply by the transpose.
        transpose: bool,
        /// The vector.
        vector: &'a [Source],
        /// Its first result slot.
        first: usize,
    },
    /// `slots[first..first + callee's output length] = callee(the same inputs)`.
    Call {
        /// The block called (it reads a subset of this block's input groups).
        callee: Box<BlockView<'a>>,
        /// Its first result slot.
        first: usize,
    },
}

/// The installed compiler.
pub(super) struct Hook {
    compiler: Arc<dyn KernelCompiler>,
}

/// One block's native code: compiled at most once, shared by every thread evaluating it.
#[derive(Default)]
pub(super) struct Native {
    /// `Some(None)`: the compiler refused the block.
    kernel: OnceLock<Option<Arc<dyn BlockKernel>>>,
    /// Interpreted evaluations so far (counted only until the block is compiled).
    calls: AtomicU32,
    /// Interpreted evaluations before the block is compiled ([`KernelCompiler::hot_after`]).
    hot_after: u32,
}

impl Evaluator {
    /// Every tape of every block, in a fixed order (block by block, its compute steps then its
    /// outputs): what the interpreter evaluates, for measuring it.
    pub fn tapes(&self) -> Vec<&Tape> {
        let mut all = Vec::new();
        for b in &self.blocks {
            for op in &b.ops {
                if let Op::Tape { tape, .. } = op {
                    all.push(tape);
                }
            }
            all.push(&b.outputs);
        }
        all
    }

    /// The block of `kind` as a compiler reads it; `None` when the model has no such block.
    pub fn block_view(&self, kind: BlockKind) -> Option<BlockView<'_>> {
        self.block(kind).map(|b| self.view(b))
    }

    fn view<'a>(&'a self, b: &'a Compiled) -> BlockView<'a> {
        let steps = b
            .ops
            .iter()
            .filter_map(|op| {
                Some(match op {
                    Op::Tape { tape, reads, first } => StepView::Tape {
                        tape,
                        reads,
                        first: *first,
                    },
                    Op::Factor {
                        id,
                        dim,
                        entries,
                        what,
                    } => StepView::Factor {
                        id: *id,
                        dim: *dim,
                        entries,
                        what,
                    },
                    Op::Solve { id, rhs, first } => StepView::Solve {
                        id: *id,
                        rhs,
                        first: *first,
                    },
                    Op::Matrix { id, entries } => {
                        let (rows, cols) = b.matrix_shapes[*id];
                        StepView::Matrix {
                            id: *id,
                            rows,
                            cols,
                            entries,
                        }
                    }
                    Op::Apply {
                        id,
                        transpose,
                        vector,
                        first,
                    } => StepView::Apply {
                        id: *id,
                        transpose: *transpose,
                        vector,
                        first: *first,
                    },
                    Op::Call { callee, first, .. } => StepView::Call {
                        callee: Box::new(self.view(self.block(*callee)?)),
                        first: *first,
                    },
                })
            })
            .collect();
        BlockView {
            kind: b.kind,
            inputs: &b.inputs,
            slots: b.slots,
            steps,
            outputs: &b.outputs,
            first_output_len: b.first_output_len,
            pivot_tolerance: PIVOT_TOLERANCE,
        }
    }

    /// Evaluate each block through `compiler`'s native code once the interpreter has evaluated
    /// it as many times as [`KernelCompiler::hot_after`] says for it. Blocks already compiled by
    /// an earlier compiler keep their code.
    pub fn set_compiler(&mut self, compiler: Arc<dyn KernelCompiler>) {
        let thresholds: Vec<u32> = self
            .blocks
            .iter()
            .map(|b| compiler.hot_after(&self.view(b)))
            .collect();
        for (b, t) in self.blocks.iter_mut().zip(thresholds) {
            b.native.hot_after = t;
        }
        self.compiler = Some(Hook { compiler });
    }

    /// After how many interpreted evaluations block `kind` is compiled (`None`: no compiler, or
    /// no such block).
    pub fn hot_after(&self, kind: BlockKind) -> Option<u32> {
        self.compiler.as_ref()?;
        Some(self.block(kind)?.native.hot_after)
    }

    /// Whether a compiler is installed ([`Evaluator::set_compiler`]).
    pub fn has_compiler(&self) -> bool {
        self.compiler.is_some()
    }

    /// The blocks that run as native code so far, in the model's block order.
    pub fn compiled_blocks(&self) -> Vec<BlockKind> {
        self.blocks
            .iter()
            .filter(|b| matches!(b.native.kernel.get(), Some(Some(_))))
            .map(|b| b.kind)
            .collect()
    }

    /// The native code block `kind` runs with, once compiled (neither counts an evaluation nor
    /// compiles): a caller that evaluates the block often can keep it and call it directly.
    pub fn compiled_kernel(&self, kind: BlockKind) -> Option<Arc<dyn BlockKernel>> {
        self.block(kind)?.native.kernel.get()?.clone()
    }

    /// The native code `b` runs with now, compiling it if this evaluation makes the block hot.
    pub(super) fn kernel<'a>(&self, b: &'a Compiled) -> Option<&'a dyn BlockKernel> {
        if let Some(k) = b.native.kernel.get() {
            return k.as_deref();
        }
        let hook = self.compiler.as_ref()?;
        let before = b.native.calls.fetch_add(1, Ordering::Relaxed);
        if before < b.native.hot_after {
            return None;
        }
        b.native
            .kernel
            .get_or_init(|| hook.compiler.compile(&self.view(b)))
            .as_deref()
    }
}
