//! Factor kinds as the runtime sees them: one [`KindOps`] implementation per kind, which every
//! integrator, diagnostic and output format asks instead of matching on the kind.
//!
//! A kind's configuration is a run of slots of the flat `q` (see [`crate::system::Layout`]). Its
//! operations: the identity, the retraction `q ← q·exp(h·ξ)` (exact on the group; the Lie
//! integrator's step), the embedding derivative `q̇ = Σ_a v_a X_a(q)` (what the Runge–Kutta
//! methods integrate), the reduction of angles, the distance from the group it reports, and its
//! JSON, CSV and plot forms. The scalar kinds live here; `SO3`, `SE2`, `SE3` in their own
//! modules ([`crate::so3`], [`crate::se2`], [`crate::se3`]). The spec crate describes the same kinds
//! (keyword, symbols, frame); `docs/adding-a-factor.md` lists the steps to add one.

/// The operations of one factor kind on its slots of `q`.
pub trait KindOps: Sync {
    /// The spec keyword (`SE2`).
    fn keyword(&self) -> &'static str;
    /// Number of configuration slots.
    fn config_len(&self) -> usize;
    /// Number of frame velocities.
    fn frame_dim(&self) -> usize;
    /// Whether the factor is a vector space (plain Runge–Kutta methods stay on it exactly, and
    /// the default method is then `dopri5`).
    fn is_vector_space(&self) -> bool {
        false
    }
    /// Write the identity (the origin) into `q` (length [`Self::config_len`]).
    fn identity(&self, q: &mut [f64]);
    /// `q ← q·exp(h·ξ)` with `ξ` the factor's frame velocity.
    fn retract(&self, q: &mut [f64], xi: &[f64], h: f64);
    /// `q̇ = Σ_a v_a X_a(q)` in the slots.
    fn config_rate(&self, q: &[f64], v: &[f64], q_dot: &mut [f64]);
    /// Reduce angle slots to `[-π, π)` (functions of them are 2π-periodic).
    fn reduce(&self, _q: &mut [f64]) {}
    /// Whether [`Self::reduce`] has anything to do.
    fn has_angles(&self) -> bool {
        false
    }
    /// The distance of the slots from the group (`|RᵀR − I|_F` of a rotation block; 0 where the
    /// slots are on the group by construction).
    fn group_error(&self, _q: &[f64]) -> f64 {
        0.0
    }
    /// Whether [`Self::group_error`] can be non-zero (the residual plot then shows it).
    fn can_leave_group(&self) -> bool {
        false
    }
    /// The factor in JSON `q`: `None` for a scalar (the number itself), else the matrix rows.
    fn matrix(&self, _q: &[f64]) -> Option<Vec<Vec<f64>>> {
        None
    }
    /// CSV column names of the factor `name`.
    fn columns(&self, name: &str) -> Vec<String>;
    /// CSV values, one per column.
    fn column_values(&self, q: &[f64]) -> Vec<f64>;
    /// The named series the state plot shows for the factor `name` (one value per series).
    fn plot_series(&self, name: &str, q: &[f64]) -> Vec<(String, f64)>;
    /// The position in the horizontal plane, for the path plot (`SE2`, `SE3`: `(x, y)`).
    fn plane_position(&self, _q: &[f64]) -> Option<(f64, f64)> {
        None
    }
    /// How the analyses sample, compare and print the factor `name`: one [`Axis`] per scalar
    /// slot (`x`; `P.x`, `P.theta`) and per rotation block (`Q`; `P.rot`).
    fn axes(&self, name: &str) -> Vec<Axis>;
    /// The size of the tracking error `E = r⁻¹ q` of the factor `name` against the reference's
    /// slots `r`, as named components in their natural norms: `|q − r|` (`R`), the wrapped angle
    /// `|θ − θ_r|` (`S1`), the rotation angle of `R_rᵀ R` in radians (`SO3`, `name.rot` of the
    /// rigid motions) and the distance `|p − p_r|` (`name.pos`).
    fn tracking_error(&self, name: &str, q: &[f64], r: &[f64]) -> Vec<(String, f64)>;
}

/// The rotation angle of `R_rᵀ R` for two row-major rotation blocks, in `[0, π]` (`atan2` of
/// the skew and symmetric parts, accurate near 0 and π where `acos` of the trace is not).
pub fn rotation_distance(q: &[f64], r: &[f64]) -> f64 {
    let m = crate::so3::from_row_slice(r).transpose() * crate::so3::from_row_slice(q);
    let skew = m - m.transpose();
    let sin = 0.5 * crate::so3::vee(&skew).norm();
    let cos = 0.5 * (m.trace() - 1.0);
    sin.atan2(cos)
}

