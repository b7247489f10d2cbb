//! The validated system: the checker's output and the geometry layer's only input.
//!
//! Everything here has been resolved and checked: names are indices, `let`s are inlined (and named), the metric
//! is square and symmetric, constraints are linear in the frame velocities, and so on. Spans are kept
//! so that later stages (the geometry's numeric checks) can point diagnostics at the spec text.

use crate::span::Span;

/// A checked system spec.
#[derive(Clone, Debug, PartialEq)]
pub struct System {
    /// The system's name (`system NAME { ... }`), a Rust type name.
    pub name: String,
    /// Where the name is written (diagnostics about the whole system point here).
    pub name_span: Span,
    /// Factors of the configuration space, in frame order.
    pub factors: Vec<Factor>,
    /// Named parameters with their defaults, in declaration order.
    pub params: Vec<Param>,
    /// The metric in the frame, `n × n`.
    pub metric: Metric,
    /// Constraint one-forms, each linear in the frame velocities (`Expr::Vel`).
    pub constraints: Vec<Spanned<Expr>>,
    /// Actuator inputs (`input NAME = ONE_FORM;`): each a force covector `b_i(q)`, written as a
    /// one-form linear in the frame velocities; the applied force is `Σ u_i b_i`. Empty: the
    /// control is the force covector itself.
    pub inputs: Vec<Input>,
    /// The Morse (error) function, a function of the configuration and parameters.
    pub morse: Spanned<Expr>,
    /// Optional plant potential energy.
    pub potential: Option<Spanned<Expr>>,
    /// The PID gains `k_p`, `k_d`, `k_i` (overridable at run time).
    pub gains: Gains,
    /// Initial state, with the spec's defaults filled in (coordinates 0, rotations identity,
    /// velocities 0), evaluated with the parameter defaults.
    pub initial: Initial,
    /// Constant disturbance covector on the plant, one entry per frame velocity (0 when unset).
    pub disturbance: Vec<f64>,
    /// The `reference` item: the reference configuration `g_r(t)` to track (`None`: regulate to
    /// the identity / origin).
    pub reference: Option<Reference>,
    /// `option` items, with defaults for those not set.
    pub options: Options,
    /// The `let` items in definition order ([`Expr::Let`] indexes them).
    pub lets: Vec<Let>,
}

/// Choices the spec makes for later stages (`option NAME = VALUE;`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Options {
    /// `option projection = auto | ROUTE;` (default `auto`; the geometry layer checks `ROUTE`).
    pub projection: ProjectionRoute,
    /// `option compensate_potential = true | false;` (default `true`): whether the controller
    /// cancels the plant potential's force.
    pub compensate_potential: bool,
    /// `option actuation = full | partial;` (default `full`).
    pub actuation: Actuation,
    /// `option parameters = overridable | fixed;` (default `overridable`).
    pub parameters: Parameters,
    /// `option reference = feasible | infeasible_ok;` (default `feasible`): whether a reference
    /// the constraints forbid is an error (`false`) or a warning (`true`).
    pub infeasible_reference_ok: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            projection: ProjectionRoute::Auto,
            compensate_potential: true,
            actuation: Actuation::Full,
            parameters: Parameters::Overridable,
            infeasible_reference_ok: false,
        }
    }
}

/// Whether generated code may change the spec's `param`s at run time (`option parameters`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Parameters {
    /// Struct fields with the spec's values as defaults, changed by `with_*` and `set_param`.
    #[default]
    Overridable,
    /// The spec's values compiled in as constants (the compiler folds them: firmware,
    /// benchmarks); `set_param` of one is an error. Gains stay overridable.
    Fixed,
}

/// What the `input` items must reach (`option actuation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Actuation {
    /// The inputs must span `D*` at every sample configuration (an error otherwise): the
    /// actuation map reproduces `P_{D*} γ` exactly.
    #[default]
    Full,
    /// Directions of `D*` may be unreached: the law is applied through the least-squares map
    /// (a warning says the paper's theorem does not cover it).
    Partial,
}

/// One actuator input: its name and its force covector, a one-form linear in the frame
/// velocities (the coefficient of each velocity is the covector's component).
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// The input's name (`u_NAME` in outputs and the controller).
    pub name: String,
    /// The name as written.
    pub name_span: Span,
    /// The force covector, linear in the frame velocities.
    pub form: Spanned<Expr>,
    /// The actuator limit of a `limit` item (`|u| ≤ L`), `None` when the input is unlimited.
    pub limit: Option<Limit>,
}

/// An actuator limit: `|u_i| ≤ L`, `L` a constant expression that may use parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Limit {
    /// The expression as written (configuration-free; parameters allowed).
    pub expr: Spanned<Expr>,
    /// Its value with the spec's parameter values (positive and finite, checked).
    pub value: f64,
}

