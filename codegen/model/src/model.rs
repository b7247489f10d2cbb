//! The model: a checked system's geometry, its blocks, and the projection route chosen by flops.

use crate::blocks::{Builder, Geometry};
use crate::checks;
use crate::cost::CostModel;
use crate::error::ModelError;
use crate::frame::Frame;
use crate::lower::Lowerer;
use crate::matrix::Mat;
use crate::plan::{Block, BlockKind, Step};
use crate::programs::{Programs, block_program};
use crate::reference::ReferenceMotion;
use crate::route::{Route, RouteKind, SharedFactor};
use crate::symbols::StateSymbols;
use crate::tracking::Tracking;
use nhpid_spec::{Diagnostic, Metric, Severity, System};
use nhpid_sym::{Ctx, Id, Program};

/// Options that override the spec's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelOptions {
    /// Force a projection route (`None`: the spec's `option projection`, which defaults to auto).
    pub route: Option<RouteKind>,
    /// Skip the numeric checks at sample configurations.
    pub skip_checks: bool,
    /// Leave sums flat instead of pulling common factors out of them ([`Ctx::factor_common`];
    /// for comparisons: the factored form is the default and never costs more counted flops on
    /// the shipped specs, which a test checks block by block).
    pub keep_flat_sums: bool,
    /// How `auto` weighs the operations of each route ([`CostModel::CALIBRATED`] by default).
    pub cost: CostModel,
    /// Which blocks to build on the chosen route (every block by default).
    pub blocks: Blocks,
}

/// Which blocks [`Model::new`] builds on the chosen route: a command builds what it reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Blocks {
    /// Every block ([`BlockKind::ALL`]).
    #[default]
    All,
    /// Every block generated code prints: all but `christoffel` (the others contract the
    /// metric's derivatives themselves; `nhpid generate`).
    Emitted,
    /// The closed-loop right-hand side alone, which the route choice builds and costs anyway
    /// (`nhpid check`'s report: the route, its cost, the geometry).
    Rhs,
}

/// Counted cost of the closed-loop right-hand side under one route.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RouteCost {
    /// The route.
    pub route: RouteKind,
    /// Flops of the straight-line program after CSE (the sym cost model).
    pub program_flops: u64,
    /// Flops of numeric factorisations and solves.
    pub solve_flops: u64,
    /// The estimate `auto` minimises: both parts weighed by the cost model, rounded; for a
    /// route not built, a lower bound of it.
    pub estimate: u64,
    /// Whether the route's right-hand side was built and costed. `auto` leaves out a route
    /// whose lower bound ([`RouteCost::bound`]) already exceeds a built route's estimate: its
    /// flops are then `0`.
    pub built: bool,
    /// The lower bound of `estimate` the route gave before it was built (from the system's
    /// dimensions and the route's prepared data; `0`: no bound). Never above `estimate` for a
    /// built route, which a test checks on every shipped spec.
    pub bound: u64,
}

impl RouteCost {
    /// Counted flops of both parts (what the summaries print; `estimate` is what `auto` compares).
    pub fn total(&self) -> u64 {
        self.program_flops + self.solve_flops
    }
}

/// The closed-loop model of one system.
pub struct Model {
    system: System,
    ctx: Ctx,
    syms: StateSymbols,
    frame: Frame,
    geometry: Geometry,
    route: RouteKind,
    route_costs: Vec<RouteCost>,
    blocks: Vec<Block>,
    warnings: Vec<Diagnostic>,
    /// Each block's straight-line program, built once ([`Model::program`]).
    programs: Programs,
    /// The chosen route's parameter-only divisors ([`crate::route::Route::divisors`]).
    divisors: Vec<Id>,
    /// The tracking law's ingredients, for a system with a `reference`.
    tracking: Option<Tracking>,
}

impl Model {
    /// The tracking ingredients (`V(E)`, `η_r`, the reference motion) of a system with a
    /// `reference` item; `None` for regulation. With a reference the geometry's `morse` and `dv`
    /// are those at the tracking error, and the blocks that read them take the time `t`.
    pub fn tracking(&self) -> Option<&Tracking> {
        self.tracking.as_ref()
    }

