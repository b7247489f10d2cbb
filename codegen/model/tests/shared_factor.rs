//! On the reduced and null-space routes the blocks that solve with the route's factorisation
//! call one `projection_factor` block for it instead of each rebuilding it; `rhs` keeps its own.

mod common;

use common::*;
use nhpid_model::{Block, BlockKind, Model, RouteKind, Step};

/// The labels of a block's own compute and factor steps.
fn own_labels(b: &Block) -> Vec<&str> {
    b.plan
        .steps
        .iter()
        .filter_map(|s| match s {
            Step::Compute { label, .. } | Step::Factor { label, .. } => Some(label.as_str()),
            _ => None,
        })
        .collect()
}

/// Whether `b` computes entries of the factorisation `label` itself: a compute step of that
/// label with a value other than a result of its calls (a numeric LU binds the called matrix's
/// entries before factorising them, which is no rebuilding).
fn rebuilds(b: &Block, label: &str) -> bool {
    let called: Vec<nhpid_sym::Id> = b
        .plan
        .steps
        .iter()
        .flat_map(|s| match s {
            Step::Call { results, .. } => results.clone(),
            _ => Vec::new(),
        })
        .collect();
    b.plan.steps.iter().any(|s| match s {
        Step::Compute {
            label: l, exprs, ..
        } => l.starts_with(label) && exprs.iter().any(|e| !called.contains(e)),
        _ => false,
    })
}

/// The label prefix of the route's factorisation (`rkkt`: the reduced KKT system, `basis`: the
/// reduced metric).
fn factor_label(route: RouteKind) -> &'static str {
    match route {
        RouteKind::REDUCED | RouteKind::RECURSIVE => "rkkt",
        RouteKind::NULL_SPACE => "basis",
        other => panic!("no shared factorisation on {other:?}"),
    }
}

#[track_caller]
fn assert_shared(what: &str, m: &Model) {
    let label = factor_label(m.route());
    let helper = m
        .block(BlockKind::ProjectionFactor)
        .unwrap_or_else(|| panic!("{what}: no projection_factor block"));
    assert!(BlockKind::ProjectionFactor.is_helper());
    assert!(
        own_labels(helper).iter().any(|l| l.starts_with(label)),
        "{what}: {:?}",
        own_labels(helper)
    );
    for kind in [
        BlockKind::ProjectedGradient,
        BlockKind::ConstraintForce,
        BlockKind::Pid,
        BlockKind::Integral,
        BlockKind::Plant,
        BlockKind::ControllerStep,
    ] {
        let b = m.block(kind).unwrap();
        assert_eq!(
            b.callees(),
            [BlockKind::ProjectionFactor],
            "{what} {kind:?} calls the helper once"
        );
        assert!(
            !rebuilds(b, label),
            "{what} {kind:?} rebuilds the factorisation: {:?}",
            own_labels(b)
        );
        assert!(b.plan.solves(), "{what} {kind:?}: its results are checked");
    }
    let rhs = m.block(BlockKind::Rhs).unwrap();
    assert!(rhs.callees().is_empty(), "{what}: rhs keeps its own copy");
    assert!(
        own_labels(rhs).iter().any(|l| l.starts_with(label)),
        "{what}: {:?}",
        own_labels(rhs)
    );
}

#[test]
fn the_numeric_routes_factorise_once_for_every_block_but_rhs() {
    // (spec, route, whether `auto` picks it; else it is forced)
    for (spec, route, auto) in [
        ("spherical_robot.nhpid", RouteKind::REDUCED, true),
        ("ntrailer/ntrailer_3.nhpid", RouteKind::REDUCED, false),
        ("ntrailer/ntrailer_3.nhpid", RouteKind::RECURSIVE, true),
        ("ntrailer/ntrailer_1.nhpid", RouteKind::NULL_SPACE, true),
    ] {
        let m = model(&load(spec), (!auto).then_some(route));
        assert_eq!(m.route(), route, "{spec}");
        assert_shared(spec, &m);
        // Straight-line entries only: the helper cannot fail (its callers check their results).
        let helper = m.block(BlockKind::ProjectionFactor).unwrap();
        assert!(!helper.plan.solves(), "{spec}");
    }
}

#[test]
fn routes_without_a_factorisation_to_share_have_no_helper() {
    for (spec, route) in [
        ("unicycle.nhpid", None),
        ("spherical_robot.nhpid", Some(RouteKind::KKT)),
        ("spherical_robot.nhpid", Some(RouteKind::CLOSED)),
        // The unicycle's reduced metric is the parameter `m`: divided by in place.
        ("unicycle.nhpid", Some(RouteKind::NULL_SPACE)),
    ] {
        let m = model(&load(spec), route);
        assert!(
            m.block(BlockKind::ProjectionFactor).is_none(),
            "{spec} {route:?}"
        );
        assert!(
            m.blocks()
                .iter()
                .all(|b| b.callees().iter().all(|k| !k.is_helper()))
        );
    }
}

/// The reduced KKT system of the degenerate-metric slider is factorised by a pivoted LU, which
/// a called block cannot return: the helper returns the matrix and each caller factorises it.
#[test]
fn a_numeric_factorisation_is_shared_as_its_matrix() {
    let sys = load_src(SLIDER);
    let m = model(&sys, Some(RouteKind::REDUCED));
    assert!(!m.geometry().metric_invertible);
    assert_shared("slider", &m);
    let helper = m.block(BlockKind::ProjectionFactor).unwrap();
    assert!(!helper.plan.solves(), "the matrix, not its LU");
    let pid = m.block(BlockKind::Pid).unwrap();
    assert!(
        pid.plan
            .steps
            .iter()
            .any(|s| matches!(s, Step::Factor { what, .. } if *what == "reduced KKT")),
        "each caller factorises the shared matrix"
    );
    // The same numbers as the full KKT system's, helper or not.
    let kkt = model(&sys, Some(RouteKind::KKT));
    assert_blocks_agree("slider reduced vs kkt", &m, &kkt, 20, 1e-9);
}

#[test]
fn shared_and_full_systems_give_the_same_numbers() {
    for spec in [
        "spherical_robot.nhpid",
        "ntrailer/ntrailer_3.nhpid",
        "ntrailer/ntrailer_1.nhpid",
    ] {
        let sys = load(spec);
        let (shared, kkt) = (model(&sys, None), model(&sys, Some(RouteKind::KKT)));
        assert_blocks_agree(&format!("{spec} shared vs kkt"), &shared, &kkt, 10, 1e-8);
    }
}
