//! Measured convergence orders and tolerance control of the integrators.

mod common;

use common::{Toy, norm};
use nalgebra::{Matrix3, Vector3};
use nhpid_runtime::reference::HandSphere;
use nhpid_runtime::{Method, SimOptions, State, System, simulate, so3};

/// The harmonic oscillator `ẍ = −x`, `x(0) = 1`, `ẋ(0) = 0`: `x = cos t`.
fn oscillator() -> Toy {
    Toy::scalar(|q, _v, a| a[0] = -q[0])
}

fn oscillator_error(method: Method, dt: f64) -> f64 {
    let sys = oscillator();
    let x0 = State::try_new(sys.layout(), vec![1.0], vec![0.0], vec![0.0]).unwrap();
    let t = 10.0;
    let opts = SimOptions::new(t)
        .with_at(vec![t])
        .with_method(method)
        .with_dt(dt);
    let s = simulate(&sys, &x0, &opts).unwrap();
    let st = &s.last().state;
    ((st.q[0] - t.cos()).powi(2) + (st.v[0] + t.sin()).powi(2)).sqrt()
}

#[track_caller]
fn assert_order_four(errors: &[f64]) {
    eprintln!("errors {errors:?}");
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} (errors {errors:?})"
        );
    }
}

#[test]
fn rk4_and_lie4_are_fourth_order_on_the_oscillator() {
    for method in [Method::Rk4, Method::Lie4] {
        let e: Vec<f64> = [0.1, 0.05, 0.025]
            .iter()
            .map(|&h| oscillator_error(method, h))
            .collect();
        assert_order_four(&e);
    }
}

/// `Q̇ = Q·hat(ω)`, `ω̇ = c × ω`: `ω(t) = exp(t·hat(c)) ω₀` and
/// `Q(t) = Q₀ exp(t·hat(ω₀ + c)) exp(−t·hat(c))` (substitute to check).
const C: [f64; 3] = [0.3, -1.1, 0.7];

fn precession() -> Toy {
    Toy::rotation(|_q, v, a| {
        let w = Vector3::from(C).cross(&Vector3::new(v[0], v[1], v[2]));
        a.copy_from_slice(w.as_slice());
    })
}

fn precession_exact(q0: &Matrix3<f64>, w0: &Vector3<f64>, t: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let c = Vector3::from(C);
    (
        q0 * so3::exp(&((w0 + c) * t)) * so3::exp(&(-c * t)),
        so3::exp(&(c * t)) * w0,
    )
}

fn precession_run(method: Method, dt: f64) -> (f64, f64) {
    let sys = precession();
    let q0 = so3::rotvec(0.2, 0.5, -0.4);
    let w0 = Vector3::new(1.5, -0.5, 2.0);
    let l = sys.layout();
    let x0 = State::zeros(l)
        .with_rotation(l, "Q", &q0)
        .unwrap()
        .with_velocity(w0.as_slice())
        .unwrap();
    let t = 4.0;
    let traj = simulate(
        &sys,
        &x0,
        &SimOptions::new(t)
            .with_at(vec![t])
            .with_method(method)
            .with_dt(dt),
    )
    .unwrap();
    let st = &traj.last().state;
    let (qe, we) = precession_exact(&q0, &w0, t);
    let q = so3::from_row_slice(&st.q);
    let err = ((q - qe).norm_squared()
        + (Vector3::new(st.v[0], st.v[1], st.v[2]) - we).norm_squared())
    .sqrt();
    (err, traj.last().orthogonality_error)
}

#[test]
fn lie4_is_fourth_order_on_so3_and_stays_on_the_group() {
    let runs: Vec<(f64, f64)> = [0.04, 0.02, 0.01]
        .iter()
        .map(|&h| precession_run(Method::Lie4, h))
        .collect();
    assert_order_four(&runs.iter().map(|r| r.0).collect::<Vec<_>>());
    for (_, orth) in runs {
        assert!(orth < 1e-14, "Lie4 left SO(3): {orth}");
    }
}

