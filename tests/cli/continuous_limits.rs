//! A spec's `limit`s act on the sampled controller only; a continuous `simulate` says so, with
//! the largest share of its limit a command asked for, instead of ignoring them silently.

use crate::support::nhpid;
use std::process::Output;

fn stderr(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const NOTE: &str = "act on the sampled controller only";

#[test]
fn a_continuous_run_names_the_limits_it_ignores_and_the_peak_demand() {
    let err = stderr(&nhpid(&[
        "simulate",
        "specs/diffdrive_wheels.nhpid",
        "--t-end",
        "1",
    ]));
    let line = err
        .lines()
        .find(|l| l.contains(NOTE))
        .unwrap_or_else(|| panic!("{err}"));
    // The shipped gains ask about 3.6 N·m at t = 0 against the spec's 1.5 N·m.
    let percent: f64 = line
        .split(" % of its limit")
        .next()
        .and_then(|l| l.rsplit('(').next())
        .and_then(|p| p.trim().parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(percent > 150.0, "{line}");
    assert!(
        line.contains("tau_") && line.contains("limit 1.5"),
        "{line}"
    );
}

#[test]
fn sampled_runs_and_specs_without_limits_have_no_such_note() {
    let sampled = stderr(&nhpid(&[
        "simulate",
        "specs/diffdrive_wheels.nhpid",
        "--t-end",
        "1",
        "--sample-rate",
        "100",
    ]));
    assert!(!sampled.contains(NOTE), "{sampled}");
    let unlimited = stderr(&nhpid(&[
        "simulate",
        "specs/diffdrive.nhpid",
        "--t-end",
        "1",
    ]));
    assert!(!unlimited.contains(NOTE), "{unlimited}");
}
