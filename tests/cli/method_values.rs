//! One integrator enum: the command line's `--method` takes `nhpid_runtime::Method` itself (its
//! `clap::ValueEnum`, behind the runtime's `clap` feature), so its values are the runtime's names
//! and aliases, with nothing to translate.

use clap::ValueEnum;
use nhpid::runtime::Method;
use std::process::Command;

#[test]
fn the_command_line_values_are_the_runtime_names() {
    let variants = Method::value_variants();
    assert_eq!(variants.len(), 3);
    for m in variants {
        let value = m.to_possible_value().expect("every method is a value");
        assert_eq!(value.get_name(), m.name());
        assert_eq!(value.get_name().parse::<Method>(), Ok(*m));
        // The `FromStr` aliases are command-line aliases too.
        for alias in ["dp5", "rk45", "cf4"] {
            if let Ok(parsed) = alias.parse::<Method>() {
                assert_eq!(
                    parsed == *m,
                    value.matches(alias, false),
                    "{alias} for {m:?}"
                );
            }
        }
    }
}

/// The report of `nhpid simulate` on the unicycle with `--method METHOD`, without its first line
/// (which holds the wall time).
fn report(method: &str) -> Result<String, String> {
    let out = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args([
            "simulate",
            "specs/unicycle.nhpid",
            "--t-end",
            "0.05",
            "--method",
            method,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    Ok(text.lines().skip(1).collect::<Vec<_>>().join("\n"))
}

#[test]
fn simulate_takes_a_method_alias() {
    assert_eq!(report("cf4").unwrap(), report("lie4").unwrap());
    assert_ne!(report("rk4").unwrap(), report("dopri5").unwrap());
    let err = report("euler").unwrap_err();
    assert!(err.contains("rk4") && err.contains("dopri5"), "{err}");
}
