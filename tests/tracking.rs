//! Tracking as a user runs it: the shipped tracking specs simulated from their tapes, with the
//! bounds measured (and explained) in docs/tracking.md; the CLI's outputs for a tracking run; a
//! tracking sweep; and the refusals that keep a tracking spec from being regulated by mistake.
//!
//! Measured with the default method (dopri5, rtol 1e-6, atol 1e-9); the bounds leave a factor of
//! about two (or ten for values near zero) for method and platform differences.

use nhpid::interp::TapeSystem;
use nhpid::runtime::{SimOptions, System, Trajectory, simulate};
use std::process::Command;

fn tape(path: &std::path::Path, sets: &[(&str, f64)]) -> (TapeSystem, nhpid::runtime::State) {
    let loaded = nhpid::load::model_from_path(path).unwrap();
    let mut sys = TapeSystem::new(&loaded.model).unwrap();
    for (name, value) in sets {
        sys.set_param(name, *value).unwrap();
    }
    (sys, nhpid::interp::initial_state(&loaded.model.system()))
}

fn run(spec: &str, sets: &[(&str, f64)], t_end: f64) -> Trajectory {
    let path = format!("{}/specs/tracking/{spec}", env!("CARGO_MANIFEST_DIR"));
    let (sys, x0) = tape(std::path::Path::new(&path), sets);
    simulate(&sys, &x0, &SimOptions::new(t_end).with_samples(201)).unwrap()
}

fn at(traj: &Trajectory, t: f64) -> &nhpid::runtime::Sample {
    traj.nearest(t)
}

/// The paper's Morse function, the coordinate unicycle, a circle: the error settles on the
/// tracking error's D-critical set — heading and along-track errors vanish, a lateral offset
/// stays (the closed loop runs on a concentric circle; measured 0.0921 at t = 200).
#[test]
fn with_the_regulation_morse_function_a_circle_keeps_a_lateral_offset() {
    let traj = run("unicycle_circle.nhpid", &[], 200.0);
    let s = traj.last();
    let (q, r) = (&s.state.q, s.reference.as_ref().unwrap());
    let (ex, ey, th) = (q[0] - r[0], q[1] - r[1], q[2]);
    let along = ex * th.cos() + ey * th.sin();
    let lateral = -ex * th.sin() + ey * th.cos();
    let heading = s.tracking_error[2].1;
    assert!(along.abs() < 1e-3, "along-track error {along}");
    assert!(heading < 1e-3, "heading error {heading}");
    assert!((0.05..0.15).contains(&lateral.abs()), "lateral {lateral}");
    // z stays in D along the motion (the integral law differentiates the projector along v)
    assert!(
        traj.max_integral_residual() < 1e-9,
        "{}",
        traj.max_integral_residual()
    );
    // and it is the limit: V(E) changes by less than 1 % over the last 50 s
    let v150 = at(&traj, 150.0).morse;
    assert!(
        (s.morse - v150).abs() < 0.01 * s.morse,
        "{v150} → {}",
        s.morse
    );
}

/// The steering Morse function: the error decays exponentially on a circle and on a line.
/// Measured: V(E) 6.1e-8 (circle) and 1.9e-8 (line) at t = 100, and V(E) shrinking by a factor
/// of about 2.7 every 20 s on the circle.
#[test]
fn with_a_steering_morse_function_circles_and_lines_are_tracked() {
    let circle = run("unicycle_se2_circle.nhpid", &[], 200.0);
    let (v100, v200) = (at(&circle, 100.0).morse, circle.last().morse);
    assert!(v100 < 1e-6, "circle V(E) at 100: {v100}");
    let rate = (v200 / v100).ln() / 100.0;
    assert!(
        rate < -0.03,
        "circle decay rate {rate} (measured about −0.05)"
    );
    let line = run("unicycle_se2_line.nhpid", &[], 100.0);
    assert!(line.last().morse < 1e-6, "line V(E): {}", line.last().morse);
    // reversing along the line works with the steering reversed (steer = +1 reversing turns
    // away from the line: measured V(E) 5.6 at t = 100)
    let back = run(
        "unicycle_se2_line.nhpid",
        &[("speed", -0.5), ("steer", -1.0)],
        100.0,
    );
    assert!(
        back.last().morse < 1e-6,
        "reversing V(E): {}",
        back.last().morse
    );
    // with steer = 0 (the paper's V) a start beside the line is already D-critical: it never
    // closes the 1 m gap
    let paper = run("unicycle_se2_line.nhpid", &[("steer", 0.0)], 100.0);
    let gap = paper.last().tracking_error[0].1;
    assert!((gap - 1.0).abs() < 1e-6, "gap {gap}");
}

