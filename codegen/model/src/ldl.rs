//! Small symmetric solves written out straight-line: a symbolic `LDLᵀ` in natural order.
//!
//! A KKT matrix `[[G, Aᵀ], [A, 0]]` with `G` positive definite (and `A` of full row rank) has
//! every leading principal minor nonzero — the first ones are `G`'s, the rest `det G ·
//! det(−A_r G⁻¹ A_rᵀ)` — so `LDLᵀ` without pivoting exists, its first pivots positive and the
//! last ones (the Schur complement `−A G⁻¹ Aᵀ`) negative. The same holds for the reduced system
//! `[[EᵀGE, Âᵀ], [Â, 0]]` and for `G` alone. Written as expressions, the factorisation uses the
//! zero pattern the model knows: a structural zero stays the constant 0 (no operation emitted),
//! a decoupled row is divided out on its own, and CSE shares what the columns share — no loops,
//! branches or pivot search, which cost a numeric LU about six times its counted flops here.
//!
//! A pivot that vanishes anyway (a metric singular at some configuration, or parameters
//! overridden to make it so) gives an infinite or NaN entry, which the generated code and the
//! tapes report as `NonFinite`: an error value, never a silent number.

use crate::matrix::Mat;
use crate::route::PlanBuilder;
use nhpid_sym::{Ctx, Id};

/// Systems up to this size are inverted by the adjugate instead: one division (by the
/// determinant) and a shallow expression tree, where `LDLᵀ`'s pivots form a chain of dependent
/// divisions — measured slower in time at `k = 3` although it counts fewer flops.
pub const ADJUGATE_MAX: usize = 3;

/// A straight-line inverse by the adjugate, its entries named once in the plan (so an edit to
/// one coefficient does not ripple through every use).
#[derive(Clone, Debug)]
pub struct SmallInverse {
    inv: Mat,
}

impl SmallInverse {
    /// `None` when the symbolic inverse is not available (only `k ≤ 3` is).
    pub fn new(
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        dim: usize,
        entries: &[Id],
    ) -> Option<SmallInverse> {
        let named = pb.compute(ctx, label, entries);
        let inv = Mat::new(dim, dim, named).inverse_small(ctx)?;
        let data = pb.compute(ctx, &format!("{label}_inv"), &inv.data);
        Some(SmallInverse {
            inv: Mat::new(dim, dim, data),
        })
    }

    /// The inverse's entries (row-major; constants included), what a block sharing the
    /// factorisation returns ([`crate::route::SharedFactor`]).
    pub(crate) fn entries(&self) -> Vec<Id> {
        self.inv.data.clone()
    }

    /// The same inverse with each entry `e` replaced by `f(e)` (a caller's call results).
    pub(crate) fn map(&self, f: impl Fn(Id) -> Id) -> SmallInverse {
        SmallInverse {
            inv: self.inv.map(f),
        }
    }

    /// `M⁻¹ b`, bound to auxiliaries `LABEL_i`.
    pub fn solve(&self, ctx: &mut Ctx, pb: &mut PlanBuilder, label: &str, b: &[Id]) -> Vec<Id> {
        let x = self.inv.mul_vec(ctx, b);
        pb.compute(ctx, label, &x)
    }
}

/// Largest system factorised straight-line. At `k` unknowns the factorisation is about
/// `k³/3` multiply–adds after CSE, the solve `k²`; beyond this the code grows faster than the
/// numeric LU's loops cost.
pub const STRAIGHT_LINE_MAX: usize = 8;

/// A straight-line `LDLᵀ` factorisation: `l` strictly lower (row-major `k × k`, zeros above),
/// `dinv` the reciprocals of the pivots — all auxiliaries or constants of the plan.
#[derive(Clone, Debug)]
pub struct Ldl {
    dim: usize,
    l: Vec<Id>,
    dinv: Vec<Id>,
}

