//! `nhpid simulate SPEC`: run the closed loop from the model's tapes and report, write, plot.

use super::overrides::{apply_disturbances, apply_overrides, check_run_values, parse_override};
use super::{CliError, Override, Route, print_warnings, ranges};
use crate::interp::{TapeSystem, initial_state};
use crate::load::model_from_path_with;
use nhpid_model::{BlockInputs, BlockKind, Model, ModelOptions};
use nhpid_runtime::number::compact;
use nhpid_runtime::{
    LyapunovConstants, Method, SampledOptions, SampledSystem, Saturation, SimOptions, System,
    Trajectory, json, plot, table,
};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The spec file (`.nhpid`).
    pub spec: PathBuf,
    /// Final time.
    #[arg(long, default_value_t = 30.0, value_parser = ranges::positive)]
    pub t_end: f64,
    /// Report times: comma-separated times and START:STEP:END grids, e.g. `0:0.1:30` (default:
    /// 201 evenly spaced, which aliases oscillations faster than t_end/200).
    #[arg(long, value_delimiter = ',', value_parser = ranges::at)]
    pub at: Vec<ranges::At>,
    /// Override a parameter, gain, initial coordinate or velocity: NAME=VALUE, Q=rotvec(a,b,c).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set: Vec<Override>,
    /// Constant disturbance covector on the plant, by frame velocity: NAME=VALUE.
    #[arg(long = "disturbance", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub disturbance: Vec<Override>,
    /// PD control only (k_i = 0), for comparison.
    #[arg(long)]
    pub no_integral: bool,
    /// Integrator (default: dopri5 on vector spaces, lie4 with a rotation factor).
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Step of the fixed-step methods.
    #[arg(long, default_value_t = 1e-3, value_parser = ranges::positive)]
    pub dt: f64,
    /// Relative tolerance of dopri5.
    #[arg(long, default_value_t = 1e-10, value_parser = ranges::positive)]
    pub rtol: f64,
    /// Absolute tolerance of dopri5.
    #[arg(long, default_value_t = 1e-12, value_parser = ranges::positive)]
    pub atol: f64,
    /// Monitor the Lyapunov function W with constants ALPHA,BETA,GAMMA,SIGMA (all positive).
    #[arg(long, value_delimiter = ',', value_name = "A,B,G,S", value_parser = ranges::positive)]
    pub lyapunov: Vec<f64>,
    /// Write the trajectory as JSON to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write the trajectory as CSV to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the time-response plot to FILE.svg (and the path and residual plots beside it).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Projection route of the model.
    #[arg(long, value_enum)]
    pub route: Option<Route>,
    /// Replace the initial velocity by its G-orthogonal projection onto D (reported), instead of
    /// refusing a velocity that is not admissible.
    #[arg(long)]
    pub project_initial: bool,
    /// Run the controller as firmware does: sampled at HZ, its output held between samples
    /// (zero-order hold) while the plant is integrated continuously.
    #[arg(long, value_name = "HZ", value_parser = ranges::positive)]
    pub sample_rate: Option<f64>,
    /// Limit an actuator command (an `input` name; without inputs, a force component by frame
    /// velocity name) to |c| ≤ LIMIT, over the spec's `limit` item; needs --sample-rate.
    /// `--saturate` is the same flag.
    #[arg(long = "limit", visible_alias = "saturate", value_name = "NAME=LIMIT", value_parser = parse_override)]
    pub saturate: Vec<Override>,
    /// Integrate z even while a command is saturated (to show what wind-up does; the default,
    /// like the generated controller, holds it: conditional integration).
    #[arg(long)]
    pub no_anti_windup: bool,
    /// The plant alone: no controller, no compensation, no z (potential forces act).
    #[arg(long)]
    pub open_loop: bool,
    /// A constant actuator command NAME=VALUE (an `input` name); needs --open-loop.
    #[arg(long = "input", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub input: Vec<Override>,
}