/// The figure-eight, heading through `atan`: tracked with the steering Morse function (measured
/// V(E) 3.6e-8 at t = 100), a lateral offset with the paper's (measured 0.41).
#[test]
fn a_figure_eight_is_tracked_with_steering_and_offset_without() {
    let steer = run("unicycle_se2_eight.nhpid", &[], 100.0);
    assert!(steer.last().morse < 1e-6, "{}", steer.last().morse);
    let paper = run("unicycle_se2_eight.nhpid", &[("steer", 0.0)], 100.0);
    let (pos, rot) = (
        paper.last().tracking_error[0].1,
        paper.last().tracking_error[1].1,
    );
    assert!((0.2..0.8).contains(&pos) && rot < 1e-3, "{pos} {rot}");
}

/// The spherical robot rolling along a line and to a stop: its Morse function measures the
/// position only, whose D-critical set is the origin of the error alone, so both are tracked
/// (measured V(E) 3.9e-6 and 2.0e-8 at t = 100; the rotation error stays, V ignores it).
#[test]
fn the_sphere_tracks_a_rolling_line_and_a_stop() {
    let line = run("sphere_line.nhpid", &[], 100.0);
    assert!(line.last().morse < 1e-5, "{}", line.last().morse);
    let stop = run("sphere_stop.nhpid", &[], 100.0);
    assert!(stop.last().morse < 1e-7, "{}", stop.last().morse);
    assert!(stop.max_constraint_residual() < 1e-9);
}

/// A reference that comes to rest: tracking turns back into regulation, and the loop stops on
/// the D-critical curve of V, not at the reference (measured V(E) 7.839e-4 from t = 100 to 800).
#[test]
fn a_reference_that_stops_is_not_reached() {
    let traj = run("unicycle_se2_stop.nhpid", &[], 400.0);
    let (v100, v400) = (at(&traj, 100.0).morse, traj.last().morse);
    assert!(v400 > 1e-4, "V(E) {v400}");
    assert!((v400 - v100).abs() < 1e-3 * v100, "{v100} → {v400}");
}

/// A free particle on a line tracking sin(ωt): classical PID with acceleration feedforward,
/// whose error dynamics ë + k_d ė + k_p e + k_i ∫… is linear and stable: the error decays.
#[test]
fn an_unconstrained_point_tracks_exactly() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tracking");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("line.nhpid");
    std::fs::write(
        &spec,
        "system Line {
            space x: R;
            param w = 0.7;
            metric diag(1);
            morse 0.5 * x^2;
            gains kp = 3, kd = 2, ki = 0.5;
            initial x = 1;
            reference x = sin(w*t);
        }",
    )
    .unwrap();
    let (sys, x0) = tape(&spec, &[]);
    // the slowest root of s³ + k_d s² + k_p s + k_i is −0.18: |e| ≈ e^{−0.18 t}
    let traj = simulate(&sys, &x0, &SimOptions::new(80.0)).unwrap();
    let e = traj.last().tracking_error[0].1;
    assert!(e < 1e-5, "{e}");
}

/// The unconstrained sanity check of the issue: a free rigid body tracking
/// `Q_r = rotvec(0.3 sin t, 0.2 t, 0)` converges exponentially. Measured: |E − e| 0.0277 at
/// t = 4 and 1.55e-4 at t = 40 (a rate of about 0.14/s), V(E) 4.6e-8 at t = 40.
#[test]
fn a_free_rigid_body_tracks_a_rotation_exponentially() {
    let traj = run("free_body.nhpid", &[], 40.0);
    let e = |t: f64| at(&traj, t).tracking_error[0].1;
    let rate = (e(40.0) / e(4.0)).ln() / 36.0;
    assert!(rate < -0.1, "decay rate {rate}");
    assert!(e(40.0) < 1e-3 && traj.last().morse < 1e-6, "{}", e(40.0));
    assert!(traj.max_orthogonality_error() < 1e-12);
}

