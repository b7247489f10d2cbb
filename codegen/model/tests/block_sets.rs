//! `ModelOptions::blocks`: a command builds only the blocks it reads, and those are the blocks
//! (and the route choice) of the model built in full.

mod common;

use common::*;
use nhpid_model::{BlockKind, Blocks, Model, ModelOptions};

fn built(system: &nhpid_spec::System, blocks: Blocks) -> Model {
    Model::new(
        system,
        &ModelOptions {
            blocks,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn fewer_blocks_are_the_same_blocks_on_the_same_route() {
    for system in [
        load("unicycle.nhpid"),
        load("spherical_robot.nhpid"),
        load("tracking/unicycle_circle.nhpid"),
        load_src(&nhpid_spec::ntrailer::spec(4)),
    ] {
        let all = built(&system, Blocks::All);
        let text = |m: &Model, kind| {
            let p = m.program(kind).unwrap().unwrap();
            p.to_text(m.ctx())
        };
        for (blocks, expected) in [
            (
                Blocks::Emitted,
                all.blocks()
                    .iter()
                    .map(|b| b.kind)
                    .filter(|&k| k != BlockKind::Christoffel)
                    .collect::<Vec<_>>(),
            ),
            (Blocks::Rhs, vec![BlockKind::Rhs]),
        ] {
            let m = built(&system, blocks);
            let kinds: Vec<BlockKind> = m.blocks().iter().map(|b| b.kind).collect();
            assert_eq!(kinds, expected, "{}: {blocks:?}", system.name);
            assert_eq!(m.route(), all.route());
            assert_eq!(m.route_costs(), all.route_costs());
            assert_eq!(m.warnings(), all.warnings());
            for &kind in &kinds {
                assert_eq!(
                    text(&m, kind),
                    text(&all, kind),
                    "{}: {kind:?}",
                    system.name
                );
            }
        }
    }
}
