//! `nhpid tune SPEC`: gains that settle fastest over a box of initial states with every
//! command within its actuator limit (docs/tuning.md).

use super::certify::{domain, setup};
use super::integrator::IntegratorArgs;
use super::overrides::{check_gain_box, parse_override};
use super::sweep::{progress_spinner, write};
use super::{CliError, Override, Route, ranges};
use crate::analysis::domain::{Range, parse_range};
use crate::analysis::tune::{self, Budget, TuneOptions, report, write as spec_write};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The spec file (`.nhpid`).
    pub spec: PathBuf,
    /// Range of a coordinate or frame velocity of the initial states: NAME=LO:HI (as sweep's).
    #[arg(long = "box", value_name = "NAME=LO:HI", value_parser = parse_range)]
    pub boxes: Vec<(String, Range)>,
    /// Range of a gain to tune: NAME=LO:HI (kp, kd, ki; default: each gain of the spec that is
    /// not 0, from a hundredth to twice its value).
    #[arg(long = "gain-box", value_name = "NAME=LO:HI", value_parser = parse_range)]
    pub gain_box: Vec<(String, Range)>,
    /// An actuator limit |NAME| ≤ L (an input; without inputs, a force component by frame
    /// velocity name), replacing the spec's limit of that name.
    #[arg(long = "limit", visible_alias = "saturate", value_name = "NAME=L", value_parser = parse_limit)]
    pub limits: Vec<(String, f64)>,
    /// Run the controller sampled at HZ, its output held between samples (as firmware does).
    #[arg(long, value_name = "HZ", value_parser = ranges::positive)]
    pub sample_rate: Option<f64>,
    /// Let commands saturate (clipped at their limits) for at most SECONDS per run, instead of
    /// refusing any command beyond its limit; needs --sample-rate.
    #[arg(long, value_name = "SECONDS", value_parser = ranges::non_negative)]
    pub max_saturated: Option<f64>,
    /// Override a parameter or gain: NAME=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set: Vec<Override>,
    /// Initial states each candidate is scored on.
    #[arg(long, default_value_t = 16, value_parser = ranges::count)]
    pub samples: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value_t = 20.0, value_parser = ranges::positive)]
    pub t_end: f64,
    /// Settled: |P_D* dV| ≤ TOL and |v| ≤ TOL from then on.
    #[arg(long, default_value_t = 1e-2, value_parser = ranges::positive)]
    pub tol: f64,
    /// Score a candidate by this quantile of its runs' settling times (1: the worst run).
    #[arg(long, default_value_t = 1.0, value_parser = ranges::positive)]
    pub quantile: f64,
    /// Seeded points of the gain box screened first.
    #[arg(long, default_value_t = 16)]
    pub screen: usize,
    /// Nelder–Mead starts from the best screened points.
    #[arg(long, default_value_t = 3)]
    pub starts: usize,
    /// Nelder–Mead iterations per start.
    #[arg(long, default_value_t = 30)]
    pub iterations: usize,
    #[command(flatten)]
    pub integrator: IntegratorArgs,
    /// Worker threads (default: all cores); the result does not depend on it.
    #[arg(long, value_parser = ranges::count)]
    pub threads: Option<usize>,
    /// Write the report (every candidate, the front, the verdict) as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write the trade-off (settling time against peak command) as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Write a copy of the spec with the tuned gains (only their numbers change).
    #[arg(long, value_name = "SPEC_OUT")]
    pub write: Option<PathBuf>,
    /// Projection route of the model.
    #[arg(long, value_enum)]
    pub route: Option<Route>,
}

/// `NAME=L` with `L > 0`.
fn parse_limit(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=L"))?;
    Ok((name.trim().to_string(), ranges::positive(value)?))
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let started = std::time::Instant::now();
    let (loaded, probe, x0) = setup(&args.spec, args.route, &args.set)?;
    let gain_box = if args.gain_box.is_empty() {
        let [kp, kd, ki] = probe.gains();
        [("kp", kp), ("kd", kd), ("ki", ki)]
            .into_iter()
            .filter(|(_, g)| *g > 0.0)
            .map(|(n, g)| (n.to_string(), Range::new(g / 100.0, 2.0 * g)))
            .collect()
    } else {
        args.gain_box.clone()
    };
    check_gain_box(&loaded, probe.system(), &gain_box).map_err(CliError::new)?;
    let mut opts = TuneOptions::new(domain(&probe, &args.boxes, true)?, gain_box);
    opts.limits = args.limits.clone();
    opts.sample_rate = args.sample_rate;
    opts.max_saturated = args.max_saturated;
    opts.samples = args.samples;
    opts.seed = args.seed;
    opts.t_end = args.t_end;
    opts.tol = args.tol;
    opts.quantile = args.quantile;
    opts.budget = Budget {
        screen: args.screen,
        starts: args.starts,
        iterations: args.iterations,
    };
    opts.method = args.integrator.method;
    opts.dt = args.integrator.dt;
    opts.rtol = args.integrator.rtol;
    opts.atol = args.integrator.atol;
    let spec_limits = tune::spec_limits(loaded.model.system());
    let bar = progress_spinner("candidates");
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let run = || {
        tune::tune(
            probe,
            &loaded.label,
            &loaded.source,
            &spec_limits,
            &x0,
            &opts,
            Some(&tick),
        )
    };
    let result = match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| CliError::new(format!("cannot start {n} threads: {e}")))?
            .install(run),
        None => run(),
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let r = result.map_err(|e| CliError::new(format!("error: {e}")))?;
    if let Some(p) = &args.json {
        let s = serde_json::to_string(&r).map_err(|e| CliError::new(e.to_string()))?;
        write(p, &(s + "\n"))?;
    }
    if let Some(p) = &args.svg {
        let svg = tune::plot::trade_off_svg(&r).map_err(CliError::new)?;
        write(p, &svg)?;
    }
    print!("{}", report::report(&r, Some(started.elapsed())));
    if !r.feasible() {
        return Err(CliError::new(format!(
            "error: {}",
            tune::infeasible_message(&r)
        )));
    }
    if let Some(p) = &args.write {
        let text = spec_write::with_gains(&loaded.source, &r.best_gains(), opts.digits)
            .map_err(|e| CliError::new(format!("error: --write: {e}")))?;
        write(p, &text)?;
    }
    Ok(ExitCode::SUCCESS)
}
