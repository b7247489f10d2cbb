//! The null-space route: every constraint eliminated symbolically (constant pivots, then
//! two-coefficient rows `a·dx + b·dy` with `a² + b²` constant) into a basis `S = E T` of `D`
//! ([`crate::nullspace`]), and the `k × k` reduced metric `SᵀGS` solved in closed form.

use super::{
    EliminationSolver, Prep, Prepared, RouteDef, RouteInfo, RouteKind, SharedFactor, Solve, Solver,
    Unavailable, full_kkt,
};
use crate::blocks::Geometry;
use crate::factorisation::{Factorisation, SharedSystem};
use crate::ldl::STRAIGHT_LINE_MAX;
use crate::matrix::Mat;
use crate::nullspace::Basis;
use crate::plan_builder::PlanBuilder;
use nhpid_sym::{Ctx, Id};

impl RouteKind {
    /// Every constraint eliminated: a symbolic basis `S` of `D` (`u = S w + F h`), and the
    /// `k × k` reduced metric `SᵀGS` solved in closed form ([`crate::nullspace`]).
    pub const NULL_SPACE: RouteKind = RouteKind("nullspace");
}

pub(super) struct NullSpace;

impl RouteDef for NullSpace {
    fn info(&self) -> RouteInfo {
        RouteInfo {
            kind: RouteKind::NULL_SPACE,
            summary: "every constraint eliminated symbolically into a basis S of D (constant pivots, then rows a·dx + b·dy with a² + b² constant), and the small metric SᵀGS solved in closed form",
            unavailable_code: nhpid_spec::codes::NULL_SPACE_ROUTE_UNAVAILABLE,
        }
    }

    fn prepare(&self, prep: &mut Prep) -> Result<Box<dyn Prepared>, Unavailable> {
        let elimination = prep.elimination();
        let nonzero = prep.nonzero();
        let basis = Basis::try_new(prep.ctx, &prep.geometry.a, elimination.as_ref(), &nonzero);
        // The basis search's own arithmetic failure (a simplification overflowing) only
        // means there is no basis; forced, it is reported as it is.
        if let Some(err) = prep.ctx.take_error() {
            return Err(Unavailable {
                diagnostic: crate::model::symbolic_error(prep.system, &err),
                has_help: true,
            });
        }
        match basis {
            Some(b) => Ok(Box::new(b)),
            None => Err(Unavailable::at_name(
                prep.system,
                self.info().unavailable_code,
                "the null-space projection route needs a symbolic basis of the distribution",
                "every constraint must be solvable for a velocity through a constant (or parameter) pivot, or have exactly two coefficients (a, b) with a² + b² constant, like sin θ·dx − cos θ·dy",
            )),
        }
    }
}

impl Prepared for Basis {
    fn kind(&self) -> RouteKind {
        RouteKind::NULL_SPACE
    }

    fn divisors(&self) -> Vec<Id> {
        [&self.outer.divisors[..], &self.inner.divisors[..]].concat()
    }

    fn solver<'a>(
        &'a self,
        geometry: &'a Geometry,
        shared: Option<&'a SharedFactor>,
    ) -> Solver<'a> {
        Box::new(BasisSolver::new(self, geometry, shared))
    }

    fn shared_system(
        &self,
        ctx: &mut Ctx,
        _: &mut PlanBuilder,
        geometry: &Geometry,
    ) -> Option<SharedSystem> {
        let system = BasisSystem::new(ctx, self, &geometry.g, &geometry.a);
        if system.diagonal_params {
            return None; // divided by in place
        }
        Some(SharedSystem {
            label: "basis",
            what: "reduced metric",
            dim: system.m.rows,
            entries: system.m.data,
            definite: true,
        })
    }
}

/// The KKT solves of a plan through the basis; the `k × k` reduced metric `TᵀĜT` is
/// factorised on first use, kept with `Ĝ = EᵀGE` and `A_S`.
type BasisSolver<'a> = EliminationSolver<'a, Basis, (Factorisation, Mat, Mat)>;