/// The number of an override, or a usage error.
fn number(o: &Override, flag: &str) -> Result<f64, String> {
    match o.value {
        super::overrides::OverrideValue::Number(x) => Ok(x),
        _ => Err(format!("{flag} {}=…: give a number", o.name)),
    }
}

/// The index of `name` in `names`, or a usage error listing them.
fn index_of(names: &[String], name: &str, flag: &str, what: &str) -> Result<usize, String> {
    names.iter().position(|n| n == name).ok_or_else(|| {
        format!(
            "{flag} {name}=…: `{name}` is not {what}; the system has: {}",
            names.join(", ")
        )
    })
}

/// A run whose constraint residual `|A v|` (or `|A z|`) exceeds this times `1 + |v|` (`1 + |z|`)
/// has left `D`: its trajectory is not a solution of the constrained system, and the run fails.
/// The shipped specs stay below `1e-9` with the default tolerances.
pub const RESIDUAL_TOL: f64 = 1e-6;

/// A sampled run whose held integral state leaves `D` by more than this times `1 + |z|` between
/// samples (`|A z|`: `z` is advanced at one sample's configuration and projected at the next)
/// has a period too long for its motion, and fails. Converging runs stay orders below it
/// (`tests/cli/sampled_runs.rs`).
pub const SAMPLED_RESIDUAL_TOL: f64 = 0.25;

/// At most this many controller samples in one run (`t_end · rate`): each is a restart of the
/// integrator, so a typo such as `--sample-rate 1e300` is refused instead of running forever.
pub const MAX_SAMPLES: f64 = 1e6;

/// A run counts as at rest when its final `|v|` is at most this times `1 + max |v|`.
pub const REST_TOL: f64 = 1e-3;

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let options = ModelOptions {
        route: args.route.and_then(Route::to_model),
        ..Default::default()
    };
    let loaded = model_from_path_with(&args.spec, &options)?;
    print_warnings(&loaded);
    let model = &loaded.model;
    let mut sys = TapeSystem::new(model)
        .map_err(|e| CliError::new(format!("cannot compile the model's tapes: {e}")))?;
    let mut x0 = initial_state(model.system());
    // The plant alone uses no gains: `--set` of one is ignored there (and need not pass the
    // gain rule), said on stderr.
    let (gains, sets): (Vec<Override>, Vec<Override>) = args
        .set
        .iter()
        .cloned()
        .partition(|o| args.open_loop && nhpid_spec::rules::gain_bound(&o.name).is_some());
    for g in &gains {
        eprintln!(
            "note: --set {}=… is ignored: --open-loop runs no controller, so no gains",
            g.name
        );
    }
    apply_overrides(&mut sys, &mut x0, &sets).map_err(usage)?;
    check_run_values(&loaded, &sys).map_err(usage)?;
    if let Some(p) = &args.plot
        && p.extension().and_then(|e| e.to_str()) != Some("svg")
    {
        return Err(usage(format!(
            "--plot writes SVG: give a file name ending in .svg, not `{}`",
            p.display()
        )));
    }
    let bar = progress_bar(args.t_end);
    let tick = |t: f64| {
        if let Some(b) = &bar {
            b.set_position((t / args.t_end * 1000.0) as u64);
        }
    };
    let run = closed_loop(
        &args,
        model,
        sys,
        x0,
        bar.as_ref().map(|_| &tick as &dyn Fn(f64)),
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let run = run?;
    write_outputs(&args, &run.sys, &run.traj)?;
    let to_stdout = |p: &Option<PathBuf>| p.as_deref() == Some(Path::new("-"));
    let mut text = report(&run.sys, &run.traj, run.elapsed);
    if let Some((r, limits)) = &run.sampled {
        text.push_str(&super::sampled_report::lines(
            &run.sys, &run.traj, r, limits,
        ));
    }
    if !to_stdout(&args.json) && !to_stdout(&args.csv) {
        print!("{text}");
    }
    if let Some(note) = run.ignored_limits(model) {
        eprintln!("{note}");
    }
    if run.sampled.is_some()
        && let Some(w) = super::sampled_report::growth_warning(&run.traj)
    {
        eprintln!("{w}");
    }
    run.check()?;
    Ok(ExitCode::SUCCESS)
}