/// One sampled dimension of a factor, for the analyses (`--box NAME=LO:HI`).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The name `--box` uses.
    pub name: String,
    /// The first slot, relative to the factor's.
    pub offset: usize,
    /// How it is sampled.
    pub shape: AxisShape,
}

/// What an [`Axis`] samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisShape {
    /// One slot, uniform in `[lo, hi]` by default; an angle is compared modulo 2π.
    Scalar {
        /// The default range's lower end.
        lo: f64,
        /// Its upper end.
        hi: f64,
        /// Whether the slot is an angle.
        angle: bool,
    },
    /// Nine slots holding a rotation matrix (row-major): the whole group by default, or a ball of
    /// rotation vectors (`NAME=0:ANGLE`).
    Rotation,
}

impl Axis {
    /// A scalar axis `name` at `offset`.
    pub fn scalar(name: String, offset: usize, lo: f64, hi: f64, angle: bool) -> Axis {
        Axis {
            name,
            offset,
            shape: AxisShape::Scalar { lo, hi, angle },
        }
    }

    /// A position-like axis, `[-2, 2]` by default.
    pub fn position(name: String, offset: usize) -> Axis {
        Axis::scalar(name, offset, -2.0, 2.0, false)
    }

    /// An angle axis, `[-π, π]` by default.
    pub fn angle(name: String, offset: usize) -> Axis {
        use std::f64::consts::PI;
        Axis::scalar(name, offset, -PI, PI, true)
    }

    /// A rotation block at `offset`.
    pub fn rotation(name: String, offset: usize) -> Axis {
        Axis {
            name,
            offset,
            shape: AxisShape::Rotation,
        }
    }
}

/// A real coordinate.
pub(crate) struct Real;
/// An angle.
pub(crate) struct Circle;

macro_rules! scalar_ops {
    ($t:ty, $kw:literal, $reduce:expr, $angles:literal, $axis:path) => {
        impl KindOps for $t {
            fn keyword(&self) -> &'static str {
                $kw
            }
            fn config_len(&self) -> usize {
                1
            }
            fn frame_dim(&self) -> usize {
                1
            }
            fn is_vector_space(&self) -> bool {
                true
            }
            fn identity(&self, q: &mut [f64]) {
                q[0] = 0.0;
            }
            fn retract(&self, q: &mut [f64], xi: &[f64], h: f64) {
                q[0] += h * xi[0];
            }
            fn config_rate(&self, _q: &[f64], v: &[f64], q_dot: &mut [f64]) {
                q_dot[0] = v[0];
            }
            fn reduce(&self, q: &mut [f64]) {
                let f: fn(&mut f64) = $reduce;
                f(&mut q[0]);
            }
            fn has_angles(&self) -> bool {
                $angles
            }
            fn columns(&self, name: &str) -> Vec<String> {
                vec![name.to_string()]
            }
            fn column_values(&self, q: &[f64]) -> Vec<f64> {
                vec![q[0]]
            }
            fn plot_series(&self, name: &str, q: &[f64]) -> Vec<(String, f64)> {
                vec![(name.to_string(), q[0])]
            }
            fn axes(&self, name: &str) -> Vec<Axis> {
                vec![$axis(name.to_string(), 0)]
            }
            fn tracking_error(&self, name: &str, q: &[f64], r: &[f64]) -> Vec<(String, f64)> {
                let mut e = q[0] - r[0];
                let f: fn(&mut f64) = $reduce;
                f(&mut e);
                vec![(name.to_string(), e.abs())]
            }
        }
    };
}

scalar_ops!(Real, "R", |_| {}, false, Axis::position);
scalar_ops!(Circle, "S1", wrap_angle, true, Axis::angle);

/// Reduce an angle to `[-π, π)` exactly (`rem_euclid` is exact in floating point), so an angle
/// never grows until updates fall below its ulp; non-finite values are left alone.
pub fn wrap_angle(x: &mut f64) {
    use std::f64::consts::{PI, TAU};
    if !(-PI..PI).contains(x) && x.is_finite() {
        let r = x.rem_euclid(TAU);
        *x = if r >= PI { r - TAU } else { r };
    }
}
