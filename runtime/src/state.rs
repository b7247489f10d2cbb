//! The closed-loop state `(q, v, z)` on the product manifold, and its two ways of moving:
//! the retraction (exact on every factor) and the embedding derivative (`q̇` in the flat slots).

use std::fmt;

use nalgebra::Matrix3;

use crate::so3;
use crate::system::{FactorKind, Layout};

/// A point of the closed-loop state space: configuration `q` (flat, laid out by [`Layout`]:
/// one slot per scalar factor, nine row-major slots per `SO3` factor), frame velocity `v` and
/// integral error `z` (frame components, length [`Layout::dim`]).
///
/// ```
/// use nhpid_runtime::{State, reference::HandUnicycle, System};
/// let sys = HandUnicycle::default();
/// let s = State::zeros(sys.layout()).with_scalar(sys.layout(), "x", 1.0).unwrap();
/// assert_eq!(s.q, vec![1.0, 0.0, 0.0]);
/// ```
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// The configuration, in the layout's slots (a rotation as nine row-major entries).
    pub q: Vec<f64>,
    /// The frame velocities.
    pub v: Vec<f64>,
    /// The integral error, frame components like `v`.
    pub z: Vec<f64>,
}

impl State {
    /// The state at the identity of every factor (scalars 0, rotations `I`), at rest, `z = 0`.
    pub fn zeros(layout: &Layout) -> Self {
        let mut q = vec![0.0; layout.config_len()];
        for (c, _, f) in layout.offsets() {
            f.kind.ops().identity(&mut q[c..c + f.kind.config_len()]);
        }
        State {
            q,
            v: vec![0.0; layout.dim()],
            z: vec![0.0; layout.dim()],
        }
    }

    /// A state from its three parts; `None` if a length does not match the layout.
    pub fn try_new(layout: &Layout, q: Vec<f64>, v: Vec<f64>, z: Vec<f64>) -> Option<Self> {
        (q.len() == layout.config_len() && v.len() == layout.dim() && z.len() == layout.dim())
            .then_some(State { q, v, z })
    }

    /// Set the scalar factor `name`; `None` if there is no scalar factor of that name.
    pub fn with_scalar(mut self, layout: &Layout, name: &str, value: f64) -> Option<Self> {
        let (c, _, _) = find(layout, name, false)?;
        self.q[c] = value;
        Some(self)
    }

    /// Set the rotation factor `name`; `None` if there is no `SO3` factor of that name.
    pub fn with_rotation(mut self, layout: &Layout, name: &str, r: &Matrix3<f64>) -> Option<Self> {
        let (c, _, _) = find(layout, name, true)?;
        so3::write_row_major(r, &mut self.q[c..]);
        Some(self)
    }

    /// Set the slots of the factor `name` (any kind: `(x, y, θ)` for `SE2`, …); `None` if there
    /// is no such factor or the length does not match.
    pub fn with_slots(mut self, layout: &Layout, name: &str, slots: &[f64]) -> Option<Self> {
        let (c, _, f) = layout.offsets().find(|(_, _, f)| f.name == name)?;
        (slots.len() == f.kind.config_len()).then(|| {
            self.q[c..c + slots.len()].copy_from_slice(slots);
            self
        })
    }

    /// The slots of the factor `name`.
    pub fn slots(&self, layout: &Layout, name: &str) -> Option<&[f64]> {
        let (c, _, f) = layout.offsets().find(|(_, _, f)| f.name == name)?;
        Some(&self.q[c..c + f.kind.config_len()])
    }

    /// Set the frame velocity `v`; `None` on a length mismatch.
    pub fn with_velocity(mut self, v: &[f64]) -> Option<Self> {
        (v.len() == self.v.len()).then(|| {
            self.v.copy_from_slice(v);
            self
        })
    }

    /// The value of the scalar factor `name`.
    pub fn scalar(&self, layout: &Layout, name: &str) -> Option<f64> {
        find(layout, name, false).map(|(c, _, _)| self.q[c])
    }

    /// The rotation factor `name`.
    pub fn rotation(&self, layout: &Layout, name: &str) -> Option<Matrix3<f64>> {
        find(layout, name, true).map(|(c, _, _)| so3::from_row_slice(&self.q[c..]))
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.q
            .iter()
            .chain(&self.v)
            .chain(&self.z)
            .all(|x| x.is_finite())
    }

