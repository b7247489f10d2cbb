//! `nhpid sweep SPEC --samples N`: Monte Carlo over initial conditions (and gains), in parallel,
//! reproducible from the seed, in mergeable shards (`--shard I/N`, then `--merge FILES...`).

use super::certify::{count, domain, setup};
use super::integrator::IntegratorArgs;
use super::overrides::parse_override;
use super::{CliError, Override, Route, ranges};
use crate::analysis::domain::{Range, parse_range};
use crate::analysis::sweep::{self, Shard, SweepOptions, SweepReport};
use nhpid_runtime::LyapunovConstants;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The spec file (`.nhpid`); not needed with `--merge`.
    #[arg(required_unless_present = "merge")]
    pub spec: Option<PathBuf>,
    /// Number of samples of the whole sweep (a shard runs its share).
    #[arg(long, default_value_t = 100, value_parser = ranges::count)]
    pub samples: usize,
    /// Range of a coordinate or frame velocity: NAME=LO:HI (velocities are projected onto D).
    #[arg(long = "box", value_name = "NAME=LO:HI", value_parser = parse_range)]
    pub boxes: Vec<(String, Range)>,
    /// Range of a gain or parameter sampled per run: NAME=LO:HI (e.g. kp=5:40).
    #[arg(long = "gain-box", value_name = "NAME=LO:HI", value_parser = parse_range)]
    pub gain_box: Vec<(String, Range)>,
    /// Override a parameter or gain: NAME=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set: Vec<Override>,
    #[arg(long, default_value_t = 20.0, value_parser = ranges::positive)]
    pub t_end: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run only the samples with index ≡ I (mod N).
    #[arg(long, value_name = "I/N", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Converged: |P_D* dV| ≤ TOL and |v| ≤ TOL at t_end; for a tracking spec, tracked: V(E) ≤ TOL
    /// over the last quarter (V is quadratic in the error: 1e-4 is an error of about 0.014).
    #[arg(long, default_value_t = 1e-2, value_parser = ranges::positive)]
    pub tol: f64,
    #[command(flatten)]
    pub integrator: IntegratorArgs,
    /// Constants of the monitored W (default: derived from λ, μ and each sample's gains).
    #[arg(long, value_delimiter = ',', value_name = "A,B,G,S", value_parser = ranges::positive)]
    pub lyapunov: Vec<f64>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = ranges::count)]
    pub threads: Option<usize>,
    /// Write the report (summary and per-sample results) as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write a scatter plot of the sampled initial conditions, coloured by outcome.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// The two sampled dimensions plotted (default: the first two).
    #[arg(long, value_delimiter = ',', value_name = "X,Y")]
    pub axes: Vec<String>,
    /// Merge shard reports (JSON files of one sweep) instead of running.
    #[arg(long, num_args = 1.., value_name = "FILES")]
    pub merge: Vec<PathBuf>,
}

