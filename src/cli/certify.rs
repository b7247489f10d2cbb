//! `nhpid certify SPEC`: the paper's gain certificate (λ, μ, theorem `thmcldinv`) and a direct
//! check of its Lyapunov function.

use super::overrides::{apply_overrides, parse_override};
use super::{CliError, Override, Route, print_warnings};
use crate::analysis::certify::{self, CertifyOptions, Decay, SearchOptions};
use crate::analysis::domain::{Range, parse_range};
use crate::analysis::{Domain, Probe};
use crate::interp::{TapeSystem, initial_state};
use crate::load::{Loaded, model_from_path_with};
use nhpid_model::ModelOptions;
use nhpid_runtime::{LyapunovConstants, State, System};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (`.nhpid`).
    pub spec: PathBuf,
    /// Range of a coordinate in χ₀: NAME=LO:HI (default ±2 for R, [-π, π] for S1; a rotation
    /// Q=0:ANGLE samples a ball of that angle instead of the whole group).
    #[arg(long = "box", value_name = "NAME=LO:HI", value_parser = parse_range)]
    pub boxes: Vec<(String, Range)>,
    /// Override a parameter, gain or initial value: NAME=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set: Vec<Override>,
    /// Deterministic samples of χ₀ for each supremum (at least 1).
    #[arg(long, default_value_t = 300)]
    pub samples: usize,
    /// Nelder–Mead refinements from the best samples.
    #[arg(long, default_value_t = 4)]
    pub refine: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Constants of W for the direct check (default: derived from the proof).
    #[arg(long, value_delimiter = ',', value_name = "A,B,G,S")]
    pub lyapunov: Vec<f64>,
    /// Also check the theorem with claimed constants LAMBDA,MU (the paper's unicycle: 4,1).
    #[arg(long, value_delimiter = ',', value_name = "LAMBDA,MU")]
    pub compare: Vec<f64>,
    /// Samples of χ₀ × D × D for the direct check.
    #[arg(long, default_value_t = 200)]
    pub direct_samples: usize,
    /// Largest metric norm of the sampled velocities and integral errors (> 0).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub radius: f64,
    /// Starts of the search for the D-critical points of χ₀ (the targeted check).
    #[arg(long, default_value_t = 32)]
    pub critical_starts: usize,
    /// Nelder–Mead starts of the targeted search for the largest Ẇ.
    #[arg(long, default_value_t = 8)]
    pub starts: usize,
    /// Search for constants of W that work (an LP over samples, refined by the optimiser).
    #[arg(long)]
    pub search: bool,
    /// The decay the search asks: `n` (Ẇ ≤ −εN, N = |P_D grad V|² + |v|² + |z|²) or `w:E`
    /// (Ẇ ≤ −E·W − εN).
    #[arg(long, default_value = "n", value_parser = parse_decay)]
    pub decay: Decay,
    /// Initial samples of the search.
    #[arg(long, default_value_t = 200)]
    pub search_samples: usize,
    /// Counterexample-guided rounds of the search at most.
    #[arg(long, default_value_t = 8)]
    pub search_rounds: usize,
    /// Fresh samples of the search's verification.
    #[arg(long, default_value_t = 1000)]
    pub verify_samples: usize,
    /// Simulated runs for the direct check.
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Final time of those runs (> 0).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub t_end: f64,
    /// Print the certificate as JSON.
    #[arg(long)]
    pub json: bool,
    /// Projection route of the model.
    #[arg(long, value_enum)]
    pub route: Option<Route>,
}

/// Load a spec, compile its tapes and apply `--set` overrides (shared by the analysis commands).
pub(super) fn setup(
    spec: &Path,
    route: Option<Route>,
    set: &[Override],
) -> Result<(Loaded, Probe, State), CliError> {
    let options = ModelOptions {
        route: route.and_then(Route::to_model),
        ..Default::default()
    };
    let loaded = model_from_path_with(spec, &options)?;
    print_warnings(&loaded);
    let mut sys = TapeSystem::new(&loaded.model)
        .map_err(|e| CliError::new(format!("cannot compile the model's tapes: {e}")))?;
    let mut x0 = initial_state(loaded.model.system());
    apply_overrides(&mut sys, &mut x0, set).map_err(CliError::new)?;
    super::overrides::check_run_values(&loaded, &sys).map_err(CliError::new)?;
    let probe = Probe::from_model_system(&loaded.model, sys);
    Ok((loaded, probe, x0))
}