    /// The checked system the model was built from.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The expression arena every block's expressions live in (the blocks' ids are only
    /// meaningful in it; [`Model::ctx_mut`] adds expressions to it).
    pub fn ctx(&self) -> &Ctx {
        &self.ctx
    }

    /// The expression arena, to build expressions in it (a test's expected closed form, which
    /// must live in the blocks' arena to compare by id). Safe for the model: the arena is
    /// append-only and hash-consed, so the blocks' ids and the cached programs stay valid.
    pub fn ctx_mut(&mut self) -> &mut Ctx {
        &mut self.ctx
    }

    /// The symbols of the state, parameters and inputs (the blocks' input groups).
    pub fn syms(&self) -> &StateSymbols {
        &self.syms
    }

    /// The frame `X_a` of the configuration space.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// The lowered geometry: metric, constraints, inputs, Morse function and potential.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The projection route the blocks are built with (the forced one, or the cheapest under
    /// [`ModelOptions::cost`]).
    pub fn route(&self) -> RouteKind {
        self.route
    }

    /// The right-hand side's cost under each route available for the system (the chosen one
    /// included; under `auto` every available route, under a forced route that one), in table
    /// order ([`RouteKind::all`]); [`RouteCost::built`] tells the costed from the bounded.
    pub fn route_costs(&self) -> &[RouteCost] {
        &self.route_costs
    }

    /// Every block of the model ([`ModelOptions::blocks`] says which), in [`BlockKind::ALL`]
    /// order; [`Model::block`] finds one by kind.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Warnings from the numeric checks (errors abort construction).
    pub fn warnings(&self) -> &[Diagnostic] {
        &self.warnings
    }

    /// The parameter-only expressions the chosen route divides by (empty on the closed and kkt
    /// routes): nonzero at the defaults, re-checked by [`Model::check_parameters`].
    pub fn divisors(&self) -> &[Id] {
        &self.divisors
    }

    /// Derive the model of a checked system. Errors are spec diagnostics.
    ///
    /// ```
    /// use nhpid_model::{Model, ModelOptions, RouteKind};
    /// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
    /// let sys = nhpid_spec::load(&src).unwrap().system;
    /// let model = Model::new(&sys, &ModelOptions::default()).unwrap();
    /// assert_eq!((model.dim(), model.constraint_count()), (3, 1));
    /// assert_eq!(model.route(), RouteKind::CLOSED);
    /// // A forced route is honoured, or refused with a diagnostic.
    /// let kkt = ModelOptions { route: Some(RouteKind::KKT), ..Default::default() };
    /// assert_eq!(Model::new(&sys, &kkt).unwrap().route(), RouteKind::KKT);
    /// ```
    pub fn new(system: &System, options: &ModelOptions) -> Result<Model, Vec<Diagnostic>> {
        Self::build(system, options)
    }

    /// The phases: the lowered geometry and its checks, the route (prepared from the table,
    /// the cheapest candidate built), then every block on it.
    fn build(system: &System, options: &ModelOptions) -> Result<Model, Vec<Diagnostic>> {
        // An unknown `option projection` name is the spec's error, whatever `--route` says.
        let spec_route = RouteKind::requested(&system.options.projection)?;
        let mut base = Base::derive(system, options)?;
        let requested = options.route.or(spec_route);
        let candidates = crate::choice::prepare(&mut base.prep(system), requested)?;
        let choice = crate::choice::choose(&mut base, system, candidates, options)?;
        let blocks = base.blocks(system, &choice, options)?;
        // The chosen `rhs` is the block its program was built from (a test checks the cached
        // program against a fresh one).
        let seeds = choice
            .rhs_program
            .into_iter()
            .map(|p| (BlockKind::Rhs, p))
            .collect();
        let programs = Programs::new(&blocks, seeds);
        let Base {
            ctx,
            syms,
            frame,
            geometry,
            warnings,
            tracking,
        } = base;
        Ok(Model {
            divisors: choice.route.divisors(),
            system: system.clone(),
            ctx,
            syms,
            frame,
            geometry,
            route: choice.route.kind(),
            route_costs: choice.costs,
            blocks,
            warnings,
            programs,
            tracking,
        })
    }

