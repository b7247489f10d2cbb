//! Clear errors instead of NaNs.

mod common;

use common::{Toy, unicycle_start};
use nhpid_runtime::reference::{HandSphere, HandUnicycle};
use nhpid_runtime::{
    LyapunovConstants, Method, Observation, SimError, SimOptions, State, System, SystemError,
    simulate,
};

#[test]
fn non_admissible_initial_velocity_is_refused() {
    let sys = HandUnicycle::default();
    let mut x0 = unicycle_start(&sys);
    x0.v = vec![0.0, 1.0, 0.0]; // sideways: a·v = −cos 0.6
    let err = simulate(&sys, &x0, &SimOptions::new(1.0)).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            SimError::NotAdmissible {
                what: "velocity v₀",
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("8.253e-1"), "{msg}"); // cos 0.6 = 0.8253…
    assert!(msg.contains("velocity"), "{msg}");
}

#[test]
fn non_admissible_integral_error_is_refused() {
    let sys = HandSphere::default();
    let mut x0 = common::sphere_start(&sys);
    x0.z = vec![0.0, 0.0, 0.0, 1.0, 0.0];
    let err = simulate(&sys, &x0, &SimOptions::new(1.0)).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::NotAdmissible {
                what: "integral error z₀",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn admissible_spin_is_accepted() {
    let sys = HandSphere::default();
    let mut x0 = common::sphere_start(&sys);
    x0.v = sys.rolling_velocity(&x0.q, [3.0, -2.0, 1.0]);
    assert!(simulate(&sys, &x0, &SimOptions::new(0.1)).is_ok());
}

/// `v̇ = v²`, `v(0) = 1`: `v = 1/(1 − t)` blows up at `t = 1`.
fn blow_up() -> (Toy, State) {
    let sys = Toy::scalar(|_q, v, a| a[0] = v[0] * v[0]);
    let x0 = State::try_new(sys.layout(), vec![0.0], vec![1.0], vec![0.0]).unwrap();
    (sys, x0)
}

fn time_of(err: &SimError) -> f64 {
    match err {
        SimError::NonFinite { t, .. }
        | SimError::StepSizeUnderflow { t, .. }
        | SimError::MaxSteps { t, .. }
        | SimError::System { t, .. } => *t,
        other => panic!("not a run-time error: {other}"),
    }
}

#[test]
fn blow_up_is_an_error_near_the_singularity() {
    let (sys, x0) = blow_up();
    for method in [Method::Dopri5, Method::Rk4, Method::Lie4] {
        let err = simulate(
            &sys,
            &x0,
            &SimOptions::new(2.0).with_method(method).with_dt(1e-3),
        )
        .unwrap_err();
        let msg = err.to_string();
        let t = time_of(&err);
        // The adaptive method stops short of t = 1; a fixed step may overshoot it by a few steps.
        assert!((0.9..=1.01).contains(&t), "{method:?}: {msg}");
        assert!(
            msg.contains(&format!("t = {t}")) && msg.contains("v=["),
            "{method:?}: {msg}"
        );
        eprintln!("{method:?}: {msg}");
    }
}

#[test]
fn step_budget_is_enforced() {
    let sys = HandUnicycle::default();
    let err = simulate(
        &sys,
        &unicycle_start(&sys),
        &SimOptions::new(10.0).with_max_steps(50),
    )
    .unwrap_err();
    assert!(
        matches!(err, SimError::MaxSteps { max_steps: 50, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("maximum number of steps (50)"));
}

/// A system whose KKT matrix is singular everywhere.
struct Broken(Toy);

impl System for Broken {
    fn layout(&self) -> &nhpid_runtime::Layout {
        self.0.layout()
    }
    fn params(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
    fn set_param(&mut self, n: &str, v: f64) -> Result<(), SystemError> {
        self.0.set_param(n, v)
    }
    fn disturbance(&self) -> Vec<f64> {
        vec![0.0]
    }
    fn set_disturbance(&mut self, _: usize, _: f64) {}
    fn rhs(
        &self,
        _: &[f64],
        _: &[f64],
        _: &[f64],
        _: &mut [f64],
        _: &mut [f64],
    ) -> Result<(), SystemError> {
        Err(SystemError::Singular { what: "KKT" })
    }
    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
        self.0.observe(q, v, z)
    }
    fn lyapunov(
        &self,
        _: &[f64],
        _: &[f64],
        _: &[f64],
        _: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        Ok(f64::NAN)
    }
    fn constraint_apply(&self, _: &[f64], _: &[f64], _: &mut [f64]) {}
}

#[test]
fn system_errors_carry_time_and_state() {
    let sys = Broken(Toy::scalar(|_, _, _| {}));
    let x0 = State::try_new(sys.layout(), vec![0.5], vec![0.0], vec![0.0]).unwrap();
    for method in [Method::Dopri5, Method::Lie4] {
        let err = simulate(&sys, &x0, &SimOptions::new(1.0).with_method(method)).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(
                err,
                SimError::System {
                    source: SystemError::Singular { .. },
                    ..
                }
            ),
            "{msg}"
        );
        assert!(
            msg.contains("singular KKT") && msg.contains("t = 0") && msg.contains("q=[0.5]"),
            "{msg}"
        );
    }
}

#[test]
fn non_finite_diagnostics_are_errors() {
    let sys = Broken(Toy::scalar(|_, _, _| {}));
    let x0 = State::try_new(sys.layout(), vec![0.5], vec![0.0], vec![0.0]).unwrap();
    let c = LyapunovConstants {
        alpha: 0.0,
        beta: 0.0,
        gamma: 0.0,
        sigma: 0.0,
    };
    let err = simulate(&sys, &x0, &SimOptions::new(1.0).with_lyapunov(c)).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::NonFinite {
                what: "Lyapunov function W",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn invalid_input_is_explained() {
    let sys = HandUnicycle::default();
    let x0 = unicycle_start(&sys);
    let cases: Vec<(SimOptions, State, &str)> = vec![
        (
            SimOptions::new(1.0),
            State {
                q: vec![0.0; 2],
                ..x0.clone()
            },
            "lengths",
        ),
        (SimOptions::new(-1.0), x0.clone(), "t_end"),
        (
            SimOptions::new(1.0).with_at(vec![0.5, 0.2]),
            x0.clone(),
            "report times",
        ),
        (
            SimOptions::new(1.0).with_at(vec![0.5, 2.0]),
            x0.clone(),
            "report times",
        ),
        (SimOptions::new(1.0).with_dt(0.0), x0.clone(), "dt"),
        (
            SimOptions::new(1.0).with_tolerances(0.0, 1e-9),
            x0.clone(),
            "tolerances",
        ),
        (
            SimOptions::new(1.0),
            State {
                q: vec![f64::NAN, 0.0, 0.0],
                ..x0.clone()
            },
            "not finite",
        ),
    ];
    for (opts, state, needle) in cases {
        let err = simulate(&sys, &state, &opts).unwrap_err();
        assert!(
            matches!(err, SimError::Invalid(_)) && err.to_string().contains(needle),
            "{err}"
        );
    }
}

#[test]
fn progress_is_reported_at_every_report_time() {
    let sys = HandUnicycle::default();
    let seen = std::cell::RefCell::new(Vec::new());
    let cb = |t: f64| seen.borrow_mut().push(t);
    let traj = simulate(
        &sys,
        &unicycle_start(&sys),
        &SimOptions::new(2.0).with_samples(5).with_progress(&cb),
    )
    .unwrap();
    assert_eq!(
        *seen.borrow(),
        traj.samples.iter().map(|s| s.t).collect::<Vec<_>>()
    );
    assert_eq!(*seen.borrow(), vec![0.0, 0.5, 1.0, 1.5, 2.0]);
}
