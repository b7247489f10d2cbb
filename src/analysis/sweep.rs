//! Monte Carlo sweeps of the basin of attraction: sample initial conditions (and gains), simulate,
//! classify, in parallel and reproducibly, in mergeable shards.
//!
//! Sample `i` draws from its own generator, `ChaCha8Rng::seed_from_u64(seed)` on stream `i`, so
//! the results do not depend on the thread count, the shard split or the order of evaluation;
//! shard `I/N` runs the samples with `i ≡ I (mod N)`, and [`merge`] puts shards back together
//! into exactly the report of one unsharded run.

use super::AnalysisError;
use super::certify::{CertifyOptions, default_constants, lambda_at, mu_at};
use super::domain::{Domain, Range};
use super::probe::Probe;
use nhpid_runtime::{LyapunovConstants, Method, SimOptions, State, System, simulate};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::fmt::Write as _;

/// The JSON format tag of sweep reports.
pub const FORMAT: &str = "nhpid-sweep/1";

/// How one sweep runs. Everything here (and the spec) identifies the sweep; shards of one sweep
/// agree on all of it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepOptions {
    /// The initial conditions sampled.
    pub domain: Domain,
    /// Parameters or gains sampled per run (`kp=LO:HI`).
    pub gain_box: Vec<(String, Range)>,
    /// Runs in the whole sweep (over all shards).
    pub samples: usize,
    /// The random seed: sample `i` depends only on it and `i`, so shards agree.
    pub seed: u64,
    /// Each run's horizon, seconds.
    pub t_end: f64,
    /// Converged: `|P_{D*} dV| ≤ tol` and `|v| ≤ tol` at `t_end`.
    pub tol: f64,
    /// The integrator (`None`: the layout's default).
    pub method: Option<Method>,
    /// The fixed-step methods' step.
    pub dt: f64,
    /// The adaptive method's relative tolerance.
    pub rtol: f64,
    /// The adaptive method's absolute tolerance.
    pub atol: f64,
    /// Report times per run (where `W` is monitored).
    pub report_points: usize,
    /// Constants of `W`; `None` derives them per sample from `λ`, `μ` and the sample's gains.
    pub lyapunov: Option<LyapunovConstants>,
    /// The `--set` overrides applied to the spec, as given (part of the sweep's identity).
    pub sets: Vec<String>,
}

impl SweepOptions {
    /// `samples` runs to `t = 20` over `domain`, seed 0, `tol = 1e-2`, default method with
    /// `dt = 1e-2`, `rtol = 1e-6`, `atol = 1e-9`, 41 report times.
    pub fn new(domain: Domain, samples: usize) -> SweepOptions {
        SweepOptions {
            domain,
            gain_box: Vec::new(),
            samples,
            seed: 0,
            t_end: 20.0,
            tol: 1e-2,
            method: None,
            dt: 1e-2,
            rtol: 1e-6,
            atol: 1e-9,
            report_points: 41,
            lyapunov: None,
            sets: Vec::new(),
        }
    }
}

/// Which samples a job runs: `i ≡ index (mod count)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// This job's residue.
    pub index: usize,
    /// The number of jobs.
    pub count: usize,
}

impl Shard {
    /// Parse `I/N` with `I < N`.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: expected I/N"))?;
        let (index, count): (usize, usize) = (
            i.trim()
                .parse()
                .map_err(|_| format!("`{s}`: I is not a number"))?,
            n.trim()
                .parse()
                .map_err(|_| format!("`{s}`: N is not a number"))?,
        );
        if count == 0 || index >= count {
            return Err(format!("`{s}`: need 0 ≤ I < N"));
        }
        Ok(Shard { index, count })
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// On the D-critical set (within `tol`) and at rest at `t_end`; for a tracking system:
    /// tracked, `V(E)` at most `tol` over the last quarter of the run.
    Converged,
    /// Not there by `t_end`.
    NotConverged,
    /// Tracking: `V(E)` stays within `V(E(0)) + tol` over the last quarter but above `tol` —
    /// tracked to a bounded error.
    Bounded,
    /// Tracking: `V(E)` over the last quarter exceeds `V(E(0)) + tol`.
    Lost,
    /// The integrator or the system failed.
    Failed,
}