    /// The block of `kind`, if the model has one (`nabla_projection` needs an invertible metric,
    /// `actuation` an `input`).
    ///
    /// ```
    /// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
    /// let sys = nhpid_spec::load(&src).unwrap().system;
    /// let model = nhpid_model::Model::new(&sys, &Default::default()).unwrap();
    /// let rhs = model.block(nhpid_model::BlockKind::Rhs).unwrap();
    /// assert_eq!(rhs.output_len(), 2 * model.dim());
    /// assert!(model.block(nhpid_model::BlockKind::Actuation).is_none(), "the unicycle has no input");
    /// ```
    pub fn block(&self, kind: BlockKind) -> Option<&Block> {
        self.blocks.iter().find(|b| b.kind == kind)
    }

    /// Frame dimension `n`.
    pub fn dim(&self) -> usize {
        self.syms.dim()
    }

    /// Number of constraints `m`.
    pub fn constraint_count(&self) -> usize {
        self.geometry.a.rows
    }

    /// The symbols of an input group, in evaluation order.
    pub fn input_symbols(&self, group: crate::plan::InputGroup) -> &[Id] {
        input_symbols(&self.syms, group)
    }

    /// Counted flops of a block: `(straight-line program after CSE, numeric solves)`, the
    /// blocks it calls included (their program flops in the first, their solves in the second).
    pub fn block_cost(&self, block: &Block) -> (u64, u64) {
        let own = match self.programs.get(&self.ctx, &self.syms, block) {
            Some(p) => p.ok().map(|p| p.flops()),
            None => block_program(&self.ctx, &self.syms, block)
                .ok()
                .map(|p| p.flops()),
        };
        let (mut program, mut numeric) = flop_cost(own.as_ref(), block);
        for kind in block.callees() {
            if let Some(callee) = self.block(kind) {
                let (p, n) = self.block_cost(callee);
                program += p;
                numeric += n;
            }
        }
        (program, numeric)
    }

    /// The straight-line program of the block `kind` (its compute steps and outputs after CSE,
    /// the program the route choice costed and the emitter prints), built on first use and then
    /// kept; `None` when the model has no such block.
    ///
    /// ```
    /// use nhpid_model::{BlockKind, Model};
    /// let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
    /// let model = Model::new(&nhpid_spec::load(&src).unwrap().system, &Default::default()).unwrap();
    /// let p = model.program(BlockKind::Rhs).unwrap().unwrap();
    /// // The program the route choice costed.
    /// let cost = model.route_costs().iter().find(|c| c.route == model.route()).unwrap();
    /// assert_eq!(p.flops().total() as u64, cost.program_flops);
    /// // Built once: asked again, the same program.
    /// assert!(std::ptr::eq(p, model.program(BlockKind::Rhs).unwrap().unwrap()));
    /// ```
    pub fn program(&self, kind: BlockKind) -> Option<Result<&Program, nhpid_sym::SymError>> {
        let block = self.block(kind)?;
        self.programs.get(&self.ctx, &self.syms, block)
    }
}

/// What every route shares: the arena, the state's symbols, the frame, the lowered and checked
/// geometry (the tracking error's Morse function on a tracking system) and the checks' warnings.
pub(crate) struct Base {
    pub ctx: Ctx,
    pub syms: StateSymbols,
    pub frame: Frame,
    pub geometry: Geometry,
    pub warnings: Vec<Diagnostic>,
    pub tracking: Option<Tracking>,
}

impl Base {
    /// Lower the system, run the numeric checks (unless skipped) and derive the tracking law.
    fn derive(system: &System, options: &ModelOptions) -> Result<Base, Vec<Diagnostic>> {
        let mut ctx = Ctx::new();
        let syms = StateSymbols::new(&mut ctx, system);
        let frame = Frame::new(&mut ctx, &syms);
        let mut geometry =
            lower_geometry(&mut ctx, system, &syms, &frame).map_err(|e| vec![e.to_diagnostic()])?;
        let mut warnings = Vec::new();
        if !options.skip_checks {
            let report = checks::run(&ctx, system, &syms, &geometry)?;
            geometry.metric_invertible = report.metric_invertible;
            warnings = report.warnings;
            let actuated = crate::actuation::check(&mut ctx, system, &syms, &geometry)?;
            geometry.fully_actuated = actuated.full;
            warnings.extend(actuated.warnings);
        }
        let tracking = tracking(&mut ctx, system, &syms, &frame, &geometry, &mut warnings)?;
        if let Some(tr) = &tracking {
            // every block reads the Morse function at the tracking error
            geometry.morse = tr.morse;
            geometry.dv = tr.dv.clone();
        }
        Ok(Base {
            ctx,
            syms,
            frame,
            geometry,
            warnings,
            tracking,
        })
    }

