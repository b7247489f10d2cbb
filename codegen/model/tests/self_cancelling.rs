//! No block of a shipped system schedules a self-cancelling term (`t − t`, `t + (−t)`): the
//! canonical sums collect like terms across nested sums (the N-trailer's Coriolis vector used
//! to carry `(t − t)` from a difference of two equal sums).

mod common;
use common::*;
use nhpid_model::{Model, RouteKind, Step};
use nhpid_sym::{Id, Program};

fn assert_clean(m: &Model, what: &str) {
    for b in m.blocks() {
        let mut inputs: Vec<Id> = b
            .inputs
            .iter()
            .flat_map(|g| m.input_symbols(*g).to_vec())
            .collect();
        let mut outs = Vec::new();
        for s in &b.plan.steps {
            match s {
                Step::Compute { targets, exprs, .. } => {
                    outs.extend_from_slice(exprs);
                    inputs.extend_from_slice(targets);
                }
                Step::Solve { results, .. }
                | Step::Apply { results, .. }
                | Step::Call { results, .. } => inputs.extend_from_slice(results),
                Step::Factor { .. } | Step::Matrix { .. } => {}
            }
        }
        outs.extend(b.output_exprs());
        let p = Program::new(m.ctx(), &inputs, &outs).expect("schedules");
        if let Some(i) = p.self_cancelling() {
            panic!(
                "{what} {:?}: temp t{i} cancels itself\n{}",
                b.kind,
                p.to_text(m.ctx())
            );
        }
    }
}

#[test]
fn no_shipped_block_cancels_itself() {
    for spec in [
        "unicycle.nhpid",
        "spherical_robot.nhpid",
        "ntrailer/ntrailer_1.nhpid",
        "ntrailer/ntrailer_2.nhpid",
        "ntrailer/ntrailer_3.nhpid",
        "ntrailer/ntrailer_5.nhpid",
    ] {
        let sys = load(spec);
        assert_clean(&model(&sys, None), spec);
        assert_clean(&model(&sys, Some(RouteKind::KKT)), spec);
    }
}
