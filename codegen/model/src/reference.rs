//! The reference motion of a `reference` item: `g_r(t)` per factor, its body velocity
//! `ζ_r = g_r⁻¹ ġ_r` and the rate `ζ̇_r`, as expressions of the time symbol `t:t` and the
//! parameters, obtained by differentiating in `t` in the symbolic core (no finite differences).

use crate::error::ModelError;
use crate::frame::Frame;
use crate::lower::Lowerer;
use crate::rotation;
use crate::symbols::StateSymbols;
use nhpid_spec::{Expr, FactorKind, Reference, ReferenceValue, System};
use nhpid_sym::{Ctx, Id};

/// `g_r(t)`, `ζ_r(t)` and `ζ̇_r(t)`.
#[derive(Clone, Debug)]
pub struct ReferenceMotion {
    /// Each factor's configuration slots, in the runtime's layout (the scalar of `R`/`S1`;
    /// `(x, y, θ)` of `SE2`).
    pub config: Vec<Vec<Id>>,
    /// `ζ_r`, frame components (length `n`).
    pub velocity: Vec<Id>,
    /// `ζ̇_r = dζ_r/dt`, frame components.
    pub acceleration: Vec<Id>,
}

impl ReferenceMotion {
    /// The reference motion of `sys`, `None` without a `reference` item. A rotation
    /// `rotvec(w(t))` is `exp(hat w)` written with the Stumpff functions of `w·w`
    /// ([`rotation::rotvec_matrix`]), finite with all its derivatives through `w = 0`, and its
    /// body velocity is the right Jacobian applied to `ẇ`.
    pub fn new(
        ctx: &mut Ctx,
        sys: &System,
        syms: &StateSymbols,
        frame: &Frame,
    ) -> Result<Option<ReferenceMotion>, ModelError> {
        let Some(reference) = &sys.reference else {
            return Ok(None);
        };
        let t = syms.time[0];
        let low = Lowerer {
            syms,
            frame,
            what: "the reference",
            span: reference.span,
        };
        let mut config = Vec::new();
        let mut velocity = Vec::new();
        for (f, value) in sys.factors.iter().zip(&reference.config) {
            match (f.kind, value) {
                (FactorKind::R | FactorKind::S1, ReferenceValue::Scalar(e)) => {
                    let s = low.lower(ctx, e)?;
                    velocity.push(ctx.diff(s, t));
                    config.push(vec![s]);
                }
                (FactorKind::SE2, ReferenceValue::Form(args)) if args.len() == 3 => {
                    let [x, y, th] = [0, 1, 2].map(|k| low.lower(ctx, &args[k]));
                    let (x, y, th) = (x?, y?, th?);
                    let (xd, yd, thd) = (ctx.diff(x, t), ctx.diff(y, t), ctx.diff(th, t));
                    // body velocity: (vx, vy) = R(θ)ᵀ ṗ, w = θ̇
                    let (c, s) = (ctx.cos(th), ctx.sin(th));
                    let (cx, sy) = (ctx.mul2(c, xd), ctx.mul2(s, yd));
                    let vx = ctx.add2(cx, sy);
                    let (sx, cy) = (ctx.mul2(s, xd), ctx.mul2(c, yd));
                    let vy = ctx.sub(cy, sx);
                    velocity.extend([vx, vy, thd]);
                    config.push(vec![x, y, th]);
                }
                (FactorKind::SO3 | FactorKind::SE3, ReferenceValue::Form(args))
                    if args
                        .iter()
                        .all(|a| matches!(a.without_lets(), Expr::Num(x) if x.is_zero())) =>
                {
                    // a rotation left at the identity (the unset default): constant, so its
                    // motion needs no exponential
                    let identity = f.kind.desc().identity();
                    config.push(identity.iter().map(|&x| ctx.int(x as i64)).collect()); // entries 0 and 1
                    velocity.extend((0..f.kind.frame_dim()).map(|_| ctx.zero()));
                }
                (FactorKind::SO3, ReferenceValue::Form(args)) if args.len() == 3 => {
                    let w = lowered3(ctx, &low, &args[..3])?;
                    let wdot = w.map(|x| ctx.diff(x, t));
                    config.push(rotation::rotvec_matrix(ctx, w).to_vec());
                    velocity.extend(rotation::rotvec_body_velocity(ctx, w, wdot));
                }
                (FactorKind::SE3, ReferenceValue::Form(args)) if args.len() == 6 => {
                    // rotation vector then position; body velocity (ω, Rᵀ ṗ)
                    let w = lowered3(ctx, &low, &args[..3])?;
                    let p = lowered3(ctx, &low, &args[3..])?;
                    let wdot = w.map(|x| ctx.diff(x, t));
                    let pdot = p.map(|x| ctx.diff(x, t));
                    let r = rotation::rotvec_matrix(ctx, w);
                    velocity.extend(rotation::rotvec_body_velocity(ctx, w, wdot));
                    velocity.extend(transpose_apply(ctx, &r, pdot));
                    config.push(r.iter().chain(&p).copied().collect());
                }
                _ => return Err(unsupported(reference, &f.name, f.kind)),
            }
        }
        let acceleration = velocity.iter().map(|&v| ctx.diff(v, t)).collect();
        if let Some(err) = ctx.take_error() {
            return Err(ModelError::Symbolic {
                what: "the reference".to_string(),
                message: err.to_string(),
                span: reference.span,
            });
        }
        Ok(Some(ReferenceMotion {
            config,
            velocity,
            acceleration,
        }))
    }
}

