//! `nhpid generate SPEC [-o FILE] [--check] [--controller [--float f32] [--c-api]] [--fixed-params]`: the generated Rust of
//! a spec (the simulation module, or the standalone controller).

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
    /// Emit the standalone controller (`no_std`, no heap; its header names its one dependency)
    /// instead of the simulation module.
    #[arg(long)]
    pub controller: bool,
    /// Floating-point type of the standalone controller: f64 or f32.
    #[arg(
        long,
        value_name = "TYPE",
        default_value = "f64",
        requires = "controller"
    )]
    pub float: nhpid_emit::Float,
    /// With the controller's C ABI: `extern "C"` functions over caller-provided storage, and a C
    /// header declaring them written next to FILE (`ctl.rs` → `ctl.h`) or to `--header`.
    #[arg(long, requires_all = ["controller", "output"])]
    pub c_api: bool,
    /// Where `--c-api` writes the C header.
    #[arg(long, value_name = "FILE", requires = "c_api")]
    pub header: Option<PathBuf>,
    /// The C symbols' prefix (`NAME_update`; default: the system name in lower case).
    #[arg(long, value_name = "NAME", requires = "c_api", value_parser = c_identifier)]
    pub c_prefix: Option<String>,
    /// Compile the spec's parameters in as constants, as `option parameters = fixed;` does
    /// (the compiler folds them; `set_param` of one is then an error; gains stay settable).
    #[arg(long)]
    pub fixed_params: bool,
}

/// The flags that shape the output, as the command that regenerates the file must repeat them.
fn flags(args: &Args) -> String {
    let mut f = String::new();
    if args.controller {
        f.push_str(" --controller");
        if args.float == nhpid_emit::Float::F32 {
            f.push_str(" --float f32");
        }
    }
    if args.c_api {
        f.push_str(" --c-api");
        if let Some(h) = &args.header {
            f.push_str(&format!(" --header {}", h.display()));
        }
        if let Some(p) = &args.c_prefix {
            f.push_str(&format!(" --c-prefix {p}"));
        }
    }
    if args.fixed_params {
        f.push_str(" --fixed-params");
    }
    f
}

