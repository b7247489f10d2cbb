//! The native code computes what the interpreter computes, bit for bit: random programs from the
//! symbolic core's property-test generator (every op and function of the core), at random
//! points, and the edge values (non-finite inputs, poles) where both must give the same NaN or
//! infinity. The lowering performs the interpreter's operations in the interpreter's order, so
//! there is no tolerance.
//!
//! CI runs a small number of cases; `NHPID_PROPTEST_CASES` sets more for a local run.

#[path = "../../sym/tests/common/tree.rs"]
mod tree;

use nhpid_jit::TapeJit;
use nhpid_sym::{Ctx, Func, Id, Program, Rational, SymbolKind, Tape};
use proptest::prelude::*;
use tree::{NAMES, build, tree_all_ops};

fn cases(default: u32) -> u32 {
    std::env::var("NHPID_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn interpret(tape: &Tape, x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; tape.output_len()];
    tape.eval(x, &mut out, &mut tape.scratch());
    out
}

fn compile(tapes: &[&Tape]) -> Vec<nhpid_jit::Kernel> {
    let mut jit = TapeJit::new().expect("host supported");
    for t in tapes {
        jit.add(t).expect("compiles");
    }
    jit.finish().expect("finalises")
}

fn inputs(cx: &mut Ctx) -> Vec<Id> {
    NAMES.iter().map(|(n, k)| cx.symbol(n, *k)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(48), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_programs_agree_bitwise(
        ts in prop::collection::vec(tree_all_ops(), 1..5),
        points in prop::collection::vec(prop::array::uniform5(-3.0f64..3.0), 1..4),
    ) {
        let mut cx = Ctx::new();
        let outs: Vec<Id> = ts.iter().map(|t| build(&mut cx, t)).collect();
        let ins = inputs(&mut cx);
        if cx.take_error().is_some() { return Ok(()); }
        let tape = Tape::from_program(&Program::new(&cx, &ins, &outs).unwrap());
        let kernels = compile(&[&tape]);
        for p in &points {
            let want = interpret(&tape, p);
            let mut got = vec![0.0; tape.output_len()];
            kernels[0].eval(p, &mut got);
            for (w, g) in want.iter().zip(&got) {
                prop_assert!(same(*w, *g), "interpreter {w:e} ({:016x}) vs jit {g:e} ({:016x})", w.to_bits(), g.to_bits());
            }
        }
    }
}

/// Every function and power at values that exercise its edges: zero, negative, huge, NaN and
/// the infinities, where the interpreter returns NaN or ±∞ and the kernel must return the same.
#[test]
fn every_function_agrees_at_edge_values() {
    let mut cx = Ctx::new();
    let x = cx.symbol("x", SymbolKind::Coordinate);
    let mut outs = Vec::new();
    for f in [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Ln,
        Func::Atan,
    ] {
        outs.push(cx.func(f, x));
    }
    for k in [0u8, 1, 2, 3, 5, 8, 32] {
        outs.push(cx.stumpff(k, x));
    }
    for n in [-3i64, -1, 2, 3, 7, 13] {
        outs.push(cx.powi(x, n));
    }
    outs.push(cx.sqrt(x));
    outs.push(cx.pow(x, Rational::new(2, 3).unwrap()));
    outs.push(cx.pow(x, Rational::new(-5, 2).unwrap()));
    let one = cx.one();
    outs.push(cx.div(one, x));
    let ins = [x];
    let tape = Tape::from_program(&Program::new(&cx, &ins, &outs).unwrap());
    let kernels = compile(&[&tape]);
    let edges = [
        0.0,
        -0.0,
        1e-300,
        -2.5,
        0.7,
        40.0,
        -1500.0,
        1e300,
        f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for &v in &edges {
        let want = interpret(&tape, &[v]);
        let mut got = vec![0.0; tape.output_len()];
        kernels[0].eval(&[v], &mut got);
        for (i, (w, g)) in want.iter().zip(&got).enumerate() {
            assert!(
                same(*w, *g),
                "output {i} at x = {v:e}: interpreter {w:e} vs jit {g:e}"
            );
        }
    }
}

/// Many tapes in one module, each its own function, with shared constants and n-ary sums.
#[test]
fn several_tapes_in_one_module_keep_their_own_outputs() {
    let mut cx = Ctx::new();
    let ins = inputs(&mut cx);
    let tapes: Vec<Tape> = (1..=6)
        .map(|k| {
            let c = cx.int(k);
            let terms: Vec<Id> = ins.iter().map(|&s| cx.mul2(c, s)).collect();
            let sum = cx.add(&terms);
            let prod = cx.mul(&ins);
            Tape::from_program(&Program::new(&cx, &ins, &[sum, prod, c]).unwrap())
        })
        .collect();
    let kernels = compile(&tapes.iter().collect::<Vec<_>>());
    let p = [0.1, -0.2, 0.3, 1.7, -2.9];
    for (t, k) in tapes.iter().zip(&kernels) {
        let mut got = vec![0.0; 3];
        k.eval(&p, &mut got);
        assert_eq!(got, interpret(t, &p));
        assert_eq!((k.input_len(), k.output_len()), (5, 3));
    }
    // Dropping every kernel frees the module; a fresh one still compiles and runs.
    drop(kernels);
    let again = compile(&[&tapes[0]]);
    let mut got = vec![0.0; 3];
    again[0].eval(&p, &mut got);
    assert_eq!(got, interpret(&tapes[0], &p));
}

#[test]
#[should_panic(expected = "kernel called with")]
fn short_slices_panic_like_the_interpreter_instead_of_reading_out_of_bounds() {
    let mut cx = Ctx::new();
    let ins = inputs(&mut cx);
    let e = cx.add(&ins);
    let tape = Tape::from_program(&Program::new(&cx, &ins, &[e]).unwrap());
    let kernels = compile(&[&tape]);
    kernels[0].eval(&[1.0, 2.0], &mut [0.0]);
}
