//! Numeric access to one model for the analyses: blocks at a point, frame derivatives by central
//! differences along the frame flows, `G`-orthonormal bases of `D`, `W` and `Ẇ`.

use super::AnalysisError;
use crate::interp::TapeSystem;
use nalgebra::DMatrix;
use nhpid_model::{BlockInputs, BlockKind, Model};
use nhpid_runtime::retract;
use nhpid_runtime::{Layout, LyapunovConstants, System, SystemError};

/// Step of the central differences along frame flows (`q·exp(±h X_a)`).
pub const FD_STEP: f64 = 1e-5;

/// A tape-backed closed loop with the evaluations the analyses need.
#[derive(Clone)]
pub struct Probe {
    sys: TapeSystem,
    layout: Layout,
    /// The plant has a potential the controller does not compensate (outside the theorem).
    uncompensated_potential: bool,
    /// The spec's inputs do not span `D*` (`option actuation = partial`): the law acts through
    /// a least-squares map, which the theorem does not cover.
    under_actuated: bool,
}

/// Where `Ẇ` comes from (see [`Probe::lyapunov_rate`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RateSource {
    /// The model's `lyapunov_rate` block (the exact derivative along the closed loop).
    Block,
    /// A central difference of `W` along the closed-loop vector field.
    CentralDifference,
}

impl Probe {
    /// Compile a model's tapes.
    pub fn new(model: &Model) -> Result<Probe, nhpid_sym::SymError> {
        Ok(Probe::from_model_system(model, TapeSystem::new(model)?))
    }

    /// What puts the closed loop outside the main theorem's assumptions (regulation with no
    /// uncompensated potential and no disturbance), in words; empty when it applies.
    pub fn theorem_exceptions(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.uncompensated_potential {
            out.push(
                "the plant's potential is not compensated (`option compensate_potential = false`)"
                    .to_string(),
            );
        }
        if self.sys.disturbance().iter().any(|d| *d != 0.0) {
            out.push("a constant disturbance acts on the plant".to_string());
        }
        if self.under_actuated {
            out.push(
                "the inputs do not span D* (`option actuation = partial`): the law acts through \
                 a least-squares actuation map"
                    .to_string(),
            );
        }
        out
    }

    /// Wrap a tape system compiled from `model` (with its current parameters and gains),
    /// keeping what the model says about the theorem's hypotheses (see
    /// [`Self::theorem_exceptions`]).
    pub fn from_model_system(model: &Model, sys: TapeSystem) -> Probe {
        let mut p = Probe::from_system(sys);
        p.uncompensated_potential =
            model.geometry().potential.is_some() && !model.geometry().compensate_potential;
        p.under_actuated = model.geometry().b.rows > 0 && !model.geometry().fully_actuated;
        p
    }

    /// Wrap an existing tape system (with its current parameters and gains).
    pub fn from_system(sys: TapeSystem) -> Probe {
        let layout = sys.layout().clone();
        Probe {
            sys,
            layout,
            uncompensated_potential: false,
            under_actuated: false,
        }
    }

    /// `Ok` for a regulating system; a tracking system (a spec with a `reference`) has a
    /// time-varying closed loop and `V` at the tracking error, so the regulation analyses
    /// (`what`) do not apply to it.
    pub fn regulating(&self, what: &str) -> Result<(), AnalysisError> {
        if self.system().reference(0.0).is_none() {
            return Ok(());
        }
        Err(AnalysisError::Invalid(format!(
            "{what} is a regulation analysis, and this system tracks a reference: its closed loop \
             is time-varying and V is read at the tracking error (remove the `reference` item to \
             analyse the regulator; `nhpid sweep` measures what a tracking spec tracks, \
             docs/tracking.md)"
        )))
    }

    /// The tape-backed closed loop the probe evaluates.
    pub fn system(&self) -> &TapeSystem {
        &self.sys
    }

    /// The same, to set parameters (gains) before an evaluation.
    pub fn system_mut(&mut self) -> &mut TapeSystem {
        &mut self.sys
    }

    /// The state's shape.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// `n`, the dimension of the configuration space.
    pub fn dim(&self) -> usize {
        self.layout.dim()
    }

    /// `(k_p, k_d, k_i)` currently in effect.
    pub fn gains(&self) -> [f64; 3] {
        let p = self.sys.params();
        let get = |name: &str| {
            p.iter()
                .rev()
                .find(|(n, _)| n == name)
                .map_or(0.0, |(_, v)| *v)
        };
        [get("kp"), get("kd"), get("ki")]
    }

