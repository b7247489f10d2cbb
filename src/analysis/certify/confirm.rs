//! Confirming a finding `Ẇ > 0` (or `W ≤ 0`) against round-off: a tolerance from the
//! magnitudes of the terms of `W` and `Ẇ`, and an independent central difference of `W` along
//! the closed-loop flow with its own error estimate.

use super::super::AnalysisError;
use super::super::probe::Probe;
use super::states::{St, as_vec, flow, norms};
use super::sup::describe_state;
use nhpid_runtime::LyapunovConstants;

/// A state where `Ẇ > 0` or `W ≤ 0` was seen, re-evaluated.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Finding {
    /// The state.
    pub state: St,
    /// The state in words (names and values), for reports.
    pub at: String,
    /// `W` there.
    pub w: f64,
    /// `Ẇ` from the model (the `lyapunov_rate` block, or its central-difference fallback).
    pub w_dot: f64,
    /// `Ẇ/N`, `N = |P_D grad V|² + |v|² + |z|²` (how strongly the state violates, scale-free).
    pub ratio: f64,
    /// Round-off bound of `W` and `Ẇ` from the magnitudes of their terms.
    pub tolerance: f64,
    /// `Ẇ` by a central difference of `W` along the flow, and that difference's error estimate.
    pub w_dot_fd: f64,
    /// The central difference's error estimate.
    pub fd_error: f64,
    /// `Ẇ > tolerance` and the central difference agrees (`> its error`); for a `W` finding,
    /// `W < −tolerance`.
    pub confirmed: bool,
    /// `"w_dot"` (`Ẇ > 0`) or `"w"` (`W ≤ 0`).
    pub kind: String,
}

/// Unit round-off of `f64`.
const EPS: f64 = f64::EPSILON;

/// A bound on the round-off of `W` and `Ẇ` at a state: every term of either is a product of a
/// gain or constant (or an entry of `∇P_D grad V`, bounded by `μ`) with two of `|P_D grad V|`,
/// `|v|`, `|z|` (or `k_P V`), so `S = (1 + Σ|c|)(1 + k_P + k_D + k_I + μ)(|u| + |v| + |z|)² + k_P|V|`
/// bounds their magnitudes and `10³·ε·S` the accumulated round-off (ε the unit round-off).
pub fn tolerance(
    probe: &Probe,
    s: &St,
    c: &LyapunovConstants,
    mu: f64,
) -> Result<f64, AnalysisError> {
    let (u, v, z) = norms(probe, s)?;
    let [kp, kd, ki] = probe.gains();
    let csum: f64 = as_vec(c).iter().map(|x| x.abs()).sum();
    let mag =
        (1.0 + csum) * (1.0 + kp.abs() + kd.abs() + ki.abs() + mu.abs()) * (u + v + z).powi(2)
            + kp.abs() * probe.morse(&s.q)?.abs();
    Ok(1e3 * EPS * mag)
}

/// `W` at the state moved by `h` along the closed-loop flow (Euler step of `(q, v, z)`, `q`
/// along the frame).
fn w_along(
    probe: &Probe,
    s: &St,
    vd: &[f64],
    zd: &[f64],
    h: f64,
    c: &LyapunovConstants,
) -> Result<f64, AnalysisError> {
    let q = probe.moved(&s.q, &s.v, h);
    let v: Vec<f64> = s.v.iter().zip(vd).map(|(a, b)| a + h * b).collect();
    let z: Vec<f64> = s.z.iter().zip(zd).map(|(a, b)| a + h * b).collect();
    Ok(probe.lyapunov(&q, &v, &z, c)?)
}

/// Central difference of `W` along the flow at steps `h` and `2h`: the value at `h` and an
/// error estimate (Richardson: `|D(h) − D(2h)|/3` for the truncation, `4ε|W|/h` for round-off).
pub fn central_difference(
    probe: &Probe,
    s: &St,
    c: &LyapunovConstants,
) -> Result<(f64, f64), AnalysisError> {
    let (vd, zd) = flow(probe, s)?;
    let speed =
        s.v.iter()
            .chain(&vd)
            .chain(&zd)
            .fold(0.0f64, |m, x| m.max(x.abs()));
    let h = 1e-4 / speed.max(1.0);
    let d = |h: f64| -> Result<f64, AnalysisError> {
        Ok((w_along(probe, s, &vd, &zd, h, c)? - w_along(probe, s, &vd, &zd, -h, c)?) / (2.0 * h))
    };
    let (d1, d2) = (d(h)?, d(2.0 * h)?);
    let w = probe.lyapunov(&s.q, &s.v, &s.z, c)?;
    Ok((d1, (d1 - d2).abs() / 3.0 + 4.0 * EPS * (1.0 + w.abs()) / h))
}

/// Re-evaluate a state where `Ẇ > 0` was seen (`kind = "w_dot"`) or `W ≤ 0` (`"w"`).
pub fn confirm(
    probe: &Probe,
    s: &St,
    c: &LyapunovConstants,
    mu: f64,
    kind: &str,
) -> Result<Finding, AnalysisError> {
    let w = probe.lyapunov(&s.q, &s.v, &s.z, c)?;
    let w_dot = probe.lyapunov_rate(&s.q, &s.v, &s.z, c)?;
    let tol = tolerance(probe, s, c, mu)?;
    let (fd, fd_err) = central_difference(probe, s, c)?;
    let (u, v, z) = norms(probe, s)?;
    let n = u * u + v * v + z * z;
    let confirmed = match kind {
        "w" => w < -tol,
        _ => w_dot > tol && fd > fd_err,
    };
    Ok(Finding {
        at: describe_state(probe, &s.q, &s.v, &s.z),
        state: s.clone(),
        w,
        w_dot,
        ratio: if n > 0.0 { w_dot / n } else { f64::NAN },
        tolerance: tol,
        w_dot_fd: fd,
        fd_error: fd_err,
        confirmed,
        kind: kind.to_string(),
    })
}
