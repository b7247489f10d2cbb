//! A symbolic basis of `D`: the null-space route's `u = S w + F h`.
//!
//! The reduced route ([`Elimination::try_new`]) eliminates every constraint with a constant
//! pivot (`u = E w + F h_R`) and leaves the remaining rows `Â w = h_S − A_S F h_R`, `Â = A_S E`,
//! to a small KKT solve. This module finishes the job where it can, so that no constraint
//! remains: the remaining rows are solved by `w = T y + P r` with `Â T = 0` ([`complete`], run on
//! the small `Â`, not on `A`), so `S = E T` is a basis of `D` and a projection needs only the
//! `k × k` system `TᵀĜT y = Tᵀ(ĝ − Ĝ P r)` with `Ĝ = EᵀGE` — positive definite whenever `G` is
//! positive definite on `D` (so also for a degenerate `G`), no multipliers, and for `k ≤ 3`
//! inverted in closed form. `S` is never multiplied out: `E` and `T` are applied in turn.
//!
//! A remaining row, written over the current free variables (`ĉ = a_i S`, `d̂ = a_i F`, so the row
//! reads `ĉ·w = h_i − d̂·h`), is finished in one of two ways:
//!
//! - **a pivot**: `ĉ_p` is a nonzero constant or depends on parameters only: `w_p` is solved
//!   for, as on the reduced route;
//! - **a rotation pair**: `ĉ` has exactly two nonzero entries `(a, b)` on `w_p, w_q` and
//!   `a² + b²` simplifies to a nonzero constant (or parameter expression) `ρ`: the row's solutions
//!   are `(w_p, w_q) = r (a, b)/ρ + s (−b, a)` with `r` the row's right-hand side, and the new free
//!   variable `s` takes `w_p`'s column. The unicycle's rolling constraint
//!   `sin θ ẋ − cos θ ẏ = 0` gives `(ẋ, ẏ) = s (cos θ, sin θ)`: the forward speed, as the
//!   paper writes it. Every N-trailer's car row is the same pair, after its hitch rows are
//!   eliminated through their constant pivots `d`.
//!
//! A row with a non-constant single pivot, or three or more entries, is not finished (a smooth
//! global basis of such a kernel need not exist: the kernel of `(a, b, c)` with `a² + b² + c² = 1`
//! is the tangent plane of the sphere), and the route is unavailable.

use crate::matrix::Mat;
use crate::route::Elimination;
use nhpid_sym::{Ctx, Id, Node, SymbolKind};

/// A basis of `D` in two factors, `S = E T`: the reduced route's elimination `outer`
/// (`u = E w + F h_R`; the identity when no row has a constant pivot) and the completion
/// `inner` of its remaining rows (`w = T y + P r_S`, rows indexed by position in
/// `outer.remaining`).
#[derive(Clone, Debug)]
pub struct Basis {
    pub outer: Elimination,
    pub inner: Elimination,
}

impl Basis {
    /// A basis of `D` for `A`, continuing the reduced route's elimination `outer` if there is one;
    /// `None` when some row cannot be finished.
    pub fn try_new(
        ctx: &mut Ctx,
        a: &Mat,
        outer: Option<&Elimination>,
        nonzero: &dyn Fn(&Ctx, Id) -> bool,
    ) -> Option<Basis> {
        let outer = match outer {
            Some(e) => e.clone(),
            None => identity(ctx, a.rows, a.cols),
        };
        let s = outer.remaining.len();
        let a_s = Mat::from_fn(s, a.cols, |i, j| a.get(outer.remaining[i], j));
        let ahat = a_s.mul(ctx, &outer.e);
        let inner = complete(ctx, &ahat, nonzero)?;
        Some(Basis { outer, inner })
    }
}

/// `u = I w`: nothing eliminated yet, every row remaining.
fn identity(ctx: &mut Ctx, m: usize, n: usize) -> Elimination {
    Elimination {
        e: Mat::identity(ctx, n),
        f: Mat::new(n, 0, Vec::new()),
        eliminated: Vec::new(),
        // finished by pairs too: no single pivot per row (only the recursive route reads these)
        pivots: Vec::new(),
        free_vars: Vec::new(),
        remaining: (0..m).collect(),
        divisors: Vec::new(),
    }
}

/// `u = T w + P h` with every row of `a` eliminated; `None` when some row cannot be finished.
/// `nonzero` decides whether a parameter-only expression is safe to divide by (at the defaults).
fn complete(ctx: &mut Ctx, a: &Mat, nonzero: &dyn Fn(&Ctx, Id) -> bool) -> Option<Elimination> {
    let mut elim = identity(ctx, a.rows, a.cols);
    while !elim.remaining.is_empty() {
        let step = elim
            .remaining
            .iter()
            .enumerate()
            .find_map(|(idx, &i)| finish_row(ctx, a, &elim, i, nonzero).map(|s| (idx, s)))?;
        let (idx, finish) = step;
        let i = elim.remaining.remove(idx);
        apply(ctx, &mut elim, i, finish);
    }
    Some(elim)
}

