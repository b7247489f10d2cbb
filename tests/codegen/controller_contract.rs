//! The controller's contract with a robot: the slot layout and frames it states, actuator limits
//! with conditional integration (the generated `update` against the simulator's sampled loop,
//! sample by sample), setters that refuse what the law cannot use, and the shipped specs a robot
//! could run (the wheels' spin inertia checked against an independent derivation).

mod ctl {
    pub mod wheels {
        nhpid::controller!("specs/diffdrive_wheels.nhpid");
    }
    pub mod unicycle {
        nhpid::controller!("specs/unicycle.nhpid");
    }
    pub mod driven {
        nhpid::controller!("specs/spherical_robot_driven.nhpid");
    }
}

use ctl::wheels::{ControlError, DiffDriveWheelsController};
use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{
    SampledOptions, SampledSystem, SimOptions, State, System, Trajectory, controller_sample,
    simulate_open_loop, simulate_sampled,
};
use nhpid_model::{BlockInputs, BlockKind};

fn tape(path: &str) -> (TapeSystem, State, nhpid::load::Loaded) {
    let loaded = nhpid::load::model_from_path(format!("{}/{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("spec");
    let sys = TapeSystem::new(&loaded.model).expect("tapes");
    let x0 = initial_state(loaded.model.system());
    (sys, x0, loaded)
}

#[test]
fn the_names_are_the_runtime_layout() {
    for (path, q_names, v_names, inputs) in [
        (
            "specs/diffdrive_wheels.nhpid",
            &DiffDriveWheelsController::Q_NAMES[..],
            &DiffDriveWheelsController::V_NAMES[..],
            &DiffDriveWheelsController::INPUT_NAMES[..],
        ),
        (
            "specs/spherical_robot_driven.nhpid",
            &ctl::driven::SphericalRobotDrivenController::Q_NAMES[..],
            &ctl::driven::SphericalRobotDrivenController::V_NAMES[..],
            &ctl::driven::SphericalRobotDrivenController::INPUT_NAMES[..],
        ),
    ] {
        let (sys, _, _) = tape(path);
        let layout = sys.layout();
        assert_eq!(v_names, layout.frame_names(), "{path}");
        assert_eq!(q_names.len(), layout.config_len(), "{path}");
        for (q0, _, f) in layout.offsets() {
            let len = f.kind.config_len();
            for name in &q_names[q0..q0 + len] {
                assert!(name.starts_with(&f.name), "{path}: {name} in {}", f.name);
            }
        }
        assert_eq!(inputs, sys.input_names(), "{path}");
    }
    // The sphere's configuration is the rotation first, then x, y.
    assert_eq!(
        &ctl::driven::SphericalRobotDrivenController::Q_NAMES[8..],
        ["Q[2,2]", "x", "y"]
    );
}

#[test]
fn check_prints_the_layout_table_and_the_limits_warning() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args(["check", "specs/diffdrive_wheels.nhpid"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("v[0]   dx      coordinate rate d/dt (not a body velocity), `x: R`"),
        "{out}"
    );
    assert!(
        out.contains("u[1]   tau_l   actuator command, |u| ≤ 1.5"),
        "{out}"
    );
    assert!(
        err.contains("warning[W0950]: the command `tau_r` at the initial state is -3.5921, over its limit 1.5"),
        "{err}"
    );
    assert!(err.contains("specs/diffdrive_wheels.nhpid:17:19"), "{err}");
}

/// Every sample of a saturated sampled run: the generated `update` and the simulator's
/// `controller_sample` (tapes) from the same integral state give the same commands, flags and
/// next `z`.
#[test]
fn the_generated_update_and_the_sampled_loop_saturate_alike() {
    let (sys, x0, _) = tape("specs/diffdrive_wheels.nhpid");
    let rate = 100.0;
    let h = 1.0 / rate;
    let opts = SimOptions::new(8.0).with_at((0..=800).map(|k| k as f64 * h).collect());
    let traj = simulate_sampled(&sys, &x0, &opts, &SampledOptions::new(rate)).unwrap();
    let limits = DiffDriveWheelsController::LIMITS;
    assert_eq!(limits, [1.5, 1.5]);
    let mut c = DiffDriveWheelsController::default();
    let mut out = nhpid::runtime::SampleOutput::default();
    let (mut saturated, mut held) = (0, 0);
    for s in &traj.samples[..800] {
        let (q, v) = (&s.state.q, &s.state.v);
        let z = *c.z();
        controller_sample(&sys, s.t, q, v, &z, h, &limits, true, &mut out).unwrap();
        let got = c
            .update(&q[..].try_into().unwrap(), &v[..].try_into().unwrap(), h)
            .unwrap();
        for (a, b) in got.u.iter().zip(&out.u) {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "t = {}: {a} vs {b}",
                s.t
            );
        }
        assert_eq!(got.saturated[..], out.saturated[..], "t = {}", s.t);
        for (a, b) in c.z().iter().zip(&out.z_next) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "t = {}", s.t);
        }
        saturated += usize::from(got.saturated.iter().any(|&x| x));
        let step = c
            .z()
            .iter()
            .zip(&z)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        held += usize::from(got.saturated.iter().any(|&x| x) && step < 1e-3 * h);
    }
    assert!(saturated > 20, "saturated at {saturated} samples");
    assert!(held > 0, "the integral state was held at {held} samples");
}

fn final_x_v(traj: &Trajectory) -> (f64, f64) {
    let last = traj.last();
    (
        last.state.scalar(&traj.layout, "x").unwrap().abs(),
        last.morse,
    )
}

