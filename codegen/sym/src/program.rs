//! Common-subexpression elimination and scheduling into a straight-line program.

use crate::hash::HashMap;
use std::hash::{Hash, Hasher};

use crate::ctx::POISON;
use crate::node::NodeData;
use crate::order::Fnv;
use crate::{Ctx, FlopCount, Func, Id, Rational, SymError};

/// A straight-line program over `inputs` computing `outputs`.
///
/// Every non-trivial node is a [`Temp`] (the program is flat); emitters decide what to inline
/// from [`Program::use_counts`]. Hash-consing already shares equal subexpressions; the
/// scheduler also shares the sub-sums and sub-products it introduces for `Sub`/`Div`.
///
/// The order is deterministic: a post-order DFS over the outputs in output order, children in
/// canonical order, so it never depends on ids, hash seeds or build history.
///
/// ```
/// use nhpid_sym::{Ctx, Program, SymbolKind, Tape};
/// let mut cx = Ctx::new();
/// let x = cx.symbol("x", SymbolKind::Coordinate);
/// let y = cx.symbol("y", SymbolKind::Coordinate);
/// let d = cx.sub(x, y);
/// let q = cx.div(x, y);
/// let p = Program::new(&cx, &[x, y], &[d, q]).unwrap();
/// assert_eq!(p.flops().add, 1); // x - y is one subtraction
/// assert_eq!(p.flops().div, 1); // x/y is one division
/// let tape = Tape::from_program(&p);
/// let mut out = [0.0; 2];
/// let mut scratch = tape.scratch();
/// tape.eval(&[3.0, 2.0], &mut out, &mut scratch);
/// assert_eq!(out, [1.0, 1.5]);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// The input symbols, as given.
    pub inputs: Vec<Id>,
    /// Temporaries in evaluation order (dependencies first).
    pub temps: Vec<Temp>,
    /// One operand per requested output.
    pub outputs: Vec<Operand>,
}

/// One temporary: its operation and a stable structural key.
#[derive(Clone, Debug, PartialEq)]
pub struct Temp {
    /// Content hash of the operation (FNV-1a over the op and its operands' keys; inputs by
    /// symbol name). A change in one coefficient changes only the keys that depend on it.
    /// Distinct temps collide with negligible probability; emitters may disambiguate.
    pub key: u64,
    /// The operation.
    pub op: Op,
}

/// An operand of an [`Op`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Operand {
    /// `inputs[i]`.
    Input(usize),
    /// `temps[i]`.
    Temp(usize),
    /// An exact constant.
    Const(Rational),
}

/// One operation of a [`Program`].
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// n-ary sum.
    Add(Vec<Operand>),
    /// n-ary product.
    Mul(Vec<Operand>),
    /// Negation.
    Neg(Operand),
    /// Difference.
    Sub(Operand, Operand),
    /// Quotient.
    Div(Operand, Operand),
    /// Positive integer power.
    Powi(Operand, i32),
    /// Square root.
    Sqrt(Operand),
    /// Non-integer power.
    Pow(Operand, f64),
    /// Function application (never `Sqrt`, which is [`Op::Sqrt`]).
    Func(Func, Operand),
}

/// The operands of an [`Op`], in order, without allocating: a slice of the op's own list or
/// up to two copied operands. Dereferences to `[Operand]` and iterates by value.
#[derive(Clone, Copy, Debug)]
pub enum Operands<'a> {
    /// An n-ary op's list.
    List(&'a [Operand]),
    /// A unary or binary op's operands (the first `n`).
    Inline([Operand; 2], usize),
}

impl std::ops::Deref for Operands<'_> {
    type Target = [Operand];
    fn deref(&self) -> &[Operand] {
        match self {
            Operands::List(v) => v,
            Operands::Inline(a, n) => &a[..*n],
        }
    }
}

/// By-value iterator over [`Operands`].
pub struct OperandsIter<'a> {
    ops: Operands<'a>,
    at: usize,
}

impl Iterator for OperandsIter<'_> {
    type Item = Operand;
    fn next(&mut self) -> Option<Operand> {
        let o = self.ops.get(self.at).copied();
        self.at += 1;
        o
    }
}

impl<'a> IntoIterator for Operands<'a> {
    type Item = Operand;
    type IntoIter = OperandsIter<'a>;
    fn into_iter(self) -> OperandsIter<'a> {
        OperandsIter { ops: self, at: 0 }
    }
}

