//! States `(q, v, z)` of `χ₀ × D × D`: sampling, the norm `N = |P_D grad V|² + |v|² + |z|²`
//! (metric norms), membership of `χ₀`, and `W`, `Ẇ` as affine functions of the constants.

use super::super::AnalysisError;
use super::super::domain::{Axis, Domain};
use super::super::probe::Probe;
use nalgebra::DVector;
use nhpid_runtime::{LyapunovConstants, System, so3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// One state of the closed loop.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct St {
    /// The configuration.
    pub q: Vec<f64>,
    /// The velocity (frame components).
    pub v: Vec<f64>,
    /// The integral error (frame components).
    pub z: Vec<f64>,
}

/// The constants as a vector `(α, β, γ, σ)`.
pub fn as_vec(c: &LyapunovConstants) -> [f64; 4] {
    [c.alpha, c.beta, c.gamma, c.sigma]
}

/// The constants from a vector `(α, β, γ, σ)`.
pub fn from_vec(c: [f64; 4]) -> LyapunovConstants {
    LyapunovConstants {
        alpha: c[0],
        beta: c[1],
        gamma: c[2],
        sigma: c[3],
    }
}

/// `W` and `Ẇ` at one state as affine functions of `(α, β, γ, σ)`: `W = w0 + w·c`,
/// `Ẇ = d0 + d·c`. Exact: `W` (eq. `Wdef`) is affine in the constants and the closed loop does
/// not depend on them, so five evaluations of each give the coefficients.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Affine {
    /// `W` with all constants zero.
    pub w0: f64,
    /// `W`'s coefficients of `(α, β, γ, σ)`.
    pub w: [f64; 4],
    /// `Ẇ` with all constants zero.
    pub d0: f64,
    /// `Ẇ`'s coefficients of `(α, β, γ, σ)`.
    pub d: [f64; 4],
}

impl Affine {
    /// The coefficients at `s`, from five evaluations of `W` and `Ẇ`.
    pub fn at(probe: &Probe, s: &St) -> Result<Affine, AnalysisError> {
        let eval = |c: [f64; 4]| -> Result<(f64, f64), AnalysisError> {
            let c = from_vec(c);
            Ok((
                probe.lyapunov(&s.q, &s.v, &s.z, &c)?,
                probe.lyapunov_rate(&s.q, &s.v, &s.z, &c)?,
            ))
        };
        let (w0, d0) = eval([0.0; 4])?;
        let (mut w, mut d) = ([0.0; 4], [0.0; 4]);
        for i in 0..4 {
            let mut e = [0.0; 4];
            e[i] = 1.0;
            let (wi, di) = eval(e)?;
            w[i] = wi - w0;
            d[i] = di - d0;
        }
        Ok(Affine { w0, w, d0, d })
    }

    /// `W` for the constants `c`.
    pub fn w(&self, c: &[f64; 4]) -> f64 {
        self.w0 + (0..4).map(|i| self.w[i] * c[i]).sum::<f64>()
    }

    /// `Ẇ` for the constants `c`.
    pub fn w_dot(&self, c: &[f64; 4]) -> f64 {
        self.d0 + (0..4).map(|i| self.d[i] * c[i]).sum::<f64>()
    }
}

/// Metric norms `(|P_D grad V|, |v|, |z|)` at a state.
pub fn norms(probe: &Probe, s: &St) -> Result<(f64, f64, f64), AnalysisError> {
    let g = probe.metric(&s.q)?;
    let gn = |x: &[f64]| {
        let x = DVector::from_column_slice(x);
        x.dot(&(&g * &x)).max(0.0).sqrt()
    };
    let (u, pdv) = probe.projected_gradient(&s.q)?;
    let uu: f64 = u.iter().zip(&pdv).map(|(a, b)| a * b).sum();
    Ok((uu.max(0.0).sqrt(), gn(&s.v), gn(&s.z)))
}

