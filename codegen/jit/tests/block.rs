//! Whole blocks lowered to one native function: the unrolled LU, its solve and the matrix
//! products give the interpreter's results bit for bit (`nhpid_model::reference_solve` is the
//! interpreter's own code), on random matrices and on the edge cases of the pivoting — exact
//! zeros (a skipped row update), ties between pivot candidates, `-0.0`, NaN and infinite
//! entries, and singular matrices, which return the factorisation's error and write nothing.
//!
//! CI runs a small number of cases; `NHPID_PROPTEST_CASES` sets more for a local run.

use nhpid_jit::{Compiler, Groups, Settings};
use nhpid_model::{
    BlockInputs, BlockKind, BlockView, EvalError, InputGroup, Source, StepView, reference_solve,
};
use nhpid_sym::{Ctx, Id, Program, SymbolKind, Tape};
use proptest::prelude::*;

fn cases(default: u32) -> u32 {
    std::env::var("NHPID_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// A block reading `M` (row-major) and `b`: `x = M⁻¹ b`, then `M x` and `Mᵀ x`; outputs
/// `[x, M x, Mᵀ x]`.
struct SolveBlock {
    k: usize,
    inputs: Vec<(InputGroup, usize)>,
    matrix: Vec<Source>,
    rhs: Vec<Source>,
    solution: Vec<Source>,
    outputs: Tape,
}

impl SolveBlock {
    fn new(k: usize) -> SolveBlock {
        let n_in = k * k + k;
        let n_slots = n_in + 3 * k;
        let mut cx = Ctx::new();
        let syms: Vec<Id> = (0..n_slots)
            .map(|i| cx.symbol(&format!("s{i}"), SymbolKind::Coordinate))
            .collect();
        let outputs = Tape::from_program(&Program::new(&cx, &syms, &syms[n_in..]).unwrap());
        SolveBlock {
            k,
            inputs: vec![(InputGroup::Config, n_in)],
            matrix: (0..k * k).map(Source::Slot).collect(),
            rhs: (k * k..n_in).map(Source::Slot).collect(),
            solution: (n_in..n_in + k).map(Source::Slot).collect(),
            outputs,
        }
    }

    fn view(&self) -> BlockView<'_> {
        let (k, n_in) = (self.k, self.k * self.k + self.k);
        BlockView {
            kind: BlockKind::Rhs,
            inputs: &self.inputs,
            slots: n_in + 3 * k,
            steps: vec![
                StepView::Factor {
                    id: 0,
                    dim: k,
                    entries: &self.matrix,
                    what: "test",
                },
                StepView::Solve {
                    id: 0,
                    rhs: &self.rhs,
                    first: n_in,
                },
                StepView::Matrix {
                    id: 0,
                    rows: k,
                    cols: k,
                    entries: &self.matrix,
                },
                StepView::Apply {
                    id: 0,
                    transpose: false,
                    vector: &self.solution,
                    first: n_in + k,
                },
                StepView::Apply {
                    id: 0,
                    transpose: true,
                    vector: &self.solution,
                    first: n_in + 2 * k,
                },
            ],
            outputs: &self.outputs,
            // `x` to the first buffer, `M x` and `Mᵀ x` to the second.
            first_output_len: k,
            pivot_tolerance: nhpid_model::PIVOT_TOLERANCE,
        }
    }
}

/// The interpreter's results: `x`, `M x`, `Mᵀ x` (sums from 0.0 in order), or `None` when
/// singular.
fn expected(k: usize, m: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let x = reference_solve(m, b)?;
    let mut out = x.clone();
    for t in [false, true] {
        for i in 0..k {
            let mut acc = 0.0;
            for (j, xj) in x.iter().enumerate() {
                acc += if t { m[j * k + i] } else { m[i * k + j] } * xj;
            }
            out.push(acc);
        }
    }
    Some(out)
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

fn check(compiler: &Compiler, blocks: &[SolveBlock], m: &[f64], b: &[f64]) {
    let k = b.len();
    let block = &blocks[k - 1];
    let code = compiler.compile_block(&block.view()).expect("compiles");
    let input: Vec<f64> = m.iter().chain(b).copied().collect();
    let sentinel = 12345.0;
    let mut got = vec![sentinel; 3 * k];
    let result = code.eval(&[&input], &mut got);
    match expected(k, m, b) {
        Some(want) => {
            assert_eq!(result, Ok(()), "M = {m:?}");
            assert!(
                same(&got, &want),
                "M = {m:?}, b = {b:?}: jit {got:?} vs {want:?}"
            );
        }
        None => {
            assert_eq!(result, Err("test"), "M = {m:?}: singular expected");
            assert!(got.iter().all(|&g| g == sentinel), "wrote outputs on error");
        }
    }
}

fn blocks() -> Vec<SolveBlock> {
    (1..=6).map(SolveBlock::new).collect()
}

/// Entries that exercise the pivoting: ties, exact zeros, signed zeros, small and large.
fn entry() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0f64..3.0,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1.0),
        1 => Just(-1.0),
        1 => Just(1e-300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(64), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn lowered_lu_solve_and_products_match_the_interpreter_bitwise(
        k in 1usize..=6,
        m in prop::collection::vec(entry(), 36),
        b in prop::collection::vec(entry(), 6),
    ) {
        let compiler = Compiler::new(Settings::default()).unwrap();
        check(&compiler, &blocks(), &m[..k * k], &b[..k]);
    }
}

#[test]
fn singular_and_non_finite_matrices_give_the_interpreters_outcome() {
    let compiler = Compiler::new(Settings::default()).unwrap();
    let blocks = blocks();
    let b3 = [1.0, -2.0, 0.5];
    let cases: Vec<Vec<f64>> = vec![
        vec![0.0; 9],
        // A zero column, a repeated row, rank one.
        vec![0.0, 1.0, 2.0, 0.0, 3.0, 4.0, 0.0, 5.0, 6.0],
        vec![1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 0.0, 1.0, 1.0],
        vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 3.0, 6.0, 9.0],
        // A pivot just under the tolerance relative to the largest entry, and just over.
        vec![1e-14, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        vec![2e-13, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        // Non-finite entries: NaN never wins the pivot search; infinities do.
        vec![f64::NAN, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0],
        vec![1.0, f64::NAN, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0],
        vec![f64::INFINITY, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0],
        vec![1.0, 2.0, 0.0, f64::NEG_INFINITY, 2.0, 0.0, 0.0, 0.0, 1.0],
        // Ties: the first row of largest magnitude pivots.
        vec![-2.0, 1.0, 0.0, 2.0, 3.0, 1.0, 2.0, -1.0, 4.0],
        vec![-0.0, 1.0, 0.0, 0.0, 3.0, 1.0, 2.0, -1.0, 4.0],
        // A tiny matrix: the scale floor is the smallest normal.
        vec![1e-310, 0.0, 0.0, 0.0, 1e-310, 0.0, 0.0, 0.0, 1e-310],
    ];
    for m in &cases {
        check(&compiler, &blocks, m, &b3);
    }
    for rhs in [[f64::NAN, 0.0, 1.0], [f64::INFINITY, -0.0, 0.0]] {
        check(
            &compiler,
            &blocks,
            &[2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0],
            &rhs,
        );
    }
    check(&compiler, &blocks, &[0.0], &[1.0]);
    check(&compiler, &blocks, &[-0.0], &[1.0]);
    check(&compiler, &blocks, &[4.0], &[-0.0]);
}

#[test]
fn every_setting_compiles_the_same_bits() {
    let blocks = blocks();
    let m = [2.0, 1.0, 0.5, -1.0, 3.0, 1.0, 0.25, 1.0, 4.0];
    let b = [0.3, -0.7, 1.1];
    for optimise in [false, true] {
        for single_pass_regalloc in [false, true] {
            let compiler = Compiler::new(Settings {
                optimise,
                single_pass_regalloc,
            })
            .unwrap();
            check(&compiler, &blocks, &m, &b);
        }
    }
}

#[test]
fn split_outputs_length_errors_and_the_finite_flag() {
    let compiler = Compiler::new(Settings::default()).unwrap();
    let block = SolveBlock::new(3);
    let code = compiler.compile_block(&block.view()).expect("compiles");
    let m = [2.0, 1.0, 0.5, -1.0, 3.0, 1.0, 0.25, 1.0, 4.0];
    let run = |b: [f64; 3]| {
        let input: Vec<f64> = m.iter().chain(&b).copied().collect();
        let inputs = BlockInputs {
            config: &input,
            ..Default::default()
        };
        let mut whole = vec![0.0; 9];
        code.eval_inputs(&inputs, &mut whole).expect("regular");
        let (mut first, mut rest) = ([7.0; 3], [7.0; 6]);
        let mut by_group = inputs.by_group();
        by_group[InputGroup::Config as usize] = &input;
        let finite = code
            .eval_split(&Groups::new(by_group), &mut first, &mut rest)
            .expect("regular");
        let split: Vec<u64> = first.iter().chain(&rest).map(|x| x.to_bits()).collect();
        let joined: Vec<u64> = whole.iter().map(|x| x.to_bits()).collect();
        assert_eq!(split, joined, "b = {b:?}");
        assert!(same(&whole, &expected(3, &m, &b).unwrap()), "b = {b:?}");
        finite
    };
    assert!(run([0.3, -0.7, 1.1]));
    assert!(!run([f64::NAN, 0.0, 1.0]));
    assert!(!run([f64::INFINITY, 0.0, 1.0]));
    // A group of another length: the interpreter's error, nothing written.
    let short = [1.0; 11];
    let mut out = [7.0; 9];
    let err = code.eval_inputs(
        &BlockInputs {
            config: &short,
            ..Default::default()
        },
        &mut out,
    );
    assert_eq!(
        err,
        Err(EvalError::InputLength {
            group: InputGroup::Config,
            got: 11,
            expected: 12
        })
    );
    assert!(out.iter().all(|&x| x == 7.0));
}

#[test]
fn the_compile_threshold_never_grows_with_the_block() {
    let mut last = u32::MAX;
    for ops in (1..20_000).step_by(7) {
        let t = nhpid_jit::hot_after_ops(ops);
        assert!(t <= last, "{ops} operations: {t} after {last}");
        last = t;
    }
    assert!(nhpid_jit::hot_after_ops(1) > nhpid_jit::hot_after_ops(100_000));
    assert_eq!(nhpid_jit::hot_after_ops(1), nhpid_jit::MAX_CALLS);
    assert_eq!(nhpid_jit::hot_after_ops(usize::MAX), nhpid_jit::MIN_CALLS);
    // On real blocks: the larger LU compiles no later than the smaller.
    let (small, large) = (SolveBlock::new(1), SolveBlock::new(6));
    let (small, large) = (small.view(), large.view());
    assert!(nhpid_jit::block_ops(&large) > nhpid_jit::block_ops(&small));
    assert!(nhpid_jit::hot_after(&large) < nhpid_jit::hot_after(&small));
}
