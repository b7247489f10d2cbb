//! A compute step's tape reads only the slots its expressions use. Each tape once took every
//! slot before it as input, which the interpreter copies per evaluation: on the recursive route
//! (linear in the N-trailer's N, with O(N) steps) an evaluation cost O(N²), 0.8 ms per rhs at
//! N = 16 and 14 ms at N = 64.

mod common;

use common::*;
use nhpid_model::{Evaluator, RouteKind};

/// The inputs of every tape of the model, summed.
fn tape_inputs(n: usize) -> usize {
    let m = model(
        &load_src(&nhpid_spec::ntrailer::spec(n)),
        Some(RouteKind::RECURSIVE),
    );
    let eval = Evaluator::new(&m).unwrap();
    eval.tapes().iter().map(|t| t.input_len()).sum()
}

#[test]
fn tape_inputs_grow_linearly_on_the_recursive_route() {
    let (a, b) = (tape_inputs(8), tape_inputs(16));
    // Linear: twice the trailers, about twice the inputs (quadratic gave about four times).
    assert!(
        (b as f64) < 2.6 * a as f64,
        "{a} tape inputs at N = 8, {b} at N = 16"
    );
}
