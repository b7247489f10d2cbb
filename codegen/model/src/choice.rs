//! The route choice: each route of the table prepared for the system (availability, with the
//! reason when a forced route is unavailable), then the closed-loop right-hand side built and
//! costed on the candidates that can still win, cheapest lower bound first.

use crate::cost::CostModel;
use crate::model::{Base, ModelOptions, RouteCost, block_cost, factored, symbolic_error};
use crate::plan::Block;
use crate::programs::block_program;
use crate::route::{Prep, Route, RouteKind, TABLE, Unavailable};
use nhpid_spec::Diagnostic;
use nhpid_sym::Program;

/// The chosen route, its right-hand side (built once, costed) and its program, and the costs
/// of every candidate.
pub(crate) struct Choice {
    pub route: Route,
    pub rhs: Block,
    pub rhs_program: Option<Program>,
    pub costs: Vec<RouteCost>,
}

/// The routes available for the system, in table order: every route under `auto`, the forced
/// one otherwise (its unavailability is the error, its help naming the routes the system has).
pub(crate) fn prepare(
    prep: &mut Prep,
    requested: Option<RouteKind>,
) -> Result<Vec<Route>, Vec<Diagnostic>> {
    if let Some(kind) = requested {
        prep.forced = true;
        return match prepare_one(prep, kind)? {
            Ok(route) => Ok(vec![route]),
            Err(why) => Err(vec![forced_unavailable(prep, kind, why)]),
        };
    }
    let mut routes = Vec::new();
    for def in TABLE {
        if let Ok(route) = prepare_one(prep, def.info().kind)? {
            routes.push(route);
        }
    }
    Ok(routes)
}

/// One route's preparation. An exact-arithmetic failure left before it is the spec's (the
/// outer `Err`); one its preparation leaves is the spec's too, unless the route reports it as
/// its own unavailability (the null-space basis search).
fn prepare_one(
    prep: &mut Prep,
    kind: RouteKind,
) -> Result<Result<Route, Unavailable>, Vec<Diagnostic>> {
    if let Some(err) = prep.ctx.take_error() {
        return Err(vec![symbolic_error(prep.system, &err)]);
    }
    let route = kind.def().prepare(prep);
    if let Some(err) = prep.ctx.take_error() {
        return Err(vec![symbolic_error(prep.system, &err)]);
    }
    Ok(route)
}

/// The diagnostic of a forced route that is unavailable, its help naming the routes the system
/// has (prepared here, on the failure path only).
fn forced_unavailable(prep: &mut Prep, kind: RouteKind, why: Unavailable) -> Diagnostic {
    if why.has_help {
        return why.diagnostic;
    }
    prep.forced = false;
    let mut available: Vec<String> = Vec::new();
    for other in TABLE.iter().map(|d| d.info().kind).filter(|&k| k != kind) {
        let ok = matches!(prepare_one(prep, other), Ok(Ok(_)));
        let _ = prep.ctx.take_error();
        if ok {
            available.push(format!("`{}`", other.name()));
        }
    }
    available.push("`auto`".to_string());
    let last = available.pop().expect("auto at least");
    let list = if available.is_empty() {
        last
    } else {
        format!("{} or {last}", available.join(", "))
    };
    why.diagnostic.with_help(&format!(
        "choose the {list} route (`option projection` in the spec, `--route` on the command line)"
    ))
}

/// The order `auto` prefers routes in at equal estimates: the closed route first (its code is
/// the paper's formulas), then table order.
fn key(estimate: u64, kind: RouteKind, index: usize) -> (u64, bool, usize) {
    (estimate, kind != RouteKind::CLOSED, index)
}

