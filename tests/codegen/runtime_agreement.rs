//! The generated code and the tape-backed interpreter run the same closed loop: with the same
//! fixed-step method they agree to 1e-9 at every sample, and both hold the constraints.

mod generated {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/unicycle.rs");
    include!("../../examples/generated/spherical_robot.rs");
}

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{Method, SimOptions, System, Trajectory, simulate};

fn tape(path: &str) -> (TapeSystem, nhpid::runtime::State) {
    let loaded = nhpid::load::model_from_path(format!("{}/{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

#[track_caller]
fn assert_agree(a: &Trajectory, b: &Trajectory, tol: f64) {
    crate::support::assert_trajectories_agree(a, b, tol);
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert!((x.morse - y.morse).abs() <= tol * (1.0 + x.morse.abs()));
    }
}

#[test]
fn unicycle_generated_and_tape_runs_agree() {
    let (tape_sys, x0) = tape("specs/unicycle.nhpid");
    let generated = generated::Unicycle::default();
    assert_eq!(
        generated::Unicycle::initial_state(),
        x0,
        "the same initial state from the spec"
    );
    let opts = SimOptions::new(10.0)
        .with_method(Method::Rk4)
        .with_dt(1e-3)
        .with_samples(101);
    let (a, b) = (
        simulate(&generated, &x0, &opts).unwrap(),
        simulate(&tape_sys, &x0, &opts).unwrap(),
    );
    assert_agree(&a, &b, 1e-9);
    assert!(a.max_constraint_residual() < 1e-10 && b.max_constraint_residual() < 1e-10);
    assert_eq!(generated.params(), tape_sys.params());
}

#[test]
fn spherical_robot_generated_and_tape_runs_agree() {
    let (tape_sys, x0) = tape("specs/spherical_robot.nhpid");
    let generated = generated::SphericalRobot::default();
    let opts = SimOptions::new(5.0)
        .with_method(Method::Lie4)
        .with_dt(1e-3)
        .with_samples(51);
    let (a, b) = (
        simulate(&generated, &x0, &opts).unwrap(),
        simulate(&tape_sys, &x0, &opts).unwrap(),
    );
    assert_agree(&a, &b, 1e-9);
    assert!(a.max_orthogonality_error() < 1e-12 && b.max_orthogonality_error() < 1e-12);
}

#[test]
fn overrides_reach_both_implementations_alike() {
    let (mut tape_sys, x0) = tape("specs/unicycle.nhpid");
    let mut generated = generated::Unicycle::default();
    for s in [&mut tape_sys as &mut dyn System, &mut generated] {
        s.set_param("m", 2.0).unwrap();
        s.set_param("kp", 15.0).unwrap();
        s.set_disturbance(2, 0.3);
        assert!(s.set_param("mass", 1.0).is_err());
    }
    let opts = SimOptions::new(5.0)
        .with_method(Method::Rk4)
        .with_dt(1e-3)
        .with_samples(26);
    let (a, b) = (
        simulate(&generated, &x0, &opts).unwrap(),
        simulate(&tape_sys, &x0, &opts).unwrap(),
    );
    assert_agree(&a, &b, 1e-9);
}
