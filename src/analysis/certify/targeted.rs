//! Where `Ẇ` is weakest: at the D-critical points (where `P_D grad V = 0` and `Ẇ` is a quadratic
//! form in `(v, z)`, whose worst direction is an eigenvector), near them, and by Nelder–Mead
//! from many starts over `χ₀ × D × D`.

use super::super::AnalysisError;
use super::super::critical::{CriticalOptions, critical_set};
use super::super::domain::Domain;
use super::super::optimize::maximize;
use super::super::probe::Probe;
use super::states::{St, big_n, d_dim, state_from_coeffs, state_inside};
use super::sup::describe_config;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A D-critical point of `χ₀` and the worst `(v, z)` direction of `Ẇ` there.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CriticalTarget {
    /// The point's configuration.
    pub q: Vec<f64>,
    /// The point in words, for reports.
    pub at: String,
    /// `V` at the point.
    pub morse: f64,
    /// From `critical`: `V` does not decrease along `C` near the point.
    pub local_min: bool,
    /// Largest eigenvalue of the quadratic form `(a, b) ↦ Ẇ(q, E a, E b)` (`E` a `G`-orthonormal
    /// basis of `D`): positive means `Ẇ > 0` on a cone of `(v, z)` at this point, for these
    /// constants.
    pub top_eigenvalue: f64,
    /// The state along the top eigenvector (metric norm `r/2` of `(v, z)`).
    pub worst: St,
}

/// The D-critical points of `χ₀` (`critical`'s search from `starts` points), at most `max`.
pub fn critical_points(
    probe: &Probe,
    domain: &Domain,
    starts: usize,
    seed: u64,
    max: usize,
) -> Result<Vec<(Vec<f64>, f64, bool)>, AnalysisError> {
    let mut o = CriticalOptions::new(domain.clone());
    o.starts = starts;
    o.seed = seed;
    let set = critical_set(probe, &o)?;
    let mut pts: Vec<(Vec<f64>, f64, bool)> = set
        .points
        .into_iter()
        .map(|p| (p.q, p.morse, p.local_min))
        .collect();
    // Keep a spread: the minima first, then by V (so both ends of a critical line are kept).
    pts.sort_by(|a, b| b.2.cmp(&a.2).then(a.1.total_cmp(&b.1)));
    if pts.len() > max {
        let step = pts.len() as f64 / max as f64;
        pts = (0..max)
            .map(|i| pts[(i as f64 * step) as usize].clone())
            .collect();
    }
    Ok(pts)
}

/// The symmetric matrix of the even part of `x ↦ f(x)` on `R^m` by polarisation at scale `s`:
/// exact for a quadratic form (and removes the odd part, which vanishes at a D-critical point).
fn quadratic_matrix(
    m: usize,
    s: f64,
    f: &dyn Fn(&[f64]) -> Result<f64, AnalysisError>,
) -> Result<DMatrix<f64>, AnalysisError> {
    let even = |x: &[f64]| -> Result<f64, AnalysisError> {
        let neg: Vec<f64> = x.iter().map(|a| -a).collect();
        Ok((f(x)? + f(&neg)?) / 2.0)
    };
    let unit = |i: usize, j: Option<usize>| {
        let mut x = vec![0.0; m];
        x[i] += s;
        if let Some(j) = j {
            x[j] += s;
        }
        x
    };
    let diag: Vec<f64> = (0..m)
        .map(|i| even(&unit(i, None)))
        .collect::<Result<_, _>>()?;
    let mut h = DMatrix::zeros(m, m);
    for i in 0..m {
        h[(i, i)] = diag[i] / (s * s);
        for j in 0..i {
            let e = (even(&unit(i, Some(j)))? - diag[i] - diag[j]) / (2.0 * s * s);
            h[(i, j)] = e;
            h[(j, i)] = e;
        }
    }
    Ok(h)
}

/// The largest eigenvalue of the quadratic form of `rate(q, ·)` on `D × D` at `q` and the state
/// along its eigenvector with `|(v, z)| = r/2`.
pub fn worst_direction(
    probe: &Probe,
    q: &[f64],
    r: f64,
    rate: &dyn Fn(&St) -> Result<f64, AnalysisError>,
) -> Result<(f64, St), AnalysisError> {
    let m = 2 * d_dim(probe);
    let h = quadratic_matrix(m, r / 2.0, &|x| rate(&state_from_coeffs(probe, q, x)?))?;
    let eig = h.symmetric_eigen();
    let (i, top) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, x)| if *x > b.1 { (i, *x) } else { b },
        );
    let x: DVector<f64> = eig.eigenvectors.column(i) * (r / 2.0);
    Ok((top, state_from_coeffs(probe, q, x.as_slice())?))
}

