use crate::system::{
    FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, System, SystemError,
};

/// The paper's two-wheeled mobile robot (unicycle), hand-written.
///
/// `q = (x, y, θ) ∈ R × R × S1`, frame `(ẋ, ẏ, θ̇)`, metric `G = diag(m, m, J)`, one constraint
/// `sin θ ẋ − cos θ ẏ = 0`, Morse function `V = ½(x² + y²) + (1 − cos θ)` with
/// `dV = (x, y, sin θ)`, PID law `γ = −k_p P_{D*} dV − k_d G v − k_i G z`.
///
/// With `a = (s, −c, 0)` (`s = sin θ`, `c = cos θ`) and `ȧ = θ̇ (c, s, 0)`, the Christoffel symbols
/// vanish and the Schur complement `a·G⁻¹a = 1/m` gives, for `u = G⁻¹(γ + d)`,
///
/// ```text
/// v̇ = u − a (ȧ·v + a·u),          ż = w − a (ȧ·z + a·w),   w = G⁻¹ dV,
/// ```
///
/// which for `m = J = 1` and `a·v = 0` is the paper's `v̇ = γ − P_{D*⊥}γ − (∇_v P_{D*⊥}) v` with
/// `∇_v P_{D*⊥} = θ̇ [[2sc, s²−c², 0], [s²−c², −2sc, 0], [0, 0, 0]]`. About 30 flops per call.
///
/// Defaults: `m = J = 1`, `k_p = 20`, `k_d = 2`, `k_i = 0.5`, no disturbance.
#[derive(Clone, Debug, PartialEq)]
pub struct HandUnicycle {
    /// The mass.
    pub m: f64,
    /// The moment of inertia about the vertical axis.
    pub j: f64,
    /// The proportional gain.
    pub kp: f64,
    /// The derivative gain.
    pub kd: f64,
    /// The integral gain.
    pub ki: f64,
    /// The constant disturbance covector, frame components `(x, y, θ)`.
    pub disturbance: [f64; 3],
    layout: Layout,
}

const PARAMS: [&str; 5] = ["m", "J", "kp", "kd", "ki"];

impl Default for HandUnicycle {
    fn default() -> Self {
        Self::new(20.0, 2.0, 0.5)
    }
}

impl HandUnicycle {
    /// Unit mass and inertia, the given gains.
    pub fn new(kp: f64, kd: f64, ki: f64) -> Self {
        let f = |name: &str, kind, vel: &str| FactorLayout {
            name: name.into(),
            kind,
            velocities: vec![vel.into()],
        };
        let layout = Layout::new(
            vec![
                f("x", FactorKind::R, "xdot"),
                f("y", FactorKind::R, "ydot"),
                f("theta", FactorKind::S1, "thetadot"),
            ],
            1,
        );
        HandUnicycle {
            m: 1.0,
            j: 1.0,
            kp,
            kd,
            ki,
            disturbance: [0.0; 3],
            layout,
        }
    }

    /// `P_{D*} dV` (independent of `m`, `J`: the metric is isotropic in the plane).
    fn projected_dv(&self, q: &[f64]) -> [f64; 3] {
        let (s, c) = q[2].sin_cos();
        let ad = s * q[0] - c * q[1];
        [q[0] - s * ad, q[1] + c * ad, s]
    }
}

impl System for HandUnicycle {
    fn name(&self) -> &str {
        "unicycle"
    }

    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn params(&self) -> Vec<(String, f64)> {
        let v = [self.m, self.j, self.kp, self.kd, self.ki];
        PARAMS
            .iter()
            .zip(v)
            .map(|(n, v)| (n.to_string(), v))
            .collect()
    }

    fn set_param(&mut self, name: &str, value: f64) -> Result<(), SystemError> {
        let slot = match name {
            "m" => &mut self.m,
            "J" => &mut self.j,
            "kp" => &mut self.kp,
            "kd" => &mut self.kd,
            "ki" => &mut self.ki,
            _ => return Err(super::unknown(name, &PARAMS)),
        };
        *slot = value;
        Ok(())
    }

    fn disturbance(&self) -> Vec<f64> {
        self.disturbance.to_vec()
    }

    fn set_disturbance(&mut self, frame_index: usize, value: f64) {
        self.disturbance[frame_index] = value;
    }

    #[inline]
    fn rhs(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        v_dot: &mut [f64],
        z_dot: &mut [f64],
    ) -> Result<(), SystemError> {
        let (s, c) = q[2].sin_cos();
        let (im, ij) = (1.0 / self.m, 1.0 / self.j);
        let w = v[2];
        let (kd, ki, kp, d) = (self.kd, self.ki, self.kp, &self.disturbance);
        // u = G⁻¹(−k_p dV + d) − k_d v − k_i z (the D*⊥ part of dV is absorbed by λ).
        let u0 = im * (d[0] - kp * q[0]) - kd * v[0] - ki * z[0];
        let u1 = im * (d[1] - kp * q[1]) - kd * v[1] - ki * z[1];
        let u2 = ij * (d[2] - kp * s) - kd * v[2] - ki * z[2];
        let lam = w * (c * v[0] + s * v[1]) + s * u0 - c * u1;
        v_dot[0] = u0 - s * lam;
        v_dot[1] = u1 + c * lam;
        v_dot[2] = u2;
        let (w0, w1) = (im * q[0], im * q[1]);
        let mu = w * (c * z[0] + s * z[1]) + s * w0 - c * w1;
        z_dot[0] = w0 - s * mu;
        z_dot[1] = w1 + c * mu;
        z_dot[2] = ij * s;
        if !lam.is_finite() || !mu.is_finite() {
            return Err(SystemError::NonFinite {
                what: "constraint multiplier",
            });
        }
        Ok(())
    }

    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
        let (s, c) = q[2].sin_cos();
        let p = self.projected_dv(q);
        let g = [self.m, self.m, self.j];
        let control = (0..3).map(|i| -self.kp * p[i] - g[i] * (self.kd * v[i] + self.ki * z[i]));
        Ok(Observation {
            morse: 0.5 * (q[0] * q[0] + q[1] * q[1]) + (1.0 - c),
            kinetic_energy: 0.5 * (0..3).map(|i| g[i] * v[i] * v[i]).sum::<f64>(),
            control: control.collect(),
            constraint_residual: (s * v[0] - c * v[1]).abs(),
            integral_residual: (s * z[0] - c * z[1]).abs(),
        })
    }

    fn lyapunov(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        k: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        let g = [self.m, self.m, self.j];
        let p = self.projected_dv(q);
        // P_D grad V = G⁻¹ P_{D*} dV, so ⟨P_D grad V, w⟩ = P_{D*}dV · w.
        let ip = |a: &[f64], b: &[f64]| (0..3).map(|i| g[i] * a[i] * b[i]).sum::<f64>();
        let pv = |w: &[f64]| (0..3).map(|i| p[i] * w[i]).sum::<f64>();
        let morse = 0.5 * (q[0] * q[0] + q[1] * q[1]) + (1.0 - q[2].cos());
        Ok(self.kp * morse
            + 0.5 * ip(v, v)
            + 0.5 * k.gamma * ip(z, z)
            + k.alpha * pv(v)
            + k.beta * ip(z, v)
            + k.sigma * pv(z))
    }

    fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
        let (s, c) = q[2].sin_cos();
        out[0] = s * w[0] - c * w[1];
    }
}
