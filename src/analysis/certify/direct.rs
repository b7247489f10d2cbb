//! The direct check of `W > 0`, `Ẇ ≤ 0` on `χ₀ × D × D`: random samples, the targeted search
//! where `Ẇ` is weakest, and simulated runs; every `Ẇ > 0` found is re-checked against round-off.

use super::super::AnalysisError;
use super::super::probe::{Probe, RateSource};
use super::CertifyOptions;
use super::confirm::{Finding, confirm, tolerance};
use super::rest::{RestPoint, rest_point};
use super::states::{St, big_n, config_inside, state_inside};
use super::sup::{describe_config, describe_state};
use super::targeted::{
    CriticalTarget, critical_points, critical_targets, multistart, random_states,
};
use nhpid_runtime::{LyapunovConstants, SimOptions, State, simulate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The outcome of the direct check at one state.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StatePoint {
    /// The configuration.
    pub q: Vec<f64>,
    /// The velocity.
    pub v: Vec<f64>,
    /// The integral error.
    pub z: Vec<f64>,
    /// The quantity checked there (`W` or `Ẇ`).
    pub value: f64,
    /// The state in words, for reports.
    pub at: String,
}

/// `W` and `Ẇ` along one simulated run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunCheck {
    /// The run's initial state in words.
    pub initial: String,
    /// `|P_{D*} dV|` at the run's end (small when it converged to `C`).
    pub converged_residual: f64,
    /// Whether `W` never rose between report times.
    pub w_monotone: bool,
    /// The largest `Ẇ` at the report times.
    pub max_w_dot: f64,
    /// `W` at the start.
    pub w_start: f64,
    /// `W` at the end.
    pub w_end: f64,
    /// The first report time at which the run's configuration is outside `χ₀`, if it leaves.
    pub leaves_at: Option<f64>,
    /// The first report time at which `|v|` or `|z|` exceeds the sampled radius (the run is
    /// then outside the sampled part of `χ₀ × D × D`, though still checked along the way).
    pub exceeds_radius_at: Option<f64>,
    /// The largest `Ẇ` at report times while inside `χ₀`, re-checked, when positive.
    pub finding: Option<Finding>,
    /// Where the run comes to rest.
    pub rest: Option<RestPoint>,
    /// Why the run failed, when it did.
    pub error: Option<String>,
}

/// The direct check.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DirectCheck {
    /// The constants `(α, β, γ, σ)` of `W` checked.
    pub constants: LyapunovConstants,
    /// Whether the constants are the proof's (`true`) or given.
    pub derived: bool,
    /// Where `Ẇ` came from (the model's block or a central difference).
    pub rate_source: RateSource,
    /// Random states sampled.
    pub samples: usize,
    /// How many of them had `W > 0`.
    pub w_positive: usize,
    /// How many had `Ẇ ≤ 0`.
    pub w_dot_nonpositive: usize,
    /// The sample with the smallest `W`.
    pub min_w: Option<StatePoint>,
    /// The sample with the largest `Ẇ`.
    pub max_w_dot: Option<StatePoint>,
    /// D-critical points of `χ₀` and the top eigenvalue of `Ẇ`'s `(v, z)` form at each.
    pub critical: Vec<CriticalTarget>,
    /// Nelder–Mead starts of the search for the largest `Ẇ/N`.
    pub starts: usize,
    /// The largest `Ẇ/N` the targeted search reached, and where.
    pub worst: Option<Finding>,
    /// Every distinct state with `Ẇ > 0` (or `W ≤ 0`) found, re-checked (largest `Ẇ/N` first).
    pub findings: Vec<Finding>,
    /// `W` and `Ẇ` along simulated runs from `χ₀`.
    pub runs: Vec<RunCheck>,
    /// No confirmed finding inside `χ₀` (samples, targeted search, runs), `W > 0` at every
    /// sample, and every run evaluated without error.
    pub holds: bool,
}

