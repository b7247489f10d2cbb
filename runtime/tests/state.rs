//! State layout, retraction and kinematics.

mod common;

use nhpid_runtime::reference::{HandSphere, HandUnicycle};
use nhpid_runtime::{SimOptions, State, System, simulate, so3};
use nhpid_runtime::{config_rate, retract};
use proptest::prelude::*;

#[test]
fn zeros_put_rotations_at_the_identity() {
    let sys = HandSphere::default();
    let s = State::zeros(sys.layout());
    assert_eq!(
        s.q,
        vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    );
    assert_eq!(s.v.len(), 5);
    assert_eq!(s.orthogonality_error(sys.layout()), 0.0);
    assert_eq!(
        s.rotation(sys.layout(), "Q"),
        Some(nalgebra::Matrix3::identity())
    );
    assert_eq!(s.rotation(sys.layout(), "x"), None);
}

#[test]
fn display_is_compact() {
    let s = State {
        q: vec![1.0, -0.1, 0.6],
        v: vec![1.5e-7, 0.0, 123456789.0],
        z: vec![f64::NAN],
    };
    assert_eq!(
        s.to_string(),
        "q=[1, -0.1, 0.6] v=[1.50000e-7, 0, 1.23457e8] z=[NaN]"
    );
}

#[test]
fn simulate_accepts_a_trait_object() {
    let sys = HandUnicycle::default();
    let dyn_sys: &dyn System = &sys;
    let x0 = common::unicycle_start(&sys);
    let a = simulate(dyn_sys, &x0, &SimOptions::new(1.0)).unwrap();
    let b = simulate(&sys, &x0, &SimOptions::new(1.0)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.system, "unicycle");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None, ..ProptestConfig::default() })]

    /// d/dh retract(q, ξ, h) at h = 0 is the embedding rate Σ ξ_a X_a(q).
    #[test]
    fn retraction_derivative_is_the_kinematics(
        r in prop::array::uniform3(-2.0..2.0f64),
        xi in prop::array::uniform5(-3.0..3.0f64),
        x in -1.0..1.0f64,
    ) {
        let sys = HandSphere::default();
        let l = sys.layout();
        let q0 = State::zeros(l).with_rotation(l, "Q", &so3::rotvec(r[0], r[1], r[2])).unwrap()
            .with_scalar(l, "x", x).unwrap().q;
        let h = 1e-6;
        let (mut qp, mut qm) = (q0.clone(), q0.clone());
        retract(l, &mut qp, &xi, h);
        retract(l, &mut qm, &xi, -h);
        let mut rate = vec![0.0; q0.len()];
        config_rate(l, &q0, &xi, &mut rate);
        for i in 0..q0.len() {
            prop_assert!(((qp[i] - qm[i]) / (2.0 * h) - rate[i]).abs() < 1e-8);
        }
        // And the retraction stays on the group.
        prop_assert!(so3::orthogonality_error(&so3::from_row_slice(&qp)) < 1e-14);
    }
}
