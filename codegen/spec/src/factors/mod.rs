//! Factor kinds: one description per kind of configuration-space factor, which every layer reads.
//!
//! A kind is a [`FactorKind`] variant and one implementation of [`KindDesc`] in its own file
//! (`scalar.rs` for `R` and `S1`, `so3.rs`, `se2.rs`, `se3.rs`). The descriptor says everything the
//! spec and the model need: the keyword and how frame velocities are named, how the configuration
//! is stored (its *slots*, in the runtime's layout order) and how it appears in expressions (a
//! scalar `NAME`, or entries `NAME[i,j]` of a matrix written in the slots), the frame (the action
//! of each left-invariant field `X_a` on the slots, and the structure constants), the initial-value
//! form (`rotvec(…)`, `se2(…)`, `se3(…)`), and how the numeric checks sample it. The runtime has its
//! own descriptor per kind (group operations, outputs), keyed by the same keyword; the steps to add
//! a kind are in `docs/adding-a-factor.md`.

mod scalar;
mod se2;
mod se3;
mod so3;

pub use so3::{hat_unit, rotvec};

/// The kinds of factor the language knows; [`FactorKind::desc`] gives each one's description.
/// The variant's name is its keyword.
///
/// The runtime has its own `nhpid_runtime::FactorKind` with the same variants, on purpose: the
/// runtime (what generated code depends on) never depends on the generator, this crate (the
/// parser) has no reason to pull in the runtime's nalgebra and serde, and no crate both depend
/// on exists to hold one definition. Each side describes the kind for its own work (here the
/// syntax and symbols, there the numerics); they meet only by keyword
/// (`nhpid::interp::runtime_kind`), and `tests/analysis/factor_groups.rs` fails if the two
/// drift apart (variants, names, order, slots, frame velocities, identity).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FactorKind {
    /// The real line: a scalar coordinate, frame `∂/∂s`.
    R,
    /// The circle: a scalar angle, frame `∂/∂θ`; its symbol is an angle (trig atoms apply).
    S1,
    /// The rotation group: a 3×3 rotation matrix, body frame `X_a(Q) = Q·hat(e_a)`.
    SO3,
    /// Planar rigid motions `[[cos θ, −sin θ, x], [sin θ, cos θ, y], [0, 0, 1]]`, stored as
    /// `(x, y, θ)`, body frame `(vx, vy, w)`.
    SE2,
    /// Rigid motions in space `[[R, p], [0, 1]]`, stored as `R` (row-major) then `p`, body frame
    /// `(ω, v)`.
    SE3,
}

/// Every kind, in the order the docs list them.
pub const KINDS: &[FactorKind] = &[
    FactorKind::R,
    FactorKind::S1,
    FactorKind::SO3,
    FactorKind::SE2,
    FactorKind::SE3,
];

impl FactorKind {
    /// The kind's description (the one place that matches on the kind).
    pub fn desc(self) -> &'static dyn KindDesc {
        match self {
            FactorKind::R => &scalar::Real,
            FactorKind::S1 => &scalar::Circle,
            FactorKind::SO3 => &so3::So3,
            FactorKind::SE2 => &se2::Se2,
            FactorKind::SE3 => &se3::Se3,
        }
    }

    /// The keyword after the colon (`SO3`).
    pub fn keyword(self) -> &'static str {
        self.desc().keyword()
    }

    /// Number of frame velocities this factor contributes.
    pub fn frame_dim(self) -> usize {
        match self.desc().velocities() {
            VelocityNames::Prefixed => 1,
            VelocityNames::Listed(k) => k,
        }
    }

    /// Number of configuration slots (the runtime's `config_len`).
    pub fn config_len(self) -> usize {
        self.desc().slots().len()
    }

    /// The kind of a keyword.
    pub fn from_keyword(keyword: &str) -> Option<FactorKind> {
        KINDS.iter().copied().find(|k| k.keyword() == keyword)
    }

    /// The kind whose initial-value form is called `name` (`rotvec` → `SO3`).
    pub fn from_form(name: &str) -> Option<FactorKind> {
        KINDS
            .iter()
            .copied()
            .find(|k| k.desc().form().is_some_and(|f| f.name == name))
    }

    /// An example declaration, for help texts (`Q: SO3(w0, w1, w2)`).
    pub fn example(self, name: &str) -> String {
        let d = self.desc();
        match d.velocities() {
            VelocityNames::Prefixed => format!("{name}: {}", d.keyword()),
            VelocityNames::Listed(_) => {
                format!(
                    "{name}: {}({})",
                    d.keyword(),
                    d.velocity_example().join(", ")
                )
            }
        }
    }
}

