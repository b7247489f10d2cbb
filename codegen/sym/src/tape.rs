//! Compiled evaluation over a flat `f64` register file.

use crate::{Func, Op, Operand, Program};

/// One instruction of a [`Tape`], over register numbers: the destination first, then the
/// operands. Registers hold the inputs, then the constants, then one value per temp.
///
/// Public (read-only, through [`Tape::instrs`]) so that other back ends — the native-code
/// compiler — lower exactly the sequence [`Tape::eval`] interprets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Instr {
    /// `r[d] = r[a] + r[b]`.
    Add2(u32, u32, u32),
    /// `r[d] = Σ r[args[start..start + len]]`, summed left to right.
    AddN(u32, u32, u32),
    /// `r[d] = r[a] * r[b]`.
    Mul2(u32, u32, u32),
    /// `r[d] = Π r[args[start..start + len]]`, multiplied left to right.
    MulN(u32, u32, u32),
    /// `r[d] = r[a] - r[b]`.
    Sub(u32, u32, u32),
    /// `r[d] = -r[a]`.
    Neg(u32, u32),
    /// `r[d] = r[a] / r[b]`.
    Div(u32, u32, u32),
    /// `r[d] = r[a] * r[a]`.
    Sq(u32, u32),
    /// `r[d] = r[a].powi(n)`.
    Powi(u32, u32, i32),
    /// `r[d] = r[a].sqrt()`.
    Sqrt(u32, u32),
    /// `r[d] = r[a].powf(e)`.
    Powf(u32, u32, f64),
    /// `r[d] = f(r[a])` ([`Func::apply`]).
    Func(Func, u32, u32),
}

/// A [`Program`] compiled into a compact instruction list; evaluation does not allocate.
#[derive(Clone, Debug)]
pub struct Tape {
    n_inputs: usize,
    consts: Vec<(u32, f64)>,
    instrs: Vec<Instr>,
    args: Vec<u32>,
    outputs: Vec<u32>,
    n_regs: usize,
}

impl Tape {
    /// Compiles `p`.
    pub fn from_program(p: &Program) -> Tape {
        let n_inputs = p.inputs.len();
        let mut consts: Vec<(u32, f64)> = Vec::new();
        let mut const_reg: Vec<(u64, u32)> = Vec::new();
        // Constants are few; collect them first so temp registers are contiguous.
        let mut all_ops: Vec<Operand> = p.temps.iter().flat_map(|t| t.op.operands()).collect();
        all_ops.extend(p.outputs.iter().copied());
        for o in &all_ops {
            if let Operand::Const(r) = o {
                let bits = r.to_f64().to_bits();
                if !const_reg.iter().any(|(b, _)| *b == bits) {
                    let reg = (n_inputs + consts.len()) as u32;
                    const_reg.push((bits, reg));
                    consts.push((reg, r.to_f64()));
                }
            }
        }
        let temp_base = n_inputs + consts.len();
        let reg = |o: &Operand| -> u32 {
            match o {
                Operand::Input(i) => *i as u32,
                Operand::Temp(i) => (temp_base + *i) as u32,
                Operand::Const(r) => {
                    let bits = r.to_f64().to_bits();
                    const_reg
                        .iter()
                        .find(|(b, _)| *b == bits)
                        .map(|(_, r)| *r)
                        .expect("constant collected")
                }
            }
        };
        let mut instrs = Vec::with_capacity(p.temps.len());
        let mut args = Vec::new();
        for (i, t) in p.temps.iter().enumerate() {
            let d = (temp_base + i) as u32;
            let ins = match &t.op {
                Op::Add(v) | Op::Mul(v) => {
                    let is_add = matches!(t.op, Op::Add(_));
                    if v.len() == 2 {
                        let (a, b) = (reg(&v[0]), reg(&v[1]));
                        if is_add {
                            Instr::Add2(d, a, b)
                        } else {
                            Instr::Mul2(d, a, b)
                        }
                    } else {
                        let start = args.len() as u32;
                        args.extend(v.iter().map(reg));
                        let len = v.len() as u32;
                        if is_add {
                            Instr::AddN(d, start, len)
                        } else {
                            Instr::MulN(d, start, len)
                        }
                    }
                }
                Op::Sub(a, b) => Instr::Sub(d, reg(a), reg(b)),
                Op::Neg(a) => Instr::Neg(d, reg(a)),
                Op::Div(a, b) => Instr::Div(d, reg(a), reg(b)),
                Op::Powi(a, 2) => Instr::Sq(d, reg(a)),
                Op::Powi(a, n) => Instr::Powi(d, reg(a), *n),
                Op::Sqrt(a) => Instr::Sqrt(d, reg(a)),
                Op::Pow(a, e) => Instr::Powf(d, reg(a), *e),
                Op::Func(Func::Sqrt, a) => Instr::Sqrt(d, reg(a)),
                Op::Func(f, a) => Instr::Func(*f, d, reg(a)),
            };
            instrs.push(ins);
        }
        let outputs = p.outputs.iter().map(reg).collect();
        Tape {
            n_inputs,
            consts,
            instrs,
            args,
            outputs,
            n_regs: temp_base + p.temps.len(),
        }
    }