    /// The context routes are prepared in.
    pub(crate) fn prep<'a>(&'a mut self, system: &'a System) -> crate::route::Prep<'a> {
        crate::route::Prep::new(
            &mut self.ctx,
            system,
            &self.syms,
            &self.frame,
            &mut self.geometry,
            self.tracking.is_some(),
        )
    }

    /// A block builder on `route` (`shared`: the route's shared factorisation).
    pub(crate) fn builder<'a>(
        &'a mut self,
        route: &'a Route,
        shared: Option<&'a SharedFactor>,
    ) -> Builder<'a> {
        Builder {
            ctx: &mut self.ctx,
            geo: &self.geometry,
            route,
            frame: &self.frame,
            syms: &self.syms,
            tracking: self.tracking.as_ref(),
            shared,
        }
    }

    /// Every block on the chosen route, around the `rhs` the choice built and costed; one
    /// factorisation for every block but `rhs`, which keeps the one it was costed with.
    fn blocks(
        &mut self,
        system: &System,
        choice: &crate::choice::Choice,
        options: &ModelOptions,
    ) -> Result<Vec<Block>, Vec<Diagnostic>> {
        if options.blocks == Blocks::Rhs {
            return Ok(vec![choice.rhs.clone()]);
        }
        let shared = SharedFactor::new(&mut self.ctx, &*choice.route, &self.geometry);
        let christoffel = options.blocks == Blocks::All;
        let built = self
            .builder(&choice.route, shared.as_ref())
            .all(choice.rhs.clone(), christoffel);
        let blocks: Vec<Block> = built
            .into_iter()
            .map(|b| match b.kind {
                BlockKind::Rhs => b,
                _ => factored(&mut self.ctx, b, !options.keep_flat_sums)
                    .without_dead_values(&self.ctx),
            })
            .collect();
        for b in &blocks {
            for kind in b.callees() {
                let callee = blocks.iter().find(|c| c.kind == kind);
                assert!(
                    callee.is_some_and(|c| c.inputs.iter().all(|g| b.inputs.contains(g))),
                    "{:?} calls {kind:?}, which must exist and read a subset of its inputs",
                    b.kind
                );
            }
        }
        match self.ctx.take_error() {
            Some(err) => Err(vec![symbolic_error(system, &err)]),
            None => Ok(blocks),
        }
    }
}

/// The tracking ingredients of a system with a `reference`: its motion derived (E0941 where it
/// cannot be), finite on the checked window (E0944), its feasibility measured (E0942, or W0943
/// into `warnings`).
fn tracking(
    ctx: &mut Ctx,
    system: &System,
    syms: &StateSymbols,
    frame: &Frame,
    geometry: &Geometry,
    warnings: &mut Vec<Diagnostic>,
) -> Result<Option<Tracking>, Vec<Diagnostic>> {
    let Some(motion) =
        ReferenceMotion::new(ctx, system, syms, frame).map_err(|e| vec![e.to_diagnostic()])?
    else {
        return Ok(None);
    };
    let not_finite = crate::feasibility::first_non_finite(ctx, system, syms, &motion);
    if let Some(d) = not_finite.and_then(|n| crate::feasibility::not_finite_diagnostic(system, &n))
    {
        return Err(vec![d]);
    }
    let violation = crate::feasibility::worst_violation(ctx, system, syms, &geometry.a, &motion);
    if let Some(d) = violation.and_then(|v| crate::feasibility::diagnostic(system, v)) {
        if d.severity == Severity::Error {
            return Err(vec![d]);
        }
        warnings.push(d);
    }
    Tracking::new(ctx, system, syms, frame, motion, &geometry.g)
        .map(Some)
        .map_err(|e| vec![e.to_diagnostic()])
}

