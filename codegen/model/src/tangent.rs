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
                let mut xdot = if ydot
                    .iter()
                    .all(|&y| ctx.as_rational(y).is_some_and(|r| r.is_zero()))
                {
                    (0..results.len()).map(|_| ctx.zero()).collect()
                } else {
                    pb.apply(ctx, *matrix, *transpose, "tangent", &ydot)
                };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matrix::Mat;
    use nhpid_sym::SymbolKind;

    /// The plan's auxiliaries as explicit expressions of the inputs (computes substituted, dense
    /// products multiplied out), to check a derivative through a plan against the plain one.
    fn inline(ctx: &mut Ctx, steps: &[Step], e: Id) -> Id {
        let mut map: Vec<(Id, Id)> = Vec::new();
        let mut mats: HashMap<MatrixId, (usize, Vec<Id>)> = HashMap::default();
        for s in steps {
            match s {
                Step::Compute { targets, exprs, .. } => {
                    for (t, x) in targets.iter().zip(exprs) {
                        let v = ctx.substitute(*x, &map);
                        map.push((*t, v));
                    }
                }
                Step::Matrix {
                    id, cols, entries, ..
                } => {
                    let es = entries.iter().map(|&x| ctx.substitute(x, &map)).collect();
                    mats.insert(*id, (*cols, es));
                }
                Step::Apply {
                    matrix,
                    transpose,
                    vector,
                    results,
                } => {
                    let (cols, m) = mats[matrix].clone();
                    let v: Vec<Id> = vector.iter().map(|&x| ctx.substitute(x, &map)).collect();
                    for (i, r) in results.iter().enumerate() {
                        let terms: Vec<Id> = v
                            .iter()
                            .enumerate()
                            .map(|(j, &vj)| {
                                let mij = if *transpose {
                                    m[j * cols + i]
                                } else {
                                    m[i * cols + j]
                                };
                                ctx.mul2(mij, vj)
                            })
                            .collect();
                        let sum = ctx.add(&terms);
                        map.push((*r, sum));
                    }
                }
                _ => unreachable!("no solves in this test"),
            }
        }
        ctx.substitute(e, &map)
    }

    #[test]
    fn derivatives_through_dense_products_match_the_multiplied_out_expression() {
        for transpose in [false, true] {
            let mut ctx = Ctx::new();
            let x = ctx.symbol("x", SymbolKind::Coordinate);
            let y = ctx.symbol("y", SymbolKind::Coordinate);
            let (sx, xy, two) = (ctx.sin(x), ctx.mul2(x, y), ctx.int(2));
            let y2 = ctx.powi(y, 2);
            // A 2 × 3 matrix (3 × 2 when transposed) of functions of x, y.
            let m = Mat::new(2, 3, vec![x, two, sx, xy, y2, y]);
            let v: Vec<Id> = if transpose {
                vec![sx, y]
            } else {
                vec![sx, y, xy]
            };
            let mut pb = PlanBuilder::new("test");
            let id = pb.matrix(&mut ctx, "m", &m);
            let r = pb.apply(&mut ctx, id, transpose, "p", &v);
            let terms: Vec<Id> = r.iter().map(|&ri| ctx.mul2(ri, y)).collect();
            let e = ctx.add(&terms);
            let half = ctx.num(nhpid_sym::Rational::new(1, 2).unwrap());
            let field = [(x, ctx.one()), (y, half)];
            let through = time_derivative(&mut ctx, &mut pb, e, &field);
            let through = inline(&mut ctx, &pb.steps, through);
            let explicit = inline(&mut ctx, &pb.steps, e);
            let plain = ctx.directional(explicit, &field);
            let at = |ctx: &Ctx, f: Id| ctx.eval(f, &|s| if s == x { 0.3 } else { -0.7 });
            let (a, b) = (at(&ctx, through), at(&ctx, plain));
            assert!((a - b).abs() < 1e-12, "transpose {transpose}: {a} vs {b}");
            assert!(b.abs() > 1e-3, "a derivative that could not tell");
        }
    }
}
