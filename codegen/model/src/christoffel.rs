//! Lowered Christoffel symbols by the Koszul formula in a frame (no inverse of `G` needed):
//! `Γ_ijk = ½ (X_i g_jk + X_j g_ik − X_k g_ij + c^l_ij g_lk − c^l_ik g_lj − c^l_jk g_li)`.

use crate::frame::Frame;
use crate::matrix::Mat;
use nhpid_sym::{Ctx, Id};

/// All `Γ_ijk`, indexed `[i][j][k]` flattened as `(i·n + j)·n + k`.
pub fn christoffel_symbols(ctx: &mut Ctx, frame: &Frame, g: &Mat) -> Vec<Id> {
    let n = g.rows;
    // X_a g_bc for all a, b, c (memoised by the core, so each entry is differentiated once).
    let mut xg = vec![ctx.zero(); n * n * n];
    for a in 0..n {
        for b in 0..n {
            for c in b..n {
                let d = frame.derivative(ctx, g.get(b, c), a);
                xg[(a * n + b) * n + c] = d;
                xg[(a * n + c) * n + b] = d;
            }
        }
    }
    let half = crate::matrix::half(ctx);
    let mut out = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let mut terms = vec![xg[(i * n + j) * n + k], xg[(j * n + i) * n + k]];
                let t = ctx.neg(xg[(k * n + i) * n + j]);
                terms.push(t);
                for l in 0..n {
                    for (c, gl) in [
                        (frame.structure_constant(i, j, l), g.get(l, k)),
                        (-frame.structure_constant(i, k, l), g.get(l, j)),
                        (-frame.structure_constant(j, k, l), g.get(l, i)),
                    ] {
                        if c != 0 {
                            let c = ctx.int(c);
                            terms.push(ctx.mul2(c, gl));
                        }
                    }
                }
                let s = ctx.add(&terms);
                out.push(ctx.mul2(half, s));
            }
        }
    }
    out
}

/// The contraction `Γ(v, w)_k = Σ_ij Γ_ijk v_i w_j`, built without forming all `Γ_ijk`:
/// `2Γ(v,w) = Ġ(v)w + Ġ(w)v − ∇(vᵀGw) + G·c(v,w) − Σ_l (Gw)_l c(v,e_k)^l − Σ_l (Gv)_l c(w,e_k)^l`,
/// where `Ġ(v)` is the derivative of `G` along `v` and `∇` the frame derivatives with `v, w` fixed.
///
/// **Only for components the frame derivatives see as constants**: velocity symbols,
/// auxiliaries of a plan, numbers (and `t`). The formula differentiates `vᵀGw` along the frame
/// holding `v` and `w` fixed, so a component that depends on the configuration (`P_D v`, a
/// reference's `η_r(q)`, any expression in the coordinates) would be differentiated too and give
/// a wrong `Γ(v, w)`, although `Γ` is pointwise in its arguments. For such a vector, contract the
/// velocity symbols and substitute the vector into the result afterwards (as the tracking law's
/// `Γ(z_e)` does, [`crate::tracking`]), or bind it to auxiliaries first (as the blocks do).
pub fn contraction(ctx: &mut Ctx, frame: &Frame, g: &Mat, v: &[Id], w: &[Id]) -> Vec<Id> {
    let along_v = AlongV::new(ctx, frame, g, v);
    along_v.contract(ctx, frame, g, w)
}

/// The `v`-only parts of [`contraction`] (`Ġ(v)`, `G v`), shared by many `w`.
struct AlongV<'v> {
    v: &'v [Id],
    gdot_v: Mat,
    gv: Vec<Id>,
}

impl<'v> AlongV<'v> {
    fn new(ctx: &mut Ctx, frame: &Frame, g: &Mat, v: &'v [Id]) -> Self {
        AlongV {
            v,
            gdot_v: frame.along_matrix(ctx, g, v),
            gv: g.mul_vec(ctx, v),
        }
    }

    fn contract(&self, ctx: &mut Ctx, frame: &Frame, g: &Mat, w: &[Id]) -> Vec<Id> {
        let (n, v, gv) = (g.rows, self.v, &self.gv);
        let gdot_w = frame.along_matrix(ctx, g, w);
        let t1 = self.gdot_v.mul_vec(ctx, w);
        let t2 = gdot_w.mul_vec(ctx, v);
        let gw = g.mul_vec(ctx, w);
        let vgw = crate::matrix::dot(ctx, v, &gw);
        let cvw = frame.bracket(ctx, v, w);
        let t4 = g.mul_vec(ctx, &cvw);
        let half = crate::matrix::half(ctx);
        (0..n)
            .map(|k| {
                let mut terms = vec![t1[k], t2[k]];
                let d = frame.derivative(ctx, vgw, k);
                terms.push(ctx.neg(d));
                terms.push(t4[k]);
                // c(v, e_k)^l = Σ_a c^l_ak v_a
                for l in 0..n {
                    for a in 0..n {
                        let c = frame.structure_constant(a, k, l);
                        if c != 0 {
                            let c = ctx.int(-c);
                            terms.push(ctx.mul(&[c, gw[l], v[a]]));
                            terms.push(ctx.mul(&[c, gv[l], w[a]]));
                        }
                    }
                }
                let s = ctx.add(&terms);
                ctx.mul2(half, s)
            })
            .collect()
    }
}

/// `C(v)` with rows `C[k] = Γ(v, e_k)`, i.e. `C[k][p] = Σ_i v_i Γ_ikp` (used by `∇_v P`).
pub fn contraction_matrix(ctx: &mut Ctx, frame: &Frame, g: &Mat, v: &[Id]) -> Mat {
    let n = g.rows;
    let along_v = AlongV::new(ctx, frame, g, v);
    let mut data = Vec::with_capacity(n * n);
    for k in 0..n {
        let e: Vec<Id> = (0..n)
            .map(|j| if j == k { ctx.one() } else { ctx.zero() })
            .collect();
        data.extend(along_v.contract(ctx, frame, g, &e));
    }
    Mat::new(n, n, data)
}
