//! `nhpid generate SPEC [-o FILE] [--check]`: the generated Rust of a spec.

use super::CliError;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (`.nhpid`).
    pub spec: PathBuf,
    /// Write to FILE (only if its contents change) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Do not write: exit 1 when FILE is missing or stale.
    #[arg(long, requires = "output")]
    pub check: bool,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let label = stable_label(&args.spec);
    let source = std::fs::read_to_string(&args.spec)
        .map_err(|e| CliError::new(format!("cannot read `{label}`: {e}")))?;
    let generated = nhpid_emit::generate(&source, &label)
        .map_err(|d| CliError::new(nhpid_spec::render(&d, &label, &source)))?;
    if !generated.warnings.is_empty() {
        eprint!(
            "{}",
            nhpid_spec::render(&generated.warnings, &label, &source)
        );
    }
    // Files meant for review go through rustfmt when it is installed (layout only: the code is
    // the macro's expansion token for token); the staleness check ignores layout.
    let formatted = nhpid_emit::rustfmt(&generated.code).unwrap_or_else(|_| generated.code.clone());
    match (&args.output, args.check) {
        (None, _) => {
            std::io::stdout()
                .write_all(formatted.as_bytes())
                .map_err(|e| CliError::new(e.to_string()))?;
        }
        (Some(path), true) => {
            if !path.exists() {
                return Err(CliError::new(format!(
                    "{} does not exist: generate it with `nhpid generate {} -o {}`",
                    path.display(),
                    label,
                    path.display()
                )));
            }
            let current = nhpid_emit::is_current_code(path, &generated.code)
                .map_err(|e| CliError::new(format!("cannot read {}: {e}", path.display())))?;
            if !current {
                return Err(CliError::new(format!(
                    "{} is stale: regenerate it with `nhpid generate {} -o {}`",
                    path.display(),
                    label,
                    path.display()
                )));
            }
            eprintln!("{} is current", path.display());
        }
        (Some(path), false) => {
            let changed = nhpid_emit::write_if_changed(path, &formatted)
                .map_err(|e| CliError::new(format!("cannot write {}: {e}", path.display())))?;
            eprintln!(
                "{} {}",
                if changed { "wrote" } else { "unchanged:" },
                path.display()
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The spec's name in the generated header and docs, independent of how the path was typed and
/// of the working directory: relative to the nearest enclosing directory with a `Cargo.toml`
/// (the crate or workspace the file belongs to), else the path without a leading `./`.
fn stable_label(spec: &std::path::Path) -> String {
    let fallback = || {
        spec.display()
            .to_string()
            .trim_start_matches("./")
            .to_string()
    };
    let Ok(abs) = spec.canonicalize() else {
        return fallback();
    };
    let mut dir = abs.parent();
    while let Some(d) = dir {
        if d.join("Cargo.toml").is_file() {
            if let Ok(rel) = abs.strip_prefix(d) {
                return rel.to_string_lossy().replace('\\', "/");
            }
        }
        dir = d.parent();
    }
    fallback()
}
