//! Writes the car-with-N-trailers spec `ntrailer_N.nhpid` for any N, only where the text changed.
//!
//! ```text
//! cargo run -p nhpid-spec --example write_ntrailer_specs                  # the shipped N into specs/ntrailer/
//! cargo run -p nhpid-spec --example write_ntrailer_specs -- 16 24 32      # those N, same directory
//! cargo run -p nhpid-spec --example write_ntrailer_specs -- --dir out 32  # into out/
//! ```
//!
//! Larger N reproduce the scaling curve (`nhpid generate out/ntrailer_32.nhpid`); only the shipped
//! N belong in `specs/ntrailer/` (a test checks those against the generator).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    match run(std::env::args().skip(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!(
                "usage: write_ntrailer_specs [--dir DIR] [N ...]   (N ≥ 1; default: the shipped N)"
            );
            ExitCode::FAILURE
        }
    }
}

fn run(args: impl Iterator<Item = String>) -> Result<(), String> {
    let mut dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs/ntrailer");
    let mut counts = Vec::new();
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        if a == "--dir" {
            dir = PathBuf::from(args.next().ok_or("`--dir` needs a directory")?);
        } else {
            match a.parse::<usize>() {
                Ok(n) if n >= 1 => counts.push(n),
                _ => return Err(format!("`{a}` is not a trailer count (an integer ≥ 1)")),
            }
        }
    }
    if counts.is_empty() {
        counts.extend_from_slice(nhpid_spec::ntrailer::SHIPPED);
    }
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    for n in counts {
        let path = dir.join(format!("ntrailer_{n}.nhpid"));
        let text = nhpid_spec::ntrailer::spec(n);
        if std::fs::read_to_string(&path).ok().as_deref() == Some(text.as_str()) {
            println!("unchanged {}", path.display());
        } else {
            std::fs::write(&path, text)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
