//! `nhpid simulate --sample-rate` and `--saturate` as a user runs them: each sample carries the
//! command issued at its instant (replayed through the generated controller), a diverging rate
//! is reported within seconds of simulated time, saturation is counted, the CSV has the
//! actuator columns and `-` is stdout, the rate is bounded, "comes to rest" only at rest, and
//! range errors exit 2.

mod generated {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        unused_imports,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/diffdrive_controller.rs");
}

use crate::support::text;
use generated::diff_drive_controller::DiffDriveController;
use std::process::Output;
use std::time::Duration;

use crate::support::deadline;

fn nhpid_within(args: &[&str], limit: Duration) -> Output {
    deadline::nhpid_within(args, limit)
        .unwrap_or_else(|| panic!("nhpid {args:?} still running after {limit:?}"))
}

fn nhpid(args: &[&str]) -> Output {
    nhpid_within(args, Duration::from_secs(300))
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// The longest run of consecutive digits in `s` (a 300-digit number is a formatting bug).
fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

/// Replays every sample of a sampled diffdrive run (report times at the sample instants)
/// through the generated controller with the sample's own `z`: its commands and `γ` are the
/// sample's, at the same index.
fn replay(extra: &[&str], limit: Option<f64>) {
    let mut args = vec![
        "simulate",
        "specs/diffdrive.nhpid",
        "--t-end",
        "3",
        "--sample-rate",
        "20",
        "--at",
        "0:0.05:3",
        "--json",
        "-",
    ];
    args.extend(extra);
    let o = nhpid(&args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let samples = v["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 61);
    let mut ctl = DiffDriveController::default();
    let mut clipped = 0;
    for (k, s) in samples.iter().enumerate() {
        let q = [
            s["q"]["x"].as_f64().unwrap(),
            s["q"]["y"].as_f64().unwrap(),
            s["q"]["theta"].as_f64().unwrap(),
        ];
        let vel: [f64; 3] = floats(&s["v"]).try_into().unwrap();
        let z: [f64; 3] = floats(&s["z"]).try_into().unwrap();
        ctl.set_z(z).unwrap();
        let out = ctl.update(&q, &vel, 0.05).unwrap();
        let (inputs, control) = (floats(&s["inputs"]), floats(&s["control"]));
        for (i, u) in out.u.iter().enumerate() {
            let want = limit.map_or(*u, |l| u.clamp(-l, l));
            clipped += usize::from(want != *u);
            assert!(
                (inputs[i] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                "sample {k} (t = {}): u[{i}] = {} in the run, {want} from the controller",
                s["t"],
                inputs[i]
            );
        }
        for (i, g) in out.gamma.iter().enumerate() {
            assert!(
                (control[i] - g).abs() <= 1e-12 * (1.0 + g.abs()),
                "sample {k}: γ[{i}] = {} in the run, {g} from the controller",
                control[i]
            );
        }
    }
    assert_eq!(clipped > 0, limit.is_some(), "{clipped} clipped commands");
}

#[test]
fn each_sample_carries_the_command_issued_at_its_instant() {
    replay(&[], None);
}

#[test]
fn each_saturated_sample_carries_the_clipped_command_and_the_controllers_gamma() {
    replay(
        &["--saturate", "tau_r=3", "--saturate", "tau_l=3"],
        Some(3.0),
    );
}

#[test]
fn a_diverging_rate_is_reported_within_seconds_of_simulated_time() {
    for (spec, rate) in [
        ("specs/unicycle.nhpid", "3"),
        ("specs/unicycle.nhpid", "2"),
        ("specs/diffdrive.nhpid", "3"),
    ] {
        let o = nhpid_within(
            &["simulate", spec, "--sample-rate", rate],
            Duration::from_secs(120),
        );
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{spec} at {rate} Hz: {err}");
        assert!(
            err.contains("diverged") && err.contains("continuous loop's largest"),
            "{err}"
        );
        let t: f64 = err
            .split("diverged at t = ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|t| t.parse().ok())
            .expect("the time of the divergence");
        assert!(t <= 5.0, "{spec} at {rate} Hz: caught only at t = {t}");
    }
    // a converging rate passes, and says it came to rest
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--sample-rate", "10"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("comes to rest"), "{out}");
}

#[test]
fn saturated_runs_report_the_time_each_input_spent_saturated() {
    let o = nhpid(&[
        "simulate",
        "specs/diffdrive.nhpid",
        "--sample-rate",
        "20",
        "--saturate",
        "tau_r=0.3",
        "--saturate",
        "tau_l=0.3",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("saturated"))
        .unwrap_or_else(|| panic!("no saturation line: {out}"));
    for name in ["tau_r", "tau_l"] {
        let secs: f64 = line
            .split(&format!("{name} "))
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{line}"));
        assert!(secs > 0.0 && secs < 30.0, "{line}");
    }
}

#[test]
fn a_saturated_run_whose_v_grows_warns() {
    // tiny torque limits against a push: the wheels cannot hold the robot
    let pushed = [
        "simulate",
        "specs/diffdrive.nhpid",
        "--sample-rate",
        "20",
        "--saturate",
        "tau_r=0.05",
        "--saturate",
        "tau_l=0.05",
        "--disturbance",
        "dx=1",
    ];
    let o = nhpid(&[&pushed[..], &["--t-end", "1"]].concat());
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("warning: V grew from"), "{out}\n{err}");
    // and run on, it diverges, with advice about the limits rather than the rate
    let o = nhpid(&pushed);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("commands were saturated") && !err.contains("higher --sample-rate"),
        "{err}"
    );
}

#[test]
fn csv_has_the_actuator_columns_and_dash_is_stdout() {
    let dash = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("-");
    let _ = std::fs::remove_file(&dash);
    let o = nhpid(&[
        "simulate",
        "specs/diffdrive.nhpid",
        "--t-end",
        "1",
        "--sample-rate",
        "20",
        "--at",
        "0,0.5,1",
        "--csv",
        "-",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!dash.exists(), "--csv - wrote a file named `-`");
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "t", "only the CSV on stdout: {out}");
    let (r, l) = (
        header
            .iter()
            .position(|h| *h == "u_tau_r")
            .expect("u_tau_r"),
        header
            .iter()
            .position(|h| *h == "u_tau_l")
            .expect("u_tau_l"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[0][r] != 0.0 && rows[0][l] != 0.0, "{out}");
}

#[test]
fn the_sample_rate_is_bounded_and_reported_compactly() {
    let o = nhpid_within(
        &[
            "simulate",
            "specs/unicycle_se2.nhpid",
            "--t-end",
            "0.001",
            "--sample-rate",
            "1e300",
        ],
        Duration::from_secs(60),
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("1e300 Hz") && err.contains("at most"), "{err}");
    assert!(longest_digit_run(&err) < 12, "{err}");
    // a period longer than the run holds the first command throughout: said on stderr
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--t-end",
        "1",
        "--sample-rate",
        "0.5",
    ]);
    let (_, err) = text(&o);
    assert!(
        err.contains("longer than --t-end") && err.contains("held for the whole run"),
        "{err}"
    );
}

#[test]
fn comes_to_rest_only_when_at_rest() {
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--t-end", "0.5"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!out.contains("comes to rest"), "{out}");
    assert!(out.contains("still moving at t = 0.5: |v| = 2.9"), "{out}");
    let o = nhpid(&["simulate", "specs/unicycle.nhpid"]);
    let (out, _) = text(&o);
    assert!(
        out.contains("comes to rest") && !out.contains("still moving"),
        "{out}"
    );
}

#[test]
fn cli_inconsistencies_are_gone() {
    // open loop uses no gains: a gain override is ignored, said on stderr
    let o = nhpid(&[
        "simulate",
        "specs/diffdrive.nhpid",
        "--open-loop",
        "--set",
        "kd=0",
        "--t-end",
        "1",
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("--set kd=… is ignored"), "{err}");
    // range errors are usage errors, exit 2
    for args in [
        &["simulate", "specs/diffdrive.nhpid", "--sample-rate", "0"][..],
        &[
            "simulate",
            "specs/diffdrive.nhpid",
            "--sample-rate",
            "10",
            "--saturate",
            "tau_r=-1",
        ],
        &["simulate", "specs/diffdrive.nhpid", "--t-end", "-1"],
    ] {
        let o = nhpid(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o).1);
    }
}

#[test]
fn a_huge_decay_rate_prints_compactly() {
    let o = nhpid(&[
        "certify",
        "specs/unicycle.nhpid",
        "--search",
        "--decay",
        "w:1e300",
    ]);
    let (out, _) = text(&o);
    assert!(out.contains("Ẇ ≤ −1e300·W"), "{out}");
    assert!(longest_digit_run(&out) < 20, "{out}");
}
