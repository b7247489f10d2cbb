//! One tape to one Cranelift function: a single basic block of SSA values, one per register.
//!
//! Inputs are loaded on first use, constants materialised on first use, outputs stored at the
//! end; every instruction becomes the same floating-point operations, in the same order, as
//! [`Tape::eval`] performs, so the results are identical bit for bit.

use crate::libcalls::Imports;
use cranelift_codegen::ir::{FuncRef, Function, InstBuilder, MemFlagsData, Value, types};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::JITModule;
use cranelift_module::{FuncId, Module};
use nhpid_sym::{Func, Instr, Tape};

struct Lowering<'a, 'b> {
    b: FunctionBuilder<'a>,
    module: &'b mut JITModule,
    regs: Vec<Option<Value>>,
    consts: Vec<Option<f64>>,
    inputs: Value,
    n_inputs: usize,
    imported: Vec<(FuncId, FuncRef)>,
}

impl Lowering<'_, '_> {
    fn get(&mut self, r: u32) -> Value {
        let r = r as usize;
        if let Some(v) = self.regs[r] {
            return v;
        }
        let v = if r < self.n_inputs {
            let offset = i32::try_from(8 * r).expect("tape inputs fit a 32-bit offset");
            self.b
                .ins()
                .load(types::F64, MemFlagsData::trusted(), self.inputs, offset)
        } else {
            let c = self.consts[r].expect("register read before written");
            self.b.ins().f64const(c)
        };
        self.regs[r] = Some(v);
        v
    }

    fn call(&mut self, f: FuncId, args: &[Value]) -> Value {
        let fref = match self.imported.iter().find(|(id, _)| *id == f) {
            Some(&(_, r)) => r,
            None => {
                let r = self.module.declare_func_in_func(f, self.b.func);
                self.imported.push((f, r));
                r
            }
        };
        let call = self.b.ins().call(fref, args);
        self.b.inst_results(call)[0]
    }

    /// `x^n` by `f64::powi`'s square-and-multiply: the running product starts at the first set
    /// bit's power (`1 · a` is exact), and a negative exponent takes the reciprocal at the end.
    fn powi(&mut self, x: Value, n: i32) -> Value {
        let mut bits = n.unsigned_abs();
        let mut base = x;
        let mut acc: Option<Value> = None;
        if bits == 0 {
            acc = Some(self.b.ins().f64const(1.0));
        }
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
        let r = acc.expect("set above");
        if n < 0 {
            let one = self.b.ins().f64const(1.0);
            self.b.ins().fdiv(one, r)
        } else {
            r
        }
    }
}

/// Lowers `tape` into `func` (whose signature already holds the two pointer parameters).
pub(crate) fn lower(
    tape: &Tape,
    func: &mut Function,
    fctx: &mut FunctionBuilderContext,
    module: &mut JITModule,
    imports: &Imports,
) {
    let mut b = FunctionBuilder::new(func, fctx);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    b.seal_block(entry);
    let inputs = b.block_params(entry)[0];
    let outputs = b.block_params(entry)[1];
    let n_regs = tape.scratch().len();
    let mut consts = vec![None; n_regs];
    for &(r, c) in tape.consts() {
        consts[r as usize] = Some(c);
    }
    let mut l = Lowering {
        b,
        module,
        regs: vec![None; n_regs],
        consts,
        inputs,
        n_inputs: tape.input_len(),
        imported: Vec::new(),
    };
    let args = tape.args();
    for ins in tape.instrs() {
        let (d, v) = match *ins {
            Instr::Add2(d, a, c) => {
                let (a, c) = (l.get(a), l.get(c));
                (d, l.b.ins().fadd(a, c))
            }
            Instr::Mul2(d, a, c) => {
                let (a, c) = (l.get(a), l.get(c));
                (d, l.b.ins().fmul(a, c))
            }
            Instr::AddN(d, s, n) | Instr::MulN(d, s, n) => {
                let add = matches!(ins, Instr::AddN(..));
                let regs = &args[s as usize..(s + n) as usize];
                let mut acc = l.get(regs[0]);
                for &r in &regs[1..] {
                    let x = l.get(r);
                    acc = if add {
                        l.b.ins().fadd(acc, x)
                    } else {
                        l.b.ins().fmul(acc, x)
                    };
                }
                (d, acc)
            }
            Instr::Sub(d, a, c) => {
                let (a, c) = (l.get(a), l.get(c));
                (d, l.b.ins().fsub(a, c))
            }
            Instr::Neg(d, a) => {
                let a = l.get(a);
                (d, l.b.ins().fneg(a))
            }
            Instr::Div(d, a, c) => {
                let (a, c) = (l.get(a), l.get(c));
                (d, l.b.ins().fdiv(a, c))
            }
            Instr::Sq(d, a) => {
                let a = l.get(a);
                (d, l.b.ins().fmul(a, a))
            }
            Instr::Powi(d, a, n) => {
                let a = l.get(a);
                (d, l.powi(a, n))
            }
            Instr::Sqrt(d, a) | Instr::Func(Func::Sqrt, d, a) => {
                let a = l.get(a);
                (d, l.b.ins().sqrt(a))
            }
            Instr::Powf(d, a, e) => {
                let a = l.get(a);
                let e = l.b.ins().f64const(e);
                (d, l.call(imports.powf, &[a, e]))
            }
            Instr::Func(Func::Stumpff(k), d, a) => {
                let a = l.get(a);
                let k = l.b.ins().iconst(types::I32, i64::from(k));
                (d, l.call(imports.stumpff, &[k, a]))
            }
            Instr::Func(f, d, a) => {
                let a = l.get(a);
                (d, l.call(imports.unary(f), &[a]))
            }
        };
        l.regs[d as usize] = Some(v);
    }
    for (i, &r) in tape.output_regs().iter().enumerate() {
        let v = l.get(r);
        let offset = i32::try_from(8 * i).expect("tape outputs fit a 32-bit offset");
        l.b.ins().store(MemFlagsData::trusted(), v, outputs, offset);
    }
    l.b.ins().return_(&[]);
    let config = l.module.target_config();
    l.b.finalize(config);
}