    fn block(
        &self,
        kind: BlockKind,
        q: &[f64],
        v: &[f64],
        z: &[f64],
    ) -> Result<Vec<f64>, SystemError> {
        let out = self.sys.eval_block(
            kind,
            BlockInputs {
                config: q,
                velocity: v,
                integral: z,
                ..Default::default()
            },
        )?;
        if out.iter().all(|x| x.is_finite()) {
            Ok(out)
        } else {
            Err(SystemError::NonFinite { what: kind.name() })
        }
    }

    /// The Morse function `V(q)`.
    pub fn morse(&self, q: &[f64]) -> Result<f64, SystemError> {
        Ok(self.block(BlockKind::Morse, q, &[], &[])?[0])
    }

    /// The differential `dV` in the coframe (`dV_a = X_a V`).
    pub fn morse_differential(&self, q: &[f64]) -> Result<Vec<f64>, SystemError> {
        self.block(BlockKind::MorseDifferential, q, &[], &[])
    }

    /// `(P_D grad V, P_{D*} dV)` at `q`, frame components.
    pub fn projected_gradient(&self, q: &[f64]) -> Result<(Vec<f64>, Vec<f64>), SystemError> {
        let n = self.dim();
        let mut out = self.block(BlockKind::ProjectedGradient, q, &[], &[])?;
        let pdv = out.split_off(n);
        Ok((out, pdv))
    }

    /// The metric `G(q)`.
    pub fn metric(&self, q: &[f64]) -> Result<DMatrix<f64>, SystemError> {
        let n = self.dim();
        Ok(DMatrix::from_row_slice(
            n,
            n,
            &self.block(BlockKind::Metric, q, &[], &[])?,
        ))
    }

    /// The projection `P_D(q)` (a frame vector to its `G`-orthogonal part in `D`).
    pub fn projection(&self, q: &[f64]) -> Result<DMatrix<f64>, SystemError> {
        let n = self.dim();
        let out = self.block(BlockKind::Projections, q, &[], &[])?;
        Ok(DMatrix::from_row_slice(n, n, &out[..n * n]))
    }

    /// `P_D w`.
    pub fn project(&self, q: &[f64], w: &[f64]) -> Result<Vec<f64>, SystemError> {
        let p = self.projection(q)?;
        Ok((&p * nalgebra::DVector::from_column_slice(w))
            .as_slice()
            .to_vec())
    }

    /// The matrix `C_u` with `C_u ξ = Γ(ξ, u)` (lowered Christoffel symbols contracted with `u`
    /// in their second slot): `C_u[k][i] = Σ_j Γ_ijk u_j`.
    pub fn christoffel_with(&self, q: &[f64], u: &[f64]) -> Result<DMatrix<f64>, SystemError> {
        let n = self.dim();
        let gam = self.block(BlockKind::Christoffel, q, &[], &[])?;
        Ok(DMatrix::from_fn(n, n, |k, i| {
            (0..n).map(|j| gam[(i * n + j) * n + k] * u[j]).sum()
        }))
    }

    /// `q` moved by the frame flow: `retract(q, xi, h)` (additive on scalars, `Q·exp(h·hat ξ)`
    /// on rotations).
    pub fn moved(&self, q: &[f64], xi: &[f64], h: f64) -> Vec<f64> {
        let mut out = q.to_vec();
        retract(&self.layout, &mut out, xi, h);
        out
    }

    /// Frame derivatives `X_a(f)` of a vector-valued function of `q`, by central differences:
    /// column `a` of the result.
    pub fn frame_jacobian(
        &self,
        q: &[f64],
        f: impl Fn(&[f64]) -> Result<Vec<f64>, SystemError>,
    ) -> Result<DMatrix<f64>, SystemError> {
        let n = self.dim();
        let mut cols = Vec::with_capacity(n);
        let mut e = vec![0.0; n];
        for a in 0..n {
            e[a] = 1.0;
            let fp = f(&self.moved(q, &e, FD_STEP))?;
            let fm = f(&self.moved(q, &e, -FD_STEP))?;
            e[a] = 0.0;
            cols.push(
                fp.iter()
                    .zip(&fm)
                    .map(|(p, m)| (p - m) / (2.0 * FD_STEP))
                    .collect::<Vec<f64>>(),
            );
        }
        let rows = cols.first().map_or(0, Vec::len);
        Ok(DMatrix::from_fn(rows, n, |i, a| cols[a][i]))
    }

