//! Simplification: `input → canonical output` tables and properties.

mod common;

use common::{parse, value_of};
use nhpid_sym::{Ctx, SymbolKind};

/// Simplifies `input` and `expected` separately; both must give the same node, and the
/// simplified form must be a fixed point.
#[track_caller]
fn same(input: &str, expected: &str) {
    let mut cx = Ctx::new();
    let e = parse(&mut cx, input);
    let x = parse(&mut cx, expected);
    let se = cx.simplify(e);
    let sx = cx.simplify(x);
    assert_eq!(
        cx.display(se),
        cx.display(sx),
        "simplify({input:?}) vs simplify({expected:?})"
    );
    assert_eq!(se, sx);
    assert_eq!(cx.simplify(se), se, "idempotence on {input:?}");
    assert_eq!(cx.take_error(), None);
}

/// Simplifies `input` and compares the printed normal form.
#[track_caller]
fn shows(input: &str, expected: &str) {
    let mut cx = Ctx::new();
    let e = parse(&mut cx, input);
    let s = cx.simplify(e);
    assert_eq!(cx.display(s), expected, "simplify({input:?})");
}

#[test]
fn pythagoras_and_friends() {
    shows("sin(t)^2 + cos(t)^2", "1");
    same("m*sin(t)^2 + m*cos(t)^2 + b", "m + b");
    shows("m*sin(t)^2 + m*cos(t)^2 + x", "m + x");
    same("(sin(t)^2)/(sin(t)^2 + cos(t)^2)", "1 - cos(t)^2");
    same("sin(t)^2", "1 - cos(t)^2");
    same("sin(t)^4", "1 - 2*cos(t)^2 + cos(t)^4");
    same("sin(t)^3", "sin(t) - sin(t)*cos(t)^2");
    same("x/(sin(t)^2 + cos(t)^2)", "x");
}

#[test]
fn angle_sums_and_multiples() {
    same("sin(a+b)", "sin(a)*cos(b) + cos(a)*sin(b)");
    same("cos(a+b)", "cos(a)*cos(b) - sin(a)*sin(b)");
    same("sin(a-b)", "sin(a)*cos(b) - cos(a)*sin(b)");
    same("cos(2*t)", "2*cos(t)^2 - 1");
    same("cos(2*t)", "cos(t)^2 - sin(t)^2");
    same("cos(2*t)", "1 - 2*sin(t)^2");
    same("sin(2*t)", "2*sin(t)*cos(t)");
    same("sin(3*t)", "3*sin(t) - 4*sin(t)^3");
    same("cos(3*t)", "4*cos(t)^3 - 3*cos(t)");
    same("sin(-2*t)", "-2*sin(t)*cos(t)");
    same("sin(a + x)", "sin(a)*cos(x) + cos(a)*sin(x)");
    same("cos(a)*cos(b) - sin(a)*sin(b) - cos(a+b)", "0");
    same("tan(t)*cos(t)", "sin(t)");
}

#[test]
fn polynomials_and_fractions() {
    same("x - x", "0");
    same("(x+y)^2 - x^2 - 2*x*y - y^2", "0");
    same("(x+y)*(x-y)", "x^2 - y^2");
    same("m*x/m", "x");
    same("(m*x + m*y)/m", "x + y");
    same("x/y + y/x", "(x^2 + y^2)/(x*y)");
    same("1/(x+1) + 1/(x+1)", "2/(1+x)");
    same("(x+1)/(2*x+2)", "1/2");
    same("(x^2 + x)/x", "x + 1");
    same("1/(1/x)", "x");
    same("sqrt(x)*sqrt(x)*y", "x*y");
    same("exp(ln(x)) - x", "0");
    same("exp(sin(t)^2 + cos(t)^2)", "exp(1)");
    same("sqrt(sin(t)^2 + cos(t)^2)", "1");
    same("(x + y)/(2*x + 2*y) - 1/2", "0");
    same("sin(x)^2 + cos(x)^2", "1");
}

#[test]
fn rotation_free_zero_tests() {
    let mut cx = Ctx::new();
    let e = parse(
        &mut cx,
        "(sin(a)*cos(b) + cos(a)*sin(b))^2 + cos(a+b)^2 - 1",
    );
    assert!(cx.is_zero(e));
    let e = parse(&mut cx, "sin(a)^2 - 1");
    assert!(!cx.is_zero(e));
}

#[test]
fn simplify_preserves_value_on_table() {
    let inputs = [
        "sin(a+2*b)*cos(a-b)/(1 + cos(b)^2)",
        "(x+y)^3/(x*y) - tan(a)",
        "sqrt(x^2 + 1)*(sin(t)^2 - 1)/(cos(t)^2 + x)",
        "sin(x + y)^2 + exp(2*t)*ln(x + 3)",
    ];
    for s in inputs {
        let mut cx = Ctx::new();
        let e = parse(&mut cx, s);
        let r = cx.simplify(e);
        for seed in 0..5 {
            let env = |id| value_of(&cx, id, seed);
            let (v, w) = (cx.eval(e, &env), cx.eval(r, &env));
            assert!((v - w).abs() <= 1e-9 * (1.0 + v.abs()), "{s}: {v} vs {w}");
        }
        assert_eq!(cx.simplify(r), r, "idempotence on {s}");
    }
}

/// `x + y − (x + y)` used to keep the nested sum whole and print as `t − t`.
#[test]
fn a_nested_sum_cancels_against_its_own_terms() {
    let mut cx = Ctx::new();
    let x = cx.symbol("x", SymbolKind::Coordinate);
    let y = cx.symbol("y", SymbolKind::Coordinate);
    let z = cx.symbol("z", SymbolKind::Coordinate);
    let s = cx.add2(x, y);
    let d = cx.sub(s, s);
    assert_eq!(cx.display(d), "0");
    // A nested sum overlapping flat terms is distributed: `z + x + y − (x + y)` is `z`.
    let zs = cx.add2(z, s);
    let e = cx.sub(zs, s);
    assert_eq!(cx.display(e), "z");
    // One sharing nothing stays whole: `z + 2(x + y)`.
    let two = cx.int(2);
    let ts = cx.mul2(two, s);
    let f = cx.add2(z, ts);
    assert_eq!(cx.display(f), "z + 2*(x + y)");
}
