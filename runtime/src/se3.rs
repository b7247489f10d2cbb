//! The rigid motions in space SE(3), stored as twelve slots: the rotation `R` (row-major), then
//! the position `p`. Body velocity `(ω, v)`: `Ṙ = R·hat(ω)`, `ṗ = R v`; the homogeneous row is
//! not stored (it is exact by construction), so the distance from the group is `|RᵀR − I|_F`.

use crate::factor::{Axis, KindOps};
use crate::so3;
use nalgebra::{Matrix3, Vector3};

/// `V(ω) = I + ((1 − cos θ)/θ²)·hat ω + ((θ − sin θ)/θ³)·hat ω²`, `θ = |ω|`, with series for the
/// coefficients at small angles (the second cancels badly below θ ≈ 0.01).
pub fn v_matrix(w: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = w.norm_squared();
    let (b, c) = if t2 < 1e-4 {
        // errors O(θ⁶) < 1e-17 relative
        (
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0),
            1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0),
        )
    } else {
        let t = t2.sqrt();
        let s = (0.5 * t).sin();
        (2.0 * s * s / t2, (t - t.sin()) / (t2 * t))
    };
    let k = so3::hat(w);
    Matrix3::identity() + k * b + k * k * c
}

/// `exp(ω, v) = (exp hat ω, V(ω)·v)`.
///
/// ```
/// use nhpid_runtime::se3::exp;
/// use nalgebra::{Matrix3, Vector3};
/// let (r, p) = exp(&Vector3::zeros(), &Vector3::new(1.0, 2.0, 3.0));
/// assert_eq!((r, p), (Matrix3::identity(), Vector3::new(1.0, 2.0, 3.0)));
/// // a screw: half a turn about z while moving along x traces half a circle
/// let (_, p) = exp(&Vector3::new(0.0, 0.0, std::f64::consts::PI), &Vector3::new(std::f64::consts::PI, 0.0, 0.0));
/// approx::assert_relative_eq!(p, Vector3::new(0.0, 2.0, 0.0), epsilon = 1e-15);
/// ```
pub fn exp(w: &Vector3<f64>, v: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    (so3::exp(w), v_matrix(w) * v)
}

/// `(R, p)` of the twelve slots.
pub fn from_slots(q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
    (so3::from_row_slice(q), Vector3::new(q[9], q[10], q[11]))
}

/// Store `(R, p)` into the twelve slots.
pub fn write_slots(r: &Matrix3<f64>, p: &Vector3<f64>, q: &mut [f64]) {
    so3::write_row_major(r, q);
    q[9..12].copy_from_slice(p.as_slice());
}

/// The group product `(R₁, p₁)·(R₂, p₂) = (R₁R₂, p₁ + R₁p₂)`.
pub fn compose(
    a: &(Matrix3<f64>, Vector3<f64>),
    b: &(Matrix3<f64>, Vector3<f64>),
) -> (Matrix3<f64>, Vector3<f64>) {
    (a.0 * b.0, a.1 + a.0 * b.1)
}

/// The inverse `(Rᵀ, −Rᵀp)`.
pub fn inverse(g: &(Matrix3<f64>, Vector3<f64>)) -> (Matrix3<f64>, Vector3<f64>) {
    let rt = g.0.transpose();
    (rt, -(rt * g.1))
}

/// The runtime's `SE3` kind.
pub struct Se3;

impl KindOps for Se3 {
    fn keyword(&self) -> &'static str {
        "SE3"
    }
    fn config_len(&self) -> usize {
        12
    }
    fn frame_dim(&self) -> usize {
        6
    }
    fn identity(&self, q: &mut [f64]) {
        write_slots(&Matrix3::identity(), &Vector3::zeros(), q);
    }
    fn retract(&self, q: &mut [f64], xi: &[f64], h: f64) {
        let w = Vector3::new(xi[0], xi[1], xi[2]) * h;
        let v = Vector3::new(xi[3], xi[4], xi[5]) * h;
        let g = compose(&from_slots(q), &exp(&w, &v));
        write_slots(&g.0, &g.1, q);
    }
    fn config_rate(&self, q: &[f64], v: &[f64], q_dot: &mut [f64]) {
        let (r, _) = from_slots(q);
        let r_dot = r * so3::hat(&Vector3::new(v[0], v[1], v[2]));
        let p_dot = r * Vector3::new(v[3], v[4], v[5]);
        write_slots(&r_dot, &p_dot, q_dot);
    }
    fn group_error(&self, q: &[f64]) -> f64 {
        so3::orthogonality_error(&so3::from_row_slice(q))
    }
    fn can_leave_group(&self) -> bool {
        true
    }
    fn matrix(&self, q: &[f64]) -> Option<Vec<Vec<f64>>> {
        let mut rows: Vec<Vec<f64>> = (0..3)
            .map(|i| vec![q[3 * i], q[3 * i + 1], q[3 * i + 2], q[9 + i]])
            .collect();
        rows.push(vec![0.0, 0.0, 0.0, 1.0]);
        Some(rows)
    }
    fn columns(&self, name: &str) -> Vec<String> {
        ["x", "y", "z", "rx", "ry", "rz"]
            .iter()
            .map(|c| format!("{name}_{c}"))
            .collect()
    }
    fn column_values(&self, q: &[f64]) -> Vec<f64> {
        let w = so3::log(&so3::from_row_slice(q));
        vec![q[9], q[10], q[11], w[0], w[1], w[2]]
    }
    fn plot_series(&self, name: &str, q: &[f64]) -> Vec<(String, f64)> {
        let c = self.column_values(q);
        ["x", "y", "z"]
            .iter()
            .map(|a| format!("{name}.{a}"))
            .chain((0..3).map(|k| format!("(log {name}.R)_{k}")))
            .zip(c)
            .collect()
    }
    fn plane_position(&self, q: &[f64]) -> Option<(f64, f64)> {
        Some((q[9], q[10]))
    }
    fn axes(&self, name: &str) -> Vec<Axis> {
        vec![
            Axis::rotation(format!("{name}.rot"), 0),
            Axis::position(format!("{name}.x"), 9),
            Axis::position(format!("{name}.y"), 10),
            Axis::position(format!("{name}.z"), 11),
        ]
    }
    fn tracking_error(&self, name: &str, q: &[f64], r: &[f64]) -> Vec<(String, f64)> {
        let d: f64 = (9..12).map(|k| (q[k] - r[k]).powi(2)).sum();
        vec![
            (format!("{name}.pos"), d.sqrt()),
            (
                format!("{name}.rot"),
                crate::factor::rotation_distance(q, r),
            ),
        ]
    }
}