impl Op {
    /// The operands, in order.
    pub fn operands(&self) -> Operands<'_> {
        match self {
            Op::Add(v) | Op::Mul(v) => Operands::List(v),
            Op::Sub(a, b) | Op::Div(a, b) => Operands::Inline([*a, *b], 2),
            Op::Neg(a) | Op::Powi(a, _) | Op::Sqrt(a) | Op::Pow(a, _) | Op::Func(_, a) => {
                Operands::Inline([*a, *a], 1)
            }
        }
    }

    /// The operation count of this op.
    pub fn flops(&self) -> FlopCount {
        let mut f = FlopCount::default();
        match self {
            Op::Add(v) => f.add = v.len().saturating_sub(1) as u32,
            Op::Mul(v) => f.mul = v.len().saturating_sub(1) as u32,
            Op::Neg(_) | Op::Sub(..) => f.add = 1,
            Op::Div(..) => f.div = 1,
            Op::Powi(_, n) => f.mul = FlopCount::powi_muls(n.unsigned_abs()),
            Op::Sqrt(_) => f.sqrt = 1,
            Op::Pow(..) => f.pow = 1,
            Op::Func(Func::Exp | Func::Ln, _) => f.exp_ln = 1,
            Op::Func(Func::Sqrt, _) => f.sqrt = 1,
            // Its closed form: a square root, a sine or cosine and a division, then one
            // subtraction and division per step of the recurrence up to order k.
            Op::Func(Func::Stumpff(k), _) => {
                let steps = u32::from(*k).saturating_sub(1) / 2;
                f.sqrt = 1;
                f.trig = 1;
                f.div = 1 + steps;
                f.add = steps;
            }
            Op::Func(..) => f.trig = 1,
        }
        f
    }
}

/// Hash-consing key for ops (exponents compared by bits; they are never NaN).
struct OpKey(Op);

impl OpKey {
    fn same(a: &Op, b: &Op) -> bool {
        match (a, b) {
            (Op::Pow(a, x), Op::Pow(b, y)) => a == b && x.to_bits() == y.to_bits(),
            (a, b) => a == b,
        }
    }
}
impl Hash for OpKey {
    fn hash<H: Hasher>(&self, h: &mut H) {
        std::mem::discriminant(&self.0).hash(h);
        match &self.0 {
            Op::Add(v) | Op::Mul(v) => v.hash(h),
            Op::Neg(a) | Op::Sqrt(a) => a.hash(h),
            Op::Sub(a, b) | Op::Div(a, b) => (a, b).hash(h),
            Op::Powi(a, n) => (a, n).hash(h),
            Op::Pow(a, e) => (a, e.to_bits()).hash(h),
            Op::Func(f, a) => (f, a).hash(h),
        }
    }
}

struct Builder<'c> {
    ctx: &'c Ctx,
    inputs: HashMap<Id, usize>,
    input_keys: Vec<u64>,
    memo: HashMap<Id, Operand>,
    temps: Vec<Temp>,
    /// Hash-consing of ops: hash → the last temp with it, and per temp the previous one with
    /// the same hash (the ops themselves are stored once, in `temps`).
    interned: HashMap<u64, usize>,
    chain: Vec<usize>,
}

