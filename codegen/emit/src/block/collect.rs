//! Phase 1, collect: what each input of a block's program is.
//!
//! The model's program of a block ([`nhpid_model::Model::program`]) reads the block's input
//! groups, then the auxiliary symbols its steps define, in creation order. One [`Source`] per
//! program input says where the value comes from, so later phases never match on a step again
//! to find out.

use nhpid_model::{Block, BlockKind, InputGroup, Model, Step};
use nhpid_sym::{Id, Operand, Program};

/// Where one program input comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source<'a> {
    /// Entry `index` of an input group (`q[2]`, `self.m`).
    Group { group: InputGroup, index: usize },
    /// Entry `index` of a compute step's targets (label `label`): the program's output `output`.
    Computed {
        output: usize,
        label: &'a str,
        index: usize,
    },
    /// Entry `index` of the result of the solve or product of plan step `step`.
    Solved { step: usize, index: usize },
    /// Entry `index` of output `output` of `callee`, which plan step `step` calls.
    Called {
        step: usize,
        callee: BlockKind,
        output: usize,
        index: usize,
    },
}

/// The program inputs of one block, in program order, with where each comes from.
#[derive(Clone, Debug)]
pub struct Collected<'a> {
    /// One per program input.
    pub inputs: Vec<(Id, Source<'a>)>,
    /// How often the program reads each input.
    pub uses: Vec<u32>,
}

impl<'a> Collected<'a> {
    /// The sources of `block`'s program inputs; `prog` is that program (for the use counts).
    pub fn new(model: &'a Model, block: &'a Block, prog: &Program) -> Collected<'a> {
        let mut inputs = Vec::new();
        for &group in &block.inputs {
            for (index, &s) in model.input_symbols(group).iter().enumerate() {
                inputs.push((s, Source::Group { group, index }));
            }
        }
        let mut computed = 0;
        for (step, s) in block.plan.steps.iter().enumerate() {
            match s {
                Step::Compute { label, targets, .. } => {
                    for (index, &t) in targets.iter().enumerate() {
                        let output = computed;
                        computed += 1;
                        inputs.push((
                            t,
                            Source::Computed {
                                output,
                                label,
                                index,
                            },
                        ));
                    }
                }
                Step::Solve { results, .. } | Step::Apply { results, .. } => {
                    for (index, &r) in results.iter().enumerate() {
                        inputs.push((r, Source::Solved { step, index }));
                    }
                }
                Step::Call {
                    block: callee,
                    results,
                } => {
                    let mut results = results.iter();
                    for (output, o) in callee_of(model, *callee).outputs.iter().enumerate() {
                        for index in 0..o.exprs.len() {
                            let &r = results.next().expect("one call result per callee output");
                            inputs.push((
                                r,
                                Source::Called {
                                    step,
                                    callee: *callee,
                                    output,
                                    index,
                                },
                            ));
                        }
                    }
                }
                Step::Factor { .. } | Step::Matrix { .. } => {}
            }
        }
        debug_assert_eq!(prog.outputs.len(), computed + block.output_len());
        Collected {
            inputs,
            uses: input_uses(prog),
        }
    }

    /// Whether the program reads input `k`.
    pub fn used(&self, k: usize) -> bool {
        self.uses[k] > 0
    }
}

/// How often `prog` reads each of its inputs (in temporaries and as a bare output).
pub fn input_uses(prog: &Program) -> Vec<u32> {
    let mut uses = vec![0u32; prog.inputs.len()];
    let operands = prog
        .temps
        .iter()
        .flat_map(|t| t.op.operands())
        .chain(prog.outputs.iter().copied());
    for o in operands {
        if let Operand::Input(k) = o {
            uses[k] += 1;
        }
    }
    uses
}

/// The block a `Step::Call` names (the model builds callees before their callers).
pub fn callee_of(model: &Model, kind: BlockKind) -> &Block {
    model
        .block(kind)
        .expect("a called block is part of the model")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::tests::model;

    #[test]
    fn sources_follow_the_program_inputs() {
        let m = model("unicycle");
        for b in m.blocks() {
            let prog = m.program(b.kind).unwrap().unwrap();
            let c = Collected::new(&m, b, prog);
            let symbols: Vec<Id> = c.inputs.iter().map(|(s, _)| *s).collect();
            assert_eq!(symbols, prog.inputs, "{:?}", b.kind);
            assert_eq!(c.uses.len(), prog.inputs.len());
            let computed = c
                .inputs
                .iter()
                .filter(|(_, s)| matches!(s, Source::Computed { .. }))
                .count();
            // The compute steps' values come first, then the block's outputs.
            assert_eq!(
                prog.outputs.len(),
                computed + b.output_len(),
                "{:?}",
                b.kind
            );
        }
    }

    #[test]
    fn group_inputs_come_first_and_calls_name_their_callee() {
        let m = model("unicycle");
        let b = m.block(BlockKind::LyapunovRate).unwrap();
        let c = Collected::new(&m, b, m.program(b.kind).unwrap().unwrap());
        let first_aux = c
            .inputs
            .iter()
            .position(|(_, s)| !matches!(s, Source::Group { .. }))
            .unwrap();
        assert!(
            c.inputs[first_aux..]
                .iter()
                .all(|(_, s)| !matches!(s, Source::Group { .. }))
        );
        assert!(c.inputs.iter().any(|(_, s)| matches!(
            s,
            Source::Called {
                callee: BlockKind::Rhs,
                ..
            }
        )));
    }

    #[test]
    fn counts_uses() {
        let mut cx = nhpid_sym::Ctx::new();
        let [x, y, z] = ["x", "y", "z"].map(|n| cx.symbol(n, nhpid_sym::SymbolKind::Coordinate));
        let xy = cx.mul2(x, y);
        let e = cx.add2(xy, x);
        let p = Program::new(&cx, &[x, y, z], &[e, y]).unwrap();
        assert_eq!(input_uses(&p), vec![2, 2, 0]);
    }
}
