//! The D-critical set `C = {q : P_{D*} dV(q) = 0}`: where the closed loop can come to rest.
//!
//! Points are found by Levenberg–Marquardt on the residual `r(q) = P_{D*} dV` from many starts
//! (steps `q ← q·exp(δ)` along the frame, so rotations stay rotations); the local dimension of
//! `C` at a point is `n − rank(∂r)`, the rank counted with a relative tolerance.

use super::AnalysisError;
use super::certify::describe_config;
use super::domain::{Axis, Domain};
use super::probe::Probe;
use nalgebra::{DMatrix, DVector};
use nhpid_runtime::System;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

/// How [`critical_set`] searches.
#[derive(Clone, Debug)]
pub struct CriticalOptions {
    /// The box of configurations searched.
    pub domain: Domain,
    /// Number of starts, sampled from the domain.
    pub starts: usize,
    /// The random seed of the starts.
    pub seed: u64,
    /// A point is on `C` when `|P_{D*} dV| ≤ tol`.
    pub tol: f64,
    /// Levenberg–Marquardt iterations per start.
    pub max_iters: usize,
    /// Singular values of `∂r` below `rank_tol·max(σ_max, 1)` count as zero.
    pub rank_tol: f64,
}

impl CriticalOptions {
    /// 64 starts, seed 0, `tol = 1e-10`, 100 iterations, `rank_tol = 1e-6`.
    pub fn new(domain: Domain) -> CriticalOptions {
        CriticalOptions {
            domain,
            starts: 64,
            seed: 0,
            tol: 1e-10,
            max_iters: 100,
            rank_tol: 1e-6,
        }
    }
}

/// One point of `C`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CriticalPoint {
    /// Flat configuration (angles wrapped into `(−π, π]`).
    pub q: Vec<f64>,
    /// The point in words, for reports.
    pub at: String,
    /// `|P_{D*} dV|` at the point.
    pub residual: f64,
    /// Local dimension of `C`: `n − rank(∂(P_{D*} dV))`.
    pub dimension: usize,
    /// `V` at the point.
    pub morse: f64,
    /// `V` does not decrease along `C` near the point (checked by stepping along the tangent
    /// directions of `C` and projecting back onto it).
    pub local_min: bool,
    /// `V` equals the smallest value found on `C`.
    pub global_min: bool,
}

/// What a scalar coordinate does on the found points.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CoordinateSummary {
    /// The coordinate's name.
    pub name: String,
    /// The distinct values, when the coordinate takes at most four (clusters within `1e-6`).
    pub values: Option<Vec<f64>>,
    /// Its smallest value on the points.
    pub min: f64,
    /// Its largest.
    pub max: f64,
}

/// The characterised D-critical set.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CriticalSet {
    /// The system's name.
    pub system: String,
    /// The box searched, one `NAME=LO:HI` per axis.
    pub domain: Vec<String>,
    /// Starts sampled.
    pub starts: usize,
    /// Starts that converged to a point of `C` inside the box.
    pub converged: usize,
    /// The distinct points found.
    pub points: Vec<CriticalPoint>,
    /// `(dimension, number of points)`.
    pub dimensions: Vec<(usize, usize)>,
    /// Per scalar coordinate, what it does on the points.
    pub coordinates: Vec<CoordinateSummary>,
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn residual(probe: &Probe, q: &[f64]) -> Result<Vec<f64>, nhpid_runtime::SystemError> {
    Ok(probe.projected_gradient(q)?.1)
}

/// Levenberg–Marquardt on `P_{D*} dV` from `q`; the final point and residual norm.
pub fn solve(probe: &Probe, q0: &[f64], tol: f64, max_iters: usize) -> (Vec<f64>, f64) {
    let n = probe.dim();
    let mut q = q0.to_vec();
    let Ok(mut r) = residual(probe, &q) else {
        return (q, f64::INFINITY);
    };
    let mut damping = 1e-3;
    for _ in 0..max_iters {
        if norm(&r) <= tol {
            break;
        }
        let Ok(j) = probe.frame_jacobian(&q, |p| residual(probe, p)) else {
            break;
        };
        let rv = DVector::from_column_slice(&r);
        let jtj = j.transpose() * &j;
        let jtr = j.transpose() * rv;
        let mut improved = false;
        for _ in 0..12 {
            let scale = jtj.diagonal().max().max(1e-12);
            let m = &jtj + DMatrix::identity(n, n) * (damping * scale);
            let Some(step) = m.lu().solve(&(-&jtr)) else {
                damping *= 10.0;
                continue;
            };
            let qn = probe.moved(&q, step.as_slice(), 1.0);
            if let Ok(rn) = residual(probe, &qn)
                && norm(&rn) < norm(&r)
            {
                q = qn;
                r = rn;
                damping = (damping / 3.0).max(1e-12);
                improved = true;
                break;
            }
            damping *= 4.0;
        }
        if !improved {
            break;
        }
    }
    let res = norm(&r);
    (q, res)
}

