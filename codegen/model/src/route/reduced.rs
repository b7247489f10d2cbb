//! The reduced route: the constraints with a constant (or parameter-only) pivot eliminated
//! symbolically (`u = E w + F h`, [`Elimination`]), then a small numeric KKT solve of the
//! reduced system `[[EᵀGE, (A_S E)ᵀ], [A_S E, 0]]` for the remaining rows.

use super::{
    Elimination, EliminationSolver, Prep, Prepared, RouteDef, RouteInfo, RouteKind, SharedFactor,
    Solve, Solver, Unavailable, full_kkt,
};
use crate::blocks::Geometry;
use crate::cost::CostModel;
use crate::factorisation::{Factorisation, SharedSystem, kkt_entries};
use crate::ldl::STRAIGHT_LINE_MAX;
use crate::matrix::Mat;
use crate::plan_builder::PlanBuilder;
use nhpid_sym::{Ctx, Id};

impl RouteKind {
    /// Constraints with constant pivots eliminated symbolically (`u = E w + F h`), then a small
    /// numeric KKT solve of the reduced system for the rest.
    pub const REDUCED: RouteKind = RouteKind("reduced");
}

pub(super) struct Reduced;

/// The note of the reduced, null-space and recursive routes when no row has a constant pivot.
pub(super) const NO_PIVOT: &str =
    "no constraint has a coefficient that is a nonzero constant (or a parameter) on a velocity";

impl RouteDef for Reduced {
    fn info(&self) -> RouteInfo {
        RouteInfo {
            kind: RouteKind::REDUCED,
            summary: "the constraints with a constant (or parameter-only) coefficient on a velocity eliminated symbolically, then a small numeric KKT solve",
            unavailable_code: nhpid_spec::codes::REDUCED_ROUTE_UNAVAILABLE,
        }
    }

    fn prepare(&self, prep: &mut Prep) -> Result<Box<dyn Prepared>, Unavailable> {
        match prep.elimination() {
            Some(e) => Ok(Box::new(e)),
            None => Err(Unavailable::at_name(
                prep.system,
                self.info().unavailable_code,
                "the reduced projection route needs a constraint with a constant pivot",
                NO_PIVOT,
            )),
        }
    }
}

impl Prepared for Elimination {
    fn kind(&self) -> RouteKind {
        RouteKind::REDUCED
    }

    fn divisors(&self) -> Vec<Id> {
        self.divisors.clone()
    }

    /// The reduced system `[[EᵀGE, Âᵀ], [Â, 0]]` is factorised straight-line only when `G` is
    /// definite and it has at most [`STRAIGHT_LINE_MAX`] rows ([`Factorisation::new`]);
    /// otherwise the right-hand side factorises it numerically and solves with it at least
    /// once, which bounds its estimate from below as on the kkt route.
    fn lower_bound(&self, geometry: &Geometry, cost: &CostModel) -> u64 {
        let dim = self.free() + self.remaining.len();
        if geometry.metric_invertible && dim <= STRAIGHT_LINE_MAX {
            return 0;
        }
        cost.one_numeric_solve(dim)
    }

    fn solver<'a>(
        &'a self,
        geometry: &'a Geometry,
        shared: Option<&'a SharedFactor>,
    ) -> Solver<'a> {
        Box::new(ReducedSolver::new(self, geometry, shared))
    }

    fn shared_system(
        &self,
        ctx: &mut Ctx,
        _: &mut PlanBuilder,
        geometry: &Geometry,
    ) -> Option<SharedSystem> {
        let system = ReducedSystem::new(ctx, self, &geometry.g, &geometry.a);
        Some(SharedSystem {
            label: "rkkt",
            what: "reduced KKT",
            dim: system.dim,
            entries: system.entries,
            definite: geometry.metric_invertible,
        })
    }
}

/// The KKT solves of a plan on the reduced system; its factorisation is made on first use (or
/// taken from the model's `projection_factor` block), kept with `A_S`.
type ReducedSolver<'a> = EliminationSolver<'a, Elimination, (Factorisation, Mat)>;

impl Solve for ReducedSolver<'_> {
    fn primal(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> Vec<Id> {
        let k = self.data.free();
        if self.factor.is_none() {
            let system = ReducedSystem::new(ctx, self.data, self.g, self.a);
            let f = match self.shared {
                Some(shared) => shared.factorisation(ctx, pb),
                None => Factorisation::new(
                    ctx,
                    pb,
                    "rkkt",
                    "reduced KKT",
                    system.dim,
                    &system.entries,
                    self.definite,
                    STRAIGHT_LINE_MAX,
                ),
            };
            self.factor = Some((f, system.a_s));
        }
        let (f, a_s) = self.factor.as_ref().expect("just set");
        let elim = self.data;
        let ehat = &elim.e;
        // e0 = F h_R; ĝ = Eᵀ(g − G e0); reduced rhs [ĝ; h_S − A_S e0]; u = E w + e0.
        let n = self.g.rows;
        let e0: Vec<Id> = match h {
            Some(h) => {
                let hr: Vec<Id> = elim.eliminated.iter().map(|&i| h[i]).collect();
                elim.f.mul_vec(ctx, &hr)
            }
            None => (0..n).map(|_| ctx.zero()).collect(),
        };
        let ge0 = self.g.mul_vec(ctx, &e0);
        let gr = crate::matrix::vsub(ctx, g, &ge0);
        let mut rhs = ehat.tr_mul_vec(ctx, &gr);
        let ae0 = a_s.mul_vec(ctx, &e0);
        for (r, &i) in elim.remaining.iter().enumerate() {
            let hs = match h {
                Some(h) => h[i],
                None => ctx.zero(),
            };
            rhs.push(ctx.sub(hs, ae0[r]));
        }
        let x = f.solve(ctx, pb, label, &rhs);
        let ew = ehat.mul_vec(ctx, &x[..k]);
        crate::matrix::vadd(ctx, &ew, &e0)
    }

    fn kkt(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> (Vec<Id>, Vec<Id>) {
        full_kkt(ctx, pb, (self.g, self.a, self.definite), label, g, h)
    }
}

/// The reduced KKT system of an elimination, `[[Ĝ, Âᵀ], [Â, 0]]` with `Ĝ = EᵀGE` and
/// `Â = A_S E` (row-major `entries`), and the remaining rows `A_S` its right-hand side reads.
struct ReducedSystem {
    dim: usize,
    entries: Vec<Id>,
    a_s: Mat,
}

impl ReducedSystem {
    fn new(ctx: &mut Ctx, elim: &Elimination, gm: &Mat, a: &Mat) -> ReducedSystem {
        let ge = gm.mul(ctx, &elim.e);
        let ghat = elim.e.transpose().mul(ctx, &ge);
        let s = elim.remaining.len();
        let a_s = Mat::from_fn(s, a.cols, |i, j| a.get(elim.remaining[i], j));
        let ahat = a_s.mul(ctx, &elim.e);
        ReducedSystem {
            dim: elim.free() + s,
            entries: kkt_entries(ctx, &ghat, &ahat),
            a_s,
        }
    }
}