/// One sample's result.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SampleResult {
    /// The sample's index in the whole sweep.
    pub index: usize,
    /// The sampled values, by [`SweepReport::dims`].
    pub coords: Vec<f64>,
    /// The sampled gains/parameters, in `gain_box` order.
    pub gains: Vec<f64>,
    /// How the run ended.
    pub outcome: Outcome,
    /// `|P_{D*} dV|` at `t_end`; for a tracking system the largest `V(E)` over the last quarter
    /// of the run.
    pub residual: Option<f64>,
    /// Tracking: `V(E)` at `t = 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_error: Option<f64>,
    /// Tracking: the largest `|E − e|` (Euclidean norm of the per-factor sizes) over the last
    /// quarter of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking_error: Option<f64>,
    /// `|v|` at `t_end`.
    pub speed: Option<f64>,
    /// Whether `W` decreased monotonically over the report times.
    pub w_monotone: Option<bool>,
    /// Why the run failed, when it did.
    pub error: Option<String>,
}

/// Counts of a sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    /// Runs reported.
    pub total: usize,
    /// Regulation runs that converged.
    pub converged: usize,
    /// Regulation runs that did not converge by `t_end`.
    pub not_converged: usize,
    /// Tracking runs that stayed within a bounded error.
    #[serde(default)]
    pub bounded: usize,
    /// Tracking runs that lost the reference.
    #[serde(default)]
    pub lost: usize,
    /// Runs that could not be evaluated.
    pub failed: usize,
    /// Runs (not failed) along which `W` decreased monotonically.
    pub w_monotone: usize,
}

/// A sweep's (or one shard's) report: identity, summary, per-sample results.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepReport {
    /// The report's format name and version, checked when shards are merged.
    pub format: String,
    /// The spec's path as given.
    pub spec: String,
    /// FNV-1a 64 of the spec's text.
    pub spec_hash: String,
    /// The system's name.
    pub system: String,
    /// The options, which identify the sweep.
    pub options: SweepOptions,
    /// `λ` and `μ` (operator norm) over the configuration box, used for the derived `W` (`None`
    /// for a tracking system, whose `W` is monitored only with `--lyapunov` constants).
    pub lambda_mu: Option<(f64, f64)>,
    /// Names of the sampled dimensions.
    pub dims: Vec<String>,
    /// `None` for a complete sweep.
    pub shard: Option<Shard>,
    /// The counts.
    pub summary: Summary,
    /// Per sample, in index order.
    pub results: Vec<SampleResult>,
}