/// How one remaining row is finished, with its coefficients over the free variables.
enum Finish {
    Pivot {
        p: usize,
        c: Vec<Id>,
        d: Vec<Id>,
    },
    Pair {
        p: usize,
        q: usize,
        rho: Id,
        d: Vec<Id>,
        ab: (Id, Id),
    },
}

/// Whether `e` depends on parameters only (or is a constant).
pub(crate) fn param_only(ctx: &Ctx, e: Id) -> bool {
    ctx.symbols_in(e).iter().all(|&s| {
        matches!(
            ctx.node(s),
            Node::Sym {
                kind: SymbolKind::Parameter,
                ..
            }
        )
    })
}

fn is_zero(ctx: &Ctx, e: Id) -> bool {
    ctx.as_rational(e).is_some_and(|r| r.is_zero())
}

fn finish_row(
    ctx: &mut Ctx,
    a: &Mat,
    elim: &Elimination,
    i: usize,
    nonzero: &dyn Fn(&Ctx, Id) -> bool,
) -> Option<Finish> {
    let row = Mat::new(1, a.cols, a.row(i).to_vec());
    let c: Vec<Id> = row
        .mul(ctx, &elim.e)
        .data
        .into_iter()
        .map(|e| ctx.simplify(e))
        .collect();
    let d = row.mul(ctx, &elim.f).data;
    let usable = |ctx: &Ctx, e: Id| !is_zero(ctx, e) && param_only(ctx, e) && nonzero(ctx, e);
    if let Some(p) = (0..c.len()).find(|&p| usable(ctx, c[p])) {
        return Some(Finish::Pivot { p, c, d });
    }
    let support: Vec<usize> = (0..c.len()).filter(|&j| !is_zero(ctx, c[j])).collect();
    let &[p, q] = support.as_slice() else {
        return None;
    };
    let (ap, aq) = (c[p], c[q]);
    let sq = [ctx.mul2(ap, ap), ctx.mul2(aq, aq)];
    let sum = ctx.add(&sq);
    let rho = ctx.simplify(sum);
    usable(ctx, rho).then_some(Finish::Pair {
        p,
        q,
        rho,
        d,
        ab: (ap, aq),
    })
}

