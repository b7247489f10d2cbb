//! `nhpid check SPEC`: parse, check, build the model, print a summary.

use super::{CliError, Route, print_warnings};
use crate::load::model_from_path_with;
use nhpid_model::{BlockKind, Blocks, ModelOptions};
use nhpid_spec::factors::VelocityNames;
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
    // The report reads the route choice and the geometry: the right-hand side the choice costs
    // is the only block it needs, but for the `limit`s' first command (the controller's blocks).
    let options = ModelOptions {
        route: args.route.and_then(Route::to_model),
        blocks: Blocks::Rhs,
        ..Default::default()
    };
    let loaded = model_from_path_with(&args.spec, &options)?;
    print_warnings(&loaded);
    let limits = initial_limit_warnings(&loaded, &options);
    if !limits.is_empty() {
        eprint!(
            "{}",
            nhpid_spec::render(&limits, &loaded.label, &loaded.source)
        );
    }
    print!("{}", summary(&loaded));
    Ok(ExitCode::SUCCESS)
}

/// W0950 for each `limit` the commands at the spec's initial state exceed (the controller's
/// first sample, `z = 0`), with the command and the limit, at the limit's expression. The
/// controller's blocks are built here (with `options`' route) when the loaded model lacks them.
pub fn initial_limit_warnings(
    loaded: &crate::load::Loaded,
    options: &ModelOptions,
) -> Vec<nhpid_spec::Diagnostic> {
    use nhpid_runtime::{SampledSystem, System as _};
    let s = loaded.model.system();
    if s.inputs.iter().all(|i| i.limit.is_none()) {
        return Vec::new();
    }
    let full;
    let model = if loaded.model.block(BlockKind::ControllerStep).is_some() {
        &loaded.model
    } else {
        let all = ModelOptions {
            blocks: Blocks::All,
            ..options.clone()
        };
        let Ok(m) = nhpid_model::Model::new(s, &all) else {
            return Vec::new();
        };
        full = m;
        &full
    };
    let Ok(sys) = crate::interp::TapeSystem::new(model) else {
        return Vec::new();
    };
    let x0 = crate::interp::initial_state(s);
    let n = sys.layout().dim();
    let (mut gamma, mut u, mut z) = (vec![0.0; n], vec![0.0; s.inputs.len()], vec![0.0; n]);
    if sys
        .controller_step(0.0, &x0.q, &x0.v, &x0.z, 0.0, &mut gamma, &mut u, &mut z)
        .is_err()
    {
        return Vec::new();
    }
    s.inputs
        .iter()
        .zip(&u)
        .filter_map(|(input, &c)| {
            let limit = input.limit.as_ref()?;
            (c.abs() > limit.value).then(|| {
                nhpid_spec::Diagnostic::warning(
                    nhpid_spec::codes::LIMIT_EXCEEDED_AT_INITIAL,
                    format!(
                        "the command `{}` at the initial state is {c:.4}, over its limit {}",
                        input.name, limit.value
                    ),
                    limit.expr.span,
                )
                .with_label(&format!("|{}| ≤ {}", input.name, limit.value))
                .with_note(&format!(
                    "the controller starts saturated ({:.1}× the limit); the integral state is held while it is",
                    c.abs() / limit.value
                ))
                .with_help("lower kp, start closer to the set point, or check that the actuator can deliver it")
            })
        })
        .collect()
}

/// The summary `nhpid check` prints.
pub fn summary(loaded: &crate::load::Loaded) -> String {
    let m = &loaded.model;
    let s = m.system();
    let mut out = String::new();
    let factors: Vec<String> = s
        .factors
        .iter()
        .map(|f| match f.kind.desc().velocities() {
            VelocityNames::Prefixed => format!("{}: {}", f.name, f.kind.keyword()),
            VelocityNames::Listed(_) => format!(
                "{}: {}({})",
                f.name,
                f.kind.keyword(),
                f.velocities.join(", ")
            ),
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
    let _ = writeln!(
        out,
        "  constraints  {k} one-form{}, so D has dimension {}",
        if k == 1 { "" } else { "s" },
        n - k
    );
    if !s.inputs.is_empty() {
        let names: Vec<&str> = s.inputs.iter().map(|i| i.name.as_str()).collect();
        let how = if m.geometry().fully_actuated {
            "fully actuated on D: u solves P_D*(Σ u_i b_i) = P_D* γ exactly"
        } else {
            "under-actuated on D (option actuation = partial): least-squares actuation map"
        };
        let _ = writeln!(out, "  inputs       {} ({how})", names.join(", "));
    }
    let _ = writeln!(
        out,
        "  layout       (q: configuration array, v: frame velocities, u: commands)"
    );
    for line in s.slot_layout().lines() {
        let _ = writeln!(out, "    {line}");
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
        .route_costs()
        .iter()
        .map(|c| match c.built {
            true => format!("{} {} flops", c.route.name(), c.total()),
            false => format!("{} not built (estimate ≥ {})", c.route.name(), c.estimate),
        })
        .collect();
    let _ = writeln!(
        out,
        "  projections  {} route (closed-loop rhs: {})",
        m.route().name(),
        costs.join(", ")
    );
    let _ = writeln!(
        out,
        "  metric       {}{}, {}",
        metric_text(m),
        if matches!(s.metric, nhpid_spec::Metric::Kinetic(_)) {
            " (derived from `kinetic`)"
        } else {
            ""
        },
        if m.geometry().metric_invertible {
            "positive definite"
        } else {
            "degenerate (positive on D)"
        }
    );
    out
}

/// Longest metric text shown; beyond it the entries are counted.
const METRIC_TEXT: usize = 240;

/// The metric `G` the model uses, compactly: `diag(…)` when diagonal, else its nonzero entries
/// on and above the diagonal by frame velocity, cut at [`METRIC_TEXT`] characters.
fn metric_text(m: &nhpid_model::Model) -> String {
    let g = &m.geometry().g;
    let names = m.system().frame_names();
    let n = g.rows;
    let zero = |e| m.ctx().as_rational(e).is_some_and(|r| r.is_zero());
    let diagonal = (0..n).all(|i| (0..n).all(|j| i == j || zero(g.get(i, j))));
    // the model's symbols are named `q:x`, `p:m`, `Q:Q[0,1]`: print them as the spec writes them
    let show = |e| {
        let text = m.ctx().display(e);
        let mut out = String::with_capacity(text.len());
        let mut rest = text.as_str();
        while let Some(k) = rest.find(':') {
            let word_start = rest[..k]
                .rfind(|c: char| !c.is_ascii_alphanumeric() && c != '_')
                .map_or(0, |i| i + 1);
            out.push_str(&rest[..word_start]);
            rest = &rest[k + 1..];
        }
        out.push_str(rest);
        out
    };
    let entries: Vec<String> = if diagonal {
        (0..n).map(|i| show(g.get(i, i))).collect()
    } else {
        (0..n)
            .flat_map(|i| (i..n).map(move |j| (i, j)))
            .filter(|&(i, j)| !zero(g.get(i, j)))
            .map(|(i, j)| format!("g[{},{}] = {}", names[i], names[j], show(g.get(i, j))))
            .collect()
    };
    let mut text = String::new();
    for (k, e) in entries.iter().enumerate() {
        let sep = if k == 0 { "" } else { ", " };
        if text.len() + sep.len() + e.len() > METRIC_TEXT {
            text.push_str(&format!("{sep}… {} more", entries.len() - k));
            break;
        }
        text.push_str(sep);
        text.push_str(e);
    }
    if diagonal {
        format!("G = diag({text})")
    } else {
        format!("G: {text}")
    }
}
