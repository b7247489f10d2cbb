//! One tape to Cranelift IR: a run of SSA values, one per register.
//!
//! Inputs come from the caller (loaded on first use, or values already computed by an earlier
//! step of a block), constants are materialised on first use; every instruction becomes the same
//! floating-point operations, in the same order, as [`Tape::eval`] performs, so the results are
//! identical bit for bit.

use crate::libcalls::Imports;
use cranelift_codegen::ir::{FuncRef, InstBuilder, MemFlagsData, Value, types};
use cranelift_frontend::FunctionBuilder;
use cranelift_jit::JITModule;
use cranelift_module::{FuncId, Module};
use nhpid_sym::{Func, HashMap, Instr, Tape};

/// The builder of one function with the module's imports at hand.
pub(crate) struct Emitter<'a, 'b> {
    pub b: FunctionBuilder<'a>,
    module: &'b mut JITModule,
    imports: &'b Imports,
    imported: Vec<(FuncId, FuncRef)>,
    /// Each library call already made in this function, by function and arguments: the
    /// functions are pure, so a repeat (the same angle's `sin` in another step of a block, or
    /// in a block it calls) reuses the result — the same bits, without the call. (A fixed
    /// hasher: the compile does the same work on every run.)
    calls: HashMap<(FuncId, Vec<Value>), Value>,
}

/// Where a tape's input register `r` comes from.
pub(crate) trait TapeInputs {
    /// The value of input `r` (emitting a load if needed); `None`: the caller has no such value.
    fn input(&mut self, b: &mut FunctionBuilder, r: usize) -> Option<Value>;
}

/// Inputs read from a pointer to `f64`s, each loaded on first use.
pub(crate) struct FromPointer {
    pub base: Value,
    pub loaded: Vec<Option<Value>>,
}

impl TapeInputs for FromPointer {
    fn input(&mut self, b: &mut FunctionBuilder, r: usize) -> Option<Value> {
        if let Some(v) = *self.loaded.get(r)? {
            return Some(v);
        }
        let v = load(b, self.base, r)?;
        self.loaded[r] = Some(v);
        Some(v)
    }
}

/// Starts the function at its entry block; its first two pointer parameters.
pub(crate) fn entry(b: &mut FunctionBuilder) -> (Value, Value) {
    let params = entry_params(b);
    (params[0], params[1])
}

/// Starts the function at its entry block; its parameters.
pub(crate) fn entry_params(b: &mut FunctionBuilder) -> Vec<Value> {
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    b.seal_block(entry);
    b.block_params(entry).to_vec()
}

/// `base[index]` as an `f64` load.
pub(crate) fn load(b: &mut FunctionBuilder, base: Value, index: usize) -> Option<Value> {
    let offset = i32::try_from(8 * index).ok()?;
    Some(
        b.ins()
            .load(types::F64, MemFlagsData::trusted(), base, offset),
    )
}

/// `base[index] = v`.
pub(crate) fn store(b: &mut FunctionBuilder, base: Value, index: usize, v: Value) -> Option<()> {
    let offset = i32::try_from(8 * index).ok()?;
    b.ins().store(MemFlagsData::trusted(), v, base, offset);
    Some(())
}

impl<'a, 'b> Emitter<'a, 'b> {
    pub(crate) fn new(
        b: FunctionBuilder<'a>,
        module: &'b mut JITModule,
        imports: &'b Imports,
    ) -> Emitter<'a, 'b> {
        Emitter {
            b,
            module,
            imports,
            imported: Vec::new(),
            calls: HashMap::default(),
        }
    }

    /// Seals and finishes the function.
    pub(crate) fn finish(self) {
        let config = self.module.target_config();
        self.b.finalize(config);
    }

    fn call(&mut self, f: FuncId, args: &[Value]) -> Value {
        let key = (f, args.to_vec());
        if let Some(&v) = self.calls.get(&key) {
            return v;
        }
        let fref = match self.imported.iter().find(|(id, _)| *id == f) {
            Some(&(_, r)) => r,
            None => {
                let r = self.module.declare_func_in_func(f, self.b.func);
                self.imported.push((f, r));
                r
            }
        };
        let call = self.b.ins().call(fref, args);
        let v = self.b.inst_results(call)[0];
        self.calls.insert(key, v);
        v
    }