/// A usage error; a gain outside the rule usually means "no control": say how to get that.
fn usage(e: String) -> CliError {
    let e = if e.contains(nhpid_spec::codes::BAD_GAINS) {
        format!(
            "{}\n  = help: to run the plant without control, use --open-loop",
            e.trim_end()
        )
    } else {
        e
    };
    if e.starts_with("error") {
        CliError::new(e)
    } else {
        CliError::new(format!("error: {e}"))
    }
}

/// What [`closed_loop`] ran.
pub struct Run {
    /// The system as it ran (`--disturbance`, `--no-integral` applied).
    pub sys: TapeSystem,
    pub traj: Trajectory,
    /// The continuous closed loop (not sampled, not open-loop): `A z = 0` holds throughout.
    pub continuous: bool,
    /// A sampled run's counts (saturated time per command) and the limits it ran under.
    pub sampled: Option<(nhpid_runtime::SampledReport, Saturation)>,
    /// Wall-clock time of the integration.
    pub elapsed: std::time::Duration,
}

impl Run {
    /// For a continuous closed loop under a spec with `limit` items: a note that the limits
    /// act on the sampled controller only, with the largest share of its limit any command
    /// asked for along the run — so a user never reads an unsaturated run as a limited one.
    pub fn ignored_limits(&self, model: &Model) -> Option<String> {
        if !self.continuous {
            return None;
        }
        // A limit the run's parameters make invalid is refused by a sampled run only.
        let limits = spec_limits(model, &self.sys).ok()?;
        let names = self.sys.input_names();
        let (i, limit, peak) = limits
            .iter()
            .map(|&(i, limit)| {
                let peak = self
                    .traj
                    .samples
                    .iter()
                    .filter_map(|s| s.inputs.get(i))
                    .fold(0.0_f64, |m, u| m.max(u.abs()));
                (i, limit, peak)
            })
            .max_by(|a, b| (a.2 / a.1).total_cmp(&(b.2 / b.1)))?;
        Some(format!(
            "note: the spec's `limit`s act on the sampled controller only (add --sample-rate HZ); \
             this continuous run ignores them: {} asks up to {:.3e} ({:.0} % of its limit {})",
            names[i],
            peak,
            100.0 * peak / limit,
            compact(limit)
        ))
    }

    /// Fails a run that left `D`. The sampled controller holds `z` between samples while `q`
    /// moves (it is projected back onto D at the next sample), so the continuous loop is held to
    /// `A z = 0` at every instant and the sampled one to a looser bound.
    pub fn check(&self) -> Result<(), CliError> {
        residual_check(&self.traj, self.continuous)?;
        if self.sampled.is_some() {
            sampled_residual_check(&self.traj)?;
        }
        Ok(())
    }
}

/// Why [`closed_loop`] did not run, by kind: the arguments do not describe a run of this
/// system, or they do and the run failed. The command prints either as its message; the Python
/// package raises `ValueError` for the one and `SimulationError` for the other.
#[derive(Debug)]
pub enum RunError {
    /// A flag's value does not fit the system or the other flags (`--disturbance` of an unknown
    /// velocity, `--lyapunov` with three numbers, `--open-loop` with `--sample-rate`, …).
    Usage(CliError),
    /// The integration failed, or `--project-initial` could not project `v₀` onto D.
    Failed(CliError),
}

impl From<RunError> for CliError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Usage(e) | RunError::Failed(e) => e,
        }
    }
}