pub(crate) fn input_symbols(syms: &StateSymbols, group: crate::plan::InputGroup) -> &[Id] {
    use crate::plan::InputGroup::*;
    match group {
        Config => &syms.config,
        Velocity => &syms.velocity,
        Integral => &syms.integral,
        Params => &syms.params,
        Gains => &syms.gains,
        Disturbance => &syms.disturbance,
        Covector => &syms.covector,
        Lyapunov => &syms.lyapunov,
        SamplePeriod => &syms.sample_period,
        Actuators => &syms.actuators,
        Time => &syms.time,
    }
}

/// Every symbol a block's expressions may read: its inputs, then auxiliaries in creation order.
pub(crate) fn block_symbols(syms: &StateSymbols, block: &Block) -> Vec<Id> {
    let mut all: Vec<Id> = block
        .inputs
        .iter()
        .flat_map(|g| input_symbols(syms, *g).iter().copied())
        .collect();
    for s in &block.plan.steps {
        match s {
            Step::Compute { targets, .. } => all.extend_from_slice(targets),
            Step::Solve { results, .. }
            | Step::Apply { results, .. }
            | Step::Call { results, .. } => all.extend_from_slice(results),
            Step::Factor { .. } | Step::Matrix { .. } => {}
        }
    }
    all
}

/// `block` with common factors pulled out of its sums ([`Ctx::factor_common`]) when `factor`:
/// `θ̇·ẋ·c + θ̇·ẏ·s` becomes `θ̇·(ẋ·c + ẏ·s)`, as a hand derivation writes it.
pub(crate) fn factored(ctx: &mut Ctx, mut block: Block, factor: bool) -> Block {
    if factor {
        for step in &mut block.plan.steps {
            if let Step::Compute { exprs, .. } = step {
                for e in exprs.iter_mut() {
                    *e = ctx.factor_common(*e);
                }
            }
        }
        for o in &mut block.outputs {
            for e in o.exprs.iter_mut() {
                *e = ctx.factor_common(*e);
            }
        }
    }
    block
}

/// A block's counted flops `(program, numeric)` from its program (`None`: not buildable).
pub(crate) fn block_cost(program: Option<&Program>, block: &Block) -> (u64, u64) {
    flop_cost(program.map(|p| p.flops()).as_ref(), block)
}

pub(crate) fn flop_cost(flops: Option<&nhpid_sym::FlopCount>, block: &Block) -> (u64, u64) {
    let flops = flops.map_or(u64::MAX / 4, |f| f.total() as u64);
    (flops, block.solve_cost().total())
}

fn lower_geometry(
    ctx: &mut Ctx,
    sys: &System,
    syms: &StateSymbols,
    frame: &Frame,
) -> Result<Geometry, ModelError> {
    let n = syms.dim();
    let low = |what: &'static str, span| Lowerer {
        syms,
        frame,
        what,
        span,
    };
    let g = match &sys.metric {
        Metric::Matrix { entries, span } => {
            let l = low("the metric", *span);
            let mut data = Vec::with_capacity(n * n);
            for row in entries {
                for e in row {
                    data.push(l.lower(ctx, e)?);
                }
            }
            Mat::new(n, n, data)
        }
        Metric::Kinetic(t) => {
            let l = low("the kinetic energy", t.span);
            let t = l.lower(ctx, &t.value)?;
            // g_ab = ∂²T/∂v_a∂v_b: the metric read off the quadratic form.
            let mut g = Mat::zeros(ctx, n, n);
            for a in 0..n {
                let ta = ctx.diff(t, syms.velocity[a]);
                for b in a..n {
                    let tab = ctx.diff(ta, syms.velocity[b]);
                    let tab = ctx.simplify(tab);
                    g.data[a * n + b] = tab;
                    g.data[b * n + a] = tab;
                }
            }
            g
        }
    };
    let m = sys.constraints.len();
    let mut a = Mat::zeros(ctx, m, n);
    for (r, c) in sys.constraints.iter().enumerate() {
        let l = low("a constraint", c.span);
        let e = l.lower(ctx, &c.value)?;
        for (k, &v) in syms.velocity.iter().enumerate() {
            let d = ctx.diff(e, v);
            a.data[r * n + k] = d;
        }
    }
    let k = sys.inputs.len();
    let mut b = Mat::zeros(ctx, k, n);
    for (r, input) in sys.inputs.iter().enumerate() {
        let l = low("an input", input.form.span);
        let e = l.lower(ctx, &input.form.value)?;
        for (c, &v) in syms.velocity.iter().enumerate() {
            b.data[r * n + c] = ctx.diff(e, v);
        }
    }
    let morse = low("the Morse function", sys.morse.span).lower(ctx, &sys.morse.value)?;
    let dv: Vec<Id> = (0..n).map(|k| frame.derivative(ctx, morse, k)).collect();
    derivative_error(ctx, "the Morse function's differential", sys.morse.span)?;
    let (potential, du) = match &sys.potential {
        Some(p) => {
            let u = low("the potential", p.span).lower(ctx, &p.value)?;
            let du = (0..n).map(|k| frame.derivative(ctx, u, k)).collect();
            derivative_error(ctx, "the potential's differential", p.span)?;
            (Some(u), Some(du))
        }
        None => (None, None),
    };
    Ok(Geometry {
        g,
        a,
        b,
        fully_actuated: sys.options.actuation == nhpid_spec::Actuation::Full,
        morse,
        dv,
        potential,
        du,
        compensate_potential: sys.options.compensate_potential,
        metric_invertible: true,
        lets: None,
    })
}

