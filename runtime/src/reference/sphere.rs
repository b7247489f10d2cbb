use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use crate::so3;
use crate::system::{
    FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, System, SystemError,
};

/// The spherical robot: a ball of radius `r` rolling without slipping on a plane, hand-written.
///
/// `q = (Q, x, y) ∈ SO3 × R × R`, frame `(ω₀, ω₁, ω₂, ẋ, ẏ)` (body rates, centre velocity),
/// metric `G = diag(J₀, J₁, J₂, m, m)`, constraints `ẋ − r Q[1,·]·ω = 0`, `ẏ + r Q[0,·]·ω = 0`
/// (the spatial rate `Qω` rolls the centre with `r (w_y, −w_x)`), Morse function
/// `V = ½ k_x (x² + y²)` (blind to the orientation), PID law
/// `γ = −k_p P_{D*} dV − k_d G v − k_i G z`.
///
/// Plant `G v̇ + Γ(v, v) = γ + Aᵀλ` with `A v̇ + (X_v A) v = 0`, integral error
/// `G ż + Γ(v, z) = P_{D*} dV + Aᵀμ` with `A ż + (X_v A) z = 0`, both solved through the 2×2
/// Schur complement `A G⁻¹ Aᵀ`. Here `(X_v A) w = r (−Q[1,·]·(ω × w_ω), Q[0,·]·(ω × w_ω))`
/// (from `Q̇ = Q·hat(ω)`), and the Koszul formula with `c^l_ij = ε_ijl` and a constant metric
/// gives the lowered Christoffel contraction on the rotation block
///
/// ```text
/// Σ_ij Γ_ijk v_i w_j = ½ (J(v × w) + v × Jw − Jv × w),
/// ```
///
/// whose diagonal `Γ(v, v) = ω × Jω` is Euler's term and whose skew part `½ J(v × w)` makes
/// `Γ(v, w) − Γ(w, v) = G[v, w]` (torsion-free). It is *not* symmetric in `(v, w)`; its symmetric
/// part is `½ (v × Jw + w × Jv)`.
///
/// Defaults: `J = (0.02, 0.025, 0.03)`, `m = 1.5`, `r = 0.1`, `k_x = 1`, `k_p = 4`, `k_d = 2`,
/// `k_i = 0.3`, no disturbance.
#[derive(Clone, Debug, PartialEq)]
pub struct HandSphere {
    /// The principal moments of inertia `J₀, J₁, J₂` (body frame).
    pub j: [f64; 3],
    /// The mass.
    pub m: f64,
    /// The radius.
    pub r: f64,
    /// The Morse function's weight `k_x`.
    pub kx: f64,
    /// The proportional gain.
    pub kp: f64,
    /// The derivative gain.
    pub kd: f64,
    /// The integral gain.
    pub ki: f64,
    /// The constant disturbance covector, frame components `(ω₀, ω₁, ω₂, ẋ, ẏ)`.
    pub disturbance: [f64; 5],
    layout: Layout,
}

const PARAMS: [&str; 9] = ["J0", "J1", "J2", "m", "r", "kx", "kp", "kd", "ki"];

impl Default for HandSphere {
    fn default() -> Self {
        Self::new(4.0, 2.0, 0.3)
    }
}

/// The rotation block of the lowered Christoffel contraction `Σ Γ_ijk v_i w_j` for a constant
/// diagonal inertia `j` (see [`HandSphere`]).
///
/// ```
/// use nhpid_runtime::reference::christoffel_so3;
/// use nalgebra::Vector3;
/// let j = Vector3::new(1.0, 2.0, 3.0);
/// let w = Vector3::new(0.3, -0.2, 0.7);
/// approx::assert_relative_eq!(christoffel_so3(&j, &w, &w), w.cross(&j.component_mul(&w)));
/// ```
pub fn christoffel_so3(j: &Vector3<f64>, v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    (j.component_mul(&v.cross(w)) + v.cross(&j.component_mul(w)) - j.component_mul(v).cross(w))
        * 0.5
}

impl HandSphere {
    /// The default body and the given gains.
    pub fn new(kp: f64, kd: f64, ki: f64) -> Self {
        let layout = Layout::new(
            vec![
                FactorLayout {
                    name: "Q".into(),
                    kind: FactorKind::SO3,
                    velocities: vec!["omega0".into(), "omega1".into(), "omega2".into()],
                },
                FactorLayout {
                    name: "x".into(),
                    kind: FactorKind::R,
                    velocities: vec!["xdot".into()],
                },
                FactorLayout {
                    name: "y".into(),
                    kind: FactorKind::R,
                    velocities: vec!["ydot".into()],
                },
            ],
            2,
        );
        HandSphere {
            j: [0.02, 0.025, 0.03],
            m: 1.5,
            r: 0.1,
            kx: 1.0,
            kp,
            kd,
            ki,
            disturbance: [0.0; 5],
            layout,
        }
    }

