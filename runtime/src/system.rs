//! The contract between a closed-loop system and the integrators.
//!
//! Both kinds of system implement [`System`]: the code that `nhpid generate` / `nhpid::system!`
//! emits for one spec (fixed sizes, no allocation on the right-hand-side path), and the
//! tape-backed interpreter that runs any spec without a compile step. Every integrator, diagnostic
//! and output format is written once, against this trait.
//!
//! # State layout
//!
//! A configuration `q` is a flat slice laid out by [`Layout`]: each factor's slots in turn
//! ([`KindOps::config_len`]): one for a scalar (`R`, `S1`), nine (row-major) for a rotation
//! (`SO3`), `(x, y, θ)` for `SE2`, the rotation then the position (twelve) for `SE3`. Velocities `v` and the
//! integral error `z` are frame components, length [`Layout::dim`]; the configuration moves by
//! `q̇ = Σ_a v_a X_a(q)`, i.e. scalars by `ṡ = v_a` and rotations by `Q̇ = Q·hat(ω)` ([`KindOps::config_rate`]).

use thiserror::Error;

pub use crate::factor::KindOps;

/// The kind of one factor of the configuration space, as the runtime sees it; its operations
/// are [`FactorKind::ops`]. The variants are named by the spec keywords.
///
/// The spec crate has its own `FactorKind` with the same variants (its syntax and symbols; this
/// one holds the numerics): the runtime never depends on the generator, and no crate both
/// depend on exists to hold one definition. `tests/analysis/factor_groups.rs` fails if the two
/// drift apart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum FactorKind {
    /// A real coordinate: one config slot, one frame velocity, additive update.
    R,
    /// An angle: one config slot, one frame velocity, additive update, reduced to `[-π, π)`.
    S1,
    /// A rotation matrix: nine config slots, three body rates, update `Q ← Q·exp(hat(h·ω))`.
    SO3,
    /// A planar rigid motion: slots `(x, y, θ)`, body velocities `(vx, vy, w)`.
    SE2,
    /// A rigid motion in space: slots `R` (row-major) then `p`, body velocities `(ω, v)`.
    SE3,
}

/// Every kind.
pub const KINDS: &[FactorKind] = &[
    FactorKind::R,
    FactorKind::S1,
    FactorKind::SO3,
    FactorKind::SE2,
    FactorKind::SE3,
];

impl FactorKind {
    /// The kind's operations (the one place that matches on the kind).
    pub fn ops(self) -> &'static dyn KindOps {
        match self {
            FactorKind::R => &crate::factor::Real,
            FactorKind::S1 => &crate::factor::Circle,
            FactorKind::SO3 => &crate::so3::So3,
            FactorKind::SE2 => &crate::se2::Se2,
            FactorKind::SE3 => &crate::se3::Se3,
        }
    }

    /// The kind of a spec keyword (`SO3`).
    pub fn from_keyword(keyword: &str) -> Option<FactorKind> {
        KINDS.iter().copied().find(|k| k.ops().keyword() == keyword)
    }

    /// Number of configuration slots.
    pub fn config_len(self) -> usize {
        self.ops().config_len()
    }

    /// Number of frame velocities.
    pub fn frame_dim(self) -> usize {
        self.ops().frame_dim()
    }

    /// Whether the factor is a vector space (so plain Runge–Kutta methods apply to it).
    pub fn is_vector_space(self) -> bool {
        self.ops().is_vector_space()
    }
}

/// One factor: its name (`x`, `theta`, `Q`), kind and frame velocity names.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FactorLayout {
    /// The coordinate or group-element name.
    pub name: String,
    /// Its kind, which decides its slots, retraction and outputs.
    pub kind: FactorKind,
    /// Its frame velocities' names, in frame order.
    pub velocities: Vec<String>,
}

/// The shape of a system's state: factors in frame order and the number of constraints.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(from = "LayoutFields")]
pub struct Layout {
    factors: Vec<FactorLayout>,
    constraints: usize,
    dim: usize,
    config_len: usize,
    /// Where each factor sits, computed once: the integrators walk this every stage, and asking
    /// each kind for its sizes there cost the unicycle's `lie4` step more than half its time.
    #[serde(skip_serializing)]
    spans: Vec<FactorSpan>,
}

/// The serialised fields of a [`Layout`] (the spans are recomputed on reading).
#[derive(serde::Deserialize)]
struct LayoutFields {
    factors: Vec<FactorLayout>,
    constraints: usize,
}