/// Substitute a finished row `i` into `S` and `F`.
fn apply(ctx: &mut Ctx, elim: &mut Elimination, i: usize, finish: Finish) {
    let (n, k) = (elim.e.rows, elim.e.cols);
    let col = |m: &Mat, j: usize| -> Vec<Id> { (0..m.rows).map(|r| m.get(r, j)).collect() };
    // `t`: the particular solution's column (the row's right-hand side `r = h_i − d̂·h` enters
    // as `t r`); `keep`: the free columns after the step, as expressions.
    let (t, d, keep): (Vec<Id>, Vec<Id>, Vec<Vec<Id>>) = match finish {
        Finish::Pivot { p, c, d } => {
            elim.divisors.push(c[p]);
            let one = ctx.one();
            let inv = ctx.div(one, c[p]);
            let sp = col(&elim.e, p);
            let t: Vec<Id> = sp.iter().map(|&x| ctx.mul2(x, inv)).collect();
            let keep = (0..k)
                .filter(|&j| j != p)
                .map(|j| {
                    let sj = col(&elim.e, j);
                    (0..n)
                        .map(|r| {
                            let prod = ctx.mul(&[t[r], c[j]]);
                            ctx.sub(sj[r], prod)
                        })
                        .collect()
                })
                .collect();
            (t, d, keep)
        }
        Finish::Pair { p, q, rho, d, ab } => {
            elim.divisors.push(rho);
            let (a, b) = ab;
            let one = ctx.one();
            let rinv = ctx.div(one, rho);
            let (sp, sq) = (col(&elim.e, p), col(&elim.e, q));
            let t: Vec<Id> = (0..n)
                .map(|r| {
                    let s = [ctx.mul2(sp[r], a), ctx.mul2(sq[r], b)];
                    let s = ctx.add(&s);
                    ctx.mul2(s, rinv)
                })
                .collect();
            let keep = (0..k)
                .filter(|&j| j != q)
                .map(|j| {
                    if j != p {
                        return col(&elim.e, j);
                    }
                    // The kernel direction s (−b, a) in (w_p, w_q).
                    (0..n)
                        .map(|r| {
                            let nb = ctx.mul2(sp[r], b);
                            let pa = ctx.mul2(sq[r], a);
                            ctx.sub(pa, nb)
                        })
                        .collect()
                })
                .collect();
            (t, d, keep)
        }
    };
    let kk = keep.len();
    elim.e = Mat::from_fn(n, kk, |r, j| keep[j][r]);
    let fr = elim.f.cols;
    let mut f = Vec::with_capacity(n * (fr + 1));
    for (r, &tr) in t.iter().enumerate().take(n) {
        for (l, &dl) in d.iter().enumerate().take(fr) {
            let prod = ctx.mul2(tr, dl);
            f.push(ctx.sub(elim.f.get(r, l), prod));
        }
        f.push(tr);
    }
    elim.f = Mat::new(n, fr + 1, f);
    elim.eliminated.push(i);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn always(_: &Ctx, _: Id) -> bool {
        true
    }

    /// `S = E T` as one matrix, for checking.
    fn basis_matrix(ctx: &mut Ctx, b: &Basis) -> Mat {
        b.outer.e.mul(ctx, &b.inner.e)
    }

    fn is_zero_matrix(ctx: &mut Ctx, m: &Mat) -> bool {
        m.data.clone().into_iter().all(|e| {
            let s = ctx.simplify(e);
            is_zero(ctx, s)
        })
    }

    /// The unicycle's rolling row gives the paper's basis: `(cos θ, sin θ, 0)` and `(0, 0, 1)`.
    #[test]
    fn the_unicycle_row_is_a_rotation_pair() {
        let mut ctx = Ctx::new();
        let th = ctx.symbol("theta", SymbolKind::Angle);
        let (s, c) = (ctx.sin(th), ctx.cos(th));
        let z = ctx.zero();
        let mc = ctx.neg(c);
        let a = Mat::new(1, 3, vec![s, mc, z]);
        let b = Basis::try_new(&mut ctx, &a, None, &always).expect("a basis");
        let sm = basis_matrix(&mut ctx, &b);
        let one = ctx.one();
        let want = Mat::new(3, 2, vec![c, z, s, z, z, one]);
        let diff = sm.sub(&mut ctx, &want);
        assert!(is_zero_matrix(&mut ctx, &diff), "{:?}", sm);
        let as_ = a.mul(&mut ctx, &sm);
        assert!(is_zero_matrix(&mut ctx, &as_));
    }

    /// A pivot, then a pair over what the pivot left: `A S = 0`, and the particular solution
    /// solves `A u = h` (`A F = I` in the eliminated rows' order).
    #[test]
    fn pivots_then_pairs_give_a_kernel_and_a_particular_solution() {
        let mut ctx = Ctx::new();
        let th = ctx.symbol("theta", SymbolKind::Angle);
        let x = ctx.symbol("x", SymbolKind::Coordinate);
        let d = ctx.symbol("d", SymbolKind::Parameter);
        let (s, c) = (ctx.sin(th), ctx.cos(th));
        let (z, one) = (ctx.zero(), ctx.one());
        let mc = ctx.neg(c);
        let xs = ctx.mul2(x, s);
        // Row 0: sin θ dx − cos θ dy; row 1: x sin θ dx + dθ·d + dw (pivot 1 on dw, or d).
        let a = Mat::new(2, 4, vec![s, mc, z, z, xs, z, d, one]);
        let b = Basis::try_new(&mut ctx, &a, None, &always).expect("a basis");
        let sm = basis_matrix(&mut ctx, &b);
        assert_eq!(sm.cols, 2, "D has dimension 2");
        let as_ = a.mul(&mut ctx, &sm);
        assert!(is_zero_matrix(&mut ctx, &as_));
        // u = S y + F h with outer = identity here: F = inner.f, columns in `eliminated` order.
        let af = a.mul(&mut ctx, &b.inner.f);
        for (col, &row) in b.inner.eliminated.iter().enumerate() {
            for r in 0..2 {
                let want = if r == row { one } else { z };
                let diff = ctx.sub(af.get(r, col), want);
                let diff = ctx.simplify(diff);
                assert!(is_zero(&ctx, diff), "A F at ({r}, {col})");
            }
        }
    }

    /// Three coefficients on one row, none constant: no basis (the hairy ball).
    #[test]
    fn a_row_with_three_trig_coefficients_has_no_basis() {
        let mut ctx = Ctx::new();
        let th = ctx.symbol("theta", SymbolKind::Angle);
        let (s, c) = (ctx.sin(th), ctx.cos(th));
        let sc = ctx.mul2(s, c);
        let a = Mat::new(1, 3, vec![s, c, sc]);
        assert!(Basis::try_new(&mut ctx, &a, None, &always).is_none());
    }

    /// `a² + b²` must be a nonzero constant: `(sin θ, sin θ)` has `2 sin² θ`, which vanishes.
    #[test]
    fn a_pair_whose_norm_is_not_constant_is_not_finished() {
        let mut ctx = Ctx::new();
        let th = ctx.symbol("theta", SymbolKind::Angle);
        let s = ctx.sin(th);
        let a = Mat::new(1, 2, vec![s, s]);
        assert!(Basis::try_new(&mut ctx, &a, None, &always).is_none());
    }
}