impl Program {
    /// Schedules `outputs` over `inputs`. An output that depends on a symbol not in `inputs`
    /// is [`SymError::UnboundSymbol`]; the poison symbol left by an arithmetic error is
    /// [`SymError::Overflow`].
    pub fn new(ctx: &Ctx, inputs: &[Id], outputs: &[Id]) -> Result<Program, SymError> {
        let mut b = Builder {
            ctx,
            inputs: inputs.iter().enumerate().map(|(i, &s)| (s, i)).collect(),
            input_keys: inputs.iter().map(|&s| ctx.content_hash(s)).collect(),
            memo: HashMap::default(),
            temps: Vec::new(),
            interned: HashMap::default(),
            chain: Vec::new(),
        };
        let outs = outputs
            .iter()
            .map(|&o| b.operand(o))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Program {
            inputs: inputs.to_vec(),
            temps: b.temps,
            outputs: outs,
        })
    }

    /// Total operation count.
    pub fn flops(&self) -> FlopCount {
        self.temps
            .iter()
            .fold(FlopCount::default(), |acc, t| acc + t.op.flops())
    }

    /// A readable listing (`t3 = t1*x - 2` style, with each temp's key), for diagnostics and
    /// golden files: byte-identical for the same expressions however they were built.
    pub fn to_text(&self, ctx: &Ctx) -> String {
        use std::fmt::Write;
        let name = |o: &Operand| match o {
            Operand::Input(i) => ctx.display(self.inputs[*i]),
            Operand::Temp(i) => format!("t{i}"),
            Operand::Const(r) => format!("{r}"),
        };
        let join = |v: &[Operand], sep: &str| v.iter().map(name).collect::<Vec<_>>().join(sep);
        let mut s = String::new();
        for (i, t) in self.temps.iter().enumerate() {
            let rhs = match &t.op {
                Op::Add(v) => join(v, " + "),
                Op::Mul(v) => join(v, " * "),
                Op::Neg(a) => format!("-{}", name(a)),
                Op::Sub(a, b) => format!("{} - {}", name(a), name(b)),
                Op::Div(a, b) => format!("{} / {}", name(a), name(b)),
                Op::Powi(a, n) => format!("{}^{n}", name(a)),
                Op::Sqrt(a) => format!("sqrt({})", name(a)),
                Op::Pow(a, e) => format!("{}^{e:?}", name(a)),
                Op::Func(Func::Stumpff(k), a) => format!("stumpff({k}, {})", name(a)),
                Op::Func(f, a) => format!("{}({})", f.name(), name(a)),
            };
            let _ = writeln!(s, "t{i} = {rhs}  # {:016x}", t.key);
        }
        for (i, o) in self.outputs.iter().enumerate() {
            let _ = writeln!(s, "out{i} = {}", name(o));
        }
        s
    }

    /// The first temp that cancels itself — `a − a`, or a sum holding both `a` and `−a` — if
    /// any. Canonical sums collect like terms (nested sums included), so none should exist; a
    /// property test and the emitter's tests check it.
    pub fn self_cancelling(&self) -> Option<usize> {
        self.temps.iter().position(|t| match &t.op {
            Op::Sub(a, b) => a == b,
            Op::Add(v) => v.iter().any(|o| match o {
                Operand::Temp(i) => matches!(&self.temps[*i].op, Op::Neg(x) if v.contains(x)),
                _ => false,
            }),
            _ => false,
        })
    }

    /// How many times each temp is referenced (by other temps and by the outputs).
    pub fn use_counts(&self) -> Vec<u32> {
        let mut n = vec![0u32; self.temps.len()];
        let mut bump = |o: &Operand| {
            if let Operand::Temp(i) = o {
                n[*i] += 1;
            }
        };
        for t in &self.temps {
            for o in t.op.operands() {
                bump(&o);
            }
        }
        for o in &self.outputs {
            bump(o);
        }
        n
    }
}