    /// An admissible velocity for body rates `omega` at configuration `q` (rolling centre).
    pub fn rolling_velocity(&self, q: &[f64], omega: [f64; 3]) -> Vec<f64> {
        let qm = so3::from_row_slice(q);
        let w = Vector3::from(omega);
        let spatial = qm * w;
        vec![
            omega[0],
            omega[1],
            omega[2],
            self.r * spatial[1],
            -self.r * spatial[0],
        ]
    }

    fn jv(&self) -> Vector3<f64> {
        Vector3::from(self.j)
    }

    /// The inverse of the Schur complement `S = A G⁻¹ Aᵀ` (rows of `A` from `Q[1,·]`, `Q[0,·]`),
    /// given `ij = J⁻¹` and `im = 1/m`.
    fn schur_inverse(
        &self,
        qm: &Matrix3<f64>,
        ij: &Vector3<f64>,
        im: f64,
    ) -> Result<Matrix2<f64>, SystemError> {
        let (r0, r1) = (qm.row(0).transpose(), qm.row(1).transpose());
        let r2 = self.r * self.r;
        let (a0, a1) = (r0.component_mul(ij), r1.component_mul(ij));
        let s00 = r2 * a1.dot(&r1) + im;
        let s01 = -r2 * a1.dot(&r0);
        let s11 = r2 * a0.dot(&r0) + im;
        let det = s00 * s11 - s01 * s01;
        if !(det > 0.0 && det.is_finite()) {
            return Err(SystemError::Singular {
                what: "KKT (Schur complement A G⁻¹ Aᵀ)",
            });
        }
        let id = 1.0 / det;
        Ok(Matrix2::new(s11 * id, -s01 * id, -s01 * id, s00 * id))
    }

    /// `(J⁻¹, 1/m)`.
    fn inverse_metric(&self) -> (Vector3<f64>, f64) {
        (
            Vector3::new(1.0 / self.j[0], 1.0 / self.j[1], 1.0 / self.j[2]),
            1.0 / self.m,
        )
    }

    /// `A w` for `w = (w_ω, w_x, w_y)`.
    fn apply_a(&self, qm: &Matrix3<f64>, w: &Vector3<f64>, wx: f64, wy: f64) -> Vector2<f64> {
        Vector2::new(
            wx - self.r * qm.row(1).dot(&w.transpose()),
            wy + self.r * qm.row(0).dot(&w.transpose()),
        )
    }

    /// Solve `G ẇ = f + Aᵀλ`, `A ẇ = b` for `ẇ` (given `f` split as rotation/plane parts).
    #[allow(clippy::too_many_arguments)]
    fn constrained(
        &self,
        qm: &Matrix3<f64>,
        (ij, im): (&Vector3<f64>, f64),
        sinv: &Matrix2<f64>,
        f_rot: Vector3<f64>,
        f_xy: Vector2<f64>,
        b: Vector2<f64>,
        out: &mut [f64],
    ) -> Vector2<f64> {
        let ur = f_rot.component_mul(ij);
        let uxy = f_xy * im;
        let lam = sinv * (b - self.apply_a(qm, &ur, uxy[0], uxy[1]));
        // Aᵀλ: rotation part r(−λ₀ Q[1,·] + λ₁ Q[0,·]), plane part λ.
        let at_rot = (qm.row(0).transpose() * lam[1] - qm.row(1).transpose() * lam[0]) * self.r;
        let wr = ur + at_rot.component_mul(ij);
        out[0] = wr[0];
        out[1] = wr[1];
        out[2] = wr[2];
        out[3] = uxy[0] + lam[0] * im;
        out[4] = uxy[1] + lam[1] * im;
        lam
    }

    /// `P_{D*} dV` and `P_D grad V` (frame components).
    fn projections(&self, q: &[f64]) -> Result<([f64; 5], [f64; 5]), SystemError> {
        let qm = so3::from_row_slice(q);
        let (ij, im) = self.inverse_metric();
        let sinv = self.schur_inverse(&qm, &ij, im)?;
        let dv = Vector2::new(self.kx * q[9], self.kx * q[10]);
        let mut u = [0.0; 5];
        self.constrained(
            &qm,
            (&ij, im),
            &sinv,
            Vector3::zeros(),
            dv,
            Vector2::zeros(),
            &mut u,
        );
        // P_{D*} dV = G u.
        let g = self.metric();
        let p: [f64; 5] = std::array::from_fn(|i| g[i] * u[i]);
        Ok((p, u))
    }