/// The run of `simulate` from a system with its `--set` overrides applied and its initial
/// state: `--disturbance`, `--project-initial`, `--no-integral`, the mode (continuous, sampled,
/// open loop), the integrator options and the integration (`args.spec`, `args.set`,
/// `args.route` and the output files are not read). `progress` is called at report times.
pub fn closed_loop(
    args: &Args,
    model: &Model,
    mut sys: TapeSystem,
    mut x0: nhpid_runtime::State,
    progress: Option<&dyn Fn(f64)>,
) -> Result<Run, RunError> {
    apply_disturbances(&mut sys, &args.disturbance).map_err(|e| RunError::Usage(usage(e)))?;
    if args.project_initial {
        project_initial(&sys, &mut x0).map_err(RunError::Failed)?;
    }
    if args.no_integral {
        sys.set_param("ki", 0.0)
            .map_err(|e| RunError::Usage(CliError::new(e.to_string())))?;
    }
    let mode = mode(args, model, &sys).map_err(|e| {
        RunError::Usage(CliError {
            code: 2,
            ..usage(e)
        })
    })?;
    if matches!(mode, Mode::OpenLoop { .. }) {
        x0.z.iter_mut().for_each(|z| *z = 0.0);
    }
    let mut opts = SimOptions::new(args.t_end)
        .with_dt(args.dt)
        .with_tolerances(args.rtol, args.atol);
    if !args.at.is_empty() {
        opts = opts.with_at(ranges::report_times(&args.at));
    }
    if let Some(m) = args.method {
        opts = opts.with_method(m);
    }
    match args.lyapunov[..] {
        [] => {}
        [alpha, beta, gamma, sigma] => {
            opts = opts.with_lyapunov(LyapunovConstants {
                alpha,
                beta,
                gamma,
                sigma,
            });
        }
        _ => {
            let message = format!(
                "--lyapunov takes four numbers ALPHA,BETA,GAMMA,SIGMA, got {}",
                args.lyapunov.len()
            );
            return Err(RunError::Usage(CliError { message, code: 2 }));
        }
    }
    if let Some(p) = progress {
        opts = opts.with_progress(p);
    }
    let started = std::time::Instant::now();
    let failed = |e: nhpid_runtime::SimError| {
        RunError::Failed(CliError::new(format!("error: the simulation failed: {e}")))
    };
    let mut sampled = None;
    let traj = match &mode {
        Mode::Continuous => nhpid_runtime::simulate(&sys, &x0, &opts).map_err(failed)?,
        Mode::Sampled(s) => {
            // The continuous loop from the same start bounds the sampled one's energy, so a
            // diverging rate is caught within a few periods (when the continuous loop itself
            // fails, the sampled run goes on unbounded and reports its own failure).
            let mut quiet = opts.clone();
            quiet.progress = None;
            let s = match nhpid_runtime::simulate(&sys, &x0, &quiet) {
                Ok(c) => s
                    .clone()
                    .bounded_by(&c, nhpid_runtime::proportional_gain(&sys)),
                Err(_) => s.clone(),
            };
            let (t, r) =
                nhpid_runtime::simulate_sampled_report(&sys, &x0, &opts, &s).map_err(failed)?;
            sampled = Some((r, s.saturation.clone()));
            t
        }
        Mode::OpenLoop { gamma, u } => {
            nhpid_runtime::simulate_open_loop(&sys, &x0, &opts, gamma, u).map_err(failed)?
        }
    };
    Ok(Run {
        elapsed: started.elapsed(),
        continuous: matches!(mode, Mode::Continuous),
        sampled,
        sys,
        traj,
    })
}

/// Fails a sampled run whose held `z` left `D` by more than [`SAMPLED_RESIDUAL_TOL`].
fn sampled_residual_check(traj: &Trajectory) -> Result<(), CliError> {
    let norm = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>().sqrt();
    for s in &traj.samples {
        let (r, w) = (s.integral_residual, norm(&s.state.z));
        if r > SAMPLED_RESIDUAL_TOL * (1.0 + w) {
            return Err(CliError::new(format!(
                "error: the sampled controller's integral state left the constraint distribution: \
                 |A z| = {} at t = {} (tolerance {SAMPLED_RESIDUAL_TOL}·(1 + |z| = {})): the sample \
                 period is too long for the motion\n  = help: try a higher --sample-rate",
                compact(r),
                compact(s.t),
                compact(w)
            )));
        }
    }
    Ok(())
}