fn nhpid(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

#[test]
fn simulate_reports_and_writes_the_tracking_error() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tracking");
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("circle.json");
    let plot = dir.join("circle.svg");
    let o = nhpid(&[
        "simulate",
        "specs/tracking/unicycle_circle.nhpid",
        "--t-end",
        "20",
        "--json",
        json.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("final V(E)") && out.contains("tracking     |E − e|"),
        "{out}"
    );
    assert!(!out.contains("comes to rest"), "{out}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s = &doc["samples"][0];
    // at t = 0 the reference is (radius, 0, π/2) and the error is q − q_r
    assert!((s["reference"]["x"].as_f64().unwrap() - 2.0).abs() < 1e-15);
    assert!((s["tracking_error"]["x"].as_f64().unwrap() - 1.0).abs() < 1e-15);
    // CSV: the reference's columns and the tracking error after the diagnostics
    let csv = dir.join("circle.csv");
    let o = nhpid(&[
        "simulate",
        "specs/tracking/unicycle_circle.nhpid",
        "--t-end",
        "1",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert!(header.ends_with(&["ref_x", "ref_y", "ref_theta", "err_x", "err_y", "err_theta"]));
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let col = |n: &str| first[header.iter().position(|h| *h == n).unwrap()];
    assert!((col("ref_x") - 2.0).abs() < 1e-15 && (col("err_x") - 1.0).abs() < 1e-15);
    let tracking = dir.join("circle-tracking.svg");
    assert!(
        std::fs::read_to_string(tracking)
            .unwrap()
            .contains("Tracking error")
    );
    assert!(
        std::fs::read_to_string(dir.join("circle-path.svg"))
            .unwrap()
            .contains("reference")
    );
    // the open loop follows the reference's clock in its diagnostics
    let o = nhpid(&[
        "simulate",
        "specs/tracking/unicycle_circle.nhpid",
        "--open-loop",
        "--t-end",
        "5",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("tracking     |E − e|"),
        "{out}"
    );
    // nor do the regulation analyses
    for command in ["certify", "critical"] {
        let o = nhpid(&[command, "specs/tracking/unicycle_circle.nhpid"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains("tracks a reference"),
            "{command}: {err}"
        );
    }
}

#[test]
fn a_sweep_over_circles_classifies_and_shards_reproducibly() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tracking");
    std::fs::create_dir_all(&dir).unwrap();
    let base = [
        "sweep",
        "specs/tracking/unicycle_se2_circle.nhpid",
        "--samples",
        "12",
        "--box",
        "P.x=1:3",
        "--gain-box",
        "radius=1:3",
        "--gain-box",
        "steer=-1:1",
        "--t-end",
        "60",
        "--tol",
        "1e-4",
    ];
    let whole = dir.join("whole.json");
    let svg = dir.join("whole.svg");
    let mut args = base.to_vec();
    args.extend([
        "--json",
        whole.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    args.extend(["--axes", "radius,steer"]);
    let o = nhpid(&args);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&whole).unwrap()).unwrap();
    let results = report["results"].as_array().unwrap();
    assert!(results.iter().all(|r| r["initial_error"].is_f64()));
    // steering toward the path (steer > 0, forward) tracks, steering away loses it
    let n = |o: &str| results.iter().filter(|r| r["outcome"] == o).count();
    assert!(n("converged") >= 1 && n("lost") >= 1, "{out}");
    for r in results.iter().filter(|r| r["outcome"] == "converged") {
        assert!(r["gains"][1].as_f64().unwrap() > 0.0, "{r}");
    }
    assert!(
        out.contains(&format!("tracked        {:>8}", n("converged"))),
        "{out}"
    );
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(picture.contains(&format!("tracked ({})", n("converged"))));
    assert!(picture.contains(&format!("lost ({})", n("lost"))));
    // two shards merge into the whole
    let mut parts = Vec::new();
    for shard in ["0/2", "1/2"] {
        let p = dir.join(format!("part{}.json", &shard[..1]));
        let mut a = base.to_vec();
        a.extend(["--shard", shard, "--json", p.to_str().unwrap()]);
        assert!(nhpid(&a).status.success());
        parts.push(p);
    }
    let merged = dir.join("merged.json");
    let o = nhpid(&[
        "sweep",
        "--merge",
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
        "--json",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&merged).unwrap()).unwrap();
    assert_eq!(m["results"], report["results"]);
}

/// A reference feasible at the parameter defaults but not at the run-time values: `--set` and a
/// sweep's sampled parameter are refused with E0942, like the spec's own values.
#[test]
fn run_time_parameters_that_make_the_reference_infeasible_are_refused() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tracking");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("heading.nhpid");
    std::fs::write(
        &spec,
        "system Heading {
            space x: R, y: R, theta: S1;
            param phi = 0, speed = 0.5;
            metric diag(1, 1, 1);
            constraint sin(theta) * dx - cos(theta) * dy;
            morse 0.5 * (x^2 + y^2) + (1 - cos(theta));
            gains kp = 2, kd = 1, ki = 0.1;
            reference x = speed * t, theta = phi;
        }",
    )
    .unwrap();
    let spec = spec.to_str().unwrap();
    assert!(nhpid(&["simulate", spec, "--t-end", "1"]).status.success());
    for args in [
        vec!["simulate", spec, "--set", "phi=1"],
        vec!["sweep", spec, "--samples", "2", "--gain-box", "phi=0.5:1.5"],
    ] {
        let o = nhpid(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains("E0942"),
            "{args:?}: {err}"
        );
        assert!(err.contains("these parameter values"), "{err}");
    }
}

/// The integrators evaluate a time-dependent closed loop at each stage's time: on the free point
/// tracking `sin(2t)`, rk4 and lie4 converge at order 4 (halving the step divides the error by
/// about 16; a stage evaluated at the step's start would leave order 1).
#[test]
fn fixed_step_methods_keep_order_four_on_a_moving_reference() {
    use nhpid::runtime::Method;
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tracking");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("order.nhpid");
    std::fs::write(
        &spec,
        "system Line {
            space x: R;
            metric diag(1);
            morse 0.5 * x^2;
            gains kp = 3, kd = 2, ki = 0.5;
            initial x = 1;
            reference x = sin(2*t);
        }",
    )
    .unwrap();
    let (sys, x0) = tape(&spec, &[]);
    let end = |m: Option<Method>, dt: f64| {
        let mut o = SimOptions::new(2.0).with_samples(2).with_dt(dt);
        o = match m {
            Some(m) => o.with_method(m),
            None => o.with_tolerances(1e-13, 1e-14),
        };
        simulate(&sys, &x0, &o).unwrap().last().state.q[0]
    };
    let exact = end(None, 0.01);
    for m in [Method::Rk4, Method::Lie4] {
        let (e1, e2) = (
            (end(Some(m), 0.1) - exact).abs(),
            (end(Some(m), 0.05) - exact).abs(),
        );
        let order = (e1 / e2).log2();
        assert!(
            (3.6..4.6).contains(&order),
            "{m:?}: errors {e1:e} {e2:e}, order {order}"
        );
    }
}

/// A free rigid body on SE(3) tracking a screw motion (rotation through the identity, a moving
/// position): the SE3 arms of the reference motion, the error and the frozen-error velocity in a
/// closed loop.
#[test]
fn a_free_body_on_se3_tracks_a_screw_motion() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("tracking");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("se3.nhpid");
    std::fs::write(
        &spec,
        "system FreeSE3 {
            space P: SE3(w0, w1, w2, v0, v1, v2);
            metric diag(1, 2, 3, 1, 1, 1);
            morse (1 - P[0,0]) + 2 * (1 - P[1,1]) + 3 * (1 - P[2,2])
                + 0.5 * (P[0,3]^2 + P[1,3]^2 + P[2,3]^2);
            gains kp = 4, kd = 3, ki = 0.5;
            initial P = se3(0.3, -0.2, 0.1, 0.5, -0.5, 0.2);
            reference P = se3(0.3 * sin(t), 0.2 * t, 0, cos(t), sin(0.5 * t), 0.1 * t);
        }",
    )
    .unwrap();
    let (sys, x0) = tape(&spec, &[]);
    let traj = simulate(&sys, &x0, &SimOptions::new(60.0).with_samples(61)).unwrap();
    let (v0, v60) = (traj.samples[0].morse, traj.last().morse);
    assert!(v0 > 0.1 && v60 < 1e-6, "{v0} → {v60}");
    let e = &traj.last().tracking_error;
    assert!(e[0].1 < 1e-3 && e[1].1 < 1e-3, "{e:?}");
    assert!(traj.max_orthogonality_error() < 1e-12);
}

