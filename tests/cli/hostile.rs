//! The command lines of issue 13 that used to panic, run silently or print NaN: each now gets a
//! clear error (exit 1 for a refused spec or value, exit 2 for a flag out of range).

use crate::support::nhpid;
use std::path::PathBuf;
use std::process::Output;

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn out(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn scratch(name: &str, text: &str) -> String {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_hostile");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[track_caller]
fn refused(args: &[&str], code: i32, needle: &str) {
    let o = nhpid(args);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {}", err(&o));
    assert!(err(&o).contains(needle), "{args:?}: {}", err(&o));
    assert!(!err(&o).contains("panicked"), "{args:?}: {}", err(&o));
}

#[test]
fn a_system_that_cannot_move_is_refused_by_every_command() {
    let spec = scratch(
        "d0.nhpid",
        "system D0 {\n    space x: R;\n    metric diag(1);\n    constraint dx;\n    morse 0.5*x^2;\n    gains kp = 1, kd = 1, ki = 0.1;\n    initial x = 1;\n}\n",
    );
    for cmd in [
        "check", "generate", "certify", "sweep", "simulate", "critical",
    ] {
        refused(&[cmd, &spec], 1, "error[E0905]");
    }
    refused(&["check", &spec], 1, "d0.nhpid:4:16");
}

/// The spec language takes any `option projection` name; the model's route table refuses a
/// misspelt one, located at the name with the closest route, under every command (and under
/// `--route`, which does not hide the spec's error).
#[test]
fn a_misspelt_route_is_refused_at_its_name() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid"))
            .unwrap()
            .replace("    gains", "    option projection = recursiv;\n    gains");
    let line = text.lines().position(|l| l.contains("recursiv;")).unwrap() + 1;
    let spec = scratch("misspelt_route.nhpid", &text);
    for args in [
        vec!["check", &spec],
        vec!["check", &spec, "--route", "kkt"],
        vec!["generate", &spec],
        vec!["simulate", &spec],
    ] {
        refused(
            &args,
            1,
            "error[E0205]: `recursiv` is not a projection route",
        );
        refused(&args, 1, &format!("misspelt_route.nhpid:{line}:25"));
        refused(&args, 1, "help: did you mean `recursive`?");
    }
}

#[test]
fn run_time_values_pass_the_spec_checks() {
    let u = "specs/unicycle.nhpid";
    refused(
        &["simulate", u, "--set", "kp=-1"],
        1,
        "error[E0206]: the gain `kp` must be positive",
    );
    refused(
        &[
            "simulate",
            "specs/spherical_robot.nhpid",
            "--set",
            "J0=-0.02",
        ],
        1,
        "error[E0901]: the metric is indefinite",
    );
    refused(
        &["sweep", u, "--gain-box", "kp=-5:-1", "--samples", "2"],
        1,
        "error[E0206]",
    );
    refused(
        &["sweep", u, "--gain-box", "kd=0:0", "--samples", "2"],
        1,
        "error[E0206]",
    );
    refused(
        &["sweep", u, "--gain-box", "J=-1:1", "--samples", "2"],
        1,
        "error[E0901]",
    );
    refused(&["critical", u, "--set", "J=-5"], 1, "error[E0901]");
}

#[test]
fn flags_out_of_range_are_usage_errors_and_negative_numbers_are_values() {
    let u = "specs/unicycle.nhpid";
    refused(
        &["simulate", u, "--t-end", "-1"],
        2,
        "must be a positive number, got -1",
    );
    refused(
        &["simulate", u, "--dt", "-0.01"],
        2,
        "must be a positive number, got -0.01",
    );
    refused(&["simulate", u, "--lyapunov=-1,-1,-1,-1"], 2, "--lyapunov");
    refused(&["simulate", u, "--rtol", "0"], 2, "--rtol");
    refused(&["sweep", u, "--t-end", "0"], 2, "--t-end");
    refused(&["sweep", u, "--tol=-1"], 2, "--tol");
    refused(&["sweep", u, "--samples", "0"], 2, "--samples");
    refused(&["critical", u, "--starts", "0"], 2, "--starts");
    refused(&["critical", u, "--tol=-1"], 2, "--tol");
}

#[test]
fn critical_never_prints_nan() {
    let o = nhpid(&["critical", "specs/unicycle.nhpid", "--box", "x=1:1"]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(!out(&o).contains("NaN"), "{}", out(&o));
    assert!(out(&o).contains("no point of C found"), "{}", out(&o));
    let o = nhpid(&[
        "critical",
        "specs/unicycle.nhpid",
        "--box",
        "x=1:1",
        "--json",
    ]);
    assert!(
        !out(&o).contains("NaN") && !out(&o).contains("null"),
        "{}",
        out(&o)
    );
}

#[test]
fn generate_check_on_a_missing_file_says_so() {
    let missing = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no_such_dir/missing.rs");
    refused(
        &[
            "generate",
            "specs/unicycle.nhpid",
            "-o",
            missing.to_str().unwrap(),
            "--check",
        ],
        1,
        "does not exist",
    );
}

#[test]
fn set_takes_expressions_at_takes_grids_and_project_initial_projects() {
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--set",
        "dx=cos(0.6)",
        "--set",
        "dy=sin(0.6)",
        "--t-end",
        "1",
        "--at",
        "0:0.1:1",
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let j: serde_json::Value = serde_json::from_str(&out(&o)).unwrap();
    let samples = j["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 11);
    assert!((samples[0]["v"][0].as_f64().unwrap() - 0.6f64.cos()).abs() < 1e-15);
    refused(
        &["simulate", "specs/unicycle.nhpid", "--set", "dx=1"],
        1,
        "not admissible",
    );
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--set",
        "dx=1",
        "--project-initial",
        "--t-end",
        "1",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(err(&o).contains("projected v₀ onto D"), "{}", err(&o));
}

#[test]
fn check_names_the_constraint_count_and_shows_the_metric() {
    let o = nhpid(&["check", "specs/unicycle.nhpid"]);
    assert!(
        out(&o).contains("constraints  1 one-form, so D has dimension 2"),
        "{}",
        out(&o)
    );
    assert!(
        out(&o).contains("metric       G = diag(m, m, J), positive definite"),
        "{}",
        out(&o)
    );
    let o = nhpid(&["check", "specs/ntrailer/ntrailer_1.nhpid"]);
    assert!(out(&o).contains("(derived from `kinetic`)"), "{}", out(&o));
}

#[test]
fn a_huge_angle_is_reduced_and_the_run_stays_on_d() {
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--set",
        "theta=1e15",
        "--json",
        "-",
        "--t-end",
        "5",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let j: serde_json::Value = serde_json::from_str(&out(&o)).unwrap();
    for s in j["samples"].as_array().unwrap() {
        let th = s["q"]["theta"].as_f64().unwrap();
        assert!(th.abs() <= std::f64::consts::PI + 0.5, "theta = {th}");
        assert!(s["constraint_residual"].as_f64().unwrap() < 1e-8);
    }
}

#[test]
fn a_run_that_leaves_d_fails_loudly() {
    // rk4 with a coarse step on a stiff gain drifts off D (|A v| ~ 2e-4) long before it blows up
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--method",
        "rk4",
        "--dt",
        "0.2",
        "--set",
        "kp=400",
        "--t-end",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}\n{}", out(&o), err(&o));
    let e = err(&o);
    assert!(
        e.contains("left the constraint distribution") || e.contains("not finite"),
        "{e}"
    );
}