impl Builder<'_> {
    fn operand_key(&self, o: &Operand) -> u64 {
        let mut h = Fnv::new();
        match o {
            Operand::Input(i) => {
                h.bytes(b"i");
                h.u64(self.input_keys[*i]);
            }
            Operand::Temp(i) => {
                h.bytes(b"t");
                h.u64(self.temps[*i].key);
            }
            Operand::Const(r) => {
                h.bytes(b"c");
                h.rational(*r);
            }
        }
        h.finish()
    }

    fn emit(&mut self, op: Op) -> Operand {
        let key = OpKey(op);
        let table_hash = {
            let mut h = crate::hash::FxHasher::default();
            key.hash(&mut h);
            h.finish()
        };
        let mut at = self.interned.get(&table_hash).copied();
        while let Some(i) = at {
            if OpKey::same(&self.temps[i].op, &key.0) {
                return Operand::Temp(i);
            }
            at = (self.chain[i] != usize::MAX).then(|| self.chain[i]);
        }
        let op = key.0;
        let mut h = Fnv::new();
        let tag: &[u8] = match &op {
            Op::Add(_) => b"add",
            Op::Mul(_) => b"mul",
            Op::Neg(_) => b"neg",
            Op::Sub(..) => b"sub",
            Op::Div(..) => b"div",
            Op::Powi(_, n) => {
                h.u64(*n as u64);
                b"powi"
            }
            Op::Sqrt(_) => b"sqrt",
            Op::Pow(_, e) => {
                h.u64(e.to_bits());
                b"pow"
            }
            Op::Func(f, _) => {
                if let Func::Stumpff(k) = f {
                    h.u64(u64::from(*k));
                }
                f.name().as_bytes()
            }
        };
        h.bytes(tag);
        for o in op.operands() {
            h.u64(self.operand_key(&o));
        }
        let i = self.temps.len();
        self.temps.push(Temp {
            key: h.finish(),
            op,
        });
        let prev = self.interned.insert(table_hash, i).unwrap_or(usize::MAX);
        self.chain.push(prev);
        Operand::Temp(i)
    }

    fn operand(&mut self, e: Id) -> Result<Operand, SymError> {
        if let Some(&o) = self.memo.get(&e) {
            return Ok(o);
        }
        let ctx = self.ctx;
        let o = match ctx.data(e) {
            NodeData::Num(r) => Operand::Const(*r),
            NodeData::Sym(name, _) => match self.inputs.get(&e) {
                Some(&i) => Operand::Input(i),
                None if &**name == POISON => return Err(SymError::Overflow),
                None => return Err(SymError::UnboundSymbol(name.to_string())),
            },
            NodeData::Add(terms) => {
                let mut pos = Vec::new();
                let mut neg = Vec::new();
                for &t in terms.iter() {
                    match ctx.data(t) {
                        NodeData::Num(r) if r.is_negative() => {
                            neg.push(Operand::Const(r.checked_neg()?));
                        }
                        NodeData::Mul(f) if ctx.is_negative_form(t) => {
                            let c = ctx.as_rational(f[0]).expect("coefficient");
                            neg.push(self.product(c.checked_neg()?, &f[1..])?);
                        }
                        _ => pos.push(self.operand(t)?),
                    }
                }
                let p = self.combine(pos, Op::Add);
                let n = self.combine(neg, Op::Add);
                match (p, n) {
                    (Some(p), None) => p,
                    (None, Some(n)) => self.emit(Op::Neg(n)),
                    (Some(p), Some(n)) => self.emit(Op::Sub(p, n)),
                    (None, None) => Operand::Const(Rational::ZERO),
                }
            }
            NodeData::Mul(f) => match ctx.data(f[0]) {
                NodeData::Num(c) => {
                    if c.is_negative() {
                        let m = self.product(c.checked_neg()?, &f[1..])?;
                        self.emit(Op::Neg(m))
                    } else {
                        self.product(*c, &f[1..])?
                    }
                }
                _ => self.product(Rational::ONE, f)?,
            },
            NodeData::Pow(b, ex) => {
                if ex.is_negative() {
                    let d = self.power(*b, ex.checked_neg()?)?;
                    self.emit(Op::Div(Operand::Const(Rational::ONE), d))
                } else {
                    self.power(*b, *ex)?
                }
            }
            NodeData::Func(f, a) => {
                let a = self.operand(*a)?;
                self.emit(Op::Func(*f, a))
            }
        };
        self.memo.insert(e, o);
        Ok(o)
    }

    /// `coeff * Π factors` with `coeff > 0`, negative powers moved into one divisor.
    fn product(&mut self, coeff: Rational, factors: &[Id]) -> Result<Operand, SymError> {
        let ctx = self.ctx;
        let mut num = Vec::new();
        let mut den = Vec::new();
        if !coeff.is_one() {
            num.push(Operand::Const(coeff));
        }
        for &f in factors {
            match ctx.data(f) {
                NodeData::Pow(b, ex) if ex.is_negative() => {
                    den.push(self.power(*b, ex.checked_neg()?)?);
                }
                _ => num.push(self.operand(f)?),
            }
        }
        let n = self.combine(num, Op::Mul);
        let d = self.combine(den, Op::Mul);
        Ok(match (n, d) {
            (Some(n), None) => n,
            (None, Some(d)) => self.emit(Op::Div(Operand::Const(Rational::ONE), d)),
            (Some(n), Some(d)) => self.emit(Op::Div(n, d)),
            (None, None) => Operand::Const(Rational::ONE),
        })
    }

    /// `b^ex` for `ex > 0`.
    fn power(&mut self, b: Id, ex: Rational) -> Result<Operand, SymError> {
        let base = self.operand(b)?;
        Ok(if ex.is_one() {
            base
        } else if ex.is_integer() {
            let n = i32::try_from(ex.num()).map_err(|_| SymError::Overflow)?;
            self.emit(Op::Powi(base, n))
        } else if ex == Rational::new(1, 2)? {
            self.emit(Op::Sqrt(base))
        } else {
            self.emit(Op::Pow(base, ex.to_f64()))
        })
    }

    fn combine(&mut self, v: Vec<Operand>, make: fn(Vec<Operand>) -> Op) -> Option<Operand> {
        match v.len() {
            0 => None,
            1 => Some(v[0]),
            _ => Some(self.emit(make(v))),
        }
    }
}
