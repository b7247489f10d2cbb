//! The rotation group SO(3): `hat`, `vee`, the exponential (Rodrigues), its inverse, and the
//! orthogonality defect used as a diagnostic.
//!
//! Conventions follow the runtime: `hat(w) = [[0,-w2,w1],[w2,0,-w0],[-w1,w0,0]]`, so that
//! `hat(a)·b = a × b`, and rotations move by body rates, `Q̇ = Q·hat(ω)`.

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix of `w`: `hat(w)·b = w × b`.
///
/// ```
/// use nhpid_runtime::so3::hat;
/// use nalgebra::Vector3;
/// let (a, b) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.25, 4.0));
/// approx::assert_relative_eq!(hat(&a) * b, a.cross(&b));
/// ```
#[inline]
pub fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

/// The inverse of [`hat`] on skew matrices; for a general matrix, the axial vector of its
/// skew part.
///
/// ```
/// use nhpid_runtime::so3::{hat, vee};
/// use nalgebra::Vector3;
/// let w = Vector3::new(0.3, -1.0, 2.0);
/// approx::assert_relative_eq!(vee(&hat(&w)), w);
/// ```
#[inline]
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// `exp(hat(w))` by the Rodrigues formula, with Taylor series for the coefficients at small
/// angles so that the result is orthogonal to round-off for every `w` (the zero vector gives the
/// identity).
///
/// ```
/// use nhpid_runtime::so3::{exp, orthogonality_error};
/// use nalgebra::{Matrix3, Vector3};
/// approx::assert_relative_eq!(exp(&Vector3::zeros()), Matrix3::identity());
/// let q = exp(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
/// approx::assert_relative_eq!(q * Vector3::x(), Vector3::y(), epsilon = 1e-15);
/// assert!(orthogonality_error(&exp(&Vector3::new(1e-9, 2.0, -3.0))) < 1e-14);
/// ```
pub fn exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    // a = sin t / t, b = (1 - cos t) / t².
    let (a, b) = if t2 < 1e-8 {
        // Errors O(t⁶) < 1e-24: below round-off.
        (
            1.0 - t2 / 6.0 * (1.0 - t2 / 20.0),
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0),
        )
    } else {
        let t = t2.sqrt();
        let s = (0.5 * t).sin();
        (t.sin() / t, 2.0 * s * s / t2)
    };
    let k = hat(w);
    Matrix3::identity() + k * a + k * k * b
}

/// The rotation `exp(hat((a, b, c)))` with rotation vector `(a, b, c)`.
///
/// ```
/// use nhpid_runtime::so3::{log, rotvec};
/// use nalgebra::Vector3;
/// approx::assert_relative_eq!(log(&rotvec(0.4, -0.3, 0.5)), Vector3::new(0.4, -0.3, 0.5), epsilon = 1e-14);
/// ```
pub fn rotvec(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    exp(&Vector3::new(a, b, c))
}

