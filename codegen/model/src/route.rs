//! Projection routes: how a model computes the KKT solves every projection reduces to, one
//! implementation per file under `route/`, listed in one [`TABLE`].
//!
//! Every projection in the paper reduces to one operation, the KKT solve
//! `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]`, which is uniquely solvable exactly when `A` has full row
//! rank and `G` is positive definite on `D` (so a degenerate `G` is fine). A route is one way
//! of doing it: closed symbolic forms (`closed`), a numeric factorisation of the whole system
//! (`kkt`), a symbolic elimination of the constant-pivot rows then a small numeric system
//! (`reduced`), a symbolic basis of `D` (`nullspace`), or the elimination applied through the
//! rates of the spec's `let`s (`recursive`).
//!
//! A route ([`RouteDef`]) says whether it is available for a system and why not
//! ([`RouteDef::prepare`]), bounds its cost from below without building the closed loop
//! ([`Prepared::lower_bound`], so `auto` need not build every candidate), and provides the
//! blocks' solver ([`Prepared::solver`]). `auto`, `--route`, `option projection`, `check`'s
//! report and the "route unavailable" diagnostics all read [`TABLE`]
//! (docs/model.md, "Adding a route").

mod closed;
mod kkt;
mod nullspace;
mod recursive;
mod reduced;

pub use crate::elimination::Elimination;
pub use crate::factorisation::{Factorisation, SharedFactor};
pub(crate) use crate::factorisation::{SIMPLIFY_BUDGET, SharedSystem, kkt_entries, metric_inverse};
pub use crate::plan_builder::PlanBuilder;
pub use closed::ClosedForms;
pub(crate) use closed::ClosedSolver;
pub(crate) use kkt::KktSolver;

use crate::blocks::Geometry;
use crate::cost::CostModel;
use crate::frame::Frame;
use crate::matrix::Mat;
use crate::symbols::StateSymbols;
use nhpid_spec::{Diagnostic, System};
use nhpid_sym::{Ctx, Id};

/// Which projection route a model uses: a row of [`TABLE`], named by the spec language's word
/// for it (`option projection = …`, `--route`). Each route's file defines its constant
/// (`RouteKind::KKT` in `route/kkt.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RouteKind(&'static str);

/// Every route, in the order `auto` breaks ties in (closed first) and `check` reports them.
/// Adding a route: one file under `route/` implementing [`RouteDef`], and its row here.
pub(crate) static TABLE: &[&dyn RouteDef] = &[
    &closed::Closed,
    &kkt::Kkt,
    &reduced::Reduced,
    &nullspace::NullSpace,
    &recursive::Recursive,
];

impl RouteKind {
    /// Every route, in [`TABLE`] order.
    ///
    /// ```
    /// use nhpid_model::RouteKind;
    /// for r in RouteKind::all() {
    ///     assert_eq!(r.name().parse::<RouteKind>(), Ok(r));
    /// }
    /// assert!("fastest".parse::<RouteKind>().is_err());
    /// assert_eq!(RouteKind::requested(&nhpid_spec::ProjectionRoute::Auto), Ok(None));
    /// ```
    pub fn all() -> impl Iterator<Item = RouteKind> {
        TABLE.iter().map(|r| r.info().kind)
    }

    /// The spec language's word for the route (`option projection = …`, `--route`).
    pub fn name(self) -> &'static str {
        self.0
    }

    /// One line on what the route does (`--route`'s help, docs/model.md).
    pub fn summary(self) -> &'static str {
        self.def().info().summary
    }

    /// The diagnostic code of forcing the route where it is unavailable.
    pub fn unavailable_code(self) -> &'static str {
        self.def().info().unavailable_code
    }

    /// The route a spec's `option projection` asks for (`None`: auto). A name that is no
    /// route of the [`TABLE`] is refused at its span, with the closest route's name as help
    /// (the spec language accepts any name: the table is the one list of routes).
    pub fn requested(
        p: &nhpid_spec::ProjectionRoute,
    ) -> Result<Option<RouteKind>, Vec<Diagnostic>> {
        let name = match p {
            nhpid_spec::ProjectionRoute::Auto => return Ok(None),
            nhpid_spec::ProjectionRoute::Named(name) => name,
        };
        if let Some(r) = RouteKind::all().find(|r| r.name() == name.value) {
            return Ok(Some(r));
        }
        let names: Vec<&str> = RouteKind::all().map(RouteKind::name).collect();
        let listed: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
        let mut d = Diagnostic::error(
            nhpid_spec::codes::BAD_OPTION_VALUE,
            format!("`{}` is not a projection route", name.value),
            name.span,
        )
        .with_label("no route of this name")
        .with_note(&format!(
            "`projection` is `auto` or one of the routes {}",
            listed.join(", ")
        ));
        if let Some(s) = nhpid_spec::closest(&name.value, names.iter().copied()) {
            d = d.with_help(&format!("did you mean `{s}`?"));
        }
        Err(vec![d])
    }

    pub(crate) fn def(self) -> &'static dyn RouteDef {
        *TABLE
            .iter()
            .find(|r| r.info().kind == self)
            .expect("every RouteKind is a row of the table")
    }
}

