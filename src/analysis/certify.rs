//! The gain certificate: the paper's constants `λ`, `μ` over `χ₀`, its main theorem's gain
//! conditions (`thmcldinv`) with margins and proposed gains, and a direct check of `W` and `Ẇ`.

use super::AnalysisError;
use super::domain::Domain;
use super::optimize::maximize;
use super::probe::{Probe, RateSource};
use nalgebra::DVector;
use nhpid_runtime::{FactorKind, LyapunovConstants, SimOptions, State, System, simulate, so3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;

/// PID gains `(k_P, k_D, k_I)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gains {
    pub kp: f64,
    pub kd: f64,
    pub ki: f64,
}

/// How [`certify`] samples and checks.
#[derive(Clone, Debug)]
pub struct CertifyOptions {
    /// The compact set `χ₀` of configurations.
    pub domain: Domain,
    /// Deterministic samples of `χ₀` for each supremum.
    pub samples: usize,
    /// Nelder–Mead refinements, started from the best samples.
    pub refine: usize,
    /// Iterations of each refinement.
    pub refine_iters: usize,
    pub seed: u64,
    /// Constants of `W`; `None` derives them from the proof (see [`default_constants`]).
    pub lyapunov: Option<LyapunovConstants>,
    /// Samples of `χ₀ × D × D` for the direct check.
    pub direct_samples: usize,
    /// Largest `|ζ|` (metric norm) of the sampled velocities and integral errors.
    pub radius: f64,
    /// Simulated runs for the direct check (the spec's initial state, then random ones at rest).
    pub runs: usize,
    pub t_end: f64,
    /// Safety factor of proposed gains.
    pub safety: f64,
    /// Constants `(λ, μ)` claimed elsewhere (the paper's unicycle: `(4, 1)`), checked beside ours.
    pub compare: Option<(f64, f64)>,
}

impl CertifyOptions {
    /// Defaults on a domain: 300 samples, 4 refinements of 200 iterations, seed 0, 200 direct
    /// samples of radius 1, 3 runs to `t = 10`, safety factor 1.5.
    pub fn new(domain: Domain) -> CertifyOptions {
        CertifyOptions {
            domain,
            samples: 300,
            refine: 4,
            refine_iters: 200,
            seed: 0,
            lyapunov: None,
            direct_samples: 200,
            radius: 1.0,
            runs: 3,
            t_end: 10.0,
            safety: 1.5,
            compare: None,
        }
    }
}

/// A supremum and where it is attained.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Extremum {
    pub value: f64,
    /// The maximiser (flat configuration).
    pub q: Vec<f64>,
    /// The maximiser, readable (`x = …, theta = …`, rotations as rotation vectors).
    pub at: String,
}

/// The main theorem's conditions for one set of gains and constants, at the best `κ`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct GainCheck {
    pub gains: Gains,
    pub lambda: f64,
    pub mu: f64,
    /// The `κ ∈ (0, 2/μ)` with the best smaller margin, and `δ = κμ − 1`.
    pub kappa: f64,
    pub delta: f64,
    /// `k_D³(1 − δ²)/μ`, the upper bound on `k_I`.
    pub ki_bound: f64,
    /// `max[2κk_D², (λk_I²/(2k_D⁴))(1 + √(1 + 4k_D³(k_I² + 4κ²k_D⁶)/(λk_I³)))]`, the lower bound on `k_P`.
    pub kp_bound: f64,
    /// `1 − k_I/ki_bound` (positive when the condition holds).
    pub ki_margin: f64,
    /// `1 − kp_bound/k_P` (positive when the condition holds).
    pub kp_margin: f64,
    pub kd_ok: bool,
    pub pass: bool,
}

/// The outcome of the direct check at one state.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StatePoint {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub z: Vec<f64>,
    pub value: f64,
    pub at: String,
}

/// `W` and `Ẇ` along one simulated run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunCheck {
    pub initial: String,
    pub converged_residual: f64,
    pub w_monotone: bool,
    pub max_w_dot: f64,
    pub w_start: f64,
    pub w_end: f64,
    pub error: Option<String>,
}