/// How the run drives the plant.
enum Mode {
    /// The continuous closed loop (the paper's).
    Continuous,
    /// The sampled-data controller with a zero-order hold.
    Sampled(SampledOptions),
    /// The plant alone with constant commands.
    OpenLoop { gamma: Vec<f64>, u: Vec<f64> },
}

fn mode(args: &Args, model: &Model, sys: &TapeSystem) -> Result<Mode, String> {
    let inputs = sys.input_names();
    if args.open_loop && args.sample_rate.is_some() {
        return Err(
            "--open-loop runs no controller: it cannot be combined with --sample-rate".into(),
        );
    }
    if !args.input.is_empty() && !args.open_loop {
        return Err(
            "--input sets constant actuator commands of the plant alone: add --open-loop".into(),
        );
    }
    if !args.saturate.is_empty() && args.sample_rate.is_none() {
        return Err(
            "--limit (--saturate) clips the sampled controller's commands: add --sample-rate HZ"
                .into(),
        );
    }
    if args.open_loop {
        if inputs.is_empty() && !args.input.is_empty() {
            return Err("--input: the spec has no `input` items".into());
        }
        let mut u = vec![0.0; inputs.len()];
        for o in &args.input {
            u[index_of(&inputs, &o.name, "--input", "an input")?] = number(o, "--input")?;
        }
        return Ok(Mode::OpenLoop {
            gamma: vec![0.0; sys.layout().dim()],
            u,
        });
    }
    let Some(rate) = args.sample_rate else {
        return Ok(Mode::Continuous);
    };
    let samples = rate * args.t_end;
    // A NaN count fails the check too.
    if samples.is_nan() || samples > MAX_SAMPLES {
        return Err(format!(
            "--sample-rate {} Hz over --t-end {} s is {} controller samples, more than the {} a \
             run takes; give a rate of at most {} Hz for this --t-end",
            compact(rate),
            compact(args.t_end),
            compact(samples.ceil()),
            compact(MAX_SAMPLES),
            compact(MAX_SAMPLES / args.t_end)
        ));
    }
    if samples < 1.0 {
        eprintln!(
            "warning: the sample period h = {} s is longer than --t-end {} s: the controller \
             samples once, at t = 0, and its first command is held for the whole run; give \
             --sample-rate of at least {} Hz for a second sample",
            compact(1.0 / rate),
            compact(args.t_end),
            compact(1.0 / args.t_end)
        );
    }
    let (names, what) = if inputs.is_empty() {
        let frame = sys
            .layout()
            .frame_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        (frame, "a frame velocity (the spec has no `input` items)")
    } else {
        (inputs, "an input")
    };
    let mut saturation = Saturation {
        limits: spec_limits(model, sys)?,
        anti_windup: !args.no_anti_windup,
    };
    for o in &args.saturate {
        let limit = number(o, "--limit")?;
        if !nhpid_spec::rules::LIMIT_BOUND.admits(limit) {
            return Err(format!(
                "--limit {}={}: the limit must be a non-negative number",
                o.name,
                compact(limit)
            ));
        }
        let i = index_of(&names, &o.name, "--limit", what)?;
        // The command line replaces the spec's limit of that command.
        saturation.limits.retain(|(j, _)| *j != i);
        saturation.limits.push((i, limit));
    }
    let mut s = SampledOptions::new(rate);
    s.saturation = saturation;
    Ok(Mode::Sampled(s))
}