/// How a factor's configuration appears in expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymbolKind {
    /// The factor's name is a scalar (`x`, `theta`), its only slot.
    Scalar,
    /// The factor's name is a `dim × dim` matrix, used through entries `NAME[i,j]` (0-based).
    Matrix {
        /// The matrix's size: 3 for `SO3` and `SE2` (homogeneous), 4 for `SE3`.
        dim: u8,
    },
}

/// How a factor's frame velocities are named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocityNames {
    /// One velocity, named `d` + the factor's name (`dx`); no parentheses allowed.
    Prefixed,
    /// The user lists exactly this many names in parentheses (`SO3(w0, w1, w2)`).
    Listed(usize),
}

/// What a configuration slot holds, which decides its symbol's kind in the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotKind {
    /// A position-like real coordinate.
    Coordinate,
    /// An angle: functions of it are 2π-periodic (trig atoms apply; the runtime wraps it).
    Angle,
    /// An entry of a rotation matrix.
    RotationEntry,
}

/// One configuration slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    /// Appended to the factor's name for the slot's symbol (`[0,1]` → `Q:Q[0,1]`, `.x` → `q:P.x`).
    pub suffix: &'static str,
    /// Appended to the factor's name for a generated local (`01` → `q01`, `_x` → `p_x`).
    pub local: &'static str,
    /// Which kind of symbol the model gives the slot.
    pub kind: SlotKind,
}

/// `coef · atom`: a term of a matrix entry or of a frame field's action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Term {
    /// The integer coefficient.
    pub coef: i64,
    /// What it multiplies.
    pub atom: Atom,
}

/// The function of the slots a [`Term`] scales.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Atom {
    /// The constant 1.
    One,
    /// The slot itself.
    Slot(usize),
    /// `cos` of the slot (an angle).
    Cos(usize),
    /// `sin` of the slot (an angle).
    Sin(usize),
}

impl Term {
    /// `coef · atom` (`const`, for the kinds' static tables).
    pub const fn new(coef: i64, atom: Atom) -> Term {
        Term { coef, atom }
    }

    /// The constant `c`.
    pub const fn constant(c: i64) -> Term {
        Term::new(c, Atom::One)
    }

    /// Slot `k` itself.
    pub const fn slot(k: usize) -> Term {
        Term::new(1, Atom::Slot(k))
    }

    /// The value at slot values `s`.
    pub fn eval(&self, s: &[f64]) -> f64 {
        let x = |k: usize| s.get(k).copied().unwrap_or(f64::NAN);
        self.coef as f64
            * match self.atom {
                Atom::One => 1.0,
                Atom::Slot(k) => x(k),
                Atom::Cos(k) => x(k).cos(),
                Atom::Sin(k) => x(k).sin(),
            }
    }

    /// The time derivative, given the slots' rates `ds`.
    pub fn rate(&self, s: &[f64], ds: &[f64]) -> f64 {
        let x = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(f64::NAN);
        self.coef as f64
            * match self.atom {
                Atom::One => 0.0,
                Atom::Slot(k) => x(ds, k),
                Atom::Cos(k) => -x(s, k).sin() * x(ds, k),
                Atom::Sin(k) => x(s, k).cos() * x(ds, k),
            }
    }
}

/// The action of one frame field on the slots: `X_a(slot) = Σ terms`, slots not listed are fixed.
pub type Field = Vec<(usize, Vec<Term>)>;

