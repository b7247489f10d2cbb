//! Toy systems and helpers shared by the integration tests.
#![allow(dead_code)]

use nhpid_runtime::reference::{HandSphere, HandUnicycle};
use nhpid_runtime::{
    FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, State, System, SystemError,
    so3,
};

/// A system with no constraints and a hand-given `v̇ = f(q, v)`, `ż = 0`.
pub struct Toy {
    pub layout: Layout,
    pub f: fn(&[f64], &[f64], &mut [f64]),
}

impl Toy {
    pub fn scalar(f: fn(&[f64], &[f64], &mut [f64])) -> Self {
        let layout = Layout::new(
            vec![FactorLayout {
                name: "x".into(),
                kind: FactorKind::R,
                velocities: vec!["xdot".into()],
            }],
            0,
        );
        Toy { layout, f }
    }

    pub fn rotation(f: fn(&[f64], &[f64], &mut [f64])) -> Self {
        let layout = Layout::new(
            vec![FactorLayout {
                name: "Q".into(),
                kind: FactorKind::SO3,
                velocities: vec!["w0".into(), "w1".into(), "w2".into()],
            }],
            0,
        );
        Toy { layout, f }
    }
}

impl System for Toy {
    fn layout(&self) -> &Layout {
        &self.layout
    }
    fn params(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
    fn set_param(&mut self, name: &str, _: f64) -> Result<(), SystemError> {
        Err(SystemError::UnknownParam {
            name: name.into(),
            known: String::new(),
        })
    }
    fn disturbance(&self) -> Vec<f64> {
        vec![0.0; self.layout.dim()]
    }
    fn set_disturbance(&mut self, _: usize, _: f64) {}
    fn rhs(
        &self,
        q: &[f64],
        v: &[f64],
        _z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        (self.f)(q, v, v_dot);
        z_dot.fill(0.0);
        Ok(())
    }
    fn observe(&self, _q: &[f64], v: &[f64], _z: &[f64]) -> Result<Observation, SystemError> {
        Ok(Observation {
            morse: 0.0,
            kinetic_energy: 0.5 * v.iter().map(|x| x * x).sum::<f64>(),
            control: vec![0.0; v.len()],
            constraint_residual: 0.0,
            integral_residual: 0.0,
        })
    }
    fn lyapunov(
        &self,
        _: &[f64],
        _: &[f64],
        _: &[f64],
        _: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        Ok(0.0)
    }
    fn constraint_apply(&self, _: &[f64], _: &[f64], _: &mut [f64]) {}
}

/// The paper's initial condition: `x = 1, y = −0.1, θ = 0.6`, at rest.
pub fn unicycle_start(sys: &HandUnicycle) -> State {
    let l = sys.layout();
    State::zeros(l)
        .with_scalar(l, "x", 1.0)
        .and_then(|s| s.with_scalar(l, "y", -0.1))
        .and_then(|s| s.with_scalar(l, "theta", 0.6))
        .unwrap()
}

/// `Q = rotvec(0.4, −0.3, 0.5)`, `x = 0.6`, `y = −0.4`, at rest.
pub fn sphere_start(sys: &HandSphere) -> State {
    let l = sys.layout();
    State::zeros(l)
        .with_rotation(l, "Q", &so3::rotvec(0.4, -0.3, 0.5))
        .and_then(|s| s.with_scalar(l, "x", 0.6))
        .and_then(|s| s.with_scalar(l, "y", -0.4))
        .unwrap()
}

pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|a| a * a).sum::<f64>().sqrt()
}
