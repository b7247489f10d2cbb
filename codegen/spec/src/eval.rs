//! A small numeric evaluator for [`Expr`], used by the checker (initial admissibility) and
//! available to tests and tools. `dot(e)` is evaluated exactly, by forward-mode
//! differentiation of `e` along the curve with `q̇ = Σ_a v_a X_a(q)`.

use crate::system::{BinOp, Expr, Func, InitialValue, System};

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
}

impl EvalEnv {
    /// The system's initial state with the parameter defaults.
    pub fn initial(system: &System) -> EvalEnv {
        EvalEnv {
            config: system.initial.config.clone(),
            velocity: system.initial.velocity.clone(),
            params: system.params.iter().map(|p| p.default.to_f64()).collect(),
            offsets: system.factors.iter().map(|f| f.frame_offset).collect(),
        }
    }

    fn scalar(&self, factor: usize) -> f64 {
        match self.config.get(factor) {
            Some(InitialValue::Scalar(s)) => *s,
            _ => f64::NAN,
        }
    }

    fn rot(&self, factor: usize) -> Option<&[[f64; 3]; 3]> {
        match self.config.get(factor) {
            Some(InitialValue::Rotation(r)) => Some(r),
            _ => None,
        }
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
    /// let env = EvalEnv { config: vec![InitialValue::Scalar(0.0)], velocity: vec![2.0], params: vec![], offsets: vec![0] };
    /// assert_eq!(e.eval(&env), 2.0); // d/dt sin(x) = cos(x)·ẋ
    /// ```
    pub fn eval(&self, env: &EvalEnv) -> f64 {
        match self {
            Expr::Num(n) => n.to_f64(),
            Expr::Coord(k) => env.scalar(*k),
            Expr::RotEntry { factor, i, j } => env
                .rot(*factor)
                .map_or(f64::NAN, |r| r[*i as usize % 3][*j as usize % 3]),
            Expr::Vel(a) => env.vel(*a),
            Expr::Param(p) => env.params.get(*p).copied().unwrap_or(f64::NAN),
            Expr::Neg(e) => -e.eval(env),
            Expr::Binary(op, a, b) => {
                let (a, b) = (a.eval(env), b.eval(env));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => pow(a, b),
                }
            }
            Expr::Call(f, e) => apply(*f, e.eval(env)),
            Expr::Dot(e) => e.dual(env).1,
        }
    }

    /// Value and time derivative along the frame.
    fn dual(&self, env: &EvalEnv) -> (f64, f64) {
        match self {
            Expr::Num(n) => (n.to_f64(), 0.0),
            Expr::Coord(k) => (
                env.scalar(*k),
                env.offsets.get(*k).map_or(f64::NAN, |&o| env.vel(o)),
            ),
            Expr::RotEntry { factor, i, j } => {
                let (Some(r), Some(&o)) = (env.rot(*factor), env.offsets.get(*factor)) else {
                    return (f64::NAN, f64::NAN);
                };
                let (i, j) = (*i as usize % 3, *j as usize % 3);
                let h = hat([env.vel(o), env.vel(o + 1), env.vel(o + 2)]);
                // Ṙ = R·hat(Ω)
                (r[i][j], (0..3).map(|k| r[i][k] * h[k][j]).sum())
            }
            Expr::Vel(_) | Expr::Param(_) => (self.eval(env), 0.0),
            Expr::Neg(e) => {
                let (a, da) = e.dual(env);
                (-a, -da)
            }
            Expr::Binary(op, a, b) => {
                let ((a, da), (b, db)) = (a.dual(env), b.dual(env));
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
                let (a, da) = e.dual(env);
                let d = match f {
                    Func::Sin => a.cos(),
                    Func::Cos => -a.sin(),
                    Func::Tan => 1.0 / (a.cos() * a.cos()),
                    Func::Exp => a.exp(),
                    Func::Ln => 1.0 / a,
                    Func::Sqrt => 0.5 / a.sqrt(),
                };
                (apply(*f, a), d * da)
            }
            // the checker rejects velocities (and so `dot`) inside `dot`
            Expr::Dot(_) => (self.eval(env), f64::NAN),
        }
    }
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
    }
}

/// `hat(w) = [[0, -w2, w1], [w2, 0, -w0], [-w1, w0, 0]]`.
fn hat(w: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
}

/// The rotation `exp(hat(w))` (Rodrigues' formula), row-major.
///
/// ```
/// let r = nhpid_spec::rotvec([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
/// assert!((r[1][0] - 1.0).abs() < 1e-15 && (r[0][1] + 1.0).abs() < 1e-15);
/// assert_eq!(nhpid_spec::rotvec([0.0; 3]), [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
/// ```
pub fn rotvec(w: [f64; 3]) -> [[f64; 3]; 3] {
    let t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let t = t2.sqrt();
    // sin(t)/t and (1 - cos t)/t², by series near 0
    let (a, b) = if t < 1e-6 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let k = hat(w);
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let k2: f64 = (0..3).map(|l| k[i][l] * k[l][j]).sum();
            r[i][j] = if i == j { 1.0 } else { 0.0 } + a * k[i][j] + b * k2;
        }
    }
    r
}
