//! When to compile a block: the rent-or-buy rule. Interpreting a block costs a little more per
//! call than its native code; compiling it costs once. Compiling after as many interpreted calls
//! as the compile costs in per-call savings never spends more than twice the best choice made
//! with hindsight, whatever the run's length.
//!
//! Both sides grow with the block's size in operations ([`block_ops`]), and not alike: the
//! compile has a fixed part (a module, its function, finalising executable pages) that dominates
//! a small block, and the interpreter's cost per operation grows with the block (its register
//! file, its factorisation loops), so a native call saves relatively more on a large block. The
//! ratio, the break-even count of calls, falls with the size; `examples/bench_simulate.rs`
//! measures it per model (its compile table: closed-loop compile ÷ (interpreter − JIT) per rhs),
//! from 1818 calls for the unicycle's 64-operation rhs to 164 for the N = 12 trailer's 3842.
//! The estimate is the power law through those two ends, `K · ops^(−α)`, so a block is compiled
//! after about its own break-even count: never more calls for a larger block, never fewer than
//! [`MIN_CALLS`] (a block evaluated a handful of times is not worth a module) and never more
//! than [`MAX_CALLS`].

use nhpid_model::{BlockView, StepView};

/// `K` of `K · ops^(−α)`: the break-even calls of a one-operation block.
const K: f64 = 21_000.0;
/// `α` of `K · ops^(−α)`: ln(1818 / 164) / ln(3842 / 64).
const ALPHA: f64 = 0.588;
/// The fewest interpreted calls before a compile.
pub const MIN_CALLS: u32 = 16;
/// The most interpreted calls before a compile: below the unicycle's size the power law is an
/// extrapolation (tens of thousands of calls for a one-operation block), and a block that small
/// costs the interpreter little either way.
pub const MAX_CALLS: u32 = 2048;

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

/// Interpreted calls of `view` before it is compiled: its estimated break-even count.
pub fn hot_after(view: &BlockView) -> u32 {
    hot_after_ops(block_ops(view))
}

/// [`hot_after`] for a block of `ops` operations: never increasing in `ops`.
pub fn hot_after_ops(ops: usize) -> u32 {
    let calls = K * (ops.max(1) as f64).powf(-ALPHA);
    (calls.ceil().min(f64::from(MAX_CALLS)) as u32).max(MIN_CALLS)
}