/// An exact-arithmetic failure while differentiating an item, located at that item (not at the
/// system's name, where the model-wide check would put it).
fn derivative_error(ctx: &mut Ctx, what: &str, span: nhpid_spec::Span) -> Result<(), ModelError> {
    match ctx.take_error() {
        Some(err) => Err(ModelError::Symbolic {
            what: what.to_string(),
            message: err.to_string(),
            span,
        }),
        None => Ok(()),
    }
}

/// On an exact-arithmetic failure somewhere in the model, find the item that causes it: each
/// scalar item is lowered alone and differentiated twice along the frame (the order the model
/// needs), in a fresh context. Runs only on the failure path, so its cost does not matter.
/// E0910 at the item whose derivation overflows ([`locate_overflow`]), or at the `reference`
/// of a tracking system (whose derivatives enter every block), or at the system's name.
pub(crate) fn symbolic_error(system: &System, err: &nhpid_sym::SymError) -> Diagnostic {
    let (what, span) = locate_overflow(system)
        .or_else(|| {
            let r = system.reference.as_ref()?;
            Some(("the tracking law of the reference".to_string(), r.span))
        })
        .unwrap_or_else(|| ("the model".to_string(), system.name_span));
    ModelError::Symbolic {
        what,
        message: err.to_string(),
        span,
    }
    .to_diagnostic()
}

fn locate_overflow(sys: &System) -> Option<(String, nhpid_spec::Span)> {
    let mut items: Vec<(&str, &nhpid_spec::Expr, nhpid_spec::Span)> = Vec::new();
    items.push(("the Morse function", &sys.morse.value, sys.morse.span));
    if let Some(p) = &sys.potential {
        items.push(("the potential", &p.value, p.span));
    }
    for c in &sys.constraints {
        items.push(("a constraint", &c.value, c.span));
    }
    match &sys.metric {
        Metric::Matrix { entries, span } => {
            items.extend(entries.iter().flatten().map(|e| ("the metric", e, *span)))
        }
        Metric::Kinetic(t) => items.push(("the kinetic energy", &t.value, t.span)),
    }
    for (what, e, span) in items {
        let mut ctx = Ctx::new();
        let syms = StateSymbols::new(&mut ctx, sys);
        let frame = Frame::new(&mut ctx, &syms);
        let low = Lowerer {
            syms: &syms,
            frame: &frame,
            what,
            span,
        };
        let Ok(e) = low.lower(&mut ctx, e) else {
            return Some((what.to_string(), span));
        };
        let n = syms.dim();
        for a in 0..n {
            let d = frame.derivative(&mut ctx, e, a);
            for b in 0..n {
                frame.derivative(&mut ctx, d, b);
            }
            if ctx.take_error().is_some() {
                return Some((format!("the derivatives of {what}"), span));
            }
        }
    }
    None
}