impl From<LayoutFields> for Layout {
    fn from(f: LayoutFields) -> Layout {
        Layout::new(f.factors, f.constraints)
    }
}

/// Where one factor sits in `q` and in the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FactorSpan {
    /// The factor's kind.
    pub kind: FactorKind,
    /// First configuration slot and number of slots.
    pub config: usize,
    /// Its number of configuration slots.
    pub config_len: usize,
    /// First frame velocity and number of them.
    pub frame: usize,
    /// Its number of frame velocities.
    pub frame_dim: usize,
    /// A vector space whose slots are its frame coordinates (`R`, `S1`): the retraction is
    /// `q += h·ξ` and `q̇ = v`, done inline without asking the kind.
    pub additive: bool,
    /// Whether it has angle slots to reduce ([`KindOps::has_angles`]).
    pub angles: bool,
}

impl Layout {
    /// A layout from its factors (in frame order) and the number `m` of constraint one-forms.
    pub fn new(factors: Vec<FactorLayout>, constraints: usize) -> Self {
        let (mut c, mut o) = (0, 0);
        let spans: Vec<FactorSpan> = factors
            .iter()
            .map(|f| {
                let ops = f.kind.ops();
                let s = FactorSpan {
                    kind: f.kind,
                    config: c,
                    config_len: ops.config_len(),
                    frame: o,
                    frame_dim: ops.frame_dim(),
                    additive: ops.is_vector_space() && ops.config_len() == ops.frame_dim(),
                    angles: ops.has_angles(),
                };
                c += s.config_len;
                o += s.frame_dim;
                s
            })
            .collect();
        Layout {
            factors,
            constraints,
            dim: o,
            config_len: c,
            spans,
        }
    }

    /// Where each factor sits, in frame order.
    pub fn spans(&self) -> &[FactorSpan] {
        &self.spans
    }

    /// The factors, in frame order.
    pub fn factors(&self) -> &[FactorLayout] {
        &self.factors
    }

    /// Dimension `n` of the configuration space (length of `v` and `z`).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number `m` of constraint one-forms.
    pub fn constraints(&self) -> usize {
        self.constraints
    }

    /// Length of the flat configuration slice.
    pub fn config_len(&self) -> usize {
        self.config_len
    }

    /// Offsets `(config_offset, frame_offset)` of each factor, in order.
    pub fn offsets(&self) -> impl Iterator<Item = (usize, usize, &FactorLayout)> + '_ {
        self.spans
            .iter()
            .zip(&self.factors)
            .map(|(s, f)| (s.config, s.frame, f))
    }

    /// Frame velocity names in frame order.
    pub fn frame_names(&self) -> Vec<&str> {
        self.factors
            .iter()
            .flat_map(|f| f.velocities.iter().map(String::as_str))
            .collect()
    }

    /// Whether every factor is a vector space.
    pub fn is_vector_space(&self) -> bool {
        self.factors.iter().all(|f| f.kind.is_vector_space())
    }
}

/// What a system can fail with at one state. Integrators wrap it with the time and the state.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SystemError {
    /// The KKT matrix `[[G, Aᵀ], [A, 0]]` (or the metric, where a block needs `G⁻¹`) is singular.
    #[error(
        "singular {what} matrix (metric not positive definite on D, or constraints rank deficient)"
    )]
    Singular {
        /// Which matrix (`"KKT"`, `"metric"`, the block's name).
        what: &'static str,
    },
    /// A right-hand side evaluated to NaN or infinity.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which result.
        what: &'static str,
    },
    /// `set_param` was given a name the system does not have.
    #[error("unknown parameter `{name}`; the system has: {known}")]
    UnknownParam {
        /// The name given.
        name: String,
        /// The names the system has, comma-separated (for the message).
        known: String,
    },
    /// A state slice (`q`, `v`, `z`) of the wrong length for this system.
    #[error("state slice of length {got}, expected {expected}")]
    Shape {
        /// The system's length.
        expected: usize,
        /// The slice's.
        got: usize,
    },
    /// `set_param` named a parameter the generated code holds as a constant (generated with
    /// `option parameters = fixed;` or `nhpid generate --fixed-params`).
    #[error(
        "parameter `{name}` is fixed in this system: it was generated with its parameters as constants (`option parameters = fixed;` or `--fixed-params`); generate it without them to change `{name}`"
    )]
    FixedParam {
        /// The parameter's name.
        name: String,
    },
}