impl std::str::FromStr for RouteKind {
    type Err = String;

    /// A route's name (`closed`, `kkt`, …: [`RouteKind::all`]).
    fn from_str(s: &str) -> Result<RouteKind, String> {
        RouteKind::all().find(|r| r.name() == s).ok_or_else(|| {
            let names: Vec<&str> = RouteKind::all().map(RouteKind::name).collect();
            format!("unknown projection route `{s}` ({})", names.join(", "))
        })
    }
}

/// What a route's preparation reads and may extend: the arena, the checked system and its
/// lowered geometry, and the elimination of the constant-pivot rows, which several routes
/// start from (made once, on first use).
pub(crate) struct Prep<'a> {
    pub ctx: &'a mut Ctx,
    pub system: &'a System,
    pub syms: &'a StateSymbols,
    pub frame: &'a Frame,
    pub geometry: &'a mut Geometry,
    /// The system tracks a `reference`.
    pub tracking: bool,
    /// The route was asked for (a failure is then reported in full, not only as "unavailable").
    pub forced: bool,
    elimination: Option<Option<Elimination>>,
}

impl<'a> Prep<'a> {
    pub fn new(
        ctx: &'a mut Ctx,
        system: &'a System,
        syms: &'a StateSymbols,
        frame: &'a Frame,
        geometry: &'a mut Geometry,
        tracking: bool,
    ) -> Prep<'a> {
        Prep {
            ctx,
            system,
            syms,
            frame,
            geometry,
            tracking,
            forced: false,
            elimination: None,
        }
    }

    /// Whether a parameter-only expression is safe to divide by: finite and nonzero at the
    /// parameters' defaults.
    pub fn nonzero(&self) -> impl Fn(&Ctx, Id) -> bool + use<> {
        let defaults: Vec<(Id, f64)> = self
            .syms
            .params
            .iter()
            .zip(&self.system.params)
            .map(|(s, p)| (*s, p.default.to_f64()))
            .collect();
        move |ctx: &Ctx, e: Id| {
            let x = ctx.eval(e, &|s| {
                defaults
                    .iter()
                    .find(|(t, _)| *t == s)
                    .map_or(f64::NAN, |(_, x)| *x)
            });
            x.is_finite() && x != 0.0
        }
    }

    /// The elimination of the constraints with a constant pivot (`None`: no such row).
    pub fn elimination(&mut self) -> Option<Elimination> {
        if self.elimination.is_none() {
            let nonzero = self.nonzero();
            let e = Elimination::try_new(self.ctx, &self.geometry.a, &nonzero);
            self.elimination = Some(e);
        }
        self.elimination.clone().flatten()
    }
}

/// Why a route is unavailable for a system: the diagnostic forcing it gives.
pub(crate) struct Unavailable {
    /// The complete diagnostic (code, message, location, note); [`crate::Model`] adds the
    /// help naming the routes the system has.
    pub diagnostic: Diagnostic,
    /// Whether the diagnostic already carries its own help (a symbolic failure's does not
    /// need the list of routes).
    pub has_help: bool,
}

impl Unavailable {
    /// `code` at the system's name, with `message` and the reason as its note.
    pub fn at_name(system: &System, code: &'static str, message: &str, why: &str) -> Unavailable {
        Unavailable {
            diagnostic: Diagnostic::error(code, message, system.name_span).with_note(why),
            has_help: false,
        }
    }
}

/// What a route says about itself: its name, one line on what it does, and the diagnostic
/// code of forcing it where [`RouteDef::prepare`] refuses it.
pub(crate) struct RouteInfo {
    pub kind: RouteKind,
    pub summary: &'static str,
    pub unavailable_code: &'static str,
}

/// One projection route: its name, whether (and with what data) it exists for a system, and
/// what it gives the blocks. One implementation per file under `route/`, one row in [`TABLE`].
pub(crate) trait RouteDef: Sync {
    /// The route's name, what it does and its diagnostic code.
    fn info(&self) -> RouteInfo;

    /// The route's data for this system, or why the route is unavailable. Called in
    /// [`TABLE`] order; must not build the closed loop (the model does, for the candidates
    /// whose [`Prepared::lower_bound`] can still win).
    // `Unavailable` carries the diagnostic shown when the route is forced; it is built once per
    // unavailable route, so its size costs nothing worth boxing for.
    #[allow(clippy::result_large_err)]
    fn prepare(&self, prep: &mut Prep) -> Result<Box<dyn Prepared>, Unavailable>;
}

/// A route prepared for one system: what the blocks are built with.
pub(crate) trait Prepared: std::fmt::Debug {
    /// The route.
    fn kind(&self) -> RouteKind;

    /// The parameter-only expressions the route divides by symbolically (re-checked when
    /// parameters change at run time, [`crate::Model::check_parameters`]).
    fn divisors(&self) -> Vec<Id> {
        Vec::new()
    }