/// How the geometry layer computes the projections `P_D`, `P_{D*}`, `P_{D*⊥}`: its own choice,
/// or the route of that name. The language knows no route names: the geometry layer's route
/// table does, and refuses an unknown one at the name's span.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default)]
pub enum ProjectionRoute {
    /// The geometry layer chooses (the lowest estimated cost).
    #[default]
    Auto,
    /// The route of this name as written (`closed`, `kkt`, …), with where it is written.
    Named(Spanned<String>),
}

/// A value with the span of the spec text it came from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Spanned<T> {
    /// The value.
    pub value: T,
    /// Where the spec text it came from is.
    pub span: Span,
}

/// One factor of the configuration space.
#[derive(Clone, Debug, PartialEq)]
pub struct Factor {
    /// The coordinate or group-element name (`x`, `theta`, `Q`).
    pub name: String,
    /// Its kind (`R`, `S1`, a group).
    pub kind: FactorKind,
    /// Names of this factor's frame velocities (`dx`; or the three body rates of an SO3).
    pub velocities: Vec<String>,
    /// Index of this factor's first frame velocity in the whole frame.
    pub frame_offset: usize,
    /// The declaration in `space`.
    pub span: Span,
}

pub use crate::factors::FactorKind;

/// A named parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The parameter's name.
    pub name: String,
    /// The default, exactly as written.
    pub default: Number,
    /// The declaration.
    pub span: Span,
}

/// An exact rational number `num / den` with `den > 0` and `gcd(num, den) = 1`.
/// Decimal literals are exact: `0.5` is `1/2`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Number {
    /// The numerator.
    pub num: i128,
    /// The denominator (positive).
    pub den: i128,
}

impl Number {
    /// The number 0.
    pub const ZERO: Number = Number { num: 0, den: 1 };
    /// The number 1.
    pub const ONE: Number = Number { num: 1, den: 1 };

    /// `num / den` reduced to lowest terms with a positive denominator. Panics if `den == 0`.
    pub fn new(num: i128, den: i128) -> Number {
        assert!(den != 0, "Number with zero denominator");
        let g = gcd(num.unsigned_abs(), den.unsigned_abs()).max(1) as i128;
        let (num, den) = (num / g, den / g);
        if den < 0 {
            Number {
                num: -num,
                den: -den,
            }
        } else {
            Number { num, den }
        }
    }

    /// An integer.
    pub fn int(n: i128) -> Number {
        Number { num: n, den: 1 }
    }

    /// Whether it is 0.
    pub fn is_zero(self) -> bool {
        self.num == 0
    }

    /// `-self` (`None` on overflow of `i128::MIN`).
    pub fn checked_neg(self) -> Option<Number> {
        Some(Number {
            num: self.num.checked_neg()?,
            den: self.den,
        })
    }

    /// The nearest `f64` (up to the rounding of the division).
    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }
}

fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl std::fmt::Display for Number {
    /// Exact decimal when the denominator divides a power of ten (always so for parsed literals),
    /// else `num/den`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.den == 1 {
            return write!(f, "{}", self.num);
        }
        let (mut d, mut k, mut scale) = (self.den, 0u32, 1i128);
        while d % 10 == 0 {
            d /= 10;
            k += 1;
        }
        while d % 2 == 0 || d % 5 == 0 {
            let p = if d % 2 == 0 { 2 } else { 5 };
            d /= p;
            k += 1;
            scale *= 10 / p;
        }
        match (d, self.num.checked_mul(scale)) {
            (1, Some(n)) => {
                let digits = n.unsigned_abs().to_string();
                let k = k as usize;
                let digits = if digits.len() <= k {
                    format!("{}{digits}", "0".repeat(k + 1 - digits.len()))
                } else {
                    digits
                };
                let (a, b) = digits.split_at(digits.len() - k);
                write!(f, "{}{a}.{b}", if n < 0 { "-" } else { "" })
            }
            _ => write!(f, "{}/{}", self.num, self.den),
        }
    }
}

/// The metric as written: an explicit `n × n` matrix (from `diag(...)` or `[[...], ...]`), or a
/// kinetic energy from which the geometry layer reads the metric off.
#[derive(Clone, Debug, PartialEq)]
pub enum Metric {
    /// Row-major, `n × n`, symmetric (checked structurally).
    Matrix {
        /// The rows.
        entries: Vec<Vec<Expr>>,
        /// The `metric` item's matrix.
        span: Span,
    },
    /// `kinetic EXPR;`: quadratic in the frame velocities (checked). `Expr::Dot` may occur.
    Kinetic(Spanned<Expr>),
}

