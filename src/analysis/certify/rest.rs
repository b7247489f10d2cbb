//! Where a run comes to rest: the nearest point of the D-critical set `C` to its final
//! configuration, and whether `V` has a minimum there. The paper's theorem promises convergence
//! to `C`, not to the minimum of `V`.

use super::super::critical::solve;
use super::super::domain::{Axis, Domain};
use super::super::probe::Probe;
use super::sup::describe_config;
use nhpid_runtime::so3;

/// The point of `C` a run came to rest at (or near).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RestPoint {
    /// The point of `C` reached by Levenberg–Marquardt on `P_{D*} dV` from the final
    /// configuration, and its residual `|P_{D*} dV|` (`≤ 1e-8` when it converged).
    pub q: Vec<f64>,
    /// That point in words, for reports.
    pub at: String,
    /// `|P_{D*} dV|` there.
    pub residual: f64,
    /// Frame distance from the final configuration (angles wrapped, rotations by `|log|`).
    pub distance: f64,
    /// `|P_{D*} dV|` at the final configuration itself.
    pub final_residual: f64,
    /// `V` at the point.
    pub morse: f64,
    /// `|dV|` at the point: zero where `V` itself is critical, not only its `D*` part.
    pub dv_norm: f64,
    /// Smallest eigenvalue of the (symmetrised) frame Hessian of `V` at the point.
    pub hessian_min: f64,
    /// `V` has a local minimum at the point (`dV = 0` and the Hessian positive semi-definite).
    pub minimum_of_v: bool,
}

impl RestPoint {
    /// One line: `x = …; V = …, a minimum of V` or why not.
    pub fn describe(&self) -> String {
        let what = if self.residual > 1e-8 {
            format!(
                "no point of C found near it (|P_D* dV| = {:.2e} after the search)",
                self.residual
            )
        } else if self.minimum_of_v {
            format!("V = {:.3e} there, a minimum of V", self.morse)
        } else if self.dv_norm > 1e-6 * (1.0 + self.morse.abs()) {
            format!(
                "V = {:.4e} there, NOT a minimum of V (only the D* part of dV vanishes; |dV| = {:.3e})",
                self.morse, self.dv_norm
            )
        } else {
            format!(
                "V = {:.4e} there, a critical point of V but NOT a minimum (Hessian eigenvalue {:.3e})",
                self.morse, self.hessian_min
            )
        };
        format!(
            "nearest D-critical point {} (distance {:.2e}): {what}",
            self.at, self.distance
        )
    }
}

/// Frame distance between two configurations.
fn distance(probe: &Probe, a: &[f64], b: &[f64]) -> f64 {
    let mut d2 = 0.0;
    let angles = Domain::angle_slots(probe.layout());
    for axis in Domain::default_for(probe.layout()).axes {
        match axis {
            Axis::Rotation { slot: c, .. } => {
                let qa = so3::from_row_slice(&a[c..c + 9]);
                let qb = so3::from_row_slice(&b[c..c + 9]);
                d2 += so3::log(&(qa.transpose() * qb)).norm_squared();
            }
            Axis::Scalar { slot: c, .. } if angles.contains(&c) => {
                d2 += super::states::wrap(a[c] - b[c]).powi(2)
            }
            Axis::Scalar { slot: c, .. } => d2 += (a[c] - b[c]).powi(2),
            Axis::Velocity { .. } => {}
        }
    }
    d2.sqrt()
}

/// Where a run whose final configuration is `q` comes to rest.
pub fn rest_point(probe: &Probe, q: &[f64]) -> RestPoint {
    let res = |q: &[f64]| {
        probe
            .projected_gradient(q)
            .map(|(_, p)| p.iter().map(|x| x * x).sum::<f64>().sqrt())
            .unwrap_or(f64::NAN)
    };
    let (mut qc, residual) = solve(probe, q, 1e-12, 100);
    for c in Domain::angle_slots(probe.layout()) {
        qc[c] = super::states::wrap(qc[c]);
    }
    let morse = probe.morse(&qc).unwrap_or(f64::NAN);
    let dv_norm = probe
        .morse_differential(&qc)
        .map(|d| d.iter().map(|x| x * x).sum::<f64>().sqrt())
        .unwrap_or(f64::NAN);
    let hessian_min = probe
        .frame_jacobian(&qc, |p| probe.morse_differential(p))
        .map(|h| {
            ((&h + h.transpose()) * 0.5)
                .symmetric_eigenvalues()
                .iter()
                .fold(f64::INFINITY, |m, x| m.min(*x))
        })
        .unwrap_or(f64::NAN);
    let scale = 1.0 + morse.abs();
    RestPoint {
        at: describe_config(probe, &qc),
        distance: distance(probe, q, &qc),
        final_residual: res(q),
        residual,
        morse,
        dv_norm,
        hessian_min,
        minimum_of_v: residual <= 1e-8 && dv_norm <= 1e-6 * scale && hessian_min >= -1e-6 * scale,
        q: qc,
    }
}