    /// The closed forms `G⁻¹`, `S⁻¹`, on the closed route (the blocks print the paper's
    /// matrices with them).
    fn closed_forms(&self) -> Option<&ClosedForms> {
        None
    }

    /// A lower bound of the estimate `auto` minimises ([`crate::RouteCost::estimate`]) for
    /// the closed-loop right-hand side on this route, without building it: the route is not
    /// built when another's estimate is already lower (`0`: no bound, always built).
    fn lower_bound(&self, _geometry: &Geometry, _cost: &CostModel) -> u64 {
        0
    }

    /// The KKT solver one block's plan uses on this route (`shared`: the model's
    /// `projection_factor` block, for the routes that share a factorisation).
    fn solver<'a>(&'a self, geometry: &'a Geometry, shared: Option<&'a SharedFactor>)
    -> Solver<'a>;

    /// The system every block's primal solves share, factorised once in the model's
    /// `projection_factor` block (`None`: nothing to share).
    fn shared_system(
        &self,
        _ctx: &mut Ctx,
        _pb: &mut PlanBuilder,
        _geometry: &Geometry,
    ) -> Option<SharedSystem> {
        None
    }
}

/// A prepared route, as the model holds it.
pub(crate) type Route = Box<dyn Prepared>;

/// The KKT solver of one block's plan ([`Prepared::solver`]).
pub(crate) type Solver<'a> = Box<dyn Solve + 'a>;

/// The KKT solves of one block's plan on one route; the factorisation a route needs is made
/// in the plan on first use.
pub(crate) trait Solve {
    /// The primal part `u` of `[[G, Aᵀ], [A, 0]] [u; μ] = [g; h]` (`h = None`: zero), all that
    /// most blocks need. By default the primal part of [`kkt`](Self::kkt); a route whose
    /// reduced system can give `u` without the multipliers overrides it.
    fn primal(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> Vec<Id> {
        self.kkt(ctx, pb, label, g, h).0
    }

    /// `(u, μ)`. Routes whose reduced system has no multipliers solve the full one (blocks
    /// that need multipliers ask for a full solver up front).
    fn kkt(
        &mut self,
        ctx: &mut Ctx,
        pb: &mut PlanBuilder,
        label: &str,
        g: &[Id],
        h: Option<&[Id]>,
    ) -> (Vec<Id>, Vec<Id>);

    /// `G u` through the route's own operators (`tag` names the auxiliaries); `None`: the
    /// blocks multiply by the metric.
    fn metric(
        &mut self,
        _ctx: &mut Ctx,
        _pb: &mut PlanBuilder,
        _u: &[Id],
        _tag: &str,
    ) -> Option<Vec<Id>> {
        None
    }

    /// `Γ(v, w)` through the route's own operators; `None`: the blocks contract the metric.
    fn christoffel(
        &mut self,
        _ctx: &mut Ctx,
        _pb: &mut PlanBuilder,
        _v: (&[Id], &str),
        _w: (&[Id], &str),
    ) -> Option<Vec<Id>> {
        None
    }

    /// `(X_v A) w` through the route's own operators; `None`: the blocks use `Ȧ`.
    fn constraint_rate(
        &mut self,
        _ctx: &mut Ctx,
        _pb: &mut PlanBuilder,
        _v: (&[Id], &str),
        _w: (&[Id], &str),
    ) -> Option<Vec<Id>> {
        None
    }

    /// Bind `G⁻¹g` as auxiliaries in the right-hand side (the closed route; others ignore it).
    fn name_terms(&mut self) {}
}

/// A solver on a symbolic elimination (the reduced route's `Elimination`, the null-space
/// route's `Basis`): the route's data, the geometry's `G` and `A`, and the factorisation of the
/// route's small system (`F`), made on first use or taken from `shared`, the model's
/// `projection_factor` block. Each route implements [`Solve`] on its own instance.
pub(crate) struct EliminationSolver<'a, D, F> {
    pub data: &'a D,
    pub g: &'a Mat,
    pub a: &'a Mat,
    /// Whether `G` itself is positive definite: the full-system fallback for multipliers
    /// reads it.
    pub definite: bool,
    pub factor: Option<F>,
    pub shared: Option<&'a SharedFactor>,
}

impl<'a, D, F> EliminationSolver<'a, D, F> {
    pub fn new(
        data: &'a D,
        geometry: &'a Geometry,
        shared: Option<&'a SharedFactor>,
    ) -> EliminationSolver<'a, D, F> {
        EliminationSolver {
            data,
            g: &geometry.g,
            a: &geometry.a,
            definite: geometry.metric_invertible,
            factor: None,
            shared,
        }
    }
}

/// The full KKT solve `(u, μ)` with a factorisation made for this one solve: the multipliers
/// of the routes whose own system has none.
pub(crate) fn full_kkt(
    ctx: &mut Ctx,
    pb: &mut PlanBuilder,
    (gm, a, definite): (&Mat, &Mat, bool),
    label: &str,
    g: &[Id],
    h: Option<&[Id]>,
) -> (Vec<Id>, Vec<Id>) {
    KktSolver::new(gm, a, definite).kkt(ctx, pb, label, g, h)
}
