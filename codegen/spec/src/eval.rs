//! A small numeric evaluator for [`Expr`], used by the checker (initial admissibility) and
//! available to tests and tools. `dot(e)` is evaluated exactly, by forward-mode
//! differentiation of `e` along the curve with `q̇ = Σ_a v_a X_a(q)`.

use crate::factors;
use crate::system::{BinOp, Expr, Func, InitialValue, System};

pub use crate::factors::rotvec;

/// Values for every symbol an [`Expr`] can mention.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalEnv {
    /// One value per factor, in factor order.
    pub config: Vec<InitialValue>,
    /// Frame velocities, length `n`.
    pub velocity: Vec<f64>,
    /// Parameter values, in [`System::params`] order.
    pub params: Vec<f64>,
    /// Each factor's first index into `velocity`.
    pub offsets: Vec<usize>,
    /// Each group factor's kind (`None` for scalars or when unknown), for matrix entries and
    /// their rates; [`EvalEnv::initial`] fills it.
    pub kinds: Vec<Option<factors::FactorKind>>,
    /// The time `t` of [`Expr::Time`] (reference values).
    pub time: f64,
}

impl EvalEnv {
    /// The system's initial state with the parameter defaults.
    pub fn initial(system: &System) -> EvalEnv {
        EvalEnv {
            config: system.initial.config.clone(),
            velocity: system.initial.velocity.clone(),
            params: system.params.iter().map(|p| p.default.to_f64()).collect(),
            offsets: system.factors.iter().map(|f| f.frame_offset).collect(),
            kinds: system.factors.iter().map(|f| Some(f.kind)).collect(),
            time: 0.0,
        }
    }

    fn scalar(&self, factor: usize) -> f64 {
        match self.config.get(factor) {
            Some(InitialValue::Scalar(s)) => *s,
            _ => f64::NAN,
        }
    }

    /// The slots and kind of group factor `factor`; an `SO3` when the kind is not given.
    fn group(&self, factor: usize) -> Option<(&[f64], factors::FactorKind)> {
        match self.config.get(factor) {
            Some(InitialValue::Group(s)) => {
                let kind = self.kinds.get(factor).copied().flatten();
                Some((s, kind.unwrap_or(factors::FactorKind::SO3)))
            }
            _ => None,
        }
    }

    /// Entry `[i][j]` of group factor `factor`, and its time derivative along the frame.
    fn entry(&self, factor: usize, i: u8, j: u8) -> (f64, f64) {
        let Some((s, kind)) = self.group(factor) else {
            return (f64::NAN, f64::NAN);
        };
        let factors::SymbolKind::Matrix { dim } = kind.desc().symbol() else {
            return (f64::NAN, f64::NAN);
        };
        let (i, j) = (i as usize % dim as usize, j as usize % dim as usize);
        let term = kind.desc().entry(i, j);
        let Some(&o) = self.offsets.get(factor) else {
            return (term.eval(s), f64::NAN);
        };
        let v: Vec<f64> = (0..kind.frame_dim()).map(|a| self.vel(o + a)).collect();
        let ds = factors::slot_rates(kind, s, &v);
        (term.eval(s), term.rate(s, &ds))
    }

    fn vel(&self, a: usize) -> f64 {
        self.velocity.get(a).copied().unwrap_or(f64::NAN)
    }
}

impl Expr {
    /// The value at `env`. Out-of-range indices and mismatched factor kinds give NaN, never a panic.
    ///
    /// ```
    /// use nhpid_spec::{EvalEnv, Expr, InitialValue, Func};
    /// let e = Expr::Dot(Box::new(Expr::Call(Func::Sin, Box::new(Expr::Coord(0)))));
    /// let env = EvalEnv { config: vec![InitialValue::Scalar(0.0)], velocity: vec![2.0], params: vec![], offsets: vec![0], kinds: vec![None], time: 0.0 };
    /// assert_eq!(e.eval(&env), 2.0); // d/dt sin(x) = cos(x)·ẋ
    /// ```
    pub fn eval(&self, env: &EvalEnv) -> f64 {
        self.eval_in(env, &mut Lets::default())
    }

