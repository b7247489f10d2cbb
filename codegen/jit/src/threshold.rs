//! When to compile a block: the rent-or-buy rule. Interpreting a block costs a little more per
//! call than its native code; compiling it costs once. Compiling after as many interpreted calls
//! as the compile costs in per-call savings never spends more than twice the best choice made
//! with hindsight, whatever the run's length.
//!
//! Both sides are estimated from the block's size in operations ([`block_ops`]): the compile
//! costs a fixed part (a module, its function, finalising executable pages) plus a part per
//! operation; a native call saves a part per operation (the interpreter's dispatch, register
//! file and factorisation loops). The fixed part dominates a small block, so a small block waits
//! longer than a large one: the threshold falls as the block grows, towards the ratio of the
//! per-operation parts. The constants are `examples/bench_simulate.rs`'s measurements on the
//! shipped models (its compile table: compile ms and interpreter − JIT ns per rhs by model).

use nhpid_model::{BlockView, StepView};

/// The fixed part of a block's compile, ns.
const COMPILE_FIXED_NS: f64 = 200_000.0;
/// The compile's part per operation, ns.
const COMPILE_NS_PER_OP: f64 = 1_000.0;
/// What a native call saves over the interpreter per operation, ns.
const SAVING_NS_PER_OP: f64 = 5.0;

/// The block's size: its tapes' instructions and outputs, its unrolled LU factorisations
/// (`dim³`), solves (`dim²`) and products (`rows · cols`), and the blocks it calls.
pub fn block_ops(view: &BlockView) -> usize {
    let steps: usize = view
        .steps
        .iter()
        .map(|s| match s {
            StepView::Tape { tape, .. } => tape.instrs().len() + tape.output_len(),
            StepView::Factor { dim, .. } => dim * dim * dim,
            StepView::Solve { rhs, .. } => rhs.len() * rhs.len(),
            StepView::Matrix { .. } => 0,
            StepView::Apply {
                vector, first: _, ..
            } => vector.len() * vector.len(),
            StepView::Call { callee, .. } => block_ops(callee),
        })
        .sum();
    steps + view.outputs.instrs().len() + view.outputs.output_len()
}

/// Interpreted calls of `view` before it is compiled: the estimated compile time over the
/// estimated saving per call, rounded up.
pub fn hot_after(view: &BlockView) -> u32 {
    hot_after_ops(block_ops(view))
}

/// [`hot_after`] for a block of `ops` operations: never increasing in `ops`.
pub fn hot_after_ops(ops: usize) -> u32 {
    let ops = ops.max(1) as f64;
    let calls = (COMPILE_FIXED_NS + COMPILE_NS_PER_OP * ops) / (SAVING_NS_PER_OP * ops);
    calls.ceil().min(f64::from(u32::MAX)) as u32
}
