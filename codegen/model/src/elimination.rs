//! Symbolic elimination of the constraints with a constant pivot (the reduced, null-space and
//! recursive routes start from it).

use crate::matrix::Mat;
use nhpid_sym::{Ctx, Id, SymbolKind};

/// Symbolic elimination of the constraints that have a constant pivot.
///
/// Row `i` of `A u = h` with a coefficient `a_ip` that is a nonzero constant (or depends on
/// parameters only), on a variable `u_p` no earlier elimination touched, gives
/// `u_p = (h_i − Σ_{j≠p} a_ij u_j) / a_ip`. After all such rows, `u = E w + F h_R` over the free
/// variables `w`, and the KKT system shrinks to `[[EᵀGE, (A_S E)ᵀ], [A_S E, 0]]` for the remaining
/// rows `S` — for the N-trailer, from `2N + 4` unknowns to 4 (every hitch row has pivot `d`).
#[derive(Clone, Debug)]
pub struct Elimination {
    /// `n × k`: the free variables' contribution.
    pub e: Mat,
    /// `n × r`: the eliminated rows' right-hand sides' contribution.
    pub f: Mat,
    /// Eliminated rows `R`, in the order of `f`'s columns.
    pub eliminated: Vec<usize>,
    /// The velocity each eliminated row is solved for (its pivot), in the same order (empty
    /// on the null-space route's inner elimination, which also finishes rows by pairs).
    pub pivots: Vec<usize>,
    /// The free velocities `w`, in the order of `e`'s columns (empty there too).
    pub free_vars: Vec<usize>,
    /// Remaining rows `S`.
    pub remaining: Vec<usize>,
    /// The parameter-only expressions the elimination divides by (its pivots, and the
    /// null-space route's `a² + b²`): nonzero at the defaults, checked again when parameters
    /// change at run time ([`crate::Model::check_parameters`]).
    pub divisors: Vec<Id>,
}

impl Elimination {
    /// Eliminate what can be eliminated; `None` when no row has a constant pivot.
    /// `nonzero` decides whether a parameter-only pivot is safe to divide by (at the defaults).
    pub fn try_new(
        ctx: &mut Ctx,
        a: &Mat,
        nonzero: &dyn Fn(&Ctx, Id) -> bool,
    ) -> Option<Elimination> {
        let (m, n) = (a.rows, a.cols);
        let zero = ctx.zero();
        let one = ctx.one();
        // Row k of E and F: u_k = Σ_j e[k][j] w_j + Σ_l f[k][l] h_l.
        let mut e: Vec<Vec<Id>> = (0..n)
            .map(|k| (0..n).map(|j| if j == k { one } else { zero }).collect())
            .collect();
        let mut f: Vec<Vec<Id>> = vec![Vec::new(); n];
        let mut free = vec![true; n];
        let mut touched = vec![false; n];
        let mut eliminated = Vec::new();
        let mut pivots = Vec::new();
        let mut divisors = Vec::new();
        let mut remaining: Vec<usize> = (0..m).collect();
        loop {
            let mut progress = false;
            for idx in 0..remaining.len() {
                let i = remaining[idx];
                let pivot = (0..n).filter(|&p| free[p] && !touched[p]).find_map(|p| {
                    let c = ctx.simplify(a.get(i, p));
                    let param_only = ctx.symbols_in(c).iter().all(|&s| {
                        matches!(
                            ctx.node(s),
                            nhpid_sym::Node::Sym {
                                kind: SymbolKind::Parameter,
                                ..
                            }
                        )
                    });
                    (param_only && nonzero(ctx, c)).then_some((p, c))
                });
                let Some((p, c)) = pivot else { continue };
                divisors.push(c);
                let inv = ctx.div(one, c);
                let minv = ctx.neg(inv);
                let mut row_e = vec![zero; n];
                for j in 0..n {
                    if free[j] && j != p {
                        let terms: Vec<Id> =
                            (0..n).map(|k| ctx.mul2(a.get(i, k), e[k][j])).collect();
                        let cj = ctx.add(&terms);
                        row_e[j] = ctx.mul2(minv, cj);
                    }
                }
                let r = eliminated.len();
                let mut row_f = Vec::with_capacity(r + 1);
                // `l` is a column of `F`, read down every row `k`.
                #[allow(clippy::needless_range_loop)]
                for l in 0..r {
                    let terms: Vec<Id> = (0..n).map(|k| ctx.mul2(a.get(i, k), f[k][l])).collect();
                    let dl = ctx.add(&terms);
                    row_f.push(ctx.mul2(minv, dl));
                }
                row_f.push(inv);
                for row in f.iter_mut() {
                    row.push(zero);
                }
                e[p] = row_e;
                f[p] = row_f;
                free[p] = false;
                for j in 0..n {
                    if free[j] && !ctx.as_rational(e[p][j]).is_some_and(|x| x.is_zero()) {
                        touched[j] = true;
                    }
                }
                eliminated.push(i);
                pivots.push(p);
                remaining.remove(idx);
                progress = true;
                break;
            }
            if !progress {
                break;
            }
        }
        if eliminated.is_empty() {
            return None;
        }
        let cols: Vec<usize> = (0..n).filter(|&j| free[j]).collect();
        let e = Mat::from_fn(n, cols.len(), |k, j| e[k][cols[j]]);
        let r = eliminated.len();
        let f = Mat::from_fn(n, r, |k, l| f[k][l]);
        Some(Elimination {
            e,
            f,
            eliminated,
            pivots,
            free_vars: cols,
            remaining,
            divisors,
        })
    }

    /// Number of free variables `k`.
    pub fn free(&self) -> usize {
        self.e.cols
    }
}