/// The sweep options the arguments describe, for a loaded probe.
pub fn options(args: &Args, probe: &crate::analysis::Probe) -> Result<SweepOptions, CliError> {
    count("--lyapunov", &args.lyapunov, 4)?;
    count("--axes", &args.axes, 2)?;
    let mut o = SweepOptions::new(domain(probe, &args.boxes, true)?, args.samples);
    o.gain_box = args.gain_box.clone();
    o.seed = args.seed;
    o.t_end = args.t_end;
    o.tol = args.tol;
    o.method = args.integrator.method;
    o.dt = args.integrator.dt;
    o.rtol = args.integrator.rtol;
    o.atol = args.integrator.atol;
    if let [alpha, beta, gamma, sigma] = args.lyapunov[..] {
        o.lyapunov = Some(LyapunovConstants {
            alpha,
            beta,
            gamma,
            sigma,
        });
    }
    o.sets = args.set.iter().map(|s| format!("{s:?}")).collect();
    Ok(o)
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let started = std::time::Instant::now();
    let (report, elapsed) = if !args.merge.is_empty() {
        let parts = args
            .merge
            .iter()
            .map(|p| read_report(p))
            .collect::<Result<Vec<_>, _>>()?;
        (
            sweep::merge(parts).map_err(|e| CliError::new(e.to_string()))?,
            None,
        )
    } else {
        let spec = args
            .spec
            .as_deref()
            .expect("clap requires SPEC without --merge");
        let (loaded, probe, _) = setup(spec, None::<Route>, &args.set)?;
        let count = match args.shard {
            Some(s) => (s.index..args.samples).step_by(s.count).count(),
            None => args.samples,
        };
        let bar = progress_bar(count as u64);
        let tick = || {
            if let Some(b) = &bar {
                b.inc(1);
            }
        };
        let report = sweep_report(&args, &loaded, probe, Some(&tick))?;
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        (report, Some(started.elapsed()))
    };
    if let Some(p) = &args.json {
        let s = serde_json::to_string(&report).map_err(|e| CliError::new(e.to_string()))?;
        write(p, &(s + "\n"))?;
    }
    if let Some(p) = &args.svg {
        let dims = sweep::plot_dims(&report);
        let index = |name: &str| {
            dims.iter().position(|d| d == name).ok_or_else(|| {
                CliError::new(format!(
                    "--axes {name}: not a sampled dimension; have {}",
                    dims.join(", ")
                ))
            })
        };
        let (x, y) = match &args.axes[..] {
            [a, b] => (index(a)?, index(b)?),
            _ => (0, 1.min(dims.len().saturating_sub(1))),
        };
        write(p, &sweep::svg(&report, x, y))?;
    }
    print!("{}", sweep::report(&report, elapsed));
    Ok(ExitCode::SUCCESS)
}

/// The sweep `run` reports, for a probe of the loaded spec with its overrides applied
/// (`args.spec` and `args.set` are not read: the caller loaded), on `args.threads` threads;
/// `progress` is called once per finished sample.
pub fn sweep_report(
    args: &Args,
    loaded: &crate::load::Loaded,
    probe: crate::analysis::Probe,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Result<SweepReport, CliError> {
    let opts = options(args, &probe)?;
    super::overrides::check_gain_box(loaded, probe.system(), &args.gain_box)
        .map_err(CliError::new)?;
    let run = move || {
        sweep::sweep(
            probe,
            &loaded.label,
            &loaded.source,
            &opts,
            args.shard,
            progress,
        )
    };
    match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| CliError::new(format!("cannot start {n} threads: {e}")))?
            .install(run),
        None => run(),
    }
    .map_err(|e| CliError::new(e.to_string()))
}

fn read_report(p: &Path) -> Result<SweepReport, CliError> {
    let text = std::fs::read_to_string(p)
        .map_err(|e| CliError::new(format!("cannot read {}: {e}", p.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| CliError::new(format!("{}: not a sweep report: {e}", p.display())))
}

pub(super) fn write(p: &Path, s: &str) -> Result<(), CliError> {
    if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::new(format!("cannot create {}: {e}", dir.display())))?;
    }
    std::fs::write(p, s).map_err(|e| CliError::new(format!("cannot write {}: {e}", p.display())))
}

/// Whether progress is shown: on a terminal, outside CI.
fn show_progress() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("CI").is_none()
}

/// A spinner counting `what` (for work whose total is not known in advance).
pub(super) fn progress_spinner(what: &str) -> Option<indicatif::ProgressBar> {
    if !show_progress() {
        return None;
    }
    let b = indicatif::ProgressBar::new_spinner();
    if let Ok(style) =
        indicatif::ProgressStyle::with_template(&format!("{{spinner}} {{pos}} {what} {{elapsed}}"))
    {
        b.set_style(style);
    }
    b.enable_steady_tick(std::time::Duration::from_millis(200));
    Some(b)
}

fn progress_bar(n: u64) -> Option<indicatif::ProgressBar> {
    if !show_progress() {
        return None;
    }
    let b = indicatif::ProgressBar::new(n);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} samples {eta}")
    {
        b.set_style(style);
    }
    Some(b)
}
