//! JSON, CSV and SVG output.

mod common;

use common::{sphere_start, unicycle_start};
use nhpid_runtime::reference::{HandSphere, HandUnicycle};
use nhpid_runtime::{LyapunovConstants, SimOptions, Trajectory, json, plot, simulate, table};
use serde_json::Value;

fn unicycle(lyapunov: bool) -> Trajectory {
    let sys = HandUnicycle::default();
    let mut o = SimOptions::new(3.0).with_samples(31);
    if lyapunov {
        o = o.with_lyapunov(LyapunovConstants {
            alpha: 0.1,
            beta: 0.01,
            gamma: 1.0,
            sigma: 0.05,
        });
    }
    simulate(&sys, &unicycle_start(&sys), &o).unwrap()
}

fn sphere() -> Trajectory {
    let sys = HandSphere::default();
    simulate(
        &sys,
        &sphere_start(&sys),
        &SimOptions::new(2.0).with_samples(21),
    )
    .unwrap()
}

#[test]
fn json_has_the_documented_shape_and_round_trips() {
    let traj = unicycle(true);
    let v: Value = serde_json::from_str(&json::to_string(&traj)).unwrap();
    let top: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(top.len(), 4);
    for k in ["system", "frame", "samples", "stats"] {
        assert!(top.contains(&k), "{k}");
    }
    assert_eq!(v["system"], "unicycle");
    assert_eq!(v["frame"], serde_json::json!(["xdot", "ydot", "thetadot"]));
    assert_eq!(v["stats"]["steps"], traj.stats.steps);
    assert_eq!(v["stats"]["rhs_evals"], traj.stats.rhs_evals);
    let samples = v["samples"].as_array().unwrap();
    assert_eq!(samples.len(), traj.samples.len());
    for (j, s) in samples.iter().zip(&traj.samples) {
        // Exact round trip of every number.
        assert_eq!(j["t"].as_f64(), Some(s.t));
        assert_eq!(j["q"]["x"].as_f64(), Some(s.state.q[0]));
        assert_eq!(j["q"]["theta"].as_f64(), Some(s.state.q[2]));
        let vs: Vec<f64> = serde_json::from_value(j["v"].clone()).unwrap();
        assert_eq!(vs, s.state.v);
        let zs: Vec<f64> = serde_json::from_value(j["z"].clone()).unwrap();
        assert_eq!(zs, s.state.z);
        let g: Vec<f64> = serde_json::from_value(j["control"].clone()).unwrap();
        assert_eq!(g, s.control);
        assert_eq!(j["V"].as_f64(), Some(s.morse));
        assert_eq!(j["W"].as_f64(), s.lyapunov);
        assert_eq!(
            j["constraint_residual"].as_f64(),
            Some(s.constraint_residual)
        );
        assert_eq!(j["integral_residual"].as_f64(), Some(s.integral_residual));
        assert_eq!(j["kinetic_energy"].as_f64(), Some(s.kinetic_energy));
        assert_eq!(
            j["orthogonality_error"].as_f64(),
            Some(s.orthogonality_error)
        );
    }
    // W only when monitored.
    let plain: Value = serde_json::from_str(&json::to_string(&unicycle(false))).unwrap();
    assert!(plain["samples"][0].get("W").is_none());
    assert!(plain["samples"][0].get("V").is_some());
}

#[test]
fn json_writes_rotations_as_row_major_matrices() {
    let traj = sphere();
    let v: Value = serde_json::from_str(&json::to_string_pretty(&traj)).unwrap();
    let s0 = &v["samples"][0];
    let q: Vec<Vec<f64>> = serde_json::from_value(s0["q"]["Q"].clone()).unwrap();
    let flat: Vec<f64> = q.concat();
    assert_eq!(flat, traj.samples[0].state.q[..9]);
    assert_eq!(s0["q"]["x"].as_f64(), Some(0.6));
    assert_eq!(s0["v"].as_array().unwrap().len(), 5);
    // Keys in the documented order.
    let text = json::to_string(&traj);
    let pos = |k: &str| text.find(&format!("\"{k}\"")).unwrap();
    assert!(
        pos("system") < pos("frame")
            && pos("frame") < pos("samples")
            && pos("samples") < pos("stats")
    );
    let mut buf = Vec::new();
    json::write(&traj, &mut buf).unwrap();
    assert_eq!(String::from_utf8(buf).unwrap(), text);
}

#[test]
fn csv_has_one_row_per_sample_and_named_columns() {
    let traj = sphere();
    let text = table::to_string(&traj);
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let expected: Vec<&str> = [
        "t",
        "Q_00",
        "Q_01",
        "Q_02",
        "Q_10",
        "Q_11",
        "Q_12",
        "Q_20",
        "Q_21",
        "Q_22",
        "x",
        "y",
        "omega0",
        "omega1",
        "omega2",
        "xdot",
        "ydot",
        "z_omega0",
        "z_omega1",
        "z_omega2",
        "z_xdot",
        "z_ydot",
        "V",
        "control_norm",
        "constraint_residual",
        "integral_residual",
        "orthogonality_error",
        "kinetic_energy",
    ]
    .to_vec();
    assert_eq!(header, expected);
    let rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| r.unwrap().iter().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), traj.samples.len());
    for (r, s) in rows.iter().zip(&traj.samples) {
        assert_eq!(r[0], s.t);
        assert_eq!(r[1..10], s.state.q[..9]);
        assert_eq!(r[10], s.state.q[9]);
        assert_eq!(r[22], s.morse);
        assert_eq!(r[23], s.control_norm);
        assert_eq!(r[27], s.kinetic_energy);
    }
    // W appears when monitored.
    let h = table::header(&unicycle(true));
    assert_eq!(&h[..4], ["t", "x", "y", "theta"]);
    assert!(h.contains(&"W".to_string()) && h.contains(&"z_thetadot".to_string()));
}

#[test]
fn plots_are_svg_with_titles() {
    for traj in [unicycle(false), sphere()] {
        let r = plot::time_response(&traj).unwrap();
        assert!(r.starts_with("<svg") && r.len() > 5000);
        assert!(r.contains("Time response of states and magnitude of the control force"));
        assert!(r.contains("Magnitude of the control force") && r.contains("time t"));
        let p = plot::path(&traj).unwrap();
        assert!(p.contains("Path in the plane") && p.contains("<polyline"));
        let res = plot::residuals(&traj).unwrap();
        assert!(res.contains("Constraint and group residuals") && res.contains("|A v|"));
    }
    assert!(
        plot::residuals(&sphere())
            .unwrap()
            .contains("orthogonality")
    );
    assert!(
        plot::time_response(&sphere())
            .unwrap()
            .contains("(log Q)_0")
    );
}

#[test]
fn plots_are_written_to_files() {
    let dir = std::env::temp_dir().join(format!("nhpid-runtime-plots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let paths = plot::write_all(&unicycle(false), &dir, "uni").unwrap();
    assert_eq!(paths.len(), 3);
    for p in &paths {
        assert!(std::fs::metadata(p).unwrap().len() > 1000, "{p:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
