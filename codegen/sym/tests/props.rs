//! Property tests: values, derivatives, tapes and determinism (fixed, modest case budgets).

mod common;

use common::tree::{NAMES, T, build, tree};
use common::value_of;
use nhpid_sym::{Ctx, Id, Program, SymbolKind, Tape};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = [f64; 5]> {
    prop::array::uniform5(-1.7f64..1.7)
}

fn env(cx: &Ctx, p: [f64; 5]) -> impl Fn(Id) -> f64 + '_ {
    move |id| {
        let name = cx.display(id);
        let i = NAMES
            .iter()
            .position(|(n, _)| *n == name)
            .expect("known symbol");
        p[i]
    }
}

/// Values that are safe to compare: finite and not near a pole.
fn tame(v: f64) -> bool {
    v.is_finite() && v.abs() < 1e5
}

fn close(v: f64, w: f64, tol: f64) -> bool {
    (v - w).abs() <= tol * (1.0 + v.abs().max(w.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn simplify_preserves_value_and_is_idempotent(t in tree(), p in point()) {
        let mut cx = Ctx::new();
        let e = build(&mut cx, &t);
        if cx.take_error().is_some() { return Ok(()); }
        let s = cx.simplify(e);
        if cx.take_error().is_some() { return Ok(()); }
        let (v, w) = { let f = env(&cx, p); (cx.eval(e, &f), cx.eval(s, &f)) };
        if tame(v) && tame(w) {
            prop_assert!(close(v, w, 1e-7), "{} = {v}, simplified {} = {w}", cx.display(e), cx.display(s));
        }
        prop_assert_eq!(cx.simplify(s), s, "not idempotent: {}", cx.display(s));
    }

    #[test]
    fn factoring_preserves_value_and_is_idempotent(t in tree(), p in point()) {
        let mut cx = Ctx::new();
        let e = build(&mut cx, &t);
        // Expanded forms have the most to factor.
        let s = cx.simplify(e);
        if cx.take_error().is_some() { return Ok(()); }
        let f = cx.factor_common(s);
        let (v, w) = { let env = env(&cx, p); (cx.eval(s, &env), cx.eval(f, &env)) };
        if tame(v) && tame(w) {
            prop_assert!(close(v, w, 1e-9), "{} = {v}, factored {} = {w}", cx.display(s), cx.display(f));
        }
        prop_assert_eq!(cx.factor_common(f), f, "not idempotent: {}", cx.display(f));
    }

    #[test]
    fn derivative_matches_central_difference(t in tree(), p in point(), k in 0usize..5) {
        let mut cx = Ctx::new();
        let e = build(&mut cx, &t);
        let sym = cx.symbol(NAMES[k].0, NAMES[k].1);
        let d = cx.diff(e, sym);
        let h = 1e-5;
        let at = |cx: &Ctx, q: [f64; 5]| cx.eval(e, &env(cx, q));
        let (mut pp, mut pm) = (p, p);
        pp[k] += h;
        pm[k] -= h;
        let fd = (at(&cx, pp) - at(&cx, pm)) / (2.0 * h);
        let dv = cx.eval(d, &env(&cx, p));
        let f0 = at(&cx, p);
        if tame(fd) && tame(dv) && tame(f0) && fd.abs() < 1e3 {
            prop_assert!(close(fd, dv, 1e-4), "d/d{} {} : fd {fd} vs {dv}", NAMES[k].0, cx.display(e));
        }
    }

    #[test]
    fn tape_and_program_match_tree(ts in prop::collection::vec(tree(), 1..4), p in point()) {
        let mut cx = Ctx::new();
        let outs: Vec<Id> = ts.iter().map(|t| build(&mut cx, t)).collect();
        let inputs: Vec<Id> = NAMES.iter().map(|(n, k)| cx.symbol(n, *k)).collect();
        if cx.take_error().is_some() { return Ok(()); }
        let prog = Program::new(&cx, &inputs, &outs).unwrap();
        let tape = Tape::from_program(&prog);
        prop_assert_eq!(tape.input_len(), 5);
        prop_assert_eq!(tape.output_len(), outs.len());
        let mut scratch = tape.scratch();
        let mut got = vec![0.0; outs.len()];
        tape.eval(&p, &mut got, &mut scratch);
        let direct = run_program(&prog, &p);
        for (i, &o) in outs.iter().enumerate() {
            let want = cx.eval(o, &env(&cx, p));
            if tame(want) {
                prop_assert!(close(want, got[i], 1e-9), "tape {} vs tree {want}", got[i]);
                prop_assert!(close(want, direct[i], 1e-9), "program {} vs tree {want}", direct[i]);
            }
        }
    }

    #[test]
    fn no_scheduled_expression_cancels_itself(t in tree(), u in tree(), c in -3i8..=3) {
        let mut cx = Ctx::new();
        let (e, f) = (build(&mut cx, &t), build(&mut cx, &u));
        // A sum minus itself is zero, and a nested copy of a sum's terms cancels against them.
        let s = cx.add2(e, f);
        let d = cx.sub(s, s);
        prop_assert!(cx.as_rational(d).is_some_and(|r| r.is_zero()), "{}", cx.display(d));
        let k = cx.int(i64::from(c));
        let ks = cx.mul2(k, s);
        let ke = cx.mul2(k, e);
        let kf = cx.mul2(k, f);
        let flat = cx.add2(ke, kf);
        let r = cx.sub(flat, ks);
        let inputs: Vec<Id> = NAMES.iter().map(|(n, k)| cx.symbol(n, *k)).collect();
        let outs = [e, f, s, r, cx.factor_common(e), cx.factor_common(r)];
        if cx.take_error().is_some() { return Ok(()); }
        let prog = Program::new(&cx, &inputs, &outs).unwrap();
        prop_assert_eq!(prog.self_cancelling(), None, "{}", prog.to_text(&cx));
    }

    #[test]
    fn program_text_is_independent_of_build_order(ts in prop::collection::vec(tree(), 1..5)) {
        let mut a = Ctx::new();
        let outs_a: Vec<Id> = ts.iter().map(|t| build(&mut a, t)).collect();
        let mut b = Ctx::new();
        // Different history: build in reverse order, after unrelated noise.
        let _ = build(&mut b, &T::Add(Box::new(T::Sym(4)), Box::new(T::Sin(Box::new(T::Sym(1))))));
        let mut outs_b: Vec<Id> = ts.iter().rev().map(|t| build(&mut b, t)).collect();
        outs_b.reverse();
        let ins_a: Vec<Id> = NAMES.iter().map(|(n, k)| a.symbol(n, *k)).collect();
        let ins_b: Vec<Id> = NAMES.iter().map(|(n, k)| b.symbol(n, *k)).collect();
        if a.take_error().is_some() { return Ok(()); }
        let pa = Program::new(&a, &ins_a, &outs_a).unwrap();
        let pb = Program::new(&b, &ins_b, &outs_b).unwrap();
        prop_assert_eq!(pa.to_text(&a), pb.to_text(&b));
        // And the same after simplification.
        let sa: Vec<Id> = outs_a.iter().map(|&e| a.simplify(e)).collect();
        let sb: Vec<Id> = outs_b.iter().map(|&e| b.simplify(e)).collect();
        for (x, y) in sa.iter().zip(&sb) {
            prop_assert_eq!(a.display(*x), b.display(*y));
            prop_assert_eq!(a.content_hash(*x), b.content_hash(*y));
        }
    }
}

/// Direct interpretation of a [`Program`] (independent of [`Tape`]).
fn run_program(p: &Program, inputs: &[f64]) -> Vec<f64> {
    use nhpid_sym::{Op, Operand};
    let mut t: Vec<f64> = Vec::with_capacity(p.temps.len());
    let val = |t: &Vec<f64>, o: &Operand| match o {
        Operand::Input(i) => inputs[*i],
        Operand::Temp(i) => t[*i],
        Operand::Const(r) => r.to_f64(),
    };
    for temp in &p.temps {
        let v = match &temp.op {
            Op::Add(v) => v.iter().map(|o| val(&t, o)).sum(),
            Op::Mul(v) => v.iter().map(|o| val(&t, o)).product(),
            Op::Neg(a) => -val(&t, a),
            Op::Sub(a, b) => val(&t, a) - val(&t, b),
            Op::Div(a, b) => val(&t, a) / val(&t, b),
            Op::Powi(a, n) => val(&t, a).powi(*n),
            Op::Sqrt(a) => val(&t, a).sqrt(),
            Op::Pow(a, e) => val(&t, a).powf(*e),
            Op::Func(f, a) => f.apply(val(&t, a)),
        };
        t.push(v);
    }
    p.outputs.iter().map(|o| val(&t, o)).collect()
}

#[test]
fn use_counts_and_keys_are_stable_under_a_coefficient_change() {
    let build_pair = |c: i64| {
        let mut cx = Ctx::new();
        let x = cx.symbol("x", SymbolKind::Coordinate);
        let a = cx.symbol("a", SymbolKind::Angle);
        let s = cx.sin(a);
        let k = cx.int(c);
        let kx = cx.mul2(k, x);
        let sx = cx.mul2(s, x);
        let e1 = cx.add2(sx, kx);
        let e2 = cx.powi(s, 2);
        let p = Program::new(&cx, &[x, a], &[e1, e2]).unwrap();
        let keys: Vec<u64> = p.temps.iter().map(|t| t.key).collect();
        let sin_at = p
            .temps
            .iter()
            .position(|t| matches!(t.op, nhpid_sym::Op::Func(nhpid_sym::Func::Sin, _)))
            .unwrap();
        (keys, p.use_counts()[sin_at])
    };
    let (k3, u3) = build_pair(3);
    let (k5, _) = build_pair(5);
    // sin(a), sin(a)*x and sin(a)^2 do not depend on the coefficient.
    let shared = k3.iter().filter(|k| k5.contains(k)).count();
    assert_eq!(shared, 3, "{k3:?} vs {k5:?}");
    assert_eq!(k3.len(), 5);
    assert_eq!(u3, 2, "sin(a) is used twice");
    let _ = value_of;
}
