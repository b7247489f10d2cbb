//! Numeric evaluation of a model's blocks through tapes: the interpreter behind `nhpid simulate`
//! and the reference the generated code is tested against.
//!
//! Each block is compiled once: a register file holds its inputs followed by its auxiliary
//! symbols in creation order, so every compute step reads a prefix of the file and writes the next
//! slots. Factorisations are an in-place LU with partial pivoting, bound matrices are row-major
//! buffers; evaluation does not allocate.

use crate::model::{Model, block_symbols};
use crate::plan::{Block, BlockKind, FactorId, InputGroup, MatrixId, Step};
use nhpid_sym::HashMap;
use nhpid_sym::{Ctx, Id, Program, SymError, Tape};

mod kernel;
use kernel::Native;
pub use kernel::{BlockKernel, BlockView, KernelCompiler, StepView};

/// Numeric inputs of a block; groups a block does not read may be empty.
#[derive(Clone, Copy, Debug, Default)]
pub struct BlockInputs<'a> {
    /// The configuration, in the runtime's layout.
    pub config: &'a [f64],
    /// Frame velocities `v`.
    pub velocity: &'a [f64],
    /// The integral error `z`.
    pub integral: &'a [f64],
    /// The spec's parameters, in declaration order.
    pub params: &'a [f64],
    /// `[kp, kd, ki]`.
    pub gains: &'a [f64],
    /// The constant disturbance covector.
    pub disturbance: &'a [f64],
    /// An applied covector `γ` (constraint force, plant, actuation).
    pub covector: &'a [f64],
    /// `[α, β, γ, σ]` of the Lyapunov function.
    pub lyapunov: &'a [f64],
    /// `[h]`, the sample period.
    pub sample_period: &'a [f64],
    /// Actuator commands `u`, one per `input` item.
    pub actuators: &'a [f64],
    /// `[t]`, the time of a tracking system's reference.
    pub time: &'a [f64],
}

impl<'a> BlockInputs<'a> {
    /// Group `g`, which the block reads as `len` values.
    fn group_of_len(&self, g: InputGroup, len: usize) -> Result<&'a [f64], EvalError> {
        let src = self.group(g);
        if src.len() != len {
            return Err(EvalError::InputLength {
                group: g,
                got: src.len(),
                expected: len,
            });
        }
        Ok(src)
    }

    /// Group `g`.
    pub fn group(&self, g: InputGroup) -> &'a [f64] {
        match g {
            InputGroup::Config => self.config,
            InputGroup::Velocity => self.velocity,
            InputGroup::Integral => self.integral,
            InputGroup::Params => self.params,
            InputGroup::Gains => self.gains,
            InputGroup::Disturbance => self.disturbance,
            InputGroup::Covector => self.covector,
            InputGroup::Lyapunov => self.lyapunov,
            InputGroup::SamplePeriod => self.sample_period,
            InputGroup::Actuators => self.actuators,
            InputGroup::Time => self.time,
        }
    }

    /// Every group, indexed by `InputGroup as usize` (the layout compiled blocks read).
    pub fn by_group(&self) -> [&'a [f64]; INPUT_GROUPS] {
        [
            self.config,
            self.velocity,
            self.integral,
            self.params,
            self.gains,
            self.disturbance,
            self.covector,
            self.lyapunov,
            self.sample_period,
            self.actuators,
            self.time,
        ]
    }
}

/// A numeric failure while evaluating a block.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// A factorised matrix is singular (pivot below the tolerance).
    #[error("singular {what} matrix")]
    Singular {
        /// The matrix (`KKT`, …).
        what: &'static str,
    },
    /// The model has no block of this kind.
    #[error("block `{0}` is not part of this model")]
    MissingBlock(
        /// The block's name.
        &'static str,
    ),
    /// An input slice of the wrong length.
    #[error("input group {group:?} has length {got}, expected {expected}")]
    InputLength {
        /// The group.
        group: InputGroup,
        /// Its length.
        got: usize,
        /// The length the block reads.
        expected: usize,
    },
}

