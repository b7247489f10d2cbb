//! `nhpid check` and `nhpid simulate` as a user runs them: exit codes, messages, outputs.

use crate::support::{nhpid, text};
use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    crate::support::scratch("cli_simulate", name)
}

#[test]
fn check_prints_a_summary_of_every_shipped_spec() {
    for (spec, n, m) in [
        ("specs/unicycle.nhpid", 3, 1),
        ("specs/spherical_robot.nhpid", 5, 2),
        ("specs/ntrailer/ntrailer_3.nhpid", 6, 4),
    ] {
        let o = nhpid(&["check", spec]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{spec}: {err}");
        assert!(out.contains(&format!("(n = {n})")), "{out}");
        assert!(
            out.contains(&format!(
                "constraints  {m} one-form{}, so D has dimension {}",
                if m == 1 { "" } else { "s" },
                n - m
            )),
            "{out}"
        );
    }
}

#[test]
fn check_reports_spec_errors_with_file_line_column_and_exit_1() {
    let bad = scratch("bad.nhpid");
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid"))
        .unwrap();
    std::fs::write(&bad, src.replace("sin(theta) * dx", "sin(thetta) * dx")).unwrap();
    let o = nhpid(&["check", bad.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("unknown name `thetta`"), "{err}");
    assert!(err.contains("bad.nhpid:6:20"), "{err}");
    assert!(err.contains("did you mean `theta`?"), "{err}");
}

#[test]
fn simulate_the_unicycle_writes_json_csv_and_plots() {
    let json = scratch("u.json");
    let csv = scratch("u.csv");
    let svg = scratch("u.svg");
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--t-end",
        "5",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("max |A v|"), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["system"], "Unicycle");
    assert_eq!(v["frame"], serde_json::json!(["dx", "dy", "dtheta"]));
    let samples = v["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 201);
    assert_eq!(samples[0]["q"]["x"], 1.0);
    for key in [
        "t",
        "v",
        "z",
        "V",
        "control",
        "constraint_residual",
        "integral_residual",
        "kinetic_energy",
        "orthogonality_error",
    ] {
        assert!(samples[0].get(key).is_some(), "missing {key}");
    }
    assert!(v["stats"]["rhs_evals"].as_u64().unwrap() > 0);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 202);
    for p in [
        svg.clone(),
        scratch("u-path.svg"),
        scratch("u-residuals.svg"),
    ] {
        let s = std::fs::read_to_string(&p).unwrap();
        assert!(s.starts_with("<svg"), "{}", p.display());
    }
    assert!(
        err.contains("u-path.svg"),
        "tells the user where the plots are: {err}"
    );
}

#[test]
fn simulate_the_sphere_with_overrides_keeps_q_on_so3() {
    let o = nhpid(&[
        "simulate",
        "specs/spherical_robot.nhpid",
        "--t-end",
        "2",
        "--set",
        "Q=rotvec(0.1, 0.2, 0.3)",
        "--set",
        "kp=5",
        "--json",
        "-",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let s = v["samples"].as_array().unwrap();
    let q0 = &s[0]["q"]["Q"];
    assert!((q0[0][0].as_f64().unwrap() - 0.9358).abs() < 1e-3, "{q0}");
    assert!(
        s.iter()
            .all(|x| x["orthogonality_error"].as_f64().unwrap() < 1e-12)
    );
}

#[test]
fn a_bad_set_name_is_a_clear_error() {
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--set", "thetta=1"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("unknown name `thetta`"), "{err}");
    assert!(err.contains("did you mean `theta`?"), "{err}");
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--set", "kp"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "clap rejects a malformed override"
    );
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--disturbance", "dz=1"]);
    let (_, err) = text(&o);
    assert!(err.contains("unknown frame velocity `dz`"), "{err}");
}

#[test]
fn a_non_admissible_initial_velocity_is_a_clear_error() {
    // At θ = 0.6 the wheel cannot slide sideways: dy alone violates sin θ dx − cos θ dy = 0.
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--set", "dy=1"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.to_lowercase().contains("admissible"), "{err}");
}

#[test]
fn a_run_that_blows_up_is_an_error_with_the_time_and_state() {
    let spec = scratch("blowup.nhpid");
    std::fs::write(&spec, "// V = -x^4 pushes x outwards ever faster.\nsystem Blowup {\n    space x: R, y: R;\n    metric diag(1, 1);\n    constraint dy;\n    morse -x^4;\n    gains kp = 1, kd = 0.01, ki = 0;\n    initial x = 1;\n}\n").unwrap();
    let o = nhpid(&["simulate", spec.to_str().unwrap(), "--t-end", "10"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("simulation failed"), "{err}");
    assert!(err.contains("t ="), "names the time: {err}");
}

#[test]
fn integral_action_rejects_a_constant_disturbance_that_pd_does_not() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "specs/unicycle.nhpid",
            "--t-end",
            "400",
            "--at",
            "400",
            "--disturbance",
            "dx=0.4",
            "--disturbance",
            "dtheta=0.5",
            "--json",
            "-",
        ];
        args.extend_from_slice(extra);
        let o = nhpid(&args);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["samples"].as_array().unwrap().last().unwrap()["q"]["theta"]
            .as_f64()
            .unwrap()
    };
    let pd = run(&["--no-integral"]);
    let pid = run(&[]);
    // PD: the disturbance torque is balanced by k_p sin θ, so sin θ = 0.5/20 off the D-critical set.
    assert!(
        (pd.sin() - 0.5 / 20.0).abs() < 1e-4,
        "PD: sin θ = {}",
        pd.sin()
    );
    assert!(pid.sin().abs() < 1e-4, "PID: sin θ = {}", pid.sin());
}

