//! A whole block to one Cranelift function: its tapes, factorisations, solves, matrix products
//! and the blocks it calls (inlined), all as SSA values, so nothing is copied between steps and
//! no step is dispatched at run time.
//!
//! The fixed-size LU is the interpreter's algorithm (`nhpid_model`'s `lu_factor`/`lu_solve`)
//! unrolled for its dimension: the pivot search keeps the first row of largest magnitude (a
//! strict `>`), the rows swap whole through selects, the singular test is the same comparison
//! (a branch to the exit returning the factorisation's error), a zero multiplier leaves its row
//! as it is (a select, which keeps `-0.0` and infinities exactly as the skipped update does),
//! and the solve applies the same row swaps to the right-hand side before the same forward and
//! back substitutions. Every floating-point operation is the interpreter's, in its order, so the
//! results are bitwise the interpreter's.

use crate::lower::{Emitter, TapeInputs, load, store};
use cranelift_codegen::ir::condcodes::{FloatCC, IntCC};
use cranelift_codegen::ir::{Block, BlockArg, InstBuilder, MemFlagsData, Value, types};
use cranelift_frontend::FunctionBuilder;
use nhpid_model::{BlockView, InputGroup, Source, StepView};

/// The function being built: where the block's inputs come from and the shared failure exit.
pub(crate) struct BlockLowering<'e, 'a, 'b> {
    pub e: &'e mut Emitter<'a, 'b>,
    top: TopInputs,
    /// The exit taking the error code (1 + index into `whats`).
    fail: Block,
    /// The `what` of each factorisation that can fail, in code order.
    pub whats: Vec<&'static str>,
}

/// One LU factorisation: the factors (row-major) and each column's pivot row.
struct Lu {
    dim: usize,
    a: Vec<Value>,
    pivots: Vec<Value>,
}

/// The top-level block's inputs: a pointer to one `(pointer, length)` pair per input group,
/// indexed by [`InputGroup`] (the layout of [`crate::RawGroup`]); each group's pointer and each
/// input loaded on first use.
struct TopInputs {
    base: Value,
    pointer: types::Type,
    /// `(InputGroup as usize, index within the group)` of each top-level input slot.
    at: Vec<(usize, usize)>,
    groups: Vec<Option<Value>>,
    loaded: Vec<Option<Value>>,
}

impl TopInputs {
    fn get(&mut self, b: &mut FunctionBuilder, top: usize) -> Option<Value> {
        if let Some(v) = *self.loaded.get(top)? {
            return Some(v);
        }
        let (g, i) = *self.at.get(top)?;
        let group = match self.groups[g] {
            Some(p) => p,
            None => {
                let offset = i32::try_from(2 * self.pointer.bytes() as usize * g).ok()?;
                let p = b
                    .ins()
                    .load(self.pointer, MemFlagsData::trusted(), self.base, offset);
                self.groups[g] = Some(p);
                p
            }
        };
        let v = load(b, group, i)?;
        self.loaded[top] = Some(v);
        Some(v)
    }
}

/// A block's register file during lowering: each slot's value once known; slots below
/// `n_inputs` map to top-level inputs through `input_map`.
struct Frame {
    slots: Vec<Option<Value>>,
    input_map: Vec<usize>,
}

impl Frame {
    fn input(
        &mut self,
        top: &mut TopInputs,
        b: &mut FunctionBuilder,
        slot: usize,
    ) -> Option<Value> {
        if let Some(v) = *self.slots.get(slot)? {
            return Some(v);
        }
        let v = top.get(b, *self.input_map.get(slot)?)?;
        self.slots[slot] = Some(v);
        Some(v)
    }

    fn read(&mut self, top: &mut TopInputs, b: &mut FunctionBuilder, s: &Source) -> Option<Value> {
        match *s {
            Source::Slot(i) => self.input(top, b, i),
            Source::Const(c) => Some(b.ins().f64const(c)),
        }
    }

    fn read_all(
        &mut self,
        top: &mut TopInputs,
        b: &mut FunctionBuilder,
        sources: &[Source],
    ) -> Option<Vec<Value>> {
        sources.iter().map(|s| self.read(top, b, s)).collect()
    }

    fn write(&mut self, first: usize, values: Vec<Value>) -> Option<()> {
        let dst = self.slots.get_mut(first..first + values.len())?;
        for (d, v) in dst.iter_mut().zip(values) {
            *d = Some(v);
        }
        Some(())
    }
}

/// A tape's inputs are the frame's first slots.
struct FrameInputs<'f> {
    frame: &'f mut Frame,
    top: &'f mut TopInputs,
    /// The slot each of the tape's inputs is read from.
    reads: &'f [usize],
}

