//! The recursive route: the reduced route's elimination, with `G`, `A` and their derivatives
//! applied through the rates of the spec's `let`s ([`crate::recursion`]) wherever a block
//! solves on the route, so a chain of bodies written as a chain of `let`s costs time linear in
//! its length.

use super::{
    Elimination, Prep, Prepared, RouteDef, RouteInfo, RouteKind, SharedFactor, Solve, Solver,
    Unavailable, full_kkt,
};
use crate::blocks::Geometry;
use crate::factorisation::SharedSystem;
use crate::let_rates::LetRates;
use crate::matrix::Mat;
use crate::plan_builder::PlanBuilder;
use crate::recursion::{Recursion, RecursiveSolver};
use nhpid_sym::{Ctx, Id};

impl RouteKind {
    /// The reduced route's elimination with `G`, `A` and their derivatives applied through the
    /// rates of the spec's `let`s ([`crate::recursion`]) wherever a block solves on the route.
    pub const RECURSIVE: RouteKind = RouteKind("recursive");
}

pub(super) struct Recursive;

/// The elimination the route solves with; the let rates are the geometry's
/// ([`Geometry::lets`], set by [`Recursive::prepare`]).
#[derive(Debug)]
struct OnLets(Elimination);

impl RouteDef for Recursive {
    fn info(&self) -> RouteInfo {
        RouteInfo {
            kind: RouteKind::RECURSIVE,
            summary: "the reduced route's elimination with the metric, the constraints and their derivatives applied through the rates dot(L) of the spec's lets by recursion (a chain of bodies costs time linear in its length)",
            unavailable_code: nhpid_spec::codes::RECURSIVE_ROUTE_UNAVAILABLE,
        }
    }

    fn prepare(&self, prep: &mut Prep) -> Result<Box<dyn Prepared>, Unavailable> {
        let unavailable = |system, why| {
            Unavailable::at_name(
                system,
                nhpid_spec::codes::RECURSIVE_ROUTE_UNAVAILABLE,
                "the recursive projection route is not available for this system",
                why,
            )
        };
        if prep.tracking {
            return Err(unavailable(
                prep.system,
                "a system with a `reference` (the tracking law is built on the other routes)",
            ));
        }
        let Some(elim) = prep.elimination() else {
            return Err(unavailable(prep.system, super::reduced::NO_PIVOT));
        };
        // The same items were lowered for the matrices already, so a lowering error here is
        // unexpected; it is reported in full when the route is asked for.
        match LetRates::try_new(prep.ctx, prep.system, prep.syms, prep.frame) {
            Ok(Some(lets)) => {
                prep.geometry.lets = Some(lets);
                Ok(Box::new(OnLets(elim)))
            }
            Ok(None) => Err(unavailable(
                prep.system,
                "its `let`s give the system no structure to recurse through: the route needs a `kinetic` energy on `R`/`S1` factors, quadratic over the rates of the spec's `let`s, with the rate `dot(L)` of a `let` `L` in it or in a constraint",
            )),
            Err(err) => Err(Unavailable {
                diagnostic: err.to_diagnostic(),
                has_help: true,
            }),
        }
    }
}

fn lets(geometry: &Geometry) -> &LetRates {
    geometry
        .lets
        .as_ref()
        .expect("the recursive route has the let rates")
}

impl Prepared for OnLets {
    fn kind(&self) -> RouteKind {
        RouteKind::RECURSIVE
    }

    fn divisors(&self) -> Vec<Id> {
        self.0.divisors.clone()
    }

    fn solver<'a>(
        &'a self,
        geometry: &'a Geometry,
        shared: Option<&'a SharedFactor>,
    ) -> Solver<'a> {
        Box::new(OnLetsSolver {
            ops: Recursion::new(lets(geometry)),
            solver: RecursiveSolver::new(&self.0, geometry.metric_invertible, shared),
            g: &geometry.g,
            a: &geometry.a,
            definite: geometry.metric_invertible,
        })
    }

    fn shared_system(
        &self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        geometry: &Geometry,
    ) -> Option<SharedSystem> {
        let elim = &self.0;
        let mut rec = Recursion::new(lets(geometry));
        let (_, entries) = crate::recursion::reduced_system(ctx, pb, &mut rec, elim);
        Some(SharedSystem {
            label: "rkkt",
            what: "reduced KKT",
            dim: elim.free_vars.len() + elim.remaining.len(),
            entries,
            definite: geometry.metric_invertible,
        })
    }
}

/// The reduced elimination by forward substitution with the operators of the recursive route
/// (`ops`: `G`, `A`, `Γ`, `X_v A` through the rates of the spec's `let`s), which the blocks
/// solving with it use for those products too (so `G v` is made once per plan).
struct OnLetsSolver<'a> {
    ops: Recursion<'a>,
    solver: RecursiveSolver<'a>,
    g: &'a Mat,
    a: &'a Mat,
    definite: bool,
}

impl Solve for OnLetsSolver<'_> {
    fn primal(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> Vec<Id> {
        self.solver.primal(ctx, pb, &mut self.ops, label, g, h)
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

    fn metric(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        u: &[Id],
        tag: &str,
    ) -> Option<Vec<Id>> {
        Some(self.ops.metric(ctx, pb, u, tag))
    }

    fn christoffel(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        v: (&[Id], &str),
        w: (&[Id], &str),
    ) -> Option<Vec<Id>> {
        Some(self.ops.christoffel(ctx, pb, v, w))
    }

    fn constraint_rate(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        v: (&[Id], &str),
        w: (&[Id], &str),
    ) -> Option<Vec<Id>> {
        Some(self.ops.constraint_rate(ctx, pb, v, w))
    }
}