/// The initial-value form of a non-scalar kind (`rotvec(a, b, c)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Form {
    /// The function's name in the language (`rotvec`).
    pub name: &'static str,
    /// The arguments' names, for help texts and the docs.
    pub args: &'static [&'static str],
    /// An example call.
    pub example: &'static str,
    /// What it means, for help texts.
    pub meaning: &'static str,
    /// What the factor's value is called in messages (`rotation`).
    pub noun: &'static str,
    /// The factor name the docs use for this kind (`Q`).
    pub var: &'static str,
}

/// The description of one factor kind (see the module docs).
pub trait KindDesc: Sync {
    /// The keyword after the colon (`SE2`).
    fn keyword(&self) -> &'static str;
    /// What the factor is, for the docs and for diagnostics.
    fn description(&self) -> &'static str;
    /// How its frame velocities are named.
    fn velocities(&self) -> VelocityNames;
    /// What frame velocity `a` is physically (`"coordinate rate"`, `"body angular velocity
    /// about body axis 0"`): the layout tables of generated code and `nhpid check` print it.
    fn frame_role(&self, a: usize) -> &'static str;
    /// What the configuration slots hold, in a few words (`"rotation matrix, row-major"`).
    fn slot_role(&self) -> &'static str;
    /// Example velocity names for help texts (`vx, vy, w`); empty for prefixed kinds.
    fn velocity_example(&self) -> &'static [&'static str] {
        &[]
    }
    /// How the configuration appears in expressions.
    fn symbol(&self) -> SymbolKind;
    /// The configuration slots, in the runtime's layout order.
    fn slots(&self) -> &'static [Slot];
    /// Entry `[i][j]` of the matrix (matrix kinds; indices are checked by the checker).
    fn entry(&self, i: usize, j: usize) -> Term {
        let _ = (i, j);
        Term::slot(0)
    }
    /// The initial-value form; `None` for scalars (a number).
    fn form(&self) -> Option<Form> {
        None
    }
    /// The slots of `form(args…)` (`args.len()` is the form's arity).
    fn form_slots(&self, args: &[f64]) -> Vec<f64> {
        args.to_vec()
    }
    /// The slots of the identity (the default initial value).
    fn identity(&self) -> Vec<f64>;
    /// A sample configuration for the numeric checks, from `uniform(lo, hi)` draws.
    fn sample(&self, uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64>;
    /// The action of frame field `a` (`0..frame_dim`) on the slots.
    fn field(&self, a: usize) -> Field;
    /// Structure constants `(a, b, l, c^l_ab)` for `a < b`, local indices (`[X_a, X_b] = Σ c X_l`).
    fn structure(&self) -> &'static [(usize, usize, usize, i64)] {
        &[]
    }
}

/// Every kind's description, in the order the docs list them.
pub fn all() -> impl Iterator<Item = &'static dyn KindDesc> {
    KINDS.iter().map(|k| k.desc())
}

/// The kind of a keyword (the checker's lookup).
pub fn lookup(keyword: &str) -> Option<FactorKind> {
    FactorKind::from_keyword(keyword)
}

/// The entries of a `d × d` matrix kind in slot values `s`, row-major.
pub fn matrix(kind: FactorKind, s: &[f64]) -> Vec<f64> {
    let d = kind.desc();
    let SymbolKind::Matrix { dim } = d.symbol() else {
        return s.to_vec();
    };
    let n = dim as usize;
    (0..n * n).map(|k| d.entry(k / n, k % n).eval(s)).collect()
}

/// The rates of the slots at `s` moving with frame velocities `v` (the kind's frame dimension):
/// `ṡ_k = Σ_a v_a X_a(s_k)`.
pub fn slot_rates(kind: FactorKind, s: &[f64], v: &[f64]) -> Vec<f64> {
    let d = kind.desc();
    let mut out = vec![0.0; d.slots().len()];
    for (a, va) in v.iter().enumerate().take(kind.frame_dim()) {
        for (k, terms) in d.field(a) {
            out[k] += va * terms.iter().map(|t| t.eval(s)).sum::<f64>();
        }
    }
    out
}