/// The principal logarithm: the rotation vector `w` with `|w| ≤ π` and `exp(hat(w)) = q`.
///
/// Stable near the identity (series) and near angle π (from the symmetric part).
///
/// ```
/// use nhpid_runtime::so3::{exp, log};
/// use nalgebra::{Matrix3, Vector3};
/// approx::assert_relative_eq!(log(&Matrix3::identity()), Vector3::zeros());
/// let w = Vector3::new(0.0, 3.0, 0.1);
/// approx::assert_relative_eq!(log(&exp(&w)), w, epsilon = 1e-12);
/// ```
pub fn log(q: &Matrix3<f64>) -> Vector3<f64> {
    let cos = ((q.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let axial = vee(q); // = sin(t) · axis
    let sin = axial.norm();
    let t = sin.atan2(cos);
    if t < 1e-6 {
        // t / sin t = 1 + t²/6 + ...
        return axial * (1.0 + t * t / 6.0);
    }
    if cos > -0.9 {
        return axial * (t / sin);
    }
    // Near π: q + qᵀ = 2 cos t I + 2 (1 - cos t) n nᵀ; take the best-conditioned column.
    let s = (q + q.transpose()) * 0.5 - Matrix3::identity() * cos;
    let d = s.diagonal();
    let i = d.imax();
    let mut n: Vector3<f64> = s.column(i).into_owned() / (d[i] * (1.0 - cos)).max(0.0).sqrt();
    n.normalize_mut();
    // Fix the sign from the axial vector (sin t · n), which is reliable unless t = π exactly.
    if n.dot(&axial) < 0.0 {
        n = -n;
    }
    n * t
}

/// The orthogonality defect `|QᵀQ − I|_F` of a 3×3 matrix.
///
/// ```
/// use nhpid_runtime::so3::orthogonality_error;
/// use nalgebra::Matrix3;
/// assert_eq!(orthogonality_error(&Matrix3::identity()), 0.0);
/// approx::assert_relative_eq!(orthogonality_error(&(Matrix3::identity() * 2.0)), 3.0 * 3f64.sqrt());
/// ```
pub fn orthogonality_error(q: &Matrix3<f64>) -> f64 {
    (q.transpose() * q - Matrix3::identity()).norm()
}

/// The 3×3 matrix stored row-major in `s[..9]`.
#[inline]
pub fn from_row_slice(s: &[f64]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&s[..9])
}

/// Store `m` row-major into `s[..9]`.
#[inline]
pub fn write_row_major(m: &Matrix3<f64>, s: &mut [f64]) {
    for i in 0..3 {
        for j in 0..3 {
            s[3 * i + j] = m[(i, j)];
        }
    }
}

/// The runtime's `SO3` kind: nine slots, `Q ← Q·exp(hat(h·ω))`.
pub struct So3;

impl crate::factor::KindOps for So3 {
    fn keyword(&self) -> &'static str {
        "SO3"
    }
    fn config_len(&self) -> usize {
        9
    }
    fn frame_dim(&self) -> usize {
        3
    }
    fn identity(&self, q: &mut [f64]) {
        write_row_major(&Matrix3::identity(), q);
    }
    fn retract(&self, q: &mut [f64], xi: &[f64], h: f64) {
        let w = Vector3::new(xi[0], xi[1], xi[2]) * h;
        let r = from_row_slice(q) * exp(&w);
        write_row_major(&r, q);
    }
    fn config_rate(&self, q: &[f64], v: &[f64], q_dot: &mut [f64]) {
        let r = from_row_slice(q) * hat(&Vector3::new(v[0], v[1], v[2]));
        write_row_major(&r, q_dot);
    }
    fn group_error(&self, q: &[f64]) -> f64 {
        orthogonality_error(&from_row_slice(q))
    }
    fn can_leave_group(&self) -> bool {
        true
    }
    fn matrix(&self, q: &[f64]) -> Option<Vec<Vec<f64>>> {
        Some(q[..9].chunks(3).map(<[f64]>::to_vec).collect())
    }
    fn columns(&self, name: &str) -> Vec<String> {
        (0..9)
            .map(|k| format!("{name}_{}{}", k / 3, k % 3))
            .collect()
    }
    fn column_values(&self, q: &[f64]) -> Vec<f64> {
        q[..9].to_vec()
    }
    fn plot_series(&self, name: &str, q: &[f64]) -> Vec<(String, f64)> {
        let w = log(&from_row_slice(q));
        (0..3)
            .map(|k| (format!("(log {name})_{k}"), w[k]))
            .collect()
    }
    fn axes(&self, name: &str) -> Vec<crate::factor::Axis> {
        vec![crate::factor::Axis::rotation(name.to_string(), 0)]
    }
    fn tracking_error(&self, name: &str, q: &[f64], r: &[f64]) -> Vec<(String, f64)> {
        vec![(name.to_string(), crate::factor::rotation_distance(q, r))]
    }
}
