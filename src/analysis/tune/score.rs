//! Scoring one candidate: the closed loop with its gains from every fixed initial state, each
//! run's settling time and the peaks of its commands, and the candidate's objective (the worst,
//! or a quantile, over the runs) and feasibility (every command within its limit, or the time
//! saturated within its bound).

use super::TuneOptions;
use super::record::{CommandLog, Recorded};
use crate::analysis::probe::Probe;
use nhpid_runtime::{
    SampledOptions, Saturation, SimOptions, State, System, Trajectory, simulate, simulate_sampled,
};
use rayon::prelude::*;

/// A limit `|c| ≤ value` on the command `command` (an input, or a force component by frame
/// index when the spec has no inputs).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Limit {
    /// The command's name.
    pub name: String,
    /// The command's index (input, or frame component).
    pub command: usize,
    /// The limit `L`.
    pub value: f64,
}

/// What stays fixed while the gains change: the system, the initial states, the limits.
pub struct Plan<'a> {
    /// The system with the spec's parameters and gains; each run clones it (its tapes keep
    /// their scratch in a `RefCell`, hence the lock).
    pub probe: std::sync::Mutex<Probe>,
    /// The tuning's options.
    pub opts: &'a TuneOptions,
    /// The commands' names (inputs, or frame velocities without inputs).
    pub commands: Vec<String>,
    /// The limits the runs are held to.
    pub limits: Vec<Limit>,
    /// The initial states, with the sampled values by dimension.
    pub states: Vec<(State, Vec<f64>)>,
    /// The names of the sampled dimensions.
    pub dims: Vec<String>,
}

/// One run of a candidate.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunScore {
    /// The first report time from which `|P_{D*} dV| ≤ tol` and `|v| ≤ tol` hold to `t_end`;
    /// `None` when they do not hold at `t_end`.
    pub settle: Option<f64>,
    /// The settling time, or for a run not settled `t_end·(1 + ln(r/tol))` with `r` the larger
    /// of the two at `t_end` (so that the search sees how far a run is from settling), or `∞`
    /// when the run failed.
    pub measure: f64,
    /// Per command: the largest `|c|` asked and when.
    pub peak: Vec<(f64, f64)>,
    /// Seconds during which some limited command was beyond its limit.
    pub saturated: f64,
    /// Why the run failed, when it did.
    pub error: Option<String>,
}

/// Where a limit binds: the run (initial state) and time of its largest use.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Binding {
    /// The limited command's name.
    pub limit: String,
    /// `|c| / L` there.
    pub usage: f64,
    /// The largest `|c|` asked.
    pub peak: f64,
    /// When.
    pub t: f64,
    /// The index of the initial state.
    pub state: usize,
}

/// A candidate's score.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Score {
    /// The gains, in the gain box's order.
    pub gains: Vec<f64>,
    /// The quantile (the worst by default) of the runs' measures.
    pub objective: f64,
    /// The objective is a settling time: the run at the quantile settled by `t_end`.
    pub settles: bool,
    /// Runs evaluated (one per initial state).
    pub runs: usize,
    /// Runs that settled by `t_end`.
    pub settled: usize,
    /// Runs that could not be evaluated.
    pub failed: usize,
    /// Per command: the largest `|c|` over the runs.
    pub peak: Vec<f64>,
    /// Per limit (in the limits' order): where it is used most.
    pub usage: Vec<Binding>,
    /// The longest time saturated of a run.
    pub saturated: f64,
    /// How far the candidate is from meeting its constraint (0 when it meets it): the largest
    /// `|c|/L − 1`, or with saturation allowed the excess of the longest time saturated over
    /// its bound, in units of that bound.
    pub violation: f64,
}

impl Score {
    /// Meets its constraint (limits, saturation) on every run, with no run failed.
    pub fn feasible(&self) -> bool {
        self.violation == 0.0 && self.failed == 0
    }

    /// A number that orders candidates as the search does: feasible ones by objective, then
    /// the others by how far they violate the limits. Nelder–Mead only compares values, so
    /// this order is all it uses.
    pub fn rank(&self) -> f64 {
        if self.feasible() {
            self.objective.min(1e9)
        } else if self.failed > 0 {
            1e12 + self.failed as f64
        } else {
            1e10 + self.violation.min(1e9)
        }
    }

    /// The largest use of any limit (`|c|/L`), or without limits the largest `|c|`: the "peak
    /// command" axis of the trade-off.
    pub fn peak_use(&self) -> f64 {
        if self.usage.is_empty() {
            self.peak.iter().copied().fold(0.0, f64::max)
        } else {
            self.usage.iter().map(|b| b.usage).fold(0.0, f64::max)
        }
    }

    /// The binding limit: the one used most.
    pub fn binding(&self) -> Option<&Binding> {
        self.usage.iter().max_by(|a, b| a.usage.total_cmp(&b.usage))
    }
}