/// The direct check of `W > 0`, `Ẇ ≤ 0`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DirectCheck {
    pub constants: LyapunovConstants,
    /// Whether the constants were derived (`true`) or given.
    pub derived: bool,
    pub rate_source: RateSource,
    pub samples: usize,
    pub w_positive: usize,
    pub w_dot_nonpositive: usize,
    pub min_w: Option<StatePoint>,
    pub max_w_dot: Option<StatePoint>,
    pub runs: Vec<RunCheck>,
    /// `W > 0` and `Ẇ ≤ 0` at every sample and along every run.
    pub holds: bool,
}

/// The full certificate.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Certificate {
    pub system: String,
    pub domain: Vec<String>,
    pub samples: usize,
    pub refine: usize,
    pub lambda: Extremum,
    /// Largest `|eigenvalue|` of the symmetrised `B` relative to the metric on `D`.
    pub mu_sym: Extremum,
    /// Largest operator norm of `B` relative to the metric on `D` (bounds every use of `μ`).
    pub mu_op: Extremum,
    /// Smallest `V` seen (a D-polar Morse function has minimum 0).
    pub min_v: f64,
    /// The theorem with `λ` and `μ = mu_op` (the verdict).
    pub check: GainCheck,
    /// The theorem with `μ = mu_sym`.
    pub check_sym: GainCheck,
    /// The theorem with the compared constants, if any.
    pub check_compare: Option<GainCheck>,
    /// Gains that satisfy the theorem (same `k_D`), when the spec's fail, and their check.
    pub proposal: Option<GainCheck>,
    pub direct: DirectCheck,
    /// Why the theorem does not apply to this closed loop (its check (1) is then no
    /// certificate); empty when it applies.
    pub not_applicable: Vec<String>,
}

impl Certificate {
    /// Whether the paper's check certifies these gains: it applies and passes.
    pub fn certified(&self) -> bool {
        self.not_applicable.is_empty() && self.check.pass
    }
}

/// `k_D³ κ (2 − κμ)`, which is `k_D³(1 − δ²)/μ` with `δ = κμ − 1` (and stays finite at `μ = 0`).
fn ki_bound(g: &Gains, mu: f64, kappa: f64) -> f64 {
    g.kd.powi(3) * kappa * (2.0 - kappa * mu)
}

/// The theorem's lower bound on `k_P`, in a form finite at `λ = 0` and `k_I = 0`:
/// `a + √(a² + λk_I(k_I² + 4κ²k_D⁶)/k_D⁵)` with `a = λk_I²/(2k_D⁴)`.
fn kp_bound(g: &Gains, lambda: f64, kappa: f64) -> f64 {
    let (kd, ki) = (g.kd, g.ki);
    let a = lambda * ki * ki / (2.0 * kd.powi(4));
    let t = a
        + (a * a + lambda * ki * (ki * ki + 4.0 * kappa * kappa * kd.powi(6)) / kd.powi(5)).sqrt();
    (2.0 * kappa * kd * kd).max(t)
}

fn kappa_grid(mu: f64) -> Vec<f64> {
    const N: usize = 4000;
    if mu > 1e-12 {
        (0..N)
            .map(|i| (i as f64 + 0.5) / N as f64 * 2.0 / mu)
            .collect()
    } else {
        (0..N)
            .map(|i| 10f64.powf(-6.0 + 12.0 * i as f64 / N as f64))
            .collect()
    }
}

fn check_at(g: &Gains, lambda: f64, mu: f64, kappa: f64) -> GainCheck {
    let kib = ki_bound(g, mu, kappa);
    let kpb = kp_bound(g, lambda, kappa);
    let ki_margin = if g.ki > 0.0 { 1.0 - g.ki / kib } else { -1.0 };
    let kp_margin = 1.0 - kpb / g.kp;
    let kd_ok = g.kd > 0.0;
    GainCheck {
        gains: *g,
        lambda,
        mu,
        kappa,
        delta: kappa * mu - 1.0,
        ki_bound: kib,
        kp_bound: kpb,
        ki_margin,
        kp_margin,
        kd_ok,
        pass: kd_ok && g.ki > 0.0 && g.kp > 0.0 && ki_margin > 0.0 && kp_margin > 0.0,
    }
}

