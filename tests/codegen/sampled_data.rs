//! The sampled-data loop, actuators and the open-loop plant through the tape-backed system:
//! the paper's unicycle under a 100 Hz and a 1000 Hz controller against the continuous loop,
//! wheel torques with saturation, a diverging rate named in the error, and energy conservation
//! of the plant on its own.

mod generated {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/diffdrive.rs");
}

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{
    Method, SampledOptions, SampledSystem, SimError, SimOptions, State, System, Trajectory,
    simulate, simulate_open_loop, simulate_sampled,
};

fn tape(path: &str) -> (TapeSystem, State) {
    let loaded = nhpid::load::model_from_path(format!("{}/{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

/// The largest distance of the configurations at the common report times.
fn max_config_gap(a: &Trajectory, b: &Trajectory) -> f64 {
    assert_eq!(a.samples.len(), b.samples.len());
    a.samples
        .iter()
        .zip(&b.samples)
        .map(|(x, y)| {
            assert_eq!(x.t, y.t);
            x.state
                .q
                .iter()
                .zip(&y.state.q)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

fn scalar(traj: &Trajectory, s: &nhpid::runtime::Sample, name: &str) -> f64 {
    s.state.scalar(&traj.layout, name).expect("coordinate")
}

#[test]
fn the_unicycle_under_a_sampled_controller_follows_the_continuous_loop() {
    let (sys, x0) = tape("specs/unicycle.nhpid");
    let opts = SimOptions::new(30.0);
    let continuous = simulate(&sys, &x0, &opts).unwrap();
    // A zero-order hold delays the force by h/2 on average: the gap is first order in h,
    // measured 1.84e-2 at 100 Hz and 1.81e-3 at 1000 Hz (x during the transient; the scheme of
    // z contributes under 1 %), so the bounds are 2·h-ish (see docs/model.md).
    for (rate, tol) in [(100.0, 2e-2), (1000.0, 2e-3)] {
        let sampled = simulate_sampled(&sys, &x0, &opts, &SampledOptions::new(rate)).unwrap();
        let x = scalar(&sampled, sampled.last(), "x");
        assert!(x.abs() < 5e-3, "{rate} Hz: |x(30)| = {x:e}");
        let gap = max_config_gap(&sampled, &continuous);
        assert!(gap < tol, "{rate} Hz: {gap:e} from the continuous run");
        assert!(sampled.max_constraint_residual() < 1e-9);
        // The control between samples is held: the sample at t = 0 shows the first command.
        assert_eq!(sampled.samples[0].t, 0.0);
    }
}

#[test]
fn the_sampled_error_converges_at_first_order_in_the_period() {
    let (sys, x0) = tape("specs/unicycle.nhpid");
    let opts = SimOptions::new(5.0).with_samples(11);
    let continuous = simulate(&sys, &x0, &opts).unwrap();
    let gap = |rate: f64| {
        let s = simulate_sampled(&sys, &x0, &opts, &SampledOptions::new(rate)).unwrap();
        max_config_gap(&s, &continuous)
    };
    let (g1, g2) = (gap(200.0), gap(400.0));
    let ratio = g1 / g2;
    assert!((1.6..2.5).contains(&ratio), "{g1:e} / {g2:e} = {ratio}");
}

#[test]
fn wheel_torques_drive_the_robot_and_saturation_clips_them() {
    let (sys, x0) = tape("specs/diffdrive.nhpid");
    assert_eq!(sys.input_names(), ["tau_r", "tau_l"]);
    let opts = SimOptions::new(30.0);
    let continuous = simulate(&sys, &x0, &opts).unwrap();
    // The continuous loop reports the torques that produce its force.
    assert_eq!(continuous.samples[0].inputs.len(), 2);
    let free = simulate_sampled(&sys, &x0, &opts, &SampledOptions::new(100.0)).unwrap();
    let gap = max_config_gap(&free, &continuous);
    assert!(
        gap < 3e-2,
        "wheel torques at 100 Hz: {gap:e} from the continuous run"
    );
    let mut s = SampledOptions::new(100.0);
    s.saturation.limits = vec![(0, 0.5), (1, 0.5)];
    let clipped = simulate_sampled(&sys, &x0, &opts, &s).unwrap();
    let peak = |t: &Trajectory| {
        t.samples
            .iter()
            .flat_map(|s| s.inputs.iter().map(|u| u.abs()))
            .fold(0.0, f64::max)
    };
    assert!(peak(&free) > 0.5, "the test needs torques above the limit");
    assert!(peak(&clipped) <= 0.5);
    assert!(
        max_config_gap(&clipped, &free) > 1e-3,
        "saturation changes the motion"
    );
}

#[test]
fn a_diverging_sampled_loop_names_the_period_and_suggests_a_higher_rate() {
    let (sys, x0) = tape("specs/unicycle.nhpid");
    let err =
        simulate_sampled(&sys, &x0, &SimOptions::new(30.0), &SampledOptions::new(1.0)).unwrap_err();
    assert!(matches!(err, SimError::SampledDiverged { period, .. } if period == 1.0));
    let text = err.to_string();
    assert!(text.contains("sample period h = 1 s"), "{text}");
    assert!(text.contains("higher --sample-rate"), "{text}");
    assert!(!text.contains("KKT"), "{text}");
}

#[test]
fn the_free_spherical_robot_conserves_kinetic_energy() {
    let (sys, mut x0) = tape("specs/spherical_robot.nhpid");
    // An admissible velocity: body rates, and the centre velocity the rolling constraints give.
    let (w, q, r) = ([0.7, -0.4, 1.1], x0.q.clone(), 0.1);
    let row = |i: usize| q[3 * i] * w[0] + q[3 * i + 1] * w[1] + q[3 * i + 2] * w[2];
    x0.v = vec![w[0], w[1], w[2], r * row(1), -r * row(0)];
    let opts = SimOptions::new(40.0)
        .with_method(Method::Lie4)
        .with_dt(1e-3);
    let n = sys.layout().dim();
    let traj = simulate_open_loop(&sys, &x0, &opts, &vec![0.0; n], &[]).unwrap();
    let e0 = traj.samples[0].kinetic_energy;
    assert!(e0 > 0.01);
    let worst = traj
        .samples
        .iter()
        .map(|s| (s.kinetic_energy - e0).abs() / e0)
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "relative kinetic energy drift {worst:e}");
    assert!(traj.max_constraint_residual() < 1e-9);
    // No controller: z stays zero and the applied force is zero.
    assert!(
        traj.samples
            .iter()
            .all(|s| s.state.z.iter().all(|z| *z == 0.0))
    );
    assert!(traj.samples.iter().all(|s| s.control_norm == 0.0));
}

#[test]
fn a_rolling_disc_under_gravity_conserves_total_energy() {
    let (sys, x0) = tape("tests/data/rolling_disc.nhpid");
    let opts = SimOptions::new(5.0).with_tolerances(1e-12, 1e-14);
    let n = sys.layout().dim();
    let traj = simulate_open_loop(&sys, &x0, &opts, &vec![0.0; n], &[]).unwrap();
    let e0 = traj.samples[0].total_energy();
    let worst = traj
        .samples
        .iter()
        .map(|s| (s.total_energy() - e0).abs() / e0.abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "relative total energy drift {worst:e}");
    // Gravity acts: potential energy is exchanged with kinetic energy.
    let u0 = traj.samples[0].potential_energy;
    let swing = traj
        .samples
        .iter()
        .map(|s| (s.potential_energy - u0).abs())
        .fold(0.0, f64::max);
    assert!(swing > 0.05, "potential energy swing {swing}");
    assert!(traj.max_constraint_residual() < 1e-9);
}

#[test]
fn constant_wheel_torques_accelerate_the_open_loop_robot() {
    let (sys, x0) = tape("specs/diffdrive.nhpid");
    let opts = SimOptions::new(2.0).with_samples(3);
    let equal = simulate_open_loop(&sys, &x0, &opts, &[0.0; 3], &[0.1, 0.1]).unwrap();
    let last = equal.last();
    // Equal torques: a straight run along the heading θ = 0.6, no turning; u is reported.
    assert!((scalar(&equal, last, "theta") - 0.6).abs() < 1e-12);
    let (dx, dy) = (last.state.v[0], last.state.v[1]);
    assert!((dy / dx - 0.6f64.tan()).abs() < 1e-9 && dx > 0.0);
    // Force 2·0.1/r along the heading on a unit mass for 2 s: speed 4.
    assert!(((dx * dx + dy * dy).sqrt() - 4.0).abs() < 1e-9);
    assert_eq!(last.inputs, vec![0.1, 0.1]);
}

#[test]
fn generated_code_runs_the_same_sampled_loop_as_the_tapes() {
    let (tape_sys, x0) = tape("specs/diffdrive.nhpid");
    let generated = generated::DiffDrive::default();
    assert_eq!(SampledSystem::input_names(&generated), ["tau_r", "tau_l"]);
    let opts = SimOptions::new(5.0).with_samples(26);
    let mut s = SampledOptions::new(50.0);
    s.saturation.limits = vec![(1, 0.4)];
    let a = simulate_sampled(&tape_sys, &x0, &opts, &s).unwrap();
    let b = simulate_sampled(&generated, &x0, &opts, &s).unwrap();
    assert!(max_config_gap(&a, &b) < 1e-9);
    for (x, y) in a.samples.iter().zip(&b.samples) {
        for (u, w) in x.inputs.iter().zip(&y.inputs) {
            assert!((u - w).abs() < 1e-9 * (1.0 + u.abs()));
        }
    }
}

#[test]
fn an_under_actuated_closed_loop_applies_only_what_its_inputs_reach() {
    // One wheel only: the continuous loop pushes with the least-squares torque, so the plant's
    // force is a multiple of that wheel's covector at every sample.
    let src = std::fs::read_to_string(format!(
        "{}/specs/diffdrive.nhpid",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let start = src.find("    input tau_l").unwrap();
    let end = src.find("    morse").unwrap();
    let src = format!(
        "{}    option actuation = partial;\n{}",
        &src[..start],
        &src[end..]
    );
    let checked = nhpid_spec::load(&src).unwrap();
    let model = nhpid_model::Model::new(&checked.system, &Default::default()).unwrap();
    assert!(!model.warnings().is_empty(), "W0931 expected");
    let sys = TapeSystem::new(&model).unwrap();
    let x0 = initial_state(model.system());
    let traj = simulate(&sys, &x0, &SimOptions::new(2.0).with_samples(5)).unwrap();
    let n = 3;
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    for s in &traj.samples[1..] {
        let (q, v, z) = (&s.state.q, &s.state.v, &s.state.z);
        sys.rhs(q, v, z, &mut vd, &mut zd).unwrap();
        let mut want = vec![0.0; n];
        sys.plant(q, v, &[0.0; 3], &s.inputs, &mut want).unwrap();
        assert_eq!(s.inputs.len(), 1);
        for (a, b) in vd.iter().zip(&want) {
            assert!((a - b).abs() < 1e-12);
        }
    }
    assert!(traj.max_constraint_residual() < 1e-9);
}
