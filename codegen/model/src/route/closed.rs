//! The closed route: closed symbolic forms of `G⁻¹` and `S⁻¹ = (A G⁻¹ Aᵀ)⁻¹`, so
//! `μ = S⁻¹(A G⁻¹ g − h)`, `u = G⁻¹(g − Aᵀμ)` (a diagonal metric, at most three constraints).

use super::{
    Prep, Prepared, RouteDef, RouteInfo, RouteKind, SharedFactor, Solve, Solver, Unavailable,
};
use crate::blocks::Geometry;
use crate::factorisation::distribute;
use crate::matrix::Mat;
use crate::plan_builder::PlanBuilder;
use nhpid_sym::{Ctx, Id};

impl RouteKind {
    /// Closed symbolic forms of `G⁻¹` and `S⁻¹ = (A G⁻¹ Aᵀ)⁻¹`.
    pub const CLOSED: RouteKind = RouteKind("closed");
}

pub(super) struct Closed;

impl RouteDef for Closed {
    fn info(&self) -> RouteInfo {
        RouteInfo {
            kind: RouteKind::CLOSED,
            summary: "closed symbolic forms of G⁻¹ and (A G⁻¹ Aᵀ)⁻¹ (a diagonal, invertible metric and at most three constraints)",
            unavailable_code: nhpid_spec::codes::CLOSED_ROUTE_UNAVAILABLE,
        }
    }

    fn prepare(&self, prep: &mut Prep) -> Result<Box<dyn Prepared>, Unavailable> {
        let geo = &*prep.geometry;
        let forms = if geo.metric_invertible {
            ClosedForms::try_new(prep.ctx, &geo.g, &geo.a)
        } else {
            None
        };
        forms
            .map(|f| Box::new(f) as Box<dyn Prepared>)
            .ok_or_else(|| {
                let span = prep.system.metric.span();
                let message = crate::ModelError::ClosedFormUnavailable { span }.to_string();
                let mut d =
                    nhpid_spec::Diagnostic::error(self.info().unavailable_code, &message, span);
                if !prep.geometry.metric_invertible {
                    d = d.with_note("the metric is degenerate: the closed form needs G⁻¹");
                }
                Unavailable {
                    diagnostic: d,
                    has_help: false,
                }
            })
    }
}

impl Prepared for ClosedForms {
    fn kind(&self) -> RouteKind {
        RouteKind::CLOSED
    }

    fn closed_forms(&self) -> Option<&ClosedForms> {
        Some(self)
    }

    fn solver<'a>(&'a self, geometry: &'a Geometry, _: Option<&'a SharedFactor>) -> Solver<'a> {
        Box::new(ClosedSolver::new(self, &geometry.a))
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

/// The KKT solves of a plan through the closed forms.
pub(crate) struct ClosedSolver<'a> {
    forms: &'a ClosedForms,
    a: &'a Mat,
    /// Bind `G⁻¹g` as auxiliaries (one `let` each in generated code) so the solution
    /// `u = G⁻¹g − G⁻¹Aᵀμ` shares them instead of re-expanding the flattened sums.
    name_terms: bool,
}

impl<'a> ClosedSolver<'a> {
    pub(crate) fn new(forms: &'a ClosedForms, a: &'a Mat) -> ClosedSolver<'a> {
        ClosedSolver {
            forms,
            a,
            name_terms: false,
        }
    }
}

impl Solve for ClosedSolver<'_> {
    fn kkt(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> (Vec<Id>, Vec<Id>) {
        let (forms, a) = (self.forms, self.a);
        // G⁻¹ is diagonal here. Distributing it over the terms of g and multiplying it into
        // each Aᵀμ term as one product lets the canonical forms cancel `m⁻¹·m`
        // (`G⁻¹(k_d G v) = k_d v`), which is what a hand derivation does.
        let n = g.len();
        let gi: Vec<Id> = (0..n)
            .map(|k| distribute(ctx, forms.ginv.get(k, k), g[k]))
            .collect();
        let gi = if self.name_terms {
            pb.compute(ctx, &format!("{label}_g"), &gi)
        } else {
            gi
        };
        let mut r = a.mul_vec(ctx, &gi);
        if let Some(h) = h {
            r = crate::matrix::vsub(ctx, &r, h);
        }
        let mu = forms.sinv.mul_vec(ctx, &r);
        let u = (0..n)
            .map(|k| {
                let mut terms = vec![gi[k]];
                for (i, &mi) in mu.iter().enumerate() {
                    let t = ctx.mul(&[forms.ginv.get(k, k), a.get(i, k), mi]);
                    terms.push(ctx.neg(t));
                }
                ctx.add(&terms)
            })
            .collect();
        (u, mu)
    }

    fn name_terms(&mut self) {
        self.name_terms = true;
    }
}