/// Check the main theorem's gain conditions, choosing `κ ∈ (0, 2/μ)` for the largest smaller
/// relative margin.
///
/// ```
/// use nhpid::analysis::{Gains, check_gains};
/// let c = check_gains(Gains { kp: 20.0, kd: 2.0, ki: 0.5 }, 4.0, 1.0);
/// assert!(c.pass);
/// let c = check_gains(Gains { kp: 0.1, kd: 2.0, ki: 0.5 }, 4.0, 1.0);
/// assert!(!c.pass && c.kp_margin < 0.0);
/// ```
pub fn check_gains(g: Gains, lambda: f64, mu: f64) -> GainCheck {
    if g.kd.is_nan() || g.kd <= 0.0 {
        return check_at(&g, lambda, mu, 1.0 / mu.max(1e-12));
    }
    kappa_grid(mu)
        .into_iter()
        .map(|k| check_at(&g, lambda, mu, k))
        .max_by(|a, b| {
            a.ki_margin
                .min(a.kp_margin)
                .total_cmp(&b.ki_margin.min(b.kp_margin))
        })
        .expect("non-empty grid")
}

/// Gains that satisfy the theorem with safety factor `s > 1`: `k_D` kept (1 if not positive),
/// `k_I` lowered to at most `ki_bound/s`, `k_P` raised to at least `s·kp_bound`, at the `κ` that
/// changes the gains least (in `|log|` ratio).
pub fn propose_gains(g: Gains, lambda: f64, mu: f64, s: f64) -> Gains {
    let kd = if g.kd > 0.0 { g.kd } else { 1.0 };
    let base = Gains { kd, ..g };
    let cost = |a: f64, b: f64| if b > 0.0 { (a / b).ln().abs() } else { 10.0 };
    kappa_grid(mu)
        .into_iter()
        .map(|k| {
            let bound = ki_bound(&base, mu, k) / s;
            let ki = if g.ki > 0.0 {
                g.ki.min(bound)
            } else {
                bound / 2.0
            };
            let kp = g.kp.max(s * kp_bound(&Gains { ki, ..base }, lambda, k));
            let c = cost(ki, g.ki) + cost(kp, g.kp);
            (Gains { kp, kd, ki }, c)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("non-empty grid")
        .0
}

/// The constants of `W` the proof suggests: the choice that cancels the cross terms of the
/// lemma's bound on `−Ẇ` — `β = αk_D`, `γ = αk_I + βk_P`, `σ = (k_I + βk_D)/μ` — with `α` the
/// geometric mean of its admissible interval `(k_I/(μk_P − k_D²), k_D/μ)` (halved until the
/// lower bound of `W` in lemma `Wlowerboundlemma` is positive definite).
pub fn default_constants(g: Gains, lambda: f64, mu: f64) -> LyapunovConstants {
    let mu = mu.max(1e-3);
    let hi = g.kd / mu;
    let lo = if mu * g.kp > g.kd * g.kd {
        g.ki / (mu * g.kp - g.kd * g.kd)
    } else {
        hi
    };
    let mut alpha = if lo < hi && lo > 0.0 {
        (lo * hi).sqrt()
    } else {
        hi / 2.0
    };
    let make = |alpha: f64| {
        let beta = alpha * g.kd;
        LyapunovConstants {
            alpha,
            beta,
            gamma: alpha * g.ki + beta * g.kp,
            sigma: (g.ki + beta * g.kd) / mu,
        }
    };
    for _ in 0..30 {
        let c = make(alpha);
        let m = nalgebra::Matrix3::new(
            g.kp / (2.0 * lambda.max(1e-12)),
            c.alpha / 2.0,
            c.sigma / 2.0,
            c.alpha / 2.0,
            0.5,
            c.beta / 2.0,
            c.sigma / 2.0,
            c.beta / 2.0,
            c.gamma / 2.0,
        );
        if m.cholesky().is_some() {
            return c;
        }
        alpha /= 2.0;
    }
    make(alpha)
}

/// A configuration (and optionally frame vectors) in readable form.
pub fn describe_config(probe: &Probe, q: &[f64]) -> String {
    let mut parts = Vec::new();
    for (c, _, f) in probe.layout().offsets() {
        match f.kind {
            FactorKind::SO3 => {
                let w = so3::log(&so3::from_row_slice(&q[c..c + 9]));
                parts.push(format!(
                    "{} = rotvec({:.4}, {:.4}, {:.4})",
                    f.name, w[0], w[1], w[2]
                ));
            }
            _ => parts.push(format!("{} = {:.6}", f.name, q[c])),
        }
    }
    parts.join(", ")
}

fn describe_state(probe: &Probe, q: &[f64], v: &[f64], z: &[f64]) -> String {
    let f = |x: &[f64]| {
        x.iter()
            .map(|a| format!("{a:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{}; v = [{}]; z = [{}]",
        describe_config(probe, q),
        f(v),
        f(z)
    )
}

/// The supremum of `f` (salted stream `salt` of the seed) over the configurations of `χ₀`: the best of `samples` deterministic
/// samples, then Nelder–Mead (in frame coordinates `q = q₀·exp(p)`, scalars clamped to the box)
/// from the best `refine` of them.
pub fn sup_of(
    probe: &Probe,
    opts: &CertifyOptions,
    salt: u64,
    f: &dyn Fn(&[f64]) -> f64,
) -> Extremum {
    let layout = probe.layout();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(salt);
    let mut pts: Vec<(Vec<f64>, f64)> = (0..opts.samples.max(1))
        .map(|_| {
            let (q, _, _) = opts.domain.sample(layout, &mut rng);
            let y = f(&q);
            (q, if y.is_finite() { y } else { f64::NEG_INFINITY })
        })
        .collect();
    pts.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut best = pts[0].clone();
    let n = probe.dim();
    for (q0, _) in pts.iter().take(opts.refine) {
        let at = |p: &[f64]| {
            let mut q = probe.moved(q0, p, 1.0);
            opts.domain.clamp(&mut q);
            q
        };
        let g = |p: &[f64]| f(&at(p));
        let (p, y) = maximize(&g, &vec![0.0; n], 0.1, opts.refine_iters);
        if y > best.1 {
            best = (at(&p), y);
        }
    }
    Extremum {
        value: best.1,
        at: describe_config(probe, &best.0),
        q: best.0,
    }
}

/// `λ(q) = |P_D grad V|²/(2V)` (metric norm: `|u|² = u·P_{D*}dV`), `-∞` where `V ≤ 1e-12`.
pub fn lambda_at(probe: &Probe, q: &[f64]) -> f64 {
    let (Ok(v), Ok((u, pdv))) = (probe.morse(q), probe.projected_gradient(q)) else {
        return f64::NEG_INFINITY;
    };
    if v <= 1e-12 {
        return f64::NEG_INFINITY;
    }
    u.iter().zip(&pdv).map(|(a, b)| a * b).sum::<f64>() / (2.0 * v)
}

/// `(largest |eig| of sym B, operator norm of B)` at `q`, `B` in a `G`-orthonormal basis of `D`.
pub fn mu_at(probe: &Probe, q: &[f64]) -> (f64, f64) {
    let Ok(b) = probe.hessian_form(q) else {
        return (f64::NEG_INFINITY, f64::NEG_INFINITY);
    };
    if b.is_empty() {
        return (0.0, 0.0);
    }
    let sym = (&b + b.transpose()) * 0.5;
    let eig = sym
        .symmetric_eigenvalues()
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let op = b.singular_values().iter().fold(0.0f64, |m, x| m.max(*x));
    (eig, op)
}

/// Run the certificate on a probe (its current gains and parameters).
pub fn certify(
    probe: &Probe,
    initial: &State,
    opts: &CertifyOptions,
) -> Result<Certificate, AnalysisError> {
    let [kp, kd, ki] = probe.gains();
    let gains = Gains { kp, kd, ki };
    let lambda = sup_of(probe, opts, 1, &|q| lambda_at(probe, q));
    if !lambda.value.is_finite() {
        return Err(AnalysisError::Invalid(
            "λ = sup |P_D grad V|²/(2V) is undefined on this χ₀: V ≤ 1e-12 at every sample \
             (a box that is only the set point?); widen --box"
                .into(),
        ));
    }
    let mu_sym = sup_of(probe, opts, 2, &|q| mu_at(probe, q).0);
    let mu_op = sup_of(probe, opts, 2, &|q| mu_at(probe, q).1);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(3);
    let min_v = (0..opts.samples)
        .filter_map(|_| {
            probe
                .morse(&opts.domain.sample(probe.layout(), &mut rng).0)
                .ok()
        })
        .fold(f64::INFINITY, f64::min);
    if min_v < -1e-12 {
        return Err(AnalysisError::Invalid(format!(
            "the Morse function is negative on χ₀ (min V = {min_v:.3e}): the theorem needs V ≥ 0 \
             with V = 0 at the set point, and λ = sup |P_D grad V|²/(2V) is meaningless otherwise"
        )));
    }
    let check = check_gains(gains, lambda.value, mu_op.value);
    let check_sym = check_gains(gains, lambda.value, mu_sym.value);
    let check_compare = opts.compare.map(|(l, m)| check_gains(gains, l, m));
    let proposal = (!check.pass).then(|| {
        let g = propose_gains(gains, lambda.value, mu_op.value, opts.safety);
        check_gains(g, lambda.value, mu_op.value)
    });
    let direct = direct_check(probe, initial, opts, &gains, lambda.value, mu_op.value)?;
    Ok(Certificate {
        system: probe.system().name().to_string(),
        domain: opts.domain.describe(),
        samples: opts.samples,
        refine: opts.refine,
        lambda,
        mu_sym,
        mu_op,
        min_v,
        check,
        check_sym,
        check_compare,
        proposal,
        direct,
        not_applicable: probe.theorem_exceptions(),
    })
}

/// Tolerance of `Ẇ ≤ 0` (the difference quotient's round-off) and of `W` decreasing.
fn rate_tol(probe: &Probe, w: f64) -> f64 {
    match probe.rate_source() {
        RateSource::Block => 1e-10 * (1.0 + w.abs()),
        RateSource::CentralDifference => 1e-7 * (1.0 + w.abs()),
    }
}

/// A vector of `D(q)` with metric norm uniform in `[0, r]`, random direction.
fn random_in_d(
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

fn direct_check(
    probe: &Probe,
    initial: &State,
    opts: &CertifyOptions,
    gains: &Gains,
    lambda: f64,
    mu: f64,
) -> Result<DirectCheck, AnalysisError> {
    let (constants, derived) = match opts.lyapunov {
        Some(c) => (c, false),
        None => (default_constants(*gains, lambda, mu), true),
    };
    let layout = probe.layout();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(4);
    let (mut w_positive, mut w_dot_nonpositive) = (0, 0);
    let mut min_w: Option<StatePoint> = None;
    let mut max_w_dot: Option<StatePoint> = None;
    let point = |q: &[f64], v: &[f64], z: &[f64], value: f64| StatePoint {
        q: q.to_vec(),
        v: v.to_vec(),
        z: z.to_vec(),
        value,
        at: describe_state(probe, q, v, z),
    };
    for _ in 0..opts.direct_samples {
        let (q, _, _) = opts.domain.sample(layout, &mut rng);
        let v = random_in_d(probe, &q, opts.radius, &mut rng)?;
        let z = random_in_d(probe, &q, opts.radius, &mut rng)?;
        let w = probe.lyapunov(&q, &v, &z, &constants)?;
        let wd = probe.lyapunov_rate(&q, &v, &z, &constants)?;
        if w > 0.0 {
            w_positive += 1;
        }
        if wd <= rate_tol(probe, w) {
            w_dot_nonpositive += 1;
        }
        if min_w.as_ref().is_none_or(|p| w < p.value) {
            min_w = Some(point(&q, &v, &z, w));
        }
        if max_w_dot.as_ref().is_none_or(|p| wd > p.value) {
            max_w_dot = Some(point(&q, &v, &z, wd));
        }
    }
    let mut runs = Vec::new();
    for i in 0..opts.runs {
        let x0 = if i == 0 {
            initial.clone()
        } else {
            let (q, _, _) = opts.domain.sample(layout, &mut rng);
            State {
                q,
                v: vec![0.0; layout.dim()],
                z: vec![0.0; layout.dim()],
            }
        };
        runs.push(check_run(probe, &x0, opts.t_end, &constants));
    }
    let holds = w_positive == opts.direct_samples
        && w_dot_nonpositive == opts.direct_samples
        && runs.iter().all(|r| {
            r.error.is_none() && r.w_monotone && r.max_w_dot <= rate_tol(probe, r.w_start)
        });
    Ok(DirectCheck {
        constants,
        derived,
        rate_source: probe.rate_source(),
        samples: opts.direct_samples,
        w_positive,
        w_dot_nonpositive,
        min_w,
        max_w_dot,
        runs,
        holds,
    })
}

/// Simulate one run and follow `W` and `Ẇ` at 201 report times.
pub fn check_run(probe: &Probe, x0: &State, t_end: f64, c: &LyapunovConstants) -> RunCheck {
    let initial = describe_config(probe, &x0.q);
    let fail = |e: String| RunCheck {
        initial: initial.clone(),
        converged_residual: f64::NAN,
        w_monotone: false,
        max_w_dot: f64::NAN,
        w_start: f64::NAN,
        w_end: f64::NAN,
        error: Some(e),
    };
    let opts = SimOptions::new(t_end)
        .with_lyapunov(*c)
        .with_tolerances(1e-9, 1e-11)
        .with_dt(2e-3);
    let traj = match simulate(probe.system(), x0, &opts) {
        Ok(t) => t,
        Err(e) => return fail(e.to_string()),
    };
    let ws: Vec<f64> = traj.samples.iter().filter_map(|s| s.lyapunov).collect();
    let w_monotone = ws
        .windows(2)
        .all(|p| p[1] <= p[0] + 1e-9 * (1.0 + p[0].abs()));
    let mut max_w_dot = f64::NEG_INFINITY;
    for s in &traj.samples {
        match probe.lyapunov_rate(&s.state.q, &s.state.v, &s.state.z, c) {
            Ok(r) => max_w_dot = max_w_dot.max(r),
            Err(e) => return fail(e.to_string()),
        }
    }
    let last = traj.last();
    let residual = probe
        .projected_gradient(&last.state.q)
        .map(|(_, p)| p.iter().map(|x| x * x).sum::<f64>().sqrt())
        .unwrap_or(f64::NAN);
    RunCheck {
        initial,
        converged_residual: residual,
        w_monotone,
        max_w_dot,
        w_start: ws.first().copied().unwrap_or(f64::NAN),
        w_end: ws.last().copied().unwrap_or(f64::NAN),
        error: None,
    }
}

fn pct(x: f64) -> String {
    format!("{:.1}%", 100.0 * x)
}

fn write_check(out: &mut String, c: &GainCheck) {
    let g = &c.gains;
    let _ = writeln!(
        out,
        "      κ = {:.4} (δ = {:.4}, κ ∈ (0, 2/μ = {:.4}))",
        c.kappa,
        c.delta,
        if c.mu > 0.0 {
            2.0 / c.mu
        } else {
            f64::INFINITY
        }
    );
    let _ = writeln!(
        out,
        "      0 < k_D = {}: {}",
        g.kd,
        if c.kd_ok { "holds" } else { "FAILS" }
    );
    let _ = writeln!(
        out,
        "      0 < k_I = {} < k_D³(1−δ²)/μ = {:.4}: {} (margin {})",
        g.ki,
        c.ki_bound,
        if c.ki_margin > 0.0 && g.ki > 0.0 {
            "holds"
        } else {
            "FAILS"
        },
        pct(c.ki_margin)
    );
    let _ = writeln!(
        out,
        "      k_P = {} > {:.4}: {} (margin {})",
        g.kp,
        c.kp_bound,
        if c.kp_margin > 0.0 { "holds" } else { "FAILS" },
        pct(c.kp_margin)
    );
    let _ = writeln!(out, "      => {}", if c.pass { "PASS" } else { "FAIL" });
}

/// The text report of a certificate.
pub fn report(c: &Certificate) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "certify {}", c.system);
    let _ = writeln!(
        out,
        "  χ₀: {}   ({} samples, Nelder–Mead from the best {})",
        c.domain.join(", "),
        c.samples,
        c.refine
    );
    let _ = writeln!(out, "  min V on χ₀ (sampled)          {:.3e}", c.min_v);
    let _ = writeln!(
        out,
        "  λ = sup |P_D grad V|²/(2V)      {:.6}   at {}",
        c.lambda.value, c.lambda.at
    );
    let _ = writeln!(
        out,
        "  μ_sym = sup |eig sym B|_D       {:.6}   at {}",
        c.mu_sym.value, c.mu_sym.at
    );
    let _ = writeln!(
        out,
        "  μ_op  = sup ‖B‖_D               {:.6}   at {}",
        c.mu_op.value, c.mu_op.at
    );
    let _ = writeln!(
        out,
        "    (B(ζ, ξ) = ⟨ζ, ∇_ξ P_D grad V⟩ on D, relative to the metric)"
    );
    let g = &c.check.gains;
    let _ = writeln!(
        out,
        "  gains k_P = {}, k_D = {}, k_I = {}",
        g.kp, g.kd, g.ki
    );
    let _ = writeln!(out, "  (1) theorem thmcldinv with λ and μ = μ_op:");
    for why in &c.not_applicable {
        let _ = writeln!(
            out,
            "      the theorem does not apply: {why}; its conditions below certify nothing"
        );
    }
    write_check(&mut out, &c.check);
    let _ = writeln!(out, "    with μ = μ_sym:");
    write_check(&mut out, &c.check_sym);
    if let Some(cc) = &c.check_compare {
        let _ = writeln!(
            out,
            "    with the compared constants λ = {}, μ = {}:",
            cc.lambda, cc.mu
        );
        write_check(&mut out, cc);
        let _ = writeln!(
            out,
            "      computed λ is {:.4}× the compared, computed μ_op {:.4}× (μ_sym {:.4}×)",
            c.lambda.value / cc.lambda,
            c.mu_op.value / cc.mu,
            c.mu_sym.value / cc.mu
        );
    }
    if let Some(p) = &c.proposal {
        let _ = writeln!(
            out,
            "    proposed gains: kp = {:.4}, kd = {}, ki = {:.4}  (re-checked: {}, margins k_I {}, k_P {})",
            p.gains.kp,
            p.gains.kd,
            p.gains.ki,
            if p.pass { "PASS" } else { "FAIL" },
            pct(p.ki_margin),
            pct(p.kp_margin)
        );
    }
    let d = &c.direct;
    let k = &d.constants;
    let _ = writeln!(
        out,
        "  (2) direct check of W with α = {:.4}, β = {:.4}, γ = {:.4}, σ = {:.4} ({}; Ẇ by {}):",
        k.alpha,
        k.beta,
        k.gamma,
        k.sigma,
        if d.derived {
            "derived from the proof"
        } else {
            "given"
        },
        match d.rate_source {
            RateSource::Block => "the lyapunov_rate block",
            RateSource::CentralDifference => "central difference along the flow",
        }
    );
    if [k.alpha, k.beta, k.gamma, k.sigma]
        .iter()
        .any(|x| !(*x > 0.0))
    {
        let _ = writeln!(
            out,
            "      note: the theorem needs α, β, γ, σ > 0; with these constants W is not positive \
             definite in (v, z), so this check is inconclusive (pass --lyapunov A,B,G,S)"
        );
    }
    let _ = writeln!(
        out,
        "      {} samples of χ₀ × D × D: W > 0 at {}, Ẇ ≤ 0 at {}",
        d.samples, d.w_positive, d.w_dot_nonpositive
    );
    if let Some(p) = &d.min_w {
        let _ = writeln!(out, "      min W = {:.4e} at {}", p.value, p.at);
    }
    if let Some(p) = &d.max_w_dot {
        let _ = writeln!(out, "      max Ẇ = {:.4e} at {}", p.value, p.at);
    }
    for r in &d.runs {
        match &r.error {
            Some(e) => {
                let _ = writeln!(out, "      run from {}: failed: {e}", r.initial);
            }
            None => {
                let _ = writeln!(
                    out,
                    "      run from {}: W {:.4e} → {:.4e}, {}, max Ẇ {:.3e}, final |P_D* dV| {:.2e}",
                    r.initial,
                    r.w_start,
                    r.w_end,
                    if r.w_monotone {
                        "monotone"
                    } else {
                        "NOT monotone"
                    },
                    r.max_w_dot,
                    r.converged_residual
                );
            }
        }
    }
    let _ = writeln!(
        out,
        "      => W > 0 and Ẇ ≤ 0 {}",
        if d.holds {
            "hold on every sample and run"
        } else {
            "do NOT hold everywhere (see the worst points)"
        }
    );
    out
}
