//! `nhpid check` and `nhpid simulate` with actuators, the sampled-data loop and the open-loop
//! plant, as a user runs them.

use crate::support::{nhpid, text};

#[test]
fn check_says_whether_the_inputs_actuate_the_system() {
    let o = nhpid(&["check", "specs/diffdrive.nhpid"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("inputs       tau_r, tau_l (fully actuated on D"),
        "{out}"
    );
}

#[test]
fn sampled_json_has_inputs_and_energies_per_sample() {
    let o = nhpid(&[
        "simulate",
        "specs/diffdrive.nhpid",
        "--t-end",
        "2",
        "--sample-rate",
        "50",
        "--saturate",
        "tau_r=0.3",
        "--json",
        "-",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    let samples = v["samples"].as_array().unwrap();
    for s in samples {
        let u = s["inputs"].as_array().expect("inputs");
        assert_eq!(u.len(), 2);
        assert!(u[0].as_f64().unwrap().abs() <= 0.3);
        let (k, p, e) = (
            s["kinetic_energy"].as_f64().unwrap(),
            s["potential_energy"].as_f64().unwrap(),
            s["total_energy"].as_f64().unwrap(),
        );
        assert_eq!(k + p, e);
    }
    // No inputs: no `inputs` key.
    let o = nhpid(&[
        "simulate",
        "specs/unicycle.nhpid",
        "--t-end",
        "1",
        "--json",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_str(text(&o).0.trim()).unwrap();
    assert!(v["samples"][0].get("inputs").is_none());
}

#[test]
fn a_too_slow_controller_fails_with_the_period_not_a_kkt_message() {
    let o = nhpid(&["simulate", "specs/unicycle.nhpid", "--sample-rate", "1"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("sample period h = 1 s"), "{err}");
    assert!(err.contains("try a higher --sample-rate"), "{err}");
    assert!(!err.contains("KKT"), "{err}");
}

#[test]
fn open_loop_runs_the_plant_with_constant_inputs_and_reports_energy() {
    let o = nhpid(&[
        "simulate",
        "specs/diffdrive.nhpid",
        "--open-loop",
        "--input",
        "tau_r=0.1",
        "--input",
        "tau_l=0.1",
        "--t-end",
        "1",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("final inputs tau_r = 1.000000e-1, tau_l = 1.000000e-1"),
        "{out}"
    );
    assert!(out.contains("energy       kinetic"), "{out}");
    assert!(out.contains("max |A v|"), "{out}");
}

#[test]
fn misused_flags_are_refused_with_a_hint() {
    for (args, want) in [
        (
            vec!["--set", "kp=0"],
            "to run the plant without control, use --open-loop",
        ),
        (vec!["--set", "kd=-1"], "the gain `kd` must be positive"),
        (vec!["--set", "ki=-1"], "the gain `ki`"),
        (vec!["--input", "tau_r=1"], "add --open-loop"),
        (vec!["--saturate", "tau_r=1"], "add --sample-rate HZ"),
        (
            vec!["--open-loop", "--sample-rate", "10"],
            "cannot be combined with --sample-rate",
        ),
        (
            vec!["--sample-rate", "10", "--saturate", "tau_x=1"],
            "`tau_x` is not an input; the system has: tau_r, tau_l",
        ),
        (
            vec!["--sample-rate", "0"],
            "'--sample-rate <HZ>': must be a positive number",
        ),
        (
            vec!["--sample-rate", "10", "--saturate", "tau_r=-1"],
            "the limit must be a non-negative number",
        ),
    ] {
        let mut all = vec!["simulate", "specs/diffdrive.nhpid", "--t-end", "1"];
        all.extend(args.iter());
        let o = nhpid(&all);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn the_plot_gains_an_inputs_panel_when_the_spec_has_inputs() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_actuate");
    std::fs::create_dir_all(&dir).unwrap();
    for (spec, panel) in [
        ("specs/diffdrive.nhpid", true),
        ("specs/unicycle.nhpid", false),
    ] {
        let svg = dir.join("run.svg");
        let o = nhpid(&[
            "simulate",
            spec,
            "--t-end",
            "1",
            "--sample-rate",
            "50",
            "--plot",
            svg.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o).1);
        let body = std::fs::read_to_string(&svg).unwrap();
        assert_eq!(body.contains("Actuator commands"), panel, "{spec}");
    }
}

/// A run from rest has zero initial energy: the report gives the absolute change, never `inf`.
#[test]
fn energy_change_from_rest_is_absolute_not_infinite() {
    let o = nhpid(&["simulate", "specs/diffdrive.nhpid", "--t-end", "1"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let line = out
        .lines()
        .find(|l| l.contains("energy"))
        .expect("energy line");
    assert!(
        line.contains("max change") && !line.contains("inf"),
        "{line}"
    );
}