/// The critical targets of `χ₀` for a rate function (`Ẇ` with given constants, or an LP's
/// violation measure).
pub fn critical_targets(
    probe: &Probe,
    points: &[(Vec<f64>, f64, bool)],
    r: f64,
    rate: &dyn Fn(&St) -> Result<f64, AnalysisError>,
) -> Result<Vec<CriticalTarget>, AnalysisError> {
    points
        .iter()
        .map(|(q, morse, local_min)| {
            let (top, worst) = worst_direction(probe, q, r, rate)?;
            Ok(CriticalTarget {
                q: q.clone(),
                at: describe_config(probe, q),
                morse: *morse,
                local_min: *local_min,
                top_eigenvalue: top,
                worst,
            })
        })
        .collect()
}

/// Coefficients `(a, b)` of `(v, z)` in the `G`-orthonormal basis `E` of `D(q)`: `a = Eᵀ G v`.
fn coeffs(probe: &Probe, s: &St) -> Result<Vec<f64>, AnalysisError> {
    let e = probe.d_basis(&s.q)?;
    let g = probe.metric(&s.q)?;
    let eg = e.transpose() * g;
    let a = &eg * DVector::from_column_slice(&s.v);
    let b = &eg * DVector::from_column_slice(&s.z);
    Ok(a.iter().chain(b.iter()).copied().collect())
}

/// Clip each half of `x` (the `v` and `z` coefficients) into the ball of radius `r`.
fn clip(x: &mut [f64], r: f64) {
    let k = x.len() / 2;
    let (a, b) = x.split_at_mut(k);
    for part in [a, b] {
        let n = part.iter().map(|a| a * a).sum::<f64>().sqrt();
        if n > r {
            part.iter_mut().for_each(|a| *a *= r / n);
        }
    }
}

/// Nelder–Mead maximisation of `score(state)/N` from each start, over `χ₀ × D × D` with
/// `|v|, |z| ≤ r`: the states reached and their scores (points with `N < 1e-10 r²` are skipped,
/// where the ratio is round-off).
pub fn multistart(
    probe: &Probe,
    domain: &Domain,
    r: f64,
    starts: &[St],
    iters: usize,
    score: &dyn Fn(&St) -> Result<f64, AnalysisError>,
) -> Vec<(St, f64)> {
    let n = probe.dim();
    let mut out = Vec::new();
    for s0 in starts {
        let Ok(x0) = coeffs(probe, s0) else { continue };
        let at = |p: &[f64]| -> Result<St, AnalysisError> {
            let mut q = probe.moved(&s0.q, &p[..n], 1.0);
            domain.clamp(&mut q);
            let mut x: Vec<f64> = x0.iter().zip(&p[n..]).map(|(a, b)| a + b).collect();
            clip(&mut x, r);
            state_from_coeffs(probe, &q, &x)
        };
        let f = |p: &[f64]| -> f64 {
            let Ok(s) = at(p) else {
                return f64::NEG_INFINITY;
            };
            if !state_inside(probe, domain, r, &s) {
                return f64::NEG_INFINITY;
            }
            match (score(&s), big_n(probe, &s)) {
                (Ok(y), Ok(nn)) if nn > 1e-10 * r * r => y / nn,
                _ => f64::NEG_INFINITY,
            }
        };
        let (p, y) = maximize(&f, &vec![0.0; n + x0.len()], 0.05 * r.max(1e-3), iters);
        if let (Ok(s), true) = (at(&p), y.is_finite()) {
            out.push((s, y));
        }
    }
    out
}

/// `count` random states of `χ₀ × D × D` on stream `stream` of the seed.
pub fn random_states(
    probe: &Probe,
    domain: &Domain,
    r: f64,
    seed: u64,
    stream: u64,
    count: usize,
) -> Result<Vec<St>, AnalysisError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    (0..count)
        .map(|_| super::states::random_state(probe, domain, r, &mut rng))
        .collect()
}