fn point(probe: &Probe, s: &St, value: f64) -> StatePoint {
    StatePoint {
        q: s.q.clone(),
        v: s.v.clone(),
        z: s.z.clone(),
        value,
        at: describe_state(probe, &s.q, &s.v, &s.z),
    }
}

fn close(a: &St, b: &St) -> bool {
    let d: f64 =
        a.q.iter()
            .zip(&b.q)
            .chain(a.v.iter().zip(&b.v))
            .chain(a.z.iter().zip(&b.z))
            .map(|(x, y)| (x - y).powi(2))
            .sum();
    d.sqrt() < 1e-4
}

/// The direct check with constants `c` (`derived`: they are the proof's).
pub fn direct_check(
    probe: &Probe,
    initial: &State,
    opts: &CertifyOptions,
    c: LyapunovConstants,
    derived: bool,
    mu: f64,
) -> Result<DirectCheck, AnalysisError> {
    let r = opts.radius;
    let rate =
        |s: &St| -> Result<f64, AnalysisError> { Ok(probe.lyapunov_rate(&s.q, &s.v, &s.z, &c)?) };
    let states = random_states(probe, &opts.domain, r, opts.seed, 4, opts.direct_samples)?;
    let (mut w_positive, mut w_dot_nonpositive) = (0, 0);
    let mut min_w: Option<StatePoint> = None;
    let mut max_w_dot: Option<StatePoint> = None;
    let mut candidates: Vec<(St, f64, &str)> = Vec::new();
    let mut scored: Vec<(St, f64)> = Vec::new();
    for s in &states {
        let w = probe.lyapunov(&s.q, &s.v, &s.z, &c)?;
        let wd = rate(s)?;
        let tol = tolerance(probe, s, &c, mu)?;
        if w > -tol {
            w_positive += 1;
        } else {
            candidates.push((s.clone(), f64::INFINITY, "w"));
        }
        if wd <= tol {
            w_dot_nonpositive += 1;
        }
        if min_w.as_ref().is_none_or(|p| w < p.value) {
            min_w = Some(point(probe, s, w));
        }
        if max_w_dot.as_ref().is_none_or(|p| wd > p.value) {
            max_w_dot = Some(point(probe, s, wd));
        }
        let n = big_n(probe, s)?;
        if n > 0.0 {
            scored.push((s.clone(), wd / n));
        }
    }
    // Targeted: the D-critical points and their worst (v, z) directions.
    let points = critical_points(probe, &opts.domain, opts.critical_starts, opts.seed, 24)?;
    let critical = critical_targets(probe, &points, r, &rate)?;
    // Multi-start: from the best samples, the critical targets' worst states, and those states
    // at configurations nudged off C (where u ≠ 0 enters).
    scored.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut starts: Vec<St> = scored
        .iter()
        .take(opts.starts)
        .map(|x| x.0.clone())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(5);
    for t in &critical {
        starts.push(t.worst.clone());
        for h in [1e-2, 1e-1] {
            let dir = super::states::random_in_d(probe, &t.q, 1.0, &mut rng)?;
            let mut near = t.worst.clone();
            near.q = probe.moved(&t.q, &dir, h);
            if state_inside(probe, &opts.domain, r, &near) {
                starts.push(near);
            }
        }
    }
    let reached = multistart(probe, &opts.domain, r, &starts, opts.refine_iters, &rate);
    for (s, y) in scored.iter().take(opts.starts) {
        if *y > 0.0 {
            candidates.push((s.clone(), *y, "w_dot"));
        }
    }
    for t in &critical {
        if t.top_eigenvalue > 0.0 {
            candidates.push((t.worst.clone(), t.top_eigenvalue, "w_dot"));
        }
    }
    let mut worst_state: Option<(St, f64)> = None;
    for (s, y) in reached {
        if worst_state.as_ref().is_none_or(|w| y > w.1) {
            worst_state = Some((s.clone(), y));
        }
        if y > 0.0 {
            candidates.push((s, y, "w_dot"));
        }
    }
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut findings: Vec<Finding> = Vec::new();
    for (s, _, kind) in candidates {
        if findings.len() >= 8 || findings.iter().any(|f| close(&f.state, &s)) {
            continue;
        }
        findings.push(confirm(probe, &s, &c, mu, kind)?);
    }
    let worst = match worst_state {
        Some((s, _)) => Some(confirm(probe, &s, &c, mu, "w_dot")?),
        None => None,
    };
    let layout = probe.layout();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(6);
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
        runs.push(check_run(probe, &x0, opts, &c, mu));
    }
    let holds = w_positive == states.len()
        && findings.iter().all(|f| !f.confirmed)
        && runs
            .iter()
            .all(|r| r.error.is_none() && r.finding.as_ref().is_none_or(|f| !f.confirmed));
    Ok(DirectCheck {
        constants: c,
        derived,
        rate_source: probe.rate_source(),
        samples: states.len(),
        w_positive,
        w_dot_nonpositive,
        min_w,
        max_w_dot,
        critical,
        starts: starts.len(),
        worst,
        findings,
        runs,
        holds,
    })
}