#[test]
fn simulate_monitors_the_lyapunov_function_when_asked() {
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--t-end",
        "1",
        "--lyapunov",
        "0.1,0.2,3,0.3",
        "--json",
        "-",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(
        v["samples"][0]["W"].as_f64().is_some(),
        "W is in each sample"
    );
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--lyapunov", "0.1,0.2"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn generate_writes_the_macro_code_and_check_detects_staleness() {
    let out = scratch("unicycle_gen.rs");
    let _ = std::fs::remove_file(&out);
    let o = nhpid(&[
        "generate",
        "specs/unicycle.nhpid",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(
        written.starts_with("// @generated by nhpid-emit"),
        "{}",
        &written[..80]
    );
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid"))
        .unwrap();
    let direct = nhpid_emit::generate(&src, "specs/unicycle.nhpid")
        .unwrap()
        .code;
    assert!(
        nhpid_emit::same_code(&written, &direct),
        "the file is the macro's code"
    );
    let o = nhpid(&[
        "generate",
        "specs/unicycle.nhpid",
        "-o",
        out.to_str().unwrap(),
        "--check",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    std::fs::write(&out, written.replace("kp: 20.0", "kp: 21.0")).unwrap();
    let o = nhpid(&[
        "generate",
        "specs/unicycle.nhpid",
        "-o",
        out.to_str().unwrap(),
        "--check",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o)
            .1
            .contains("is stale: regenerate it with `nhpid generate"),
        "{}",
        text(&o).1
    );
    let o = nhpid(&["generate", "specs/unicycle.nhpid"]);
    assert!(text(&o).0.starts_with("// @generated"));
}

#[test]
fn generate_names_the_spec_the_same_way_from_any_directory() {
    let here = nhpid(&["generate", "specs/unicycle.nhpid"]);
    let dotted = nhpid(&["generate", "./specs/../specs/unicycle.nhpid"]);
    let abs = format!("{}/specs/unicycle.nhpid", env!("CARGO_MANIFEST_DIR"));
    let absolute = nhpid(&["generate", &abs]);
    let from_specs = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args(["generate", "unicycle.nhpid"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/specs"))
        .output()
        .unwrap();
    let first = text(&here).0;
    assert!(
        first.starts_with("// @generated by nhpid-emit")
            && first
                .lines()
                .next()
                .unwrap()
                .contains("from specs/unicycle.nhpid"),
        "{}",
        first.lines().next().unwrap()
    );
    for o in [dotted, absolute, from_specs] {
        assert_eq!(text(&o).0, first);
    }
}

/// `--set` of a parameter that zeroes the chosen route's symbolic pivot is refused before the
/// run (E0916, suggesting kkt), and runs on `--route kkt`, where it is a valid value.
#[test]
fn a_set_that_zeroes_a_route_pivot_is_refused_and_kkt_runs_it() {
    let spec = scratch("param_pivot.nhpid");
    std::fs::write(
        &spec,
        "system ParamPivot {\n    space x: R, y: R, theta: S1, z: R;\n    param k = 1;\n    metric [[1, 0.1, 0, 0], [0.1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]];\n    constraint k * dz + sin(theta) * dx - cos(theta) * dy;\n    morse 0.5 * (x^2 + y^2 + z^2) + (1 - cos(theta));\n    gains kp = 20, kd = 2, ki = 0.5;\n    initial x = 1, y = 0.5, theta = 0.3, z = 0.2;\n}\n",
    )
    .unwrap();
    let spec = spec.to_str().unwrap();
    let refused = nhpid(&["simulate", spec, "--t-end", "1", "--set", "k=0"]);
    let (_, err) = text(&refused);
    assert!(!refused.status.success());
    assert!(
        err.contains("E0916") && err.contains("--route kkt"),
        "{err}"
    );
    let ran = nhpid(&[
        "simulate", spec, "--t-end", "1", "--set", "k=0", "--route", "kkt",
    ]);
    let (out, err) = text(&ran);
    assert!(ran.status.success(), "{out}\n{err}");
}
