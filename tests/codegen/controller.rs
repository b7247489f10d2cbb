//! The standalone controller (`nhpid::controller!`, `nhpid generate --controller`) against the
//! simulation module's blocks, in double and single precision, and its failure semantics.

mod sim {
    #![allow(dead_code)]
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #[allow(
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    pub mod unicycle {
        include!("../../examples/generated/unicycle.rs");
    }
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #[allow(
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    pub mod sphere {
        include!("../../examples/generated/spherical_robot.rs");
    }
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #[allow(
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    pub mod diffdrive {
        include!("../../examples/generated/diffdrive.rs");
    }
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #[allow(
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    pub mod ntrailer_3 {
        include!("../../examples/generated/ntrailer_3.rs");
    }
}
mod ctl {
    pub mod unicycle {
        nhpid::controller!("specs/unicycle.nhpid");
    }
    pub mod sphere {
        nhpid::controller!("specs/spherical_robot.nhpid");
    }
    pub mod sphere_f32 {
        nhpid::controller!("specs/spherical_robot.nhpid", float = f32);
    }
    pub mod unicycle_f32 {
        nhpid::controller!("specs/unicycle.nhpid", float = f32);
    }
    pub mod diffdrive {
        nhpid::controller!("specs/diffdrive.nhpid");
    }
    pub mod ntrailer_3 {
        nhpid::controller!("specs/ntrailer/ntrailer_3.nhpid");
    }
}
mod from_file {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        unused_imports,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/unicycle_controller.rs");
}

use ctl::sphere::ControlError;
use nhpid::runtime::nalgebra::SVector;

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn array<const K: usize>(&mut self) -> [f64; K] {
        std::array::from_fn(|_| self.next())
    }
}

/// A random sphere state: rotation, position, and `v`, `z` projected onto D.
fn sphere_state(rng: &mut Lcg) -> ([f64; 11], [f64; 5], [f64; 5]) {
    let sys = sim::sphere::SphericalRobot::default();
    let r = nhpid::runtime::so3::rotvec(2.0 * rng.next(), 2.0 * rng.next(), 2.0 * rng.next());
    let mut q = [0.0; 11];
    nhpid::runtime::so3::write_row_major(&r, &mut q[..9]);
    q[9] = 2.0 * rng.next();
    q[10] = 2.0 * rng.next();
    let (p_d, _, _) = sys.projections(&q).unwrap();
    let v = (p_d * SVector::from(rng.array::<5>())).into();
    let z = (p_d * SVector::from(rng.array::<5>())).into();
    (q, v, z)
}

fn unicycle_state(rng: &mut Lcg) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let sys = sim::unicycle::Unicycle::default();
    let q = [2.0 * rng.next(), 2.0 * rng.next(), 4.0 * rng.next()];
    let (p_d, _, _) = sys.projections(&q);
    let v = (p_d * SVector::from(rng.array::<3>())).into();
    let z = (p_d * SVector::from(rng.array::<3>())).into();
    (q, v, z)
}

#[track_caller]
fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= tol * scale, "{what}: {got:?} vs {want:?}");
    }
}

/// One update equals `γ = pid(q, v, z)` and `z + dt·ż(q, v, z)` of the simulation module.
#[test]
fn update_is_the_simulation_modules_pid_and_integral_step() {
    let mut rng = Lcg(7);
    let dt = 0.01;
    for _ in 0..200 {
        let (q, v, z) = sphere_state(&mut rng);
        let sys = sim::sphere::SphericalRobot::default();
        let mut c = ctl::sphere::SphericalRobotController::default();
        c.set_z(z).unwrap();
        let out = c.update(&q, &v, dt).unwrap();
        let gamma = sys.pid(&q, &v, &z).unwrap();
        let zdot = sys.integral(&q, &v, &z).unwrap();
        close("sphere γ", &out.gamma, gamma.as_slice(), 1e-12);
        let want: Vec<f64> = (0..5).map(|k| z[k] + dt * zdot[k]).collect();
        close("sphere z", c.z(), &want, 1e-12);

        let (q, v, z) = unicycle_state(&mut rng);
        let sys = sim::unicycle::Unicycle::default();
        let mut c = ctl::unicycle::UnicycleController::default();
        c.set_z(z).unwrap();
        let out = c.update(&q, &v, dt).unwrap();
        close(
            "unicycle γ",
            &out.gamma,
            sys.pid(&q, &v, &z).as_slice(),
            1e-12,
        );
        let zdot = sys.integral(&q, &v, &z);
        let want: Vec<f64> = (0..3).map(|k| z[k] + dt * zdot[k]).collect();
        close("unicycle z", c.z(), &want, 1e-12);
    }
}