/// Simulate one run to `opts.t_end` and follow `W` and `Ẇ` at 201 report times.
pub fn check_run(
    probe: &Probe,
    x0: &State,
    opts: &CertifyOptions,
    c: &LyapunovConstants,
    mu: f64,
) -> RunCheck {
    let initial = describe_config(probe, &x0.q);
    let fail = |e: String| RunCheck {
        initial: initial.clone(),
        converged_residual: f64::NAN,
        w_monotone: false,
        max_w_dot: f64::NAN,
        w_start: f64::NAN,
        w_end: f64::NAN,
        leaves_at: None,
        exceeds_radius_at: None,
        finding: None,
        rest: None,
        error: Some(e),
    };
    let sim = SimOptions::new(opts.t_end)
        .with_lyapunov(*c)
        .with_tolerances(1e-9, 1e-11)
        .with_dt(2e-3);
    let traj = match simulate(probe.system(), x0, &sim) {
        Ok(t) => t,
        Err(e) => return fail(e.to_string()),
    };
    let ws: Vec<f64> = traj.samples.iter().filter_map(|s| s.lyapunov).collect();
    let w_monotone = ws
        .windows(2)
        .all(|p| p[1] <= p[0] + 1e-9 * (1.0 + p[0].abs()));
    let mut max_w_dot = f64::NEG_INFINITY;
    let mut leaves_at = None;
    let mut exceeds_radius_at = None;
    let mut worst_inside: Option<(St, f64)> = None;
    for smp in &traj.samples {
        let s = St {
            q: smp.state.q.clone(),
            v: smp.state.v.clone(),
            z: smp.state.z.clone(),
        };
        let r = match probe.lyapunov_rate(&s.q, &s.v, &s.z, c) {
            Ok(r) => r,
            Err(e) => return fail(e.to_string()),
        };
        max_w_dot = max_w_dot.max(r);
        if leaves_at.is_none() && !config_inside(probe, &opts.domain, &s.q) {
            leaves_at = Some(smp.t);
        }
        if exceeds_radius_at.is_none() && !state_inside(probe, &opts.domain, opts.radius, &s) {
            exceeds_radius_at = Some(smp.t);
        }
        if leaves_at.is_none() && worst_inside.as_ref().is_none_or(|w| r > w.1) {
            worst_inside = Some((s, r));
        }
    }
    let finding = match worst_inside {
        Some((s, r)) if r > 0.0 => match confirm(probe, &s, c, mu, "w_dot") {
            Ok(f) => Some(f),
            Err(e) => return fail(e.to_string()),
        },
        _ => None,
    };
    let last = traj.last();
    let rest = rest_point(probe, &last.state.q);
    RunCheck {
        initial,
        converged_residual: rest.final_residual,
        w_monotone,
        max_w_dot,
        w_start: ws.first().copied().unwrap_or(f64::NAN),
        w_end: ws.last().copied().unwrap_or(f64::NAN),
        leaves_at,
        exceeds_radius_at,
        finding,
        rest: Some(rest),
        error: None,
    }
}