/// The spec's `limit`s by input index, evaluated with the run's parameter values (`--set`);
/// `Err` names a limit those values make break [`LIMIT_BOUND`](nhpid_spec::rules::LIMIT_BOUND)
/// (the rule a generated controller's `set_param` applies too).
pub fn spec_limits<S: System + ?Sized>(
    model: &Model,
    sys: &S,
) -> Result<Vec<(usize, f64)>, String> {
    let spec = model.system();
    let current = sys.params();
    let mut env = nhpid_spec::EvalEnv::initial(spec);
    for (p, value) in spec.params.iter().zip(env.params.iter_mut()) {
        if let Some((_, x)) = current.iter().find(|(n, _)| *n == p.name) {
            *value = *x;
        }
    }
    let bound = nhpid_spec::rules::LIMIT_BOUND;
    spec.inputs
        .iter()
        .enumerate()
        .filter_map(|(i, input)| Some((i, input, input.limit.as_ref()?.expr.value.eval(&env))))
        .map(|(i, input, limit)| {
            if bound.admits(limit) {
                Ok((i, limit))
            } else {
                Err(format!(
                    "the limit of `{}` is {} with these parameter values (--set); a limit must be \
                     a {} number",
                    input.name,
                    compact(limit),
                    bound.word()
                ))
            }
        })
        .collect()
}

/// Fails a run that left `D` (see [`RESIDUAL_TOL`]), naming the first time it did.
/// `|A z|` is checked only when `integral` is set (the continuous closed loop).
pub fn residual_check(traj: &Trajectory, integral: bool) -> Result<(), CliError> {
    let norm = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>().sqrt();
    for s in &traj.samples {
        let checks = [
            ("|A v|", s.constraint_residual, norm(&s.state.v)),
            ("|A z|", s.integral_residual, norm(&s.state.z)),
        ];
        for (what, r, w) in &checks[..if integral { 2 } else { 1 }] {
            let (r, w) = (*r, *w);
            if r > RESIDUAL_TOL * (1.0 + w) {
                return Err(CliError::new(format!(
                    "error: the run left the constraint distribution: {what} = {r:.3e} at t = {} \
                     (tolerance {RESIDUAL_TOL:.0e}·(1 + {w:.3e})); the trajectory is not a solution of \
                     the constrained system\n  = help: tighten --rtol/--atol (dopri5) or --dt (rk4, lie4)",
                    s.t
                )));
            }
        }
    }
    Ok(())
}

/// `--project-initial`: `v₀ ← P_D v₀` (the G-orthogonal projection), reported on stderr.
fn project_initial(sys: &TapeSystem, x0: &mut nhpid_runtime::State) -> Result<(), CliError> {
    let probe = crate::analysis::Probe::from_system(sys.clone());
    let fail =
        |e: &dyn std::fmt::Display| CliError::new(format!("error: cannot project v₀ onto D: {e}"));
    let v = probe.project(&x0.q, &x0.v).map_err(|e| fail(&e))?;
    let moved =
        x0.v.iter()
            .zip(&v)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
    if !v.iter().all(|x| x.is_finite()) {
        return Err(fail(&"the projection is not finite"));
    }
    let names = sys.layout().frame_names();
    let shown: Vec<String> = names
        .iter()
        .zip(&v)
        .map(|(n, x)| format!("{n} = {x:.6}"))
        .collect();
    eprintln!(
        "projected v₀ onto D (G-orthogonally, |Δv| = {moved:.3e}): {}",
        shown.join(", ")
    );
    x0.v = v;
    Ok(())
}

fn progress_bar(t_end: f64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || std::env::var_os("CI").is_some() {
        return None;
    }
    let b = indicatif::ProgressBar::new(1000);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:40} {msg}") {
        b.set_style(style);
    }
    b.set_message(format!("simulating to t = {t_end}"));
    Some(b)
}

