//! The kkt route: a factorisation of the whole KKT matrix `[[G, Aᵀ], [A, 0]]` in each block
//! that solves (works for a degenerate metric).

use super::{
    Prep, Prepared, RouteDef, RouteInfo, RouteKind, SharedFactor, Solve, Solver, Unavailable,
};
use crate::blocks::Geometry;
use crate::cost::CostModel;
use crate::factorisation::{Factorisation, kkt_entries};
use crate::ldl::ADJUGATE_MAX;
use crate::matrix::Mat;
use crate::plan_builder::PlanBuilder;
use nhpid_sym::{Ctx, Id};

impl RouteKind {
    /// A numeric factorisation of the KKT matrix in each block that needs it.
    pub const KKT: RouteKind = RouteKind("kkt");
}

pub(super) struct Kkt;

/// The kkt route needs nothing beyond the geometry.
#[derive(Debug)]
struct Full;

impl RouteDef for Kkt {
    fn info(&self) -> RouteInfo {
        RouteInfo {
            kind: RouteKind::KKT,
            summary: "a numeric factorisation of the whole KKT matrix [[G, Aᵀ], [A, 0]] (any system; the metric need be definite only on D)",
            unavailable_code: nhpid_spec::codes::SYMBOLIC,
        }
    }

    fn prepare(&self, _: &mut Prep) -> Result<Box<dyn Prepared>, Unavailable> {
        Ok(Box::new(Full))
    }
}

impl Prepared for Full {
    fn kind(&self) -> RouteKind {
        RouteKind::KKT
    }

    /// Beyond the adjugate's size the right-hand side factorises the `(n + m)`-square KKT
    /// matrix numerically at least once and solves with it at least once ([`KktSolver::kkt`]):
    /// those flops alone, weighed, bound its estimate from below.
    fn lower_bound(&self, geometry: &Geometry, cost: &CostModel) -> u64 {
        let k = geometry.g.rows + geometry.a.rows;
        if k <= ADJUGATE_MAX {
            return 0;
        }
        cost.one_numeric_solve(k)
    }

    fn solver<'a>(&'a self, geometry: &'a Geometry, _: Option<&'a SharedFactor>) -> Solver<'a> {
        Box::new(KktSolver::new(
            &geometry.g,
            &geometry.a,
            geometry.metric_invertible,
        ))
    }
}

/// The KKT solves of a plan with one factorisation of the full system, made on first use.
/// `definite`: `G` is positive definite (not only on `D`), so small systems are factorised
/// straight-line.
pub(crate) struct KktSolver<'a> {
    g: &'a Mat,
    a: &'a Mat,
    definite: bool,
    factor: Option<Factorisation>,
}

impl<'a> KktSolver<'a> {
    pub(crate) fn new(g: &'a Mat, a: &'a Mat, definite: bool) -> KktSolver<'a> {
        KktSolver {
            g,
            a,
            definite,
            factor: None,
        }
    }
}

impl Solve for KktSolver<'_> {
    fn kkt(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> (Vec<Id>, Vec<Id>) {
        let n = self.g.rows;
        let m = self.a.rows;
        if self.factor.is_none() {
            let entries = kkt_entries(ctx, self.g, self.a);
            // The full system stays numeric beyond the adjugate's size: its straight-line
            // `LDLᵀ` is a chain of `n + m` dependent divisions, measured slower than the
            // closed and reduced routes it competes with (the sphere: 80 ns against 40
            // closed), and the reduced route is the small system.
            let f = Factorisation::new(
                ctx,
                pb,
                "kkt",
                "KKT",
                n + m,
                &entries,
                self.definite,
                ADJUGATE_MAX,
            );
            self.factor = Some(f);
        }
        let f = self.factor.as_ref().expect("just set");
        let mut rhs = g.to_vec();
        match h {
            Some(h) => rhs.extend_from_slice(h),
            None => rhs.extend((0..m).map(|_| ctx.zero())),
        }
        let x = f.solve(ctx, pb, label, &rhs);
        (x[..n].to_vec(), x[n..].to_vec())
    }
}