impl TapeInputs for FrameInputs<'_> {
    fn input(&mut self, b: &mut FunctionBuilder, r: usize) -> Option<Value> {
        let slot = *self.reads.get(r)?;
        self.frame.input(self.top, b, slot)
    }
}

impl<'e, 'a, 'b> BlockLowering<'e, 'a, 'b> {
    /// Lowering into `e`, whose current block is the function's entry with parameters
    /// `(groups, outputs)`: `groups` points at one `(pointer, length)` per [`InputGroup`]; the
    /// block reads `inputs`, in that slot order. Emits the length checks first: a group of
    /// another length than the block reads returns [`crate::LENGTH_ERROR`] + its group before
    /// anything is loaded, in the interpreter's order of checks.
    pub(crate) fn new(
        e: &'e mut Emitter<'a, 'b>,
        groups: Value,
        pointer: types::Type,
        inputs: &[(InputGroup, usize)],
    ) -> Option<BlockLowering<'e, 'a, 'b>> {
        let fail = e.b.create_block();
        e.b.append_block_param(fail, types::I32);
        for &(g, len) in inputs {
            let g = g as usize;
            let offset = i32::try_from(pointer.bytes() as usize * (2 * g + 1)).ok()?;
            let got =
                e.b.ins()
                    .load(pointer, MemFlagsData::trusted(), groups, offset);
            let ok =
                e.b.ins()
                    .icmp_imm_u(IntCC::Equal, got, i64::try_from(len).ok()?);
            let cont = e.b.create_block();
            let code =
                e.b.ins()
                    .iconst(types::I32, i64::from(crate::LENGTH_ERROR) + g as i64);
            e.b.ins()
                .brif(ok, cont, &[], fail, &[BlockArg::Value(code)]);
            e.b.switch_to_block(cont);
            e.b.seal_block(cont);
        }
        let at: Vec<(usize, usize)> = inputs
            .iter()
            .flat_map(|&(g, n)| (0..n).map(move |i| (g as usize, i)))
            .collect();
        Some(BlockLowering {
            e,
            top: TopInputs {
                base: groups,
                pointer,
                loaded: vec![None; at.len()],
                at,
                groups: vec![None; crate::INPUT_GROUPS],
            },
            fail,
            whats: Vec::new(),
        })
    }

    /// Lowers `view` (the top-level block) and stores its outputs, the first
    /// `view.first_output_len` at `first`, the rest at `rest`; returns 0, or
    /// [`crate::NON_FINITE`] when an output is not finite (the outputs written all the same).
    /// `None` on a malformed view.
    pub(crate) fn top(&mut self, view: &BlockView, first: Value, rest: Value) -> Option<()> {
        let identity: Vec<usize> = (0..view.inputs.iter().map(|(_, n)| n).sum()).collect();
        let outs = self.block(view, identity)?;
        let split = view.first_output_len.min(outs.len());
        // Σ (v − v) is +0 when every output is finite and NaN otherwise (`∞ − ∞` and NaN − NaN
        // are NaN): two instructions per output, one comparison at the end.
        let mut nan_if_any = None;
        for (i, v) in outs.into_iter().enumerate() {
            if i < split {
                store(&mut self.e.b, first, i, v)?;
            } else {
                store(&mut self.e.b, rest, i - split, v)?;
            }
            let d = self.e.b.ins().fsub(v, v);
            nan_if_any = Some(match nan_if_any {
                None => d,
                Some(acc) => self.e.b.ins().fadd(acc, d),
            });
        }
        let ok = self.e.b.ins().iconst(types::I32, 0);
        let code = match nan_if_any {
            Some(acc) => {
                let finite = self.e.b.ins().fcmp(FloatCC::Ordered, acc, acc);
                let flag = self
                    .e
                    .b
                    .ins()
                    .iconst(types::I32, i64::from(crate::NON_FINITE));
                self.e.b.ins().select(finite, ok, flag)
            }
            None => ok,
        };
        self.e.b.ins().return_(&[code]);
        self.e.b.switch_to_block(self.fail);
        self.e.b.seal_block(self.fail);
        let code = self.e.b.block_params(self.fail)[0];
        self.e.b.ins().return_(&[code]);
        Some(())
    }

    /// Lowers one block whose input slot `i` is top-level input `input_map[i]`; its outputs.
    fn block(&mut self, view: &BlockView, input_map: Vec<usize>) -> Option<Vec<Value>> {
        let mut f = Frame {
            slots: vec![None; view.slots],
            input_map,
        };
        let mut lus: Vec<Option<Lu>> = Vec::new();
        let mut matrices: Vec<Option<(usize, usize, Vec<Value>)>> = Vec::new();
        for step in &view.steps {
            match step {
                StepView::Tape { tape, reads, first } => {
                    let outs = self.e.tape(
                        tape,
                        &mut FrameInputs {
                            frame: &mut f,
                            top: &mut self.top,
                            reads,
                        },
                    )?;
                    f.write(*first, outs)?;
                }
                StepView::Factor {
                    id,
                    dim,
                    entries,
                    what,
                } => {
                    let a = f.read_all(&mut self.top, &mut self.e.b, entries)?;
                    if a.len() != dim * dim {
                        return None;
                    }
                    let lu = self.factor(a, *dim, view.pivot_tolerance, what)?;
                    put(&mut lus, *id, lu);
                }
                StepView::Solve { id, rhs, first } => {
                    let b = f.read_all(&mut self.top, &mut self.e.b, rhs)?;
                    let lu = lus.get(*id)?.as_ref()?;
                    let x = self.solve(lu, b)?;
                    f.write(*first, x)?;
                }
                StepView::Matrix {
                    id,
                    rows,
                    cols,
                    entries,
                } => {
                    let m = f.read_all(&mut self.top, &mut self.e.b, entries)?;
                    if m.len() != rows * cols {
                        return None;
                    }
                    put(&mut matrices, *id, (*rows, *cols, m));
                }
                StepView::Apply {
                    id,
                    transpose,
                    vector,
                    first,
                } => {
                    let x = f.read_all(&mut self.top, &mut self.e.b, vector)?;
                    let (r, c, m) = matrices.get(*id)?.as_ref()?;
                    let y = self.apply(m, *r, *c, *transpose, &x)?;
                    f.write(*first, y)?;
                }
                StepView::Call { callee, first } => {
                    let map = callee_inputs(view.inputs, &f.input_map, callee.inputs)?;
                    let outs = self.block(callee, map)?;
                    f.write(*first, outs)?;
                }
            }
        }
        // The outputs' tape reads every slot, in order.
        let every: Vec<usize> = (0..view.outputs.input_len()).collect();
        self.e.tape(
            view.outputs,
            &mut FrameInputs {
                frame: &mut f,
                top: &mut self.top,
                reads: &every,
            },
        )
    }

    fn select_f(&mut self, c: Value, a: Value, b: Value) -> Value {
        self.e.b.ins().select(c, a, b)
    }

    /// The interpreter's `lu_factor`, unrolled; branches to the failure exit when singular.
    fn factor(
        &mut self,
        mut a: Vec<Value>,
        k: usize,
        tolerance: f64,
        what: &'static str,
    ) -> Option<Lu> {
        self.whats.push(what);
        let code = i64::try_from(self.whats.len()).ok()?;
        // scale = max |a_ij| (f64::max skips NaN: a NaN entry never wins `x > m`), then at
        // least the smallest positive normal.
        let mut scale = self.e.b.ins().f64const(0.0);
        for &x in &a {
            let ax = self.e.b.ins().fabs(x);
            let gt = self.e.b.ins().fcmp(FloatCC::GreaterThan, ax, scale);
            scale = self.select_f(gt, ax, scale);
        }
        let min = self.e.b.ins().f64const(f64::MIN_POSITIVE);
        let gt = self.e.b.ins().fcmp(FloatCC::GreaterThan, min, scale);
        let scale = self.select_f(gt, min, scale);
        let tol = self.e.b.ins().f64const(tolerance);
        let threshold = self.e.b.ins().fmul(tol, scale);
        let mut pivots = Vec::with_capacity(k);
        for c in 0..k {
            let mut best = self.e.b.ins().iconst(types::I32, c as i64);
            let mut best_abs = self.e.b.ins().fabs(a[c * k + c]);
            for r in c + 1..k {
                let ar = self.e.b.ins().fabs(a[r * k + c]);
                let gt = self.e.b.ins().fcmp(FloatCC::GreaterThan, ar, best_abs);
                best_abs = self.select_f(gt, ar, best_abs);
                let ri = self.e.b.ins().iconst(types::I32, r as i64);
                best = self.e.b.ins().select(gt, ri, best);
            }
            let ok = self
                .e
                .b
                .ins()
                .fcmp(FloatCC::GreaterThan, best_abs, threshold);
            let cont = self.e.b.create_block();
            let code_v = self.e.b.ins().iconst(types::I32, code);
            self.e
                .b
                .ins()
                .brif(ok, cont, &[], self.fail, &[BlockArg::Value(code_v)]);
            self.e.b.switch_to_block(cont);
            self.e.b.seal_block(cont);
            if c + 1 < k {
                // Swap rows c and best (whole rows, as the interpreter does).
                let is: Vec<Value> = (c + 1..k)
                    .map(|r| {
                        let ri = self.e.b.ins().iconst(types::I32, r as i64);
                        self.e.b.ins().icmp(IntCC::Equal, best, ri)
                    })
                    .collect();
                for j in 0..k {
                    let top = a[c * k + j];
                    let mut new_top = top;
                    for (n, r) in (c + 1..k).enumerate() {
                        let here = a[r * k + j];
                        new_top = self.select_f(is[n], here, new_top);
                        a[r * k + j] = self.select_f(is[n], top, here);
                    }
                    a[c * k + j] = new_top;
                }
            }
            pivots.push(best);
            let d = a[c * k + c];
            for r in c + 1..k {
                let fr = self.e.b.ins().fdiv(a[r * k + c], d);
                a[r * k + c] = fr;
                let zero = self.e.b.ins().f64const(0.0);
                let nonzero = self.e.b.ins().fcmp(FloatCC::NotEqual, fr, zero);
                for j in c + 1..k {
                    let p = self.e.b.ins().fmul(fr, a[c * k + j]);
                    let updated = self.e.b.ins().fsub(a[r * k + j], p);
                    a[r * k + j] = self.select_f(nonzero, updated, a[r * k + j]);
                }
            }
        }
        Some(Lu { dim: k, a, pivots })
    }

    /// The interpreter's `lu_solve`: the factorisation's row swaps applied to `b` in order (the
    /// same permutation as its pivot vector), forward, then back substitution.
    fn solve(&mut self, lu: &Lu, mut x: Vec<Value>) -> Option<Vec<Value>> {
        let k = lu.dim;
        if x.len() != k {
            return None;
        }
        for (c, &best) in lu.pivots.iter().enumerate() {
            for r in c + 1..k {
                let ri = self.e.b.ins().iconst(types::I32, r as i64);
                let is = self.e.b.ins().icmp(IntCC::Equal, best, ri);
                let (xc, xr) = (x[c], x[r]);
                x[c] = self.select_f(is, xr, xc);
                x[r] = self.select_f(is, xc, xr);
            }
        }
        let a = &lu.a;
        for i in 0..k {
            for j in 0..i {
                let p = self.e.b.ins().fmul(a[i * k + j], x[j]);
                x[i] = self.e.b.ins().fsub(x[i], p);
            }
        }
        for i in (0..k).rev() {
            for j in i + 1..k {
                let p = self.e.b.ins().fmul(a[i * k + j], x[j]);
                x[i] = self.e.b.ins().fsub(x[i], p);
            }
            x[i] = self.e.b.ins().fdiv(x[i], a[i * k + i]);
        }
        Some(x)
    }

    /// `M x` or `Mᵀ x`, each entry summed from `0.0` in order (the interpreter's loop).
    fn apply(
        &mut self,
        m: &[Value],
        rows: usize,
        cols: usize,
        transpose: bool,
        x: &[Value],
    ) -> Option<Vec<Value>> {
        let (inner, outer) = if transpose {
            (rows, cols)
        } else {
            (cols, rows)
        };
        if x.len() != inner {
            return None;
        }
        let mut y = Vec::with_capacity(outer);
        for i in 0..outer {
            let mut acc = self.e.b.ins().f64const(0.0);
            for (j, &xj) in x.iter().enumerate() {
                let e = if transpose {
                    m[j * cols + i]
                } else {
                    m[i * cols + j]
                };
                let p = self.e.b.ins().fmul(e, xj);
                acc = self.e.b.ins().fadd(acc, p);
            }
            y.push(acc);
        }
        Some(y)
    }
}

/// `list[id] = Some(x)`, growing the list as needed.
fn put<T>(list: &mut Vec<Option<T>>, id: usize, x: T) {
    if list.len() <= id {
        list.resize_with(id + 1, || None);
    }
    list[id] = Some(x);
}

/// For each input slot of a callee, the top-level input it is: the callee reads a subset of the
/// caller's groups, each at the caller's offset of that group.
fn callee_inputs(
    caller: &[(InputGroup, usize)],
    caller_map: &[usize],
    callee: &[(InputGroup, usize)],
) -> Option<Vec<usize>> {
    let mut map = Vec::new();
    for &(g, len) in callee {
        let mut offset = 0;
        let mut found = None;
        for &(cg, clen) in caller {
            if cg == g {
                found = (clen == len).then_some(offset);
                break;
            }
            offset += clen;
        }
        let at = found?;
        for i in 0..len {
            map.push(*caller_map.get(at + i)?);
        }
    }
    Some(map)
}