/// Quantities observed at one state, for diagnostics and output.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Observation {
    /// The Morse function `V(q)`.
    pub morse: f64,
    /// Kinetic energy `½⟨v, v⟩`.
    pub kinetic_energy: f64,
    /// The control covector `γ` of the PID law, frame components.
    pub control: Vec<f64>,
    /// `|A(q) v|`.
    pub constraint_residual: f64,
    /// `|A(q) z|`.
    pub integral_residual: f64,
}

/// Constants `α, β, γ, σ` of the paper's Lyapunov function `W` (eq. `Wdef`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LyapunovConstants {
    /// The weight of the cross term `⟨P_D grad V, v⟩`.
    pub alpha: f64,
    /// The weight of the cross term `⟨z, v⟩`.
    pub beta: f64,
    /// The weight of the integral error's energy `½⟨z, z⟩`.
    pub gamma: f64,
    /// The weight of the cross term `⟨P_D grad V, z⟩`.
    pub sigma: f64,
}

/// A closed-loop geometric PID system: plant, constraint forces, PID law and integral dynamics.
pub trait System {
    /// A short name for output (`"system"` in JSON), e.g. the spec's system name.
    ///
    /// Provided: `"system"`. Generated code overrides it with the spec's name.
    fn name(&self) -> &str {
        "system"
    }

    /// The shape of the state.
    fn layout(&self) -> &Layout;

    /// Parameter names and current values: the spec's `param`s, then `kp`, `kd`, `ki`.
    fn params(&self) -> Vec<(String, f64)>;

    /// Set a parameter or gain by name.
    fn set_param(&mut self, name: &str, value: f64) -> Result<(), SystemError>;

    /// Current constant disturbance covector on the plant (frame components, length `n`).
    fn disturbance(&self) -> Vec<f64>;

    /// Set one component of the constant disturbance covector.
    fn set_disturbance(&mut self, frame_index: usize, value: f64);

    /// The closed-loop right-hand side: `v̇` (plant under the PID law plus constraint force) and
    /// `ż` (integral error dynamics, eq. `interrorcons`), both frame components. On `Err` the
    /// contents of `v_dot` and `z_dot` are unspecified.
    fn rhs(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError>;

    /// Diagnostics at one state.
    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError>;

    /// The paper's Lyapunov function `W` (eq. `Wdef`) at one state.
    fn lyapunov(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError>;

    /// `A(q) w` for a frame vector `w`, length `m` (admissibility checks).
    fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]);

    /// The plant's potential energy `U(q)` (0 for a system without `potential`; systems with one
    /// override this, so energies in outputs are total energies).
    fn potential_energy(&self, _q: &[f64]) -> Result<f64, SystemError> {
        Ok(0.0)
    }

    /// The actuator commands `u` the controller applies at a state (empty without `input`
    /// items: the control is the force covector itself).
    fn actuator_commands(
        &self,
        _q: &[f64],
        _v: &[f64],
        _z: &[f64],
    ) -> Result<Vec<f64>, SystemError> {
        Ok(Vec::new())
    }

    /// The reference configuration `g_r(t)` of a tracking system (a spec with a `reference`
    /// item), in the state's configuration layout; `None` for a regulating system, whose
    /// closed loop does not depend on time.
    ///
    /// Provided: `None`. A tracking system overrides it together with the `*_at` methods below,
    /// and its time-free methods (`rhs`, `observe`, …) are those at `t = 0`.
    fn reference(&self, _t: f64) -> Option<Result<Vec<f64>, SystemError>> {
        None
    }

    /// [`System::rhs`] at time `t` (the integrators call this one). Provided: `rhs`.
    fn rhs_at(
        &self,
        _t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        self.rhs(q, v, z, v_dot, z_dot)
    }

    /// [`System::observe`] at time `t` (`V` is then `V(E)`, the Morse function at the tracking
    /// error). Provided: `observe`.
    fn observe_at(
        &self,
        _t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Observation, SystemError> {
        self.observe(q, v, z)
    }

    /// [`System::lyapunov`] at time `t`. Provided: `lyapunov`.
    fn lyapunov_at(
        &self,
        _t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        self.lyapunov(q, v, z, c)
    }

    /// [`System::actuator_commands`] at time `t`. Provided: `actuator_commands`.
    fn actuator_commands_at(
        &self,
        _t: f64,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Vec<f64>, SystemError> {
        self.actuator_commands(q, v, z)
    }
}