impl ReferenceMotion {
    /// The Morse function evaluated at the tracking error `E` and its differential at fixed
    /// time, `(V(E), X_a(V∘E))`: `E` is `q − q_r` on `R`/`S1` factors and `g_r⁻¹ g` on `SE2`
    /// (`(R(θ_r)ᵀ (p − p_r), θ − θ_r)`), so the spec's `morse` means "regulate" without a
    /// reference and "track" with one. With the reference at the identity this is `V` itself.
    pub fn error_morse(
        &self,
        ctx: &mut Ctx,
        sys: &System,
        syms: &StateSymbols,
        frame: &Frame,
    ) -> Result<(Id, Vec<Id>), ModelError> {
        let mut error = syms.clone();
        for (k, f) in sys.factors.iter().enumerate() {
            let (g, r) = (&syms.factors[k].slots, &self.config[k]);
            error.factors[k].slots = match f.kind {
                FactorKind::SE2 => {
                    let (dx, dy) = (ctx.sub(g[0], r[0]), ctx.sub(g[1], r[1]));
                    let (c, s) = (ctx.cos(r[2]), ctx.sin(r[2]));
                    let (cx, sy) = (ctx.mul2(c, dx), ctx.mul2(s, dy));
                    let (sx, cy) = (ctx.mul2(s, dx), ctx.mul2(c, dy));
                    vec![ctx.add2(cx, sy), ctx.sub(cy, sx), ctx.sub(g[2], r[2])]
                }
                // R_rᵀ R (and R_rᵀ (p − p_r))
                FactorKind::SO3 => transpose_mul(ctx, r, g).to_vec(),
                FactorKind::SE3 => {
                    let d = [0, 1, 2].map(|k| ctx.sub(g[9 + k], r[9 + k]));
                    let (rr, rg) = (rot(r), rot(g));
                    let mut e = transpose_mul(ctx, &rr, &rg).to_vec();
                    e.extend(transpose_apply(ctx, &rr, d));
                    e
                }
                FactorKind::R | FactorKind::S1 => vec![ctx.sub(g[0], r[0])],
            };
        }
        let low = Lowerer {
            syms: &error,
            frame,
            what: "the Morse function",
            span: sys.morse.span,
        };
        let v = low.lower(ctx, &sys.morse.value)?;
        let dv = (0..syms.dim())
            .map(|a| frame.derivative(ctx, v, a))
            .collect();
        match ctx.take_error() {
            Some(err) => Err(ModelError::Symbolic {
                what: "the Morse function at the tracking error".to_string(),
                message: err.to_string(),
                span: sys.morse.span,
            }),
            None => Ok((v, dv)),
        }
    }
}

