//! The spherical robot (HandSphere): rolling to the origin, conservation laws with zero gains,
//! the Christoffel contraction.

mod common;

use common::{norm, sphere_start};
use nalgebra::Vector3;
use nhpid_runtime::reference::{HandSphere, christoffel_so3};
use nhpid_runtime::{Method, SimOptions, State, simulate, so3};
use proptest::prelude::*;

#[test]
fn rolls_to_the_origin() {
    let sys = HandSphere::default();
    let traj = simulate(
        &sys,
        &sphere_start(&sys),
        &SimOptions::new(60.0).with_dt(1e-3),
    )
    .unwrap();
    let end = traj.last();
    let (x, y) = (end.state.q[9], end.state.q[10]);
    eprintln!(
        "t = 60: x = {x:.3e}, y = {y:.3e}; max |A v| = {:.3e}, |A z| = {:.3e}, |QᵀQ − I| = {:.3e}",
        traj.max_constraint_residual(),
        traj.max_integral_residual(),
        traj.max_orthogonality_error()
    );
    assert!(x.abs() < 2e-3 && y.abs() < 2e-3);
    assert!(traj.max_constraint_residual() < 1e-10);
    assert!(traj.max_integral_residual() < 1e-10);
    assert!(traj.max_orthogonality_error() < 1e-12);
}

/// Angular momentum about the contact point, `Q J ω + m r e_z × ċ` (spatial).
fn contact_momentum(sys: &HandSphere, s: &State) -> Vector3<f64> {
    let q = so3::from_row_slice(&s.q);
    let jw = Vector3::new(sys.j[0] * s.v[0], sys.j[1] * s.v[1], sys.j[2] * s.v[2]);
    q * jw + Vector3::new(-s.v[4], s.v[3], 0.0) * (sys.m * sys.r)
}

#[test]
fn zero_gains_conserve_energy_and_contact_momentum_and_stay_on_so3() {
    let sys = HandSphere::new(0.0, 0.0, 0.0);
    let mut x0 = sphere_start(&sys);
    x0.v = sys.rolling_velocity(&x0.q, [1.3, -0.7, 2.1]);
    let traj = simulate(
        &sys,
        &x0,
        &SimOptions::new(10.0)
            .with_method(Method::Lie4)
            .with_dt(1e-4)
            .with_samples(101),
    )
    .unwrap();
    assert_eq!(traj.stats.steps, 100_000);
    let e0 = traj.samples[0].kinetic_energy;
    let l0 = contact_momentum(&sys, &traj.samples[0].state);
    let de = traj
        .samples
        .iter()
        .map(|s| (s.kinetic_energy - e0).abs() / e0)
        .fold(0.0, f64::max);
    let dl = traj
        .samples
        .iter()
        .map(|s| (contact_momentum(&sys, &s.state) - l0).norm() / l0.norm())
        .fold(0.0, f64::max);
    let end = traj.last();
    eprintln!(
        "energy drift {de:.2e}, contact momentum drift {dl:.2e}, |QᵀQ − I| after 1e5 steps {:.2e}, |A v| {:.2e}",
        end.orthogonality_error,
        traj.max_constraint_residual()
    );
    assert!(de < 1e-9);
    assert!(dl < 1e-9);
    assert!(end.orthogonality_error < 1e-12);
    assert!(traj.max_constraint_residual() < 1e-10);
    // The ball did move.
    assert!(norm(&[end.state.q[9] - x0.q[9], end.state.q[10] - x0.q[10]]) > 0.1);
}

#[test]
fn rk4_and_dopri5_drift_off_so3_lie4_does_not() {
    let sys = HandSphere::default();
    let x0 = sphere_start(&sys);
    let orth = |m: Method| {
        let o = SimOptions::new(10.0)
            .with_method(m)
            .with_dt(2e-2)
            .with_tolerances(1e-6, 1e-8);
        simulate(&sys, &x0, &o).unwrap().max_orthogonality_error()
    };
    let (rk, dp, lie) = (orth(Method::Rk4), orth(Method::Dopri5), orth(Method::Lie4));
    eprintln!("|QᵀQ − I|: rk4 {rk:.1e}, dopri5 {dp:.1e}, lie4 {lie:.1e}");
    assert!(lie < 1e-13 && rk > 1e-10 && dp > 1e-10);
}

#[test]
fn rhs_keeps_the_constraint_to_first_order() {
    // d/dt (A v) = 0: compare A v before and after a tiny CF4 step from admissible states.
    let sys = HandSphere::default();
    let mut x0 = sphere_start(&sys);
    x0.v = sys.rolling_velocity(&x0.q, [0.4, 1.0, -0.8]);
    x0.z = sys.rolling_velocity(&x0.q, [-0.3, 0.2, 0.5]);
    let h = 1e-3;
    let traj = simulate(
        &sys,
        &x0,
        &SimOptions::new(h).with_method(Method::Lie4).with_dt(h),
    )
    .unwrap();
    assert!(traj.last().constraint_residual < 1e-15);
    assert!(traj.last().integral_residual < 1e-15);
    assert!(traj.samples[0].control_norm > 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn christoffel_contraction(a in prop::array::uniform3(-2.0..2.0f64), b in prop::array::uniform3(-2.0..2.0f64)) {
        let j = Vector3::new(0.02, 0.025, 0.03);
        let (v, w) = (Vector3::from(a), Vector3::from(b));
        // Euler's term on the diagonal.
        prop_assert!((christoffel_so3(&j, &v, &v) - v.cross(&j.component_mul(&v))).norm() < 1e-15);
        // Torsion-free: Γ(v, w) − Γ(w, v) = G [v, w] = J (v × w).
        let skew = christoffel_so3(&j, &v, &w) - christoffel_so3(&j, &w, &v);
        prop_assert!((skew - j.component_mul(&v.cross(&w))).norm() < 1e-15);
        // Metric-compatible: ⟨Γ(v, w), w⟩ = 0 for constant J (d/dt ½⟨w, w⟩ = ⟨G∇_v w, w⟩ = ⟨Gẇ, w⟩).
        prop_assert!(christoffel_so3(&j, &v, &w).dot(&w).abs() < 1e-15);
    }
}
