//! Every value a block's plan computes is read: by an output or by a later step (a dead value
//! would bind unused inputs in generated code and count in the block's cost).

mod common;
use common::*;
use nhpid_model::Step;

#[test]
fn every_computed_value_is_read() {
    for spec in [
        "unicycle.nhpid",
        "spherical_robot.nhpid",
        "segway.nhpid",
        "ntrailer/ntrailer_1.nhpid",
        "ntrailer/ntrailer_3.nhpid",
        "tracking/free_body.nhpid",
    ] {
        let m = model(&load(spec), None);
        let ctx = m.ctx();
        for b in m.blocks() {
            let mut read: Vec<nhpid_sym::Id> = Vec::new();
            for e in b.output_exprs() {
                read.push(e);
                read.extend(ctx.symbols_in(e));
            }
            for step in b.plan.steps.iter().rev() {
                let operands: Vec<nhpid_sym::Id> = match step {
                    Step::Compute { targets, exprs, .. } => {
                        for t in targets {
                            assert!(
                                read.contains(t),
                                "{spec} {:?}: {} is never read",
                                b.kind,
                                ctx.display(*t)
                            );
                        }
                        exprs.clone()
                    }
                    Step::Factor { matrix, .. } => matrix.clone(),
                    Step::Solve { rhs, .. } => rhs.clone(),
                    Step::Matrix { entries, .. } => entries.clone(),
                    Step::Apply { vector, .. } => vector.clone(),
                    Step::Call { .. } => Vec::new(),
                };
                for e in operands {
                    read.push(e);
                    read.extend(ctx.symbols_in(e));
                }
            }
        }
    }
}
