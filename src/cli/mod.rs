//! The `nhpid` command line: one module per subcommand, each a thin layer over the library.

// Public (like this module) for the Python package, which runs the same commands from keyword
// arguments: each command's `Args` and its library function that returns what `run` prints.
pub mod certify;
mod check;
pub mod critical;
pub mod generate;
mod integrator;
mod overrides;
mod ranges;
mod sampled_report;
pub mod simulate;
pub mod sweep;
mod tune;

use clap::{Parser, Subcommand, ValueEnum};
use std::process::ExitCode;

pub use overrides::{Override, apply_overrides, check_gain_box, check_run_values, parse_override};

/// Geometric PID controllers for nonholonomic mechanical systems, generated as Rust.
#[derive(Debug, Parser)]
#[command(name = "nhpid", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Evaluate the model through the tape interpreter instead of native code compiled at run
    /// time (also: NHPID_NO_JIT=1). Same results; slower, no compile step.
    #[arg(long, global = true)]
    pub no_jit: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parse and check a spec, build its model, and print a summary.
    Check(check::Args),
    /// Write the specialised Rust code of a spec (the same code `nhpid::system!` expands to).
    Generate(generate::Args),
    /// Simulate the closed loop of a spec (tape-backed: no compile step).
    Simulate(simulate::Args),
    /// Check the gains against the paper's theorem (λ, μ over a box) and its Lyapunov function.
    Certify(certify::Args),
    /// Find the D-critical set {P_D* dV = 0}: points, local dimension, minima of V on it.
    Critical(critical::Args),
    /// Monte Carlo sweep of initial conditions (and gains): basin of attraction, in shards.
    Sweep(sweep::Args),
    /// Tune the gains under actuator limits: fastest settling over a box of initial states.
    Tune(tune::Args),
}

/// How projections are computed (overrides the spec's `option projection`): `auto` or a row of
/// the model's route table, whose names and one-line summaries `--help` lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Route(Option<nhpid_model::RouteKind>);

impl Route {
    /// Choose by estimated cost.
    pub const AUTO: Route = Route(None);

    /// The model's route (`None` for auto).
    pub fn to_model(self) -> Option<nhpid_model::RouteKind> {
        self.0
    }
}

impl ValueEnum for Route {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::OnceLock<Vec<Route>> = std::sync::OnceLock::new();
        ALL.get_or_init(|| {
            std::iter::once(Route::AUTO)
                .chain(nhpid_model::RouteKind::all().map(|k| Route(Some(k))))
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(match self.0 {
            None => clap::builder::PossibleValue::new("auto")
                .help("choose by the estimated cost of the closed loop"),
            Some(k) => clap::builder::PossibleValue::new(k.name()).help(k.summary()),
        })
    }
}

/// A failure of a subcommand: its message goes to stderr and the process exits with `code`.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: u8,
}

impl CliError {
    pub fn new(message: impl Into<String>) -> Self {
        CliError {
            message: message.into(),
            code: 1,
        }
    }
}

impl From<crate::load::LoadError> for CliError {
    fn from(e: crate::load::LoadError) -> Self {
        CliError::new(e.to_string())
    }
}

/// Run the CLI on the process arguments.
pub fn main() -> ExitCode {
    run(Cli::parse())
}

/// Run a parsed command line; prints errors and returns the exit code.
pub fn run(cli: Cli) -> ExitCode {
    if cli.no_jit {
        crate::interp::Backend::set_default(crate::interp::Backend::Interpreter);
    }
    let result = match cli.command {
        Command::Check(a) => check::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Certify(a) => certify::run(a),
        Command::Critical(a) => critical::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Tune(a) => tune::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            let msg = e.message.trim_end();
            if !msg.is_empty() {
                eprintln!("{msg}");
            }
            ExitCode::from(e.code)
        }
    }
}

fn print_warnings(loaded: &crate::load::Loaded) {
    if !loaded.warnings.is_empty() {
        eprint!("{}", loaded.warnings);
    }
}

#[cfg(test)]
mod route_tests {
    use super::Route;
    use clap::ValueEnum;

    #[test]
    fn every_cli_route_but_auto_is_a_model_route() {
        for r in Route::value_variants() {
            assert_eq!(r.to_model().is_none(), *r == Route::AUTO, "{r:?}");
        }
        let kkt = Route::from_str("kkt", false).unwrap();
        assert_eq!(kkt.to_model(), Some(nhpid_model::RouteKind::KKT));
    }
}