impl Solve for BasisSolver<'_> {
    fn primal(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> Vec<Id> {
        if self.factor.is_none() {
            let system = BasisSystem::new(ctx, self.data, self.g, self.a);
            let f = match self.shared {
                Some(shared) => shared.factorisation(ctx, pb),
                None => system.factorise(ctx, pb),
            };
            self.factor = Some((f, system.ghat, system.a_s));
        }
        basis_primal(ctx, pb, label, self.data, self.g, &self.factor, g, h)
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

/// The primal part of a KKT solve through a basis `S = E T` of `D`:
/// `e0 = F h_R`, `r_S = h_S − A_S e0`, `w0 = P r_S`, then `TᵀĜT y = Tᵀ(Eᵀ(g − G e0) − Ĝ w0)`,
/// `u = E (T y + w0) + e0`, with `factor` the factorisation of `TᵀĜT`, `Ĝ` and `A_S`.
#[allow(clippy::too_many_arguments)]
fn basis_primal(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    label: &str,
    basis: &Basis,
    gm: &Mat,
    factor: &Option<(Factorisation, Mat, Mat)>,
    g: &[Id],
    h: Option<&[Id]>,
) -> Vec<Id> {
    let (outer, inner) = (&basis.outer, &basis.inner);
    let (f, ghat, a_s) = factor.as_ref().expect("just set");
    let n = gm.rows;
    let zero = ctx.zero();
    let (e0, w0) = match h {
        Some(h) => {
            let hr: Vec<Id> = outer.eliminated.iter().map(|&i| h[i]).collect();
            let e0 = outer.f.mul_vec(ctx, &hr);
            let ae0 = a_s.mul_vec(ctx, &e0);
            let rs: Vec<Id> = inner
                .eliminated
                .iter()
                .map(|&r| ctx.sub(h[outer.remaining[r]], ae0[r]))
                .collect();
            (e0, inner.f.mul_vec(ctx, &rs))
        }
        None => (vec![zero; n], vec![zero; outer.e.cols]),
    };
    let ge0 = gm.mul_vec(ctx, &e0);
    let gr = crate::matrix::vsub(ctx, g, &ge0);
    let ghat_r = outer.e.tr_mul_vec(ctx, &gr);
    let gw0 = ghat.mul_vec(ctx, &w0);
    let red = crate::matrix::vsub(ctx, &ghat_r, &gw0);
    let rhs = inner.e.tr_mul_vec(ctx, &red);
    let y = f.solve(ctx, pb, label, &rhs);
    let ty = inner.e.mul_vec(ctx, &y);
    let w = crate::matrix::vadd(ctx, &ty, &w0);
    let ew = outer.e.mul_vec(ctx, &w);
    crate::matrix::vadd(ctx, &ew, &e0)
}

/// The null-space route's reduced metric `TᵀĜT` (`m`), with `Ĝ = EᵀGE` and `A_S`, which the
/// right-hand side reads.
struct BasisSystem {
    m: Mat,
    ghat: Mat,
    a_s: Mat,
    /// `m` is diagonal with parameter-only entries: solved by division, no plan step.
    diagonal_params: bool,
}

impl BasisSystem {
    fn new(ctx: &mut Ctx, basis: &Basis, gm: &Mat, a: &Mat) -> BasisSystem {
        let (outer, inner) = (&basis.outer, &basis.inner);
        let ge = gm.mul(ctx, &outer.e);
        let ghat = outer.e.transpose().mul(ctx, &ge);
        let gt = ghat.mul(ctx, &inner.e);
        // Small, and its entries often simplify (the unicycle's `m cos²θ + m sin²θ = m`). The
        // trig normal form expands products, which for long entries (the N-trailer's, 400
        // flops at N = 3) costs more time than it saves, and flops: keep the cheaper, and try
        // only short entries.
        let m = inner.e.transpose().mul(ctx, &gt);
        let plain = crate::factorisation::flops(ctx, &m.data);
        let m = if plain <= crate::factorisation::SIMPLIFY_MAX_FLOPS {
            let simple = m.map(|e| ctx.simplify(e));
            if crate::factorisation::flops(ctx, &simple.data) < plain {
                simple
            } else {
                m
            }
        } else {
            m
        };
        let s = outer.remaining.len();
        let a_s = Mat::from_fn(s, a.cols, |i, j| a.get(outer.remaining[i], j));
        let k = m.rows;
        let diagonal_params =
            m.is_diagonal(ctx) && (0..k).all(|i| crate::nullspace::param_only(ctx, m.get(i, i)));
        BasisSystem {
            m,
            ghat,
            a_s,
            diagonal_params,
        }
    }

    /// The factorisation of `TᵀĜT` in `pb` (positive definite whatever `G` is).
    fn factorise(&self, ctx: &mut Ctx, pb: &mut PlanBuilder) -> Factorisation {
        let k = self.m.rows;
        if self.diagonal_params {
            Factorisation::Diagonal((0..k).map(|i| self.m.get(i, i)).collect())
        } else {
            Factorisation::new(
                ctx,
                pb,
                "basis",
                "reduced metric",
                k,
                &self.m.data,
                true,
                STRAIGHT_LINE_MAX,
            )
        }
    }
}