/// A C identifier (the symbols' prefix).
fn c_identifier(s: &str) -> Result<String, String> {
    let mut chars = s.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(s.to_string())
    } else {
        Err(format!("`{s}` is not a C identifier"))
    }
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let label = stable_label(&args.spec);
    let source = std::fs::read_to_string(&args.spec)
        .map_err(|e| CliError::new(format!("cannot read `{label}`: {e}")))?;
    let mut header = None;
    let generated = if args.c_api {
        generate_c_api(&source, &label, &args).map(|(g, h)| {
            header = Some(h);
            g
        })
    } else {
        generated(&args, &source, &label)
    }
    .map_err(|d| CliError::new(nhpid_spec::render(&d, &label, &source)))?;
    if !generated.warnings.is_empty() {
        eprint!(
            "{}",
            nhpid_spec::render(&generated.warnings, &label, &source)
        );
    }
    // The generator's printer makes the layout: no external formatter runs, so `generate` cannot
    // hang in one and `--check` is a byte comparison.
    let mut files = vec![(args.output.clone(), generated.code.clone())];
    if let (Some(h), Some(out)) = (header, &args.output) {
        let path = args
            .header
            .clone()
            .unwrap_or_else(|| out.with_extension("h"));
        files.push((Some(path), h));
    }
    for (output, code) in &files {
        emit(&args, &label, output.as_ref(), code)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes, checks or prints one generated file.
fn emit(args: &Args, label: &str, output: Option<&PathBuf>, code: &str) -> Result<(), CliError> {
    match (output, args.check) {
        (None, _) => {
            std::io::stdout()
                .write_all(code.as_bytes())
                .map_err(|e| CliError::new(e.to_string()))?;
        }
        (Some(path), true) => {
            let regenerate = format!(
                "nhpid generate {label}{} -o {}",
                flags(args),
                args.output.as_ref().unwrap_or(path).display()
            );
            if !path.exists() {
                return Err(CliError::new(format!(
                    "{} does not exist: generate it with `{regenerate}`",
                    path.display()
                )));
            }
            let current = nhpid_emit::is_current(path, code)
                .map_err(|e| CliError::new(format!("cannot read {}: {e}", path.display())))?;
            if !current {
                return Err(CliError::new(format!(
                    "{} is stale: regenerate it with `{regenerate}`",
                    path.display()
                )));
            }
            eprintln!("{} is current", path.display());
        }
        (Some(path), false) => {
            let changed = nhpid_emit::write_if_changed(path, code)
                .map_err(|e| CliError::new(format!("cannot write {}: {e}", path.display())))?;
            eprintln!(
                "{} {}",
                if changed { "wrote" } else { "unchanged:" },
                path.display()
            );
        }
    }
    Ok(())
}

/// `--c-api`: the controller with its C ABI, and the C header.
pub fn generate_c_api(
    source: &str,
    label: &str,
    args: &Args,
) -> Result<(nhpid_emit::Generated, String), Vec<nhpid_spec::Diagnostic>> {
    let mut checked = nhpid_spec::load(source)?;
    if args.fixed_params {
        checked.system.options.parameters = nhpid_spec::Parameters::Fixed;
    }
    let model = nhpid_model::Model::new(&checked.system, &emitted())?;
    let mut warnings = checked.warnings;
    warnings.extend(model.warnings().iter().cloned());
    let (code, header, stats) =
        nhpid_emit::generate_controller_c_api(&model, label, args.float, args.c_prefix.as_deref())?;
    let generated = nhpid_emit::Generated {
        code,
        warnings,
        stats,
    };
    Ok((generated, header))
}

/// The code `run` writes for the spec text `source` (named `label` in its header and
/// diagnostics; [`stable_label`] for a file), as `args` shape it (`args.spec` and the output
/// flags are not read; with `--c-api`, the Rust file, the header being [`generate_c_api`]'s).
pub fn generated(
    args: &Args,
    source: &str,
    label: &str,
) -> Result<nhpid_emit::Generated, Vec<nhpid_spec::Diagnostic>> {
    if args.c_api {
        generate_c_api(source, label, args).map(|(code, _header)| code)
    } else if args.fixed_params {
        generate_fixed(source, label, args)
    } else if args.controller {
        let options = nhpid_emit::ControllerOptions {
            float: args.float,
            model: emitted(),
        };
        nhpid_emit::generate_controller(source, label, &options)
    } else {
        nhpid_emit::generate_with(source, label, &emitted())
    }
}

/// The model options of every `generate` path: the blocks generated code prints, on the
/// route the spec asks for or `auto` chooses (the same bytes as building every block).
fn emitted() -> nhpid_model::ModelOptions {
    nhpid_model::ModelOptions {
        blocks: nhpid_model::Blocks::Emitted,
        ..Default::default()
    }
}

/// `--fixed-params`: the spec checked, its `option parameters` set to `fixed`, then generated
/// from the model (the same code as the option in the spec gives).
fn generate_fixed(
    source: &str,
    label: &str,
    args: &Args,
) -> Result<nhpid_emit::Generated, Vec<nhpid_spec::Diagnostic>> {
    let mut checked = nhpid_spec::load(source)?;
    checked.system.options.parameters = nhpid_spec::Parameters::Fixed;
    let model = nhpid_model::Model::new(&checked.system, &emitted())?;
    let mut warnings = checked.warnings;
    warnings.extend(model.warnings().iter().cloned());
    let (code, stats) = if args.controller {
        nhpid_emit::generate_controller_model(&model, label, args.float)?
    } else {
        nhpid_emit::generate_model(&model, label)?
    };
    Ok(nhpid_emit::Generated {
        code,
        warnings,
        stats,
    })
}

/// The spec's name in the generated header and docs, independent of how the path was typed and
/// of the working directory: relative to the nearest enclosing directory with a `Cargo.toml`
/// (the crate or workspace the file belongs to), else the path without a leading `./`.
pub fn stable_label(spec: &std::path::Path) -> String {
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
        if d.join("Cargo.toml").is_file()
            && let Ok(rel) = abs.strip_prefix(d)
        {
            return rel.to_string_lossy().replace('\\', "/");
        }
        dir = d.parent();
    }
    fallback()
}