fn wrap_angles(probe: &Probe, q: &mut [f64]) {
    let pi = std::f64::consts::PI;
    for c in Domain::angle_slots(probe.layout()) {
        let mut a = (q[c] + pi).rem_euclid(2.0 * pi) - pi;
        if a <= -pi + 1e-6 {
            a += 2.0 * pi;
        }
        q[c] = a;
    }
}

/// `(local dimension, tangent basis of C)` at a point of `C`: the right singular vectors of `∂r`
/// whose singular values are below `rank_tol·max(σ_max, 1)`.
fn tangent(
    probe: &Probe,
    q: &[f64],
    rank_tol: f64,
) -> Result<(usize, DMatrix<f64>), AnalysisError> {
    let n = probe.dim();
    let j = probe.frame_jacobian(q, |p| residual(probe, p))?;
    let svd = j.svd(false, true);
    let smax = svd.singular_values.max().max(1.0);
    let small: Vec<usize> = (0..n)
        .filter(|&i| svd.singular_values[i] <= rank_tol * smax)
        .collect();
    let vt = svd.v_t.expect("v_t computed");
    Ok((
        small.len(),
        DMatrix::from_fn(n, small.len(), |r, c| vt[(small[c], r)]),
    ))
}

/// Descend `V` along `C` from a point of `C`: steps along the tangent directions against `dV`,
/// each projected back onto `C`, with a backtracking step size.
fn descend(probe: &Probe, q0: &[f64], opts: &CriticalOptions) -> Result<Vec<f64>, AnalysisError> {
    let mut q = q0.to_vec();
    let mut v = probe.morse(&q)?;
    let mut eta = 0.5;
    for _ in 0..200 {
        let (_, t) = tangent(probe, &q, opts.rank_tol)?;
        if t.ncols() == 0 {
            break;
        }
        let dv = DVector::from_column_slice(&probe.morse_differential(&q)?);
        let g = &t * (t.transpose() * dv);
        if g.norm() < 1e-10 {
            break;
        }
        let mut moved = false;
        while eta > 1e-10 {
            let (qn, rn) = solve(probe, &probe.moved(&q, g.as_slice(), -eta), opts.tol, 30);
            if rn <= opts.tol.max(1e-9) && inside(&opts.domain, &qn) {
                let vn = probe.morse(&qn)?;
                if vn < v {
                    (q, v) = (qn, vn);
                    eta *= 1.5;
                    moved = true;
                    break;
                }
            }
            eta /= 3.0;
        }
        if !moved {
            break;
        }
    }
    Ok(q)
}

fn inside(domain: &Domain, q: &[f64]) -> bool {
    domain.axes.iter().all(|a| match a {
        Axis::Scalar { slot, range, .. } => {
            q[*slot] >= range.lo - 1e-9 && q[*slot] <= range.hi + 1e-9
        }
        _ => true,
    })
}

/// Characterise the D-critical set over a domain.
pub fn critical_set(probe: &Probe, opts: &CriticalOptions) -> Result<CriticalSet, AnalysisError> {
    probe.regulating("the D-critical set")?;
    if opts.starts == 0 {
        return Err(AnalysisError::Invalid("--starts must be at least 1".into()));
    }
    if !(opts.tol > 0.0 && opts.tol.is_finite()) {
        return Err(AnalysisError::Invalid(format!(
            "--tol must be a positive number, got {}",
            opts.tol
        )));
    }
    let layout = probe.layout().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut found: Vec<(Vec<f64>, f64, DMatrix<f64>, usize)> = Vec::new();
    for _ in 0..opts.starts {
        let (q0, _, _) = opts.domain.sample(&layout, &mut rng);
        let (mut q, res) = solve(probe, &q0, opts.tol, opts.max_iters);
        if res > opts.tol {
            continue;
        }
        wrap_angles(probe, &mut q);
        if !inside(&opts.domain, &q) {
            continue;
        }
        let (dim, t) = tangent(probe, &q, opts.rank_tol)?;
        found.push((q, res, t, dim));
    }
    let converged = found.len();
    // Minima of V on C: descend along C from (up to 16 of) the points found.
    let mut minima = Vec::new();
    for f in found.iter().take(16) {
        let mut q = descend(probe, &f.0, opts)?;
        wrap_angles(probe, &mut q);
        let res = norm(&residual(probe, &q)?);
        let (dim, t) = tangent(probe, &q, opts.rank_tol)?;
        minima.push((q, res, t, dim));
    }
    let split = found.len();
    found.extend(minima);
    // Deduplicate (points within 1e-6; minima within 1e-4, the descent's accuracy).
    let mut unique: Vec<(Vec<f64>, f64, DMatrix<f64>, usize)> = Vec::new();
    for (k, f) in found.into_iter().enumerate() {
        let radius = if k < split { 1e-6 } else { 1e-4 };
        if !unique.iter().any(|u| {
            u.0.iter()
                .zip(&f.0)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
                < radius
        }) {
            unique.push(f);
        }
    }
    let morse: Vec<f64> = unique
        .iter()
        .map(|u| probe.morse(&u.0))
        .collect::<Result<_, _>>()?;
    let vmin = morse.iter().copied().fold(f64::INFINITY, f64::min);
    let mut points = Vec::new();
    for ((q, res, t, dim), v) in unique.into_iter().zip(morse) {
        let mut local_min = true;
        for c in 0..t.ncols() {
            let dir: Vec<f64> = t.column(c).iter().copied().collect();
            for s in [1e-2, -1e-2] {
                let (qs, rs) = solve(probe, &probe.moved(&q, &dir, s), opts.tol, 30);
                if rs <= 1e-8 && probe.morse(&qs)? < v - 1e-7 * (1.0 + v.abs()) {
                    local_min = false;
                }
            }
        }
        points.push(CriticalPoint {
            at: describe_config(probe, &q),
            residual: res,
            dimension: dim,
            morse: v,
            local_min,
            global_min: v <= vmin + 1e-6 * (1.0 + vmin.abs()),
            q,
        });
    }
    let mut dimensions: Vec<(usize, usize)> = Vec::new();
    for p in &points {
        match dimensions.iter_mut().find(|d| d.0 == p.dimension) {
            Some(d) => d.1 += 1,
            None => dimensions.push((p.dimension, 1)),
        }
    }
    dimensions.sort();
    // every scalar axis (coordinates, positions and headings of rigid motions), not rotations
    let coordinates = Domain::default_for(&layout)
        .axes
        .iter()
        .filter_map(|a| match a {
            Axis::Scalar { name, slot, .. } if !points.is_empty() => Some((name, *slot)),
            _ => None,
        })
        .map(|(name, c)| summarize(name, points.iter().map(|p| p.q[c]).collect()))
        .collect();
    Ok(CriticalSet {
        system: probe.system().name().to_string(),
        domain: opts.domain.describe(),
        starts: opts.starts,
        converged,
        points,
        dimensions,
        coordinates,
    })
}

