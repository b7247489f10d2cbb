//! The route `auto` chooses is the route every block is built with.

mod common;

use common::*;
use nhpid_model::{CostModel, Model, ModelOptions, RouteKind, Step};

/// Labels of every step of every block (factorisations, computed entries, ...).
fn labels(m: &Model) -> Vec<String> {
    let mut out = Vec::new();
    for b in m.blocks() {
        for s in &b.plan.steps {
            match s {
                Step::Compute { label, .. }
                | Step::Factor { label, .. }
                | Step::Matrix { label, .. } => out.push(format!("{}:{label}", b.name())),
                Step::Solve { .. } | Step::Apply { .. } | Step::Call { .. } => {}
            }
        }
    }
    out
}

fn uses_reduced(m: &Model) -> bool {
    labels(m).iter().any(|l| l.contains(":rkkt"))
}

/// A cost model under which numeric solves are free.
const FREE_SOLVES: CostModel = CostModel {
    numeric: 0.0,
    product: 0.0,
    ..CostModel::COUNTED
};

/// With free solves `auto` prefers the full KKT system (fewer straight-line flops than forming
/// the reduced one) although a reduced candidate exists; the old builder then built every
/// block on the leftover elimination while the header said kkt.
#[test]
fn auto_choosing_kkt_builds_no_block_on_the_reduced_elimination() {
    let sys = load_src(SLIDER);
    let m = Model::new(
        &sys,
        &ModelOptions {
            cost: FREE_SOLVES,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        m.route_costs()
            .iter()
            .any(|c| c.route == RouteKind::REDUCED),
        "the reduced route is a candidate: {:?}",
        m.route_costs()
    );
    assert_eq!(m.route(), RouteKind::KKT, "{:?}", m.route_costs());
    assert!(
        !uses_reduced(&m),
        "the header says kkt but blocks use the reduced solver: {:?}",
        labels(&m)
    );
}

#[test]
fn every_forced_route_is_the_route_of_every_block() {
    let sys = load("spherical_robot.nhpid");
    for route in [RouteKind::CLOSED, RouteKind::KKT, RouteKind::REDUCED] {
        let m = model(&sys, Some(route));
        assert_eq!(m.route(), route);
        assert_eq!(uses_reduced(&m), route == RouteKind::REDUCED, "{route:?}");
    }
}

/// One vocabulary: a spec's `option projection = NAME;` asks for the table's route of that name.
#[test]
fn route_names_are_the_spec_vocabulary() {
    use nhpid_spec::ProjectionRoute;
    let base = std::fs::read_to_string(spec_path("unicycle.nhpid")).unwrap();
    for r in RouteKind::all() {
        assert_eq!(r.name().parse::<RouteKind>(), Ok(r));
        let src = base.replace(
            "    gains",
            &format!("    option projection = {};\n    gains", r.name()),
        );
        let asked = load_src(&src).options.projection;
        assert_eq!(RouteKind::requested(&asked), Ok(Some(r)));
    }
    assert_eq!(RouteKind::requested(&ProjectionRoute::Auto), Ok(None));
    assert!("auto".parse::<RouteKind>().is_err());
}