    /// `x^n` by `f64::powi`'s square-and-multiply: the running product starts at the first set
    /// bit's power (`1 · a` is exact), and a negative exponent takes the reciprocal at the end.
    fn powi(&mut self, x: Value, n: i32) -> Value {
        let mut bits = n.unsigned_abs();
        let mut base = x;
        let mut acc: Option<Value> = None;
        while bits != 0 {
            if bits & 1 == 1 {
                acc = Some(match acc {
                    None => base,
                    Some(a) => self.b.ins().fmul(a, base),
                });
            }
            bits >>= 1;
            if bits != 0 {
                base = self.b.ins().fmul(base, base);
            }
        }
        let r = match acc {
            Some(r) => r,
            None => self.b.ins().f64const(1.0),
        };
        if n < 0 {
            let one = self.b.ins().f64const(1.0);
            self.b.ins().fdiv(one, r)
        } else {
            r
        }
    }

    /// Lowers `tape` with its inputs from `inputs`; its outputs' values, in order (`None` when
    /// the tape reads an input or register nothing provides).
    pub(crate) fn tape(&mut self, tape: &Tape, inputs: &mut dyn TapeInputs) -> Option<Vec<Value>> {
        let n_regs = tape.scratch().len();
        let mut consts = vec![None; n_regs];
        for &(r, c) in tape.consts() {
            *consts.get_mut(r as usize)? = Some(c);
        }
        let mut regs = Registers {
            values: vec![None; n_regs],
            consts,
            n_inputs: tape.input_len(),
            inputs,
        };
        let args = tape.args();
        for ins in tape.instrs() {
            let (d, v) = match *ins {
                Instr::Add2(d, a, c) => {
                    let (a, c) = (regs.get(self, a)?, regs.get(self, c)?);
                    (d, self.b.ins().fadd(a, c))
                }
                Instr::Mul2(d, a, c) => {
                    let (a, c) = (regs.get(self, a)?, regs.get(self, c)?);
                    (d, self.b.ins().fmul(a, c))
                }
                Instr::AddN(d, s, n) | Instr::MulN(d, s, n) => {
                    let add = matches!(ins, Instr::AddN(..));
                    let operands = args.get(s as usize..(s + n) as usize)?;
                    let mut acc = regs.get(self, *operands.first()?)?;
                    for &r in &operands[1..] {
                        let x = regs.get(self, r)?;
                        acc = if add {
                            self.b.ins().fadd(acc, x)
                        } else {
                            self.b.ins().fmul(acc, x)
                        };
                    }
                    (d, acc)
                }
                Instr::Sub(d, a, c) => {
                    let (a, c) = (regs.get(self, a)?, regs.get(self, c)?);
                    (d, self.b.ins().fsub(a, c))
                }
                Instr::Neg(d, a) => {
                    let a = regs.get(self, a)?;
                    (d, self.b.ins().fneg(a))
                }
                Instr::Div(d, a, c) => {
                    let (a, c) = (regs.get(self, a)?, regs.get(self, c)?);
                    (d, self.b.ins().fdiv(a, c))
                }
                Instr::Sq(d, a) => {
                    let a = regs.get(self, a)?;
                    (d, self.b.ins().fmul(a, a))
                }
                Instr::Powi(d, a, n) => {
                    let a = regs.get(self, a)?;
                    (d, self.powi(a, n))
                }
                Instr::Sqrt(d, a) | Instr::Func(Func::Sqrt, d, a) => {
                    let a = regs.get(self, a)?;
                    (d, self.b.ins().sqrt(a))
                }
                Instr::Powf(d, a, e) => {
                    let a = regs.get(self, a)?;
                    let e = self.b.ins().f64const(e);
                    (d, self.call(self.imports.powf, &[a, e]))
                }
                Instr::Func(Func::Stumpff(k), d, a) => {
                    let a = regs.get(self, a)?;
                    let k = self.b.ins().iconst(types::I32, i64::from(k));
                    (d, self.call(self.imports.stumpff, &[k, a]))
                }
                Instr::Func(f, d, a) => {
                    let a = regs.get(self, a)?;
                    (d, self.call(self.imports.unary(f), &[a]))
                }
            };
            *regs.values.get_mut(d as usize)? = Some(v);
        }
        tape.output_regs()
            .iter()
            .map(|&r| regs.get(self, r))
            .collect()
    }
}

/// A tape's register file during lowering.
struct Registers<'i> {
    values: Vec<Option<Value>>,
    consts: Vec<Option<f64>>,
    n_inputs: usize,
    inputs: &'i mut dyn TapeInputs,
}

impl Registers<'_> {
    fn get(&mut self, e: &mut Emitter, r: u32) -> Option<Value> {
        let r = r as usize;
        if let Some(v) = *self.values.get(r)? {
            return Some(v);
        }
        let v = if r < self.n_inputs {
            self.inputs.input(&mut e.b, r)?
        } else {
            e.b.ins().f64const(self.consts[r]?)
        };
        self.values[r] = Some(v);
        Some(v)
    }
}