pub(super) fn domain(
    probe: &Probe,
    boxes: &[(String, Range)],
    velocities: bool,
) -> Result<Domain, CliError> {
    Domain::with_ranges(probe.system().layout(), boxes, velocities)
        .map_err(|e| CliError::new(e.to_string()))
}

/// `n` or `w:E` (E > 0).
fn parse_decay(s: &str) -> Result<Decay, String> {
    match s.split_once(':') {
        None if s == "n" => Ok(Decay::Norm),
        Some(("w", e)) => match e.parse::<f64>() {
            Ok(e) if e > 0.0 && e.is_finite() => Ok(Decay::W(e)),
            _ => Err(format!("`w:E` needs a rate E > 0, got `{e}`")),
        },
        _ => Err(format!("expected `n` or `w:E` (E > 0), got `{s}`")),
    }
}

/// A range error for a certify flag.
fn range(flag: &str, value: impl std::fmt::Display, need: &str) -> CliError {
    CliError {
        message: format!("error: {flag} {value} is out of range: {need}"),
        code: 2,
    }
}

/// Range checks of the numeric flags (clap checks only their types).
fn validate(args: &Args) -> Result<(), CliError> {
    let positive = |flag: &str, x: f64| {
        if x > 0.0 && x.is_finite() {
            Ok(())
        } else {
            Err(range(flag, x, "it must be a finite number > 0"))
        }
    };
    positive("--radius", args.radius)?;
    positive("--t-end", args.t_end)?;
    for (flag, n) in [
        ("--samples", args.samples),
        ("--direct-samples", args.direct_samples),
        ("--search-samples", args.search_samples),
        ("--verify-samples", args.verify_samples),
    ] {
        if n == 0 {
            return Err(range(flag, n, "at least 1 sample is needed"));
        }
    }
    for (flag, xs) in [("--lyapunov", &args.lyapunov), ("--compare", &args.compare)] {
        if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
            return Err(range(flag, x, "every value must be finite"));
        }
    }
    Ok(())
}

/// The options `run` derives from the arguments.
pub fn options(args: &Args, probe: &Probe) -> Result<CertifyOptions, CliError> {
    count("--lyapunov", &args.lyapunov, 4)?;
    count("--compare", &args.compare, 2)?;
    validate(args)?;
    let mut o = CertifyOptions::new(domain(probe, &args.boxes, false)?);
    o.samples = args.samples;
    o.critical_starts = args.critical_starts;
    o.starts = args.starts;
    if args.search {
        o.search = Some(SearchOptions {
            decay: args.decay,
            samples: args.search_samples,
            rounds: args.search_rounds,
            verify_samples: args.verify_samples,
            ..Default::default()
        });
    }
    o.refine = args.refine;
    o.seed = args.seed;
    o.direct_samples = args.direct_samples;
    o.radius = args.radius;
    o.runs = args.runs;
    o.t_end = args.t_end;
    if let [alpha, beta, gamma, sigma] = args.lyapunov[..] {
        o.lyapunov = Some(LyapunovConstants {
            alpha,
            beta,
            gamma,
            sigma,
        });
    }
    if let [l, m] = args.compare[..] {
        o.compare = Some((l, m));
    }
    Ok(o)
}

/// A comma-separated option must have exactly `k` values when given.
pub(super) fn count<T>(what: &str, xs: &[T], k: usize) -> Result<(), CliError> {
    if xs.is_empty() || xs.len() == k {
        Ok(())
    } else {
        Err(CliError::new(format!(
            "{what} takes {k} comma-separated values, got {}",
            xs.len()
        )))
    }
}

/// The certificate `run` prints, for a probe of the spec with its overrides applied and the
/// initial state (`args.spec`, `args.set` and `args.route` are not read: the caller loaded).
pub fn certificate(
    args: &Args,
    probe: &Probe,
    x0: &State,
) -> Result<certify::Certificate, CliError> {
    let opts = options(args, probe)?;
    certify::certify(probe, x0, &opts).map_err(|e| CliError::new(e.to_string()))
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let (_, probe, x0) = setup(&args.spec, args.route, &args.set)?;
    let cert = certificate(&args, &probe, &x0)?;
    if args.json {
        let s = serde_json::to_string_pretty(&cert).map_err(|e| CliError::new(e.to_string()))?;
        println!("{s}");
    } else {
        print!("{}", certify::report(&cert));
    }
    // One verdict, one exit status: 0 certified, 1 a violation (or the conditions fail),
    // 2 the theorem does not apply.
    Ok(ExitCode::from(cert.verdict.exit_code()))
}