/// FNV-1a 64 of a text, as 16 hex digits.
pub fn spec_hash(source: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in source.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn summarize(results: &[SampleResult]) -> Summary {
    let mut s = Summary {
        total: results.len(),
        ..Default::default()
    };
    for r in results {
        match r.outcome {
            Outcome::Converged => s.converged += 1,
            Outcome::NotConverged => s.not_converged += 1,
            Outcome::Bounded => s.bounded += 1,
            Outcome::Lost => s.lost += 1,
            Outcome::Failed => s.failed += 1,
        }
        if r.w_monotone == Some(true) {
            s.w_monotone += 1;
        }
    }
    s
}

/// `(λ, μ_op)` over the configuration box, from a small deterministic search (100 samples, two
/// refinements).
pub fn quick_constants(probe: &Probe, domain: &Domain) -> (f64, f64) {
    let mut o = CertifyOptions::new(domain.clone());
    o.samples = 100;
    o.refine = 2;
    o.refine_iters = 100;
    let l = super::certify::sup_of(probe, &o, 1, &|q| lambda_at(probe, q));
    let m = super::certify::sup_of(probe, &o, 2, &|q| mu_at(probe, q).1);
    (l.value, m.value)
}

/// Run a sweep (or the shard `shard` of it) of the tape-backed system on the current rayon pool.
pub fn sweep(
    probe: Probe,
    label: &str,
    source: &str,
    opts: &SweepOptions,
    shard: Option<Shard>,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepReport, AnalysisError> {
    let system = probe.system().clone();
    sweep_with(system, probe, label, source, opts, shard, progress)
}

/// Run a sweep of any implementation of the closed loop (e.g. generated code) on the current
/// rayon pool: `system` is simulated; `probe` (the same spec, tape-backed) projects sampled
/// velocities onto `D` and evaluates the final residual `|P_{D*} dV|`. Each worker clones both.
/// `progress` is called once per finished sample, from worker threads.
pub fn sweep_with<S: System + Clone + Send>(
    mut system: S,
    probe: Probe,
    label: &str,
    source: &str,
    opts: &SweepOptions,
    shard: Option<Shard>,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepReport, AnalysisError> {
    // The constants of the paper's W need λ, μ of the regulation problem; a tracking sweep
    // monitors W only with constants given (`--lyapunov`).
    let tracking = system.reference(0.0).is_some();
    let lambda_mu = (!tracking).then(|| quick_constants(&probe, &opts.domain));
    let name = probe.system().name().to_string();
    for (p, r) in &opts.gain_box {
        system
            .set_param(p, r.lo)
            .map_err(|e| AnalysisError::Invalid(format!("--gain-box: {e}")))?;
    }
    let indices: Vec<usize> = match shard {
        Some(s) => (s.index..opts.samples).step_by(s.count).collect(),
        None => (0..opts.samples).collect(),
    };
    // The tape system keeps its scratch in a `RefCell`: each worker gets its own clones.
    let base = std::sync::Mutex::new((system, probe));
    let results: Vec<SampleResult> = indices
        .par_iter()
        .map_init(
            || {
                base.lock()
                    .map(|b| b.clone())
                    .unwrap_or_else(|e| e.into_inner().clone())
            },
            |(s, p), &i| {
                let r = run_sample(s, p, opts, lambda_mu, i);
                if let Some(f) = progress {
                    f();
                }
                r
            },
        )
        .collect();
    Ok(SweepReport {
        format: FORMAT.to_string(),
        spec: label.to_string(),
        spec_hash: spec_hash(source),
        system: name,
        options: opts.clone(),
        lambda_mu,
        dims: opts.domain.dim_names(),
        shard,
        summary: summarize(&results),
        results,
    })
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// The generator of sample `index` of a seeded run: `ChaCha8Rng` seeded with `seed`, on stream
/// `index` (independent of the thread count and of the other samples).
pub fn sample_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// Draw an initial state from `domain` (`z = 0`), with the sampled values by dimension: a
/// sampled velocity is projected onto `D` (G-orthogonally), a state at rest is left at rest.
pub fn draw_state(
    probe: &Probe,
    domain: &Domain,
    rng: &mut ChaCha8Rng,
) -> (Result<State, nhpid_runtime::SystemError>, Vec<f64>) {
    let layout = probe.layout();
    let (q, vraw, coords) = domain.sample(layout, rng);
    let v = if vraw.iter().any(|x| *x != 0.0) {
        probe.project(&q, &vraw)
    } else {
        Ok(vraw)
    };
    let n = layout.dim();
    let state = v.map(|v| State {
        q,
        v,
        z: vec![0.0; n],
    });
    (state, coords)
}

/// Simulate sample `index` of a sweep.
pub fn run_sample<S: System>(
    sys: &mut S,
    probe: &Probe,
    opts: &SweepOptions,
    lambda_mu: Option<(f64, f64)>,
    index: usize,
) -> SampleResult {
    let mut rng = sample_rng(opts.seed, index);
    let (x0, coords) = draw_state(probe, &opts.domain, &mut rng);
    let gains: Vec<f64> = opts
        .gain_box
        .iter()
        .map(|(_, r)| r.lo + r.width() * rng.random::<f64>())
        .collect();
    let mut result = SampleResult {
        index,
        coords,
        gains: gains.clone(),
        outcome: Outcome::Failed,
        residual: None,
        initial_error: None,
        tracking_error: None,
        speed: None,
        w_monotone: None,
        error: None,
    };
    for ((name, _), g) in opts.gain_box.iter().zip(&gains) {
        if let Err(e) = sys.set_param(name, *g) {
            result.error = Some(e.to_string());
            return result;
        }
    }
    let x0 = match x0 {
        Ok(x0) => x0,
        Err(e) => {
            result.error = Some(e.to_string());
            return result;
        }
    };
    let params = sys.params();
    let gain = |g: &str| {
        params
            .iter()
            .rev()
            .find(|(n, _)| n == g)
            .map_or(0.0, |(_, v)| *v)
    };
    let (kp, kd, ki) = (gain("kp"), gain("kd"), gain("ki"));
    let c = opts.lyapunov.or_else(|| {
        lambda_mu
            .map(|(lambda, mu)| default_constants(super::certify::Gains { kp, kd, ki }, lambda, mu))
    });
    let mut sim = SimOptions::new(opts.t_end)
        .with_samples(opts.report_points.max(2))
        .with_dt(opts.dt)
        .with_tolerances(opts.rtol, opts.atol)
        .with_max_steps(2_000_000);
    if let Some(c) = c {
        sim = sim.with_lyapunov(c);
    }
    if let Some(m) = opts.method {
        sim = sim.with_method(m);
    }
    let traj = match simulate(&*sys, &x0, &sim) {
        Ok(t) => t,
        Err(e) => {
            result.error = Some(e.to_string());
            return result;
        }
    };
    let last = traj.last();
    if last.reference.is_some() {
        classify_tracking(&traj, opts.tol, &mut result);
        return result;
    }
    let residual = match probe.projected_gradient(&last.state.q) {
        Ok((_, p)) => norm(&p),
        Err(e) => {
            result.error = Some(e.to_string());
            return result;
        }
    };
    let speed = norm(&last.state.v);
    let ws: Vec<f64> = traj.samples.iter().filter_map(|s| s.lyapunov).collect();
    result.w_monotone = Some(
        ws.windows(2)
            .all(|p| p[1] <= p[0] + 1e-9 * (1.0 + p[0].abs())),
    );
    result.residual = Some(residual);
    result.speed = Some(speed);
    result.outcome = if residual <= opts.tol && speed <= opts.tol {
        Outcome::Converged
    } else {
        Outcome::NotConverged
    };
    result
}

/// `|E − e|` of a sample: the Euclidean norm of the per-factor sizes.
fn tracking_norm(s: &nhpid_runtime::Sample) -> f64 {
    s.tracking_error
        .iter()
        .map(|(_, e)| e * e)
        .sum::<f64>()
        .sqrt()
}

/// Tracked (`V(E) ≤ tol` over the last quarter), bounded (within `V(E(0)) + tol`) or lost: the
/// three answers to "which references can be tracked" a sweep measures. `V` is the spec's error
/// function, so factors it ignores (the sphere's rotation) do not count, as in regulation.
fn classify_tracking(traj: &nhpid_runtime::Trajectory, tol: f64, result: &mut SampleResult) {
    let t_end = traj.last().t;
    let e0 = traj.samples[0].morse;
    let quarter = || traj.samples.iter().filter(|s| s.t >= 0.75 * t_end);
    let tail = quarter().map(|s| s.morse).fold(0.0, f64::max);
    result.tracking_error = Some(quarter().map(tracking_norm).fold(0.0, f64::max));
    let ws: Vec<f64> = traj.samples.iter().filter_map(|s| s.lyapunov).collect();
    result.w_monotone = (!ws.is_empty()).then(|| {
        ws.windows(2)
            .all(|p| p[1] <= p[0] + 1e-9 * (1.0 + p[0].abs()))
    });
    result.residual = Some(tail);
    result.initial_error = Some(e0);
    result.speed = Some(norm(&traj.last().state.v));
    result.outcome = if tail <= tol {
        Outcome::Converged
    } else if tail <= e0 + tol {
        Outcome::Bounded
    } else {
        Outcome::Lost
    };
}

/// Merge shard reports of one sweep into the report of the whole sweep. Fails unless they agree
/// on the spec (hash), the options (seed, box, samples, …), and together cover every sample
/// exactly once (a sample present twice must have the same result).
pub fn merge(parts: Vec<SweepReport>) -> Result<SweepReport, AnalysisError> {
    let mut it = parts.into_iter();
    let mut first = it
        .next()
        .ok_or_else(|| AnalysisError::Merge("no reports given".into()))?;
    let mut all = std::mem::take(&mut first.results);
    for (k, p) in it.enumerate() {
        let what = if p.format != first.format {
            Some("format")
        } else if p.spec_hash != first.spec_hash {
            Some("spec (hash)")
        } else if p.options.seed != first.options.seed {
            Some("seed")
        } else if p.options.samples != first.options.samples {
            Some("sample count")
        } else if p.options.domain != first.options.domain
            || p.options.gain_box != first.options.gain_box
        {
            Some("box")
        } else if p.options != first.options
            || p.lambda_mu != first.lambda_mu
            || p.dims != first.dims
        {
            Some("options")
        } else {
            None
        };
        if let Some(w) = what {
            return Err(AnalysisError::Merge(format!(
                "report {} differs from the first in its {w}: not the same sweep",
                k + 2
            )));
        }
        all.extend(p.results);
    }
    all.sort_by_key(|r| r.index);
    let mut results: Vec<SampleResult> = Vec::with_capacity(all.len());
    for r in all {
        match results.last() {
            Some(prev) if prev.index == r.index => {
                if *prev != r {
                    return Err(AnalysisError::Merge(format!(
                        "sample {} appears twice with different results",
                        r.index
                    )));
                }
            }
            _ => results.push(r),
        }
    }
    let n = first.options.samples;
    if results.len() != n || results.iter().enumerate().any(|(i, r)| r.index != i) {
        let have: std::collections::HashSet<usize> = results.iter().map(|r| r.index).collect();
        let missing: Vec<usize> = (0..n).filter(|i| !have.contains(i)).take(5).collect();
        return Err(AnalysisError::Merge(format!(
            "the reports cover {} of {n} samples (missing e.g. {missing:?})",
            have.len()
        )));
    }
    first.shard = None;
    first.summary = summarize(&results);
    first.results = results;
    Ok(first)
}

/// The text summary of a report.
pub fn report(r: &SweepReport, elapsed: Option<std::time::Duration>) -> String {
    let s = &r.summary;
    let mut out = String::new();
    let pct = |k: usize| 100.0 * k as f64 / s.total.max(1) as f64;
    let _ = writeln!(
        out,
        "sweep {} ({}): {} samples{}, seed {}, t_end {}",
        r.system,
        r.spec,
        s.total,
        match r.shard {
            Some(sh) => format!(
                " (shard {}/{} of {})",
                sh.index, sh.count, r.options.samples
            ),
            None => String::new(),
        },
        r.options.seed,
        r.options.t_end
    );
    let _ = writeln!(out, "  box: {}", r.options.domain.describe().join(", "));
    for (name, g) in &r.options.gain_box {
        let _ = writeln!(out, "  gain box: {name} ∈ [{}, {}]", g.lo, g.hi);
    }
    if s.bounded + s.lost > 0 || r.results.iter().any(|x| x.initial_error.is_some()) {
        let _ = writeln!(
            out,
            "  tracked        {:>8}  ({:.1}%)   V(E) ≤ {} over the last quarter",
            s.converged,
            pct(s.converged),
            r.options.tol
        );
        let _ = writeln!(
            out,
            "  bounded        {:>8}  ({:.1}%)   V(E) above that, within V(E(0)) + tol",
            s.bounded,
            pct(s.bounded)
        );
        let _ = writeln!(
            out,
            "  lost           {:>8}  ({:.1}%)   V(E) above V(E(0)) + tol",
            s.lost,
            pct(s.lost)
        );
    } else {
        let _ = writeln!(
            out,
            "  converged      {:>8}  ({:.1}%)   |P_D* dV| ≤ {} and |v| ≤ {} at t_end",
            s.converged,
            pct(s.converged),
            r.options.tol,
            r.options.tol
        );
        let _ = writeln!(
            out,
            "  not converged  {:>8}  ({:.1}%)",
            s.not_converged,
            pct(s.not_converged)
        );
    }
    let _ = writeln!(
        out,
        "  failed         {:>8}  ({:.1}%)",
        s.failed,
        pct(s.failed)
    );
    let runs = s.total - s.failed;
    let monitored = r.results.iter().filter(|x| x.w_monotone.is_some()).count();
    if monitored > 0 {
        let _ = writeln!(
            out,
            "  W monotonically decreasing along {} of {} runs ({:.1}%)",
            s.w_monotone,
            runs,
            100.0 * s.w_monotone as f64 / runs.max(1) as f64
        );
    }
    if let Some(e) = elapsed {
        let _ = writeln!(
            out,
            "  {:.2} s, {:.0} samples/s",
            e.as_secs_f64(),
            s.total as f64 / e.as_secs_f64().max(1e-9)
        );
    }
    out
}

/// An SVG scatter plot of the sampled initial values of two dimensions, coloured by outcome,
/// drawn with plotters (one series per outcome colour, with its count in the legend).
pub fn svg(r: &SweepReport, x: usize, y: usize) -> String {
    use plotters::prelude::*;
    // the plotted dimensions: the sampled coordinates, then the gain box's parameters
    let value = |s: &SampleResult, d: usize| -> Option<f64> {
        s.coords
            .get(d)
            .or_else(|| s.gains.get(d.wrapping_sub(s.coords.len())))
            .copied()
    };
    let range = |d: usize| {
        let (lo, hi) = r
            .results
            .iter()
            .filter_map(|s| value(s, d))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else {
            (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
        }
    };
    let names = plot_dims(r);
    let name = |d: usize| names.get(d).cloned().unwrap_or_else(|| format!("dim {d}"));
    let colour = |o: Outcome| match o {
        Outcome::Converged => RGBColor(0x2a, 0x9d, 0x3a),
        Outcome::NotConverged | Outcome::Bounded => RGBColor(0xe0, 0x8a, 0x00),
        Outcome::Lost => RGBColor(0x6a, 0x3d, 0x9a),
        Outcome::Failed => RGBColor(0xc0, 0x20, 0x2a),
    };
    let sm = &r.summary;
    let legend = if r.results.iter().any(|x| x.initial_error.is_some()) {
        vec![
            (Outcome::Converged, format!("tracked ({})", sm.converged)),
            (Outcome::Bounded, format!("bounded ({})", sm.bounded)),
            (Outcome::Lost, format!("lost ({})", sm.lost)),
            (Outcome::Failed, format!("failed ({})", sm.failed)),
        ]
    } else {
        vec![
            (Outcome::Converged, format!("converged ({})", sm.converged)),
            (
                Outcome::NotConverged,
                format!("not converged ({})", sm.not_converged),
            ),
            (Outcome::Failed, format!("failed ({})", sm.failed)),
        ]
    };
    let caption = format!(
        "{}: outcome by {} ({} samples)",
        r.system,
        if x < r.dims.len() && y < r.dims.len() {
            "initial condition"
        } else {
            "sampled value"
        },
        r.results.len()
    );
    let ((x0, x1), (y0, y1)) = (range(x), range(y));
    let mut out = String::new();
    let drawn = (|| -> Result<(), Box<dyn std::error::Error + '_>> {
        let root = SVGBackend::with_string(&mut out, (560, 520)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 14))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(name(x))
            .y_desc(name(y))
            .draw()?;
        for (o, label) in legend {
            let c = colour(o);
            let points = r
                .results
                .iter()
                .filter(|s| colour(s.outcome) == c)
                .filter_map(|s| Some((value(s, x)?, value(s, y)?)));
            chart
                .draw_series(points.map(|p| Circle::new(p, 2.5, c.mix(0.8).filled())))?
                .label(label)
                .legend(move |p| Circle::new(p, 4, c.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(())
    })();
    drawn.expect("drawing into a string does not fail");
    out
}

/// The names of the dimensions a plot can show: the sampled coordinates, then the gain box.
pub fn plot_dims(r: &SweepReport) -> Vec<String> {
    r.dims
        .iter()
        .cloned()
        .chain(r.options.gain_box.iter().map(|(n, _)| n.clone()))
        .collect()
}