    /// Number of inputs expected by [`Tape::eval`].
    pub fn input_len(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs written by [`Tape::eval`].
    pub fn output_len(&self) -> usize {
        self.outputs.len()
    }

    /// The constants: `(register, value)`, loaded before the first instruction.
    pub fn consts(&self) -> &[(u32, f64)] {
        &self.consts
    }

    /// The instructions, in evaluation order.
    pub fn instrs(&self) -> &[Instr] {
        &self.instrs
    }

    /// The operand registers of the n-ary instructions ([`Instr::AddN`], [`Instr::MulN`]).
    pub fn args(&self) -> &[u32] {
        &self.args
    }

    /// The register of each output, in order.
    pub fn output_regs(&self) -> &[u32] {
        &self.outputs
    }

    /// A register file of the right size; allocate once and reuse.
    pub fn scratch(&self) -> Vec<f64> {
        vec![0.0; self.n_regs]
    }

    /// Evaluates into `outputs`, using `scratch` (from [`Tape::scratch`]) as registers.
    ///
    /// # Panics
    /// If a slice is shorter than [`Tape::input_len`], [`Tape::output_len`] or the scratch size.
    pub fn eval(&self, inputs: &[f64], outputs: &mut [f64], scratch: &mut [f64]) {
        let r = &mut scratch[..self.n_regs];
        r[..self.n_inputs].copy_from_slice(&inputs[..self.n_inputs]);
        for &(i, v) in &self.consts {
            r[i as usize] = v;
        }
        for ins in &self.instrs {
            match *ins {
                Instr::Add2(d, a, b) => r[d as usize] = r[a as usize] + r[b as usize],
                Instr::Mul2(d, a, b) => r[d as usize] = r[a as usize] * r[b as usize],
                Instr::AddN(d, s, n) => {
                    let v = self.args[s as usize..(s + n) as usize]
                        .iter()
                        .map(|&k| r[k as usize])
                        .sum();
                    r[d as usize] = v;
                }
                Instr::MulN(d, s, n) => {
                    let v = self.args[s as usize..(s + n) as usize]
                        .iter()
                        .map(|&k| r[k as usize])
                        .product();
                    r[d as usize] = v;
                }
                Instr::Sub(d, a, b) => r[d as usize] = r[a as usize] - r[b as usize],
                Instr::Neg(d, a) => r[d as usize] = -r[a as usize],
                Instr::Div(d, a, b) => r[d as usize] = r[a as usize] / r[b as usize],
                Instr::Sq(d, a) => r[d as usize] = r[a as usize] * r[a as usize],
                Instr::Powi(d, a, n) => r[d as usize] = r[a as usize].powi(n),
                Instr::Sqrt(d, a) => r[d as usize] = r[a as usize].sqrt(),
                Instr::Powf(d, a, e) => r[d as usize] = r[a as usize].powf(e),
                Instr::Func(f, d, a) => r[d as usize] = f.apply(r[a as usize]),
            }
        }
        for (o, &k) in outputs.iter_mut().zip(&self.outputs) {
            *o = r[k as usize];
        }
    }
}