enum Op {
    Tape {
        tape: Tape,
        /// The slots the tape reads, in the order of its inputs: only those (a step on the
        /// recursive route reads a few of the thousands of slots before it, and copying them all
        /// into each tape made an evaluation quadratic in the plan's length).
        reads: Vec<usize>,
        first: usize,
    },
    Factor {
        id: usize,
        dim: usize,
        entries: Vec<Source>,
        what: &'static str,
    },
    Solve {
        id: usize,
        rhs: Vec<Source>,
        first: usize,
    },
    Matrix {
        id: usize,
        entries: Vec<Source>,
    },
    Apply {
        id: usize,
        transpose: bool,
        vector: Vec<Source>,
        first: usize,
    },
    /// Evaluate the compiled block `callee` into `slots[first..first + len]`.
    Call {
        callee: BlockKind,
        first: usize,
        len: usize,
    },
}

/// How many input groups there are (`Time` is [`InputGroup`]'s last variant): a block reads each
/// at most once.
pub const INPUT_GROUPS: usize = InputGroup::Time as usize + 1;

/// Where a plan step reads a value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// A slot of the block's register file (its inputs, then its auxiliary symbols).
    Slot(usize),
    /// A constant.
    Const(f64),
}

/// A factorisation's pivot is singular when its magnitude is not above this multiple of the
/// matrix's largest entry.
pub const PIVOT_TOLERANCE: f64 = 1e-13;

struct Compiled {
    kind: BlockKind,
    inputs: Vec<(InputGroup, usize)>,
    slots: usize,
    ops: Vec<Op>,
    factor_dims: Vec<usize>,
    /// `(rows, cols)` of each bound matrix.
    matrix_shapes: Vec<(usize, usize)>,
    outputs: Tape,
    output_len: usize,
    /// The length of the block's first output (`v_dot` of the rhs).
    first_output_len: usize,
    /// The block's native code, once a [`KernelCompiler`] has compiled it.
    native: Native,
}

/// Per-thread scratch space for an [`Evaluator`].
pub struct Workspace {
    slots: Vec<f64>,
    /// A compute step's inputs, gathered from `slots`.
    args: Vec<f64>,
    scratch: Vec<f64>,
    tmp: Vec<f64>,
    lu: Vec<(Vec<f64>, Vec<usize>)>,
    matrices: Vec<Vec<f64>>,
    /// The workspace of called blocks (one level per nesting depth).
    nested: Option<Box<Workspace>>,
}

/// Compiled tapes of every block of a model.
pub struct Evaluator {
    blocks: Vec<Compiled>,
    /// Index into `blocks` by `BlockKind as usize` (looked up on every evaluation).
    by_kind: [Option<usize>; BlockKind::ALL.len()],
    /// The back end that compiles a block's tapes once it is hot ([`Evaluator::set_compiler`]).
    compiler: Option<kernel::Hook>,
    max_slots: usize,
    max_scratch: usize,
    max_factor: usize,
    max_factors: usize,
    max_matrix: usize,
    max_matrices: usize,
    /// The deepest chain of [`Step::Call`]s.
    call_depth: usize,
}

fn source(ctx: &Ctx, slot_of: &HashMap<Id, usize>, e: Id) -> Source {
    match slot_of.get(&e) {
        Some(&s) => Source::Slot(s),
        None => Source::Const(
            ctx.as_rational(e)
                .map(|r| r.to_f64())
                .expect("plan operands are symbols or constants"),
        ),
    }
}