impl Metric {
    /// The metric's text (the matrix, or the kinetic energy's expression).
    pub fn span(&self) -> Span {
        match self {
            Metric::Matrix { span, .. } => *span,
            Metric::Kinetic(e) => e.span,
        }
    }
}

/// One slot of the state's arrays: its name and what it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutSlot {
    /// The name as the spec and the outputs write it (`x`, `Q[0,1]`, `P.theta`, `w0`).
    pub name: String,
    /// What it is and in which frame (`coordinate rate d/dt (not a body velocity), `x: R``).
    pub meaning: String,
}

/// The layout of `q`, `v` and the actuator commands `u` ([`System::slot_layout`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SlotLayout {
    /// The configuration slots.
    pub q: Vec<LayoutSlot>,
    /// The frame velocities.
    pub v: Vec<LayoutSlot>,
    /// The actuator commands, one per `input`.
    pub inputs: Vec<LayoutSlot>,
}

impl SlotLayout {
    /// The table as text lines, one per slot: `q[0]  x  coordinate, `x: R``.
    pub fn lines(&self) -> Vec<String> {
        let width = self
            .q
            .iter()
            .chain(&self.v)
            .chain(&self.inputs)
            .map(|s| s.name.chars().count())
            .max()
            .unwrap_or(0);
        let mut out = Vec::new();
        for (array, slots) in [("q", &self.q), ("v", &self.v), ("u", &self.inputs)] {
            for (i, s) in slots.iter().enumerate() {
                let index = format!("{array}[{i}]");
                out.push(format!("{index:<6} {:<width$}  {}", s.name, s.meaning));
            }
        }
        out
    }
}

/// Controller gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// The proportional gain.
    pub kp: Number,
    /// The derivative gain.
    pub kd: Number,
    /// The integral gain.
    pub ki: Number,
    /// The `gains` item.
    pub span: Span,
}

/// Initial state.
#[derive(Clone, Debug, PartialEq)]
pub struct Initial {
    /// One value per factor, in factor order.
    pub config: Vec<InitialValue>,
    /// Frame velocities, length `n`.
    pub velocity: Vec<f64>,
}

/// The initial value of one factor.
#[derive(Clone, Debug, PartialEq)]
pub enum InitialValue {
    /// The value of an `R` or `S1` factor.
    Scalar(f64),
    /// The configuration slots of a group factor (`SO3`: the rotation row-major; `SE2`:
    /// `(x, y, θ)`; `SE3`: the rotation row-major, then the position), see
    /// [`crate::factors::KindDesc::slots`].
    Group(Vec<f64>),
}

/// The reference configuration `g_r(t)`, one value per factor, as expressions of [`Expr::Time`]
/// and the parameters (never of the configuration or velocities).
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// One value per factor, in factor order; factors the item does not set are at the identity.
    pub config: Vec<ReferenceValue>,
    /// The `reference` item.
    pub span: Span,
}

/// The reference value of one factor.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceValue {
    /// The value of an `R` or `S1` factor (`Num(0)` when unset).
    Scalar(Expr),
    /// The arguments of a group factor's form (`rotvec(a, b, c)`, `se2(x, y, theta)`, …, see
    /// [`crate::factors::KindDesc::form`]); all zero (the identity) when unset. Kept as the
    /// form's arguments rather than matrix slots so that the model can build `g_r` and its
    /// derivatives without the removable singularity of `sin|w|/|w|` at `w = 0`.
    Form(Vec<Expr>),
}

/// A resolved expression: names are indices into the [`System`]'s tables, `let`s are inlined
/// (each inside an [`Expr::Let`] that names it).
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// An exact number.
    Num(Number),
    /// The scalar coordinate of factor `.0` (an `R` or `S1` factor).
    Coord(usize),
    /// Entry `[i][j]` of the matrix of factor `factor` (a matrix kind: `SO3`, `SE2`, `SE3`),
    /// written in its slots by [`crate::factors::KindDesc::entry`].
    Entry {
        /// The factor (index into [`System::factors`]).
        factor: usize,
        /// The row.
        i: u8,
        /// The column.
        j: u8,
    },
    /// Frame velocity `.0` (index into the whole frame).
    Vel(usize),
    /// Parameter `.0` (index into [`System::params`]).
    Param(usize),
    /// `-e`.
    Neg(Box<Expr>),
    /// `a OP b`.
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// A function of one argument.
    Call(Func, Box<Expr>),
    /// Time derivative along the frame: `Σ_a X_a(e)·v_a`.
    Dot(Box<Expr>),
    /// The time `t`; only in [`Reference`] values.
    Time,
    /// A `let`'s value: index into [`System::lets`], with its body inlined. Evaluating it is
    /// evaluating the body; the index keeps the spec's structure (`p1x = p0x - d*cos(th1)`
    /// refers to `p0x`, not to a copy of its expansion) for the geometry layer, which computes
    /// quantities along such chains by recursion instead of multiplying them out. The body is
    /// shared, never copied: a chain of `let`s that each use the previous two is a DAG of
    /// linear size, and walks over it memoise by the index ([`Expr::any_node`]).
    Let(usize, std::sync::Arc<Expr>),
}

