//! Common-factor extraction (`Ctx::factor_common`, on by default): never more counted flops than
//! the flat sums, the same numbers, and the unicycle's multiplier in the hand derivation's shape.

mod common;
use common::*;
use nhpid_model::{BlockKind, Model, ModelOptions};

fn both(spec: &str) -> (Model, Model) {
    let sys = load(spec);
    let factored = model(&sys, None);
    // On the same route, so the blocks compare one to one.
    let flat = Model::new(
        &sys,
        &ModelOptions {
            keep_flat_sums: true,
            route: Some(factored.route()),
            ..Default::default()
        },
    )
    .unwrap();
    (factored, flat)
}

const SPECS: [&str; 4] = [
    "unicycle.nhpid",
    "spherical_robot.nhpid",
    "ntrailer/ntrailer_3.nhpid",
    "ntrailer/ntrailer_5.nhpid",
];

#[test]
fn factoring_never_costs_more_flops_and_saves_on_every_rhs() {
    for spec in SPECS {
        let (factored, flat) = both(spec);
        for (a, b) in factored.blocks().iter().zip(flat.blocks()) {
            let (ca, cb) = (factored.block_cost(a), flat.block_cost(b));
            assert!(
                ca.0 <= cb.0,
                "{spec} {:?}: factored {ca:?} vs flat {cb:?}",
                a.kind
            );
        }
        let rhs = |m: &Model| m.block_cost(m.block(BlockKind::Rhs).unwrap()).0;
        assert!(
            rhs(&factored) < rhs(&flat),
            "{spec}: rhs {} vs {}",
            rhs(&factored),
            rhs(&flat)
        );
    }
}

#[test]
fn factored_and_flat_blocks_give_the_same_numbers() {
    for spec in SPECS {
        let (factored, flat) = both(spec);
        assert_blocks_agree(
            &format!("{spec} factored vs flat"),
            &factored,
            &flat,
            50,
            1e-11,
        );
    }
}

#[test]
fn the_unicycle_multiplier_factors_out_the_turn_rate() {
    let (m, _) = both("unicycle.nhpid");
    let rhs = m.block(BlockKind::Rhs).unwrap();
    // λ = θ̇ (ẋ c + ẏ s) + s u₀ − c u₁: the turn rate multiplies the velocity sum once.
    let shown: Vec<String> = rhs
        .output_exprs()
        .iter()
        .map(|&e| m.ctx().display(e))
        .collect();
    let all = shown.join("\n");
    assert!(
        all.contains("dtheta*(") && !all.contains("dtheta*dx*cos(theta)"),
        "{all}"
    );
}

/// Factoring is idempotent: a second `factor_common` over every emitted expression changes
/// nothing (one bottom-up pass used to leave sums rebuilt from factored children unvisited, so
/// a second pass still changed the N = 3 trailer's right-hand side).
#[test]
fn factoring_is_idempotent_on_every_block() {
    for spec in SPECS {
        let mut m = model(&load(spec), None);
        let exprs: Vec<nhpid_sym::Id> = m
            .blocks()
            .iter()
            .flat_map(|b| {
                let steps = b.plan.steps.iter().flat_map(|s| match s {
                    nhpid_model::Step::Compute { exprs, .. } => exprs.clone(),
                    _ => Vec::new(),
                });
                steps.chain(b.output_exprs()).collect::<Vec<_>>()
            })
            .collect();
        for e in exprs {
            let again = m.ctx_mut().factor_common(e);
            assert_eq!(
                again,
                e,
                "{spec}: a second pass changes {}",
                m.ctx().display(e)
            );
        }
    }
}