fn compile(ctx: &Ctx, model: &Model, block: &Block) -> Result<Compiled, SymError> {
    let symbols = block_symbols(model.syms(), block);
    let slot_of: HashMap<Id, usize> = symbols.iter().enumerate().map(|(i, &s)| (s, i)).collect();
    let inputs = block
        .inputs
        .iter()
        .map(|&g| (g, model.input_symbols(g).len()))
        .collect();
    let mut avail: usize = block
        .inputs
        .iter()
        .map(|&g| model.input_symbols(g).len())
        .sum();
    let mut ops = Vec::new();
    let mut factor_dims = Vec::new();
    let mut matrix_shapes = Vec::new();
    for step in &block.plan.steps {
        match step {
            Step::Compute { targets, exprs, .. } => {
                let reads = read_slots(ctx, &slot_of, exprs, avail);
                let inputs: Vec<Id> = reads.iter().map(|&s| symbols[s]).collect();
                let p = Program::new(ctx, &inputs, exprs)?;
                ops.push(Op::Tape {
                    tape: Tape::from_program(&p),
                    reads,
                    first: avail,
                });
                avail += targets.len();
            }
            Step::Factor {
                id: FactorId(id),
                dim,
                matrix,
                what,
                ..
            } => {
                if factor_dims.len() <= *id {
                    factor_dims.resize(id + 1, 0);
                }
                factor_dims[*id] = *dim;
                let entries = matrix.iter().map(|&e| source(ctx, &slot_of, e)).collect();
                ops.push(Op::Factor {
                    id: *id,
                    dim: *dim,
                    entries,
                    what,
                });
            }
            Step::Solve {
                factor: FactorId(id),
                rhs,
                results,
            } => {
                let rhs = rhs.iter().map(|&e| source(ctx, &slot_of, e)).collect();
                ops.push(Op::Solve {
                    id: *id,
                    rhs,
                    first: avail,
                });
                avail += results.len();
            }
            Step::Matrix {
                id: MatrixId(id),
                rows,
                cols,
                entries,
                ..
            } => {
                if matrix_shapes.len() <= *id {
                    matrix_shapes.resize(id + 1, (0, 0));
                }
                matrix_shapes[*id] = (*rows, *cols);
                let entries = entries.iter().map(|&e| source(ctx, &slot_of, e)).collect();
                ops.push(Op::Matrix { id: *id, entries });
            }
            Step::Apply {
                matrix: MatrixId(id),
                transpose,
                vector,
                results,
            } => {
                let vector = vector.iter().map(|&e| source(ctx, &slot_of, e)).collect();
                ops.push(Op::Apply {
                    id: *id,
                    transpose: *transpose,
                    vector,
                    first: avail,
                });
                avail += results.len();
            }
            Step::Call { block, results } => {
                ops.push(Op::Call {
                    callee: *block,
                    first: avail,
                    len: results.len(),
                });
                avail += results.len();
            }
        }
    }
    let outs = block.output_exprs();
    let p = Program::new(ctx, &symbols[..avail], &outs)?;
    Ok(Compiled {
        kind: block.kind,
        inputs,
        slots: avail,
        ops,
        factor_dims,
        matrix_shapes,
        outputs: Tape::from_program(&p),
        output_len: outs.len(),
        first_output_len: block.outputs.first().map_or(0, |o| o.exprs.len()),
        native: Native::default(),
    })
}

/// The slots below `avail` that `exprs` read, ascending.
fn read_slots(ctx: &Ctx, slot_of: &HashMap<Id, usize>, exprs: &[Id], avail: usize) -> Vec<usize> {
    let mut reads: Vec<usize> = exprs
        .iter()
        .flat_map(|&e| ctx.symbols_in(e))
        .filter_map(|s| slot_of.get(&s).copied())
        .filter(|&s| s < avail)
        .collect();
    reads.sort_unstable();
    reads.dedup();
    reads
}

/// How deep `block`'s chain of calls goes (0: it calls nothing).
fn call_depth(model: &Model, block: &Block) -> usize {
    block
        .callees()
        .into_iter()
        .filter_map(|k| model.block(k))
        .map(|c| 1 + call_depth(model, c))
        .max()
        .unwrap_or(0)
}

/// In-place LU with partial pivoting of a row-major `k × k` matrix; `false` when singular.
fn lu_factor(a: &mut [f64], piv: &mut [usize], k: usize) -> bool {
    let scale = a
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    for (i, p) in piv.iter_mut().enumerate() {
        *p = i;
    }
    for c in 0..k {
        let mut best = c;
        for r in c + 1..k {
            if a[r * k + c].abs() > a[best * k + c].abs() {
                best = r;
            }
        }
        // A NaN pivot is no pivot either.
        if a[best * k + c].is_nan() || a[best * k + c].abs() <= PIVOT_TOLERANCE * scale {
            return false;
        }
        if best != c {
            for j in 0..k {
                a.swap(c * k + j, best * k + j);
            }
            piv.swap(c, best);
        }
        let d = a[c * k + c];
        for r in c + 1..k {
            let f = a[r * k + c] / d;
            a[r * k + c] = f;
            if f != 0.0 {
                for j in c + 1..k {
                    a[r * k + j] -= f * a[c * k + j];
                }
            }
        }
    }
    true
}

/// `M⁻¹ b` for a row-major `k × k` matrix `m` exactly as a block's [`Step::Factor`] and
/// [`Step::Solve`] evaluate it (LU with partial pivoting, then substitution): the reference other
/// back ends are checked against. `None` when the matrix is singular.
pub fn reference_solve(m: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let k = b.len();
    if m.len() != k * k {
        return None;
    }
    let (mut a, mut piv, mut x) = (m.to_vec(), vec![0; k], vec![0.0; k]);
    if !lu_factor(&mut a, &mut piv, k) {
        return None;
    }
    lu_solve(&a, &piv, k, b, &mut x);
    Some(x)
}

