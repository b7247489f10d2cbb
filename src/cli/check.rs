//! `nhpid check SPEC`: parse, check, build the model, print a summary.

use super::{CliError, Route, print_warnings};
use crate::load::model_from_path_with;
use nhpid_model::ModelOptions;
use nhpid_spec::FactorKind;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (`.nhpid`).
    pub spec: PathBuf,
    /// Projection route to build (default: the spec's, else chosen by flops).
    #[arg(long, value_enum)]
    pub route: Option<Route>,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let options = ModelOptions {
        route: args.route.and_then(Route::to_model),
        ..Default::default()
    };
    let loaded = model_from_path_with(&args.spec, &options)?;
    print_warnings(&loaded);
    print!("{}", summary(&loaded));
    Ok(ExitCode::SUCCESS)
}

/// The summary `nhpid check` prints.
pub fn summary(loaded: &crate::load::Loaded) -> String {
    let m = &loaded.model;
    let s = &m.system;
    let mut out = String::new();
    let factors: Vec<String> = s
        .factors
        .iter()
        .map(|f| match f.kind {
            FactorKind::R => format!("{}: R", f.name),
            FactorKind::S1 => format!("{}: S1", f.name),
            FactorKind::SO3 => format!("{}: SO3({})", f.name, f.velocities.join(", ")),
        })
        .collect();
    let params: Vec<String> = s
        .params
        .iter()
        .map(|p| format!("{} = {}", p.name, p.default))
        .collect();
    let (n, k) = (m.dim(), m.constraint_count());
    let _ = writeln!(out, "{} ({}): ok", s.name, loaded.label);
    let _ = writeln!(out, "  space        {}", factors.join(" × "));
    let _ = writeln!(
        out,
        "  frame        {}   (n = {n})",
        s.frame_names().join(", ")
    );
    let _ = writeln!(out, "  constraints  m = {k}, so D has dimension {}", n - k);
    if !s.inputs.is_empty() {
        let names: Vec<&str> = s.inputs.iter().map(|i| i.name.as_str()).collect();
        let how = if m.geometry.fully_actuated {
            "fully actuated on D: u solves P_D*(Σ u_i b_i) = P_D* γ exactly"
        } else {
            "under-actuated on D (option actuation = partial): least-squares actuation map"
        };
        let _ = writeln!(out, "  inputs       {} ({how})", names.join(", "));
    }
    let _ = writeln!(
        out,
        "  params       {}",
        if params.is_empty() {
            "none".into()
        } else {
            params.join(", ")
        }
    );
    let _ = writeln!(
        out,
        "  gains        kp = {}, kd = {}, ki = {}",
        s.gains.kp, s.gains.kd, s.gains.ki
    );
    let costs: Vec<String> = m
        .route_costs
        .iter()
        .map(|c| format!("{} {} flops", c.route.name(), c.total()))
        .collect();
    let _ = writeln!(
        out,
        "  projections  {} route (closed-loop rhs: {})",
        m.route.name(),
        costs.join(", ")
    );
    let _ = writeln!(
        out,
        "  metric       {}",
        if m.geometry.metric_invertible {
            "positive definite"
        } else {
            "degenerate (positive on D)"
        }
    );
    out
}
