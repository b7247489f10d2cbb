//! The planar rigid motions SE(2), stored as `(x, y, θ)`:
//! `g = [[cos θ, −sin θ, x], [sin θ, cos θ, y], [0, 0, 1]]`, body velocity `(vx, vy, w)`,
//! `ṗ = R(θ)·(vx, vy)`, `θ̇ = w`. Stored this way the state is on the group exactly.

use crate::factor::{Axis, KindOps, wrap_angle};

/// `(sin φ / φ, (1 − cos φ) / φ)`, with series near `φ = 0` (both are smooth there).
fn v_coefficients(phi: f64) -> (f64, f64) {
    if phi.abs() < 1e-4 {
        let p2 = phi * phi;
        // errors O(φ⁶) < 1e-24
        (
            1.0 - p2 / 6.0 * (1.0 - p2 / 20.0),
            phi / 2.0 * (1.0 - p2 / 12.0),
        )
    } else {
        let s = (0.5 * phi).sin();
        (phi.sin() / phi, 2.0 * s * s / phi)
    }
}

/// `exp` of the body velocity `(vx, vy, w)` as `(x, y, θ)`: rotation by `w`, translation
/// `V(w)·(vx, vy)` with `V(w) = (1/w)[[sin w, −(1 − cos w)], [1 − cos w, sin w]]`.
///
/// ```
/// use nhpid_runtime::se2::exp;
/// assert_eq!(exp([1.0, 2.0, 0.0]), [1.0, 2.0, 0.0]);
/// let [x, y, th] = exp([std::f64::consts::PI, 0.0, std::f64::consts::PI]); // half a circle of radius 1
/// assert!(x.abs() < 1e-15 && (y - 2.0).abs() < 1e-15 && th == std::f64::consts::PI);
/// ```
pub fn exp(xi: [f64; 3]) -> [f64; 3] {
    let [vx, vy, w] = xi;
    let (a, b) = v_coefficients(w);
    [a * vx - b * vy, b * vx + a * vy, w]
}

/// The group product `g·h` of `(x, y, θ)` triples.
///
/// ```
/// use nhpid_runtime::se2::compose;
/// let g = [1.0, 0.0, std::f64::consts::FRAC_PI_2];
/// let p = compose(g, [1.0, 0.0, 0.0]);
/// assert!((p[0] - 1.0).abs() < 1e-15 && (p[1] - 1.0).abs() < 1e-15);
/// ```
pub fn compose(g: [f64; 3], h: [f64; 3]) -> [f64; 3] {
    let (s, c) = g[2].sin_cos();
    [
        g[0] + c * h[0] - s * h[1],
        g[1] + s * h[0] + c * h[1],
        g[2] + h[2],
    ]
}

/// The inverse `g⁻¹` of an `(x, y, θ)` triple.
///
/// ```
/// use nhpid_runtime::se2::{compose, inverse};
/// let g = [0.3, -1.2, 2.0];
/// let e = compose(g, inverse(g));
/// assert!(e.iter().all(|x| x.abs() < 1e-15));
/// ```
pub fn inverse(g: [f64; 3]) -> [f64; 3] {
    let (s, c) = g[2].sin_cos();
    [-(c * g[0] + s * g[1]), s * g[0] - c * g[1], -g[2]]
}

/// The 3×3 homogeneous matrix of `(x, y, θ)`, row-major rows.
pub fn matrix(g: [f64; 3]) -> [[f64; 3]; 3] {
    let (s, c) = g[2].sin_cos();
    [[c, -s, g[0]], [s, c, g[1]], [0.0, 0.0, 1.0]]
}

/// The runtime's `SE2` kind.
pub struct Se2;

impl KindOps for Se2 {
    fn keyword(&self) -> &'static str {
        "SE2"
    }
    fn config_len(&self) -> usize {
        3
    }
    fn frame_dim(&self) -> usize {
        3
    }
    fn identity(&self, q: &mut [f64]) {
        q[..3].fill(0.0);
    }
    fn retract(&self, q: &mut [f64], xi: &[f64], h: f64) {
        let step = exp([h * xi[0], h * xi[1], h * xi[2]]);
        let g = compose([q[0], q[1], q[2]], step);
        q[..3].copy_from_slice(&g);
    }
    fn config_rate(&self, q: &[f64], v: &[f64], q_dot: &mut [f64]) {
        let (s, c) = q[2].sin_cos();
        q_dot[0] = c * v[0] - s * v[1];
        q_dot[1] = s * v[0] + c * v[1];
        q_dot[2] = v[2];
    }
    fn reduce(&self, q: &mut [f64]) {
        wrap_angle(&mut q[2]);
    }
    fn has_angles(&self) -> bool {
        true
    }
    fn matrix(&self, q: &[f64]) -> Option<Vec<Vec<f64>>> {
        Some(
            matrix([q[0], q[1], q[2]])
                .iter()
                .map(|r| r.to_vec())
                .collect(),
        )
    }
    fn columns(&self, name: &str) -> Vec<String> {
        ["x", "y", "theta"]
            .iter()
            .map(|c| format!("{name}_{c}"))
            .collect()
    }
    fn column_values(&self, q: &[f64]) -> Vec<f64> {
        q[..3].to_vec()
    }
    fn plot_series(&self, name: &str, q: &[f64]) -> Vec<(String, f64)> {
        ["x", "y", "theta"]
            .iter()
            .zip(q)
            .map(|(c, x)| (format!("{name}.{c}"), *x))
            .collect()
    }
    fn plane_position(&self, q: &[f64]) -> Option<(f64, f64)> {
        Some((q[0], q[1]))
    }
    fn axes(&self, name: &str) -> Vec<Axis> {
        vec![
            Axis::position(format!("{name}.x"), 0),
            Axis::position(format!("{name}.y"), 1),
            Axis::angle(format!("{name}.theta"), 2),
        ]
    }
    fn tracking_error(&self, name: &str, q: &[f64], r: &[f64]) -> Vec<(String, f64)> {
        let mut turn = q[2] - r[2];
        wrap_angle(&mut turn);
        vec![
            (format!("{name}.pos"), (q[0] - r[0]).hypot(q[1] - r[1])),
            (format!("{name}.rot"), turn.abs()),
        ]
    }
}