fn summarize(name: &str, mut xs: Vec<f64>) -> CoordinateSummary {
    xs.sort_by(f64::total_cmp);
    let mut clusters: Vec<Vec<f64>> = Vec::new();
    for x in &xs {
        match clusters.last_mut() {
            Some(c) if (x - c[c.len() - 1]).abs() < 1e-6 => c.push(*x),
            _ => clusters.push(vec![*x]),
        }
    }
    let values = (clusters.len() <= 4 && xs.len() > clusters.len()).then(|| {
        clusters
            .iter()
            .map(|c| {
                let m = c.iter().sum::<f64>() / c.len() as f64;
                if m.abs() < 1e-8 { 0.0 } else { m }
            })
            .collect()
    });
    CoordinateSummary {
        name: name.to_string(),
        values,
        min: xs.first().copied().unwrap_or(f64::NAN),
        max: xs.last().copied().unwrap_or(f64::NAN),
    }
}

/// The text report.
pub fn report(c: &CriticalSet) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "critical {}: C = {{P_D* dV = 0}}", c.system);
    let _ = writeln!(out, "  χ₀: {}", c.domain.join(", "));
    let _ = writeln!(
        out,
        "  {} starts, {} converged inside the box, {} distinct points",
        c.starts,
        c.converged,
        c.points.len()
    );
    if c.points.is_empty() {
        let _ = writeln!(
            out,
            "  no point of C found in χ₀: widen the box (--box NAME=LO:HI) or add starts (--starts N)"
        );
        return out;
    }
    for (d, k) in &c.dimensions {
        let _ = writeln!(out, "  local dimension {d}: {k} points");
    }
    for s in &c.coordinates {
        match &s.values {
            Some(v) => {
                let vs: Vec<String> = v
                    .iter()
                    .map(|x| super::domain::fmt_num(round(*x)))
                    .collect();
                let _ = writeln!(out, "  {} ∈ {{{}}} on every point", s.name, vs.join(", "));
            }
            None => {
                let _ = writeln!(out, "  {} varies over [{:.4}, {:.4}]", s.name, s.min, s.max);
            }
        }
    }
    let mut shown: Vec<&CriticalPoint> = c.points.iter().filter(|p| p.local_min).collect();
    shown.sort_by(|a, b| a.morse.total_cmp(&b.morse));
    let _ = writeln!(
        out,
        "  local minima of V on C: {} of {} points; lowest:",
        shown.len(),
        c.points.len()
    );
    for p in shown.iter().take(5) {
        let _ = writeln!(
            out,
            "    V = {:.6e}{}  dim {}  at {}",
            p.morse,
            if p.global_min { " (global)" } else { "" },
            p.dimension,
            p.at
        );
    }
    out
}

/// Round to 9 digits (so `π` prints as `π`).
fn round(x: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if ((x / pi).round() * pi - x).abs() < 1e-7 {
        (x / pi).round() * pi
    } else {
        (x * 1e9).round() / 1e9
    }
}
