//! How projections are computed: a closed symbolic form, or a numeric KKT solve in the plan.
//!
//! Every projection in the paper reduces to one operation, the KKT solve
//! `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]`, which is uniquely solvable exactly when `A` has full row
//! rank and `G` is positive definite on `D` (so a degenerate `G` is fine). The closed form
//! `μ = S⁻¹(A G⁻¹ g − h)`, `u = G⁻¹(g − Aᵀμ)` with `S = A G⁻¹ Aᵀ` is used where `G⁻¹` and `S⁻¹`
//! are cheap (a diagonal metric, at most three constraints); otherwise the plan factorises `K`.

use crate::matrix::Mat;
use crate::plan::{FactorId, Step};
use nhpid_sym::{Ctx, Id, SymbolKind};

/// Which projection route a model uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RouteKind {
    /// Closed symbolic forms of `G⁻¹` and `S⁻¹ = (A G⁻¹ Aᵀ)⁻¹`.
    Closed,
    /// A numeric LU factorisation of the KKT matrix in each block that needs it.
    Kkt,
}

impl RouteKind {
    pub fn name(self) -> &'static str {
        match self {
            RouteKind::Closed => "closed",
            RouteKind::Kkt => "kkt",
        }
    }
}

/// Accumulates the steps of one block's plan, naming auxiliary symbols stably (`aux:BLOCK:LABELi`).
pub struct PlanBuilder {
    block: &'static str,
    pub steps: Vec<Step>,
    labels: Vec<String>,
    factors: usize,
}

impl PlanBuilder {
    pub fn new(block: &'static str) -> Self {
        PlanBuilder {
            block,
            steps: Vec::new(),
            labels: Vec::new(),
            factors: 0,
        }
    }

    fn unique_label(&mut self, label: &str) -> String {
        let mut l = label.to_string();
        let mut k = 1;
        while self.labels.contains(&l) {
            k += 1;
            l = format!("{label}{k}");
        }
        self.labels.push(l.clone());
        l
    }

    /// Materialise `exprs` into auxiliary symbols (constants stay constants).
    pub fn compute(&mut self, ctx: &mut Ctx, label: &str, exprs: &[Id]) -> Vec<Id> {
        let label = self.unique_label(label);
        let mut targets = Vec::new();
        let mut values = Vec::new();
        let out = exprs
            .iter()
            .enumerate()
            .map(|(i, &e)| {
                if ctx.is_const(e) {
                    e
                } else {
                    let s = ctx.symbol(
                        &format!("aux:{}:{label}_{i}", self.block),
                        SymbolKind::Auxiliary,
                    );
                    targets.push(s);
                    values.push(e);
                    s
                }
            })
            .collect();
        if !targets.is_empty() {
            self.steps.push(Step::Compute {
                label,
                targets,
                exprs: values,
            });
        }
        out
    }

    /// LU-factorise a `dim × dim` matrix given by expressions.
    pub fn factor(
        &mut self,
        ctx: &mut Ctx,
        label: &str,
        what: &'static str,
        dim: usize,
        entries: &[Id],
    ) -> FactorId {
        let matrix = self.compute(ctx, label, entries);
        let id = FactorId(self.factors);
        self.factors += 1;
        let label = self.unique_label(&format!("{label}_lu"));
        self.steps.push(Step::Factor {
            id,
            label,
            what,
            dim,
            matrix,
        });
        id
    }

    /// `M⁻¹ rhs` with a factorisation; returns the auxiliary symbols of the result.
    pub fn solve(&mut self, ctx: &mut Ctx, factor: FactorId, label: &str, rhs: &[Id]) -> Vec<Id> {
        let rhs = self.compute(ctx, &format!("{label}_rhs"), rhs);
        let label = self.unique_label(label);
        let results: Vec<Id> = (0..rhs.len())
            .map(|i| {
                ctx.symbol(
                    &format!("aux:{}:{label}_{i}", self.block),
                    SymbolKind::Auxiliary,
                )
            })
            .collect();
        self.steps.push(Step::Solve {
            factor,
            rhs,
            results: results.clone(),
        });
        results
    }
}