impl ReferenceMotion {
    /// `η_r = Ad_{E⁻¹} ζ_r` at the configuration `g`, frame components: the body velocity `g`
    /// would have if the tracking error `E = g_r⁻¹ g` were frozen (`g(t) = g_r(t) E`, so
    /// `g⁻¹ ġ = E⁻¹ ζ_r E`). On `R`/`S1` factors (an additive group, `Ad` the identity) it is
    /// `ṡ_r`; on `SE2`, `ġ = ġ_r g_r⁻¹ g` gives `ṗ = ṗ_r + θ̇_r J (p − p_r)` (`J` the rotation by
    /// π/2), so `η = (R(θ)ᵀ ṗ, θ̇_r)`.
    pub fn frozen_error_velocity(
        &self,
        ctx: &mut Ctx,
        sys: &System,
        syms: &StateSymbols,
    ) -> Vec<Id> {
        let t = syms.time[0];
        let mut eta = Vec::new();
        let mut next = 0; // the next factor's first frame velocity
        for (k, f) in sys.factors.iter().enumerate() {
            let (g, r) = (&syms.factors[k].slots, &self.config[k]);
            let at = next;
            next += f.kind.frame_dim();
            match f.kind {
                FactorKind::SE2 => {
                    let (dx, dy) = (ctx.sub(g[0], r[0]), ctx.sub(g[1], r[1]));
                    let (xd, yd, wr) = (ctx.diff(r[0], t), ctx.diff(r[1], t), ctx.diff(r[2], t));
                    let (wdy, wdx) = (ctx.mul2(wr, dy), ctx.mul2(wr, dx));
                    let (sx, sy) = (ctx.sub(xd, wdy), ctx.add2(yd, wdx));
                    let (c, s) = (ctx.cos(g[2]), ctx.sin(g[2]));
                    let (cx, ssy) = (ctx.mul2(c, sx), ctx.mul2(s, sy));
                    let (ssx, cy) = (ctx.mul2(s, sx), ctx.mul2(c, sy));
                    eta.extend([ctx.add2(cx, ssy), ctx.sub(cy, ssx), wr]);
                }
                FactorKind::SO3 | FactorKind::SE3 => {
                    // ġ = ġ_r g_r⁻¹ g: the reference's spatial angular velocity ω_s = R_r ω_r
                    // turns g too, so ω = Rᵀ ω_s, and ṗ = ṗ_r + ω_s × (p − p_r)
                    let (rr, rg) = (rot(r), rot(g));
                    let wr = [0, 1, 2].map(|k| self.velocity[at + k]);
                    let ws = apply(ctx, &rr, wr);
                    eta.extend(transpose_apply(ctx, &rg, ws));
                    if f.kind == FactorKind::SE3 {
                        let d = [0, 1, 2].map(|k| ctx.sub(g[9 + k], r[9 + k]));
                        let pdot = [0, 1, 2].map(|k| ctx.diff(r[9 + k], t));
                        let turn = rotation::cross(ctx, ws, d);
                        let pd = [0, 1, 2].map(|k| ctx.add2(pdot[k], turn[k]));
                        eta.extend(transpose_apply(ctx, &rg, pd));
                    }
                }
                FactorKind::R | FactorKind::S1 => eta.push(ctx.diff(r[0], t)),
            }
        }
        eta
    }
}

/// Three lowered arguments.
fn lowered3(ctx: &mut Ctx, low: &Lowerer, args: &[Expr]) -> Result<[Id; 3], ModelError> {
    Ok([
        low.lower(ctx, &args[0])?,
        low.lower(ctx, &args[1])?,
        low.lower(ctx, &args[2])?,
    ])
}

/// The rotation block (first nine slots, row-major) of an `SO3` or `SE3` factor.
fn rot(slots: &[Id]) -> [Id; 9] {
    std::array::from_fn(|k| slots[k])
}

/// `Aᵀ B` for row-major 3×3 blocks.
fn transpose_mul(ctx: &mut Ctx, a: &[Id], b: &[Id]) -> [Id; 9] {
    std::array::from_fn(|ij| {
        let (i, j) = (ij / 3, ij % 3);
        let terms: Vec<Id> = (0..3)
            .map(|k| ctx.mul2(a[3 * k + i], b[3 * k + j]))
            .collect();
        ctx.add(&terms)
    })
}

/// `A x` for a row-major 3×3 block.
fn apply(ctx: &mut Ctx, a: &[Id; 9], x: [Id; 3]) -> [Id; 3] {
    [0, 1, 2].map(|i| {
        let terms: Vec<Id> = (0..3).map(|k| ctx.mul2(a[3 * i + k], x[k])).collect();
        ctx.add(&terms)
    })
}

/// `Aᵀ x` for a row-major 3×3 block.
fn transpose_apply(ctx: &mut Ctx, a: &[Id; 9], x: [Id; 3]) -> [Id; 3] {
    [0, 1, 2].map(|i| {
        let terms: Vec<Id> = (0..3).map(|k| ctx.mul2(a[3 * k + i], x[k])).collect();
        ctx.add(&terms)
    })
}

fn unsupported(reference: &Reference, name: &str, kind: FactorKind) -> ModelError {
    ModelError::ReferenceKind {
        factor: name.to_string(),
        kind: kind.keyword().to_string(),
        span: reference.span,
    }
}