fn lu_solve(a: &[f64], piv: &[usize], k: usize, b: &[f64], x: &mut [f64]) {
    for i in 0..k {
        x[i] = b[piv[i]];
    }
    for i in 0..k {
        for j in 0..i {
            x[i] -= a[i * k + j] * x[j];
        }
    }
    for i in (0..k).rev() {
        for j in i + 1..k {
            x[i] -= a[i * k + j] * x[j];
        }
        x[i] /= a[i * k + i];
    }
}

impl Evaluator {
    /// Compile every block of the model.
    ///
    /// Evaluating the unicycle's Morse function at its initial
    /// configuration:
    ///
    /// ```
    /// use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model};
    /// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
    /// let model = Model::new(&nhpid_spec::load(&src).unwrap().system, &Default::default()).unwrap();
    /// let eval = Evaluator::new(&model).unwrap();
    /// let mut ws = eval.workspace();
    /// let mut v = [0.0];
    /// let q = [1.0, -0.1, 0.6];
    /// eval.eval(BlockKind::Morse, &BlockInputs { config: &q, params: &[1.0, 1.0], ..Default::default() }, &mut ws, &mut v).unwrap();
    /// assert!((v[0] - (0.5 * (1.0 + 0.01) + 1.0 - 0.6f64.cos())).abs() < 1e-15);
    /// ```
    pub fn new(model: &Model) -> Result<Evaluator, SymError> {
        let blocks: Vec<Compiled> = model
            .blocks()
            .iter()
            .map(|b| compile(model.ctx(), model, b))
            .collect::<Result<_, _>>()?;
        let max_slots = blocks.iter().map(|b| b.slots).max().unwrap_or(0);
        let max_scratch = blocks
            .iter()
            .flat_map(|b| {
                b.ops
                    .iter()
                    .filter_map(|o| {
                        if let Op::Tape { tape, .. } = o {
                            Some(tape.scratch().len())
                        } else {
                            None
                        }
                    })
                    .chain([b.outputs.scratch().len(), b.output_len])
            })
            .max()
            .unwrap_or(0);
        let max_factor = blocks
            .iter()
            .flat_map(|b| b.factor_dims.iter().copied())
            .max()
            .unwrap_or(0);
        let max_factors = blocks
            .iter()
            .map(|b| b.factor_dims.len())
            .max()
            .unwrap_or(0);
        let max_matrix = blocks
            .iter()
            .flat_map(|b| b.matrix_shapes.iter().map(|(r, c)| r.max(c)))
            .max()
            .copied()
            .unwrap_or(0);
        let max_matrices = blocks
            .iter()
            .map(|b| b.matrix_shapes.len())
            .max()
            .unwrap_or(0);
        let call_depth = model
            .blocks()
            .iter()
            .map(|b| call_depth(model, b))
            .max()
            .unwrap_or(0);
        let mut by_kind = [None; BlockKind::ALL.len()];
        for (i, b) in blocks.iter().enumerate() {
            by_kind[b.kind as usize] = Some(i);
        }
        Ok(Evaluator {
            blocks,
            by_kind,
            compiler: None,
            max_slots,
            max_scratch,
            max_factor,
            max_factors,
            max_matrix,
            max_matrices,
            call_depth,
        })
    }

    /// Scratch space sized for every block.
    pub fn workspace(&self) -> Workspace {
        self.workspace_at(self.call_depth)
    }

    fn workspace_at(&self, depth: usize) -> Workspace {
        let k = self.max_factor;
        Workspace {
            nested: (depth > 0).then(|| Box::new(self.workspace_at(depth - 1))),
            slots: vec![0.0; self.max_slots],
            args: vec![0.0; self.max_slots],
            scratch: vec![0.0; self.max_scratch.max(1)],
            tmp: vec![0.0; 2 * k.max(self.max_scratch).max(self.max_matrix).max(1)],
            lu: (0..self.max_factors)
                .map(|_| (vec![0.0; k * k], vec![0; k]))
                .collect(),
            matrices: (0..self.max_matrices)
                .map(|_| vec![0.0; self.max_matrix * self.max_matrix])
                .collect(),
        }
    }