/// Closed forms shared by every block of a closed-route model.
#[derive(Clone, Debug)]
pub struct ClosedForms {
    pub ginv: Mat,
    pub sinv: Mat,
}

impl ClosedForms {
    /// Closed forms for a diagonal metric with at most three constraints, or `None`.
    pub fn try_new(ctx: &mut Ctx, g: &Mat, a: &Mat) -> Option<ClosedForms> {
        if !g.is_diagonal(ctx) || a.rows > 3 {
            return None;
        }
        let n = g.rows;
        let mut ginv = Mat::zeros(ctx, n, n);
        for i in 0..n {
            let gi = g.get(i, i);
            if ctx.as_rational(gi).is_some_and(|r| r.is_zero()) {
                return None; // degenerate metric: only the KKT route survives it
            }
            let one = ctx.one();
            ginv.data[i * n + i] = ctx.div(one, gi);
        }
        let ag = a.mul(ctx, &ginv);
        let s = ag.mul(ctx, &a.transpose()).map(|e| ctx.simplify(e));
        let sinv = s.inverse_small(ctx)?.map(|e| ctx.simplify(e));
        Some(ClosedForms { ginv, sinv })
    }
}

/// The KKT solver of one block: closed forms, or a lazily created factorisation in the plan.
pub enum Solver<'a> {
    Closed {
        forms: &'a ClosedForms,
        a: &'a Mat,
    },
    Kkt {
        g: &'a Mat,
        a: &'a Mat,
        factor: Option<FactorId>,
    },
}

impl Solver<'_> {
    /// Solve `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]`; `h = None` means zero.
    pub fn kkt(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> (Vec<Id>, Vec<Id>) {
        match self {
            Solver::Closed { forms, a } => {
                let gi = forms.ginv.mul_vec(ctx, g);
                let mut r = a.mul_vec(ctx, &gi);
                if let Some(h) = h {
                    r = crate::matrix::vsub(ctx, &r, h);
                }
                let mu = forms.sinv.mul_vec(ctx, &r);
                let atmu = a.tr_mul_vec(ctx, &mu);
                let diff = crate::matrix::vsub(ctx, g, &atmu);
                let u = forms.ginv.mul_vec(ctx, &diff);
                (u, mu)
            }
            Solver::Kkt { g: gm, a, factor } => {
                let n = gm.rows;
                let m = a.rows;
                let f = match factor {
                    Some(f) => *f,
                    None => {
                        let k = n + m;
                        let mut entries = Vec::with_capacity(k * k);
                        for i in 0..k {
                            for j in 0..k {
                                entries.push(match (i < n, j < n) {
                                    (true, true) => gm.get(i, j),
                                    (true, false) => a.get(j - n, i),
                                    (false, true) => a.get(i - n, j),
                                    (false, false) => ctx.zero(),
                                });
                            }
                        }
                        let f = pb.factor(ctx, "kkt", "KKT", k, &entries);
                        *factor = Some(f);
                        f
                    }
                };
                let mut rhs = g.to_vec();
                match h {
                    Some(h) => rhs.extend_from_slice(h),
                    None => rhs.extend((0..m).map(|_| ctx.zero())),
                }
                let x = pb.solve(ctx, f, label, &rhs);
                (x[..n].to_vec(), x[n..].to_vec())
            }
        }
    }
}

/// `G⁻¹` for the blocks that need it (the explicit `∇_v P_{D*⊥}`): closed or a numeric solve.
pub fn metric_inverse(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    g: &Mat,
    closed: Option<&ClosedForms>,
) -> Mat {
    if let Some(c) = closed {
        return c.ginv.clone();
    }
    let n = g.rows;
    let f = pb.factor(ctx, "metric", "metric", n, &g.data);
    let mut cols = Vec::with_capacity(n);
    for j in 0..n {
        let e: Vec<Id> = (0..n)
            .map(|i| if i == j { ctx.one() } else { ctx.zero() })
            .collect();
        cols.push(pb.solve(ctx, f, "ginv", &e));
    }
    Mat::from_fn(n, n, |i, j| cols[j][i])
}