    /// The largest distance of a factor from its group: `|QᵀQ − I|_F` over the rotation blocks of
    /// `SO3` and `SE3` factors (0 without them; `SE2` is stored on the group exactly, and the
    /// homogeneous row of `SE3` is not stored).
    pub fn orthogonality_error(&self, layout: &Layout) -> f64 {
        layout
            .offsets()
            .map(|(c, _, f)| {
                f.kind
                    .ops()
                    .group_error(&self.q[c..c + f.kind.config_len()])
            })
            .fold(0.0, f64::max)
    }
}

/// `(config offset, frame offset, kind)` of the factor `name` of the wanted kind.
fn find(layout: &Layout, name: &str, rotation: bool) -> Option<(usize, usize, FactorKind)> {
    layout
        .offsets()
        .find(|(_, _, f)| {
            let is = if rotation {
                f.kind == FactorKind::SO3
            } else {
                f.kind.config_len() == 1
            };
            f.name == name && is
        })
        .map(|(c, o, f)| (c, o, f.kind))
}

/// A number with 6 significant digits, positional when moderate, scientific otherwise.
fn g6(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    if (1e-4..1e6).contains(&a) {
        let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

/// Compact, one-line: `q=[…] v=[…] z=[…]`, each number with 6 significant digits
/// (`q=[1, -0.1, 0.6] v=[1.5e-7, …]`).
impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |f: &mut fmt::Formatter<'_>, name: &str, xs: &[f64]| {
            write!(f, "{name}=[")?;
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    f.write_str(", ")?;
                }
                f.write_str(&g6(*x))?;
            }
            f.write_str("]")
        };
        list(f, "q", &self.q)?;
        list(f, " v", &self.v)?;
        list(f, " z", &self.z)
    }
}

/// Move a configuration along the frame velocity `xi` for time `h` by each factor's retraction:
/// `s ← s + h·ξ` for scalars, `Q ← Q·exp(hat(h·ω))` for rotations (so `Q` stays on SO(3)).
///
/// ```
/// use nhpid_runtime::{retract, reference::HandSphere, so3, System};
/// let sys = HandSphere::default();
/// let mut q = nhpid_runtime::State::zeros(sys.layout()).q;
/// retract(sys.layout(), &mut q, &[0.0, 0.0, 1.0, 2.0, 0.0], 0.5);
/// approx::assert_relative_eq!(so3::from_row_slice(&q), so3::rotvec(0.0, 0.0, 0.5));
/// assert_eq!(q[9], 1.0);
/// ```
pub fn retract(layout: &Layout, q: &mut [f64], xi: &[f64], h: f64) {
    for s in layout.spans() {
        let (c, o) = (s.config, s.frame);
        if s.additive {
            for i in 0..s.frame_dim {
                q[c + i] += h * xi[o + i];
            }
        } else {
            let (q, xi) = (&mut q[c..c + s.config_len], &xi[o..o + s.frame_dim]);
            s.kind.ops().retract(q, xi, h);
        }
    }
}

/// The kinematics in the flat embedding: `q̇ = Σ_a v_a X_a(q)`, i.e. `ṡ = v_a` for scalars and
/// `Q̇ = Q·hat(ω)` (nine slots, row-major) for rotations. Used by the Runge–Kutta methods,
/// which integrate rotations in R⁹.
pub fn config_rate(layout: &Layout, q: &[f64], v: &[f64], q_dot: &mut [f64]) {
    for s in layout.spans() {
        let (c, o, nq) = (s.config, s.frame, s.config_len);
        if s.additive {
            q_dot[c..c + nq].copy_from_slice(&v[o..o + nq]);
        } else {
            let v = &v[o..o + s.frame_dim];
            s.kind
                .ops()
                .config_rate(&q[c..c + nq], v, &mut q_dot[c..c + nq]);
        }
    }
}

/// Reduces each angle (`S1` coordinates, the heading of `SE2`) to `[-π, π)` (exactly: `rem_euclid` is exact in floating point),
/// so an angle never grows until updates fall below its ulp (`θ₀ = 1e15` lost every step).
/// Functions of an `S1` coordinate are 2π-periodic, so the closed loop does not see it.
///
/// ```
/// use nhpid_runtime::{reduce_angles, reference::HandUnicycle, System};
/// let sys = HandUnicycle::default();
/// let mut q = vec![1e15, 0.0, 7.0];
/// reduce_angles(sys.layout(), &mut q);
/// assert_eq!(q[0], 1e15); // x is on R: untouched
/// assert!((q[2] - (7.0 - std::f64::consts::TAU)).abs() < 1e-15);
/// ```
pub fn reduce_angles(layout: &Layout, q: &mut [f64]) {
    for s in layout.spans() {
        if s.angles {
            s.kind
                .ops()
                .reduce(&mut q[s.config..s.config + s.config_len]);
        }
    }
}