impl Expr {
    /// The expression under any [`Expr::Let`] wrappers (a `let` of a `let` of `2` is `2`).
    pub fn without_lets(&self) -> &Expr {
        match self {
            Expr::Let(_, body) => body.without_lets(),
            e => e,
        }
    }

    /// Whether `f` holds at a node of `e`, every `let` body looked into once (a walk of the
    /// DAG, not of the tree it stands for, which can be exponentially larger).
    pub fn any_node(&self, f: &impl Fn(&Expr) -> bool) -> bool {
        fn walk(e: &Expr, f: &impl Fn(&Expr) -> bool, seen: &mut Vec<bool>) -> bool {
            if f(e) {
                return true;
            }
            match e {
                Expr::Let(k, body) => {
                    if seen.len() <= *k {
                        seen.resize(k + 1, false);
                    }
                    if std::mem::replace(&mut seen[*k], true) {
                        return false; // already looked into: it holds nowhere there
                    }
                    walk(body, f, seen)
                }
                Expr::Neg(a) | Expr::Call(_, a) | Expr::Dot(a) => walk(a, f, seen),
                Expr::Binary(_, a, b) => walk(a, f, seen) || walk(b, f, seen),
                _ => false,
            }
        }
        walk(self, f, &mut Vec::new())
    }

    /// The expression with every [`Expr::Let`] replaced by its body (a tree: exponentially
    /// larger than the expression for a chain of `let`s that each use the previous two).
    pub fn inlined(&self) -> Expr {
        match self {
            Expr::Let(_, body) => body.inlined(),
            Expr::Neg(a) => Expr::Neg(Box::new(a.inlined())),
            Expr::Call(f, a) => Expr::Call(*f, Box::new(a.inlined())),
            Expr::Dot(a) => Expr::Dot(Box::new(a.inlined())),
            Expr::Binary(op, a, b) => {
                Expr::Binary(*op, Box::new(a.inlined()), Box::new(b.inlined()))
            }
            leaf => leaf.clone(),
        }
    }
}

/// A `let` item: its name, where it is defined (its value is in each [`Expr::Let`] that uses it).
#[derive(Clone, Debug, PartialEq)]
pub struct Let {
    /// The `let`'s name.
    pub name: String,
    /// Where it is defined.
    pub span: Span,
}

/// The binary operators of expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
    /// `^` (an integer or rational exponent).
    Pow,
}

/// The elementary functions of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `tan`.
    Tan,
    /// `exp`.
    Exp,
    /// `ln` (natural logarithm).
    Ln,
    /// `sqrt`.
    Sqrt,
    /// `atan`.
    Atan,
}

impl System {
    /// Dimension `n` of the configuration space (length of the frame).
    pub fn dim(&self) -> usize {
        self.factors.iter().map(|f| f.kind.frame_dim()).sum()
    }

    /// Number `m` of constraint one-forms.
    pub fn constraint_count(&self) -> usize {
        self.constraints.len()
    }

    /// The state's layout: each slot of the configuration array `q` and of the frame velocity
    /// array `v` by index, name and meaning, from the factor descriptions (what generated code
    /// documents and `nhpid check` prints).
    pub fn slot_layout(&self) -> SlotLayout {
        let mut q = Vec::new();
        let mut v = Vec::new();
        for f in &self.factors {
            let d = f.kind.desc();
            let decl = format!("`{}: {}`", f.name, d.keyword());
            for slot in d.slots() {
                q.push(LayoutSlot {
                    name: format!("{}{}", f.name, slot.suffix),
                    meaning: format!("{}, {decl}", d.slot_role()),
                });
            }
            for (a, name) in f.velocities.iter().enumerate() {
                v.push(LayoutSlot {
                    name: name.clone(),
                    meaning: format!("{}, {decl}", d.frame_role(a)),
                });
            }
        }
        let inputs = self
            .inputs
            .iter()
            .map(|i| LayoutSlot {
                name: i.name.clone(),
                meaning: match &i.limit {
                    Some(l) => format!("actuator command, |u| ≤ {}", l.value),
                    None => "actuator command".into(),
                },
            })
            .collect();
        SlotLayout { q, v, inputs }
    }

    /// Frame velocity names in frame order.
    pub fn frame_names(&self) -> Vec<&str> {
        self.factors
            .iter()
            .flat_map(|f| f.velocities.iter().map(String::as_str))
            .collect()
    }
}