fn write_outputs(args: &Args, sys: &TapeSystem, traj: &Trajectory) -> Result<(), CliError> {
    let io = |p: &Path, e: &dyn std::fmt::Display| {
        CliError::new(format!("cannot write {}: {e}", p.display()))
    };
    if let Some(p) = &args.json {
        if p == Path::new("-") {
            let mut out = std::io::stdout().lock();
            json::write(traj, &mut out).map_err(|e| io(p, &e))?;
            let _ = writeln!(out);
        } else {
            create_parent(p)?;
            let f = std::fs::File::create(p).map_err(|e| io(p, &e))?;
            json::write(traj, std::io::BufWriter::new(f)).map_err(|e| io(p, &e))?;
        }
    }
    if let Some(p) = &args.csv {
        let inputs = sys.input_names();
        if p == Path::new("-") {
            let out = std::io::stdout().lock();
            table::write_with_inputs(traj, &inputs, out).map_err(|e| io(p, &e))?;
        } else {
            create_parent(p)?;
            let f = std::fs::File::create(p).map_err(|e| io(p, &e))?;
            table::write_with_inputs(traj, &inputs, std::io::BufWriter::new(f))
                .map_err(|e| io(p, &e))?;
        }
    }
    if let Some(p) = &args.plot {
        create_parent(p)?;
        let svg = plot::time_response(traj).map_err(|e| io(p, &e))?;
        std::fs::write(p, svg).map_err(|e| io(p, &e))?;
        let mut written = vec![p.clone()];
        let stem = p.with_extension("");
        if let Ok(svg) = plot::path(traj) {
            let q = PathBuf::from(format!("{}-path.svg", stem.display()));
            std::fs::write(&q, svg).map_err(|e| io(&q, &e))?;
            written.push(q);
        }
        let r = PathBuf::from(format!("{}-residuals.svg", stem.display()));
        let svg = plot::residuals(traj).map_err(|e| io(&r, &e))?;
        std::fs::write(&r, svg).map_err(|e| io(&r, &e))?;
        written.push(r);
        if let Ok(svg) = plot::tracking(traj) {
            let q = PathBuf::from(format!("{}-tracking.svg", stem.display()));
            std::fs::write(&q, svg).map_err(|e| io(&q, &e))?;
            written.push(q);
        }
        for w in written {
            eprintln!("plot: {}", w.display());
        }
    }
    Ok(())
}

fn create_parent(p: &Path) -> Result<(), CliError> {
    if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::new(format!("cannot create {}: {e}", dir.display())))?;
    }
    Ok(())
}

/// The text summary of a run: final state, V, residuals, where it came to rest.
pub fn report(sys: &TapeSystem, traj: &Trajectory, elapsed: std::time::Duration) -> String {
    let last = traj.last();
    let layout = sys.layout();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: t = {} after {} steps, {} rhs evaluations ({:.1} ms)",
        sys.name(),
        last.t,
        traj.stats.steps,
        traj.stats.rhs_evals,
        elapsed.as_secs_f64() * 1e3
    );
    let mut coords = Vec::new();
    for (c, _, f) in layout.offsets() {
        let slots = &last.state.q[c..c + f.kind.config_len()];
        match f.kind.ops().matrix(slots) {
            Some(rows) => {
                let rows: Vec<String> = rows
                    .iter()
                    .map(|r| {
                        let r: Vec<String> = r.iter().map(|x| format!("{x:.4}")).collect();
                        format!("[{}]", r.join(", "))
                    })
                    .collect();
                coords.push(format!("{} = [{}]", f.name, rows.join(", ")));
            }
            None => coords.push(format!("{} = {:.6e}", f.name, slots[0])),
        }
    }
    let _ = writeln!(out, "  final q      {}", coords.join(", "));
    let vn = last.state.v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let zn = last.state.z.iter().map(|x| x * x).sum::<f64>().sqrt();
    let _ = writeln!(out, "  final |v|    {vn:.3e}   |z| {zn:.3e}");
    let v_name = if last.reference.is_some() {
        "final V(E)"
    } else {
        "final V   "
    };
    let _ = writeln!(out, "  {v_name}   {:.6e}", last.morse);
    let _ = writeln!(
        out,
        "  max |A v|    {:.3e}   max |A z| {:.3e}",
        traj.max_constraint_residual(),
        traj.max_integral_residual()
    );
    if !layout.is_vector_space() {
        let _ = writeln!(out, "  max |QᵀQ−I|  {:.3e}", traj.max_orthogonality_error());
    }
    let first = &traj.samples[0];
    let e0 = first.total_energy();
    let change = traj
        .samples
        .iter()
        .map(|s| (s.total_energy() - e0).abs())
        .fold(0.0, f64::max);
    // Relative to the initial energy when there is one; a run from rest has none to compare to.
    let drift = if e0.abs() > 0.0 {
        format!("max relative change {:.3e}", change / e0.abs())
    } else {
        format!("max change {change:.3e}")
    };
    let _ = writeln!(
        out,
        "  energy       kinetic {:.6e}, potential {:.6e}, total {:.6e} (t = 0: {e0:.6e}; {drift})",
        last.kinetic_energy,
        last.potential_energy,
        last.total_energy()
    );
    if !last.inputs.is_empty() {
        let u: Vec<String> = sys
            .input_names()
            .iter()
            .zip(&last.inputs)
            .map(|(n, u)| format!("{n} = {u:.6e}"))
            .collect();
        let _ = writeln!(out, "  final inputs {}", u.join(", "));
    }
    if last.reference.is_some() {
        out.push_str(&tracking_lines(traj));
        return out;
    }
    let inputs = BlockInputs {
        config: &last.state.q,
        ..Default::default()
    };
    if let Ok(r) = sys.eval_block(BlockKind::ProjectedGradient, inputs) {
        let n = layout.dim();
        let res = r[n..].iter().map(|x| x * x).sum::<f64>().sqrt();
        let _ = writeln!(
            out,
            "  |P_D* dV|    {res:.3e}   (the D-critical residual: 0 on the set the closed loop converges to)"
        );
    }
    out.push_str(&rest_line(sys, traj));
    out
}