    /// Whether the model has (and this evaluator compiled) a block of `kind`.
    pub fn has_block(&self, kind: BlockKind) -> bool {
        self.by_kind[kind as usize].is_some()
    }

    fn block(&self, kind: BlockKind) -> Option<&Compiled> {
        self.by_kind[kind as usize].map(|i| &self.blocks[i])
    }

    /// Number of output scalars of a block.
    pub fn output_len(&self, kind: BlockKind) -> Option<usize> {
        self.block(kind).map(|b| b.output_len)
    }

    /// Evaluate one block into `out` (length [`Self::output_len`]).
    pub fn eval(
        &self,
        kind: BlockKind,
        inputs: &BlockInputs,
        ws: &mut Workspace,
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let b = self
            .block(kind)
            .ok_or(EvalError::MissingBlock(kind.name()))?;
        match self.kernel(b) {
            Some(k) => k.eval(inputs, &mut out[..b.output_len]),
            None => self.interpret(b, inputs, ws, out),
        }
    }

    /// The interpreter: every step of `b` in order, through the workspace. Kept out of line so
    /// that a native block's call does not pay for its frame.
    #[inline(never)]
    fn interpret(
        &self,
        b: &Compiled,
        inputs: &BlockInputs,
        ws: &mut Workspace,
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let mut at = 0;
        for &(g, len) in &b.inputs {
            let src = inputs.group_of_len(g, len)?;
            ws.slots[at..at + len].copy_from_slice(src);
            at += len;
        }
        let Workspace {
            slots,
            args,
            scratch,
            tmp,
            lu,
            matrices,
            nested,
        } = ws;
        let read = |slots: &[f64], s: &Source| match *s {
            Source::Slot(i) => slots[i],
            Source::Const(c) => c,
        };
        for op in &b.ops {
            match op {
                Op::Tape { tape, reads, first } => {
                    let n = tape.output_len();
                    let args = &mut args[..reads.len()];
                    for (a, &s) in args.iter_mut().zip(reads) {
                        *a = slots[s];
                    }
                    tape.eval(args, &mut slots[*first..*first + n], scratch);
                }
                Op::Factor {
                    id,
                    dim,
                    entries,
                    what,
                } => {
                    let (a, piv) = &mut lu[*id];
                    for (dst, s) in a.iter_mut().zip(entries) {
                        *dst = read(slots, s);
                    }
                    if !lu_factor(&mut a[..dim * dim], &mut piv[..*dim], *dim) {
                        return Err(EvalError::Singular { what });
                    }
                }
                Op::Solve { id, rhs, first } => {
                    let k = b.factor_dims[*id];
                    let (rb, xb) = tmp.split_at_mut(k);
                    for (dst, s) in rb.iter_mut().zip(rhs) {
                        *dst = read(slots, s);
                    }
                    let (a, piv) = &lu[*id];
                    lu_solve(&a[..k * k], &piv[..k], k, rb, &mut xb[..k]);
                    slots[*first..*first + k].copy_from_slice(&xb[..k]);
                }
                Op::Matrix { id, entries } => {
                    for (dst, s) in matrices[*id].iter_mut().zip(entries) {
                        *dst = read(slots, s);
                    }
                }
                Op::Apply {
                    id,
                    transpose,
                    vector,
                    first,
                } => {
                    let (r, c) = b.matrix_shapes[*id];
                    let m = &matrices[*id];
                    let (inner, outer) = if *transpose { (r, c) } else { (c, r) };
                    let x = &mut tmp[..inner];
                    for (dst, s) in x.iter_mut().zip(vector) {
                        *dst = read(slots, s);
                    }
                    for i in 0..outer {
                        let mut acc = 0.0;
                        for (j, &xj) in x.iter().enumerate() {
                            let e = if *transpose {
                                m[j * c + i]
                            } else {
                                m[i * c + j]
                            };
                            acc += e * xj;
                        }
                        slots[*first + i] = acc;
                    }
                }
                Op::Call { callee, first, len } => {
                    let inner = nested.as_mut().expect("workspace sized for the call depth");
                    self.eval(*callee, inputs, inner, &mut slots[*first..*first + len])?;
                }
            }
        }
        b.outputs
            .eval(&slots[..b.slots], &mut out[..b.output_len], scratch);
        Ok(())
    }
}