/// Report times of every run: `t_end / 0.01` intervals, at most 2000 (the settling time's
/// resolution, and in a continuous run where commands are checked).
pub fn report_points(t_end: f64) -> usize {
    ((t_end / 0.01).ceil() as usize).clamp(100, 2000) + 1
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// Score the gains `gains` (in the gain box's order): every initial state, in parallel.
pub fn evaluate(plan: &Plan<'_>, gains: &[f64]) -> Score {
    let runs: Vec<RunScore> = (0..plan.states.len())
        .into_par_iter()
        .map(|i| run(plan, gains, i))
        .collect();
    summarize(plan, gains, &runs)
}

fn summarize(plan: &Plan<'_>, gains: &[f64], runs: &[RunScore]) -> Score {
    let opts = plan.opts;
    let mut by_measure: Vec<&RunScore> = runs.iter().collect();
    by_measure.sort_by(|a, b| a.measure.total_cmp(&b.measure));
    let at_quantile = quantile(&by_measure, opts.quantile);
    let width = plan.commands.len();
    let peak: Vec<f64> = (0..width)
        .map(|c| runs.iter().map(|r| r.peak[c].0).fold(0.0, f64::max))
        .collect();
    let usage: Vec<Binding> = plan
        .limits
        .iter()
        .map(|l| {
            let (state, r) = runs
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.peak[l.command].0.total_cmp(&b.1.peak[l.command].0))
                .expect("at least one initial state");
            let (p, t) = r.peak[l.command];
            Binding {
                limit: l.name.clone(),
                usage: p / l.value,
                peak: p,
                t,
                state,
            }
        })
        .collect();
    let saturated = runs.iter().map(|r| r.saturated).fold(0.0, f64::max);
    let violation = match opts.max_saturated {
        Some(bound) => ((saturated - bound) / bound.max(1e-3)).max(0.0),
        // A use at the limit within round-off meets it.
        None => usage
            .iter()
            .map(|b| b.usage - 1.0)
            .filter(|x| *x > 1e-12)
            .fold(0.0, f64::max),
    };
    Score {
        gains: gains.to_vec(),
        objective: at_quantile.map_or(f64::INFINITY, |r| r.measure),
        settles: at_quantile.is_some_and(|r| r.settle.is_some()),
        runs: runs.len(),
        settled: runs.iter().filter(|r| r.settle.is_some()).count(),
        failed: runs.iter().filter(|r| r.error.is_some()).count(),
        peak,
        usage,
        saturated,
        violation,
    }
}

/// The nearest-rank quantile `q ∈ (0, 1]` of sorted values (`q = 1`: the largest).
pub fn quantile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len().max(1));
    sorted.get(k - 1).copied()
}

/// One run from initial state `index` with `gains`.
pub fn run(plan: &Plan<'_>, gains: &[f64], index: usize) -> RunScore {
    let opts = plan.opts;
    let width = plan.commands.len();
    let mut probe = match plan.probe.lock() {
        Ok(p) => p.clone(),
        Err(e) => e.into_inner().clone(),
    };
    let failed = |e: String, peak: Vec<(f64, f64)>| RunScore {
        settle: None,
        measure: f64::INFINITY,
        peak,
        saturated: 0.0,
        error: Some(e),
    };
    for ((name, _), g) in opts.gain_box.iter().zip(gains) {
        if let Err(e) = probe.system_mut().set_param(name, *g) {
            return failed(e.to_string(), vec![(0.0, 0.0); width]);
        }
    }
    let x0 = &plan.states[index].0;
    let mut sim = SimOptions::new(opts.t_end)
        .with_samples(report_points(opts.t_end))
        .with_dt(opts.dt)
        .with_tolerances(opts.rtol, opts.atol)
        .with_max_steps(2_000_000);
    if let Some(m) = opts.method {
        sim = sim.with_method(m);
    }
    let limits: Vec<(usize, f64)> = plan.limits.iter().map(|l| (l.command, l.value)).collect();
    let sys = probe.system();
    let (traj, log, saturated) = match opts.sample_rate {
        Some(rate) => {
            let recorded = Recorded {
                sys,
                limits: &limits,
                log: std::cell::RefCell::new(CommandLog::new(width)),
            };
            let mut so = SampledOptions::new(rate);
            if opts.max_saturated.is_some() {
                so.saturation = Saturation {
                    limits: limits.clone(),
                    ..Default::default()
                };
            }
            let traj = simulate_sampled(&recorded, x0, &sim, &so);
            let log = recorded.log.into_inner();
            let saturated = log.saturated_samples as f64 / rate;
            (traj, log, saturated)
        }
        None => {
            let traj = simulate(sys, x0, &sim);
            let mut log = CommandLog::new(width);
            if let Ok(t) = &traj {
                for s in &t.samples {
                    let c = if s.inputs.is_empty() {
                        &s.control
                    } else {
                        &s.inputs
                    };
                    log.record(s.t, c, &limits);
                }
            }
            let step = opts.t_end / (report_points(opts.t_end) - 1) as f64;
            let saturated = log.saturated_samples as f64 * step;
            (traj, log, saturated)
        }
    };
    let traj = match traj {
        Ok(t) => t,
        Err(e) => return failed(e.to_string(), log.peak),
    };
    match settling(&probe, &traj, opts.tol) {
        Ok((settle, measure)) => RunScore {
            settle,
            measure,
            peak: log.peak,
            saturated,
            error: None,
        },
        Err(e) => failed(e, log.peak),
    }
}

/// The settling time of a run and its measure (see [`RunScore`]).
fn settling(probe: &Probe, traj: &Trajectory, tol: f64) -> Result<(Option<f64>, f64), String> {
    let mut settle = None;
    let mut last = 0.0;
    // Backwards: the settling time is where the run last left the tolerance.
    for (k, s) in traj.samples.iter().enumerate().rev() {
        let (_, pdv) = probe
            .projected_gradient(&s.state.q)
            .map_err(|e| e.to_string())?;
        let r = norm(&pdv).max(norm(&s.state.v));
        if k + 1 == traj.samples.len() {
            last = r;
        }
        if r > tol {
            break;
        }
        settle = Some(s.t);
    }
    let t_end = traj.last().t;
    let measure = match settle {
        Some(t) => t,
        None => t_end * (1.0 + (last / tol).ln()),
    };
    Ok((settle, measure))
}