/// `N = |P_D grad V|² + |v|² + |z|²`: zero exactly at the equilibria of the closed loop (the
/// D-critical points at rest), where `Ẇ = 0` whatever the constants.
pub fn big_n(probe: &Probe, s: &St) -> Result<f64, AnalysisError> {
    let (u, v, z) = norms(probe, s)?;
    Ok(u * u + v * v + z * z)
}

/// A vector of `D(q)` with metric norm uniform in `[0, r]`, random direction.
pub fn random_in_d(
    probe: &Probe,
    q: &[f64],
    r: f64,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<f64>, AnalysisError> {
    let e = probe.d_basis(q)?;
    let k = e.ncols();
    let c = DVector::from_fn(k, |_, _| gauss(rng));
    let c = if c.norm() > 0.0 { c.normalize() } else { c };
    let c = c * (r * rng.random::<f64>());
    Ok((e * c).as_slice().to_vec())
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A random state of `χ₀ × D × D` (velocity and integral error of metric norm up to `r`).
pub fn random_state(
    probe: &Probe,
    domain: &Domain,
    r: f64,
    rng: &mut ChaCha8Rng,
) -> Result<St, AnalysisError> {
    let (q, _, _) = domain.sample(probe.layout(), rng);
    let v = random_in_d(probe, &q, r, rng)?;
    let z = random_in_d(probe, &q, r, rng)?;
    Ok(St { q, v, z })
}

/// Whether a configuration lies in `χ₀` (angles compared after wrapping into `(−π, π]`).
pub fn config_inside(probe: &Probe, domain: &Domain, q: &[f64]) -> bool {
    let mut q = q.to_vec();
    for c in Domain::angle_slots(probe.layout()) {
        q[c] = wrap(q[c]);
    }
    domain.axes.iter().all(|a| match a {
        Axis::Scalar { slot, range, .. } => {
            q[*slot] >= range.lo - 1e-9 && q[*slot] <= range.hi + 1e-9
        }
        Axis::Rotation {
            slot,
            max_angle: Some(m),
            ..
        } => so3::log(&so3::from_row_slice(&q[*slot..*slot + 9])).norm() <= m + 1e-9,
        _ => true,
    })
}

/// An angle wrapped into `(−π, π]`.
pub fn wrap(x: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let y = x - tau * (x / tau).round();
    if y <= -std::f64::consts::PI {
        y + tau
    } else {
        y
    }
}

/// Whether a state lies in the checked set: configuration in `χ₀`, `|v|, |z| ≤ r`.
pub fn state_inside(probe: &Probe, domain: &Domain, r: f64, s: &St) -> bool {
    config_inside(probe, domain, &s.q)
        && norms(probe, s).is_ok_and(|(_, v, z)| v <= r * (1.0 + 1e-9) && z <= r * (1.0 + 1e-9))
}

/// The layout's dimension of `D` (`n − m`).
pub fn d_dim(probe: &Probe) -> usize {
    probe.dim() - probe.layout().constraints()
}

/// `(v, z) = (E a, E b)` for coefficients `x = (a, b)` in the `G`-orthonormal basis `E` of `D(q)`.
pub fn state_from_coeffs(probe: &Probe, q: &[f64], x: &[f64]) -> Result<St, AnalysisError> {
    let e = probe.d_basis(q)?;
    let k = e.ncols();
    let a = DVector::from_column_slice(&x[..k]);
    let b = DVector::from_column_slice(&x[k..2 * k]);
    Ok(St {
        q: q.to_vec(),
        v: (&e * a).as_slice().to_vec(),
        z: (&e * b).as_slice().to_vec(),
    })
}

/// The system's `rhs` at a state: `(v̇, ż)`.
pub fn flow(probe: &Probe, s: &St) -> Result<(Vec<f64>, Vec<f64>), AnalysisError> {
    let n = probe.dim();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    probe.system().rhs(&s.q, &s.v, &s.z, &mut vd, &mut zd)?;
    Ok((vd, zd))
}