/// The tracking summary: the error `|E − e|` per factor at the end and its largest value over
/// the last quarter of the run (a bounded error shows as both staying apart from zero).
fn tracking_lines(traj: &Trajectory) -> String {
    let last = traj.last();
    let t_end = last.t;
    let tail: Vec<&nhpid_runtime::Sample> = traj
        .samples
        .iter()
        .filter(|s| s.t >= 0.75 * t_end)
        .collect();
    let parts: Vec<String> = last
        .tracking_error
        .iter()
        .enumerate()
        .map(|(k, (name, e))| {
            let worst = tail
                .iter()
                .map(|s| s.tracking_error[k].1)
                .fold(0.0, f64::max);
            format!("{name} {e:.3e} (last quarter ≤ {worst:.3e})")
        })
        .collect();
    let worst_v = tail.iter().map(|s| s.morse).fold(0.0, f64::max);
    format!(
        "  tracking     |E − e| at t = {t_end}: {}\n  V(E)         {:.3e} at the end, ≤ {worst_v:.3e} over the last quarter\n",
        parts.join(", "),
        last.morse
    )
}

/// Where the run comes to rest — the nearest D-critical point and whether `V` has a minimum
/// there (the theorem promises convergence to the D-critical set, not to the minimum of `V`) —
/// when its final velocity is at rest ([`REST_TOL`]); otherwise that it is still moving, and
/// the D-critical point nearest to where it is.
fn rest_line(sys: &TapeSystem, traj: &Trajectory) -> String {
    let norm = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>().sqrt();
    let last = traj.last();
    let fastest = traj
        .samples
        .iter()
        .map(|s| norm(&s.state.v))
        .fold(0.0, f64::max);
    let speed = norm(&last.state.v);
    let rest = rest_point(sys, &last.state.q);
    if speed <= REST_TOL * (1.0 + fastest) {
        format!("  comes to rest: {}\n", rest.describe())
    } else {
        format!(
            "  still moving at t = {}: |v| = {:.3e} (at rest below {:.1e}); where it is now: {}\n",
            compact(last.t),
            speed,
            REST_TOL * (1.0 + fastest),
            rest.describe()
        )
    }
}

/// The point of the D-critical set nearest to where a run that ended at `q` is (the report's
/// "comes to rest" line).
pub fn rest_point(sys: &TapeSystem, q: &[f64]) -> crate::analysis::certify::RestPoint {
    let probe = crate::analysis::Probe::from_system(sys.clone());
    crate::analysis::certify::rest_point(&probe, q)
}
