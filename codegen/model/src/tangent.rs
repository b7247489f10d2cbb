//! Forward-mode time derivatives through a plan (exact, including numeric solves).
//!
//! To differentiate an expression that reads auxiliary symbols, each auxiliary it depends on gets
//! a tangent: a computed auxiliary `t = e` has `ṫ = Σ_s ∂e/∂s · ṡ`; a solve result `K x = b` has
//! `ẋ = K⁻¹ (ḃ − K̇ x)`, one more solve with the same factorisation. Only the auxiliaries the
//! expression actually depends on are differentiated. A product `x = M y` with a bound matrix has
//! `ẋ = Ṁ y + M ẏ`: the second term is one more product with the same matrix.

use crate::plan::{FactorId, MatrixId, Step};
use crate::route::PlanBuilder;
use nhpid_sym::{Ctx, Id};
use nhpid_sym::{HashMap, HashSet};

/// `d/dt e` given the rates of the plan's input symbols (`field`: symbol ↦ rate), appending the
/// solves it needs to `pb`.
pub fn time_derivative(ctx: &mut Ctx, pb: &mut PlanBuilder, e: Id, field: &[(Id, Id)]) -> Id {
    let steps = pb.steps.clone();
    // Backward pass: which auxiliaries does `e` depend on?
    let mut needed: HashSet<Id> = ctx.symbols_in(e).into_iter().collect();
    for step in steps.iter().rev() {
        match step {
            Step::Compute { targets, exprs, .. } => {
                for (t, x) in targets.iter().zip(exprs) {
                    if needed.contains(t) {
                        needed.extend(ctx.symbols_in(*x));
                    }
                }
            }
            Step::Solve {
                factor,
                rhs,
                results,
            } => {
                if results.iter().any(|r| needed.contains(r)) {
                    needed.extend(rhs.iter().copied());
                    needed.extend(results.iter().copied());
                    if let Some(m) = factor_matrix(&steps, *factor) {
                        needed.extend(m.iter().copied());
                    }
                }
            }
            Step::Apply {
                matrix,
                vector,
                results,
                ..
            } => {
                if results.iter().any(|r| needed.contains(r)) {
                    needed.extend(vector.iter().copied());
                    if let Some((_, m)) = bound_matrix(&steps, *matrix) {
                        needed.extend(m.iter().copied());
                    }
                }
            }
            Step::Call { results, .. } => {
                // Called blocks are inputs to the derivative (the closed loop's `v̇`, `ż` as
                // the field), never differentiated themselves.
                assert!(
                    !results.iter().any(|r| needed.contains(r)),
                    "the time derivative does not differentiate through a called block"
                );
            }
            Step::Factor { .. } | Step::Matrix { .. } => {}
        }
    }
    // Forward pass: tangents of the needed auxiliaries, in step order.
    let mut rate_of: HashMap<Id, Id> = field.iter().copied().collect();
    for step in &steps {
        match step {
            Step::Compute { targets, exprs, .. } => {
                for (t, x) in targets.iter().zip(exprs) {
                    if needed.contains(t) {
                        let r = along(ctx, *x, &rate_of);
                        rate_of.insert(*t, r);
                    }
                }
            }
            Step::Solve {
                factor,
                rhs,
                results,
            } => {
                if !results.iter().any(|r| needed.contains(r)) {
                    continue;
                }
                let k = results.len();
                let m = factor_matrix(&steps, *factor).expect("solve follows its factorisation");
                let rate =
                    |ctx: &mut Ctx, s: Id| rate_of.get(&s).copied().unwrap_or_else(|| ctx.zero());
                let r: Vec<Id> = (0..k)
                    .map(|i| {
                        let mut terms = vec![rate(ctx, rhs[i])];
                        for j in 0..k {
                            let kd = rate(ctx, m[i * k + j]);
                            let t = ctx.mul2(kd, results[j]);
                            terms.push(ctx.neg(t));
                        }
                        ctx.add(&terms)
                    })
                    .collect();
                let xdot = pb.solve(ctx, *factor, "tangent", &r);
                for (x, xd) in results.iter().zip(xdot) {
                    rate_of.insert(*x, xd);
                }
            }
            Step::Apply {
                matrix,
                transpose,
                vector,
                results,
            } => {
                if !results.iter().any(|r| needed.contains(r)) {
                    continue;
                }
                let (cols, m) = bound_matrix(&steps, *matrix).expect("product follows its matrix");
                let rate =
                    |ctx: &mut Ctx, s: Id| rate_of.get(&s).copied().unwrap_or_else(|| ctx.zero());
                let ydot: Vec<Id> = vector.iter().map(|&y| rate(ctx, y)).collect();
                let mut xdot = pb.apply(ctx, *matrix, *transpose, "tangent", &ydot);
                // + Ṁ y, entry by entry (`(Ṁᵀ y)_i = Σ_j Ṁ_ji y_j` when transposed).
                for (i, xd) in xdot.iter_mut().enumerate() {
                    let mut terms = vec![*xd];
                    for (j, &y) in vector.iter().enumerate() {
                        let e = if *transpose {
                            m[j * cols + i]
                        } else {
                            m[i * cols + j]
                        };
                        let md = rate(ctx, e);
                        terms.push(ctx.mul2(md, y));
                    }
                    *xd = ctx.add(&terms);
                }
                for (x, xd) in results.iter().zip(xdot) {
                    rate_of.insert(*x, xd);
                }
            }
            Step::Factor { .. } | Step::Matrix { .. } | Step::Call { .. } => {}
        }
    }
    along(ctx, e, &rate_of)
}

/// `Σ_s ∂e/∂s · ṡ` over the symbols `e` reads (the field holds every auxiliary of the plan;
/// differentiating by each would be quadratic in the plan's size).
fn along(ctx: &mut Ctx, e: Id, rate_of: &HashMap<Id, Id>) -> Id {
    let field: Vec<(Id, Id)> = ctx
        .symbols_in(e)
        .into_iter()
        .filter_map(|s| rate_of.get(&s).map(|&r| (s, r)))
        .collect();
    ctx.directional(e, &field)
}

fn bound_matrix(steps: &[Step], id: MatrixId) -> Option<(usize, Vec<Id>)> {
    steps.iter().find_map(|s| match s {
        Step::Matrix {
            id: m,
            cols,
            entries,
            ..
        } if *m == id => Some((*cols, entries.clone())),
        _ => None,
    })
}

fn factor_matrix(steps: &[Step], id: FactorId) -> Option<Vec<Id>> {
    steps.iter().find_map(|s| match s {
        Step::Factor { id: f, matrix, .. } if *f == id => Some(matrix.clone()),
        _ => None,
    })
}
