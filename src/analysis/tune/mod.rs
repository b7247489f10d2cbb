//! Gain tuning under actuator limits (`nhpid tune`): the gains in a box that make the closed
//! loop settle fastest over a box of initial states — the worst run, or a quantile of the runs
//! — with every command within its limit along every run (or, with saturation allowed, a bound
//! on the time spent saturated).
//!
//! Modules by job: [`record`] (the commands a sampled controller asks for, before clipping),
//! [`score`] (one candidate: its runs, settling times, peaks, feasibility), [`search`] (the
//! seeded screen and Nelder–Mead in log-gain space), [`pareto`] (speed against peak command),
//! [`plot`] (the trade-off as SVG), [`write`] (the spec with the tuned gains). The initial
//! states are drawn as `sweep` draws them, the verdict at the tuned gains is `certify`'s.
//! `docs/tuning.md` states the method and why.

pub mod pareto;
pub mod plot;
pub mod record;
pub mod report;
pub mod score;
pub mod search;
pub mod write;

pub use score::{Binding, Limit, Score};
pub use search::Budget;

use super::AnalysisError;
use super::certify::{self, CertifyOptions, Verdict};
use super::domain::{Axis, Domain, Range};
use super::probe::Probe;
use super::sweep::{draw_state, sample_rng, spec_hash};
use nhpid_runtime::{Method, SampledSystem, State, System};
use score::Plan;
use search::GainSpace;

/// The JSON format tag of tuning reports.
pub const FORMAT: &str = "nhpid-tune/1";

/// How one tuning runs; with the spec, it determines the result.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TuneOptions {
    /// The box of initial states (as `sweep`'s).
    pub domain: Domain,
    /// The gains tuned and their ranges (`kp`, `kd`, `ki`).
    pub gain_box: Vec<(String, Range)>,
    /// Limits `|c| ≤ L` by command name, on top of (and replacing) the spec's.
    pub limits: Vec<(String, f64)>,
    /// Run the controller sampled at this rate (Hz), its output held; `None`: the continuous
    /// loop, whose commands are checked at the report times.
    pub sample_rate: Option<f64>,
    /// Allow the commands to saturate (they are clipped at their limits) for at most this many
    /// seconds per run; `None`: no command may exceed its limit.
    pub max_saturated: Option<f64>,
    /// Initial states per candidate.
    pub samples: usize,
    /// The random seed of the initial states and the screen.
    pub seed: u64,
    /// Each run's horizon, seconds.
    pub t_end: f64,
    /// Settled: `|P_{D*} dV| ≤ tol` and `|v| ≤ tol` from then on.
    pub tol: f64,
    /// The objective is this quantile of the runs' settling measures (1: the worst run).
    pub quantile: f64,
    /// How many candidates the search evaluates.
    pub budget: Budget,
    /// Significant digits of the gains (what `--write` writes is what was evaluated).
    pub digits: usize,
    /// The integrator (`None`: the layout's default).
    pub method: Option<Method>,
    /// The fixed-step methods' step.
    pub dt: f64,
    /// The adaptive method's relative tolerance.
    pub rtol: f64,
    /// The adaptive method's absolute tolerance.
    pub atol: f64,
}

impl TuneOptions {
    /// 16 initial states over `domain`, runs to `t = 20`, `tol = 1e-2`, the worst run, a screen
    /// of 16 points and 3 starts of 30 Nelder–Mead iterations, 4 significant digits, the sweep's
    /// integrator settings.
    pub fn new(domain: Domain, gain_box: Vec<(String, Range)>) -> TuneOptions {
        TuneOptions {
            domain,
            gain_box,
            limits: Vec::new(),
            sample_rate: None,
            max_saturated: None,
            samples: 16,
            seed: 0,
            t_end: 20.0,
            tol: 1e-2,
            quantile: 1.0,
            budget: Budget {
                screen: 16,
                starts: 3,
                iterations: 30,
            },
            digits: 4,
            method: None,
            dt: 1e-2,
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

/// The verdict of `certify` at the tuned gains (or why it could not be given).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CertifyVerdict {
    /// `certify`'s verdict, when it could be given.
    pub verdict: Option<Verdict>,
    /// Why there is none, or what the verdict rests on.
    pub reason: String,
}

/// A tuning's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TuneReport {
    /// The report's format name and version.
    pub format: String,
    /// The spec's path as given.
    pub spec: String,
    /// FNV-1a 64 of the spec's text.
    pub spec_hash: String,
    /// The system's name.
    pub system: String,
    /// The options the tuning ran with.
    pub options: TuneOptions,
    /// Names of the sampled dimensions of the initial states.
    pub dims: Vec<String>,
    /// The initial states' sampled values, by [`Self::dims`].
    pub states: Vec<Vec<f64>>,
    /// The commands' names (inputs; without inputs, the force's frame components).
    pub commands: Vec<String>,
    /// The actuator limits the candidates were held to.
    pub limits: Vec<Limit>,
    /// The spec's own gains (after `--set`), scored the same way.
    pub spec_gains: Score,
    /// The best candidate.
    pub best: Score,
    /// Every candidate evaluated, in the search's order.
    pub candidates: Vec<Score>,
    /// Indices into `candidates` of the trade-off between settling and peak command.
    pub pareto: Vec<usize>,
    /// `certify`'s verdict at the best gains.
    pub certify: CertifyVerdict,
}

impl TuneReport {
    /// The best gains meet the limits (and every run finished).
    pub fn feasible(&self) -> bool {
        self.best.feasible()
    }