    /// A `G`-orthonormal basis of `D(q)` (columns, `n × (n − m)`): Gram–Schmidt in the metric
    /// over the columns of `P_D`, largest remaining norm first.
    pub fn d_basis(&self, q: &[f64]) -> Result<DMatrix<f64>, SystemError> {
        let n = self.dim();
        let k = n - self.layout.constraints();
        let g = self.metric(q)?;
        let p = self.projection(q)?;
        let mut cand: Vec<nalgebra::DVector<f64>> =
            (0..n).map(|j| p.column(j).into_owned()).collect();
        let mut basis: Vec<nalgebra::DVector<f64>> = Vec::with_capacity(k);
        let gnorm2 = |x: &nalgebra::DVector<f64>| x.dot(&(&g * x));
        for _ in 0..k {
            let (best, norm2) = cand
                .iter()
                .enumerate()
                .map(|(i, c)| (i, gnorm2(c)))
                .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
            if norm2 <= 1e-24 {
                return Err(SystemError::Singular { what: "D basis" });
            }
            let e = cand.swap_remove(best) / norm2.sqrt();
            let ge = &g * &e;
            for c in cand.iter_mut() {
                let s = c.dot(&ge);
                *c -= &e * s;
            }
            basis.push(e);
        }
        Ok(DMatrix::from_columns(&basis))
    }

    /// The bilinear form `B(ζ, ξ) = ⟨ζ, ∇_ξ P_D grad V⟩` on `D`, in a `G`-orthonormal basis `E`
    /// of `D` (rows `ζ`, columns `ξ`): `B = Eᵀ (G·X(u) + C_u) E` with `u = P_D grad V`.
    pub fn hessian_form(&self, q: &[f64]) -> Result<DMatrix<f64>, SystemError> {
        let (u, _) = self.projected_gradient(q)?;
        let xu = self.frame_jacobian(q, |p| Ok(self.projected_gradient(p)?.0))?;
        let g = self.metric(q)?;
        let h = &g * xu + self.christoffel_with(q, &u)?;
        let e = self.d_basis(q)?;
        Ok(e.transpose() * h * e)
    }

    /// The Lyapunov function `W` (eq. `Wdef`).
    pub fn lyapunov(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        self.sys.lyapunov(q, v, z, c)
    }

    /// Where [`Self::lyapunov_rate`] takes `Ẇ` from for this model: the `lyapunov_rate` block
    /// when the model has it, else a central difference.
    pub fn rate_source(&self) -> RateSource {
        if self.sys.evaluator().has_block(BlockKind::LyapunovRate) {
            RateSource::Block
        } else {
            RateSource::CentralDifference
        }
    }

    /// `Ẇ`, the derivative of `W` along the closed loop at `(q, v, z)`, from
    /// [`Self::rate_source`]. The one place the derivative source is chosen.
    pub fn lyapunov_rate(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        match self.rate_source() {
            RateSource::Block => self.lyapunov_rate_exact(q, v, z, c),
            RateSource::CentralDifference => self.lyapunov_rate_fd(q, v, z, c),
        }
    }

    /// `Ẇ` from the model's `lyapunov_rate` block (forward-mode tangents: exact to round-off).
    pub fn lyapunov_rate_exact(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        let l = [c.alpha, c.beta, c.gamma, c.sigma];
        let out = self.sys.eval_block(
            BlockKind::LyapunovRate,
            BlockInputs {
                config: q,
                velocity: v,
                integral: z,
                lyapunov: &l,
                ..Default::default()
            },
        )?;
        match out.first() {
            Some(w) if w.is_finite() => Ok(*w),
            _ => Err(SystemError::NonFinite {
                what: "lyapunov_rate",
            }),
        }
    }

    /// `Ẇ` by a central difference of `W` along the closed-loop vector field
    /// `(Σ v_a X_a, v̇, ż)` (step `1e-5` scaled by the state's speed): the cross-check of
    /// [`Self::lyapunov_rate_exact`], and the source for models without that block.
    pub fn lyapunov_rate_fd(
        &self,
        q: &[f64],
        v: &[f64],
        z: &[f64],
        c: &LyapunovConstants,
    ) -> Result<f64, SystemError> {
        let n = self.dim();
        let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
        self.sys.rhs(q, v, z, &mut vd, &mut zd)?;
        let speed = v
            .iter()
            .chain(&vd)
            .chain(&zd)
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let h = 1e-5 / speed.max(1.0);
        let at = |s: f64| -> Result<f64, SystemError> {
            let qs = self.moved(q, v, s);
            let vs: Vec<f64> = v.iter().zip(&vd).map(|(a, b)| a + s * b).collect();
            let zs: Vec<f64> = z.iter().zip(&zd).map(|(a, b)| a + s * b).collect();
            self.lyapunov(&qs, &vs, &zs, c)
        };
        Ok((at(h)? - at(-h)?) / (2.0 * h))
    }
}