#[test]
fn anti_windup_converges_closer_than_wind_up() {
    let (sys, x0, _) = tape("specs/diffdrive_wheels.nhpid");
    let opts = SimOptions::new(30.0);
    let mut with = SampledOptions::new(100.0);
    let mut without = with.clone();
    without.saturation.anti_windup = false;
    // The spec's limits through the command line's path (`--limit`): by input index.
    with.saturation.limits = vec![(0, 1.5), (1, 1.5)];
    without.saturation.limits = with.saturation.limits.clone();
    let a = simulate_sampled(&sys, &x0, &opts, &with).unwrap();
    let b = simulate_sampled(&sys, &x0, &opts, &without).unwrap();
    let ((xa, va), (xb, vb)) = (final_x_v(&a), final_x_v(&b));
    // Measured: |x| 8.9e-4, V 5.51e-3 with; 2.6e-3, 6.67e-3 without (the wound-up z, 0.41
    // against 0.16 at most, is unwound only slowly through ki).
    assert!(
        xa < 1.5e-3 && va < 6e-3,
        "with anti-windup: |x| = {xa:e}, V = {va:e}"
    );
    assert!(
        xb > 2.0 * xa && vb > va,
        "without: |x| = {xb:e}, V = {vb:e}"
    );
}

#[test]
fn setters_refuse_what_the_law_cannot_use() {
    let c = ctl::unicycle::UnicycleController::default();
    for bad in [f64::NAN, f64::NEG_INFINITY, -1.0, 0.0] {
        assert_eq!(
            c.with_z_limit(bad),
            Err(ctl::unicycle::ControlError::InvalidParam { name: "z_limit" }),
            "{bad}"
        );
    }
    assert!(c.with_z_limit(f64::INFINITY).is_ok());
    let mut c = DiffDriveWheelsController::default();
    let refused = |e| e == Err(ControlError::InvalidParam { name: "kp" });
    assert!(refused(c.set_param("kp", -5.0)));
    assert!(refused(c.set_param("kp", 0.0)));
    assert!(c.set_param("kd", 0.0).is_err());
    assert!(c.set_param("ki", -1.0).is_err());
    assert!(c.set_param("ki", 0.0).is_ok());
    assert_eq!(c.param("kp"), Some(20.0), "a refused value changes nothing");
    for bad in [[0.0, 1.0], [f64::NAN, 1.0], [-1.0, 1.0]] {
        assert!(c.set_limits(bad).is_err(), "{bad:?}");
    }
    assert_eq!(c.limits(), &[1.5, 1.5]);
    assert!(c.set_limits([f64::INFINITY, 2.0]).is_ok());
}

/// `set_param("m", -1)` with a bound on `|z|_G`: every update is an error or leaves `z` finite.
#[test]
fn an_ok_update_never_leaves_a_non_finite_z() {
    let mut c = ctl::unicycle::UnicycleController::default()
        .with_z_limit(0.01)
        .unwrap();
    c.set_param("m", -1.0).unwrap();
    let (mut ok, mut refused) = (0, 0);
    for k in 0..200 {
        let t = k as f64 * 0.05;
        let q = [1.0 - 0.01 * t, 0.1 * t.sin(), 0.6 * t.cos()];
        let v = [0.3 * q[2].cos(), 0.3 * q[2].sin(), 0.1];
        match c.update(&q, &v, 0.01) {
            Ok(out) => {
                ok += 1;
                assert!(out.gamma.iter().all(|x| x.is_finite()));
            }
            Err(_) => refused += 1,
        }
        assert!(
            c.z().iter().all(|x| x.is_finite()),
            "sample {k}: {:?}",
            c.z()
        );
    }
    assert!(
        refused > 0 && ok + refused == 200,
        "{ok} ok, {refused} refused"
    );
}

/// The wheels' spin inertia against a derivation that never reads the spec: the metric in closed
/// form (2 Iw/r² of mass along the heading, 2 Iw b²/r² of yaw inertia), and the dynamics — equal
/// torques τ on both wheels from rest accelerate the robot along its heading at
/// 2τ/r / (m + 2 Iw/r²).
#[test]
fn the_wheel_inertia_matches_an_independent_derivation() {
    let (sys, _, _) = tape("specs/diffdrive_wheels.nhpid");
    let (m, j, r, b, iw) = (1.0, 1.0, 0.1, 0.2, 0.00025);
    for theta in [0.0, 0.4, -1.3, 2.9] {
        let q = [0.3, -0.2, theta];
        let g = sys
            .eval_block(
                BlockKind::Metric,
                BlockInputs {
                    config: &q,
                    ..Default::default()
                },
            )
            .unwrap();
        let (c, s) = (theta.cos(), theta.sin());
        let k = 2.0 * iw / (r * r);
        let want = [
            m + k * c * c,
            k * c * s,
            0.0,
            k * c * s,
            m + k * s * s,
            0.0,
            0.0,
            0.0,
            j + k * b * b,
        ];
        for (got, want) in g.iter().zip(want) {
            assert!((got - want).abs() < 1e-14, "θ = {theta}: {g:?}");
        }
    }
    let tau = 0.01;
    let x0 = State {
        q: vec![0.0, 0.0, 0.7],
        v: vec![0.0; 3],
        z: vec![0.0; 3],
    };
    let t = 2.0;
    let traj = simulate_open_loop(&sys, &x0, &SimOptions::new(t), &[0.0; 3], &[tau, tau]).unwrap();
    let v = &traj.last().state.v;
    let a = 2.0 * tau / r / (m + 2.0 * iw / (r * r));
    let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
    assert!((speed - a * t).abs() < 1e-9, "{speed} vs {}", a * t);
    assert!((v[1] / v[0] - 0.7f64.tan()).abs() < 1e-9 && v[2].abs() < 1e-12);
}