/// The three-trailer controller (its law on the recursive route: `G`, `Γ` and the elimination
/// by recursion through the spec's `let`s) is the simulation module's controller step, at
/// random states with `z` anywhere (the step first projects it onto `D`).
#[test]
fn the_recursive_routes_controller_is_the_simulation_modules_step() {
    let mut rng = Lcg(11);
    let dt = 0.01;
    let sys = sim::ntrailer_3::Ntrailer3::default();
    for _ in 0..100 {
        let (q, v, z) = (rng.array::<6>(), rng.array::<6>(), rng.array::<6>());
        let mut c = ctl::ntrailer_3::Ntrailer3Controller::default();
        c.set_z(z).unwrap();
        let out = c.update(&q, &v, dt).unwrap();
        let (gamma, z_next) = sys.controller_step(&q, &v, &z, dt).unwrap();
        close("N = 3 γ", &out.gamma, gamma.as_slice(), 1e-12);
        close("N = 3 z", c.z(), z_next.as_slice(), 1e-12);
    }
}

/// The committed controller file is the macro's expansion (same behaviour, bit for bit).
#[test]
fn committed_file_and_macro_agree() {
    let mut rng = Lcg(3);
    let mut a = ctl::unicycle::UnicycleController::default();
    let mut b = from_file::UnicycleController::default();
    for _ in 0..50 {
        let (q, v, _) = unicycle_state(&mut rng);
        let (x, y) = (
            a.update(&q, &v, 0.02).unwrap(),
            b.update(&q, &v, 0.02).unwrap(),
        );
        assert_eq!(x.gamma, y.gamma);
        assert_eq!(a.z(), b.z());
    }
}

/// Single precision against double on 1000 states: the largest relative difference of `γ` and
/// of the updated `z` (relative to the largest entry of the double-precision vector).
#[test]
fn single_precision_stays_within_1e_4_of_double() {
    let mut rng = Lcg(11);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let (q, v, z) = sphere_state(&mut rng);
        let mut c64 = ctl::sphere::SphericalRobotController::default();
        let mut c32 = ctl::sphere_f32::SphericalRobotController::default();
        c64.set_z(z).unwrap();
        c32.set_z(z.map(|x| x as f32)).unwrap();
        let o64 = c64.update(&q, &v, 0.01).unwrap();
        let o32 = c32
            .update(&q.map(|x| x as f32), &v.map(|x| x as f32), 0.01)
            .unwrap();
        worst = worst
            .max(rel(&o32.gamma, &o64.gamma))
            .max(rel(c32.z(), c64.z()));

        let (q, v, z) = unicycle_state(&mut rng);
        let mut c64 = ctl::unicycle::UnicycleController::default();
        let mut c32 = ctl::unicycle_f32::UnicycleController::default();
        c64.set_z(z).unwrap();
        c32.set_z(z.map(|x| x as f32)).unwrap();
        let o64 = c64.update(&q, &v, 0.01).unwrap();
        let o32 = c32
            .update(&q.map(|x| x as f32), &v.map(|x| x as f32), 0.01)
            .unwrap();
        worst = worst
            .max(rel(&o32.gamma, &o64.gamma))
            .max(rel(c32.z(), c64.z()));
    }
    eprintln!("f32 vs f64 controller: largest relative difference {worst:.2e} over 1000 states");
    assert!(worst < 1e-4, "f32 vs f64: {worst:e}");
}

fn rel(a: &[f32], b: &[f64]) -> f64 {
    let scale = b.iter().fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f64 - y).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn bad_inputs_are_errors_and_leave_z_alone() {
    let mut c = ctl::sphere::SphericalRobotController::default();
    let mut rng = Lcg(5);
    let (q, v, z) = sphere_state(&mut rng);
    c.set_z(z).unwrap();
    let mut nan_q = q;
    nan_q[3] = f64::NAN;
    assert_eq!(
        c.update(&nan_q, &v, 0.01),
        Err(ControlError::InvalidInput { what: "q" })
    );
    assert_eq!(
        c.update(&q, &[f64::INFINITY; 5], 0.01),
        Err(ControlError::InvalidInput { what: "v" })
    );
    for dt in [0.0, -0.01, f64::NAN] {
        assert_eq!(
            c.update(&q, &v, dt),
            Err(ControlError::InvalidInput { what: "dt" })
        );
    }
    assert_eq!(c.z(), &z, "a failed update leaves z unchanged");
    // A zero configuration matrix makes the metric on D singular for the KKT solve: an error,
    // never NaN.
    let r = c.update(&[0.0; 11], &v, 0.01);
    assert!(
        matches!(
            r,
            Err(ControlError::Singular { .. } | ControlError::NonFinite { .. }) | Ok(_)
        ),
        "{r:?}"
    );
    if let Ok(out) = r {
        assert!(out.gamma.iter().all(|x| x.is_finite()));
    }
    assert!(c.set_z([f64::NAN; 5]).is_err());
    assert_eq!(c.set_param("nope", 1.0), Err(ControlError::UnknownParam));
    c.set_param("kp", 7.0).unwrap();
    assert_eq!(c.param("kp"), Some(7.0));
    c.reset();
    assert_eq!(c.z(), &[0.0; 5]);
}

