//! The ingredients of the tracking law (paper §"Tracking to regulation at e", Lemma
//! `errorlemma`, eq. `PID`): the Morse function at the tracking error `E = g_r⁻¹ g`, the frozen-
//! error velocity `η_r = Ad_{E⁻¹} ζ_r`, the velocity error `ζ_E = v − η_r` and the feedforward
//! `F_r = ∇_{ζ_E} η_r + ∇_{η_r} ζ_E + ∇_{η_r} η_r`, all as expressions of the state, the
//! parameters and the time symbol. The blocks (`blocks.rs`) put them into the PID law.

use crate::christoffel;
use crate::error::ModelError;
use crate::frame::Frame;
use crate::matrix::{Mat, vadd, vsub};
use crate::reference::ReferenceMotion;
use crate::symbols::StateSymbols;
use nhpid_spec::System;
use nhpid_sym::{Ctx, Id};

/// What a tracking system's blocks need beyond the regulation geometry.
#[derive(Clone, Debug)]
pub struct Tracking {
    /// The time symbol `t`.
    pub time: Id,
    /// `g_r(t)`, `ζ_r(t)`, `ζ̇_r(t)`.
    pub motion: ReferenceMotion,
    /// `V(E)`: the spec's `morse` at the tracking error.
    pub morse: Id,
    /// Its differential in the coframe at fixed `t`, `X_a(V∘E)`.
    pub dv: Vec<Id>,
    /// `η_r = Ad_{E⁻¹} ζ_r` at `g`, frame components.
    pub eta: Vec<Id>,
    /// The lowered feedforward `𝕀 F_r` along the state's velocity ([`Tracking::feedforward`]).
    pub feedforward: Vec<Id>,
}

impl Tracking {
    /// The tracking ingredients of `sys` for its reference motion.
    pub fn new(
        ctx: &mut Ctx,
        sys: &System,
        syms: &StateSymbols,
        frame: &Frame,
        motion: ReferenceMotion,
        g: &Mat,
    ) -> Result<Tracking, ModelError> {
        let (morse, dv) = motion.error_morse(ctx, sys, syms, frame)?;
        let eta = motion.frozen_error_velocity(ctx, sys, syms);
        let mut tracking = Tracking {
            time: syms.time[0],
            motion,
            morse,
            dv,
            eta,
            feedforward: Vec::new(),
        };
        tracking.feedforward = tracking.feedforward(ctx, frame, g, &syms.velocity);
        Ok(tracking)
    }

    /// `ζ_E = v − η_r` (Lemma `errorlemma`).
    pub fn velocity_error(&self, ctx: &mut Ctx, v: &[Id]) -> Vec<Id> {
        vsub(ctx, v, &self.eta)
    }

    /// The lowered feedforward `𝕀 F_r` along a motion with velocity `v`:
    /// `G η̇_r + Γ(v, v) − Γ(ζ_E, ζ_E)`, where `η̇_r = ∂_t η_r + X_v(η_r)` is the rate of the
    /// components of `η_r` along the motion and `Γ(a, b)` the lowered connection, a tensor
    /// (`G∇_a b = G X_a(b) + Γ(a, b)`). It is what makes `G∇_v v = G∇_{ζ_E} ζ_E + 𝕀 F_r` with
    /// `G∇_{ζ_E} ζ_E := G ζ̇_E + Γ(ζ_E, ζ_E)`, in any frame (docs/model.md, "Tracking"); by
    /// bilinearity it is the paper's `G η̇_r + Γ(ζ_E, η_r) + Γ(η_r, ζ_E) + Γ(η_r, η_r)`.
    ///
    /// `Γ(ζ_E, ζ_E)` is `Γ(v, v)` with `ζ_E` substituted for the velocity symbols: `Γ` is a
    /// tensor, so its arguments' components are held fixed when the frame differentiates the
    /// metric. Contracting the configuration-dependent `η_r` directly
    /// ([`christoffel::contraction`] differentiates `vᵀ G w` as an expression) would add
    /// `−(X_k η_r)ᵀ G ζ_E`, on a group `−ad*_{η_r}(G ζ_E)`, to the law.
    pub fn feedforward(&self, ctx: &mut Ctx, frame: &Frame, g: &Mat, v: &[Id]) -> Vec<Id> {
        let eta_rate: Vec<Id> = self
            .eta
            .iter()
            .map(|&e| {
                let dt = ctx.diff(e, self.time);
                let along = frame.along(ctx, e, v);
                ctx.add2(dt, along)
            })
            .collect();
        let ge = g.mul_vec(ctx, &eta_rate);
        let ze = self.velocity_error(ctx, v);
        let gamma_v = christoffel::contraction(ctx, frame, g, v, v);
        let at_ze: Vec<(Id, Id)> = v.iter().copied().zip(ze.iter().copied()).collect();
        let gamma_ze: Vec<Id> = gamma_v.iter().map(|&c| ctx.substitute(c, &at_ze)).collect();
        let s = vadd(ctx, &ge, &gamma_v);
        vsub(ctx, &s, &gamma_ze)
    }
}