#[test]
fn rk4_is_fourth_order_on_so3_but_drifts_off_the_group() {
    let runs: Vec<(f64, f64)> = [0.04, 0.02, 0.01]
        .iter()
        .map(|&h| precession_run(Method::Rk4, h))
        .collect();
    assert_order_four(&runs.iter().map(|r| r.0).collect::<Vec<_>>());
    // The drift is a truncation error: it shrinks with the step but is far above round-off.
    assert!(
        runs[0].1 > 1e-9,
        "expected visible drift, got {}",
        runs[0].1
    );
    assert!(runs[2].1 < runs[0].1 / 8.0);
}

#[test]
fn lie4_order_on_the_closed_loop_sphere() {
    // Richardson: successive differences shrink by 2⁴ when the step halves.
    let sys = HandSphere::default();
    let x0 = common::sphere_start(&sys);
    let end = |dt: f64| {
        let t = simulate(
            &sys,
            &x0,
            &SimOptions::new(2.0)
                .with_at(vec![2.0])
                .with_method(Method::Lie4)
                .with_dt(dt),
        )
        .unwrap();
        let s = &t.last().state;
        [&s.q[..], &s.v, &s.z].concat()
    };
    let ys: Vec<Vec<f64>> = [0.1, 0.05, 0.025, 0.0125].iter().map(|&h| end(h)).collect();
    let diffs: Vec<f64> = ys
        .windows(2)
        .map(|w| {
            norm(
                &w[0]
                    .iter()
                    .zip(&w[1])
                    .map(|(a, b)| a - b)
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    assert_order_four(&diffs);
}

#[test]
fn dopri5_meets_its_tolerance_on_the_oscillator() {
    let sys = oscillator();
    let x0 = State::try_new(sys.layout(), vec![1.0], vec![0.0], vec![0.0]).unwrap();
    for rtol in [1e-6, 1e-9, 1e-12] {
        let opts = SimOptions::new(20.0)
            .with_tolerances(rtol, rtol * 1e-2)
            .with_samples(401);
        let traj = simulate(&sys, &x0, &opts).unwrap();
        // Global error over ~3 periods: a small multiple of the local tolerance, at every report
        // time (dense output included).
        let worst = traj
            .samples
            .iter()
            .map(|s| {
                (s.state.q[0] - s.t.cos())
                    .abs()
                    .max((s.state.v[0] + s.t.sin()).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst < 50.0 * rtol, "rtol {rtol}: worst error {worst}");
        assert!(traj.stats.steps > 0 && traj.stats.rhs_evals >= 6 * traj.stats.steps);
    }
}

#[test]
fn dopri5_tighter_tolerance_takes_more_steps() {
    let sys = oscillator();
    let x0 = State::try_new(sys.layout(), vec![1.0], vec![0.0], vec![0.0]).unwrap();
    let steps = |rtol: f64| {
        simulate(
            &sys,
            &x0,
            &SimOptions::new(20.0).with_tolerances(rtol, 1e-14),
        )
        .unwrap()
        .stats
        .steps
    };
    let (a, b) = (steps(1e-6), steps(1e-11));
    // Fifth order: 10⁵ in tolerance is about 10× in steps.
    assert!(b as f64 > 6.0 * a as f64, "{a} vs {b}");
}

#[test]
fn fixed_steps_land_on_report_times() {
    let sys = oscillator();
    let x0 = State::try_new(sys.layout(), vec![1.0], vec![0.0], vec![0.0]).unwrap();
    let at = vec![0.0, 0.013, 0.5, 1.0, 2.7];
    let traj = simulate(
        &sys,
        &x0,
        &SimOptions::new(3.0)
            .with_at(at.clone())
            .with_method(Method::Rk4)
            .with_dt(0.01),
    )
    .unwrap();
    let ts: Vec<f64> = traj.samples.iter().map(|s| s.t).collect();
    assert_eq!(ts, at);
    for s in &traj.samples {
        assert!((s.state.q[0] - s.t.cos()).abs() < 1e-9);
    }
}