    fn metric(&self) -> [f64; 5] {
        [self.j[0], self.j[1], self.j[2], self.m, self.m]
    }
}

impl System for HandSphere {
    fn name(&self) -> &str {
        "sphere"
    }

    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn params(&self) -> Vec<(String, f64)> {
        let v = [
            self.j[0], self.j[1], self.j[2], self.m, self.r, self.kx, self.kp, self.kd, self.ki,
        ];
        PARAMS
            .iter()
            .zip(v)
            .map(|(n, v)| (n.to_string(), v))
            .collect()
    }

    fn set_param(&mut self, name: &str, value: f64) -> Result<(), SystemError> {
        let slot = match name {
            "J0" => &mut self.j[0],
            "J1" => &mut self.j[1],
            "J2" => &mut self.j[2],
            "m" => &mut self.m,
            "r" => &mut self.r,
            "kx" => &mut self.kx,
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
        let qm = so3::from_row_slice(q);
        let (ij, im) = self.inverse_metric();
        let sinv = self.schur_inverse(&qm, &ij, im)?;
        let j = self.jv();
        let om = Vector3::new(v[0], v[1], v[2]);
        let zr = Vector3::new(z[0], z[1], z[2]);
        let d = &self.disturbance;
        let (kp, kd, ki) = (self.kp, self.kd, self.ki);
        // Plant: f = −k_p dV − k_d G v − k_i G z + d − Γ(v, v); (X_v A) v = 0 (ω × ω = 0).
        let f_rot = Vector3::new(d[0], d[1], d[2])
            - j.component_mul(&(om * kd + zr * ki))
            - om.cross(&j.component_mul(&om));
        let f_xy = Vector2::new(
            d[3] - kp * self.kx * q[9] - self.m * (kd * v[3] + ki * z[3]),
            d[4] - kp * self.kx * q[10] - self.m * (kd * v[4] + ki * z[4]),
        );
        self.constrained(&qm, (&ij, im), &sinv, f_rot, f_xy, Vector2::zeros(), v_dot);
        // Integral error: f = dV − Γ(v, z), b = −(X_v A) z.
        let oz = om.cross(&zr);
        let b = Vector2::new(
            self.r * qm.row(1).dot(&oz.transpose()),
            -self.r * qm.row(0).dot(&oz.transpose()),
        );
        let g_rot = -christoffel_so3(&j, &om, &zr);
        let g_xy = Vector2::new(self.kx * q[9], self.kx * q[10]);
        self.constrained(&qm, (&ij, im), &sinv, g_rot, g_xy, b, z_dot);
        Ok(())
    }

    fn observe(&self, q: &[f64], v: &[f64], z: &[f64]) -> Result<Observation, SystemError> {
        let qm = so3::from_row_slice(q);
        let (p, _) = self.projections(q)?;
        let g = self.metric();
        let control = (0..5).map(|i| -self.kp * p[i] - g[i] * (self.kd * v[i] + self.ki * z[i]));
        let res = |w: &[f64]| {
            self.apply_a(&qm, &Vector3::new(w[0], w[1], w[2]), w[3], w[4])
                .norm()
        };
        Ok(Observation {
            morse: 0.5 * self.kx * (q[9] * q[9] + q[10] * q[10]),
            kinetic_energy: 0.5 * (0..5).map(|i| g[i] * v[i] * v[i]).sum::<f64>(),
            control: control.collect(),
            constraint_residual: res(v),
            integral_residual: res(z),
        })
    }

    fn lyapunov(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        k: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        let (p, _) = self.projections(q)?;
        let g = self.metric();
        let ip = |a: &[f64], b: &[f64]| (0..5).map(|i| g[i] * a[i] * b[i]).sum::<f64>();
        let pv = |w: &[f64]| (0..5).map(|i| p[i] * w[i]).sum::<f64>();
        let morse = 0.5 * self.kx * (q[9] * q[9] + q[10] * q[10]);
        Ok(self.kp * morse
            + 0.5 * ip(v, v)
            + 0.5 * k.gamma * ip(z, z)
            + k.alpha * pv(v)
            + k.beta * ip(z, v)
            + k.sigma * pv(z))
    }

    fn constraint_apply(&self, q: &[f64], w: &[f64], out: &mut [f64]) {
        let qm = so3::from_row_slice(q);
        let a = self.apply_a(&qm, &Vector3::new(w[0], w[1], w[2]), w[3], w[4]);
        out[0] = a[0];
        out[1] = a[1];
    }
}