    /// The gain box's names with the best gains.
    pub fn best_gains(&self) -> Vec<(String, f64)> {
        self.options
            .gain_box
            .iter()
            .map(|(n, _)| n.clone())
            .zip(self.best.gains.iter().copied())
            .collect()
    }
}

/// The commands a system has: its inputs, or without inputs the force's frame components.
pub fn command_names<S: SampledSystem>(sys: &S) -> Vec<String> {
    let inputs = sys.input_names();
    if inputs.is_empty() {
        sys.layout()
            .frame_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        inputs
    }
}

/// The limits the spec itself states (`limit NAME = EXPR;`), by command name, at the spec's
/// parameter values.
pub fn spec_limits(system: &nhpid_spec::System) -> Vec<(String, f64)> {
    system
        .inputs
        .iter()
        .filter_map(|i| i.limit.as_ref().map(|l| (i.name.clone(), l.value)))
        .collect()
}

/// The limits in effect: the spec's, each replaced by an override of the same name, then the
/// other overrides; every name must be a command and every limit positive and finite.
pub fn resolve_limits(
    commands: &[String],
    spec: &[(String, f64)],
    overrides: &[(String, f64)],
) -> Result<Vec<Limit>, AnalysisError> {
    let mut out: Vec<Limit> = Vec::new();
    for (name, value) in spec.iter().chain(overrides) {
        let Some(command) = commands.iter().position(|c| c == name) else {
            return Err(AnalysisError::Invalid(format!(
                "--limit {name}=…: `{name}` is not a command of this system; its commands are: {}",
                commands.join(", ")
            )));
        };
        if !(value.is_finite() && *value > 0.0) {
            return Err(AnalysisError::Invalid(format!(
                "--limit {name}={value}: a limit must be a positive number"
            )));
        }
        let limit = Limit {
            name: name.clone(),
            command,
            value: *value,
        };
        match out.iter_mut().find(|l| l.command == command) {
            Some(l) => *l = limit,
            None => out.push(limit),
        }
    }
    Ok(out)
}

/// The box of configurations `certify` checks: the tuning box without its velocity ranges.
fn configurations(domain: &Domain) -> Domain {
    Domain {
        axes: domain
            .axes
            .iter()
            .filter(|a| !matches!(a, Axis::Velocity { .. }))
            .cloned()
            .collect(),
    }
}

/// Tune the gains of `probe`'s system (its current parameters and gains are the spec's, after
/// any overrides). `limits` are the spec's; `opts.limits` replace or add to them. `initial` is
/// the spec's initial state, where `certify`'s runs start. `progress` is called once per
/// evaluated candidate, from worker threads.
#[allow(clippy::too_many_arguments)]
pub fn tune(
    probe: Probe,
    label: &str,
    source: &str,
    spec_limits: &[(String, f64)],
    initial: &State,
    opts: &TuneOptions,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<TuneReport, AnalysisError> {
    probe.regulating("tuning")?;
    validate(opts)?;
    let commands = command_names(probe.system());
    let limits = resolve_limits(&commands, spec_limits, &opts.limits)?;
    if limits.is_empty() {
        return Err(AnalysisError::Invalid(format!(
            "no actuator limits: give --limit NAME=L for some of the commands {}",
            commands.join(", ")
        )));
    }
    let params = probe.system().params();
    let spec_gains: Vec<f64> = opts
        .gain_box
        .iter()
        .map(|(n, _)| {
            params
                .iter()
                .rev()
                .find(|(p, _)| p == n)
                .map(|(_, v)| *v)
                .ok_or_else(|| {
                    AnalysisError::Invalid(format!(
                        "--gain-box {n}: not a gain; tune sets kp, kd, ki"
                    ))
                })
        })
        .collect::<Result<_, _>>()?;
    let mut states = Vec::with_capacity(opts.samples);
    for i in 0..opts.samples {
        let (state, coords) = draw_state(&probe, &opts.domain, &mut sample_rng(opts.seed, i));
        let state = state
            .map_err(|e| AnalysisError::Invalid(format!("initial state {i} ({coords:?}): {e}")))?;
        states.push((state, coords));
    }
    let system = probe.system().name().to_string();
    let plan = Plan {
        probe: std::sync::Mutex::new(probe.clone()),
        opts,
        commands: commands.clone(),
        limits: limits.clone(),
        states,
        dims: opts.domain.dim_names(),
    };
    let space = GainSpace {
        ranges: opts.gain_box.iter().map(|(_, r)| *r).collect(),
        digits: opts.digits,
    };
    let spec_score = score::evaluate(&plan, &spec_gains);
    let candidates = search::search(&plan, &space, &spec_gains, opts.budget, opts.seed, progress);
    let best = search::best(&candidates)
        .cloned()
        .unwrap_or_else(|| spec_score.clone());
    let pareto = pareto::front(&candidates);
    let certify = verdict_at(probe, &best.gains, initial, opts);
    Ok(TuneReport {
        format: FORMAT.to_string(),
        spec: label.to_string(),
        spec_hash: spec_hash(source),
        system,
        options: opts.clone(),
        dims: plan.dims.clone(),
        states: plan.states.iter().map(|(_, c)| c.clone()).collect(),
        commands,
        limits,
        spec_gains: spec_score,
        best,
        candidates,
        pareto,
        certify,
    })
}

fn validate(opts: &TuneOptions) -> Result<(), AnalysisError> {
    let bad = |m: String| Err(AnalysisError::Invalid(m));
    if opts.gain_box.is_empty() {
        return bad("give the gains to tune: --gain-box kp=LO:HI ...".into());
    }
    for (name, r) in &opts.gain_box {
        if nhpid_spec::rules::gain_bound(name).is_none() {
            return bad(format!(
                "--gain-box {name}: not a gain; tune sets kp, kd, ki"
            ));
        }
        if opts.gain_box.iter().filter(|(n, _)| n == name).count() > 1 {
            return bad(format!("--gain-box {name}: given twice"));
        }
        if r.lo < 0.0 {
            return bad(format!("--gain-box {name}: gains are not negative"));
        }
    }
    if opts.samples == 0 {
        return bad("--samples: at least one initial state is needed".into());
    }
    if !(opts.quantile > 0.0 && opts.quantile <= 1.0) {
        return bad(format!(
            "--quantile {}: give a fraction in (0, 1] (1: the worst run)",
            opts.quantile
        ));
    }
    if let Some(r) = opts.sample_rate
        && !(r.is_finite() && r > 0.0)
    {
        return bad(format!("--sample-rate {r}: give a positive number of Hz"));
    }
    if let Some(s) = opts.max_saturated {
        if opts.sample_rate.is_none() {
            return bad(
                "--max-saturated clips the sampled controller's commands: add --sample-rate HZ"
                    .into(),
            );
        }
        if !(s.is_finite() && s >= 0.0) {
            return bad(format!("--max-saturated {s}: give a time ≥ 0"));
        }
    }
    Ok(())
}

/// `certify`'s verdict at `gains`, with its default options over the tuning box's
/// configurations.
fn verdict_at(
    mut probe: Probe,
    gains: &[f64],
    initial: &State,
    opts: &TuneOptions,
) -> CertifyVerdict {
    for ((name, _), g) in opts.gain_box.iter().zip(gains) {
        if let Err(e) = probe.system_mut().set_param(name, *g) {
            return CertifyVerdict {
                verdict: None,
                reason: e.to_string(),
            };
        }
    }
    let mut copts = CertifyOptions::new(configurations(&opts.domain));
    copts.seed = opts.seed;
    match certify::certify(&probe, initial, &copts) {
        Ok(c) => CertifyVerdict {
            verdict: Some(c.verdict),
            reason: c.verdict_reason,
        },
        Err(e) => CertifyVerdict {
            verdict: None,
            reason: e.to_string(),
        },
    }
}

/// Why no gains in the box meet the limits: the binding limit of the candidate closest to
/// meeting them, and the initial state and time where it binds.
pub fn infeasible_message(r: &TuneReport) -> String {
    let b = &r.best;
    let gains = gain_list(&r.options.gain_box, &b.gains);
    if b.failed > 0 {
        return format!(
            "no gains in the box meet the limits: every candidate has failed runs (the closest, \
             {gains}, fails {} of {} runs)",
            b.failed, b.runs
        );
    }
    let Some(bind) = b.binding() else {
        return "no gains in the box meet the limits".into();
    };
    let state = describe_state(&r.dims, &r.states[bind.state]);
    let limit = r
        .limits
        .iter()
        .find(|l| l.name == bind.limit)
        .map_or(f64::NAN, |l| l.value);
    let what = match r.options.max_saturated {
        Some(t) => format!("saturates for {:.3} s (at most {t} s allowed)", b.saturated),
        None => format!("asks |{}| = {:.4}", bind.limit, bind.peak),
    };
    format!(
        "no gains in the box meet the limits: the binding limit is |{}| ≤ {limit}; the closest \
         gains, {gains}, {what} ({:.0}% of the limit) at t = {:.3} s from the initial state {state} \
         (state {}); widen --gain-box towards smaller gains, shrink --box, or raise the limit",
        bind.limit,
        100.0 * bind.usage,
        bind.t,
        bind.state
    )
}

/// `kp = 1.5, kd = 2`.
pub fn gain_list(gain_box: &[(String, Range)], gains: &[f64]) -> String {
    gain_box
        .iter()
        .zip(gains)
        .map(|((n, _), g)| format!("{n} = {g}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `x = 1.2, y = -0.3`.
pub fn describe_state(dims: &[String], coords: &[f64]) -> String {
    dims.iter()
        .zip(coords)
        .map(|(d, x)| format!("{d} = {x:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}