/// Anti-windup: with a limit, `|z|_G` never exceeds it; without one, z grows freely.
#[test]
fn anti_windup_clamps_the_metric_norm_of_z() {
    let sys = sim::unicycle::Unicycle::default();
    let q = [1.0, -0.1, 0.6];
    let v = [0.0; 3];
    let mut free = ctl::unicycle::UnicycleController::default();
    let mut held = ctl::unicycle::UnicycleController::default()
        .with_z_limit(0.05)
        .unwrap();
    let norm = |z: &[f64; 3]| {
        let g = sys.metric(&q);
        let z = SVector::from(*z);
        z.dot(&(g * z)).sqrt()
    };
    for _ in 0..200 {
        free.update(&q, &v, 0.01).unwrap();
        held.update(&q, &v, 0.01).unwrap();
        assert!(norm(held.z()) <= 0.05 * (1.0 + 1e-12));
    }
    assert!(
        norm(free.z()) > 0.1,
        "the unclamped z grows: {}",
        norm(free.z())
    );
    assert!(
        norm(held.z()) > 0.05 * (1.0 - 1e-9),
        "the clamp holds z at its limit"
    );
}

#[test]
fn committed_controller_files_are_current() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (spec, file) in nhpid_emit::SHIPPED_CONTROLLERS {
        let src = std::fs::read_to_string(root.join(spec)).unwrap();
        let g = nhpid_emit::generate_controller(&src, spec, &Default::default()).unwrap();
        assert!(
            nhpid_emit::is_current(root.join(file), &g.code).unwrap(),
            "stale {file}: regenerate with `cargo run -p nhpid-emit --example regenerate`"
        );
    }
}

/// The differential-drive robot run as firmware runs it: the generated controller at 100 Hz on
/// sampled states, its wheel torques held between samples (zero-order hold), the plant integrated
/// by RK4 in between (10 substeps a sample) from the simulation module's `plant` block with the
/// torques as the only force. The torques reproduce `P_{D*} γ` (the constraint force carries the
/// rest), so the robot converges like the paper's unicycle.
#[test]
fn wheel_torques_at_100_hz_drive_the_robot_to_the_critical_line() {
    let plant = sim::diffdrive::DiffDrive::default();
    let mut ctl = ctl::diffdrive::DiffDriveController::default();
    assert_eq!(
        ctl::diffdrive::DiffDriveController::INPUT_NAMES,
        ["tau_r", "tau_l"]
    );
    let (mut q, mut v) = ([1.0, -0.1, 0.6], [0.0; 3]);
    let (rate, substeps) = (100.0, 10);
    let h = 1.0 / rate;
    let accel = |q: &[f64; 3], v: &[f64; 3], u: &[f64; 2]| -> [f64; 3] {
        plant.plant(q, v, &[0.0; 3], u).into()
    };
    let mut max_residual = 0.0f64;
    for _ in 0..(30.0 * rate) as usize {
        let out = ctl.update(&q, &v, h).unwrap();
        // The torques carry the control: the constraint's share of γ is the constraint force's.
        let applied = plant.actuation(&q, &out.gamma).unwrap();
        close("u", &out.u, applied.as_slice(), 1e-12);
        let dt = h / substeps as f64;
        for _ in 0..substeps {
            let k = |q: [f64; 3], v: [f64; 3]| (v, accel(&q, &v, &out.u));
            let add = |a: [f64; 3], b: [f64; 3], s: f64| std::array::from_fn(|i| a[i] + s * b[i]);
            let (q1, v1) = k(q, v);
            let (q2, v2) = k(add(q, q1, dt / 2.0), add(v, v1, dt / 2.0));
            let (q3, v3) = k(add(q, q2, dt / 2.0), add(v, v2, dt / 2.0));
            let (q4, v4) = k(add(q, q3, dt), add(v, v3, dt));
            for i in 0..3 {
                q[i] += dt / 6.0 * (q1[i] + 2.0 * q2[i] + 2.0 * q3[i] + q4[i]);
                v[i] += dt / 6.0 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            }
        }
        let a = plant.constraints(&q);
        max_residual = max_residual.max((a * SVector::from(v))[0].abs());
    }
    assert!(q[0].abs() < 5e-3, "x = {} at t = 30", q[0]);
    assert!(q[2].sin().abs() < 5e-3, "sin θ = {} at t = 30", q[2].sin());
    assert!(max_residual < 1e-6, "|A v| up to {max_residual:e}");
}