/// The sampled-data loop tracks on the reference's clock: the controller runs at each sample's
/// time, the held plant's diagnostics at theirs, and the result approaches the continuous loop
/// at first order in the period (measured V(E) at t = 60: 3.576e-7 at 100 Hz, 3.581e-7 at 1 kHz,
/// 3.582e-7 continuous).
#[test]
fn the_sampled_loop_tracks_and_approaches_the_continuous_loop() {
    use nhpid::runtime::{SampledOptions, simulate_sampled};
    let path = format!(
        "{}/specs/tracking/unicycle_se2_circle.nhpid",
        env!("CARGO_MANIFEST_DIR")
    );
    let (sys, x0) = tape(std::path::Path::new(&path), &[]);
    let opts = SimOptions::new(60.0).with_samples(61);
    let continuous = simulate(&sys, &x0, &opts).unwrap().last().morse;
    let sampled = |rate: f64| {
        let traj = simulate_sampled(&sys, &x0, &opts, &SampledOptions::new(rate)).unwrap();
        assert!(traj.last().reference.is_some());
        traj.last().morse
    };
    let (d100, d1000) = (
        (sampled(100.0) - continuous).abs(),
        (sampled(1000.0) - continuous).abs(),
    );
    assert!(continuous < 1e-5, "{continuous}");
    assert!(
        d1000 < 0.3 * d100 && d100 < 0.05 * continuous,
        "{d100:e} {d1000:e}"
    );
}
