//! `nhpid critical SPEC`: the D-critical set `{P_D* dV = 0}` — points, local dimension, minima.

use super::certify::{domain, setup};
use super::overrides::parse_override;
use super::{CliError, Override, Route, ranges};
use crate::analysis::critical::{self, CriticalOptions};
use crate::analysis::domain::{Range, parse_range};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The spec file (`.nhpid`).
    pub spec: PathBuf,
    /// Range of a coordinate for the starts: NAME=LO:HI (defaults as for `certify`).
    #[arg(long = "box", value_name = "NAME=LO:HI", value_parser = parse_range)]
    pub boxes: Vec<(String, Range)>,
    /// Override a parameter: NAME=VALUE.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    pub set: Vec<Override>,
    /// Number of Levenberg–Marquardt starts.
    #[arg(long, default_value_t = 64, value_parser = ranges::count)]
    pub starts: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Residual tolerance |P_D* dV| of a point of C.
    #[arg(long, default_value_t = 1e-10, value_parser = ranges::positive)]
    pub tol: f64,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// Projection route of the model.
    #[arg(long, value_enum)]
    pub route: Option<Route>,
}

/// The D-critical set `run` prints, for a probe of the spec with its overrides applied
/// (`args.spec`, `args.set` and `args.route` are not read: the caller loaded).
pub fn critical_set(
    args: &Args,
    probe: &crate::analysis::Probe,
) -> Result<critical::CriticalSet, CliError> {
    let mut opts = CriticalOptions::new(domain(probe, &args.boxes, false)?);
    opts.starts = args.starts;
    opts.seed = args.seed;
    opts.tol = args.tol;
    critical::critical_set(probe, &opts).map_err(|e| CliError::new(e.to_string()))
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let (_, probe, _) = setup(&args.spec, args.route, &args.set)?;
    let c = critical_set(&args, &probe)?;
    if args.json {
        let s = serde_json::to_string_pretty(&c).map_err(|e| CliError::new(e.to_string()))?;
        println!("{s}");
    } else {
        print!("{}", critical::report(&c));
    }
    Ok(ExitCode::SUCCESS)
}