impl Ldl {
    /// Factorise the symmetric `dim × dim` matrix `entries` (row-major) into `pb`.
    pub fn new(
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        dim: usize,
        entries: &[Id],
    ) -> Ldl {
        assert_eq!(entries.len(), dim * dim);
        let zero = ctx.zero();
        let one = ctx.one();
        let k = dim;
        let mut l = vec![zero; k * k];
        // `ld[i][p] = L_ip · d_p`, shared by the pivots and the column below.
        let mut ld = vec![zero; k * k];
        let mut dinv = Vec::with_capacity(k);
        for j in 0..k {
            let mut terms = vec![entries[j * k + j]];
            for p in 0..j {
                let t = ctx.mul2(l[j * k + p], ld[j * k + p]);
                terms.push(ctx.neg(t));
            }
            let d = ctx.add(&terms);
            let d = pb.compute(ctx, &format!("{label}_d{j}"), &[d])[0];
            let inv = ctx.div(one, d);
            let inv = pb.compute(ctx, &format!("{label}_dinv{j}"), &[inv])[0];
            dinv.push(inv);
            // Column j below the pivot.
            let mut col = Vec::with_capacity(k - j - 1);
            for i in j + 1..k {
                let mut terms = vec![entries[i * k + j]];
                for p in 0..j {
                    let t = ctx.mul2(l[i * k + p], ld[j * k + p]);
                    terms.push(ctx.neg(t));
                }
                let s = ctx.add(&terms);
                col.push(ctx.mul2(s, inv));
            }
            let col = pb.compute(ctx, &format!("{label}_l{j}"), &col);
            for (r, i) in (j + 1..k).enumerate() {
                l[i * k + j] = col[r];
                ld[i * k + j] = ctx.mul2(col[r], d);
            }
        }
        Ldl { dim, l, dinv }
    }

    /// `L`'s entries (row-major, constants included) then the reciprocal pivots: what a block
    /// sharing the factorisation returns ([`crate::route::SharedFactor`]).
    pub(crate) fn entries(&self) -> Vec<Id> {
        [&self.l[..], &self.dinv[..]].concat()
    }

    /// The same factorisation with each entry `e` replaced by `f(e)` (a caller's call results).
    pub(crate) fn map(&self, f: impl Fn(Id) -> Id) -> Ldl {
        Ldl {
            dim: self.dim,
            l: self.l.iter().map(|&e| f(e)).collect(),
            dinv: self.dinv.iter().map(|&e| f(e)).collect(),
        }
    }

    /// `M⁻¹ b` by forward substitution, scaling and back substitution; the result is bound to
    /// auxiliaries `LABEL_i` like a numeric solve's.
    pub fn solve(&self, ctx: &mut Ctx, pb: &mut PlanBuilder, label: &str, b: &[Id]) -> Vec<Id> {
        let k = self.dim;
        assert_eq!(b.len(), k, "rhs length");
        let mut y: Vec<Id> = Vec::with_capacity(k);
        for (i, &bi) in b.iter().enumerate() {
            let mut terms = vec![bi];
            for (j, &yj) in y.iter().enumerate() {
                let t = ctx.mul2(self.l[i * k + j], yj);
                terms.push(ctx.neg(t));
            }
            y.push(ctx.add(&terms));
        }
        let y = pb.compute(ctx, &format!("{label}_fwd"), &y);
        let w: Vec<Id> = y
            .iter()
            .zip(&self.dinv)
            .map(|(&yi, &di)| ctx.mul2(yi, di))
            .collect();
        let mut x = vec![ctx.zero(); k];
        for i in (0..k).rev() {
            let mut terms = vec![w[i]];
            for (j, &xj) in x.iter().enumerate().skip(i + 1) {
                let t = ctx.mul2(self.l[j * k + i], xj);
                terms.push(ctx.neg(t));
            }
            x[i] = ctx.add(&terms);
        }
        pb.compute(ctx, label, &x)
    }
}