    /// [`Expr::eval`] with each `let` evaluated once (a chain of `let`s is a DAG).
    fn eval_in(&self, env: &EvalEnv, lets: &mut Lets) -> f64 {
        match self {
            Expr::Num(n) => n.to_f64(),
            Expr::Coord(k) => env.scalar(*k),
            Expr::Entry { factor, i, j } => match env.group(*factor) {
                Some((s, kind)) => match kind.desc().symbol() {
                    crate::factors::SymbolKind::Matrix { dim } => kind
                        .desc()
                        .entry(*i as usize % dim as usize, *j as usize % dim as usize)
                        .eval(s),
                    _ => f64::NAN,
                },
                None => f64::NAN,
            },
            Expr::Vel(a) => env.vel(*a),
            Expr::Param(p) => env.params.get(*p).copied().unwrap_or(f64::NAN),
            Expr::Neg(e) => -e.eval_in(env, lets),
            Expr::Let(k, e) => match lets.values.get(k) {
                Some(&x) => x,
                None => {
                    let x = e.eval_in(env, lets);
                    lets.values.insert(*k, x);
                    x
                }
            },
            Expr::Binary(op, a, b) => {
                let (a, b) = (a.eval_in(env, lets), b.eval_in(env, lets));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => pow(a, b),
                }
            }
            Expr::Call(f, e) => apply(*f, e.eval_in(env, lets)),
            Expr::Dot(e) => e.dual(env, lets).1,
            Expr::Time => env.time,
        }
    }

    /// Value and time derivative along the frame.
    fn dual(&self, env: &EvalEnv, lets: &mut Lets) -> (f64, f64) {
        match self {
            Expr::Num(n) => (n.to_f64(), 0.0),
            Expr::Coord(k) => (
                env.scalar(*k),
                env.offsets.get(*k).map_or(f64::NAN, |&o| env.vel(o)),
            ),
            Expr::Entry { factor, i, j } => env.entry(*factor, *i, *j),
            // `dot` differentiates along the frame at fixed time
            Expr::Vel(_) | Expr::Param(_) | Expr::Time => (self.eval_in(env, lets), 0.0),
            Expr::Let(k, e) => match lets.duals.get(k) {
                Some(&x) => x,
                None => {
                    let x = e.dual(env, lets);
                    lets.duals.insert(*k, x);
                    x
                }
            },
            Expr::Neg(e) => {
                let (a, da) = e.dual(env, lets);
                (-a, -da)
            }
            Expr::Binary(op, a, b) => {
                let ((a, da), (b, db)) = (a.dual(env, lets), b.dual(env, lets));
                match op {
                    BinOp::Add => (a + b, da + db),
                    BinOp::Sub => (a - b, da - db),
                    BinOp::Mul => (a * b, da * b + a * db),
                    BinOp::Div => (a / b, (da * b - a * db) / (b * b)),
                    BinOp::Pow if db == 0.0 => (pow(a, b), b * pow(a, b - 1.0) * da),
                    BinOp::Pow => {
                        let v = pow(a, b);
                        (v, v * (db * a.ln() + b * da / a))
                    }
                }
            }
            Expr::Call(f, e) => {
                let (a, da) = e.dual(env, lets);
                let d = match f {
                    Func::Sin => a.cos(),
                    Func::Cos => -a.sin(),
                    Func::Tan => 1.0 / (a.cos() * a.cos()),
                    Func::Exp => a.exp(),
                    Func::Ln => 1.0 / a,
                    Func::Sqrt => 0.5 / a.sqrt(),
                    Func::Atan => 1.0 / (1.0 + a * a),
                };
                (apply(*f, a), d * da)
            }
            // the checker rejects velocities (and so `dot`) inside `dot`
            Expr::Dot(_) => (self.eval_in(env, lets), f64::NAN),
        }
    }
}

/// The values of the `let`s met so far in one evaluation, by index.
#[derive(Default)]
struct Lets {
    values: std::collections::HashMap<usize, f64>,
    duals: std::collections::HashMap<usize, (f64, f64)>,
}

fn pow(a: f64, b: f64) -> f64 {
    if b.fract() == 0.0 && b.abs() <= 64.0 {
        a.powi(b as i32)
    } else {
        a.powf(b)
    }
}

fn apply(f: Func, a: f64) -> f64 {
    match f {
        Func::Sin => a.sin(),
        Func::Cos => a.cos(),
        Func::Tan => a.tan(),
        Func::Exp => a.exp(),
        Func::Ln => a.ln(),
        Func::Sqrt => a.sqrt(),
        Func::Atan => a.atan(),
    }
}