/// Build the right-hand side on each candidate that can still win and keep the cheapest.
///
/// Candidates are visited by increasing lower bound ([`crate::route::Prepared::lower_bound`]);
/// one whose bound already loses to a built candidate's estimate is not built (its cost is
/// reported as the bound). Since a bound never exceeds the estimate, the choice is the one
/// building every candidate would make. A candidate whose derivation fails (exact arithmetic
/// overflowed) is dropped: a route nobody asked for never refuses the spec; only a forced
/// route's failure is an error.
pub(crate) fn choose(
    base: &mut Base,
    system: &nhpid_spec::System,
    candidates: Vec<Route>,
    options: &ModelOptions,
) -> Result<Choice, Vec<Diagnostic>> {
    // A single candidate (forced, or the only one available) reports its failure in full.
    let forced = candidates.len() == 1;
    let bounds: Vec<u64> = candidates
        .iter()
        .map(|r| r.lower_bound(&base.geometry, &options.cost))
        .collect();
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by_key(|&i| bounds[i]);
    let mut costs: Vec<Option<RouteCost>> = vec![None; candidates.len()];
    let mut built: Vec<Option<(Block, Option<Program>)>> = vec![None; candidates.len()];
    let mut best: Option<(u64, bool, usize)> = None;
    for i in order {
        let kind = candidates[i].kind();
        if best.is_some_and(|b| key(bounds[i], kind, i) > b) {
            costs[i] = Some(RouteCost {
                route: kind,
                program_flops: 0,
                solve_flops: 0,
                estimate: bounds[i],
                built: false,
                bound: bounds[i],
            });
            continue;
        }
        let Some((rhs, program, mut cost)) =
            costed_rhs(base, system, &candidates[i], forced, &options.cost, options)?
        else {
            continue;
        };
        cost.bound = bounds[i];
        let k = key(cost.estimate, kind, i);
        if best.is_none_or(|b| k < b) {
            best = Some(k);
        }
        costs[i] = Some(cost);
        built[i] = Some((rhs, program));
    }
    let Some((_, _, best)) = best else {
        // every unforced candidate failed (the KKT route among them): report why
        let d = Diagnostic::error(
            nhpid_spec::codes::SYMBOLIC,
            "exact arithmetic failed on every projection route",
            system.name_span,
        );
        return Err(vec![d]);
    };
    let (rhs, rhs_program) = built[best].take().expect("the best candidate was built");
    let route = candidates
        .into_iter()
        .nth(best)
        .expect("the best is a candidate");
    Ok(Choice {
        route,
        rhs,
        rhs_program,
        costs: costs.into_iter().flatten().collect(),
    })
}

/// A candidate's right-hand side block, its program (when built) and its cost.
type CostedRhs = (Block, Option<Program>, RouteCost);

/// The right-hand side on `route`, factored as it is emitted, its program (one CSE, which the
/// emitter reuses) and its cost; `None` when the derivation failed on an unforced route.
fn costed_rhs(
    base: &mut Base,
    system: &nhpid_spec::System,
    route: &Route,
    forced: bool,
    cost: &CostModel,
    options: &ModelOptions,
) -> Result<Option<CostedRhs>, Vec<Diagnostic>> {
    let rhs = base.builder(route, None).rhs();
    if let Some(err) = base.ctx.take_error() {
        if forced {
            let d = symbolic_error(system, &err).with_note(&format!(
                "while deriving the closed loop on the {} route",
                route.kind().name()
            ));
            return Err(vec![d]);
        }
        return Ok(None);
    }
    // Factored here (`factor_common` is idempotent, so the final pass over the blocks leaves
    // it as costed): the emitted right-hand side is the one costed.
    let rhs = factored(&mut base.ctx, rhs, !options.keep_flat_sums).without_dead_values(&base.ctx);
    let program = block_program(&base.ctx, &base.syms, &rhs);
    let (program_flops, solve_flops) = block_cost(program.as_ref().ok(), &rhs);
    let estimate = weighed(program.as_ref().ok(), &rhs, cost);
    let cost = RouteCost {
        route: route.kind(),
        program_flops,
        solve_flops,
        estimate,
        built: true,
        bound: 0,
    };
    Ok(Some((rhs, program.ok(), cost)))
}

/// A block's cost under `model` (program and numeric parts weighed by class), from its program
/// (`None`: it could not be built, which no route choice prefers).
fn weighed(program: Option<&Program>, block: &Block, model: &CostModel) -> u64 {
    let program = program
        .map(|p| model.program(&p.flops()))
        .unwrap_or(f64::MAX / 4.0);
    (program + model.numeric(&block.solve_cost())).round() as u64
}
