//! Construction-time canonical forms, display and errors.

mod common;

use common::parse;
use nhpid_sym::{Ctx, Node, Rational, SymError, SymbolKind};

#[track_caller]
fn canon(input: &str, expected: &str) {
    let mut cx = Ctx::new();
    let e = parse(&mut cx, input);
    assert_eq!(cx.display(e), expected, "construction of {input:?}");
    assert_eq!(cx.take_error(), None);
}

#[test]
fn construction_table() {
    canon("2*x + 3*x", "5*x");
    canon("x - x", "0");
    canon("x*x^2", "x^3");
    canon("x^0", "1");
    canon("0*x", "0");
    canon("(x^2)^3", "x^6");
    canon("x*y/y", "x");
    canon("4^(1/2)", "2");
    canon("8^(1/3)*y", "2*y");
    canon("1 + x + 2 - 3", "x");
    canon("-x + y", "y - x");
    canon("x/y", "x/y");
    canon("x/(2*y)", "x/(2*y)");
    canon("(x+y)*(x+y)", "(x + y)^2");
    canon("sqrt(x)*sqrt(x)", "x");
    canon("sin(-x)", "-sin(x)");
    canon("cos(-x)", "cos(x)");
    canon("sin(0) + cos(0)", "1");
    canon("exp(ln(x))", "x");
    canon("(2*x)^2", "4*x^2");
    canon("x - 2*x*y", "x - 2*x*y");
    canon("sin(t)^2 - 2*x*y", "sin(t)^2 - 2*x*y");
}

#[test]
fn order_independent_ids_and_hashes() {
    let mut a = Ctx::new();
    let mut b = Ctx::new();
    let _ = parse(&mut b, "z*q + w"); // different history in b
    let ea = parse(&mut a, "x*y + sin(t)*m - 3*x^2");
    let eb = parse(&mut b, "-3*x^2 + m*sin(t) + y*x");
    assert_eq!(a.display(ea), b.display(eb));
    assert_eq!(a.content_hash(ea), b.content_hash(eb));
}

#[test]
fn hash_consing_shares_nodes() {
    let mut cx = Ctx::new();
    let e1 = parse(&mut cx, "x*y + 1");
    let e2 = parse(&mut cx, "1 + y*x");
    assert_eq!(e1, e2);
}

#[test]
fn overflow_is_an_error_not_a_number() {
    let mut cx = Ctx::new();
    let two = cx.int(2);
    let big = cx.powi(two, 100);
    assert_eq!(cx.take_error(), None);
    let e = cx.mul2(big, big);
    assert_eq!(cx.take_error(), Some(SymError::Overflow));
    assert!(cx.eval(e, &|_| 1.0).is_nan());
    assert_eq!(
        nhpid_sym::Program::new(&cx, &[], &[e]).unwrap_err(),
        SymError::Overflow
    );
    assert!(
        Rational::from_int(i128::MAX)
            .checked_add(Rational::ONE)
            .is_err()
    );
    assert_eq!(Rational::new(1, 0), Err(SymError::DivisionByZero));
    let x = cx.symbol("x", SymbolKind::Coordinate);
    assert_eq!(cx.pow_expr(x, x), Err(SymError::NonConstantExponent));
}

#[test]
fn node_invariants() {
    let mut cx = Ctx::new();
    let e = parse(&mut cx, "3 + x + y*2");
    let Node::Add(t) = cx.node(e) else { panic!() };
    assert_eq!(t.len(), 3);
    assert_eq!(cx.as_rational(t[0]), Some(Rational::from_int(3)));
    let syms = cx.symbols_in(e);
    let names: Vec<String> = syms.iter().map(|&s| cx.display(s)).collect();
    assert_eq!(names, ["x", "y"]);
    assert!(cx.depends_on(e, syms[0]));
    assert!(!cx.is_const(e));
}

#[test]
fn rational_basics() {
    let r = Rational::new(6, -4).unwrap();
    assert_eq!((r.num(), r.den()), (-3, 2));
    assert_eq!(r.to_string(), "-3/2");
    assert!(Rational::new(1, 3).unwrap() < Rational::new(1, 2).unwrap());
    assert!(Rational::new(-7, 3).unwrap() < Rational::new(-2, 1).unwrap());
    assert_eq!(
        Rational::new(4, 9)
            .unwrap()
            .exact_pow(Rational::new(3, 2).unwrap()),
        Some(Rational::new(8, 27).unwrap())
    );
}

/// Derivatives and substitutions skip subtrees by a 64-bit mask of their symbols; symbols 64
/// apart share a bit, which must never make a dependent subtree look independent or the other
/// way round.
#[test]
fn symbols_sharing_a_mask_bit_differentiate_and_substitute_exactly() {
    let mut cx = Ctx::new();
    let xs: Vec<_> = (0..130)
        .map(|i| cx.symbol(&format!("x{i}"), SymbolKind::Coordinate))
        .collect();
    let (a, b, c) = (xs[0], xs[64], xs[128]); // one bit
    let y = xs[1];
    let ab = cx.mul2(a, b);
    let e = cx.sin(ab);
    let by = cx.mul2(b, y);
    let (da, dc) = (cx.diff(by, a), cx.diff(by, c));
    assert_eq!((cx.display(da), cx.display(dc)), ("0".into(), "0".into()));
    let d = cx.diff(e, b);
    assert_eq!(cx.display(d), "x0*cos(x0*x64)");
    let two = cx.int(2);
    let s = cx.substitute(by, &[(c, two)]);
    assert_eq!(s, by, "x128 does not occur");
    let s = cx.substitute(by, &[(b, two)]);
    assert_eq!(cx.display(s), "2*x1");
}

/// `Op::operands` borrows an n-ary op's list and copies a unary or binary op's operands: the
/// same operands, in order, either way; equal ops are scheduled once.
#[test]
fn operands_of_every_arity_and_shared_ops() {
    use nhpid_sym::{Op, Operand, Program};
    let mut cx = Ctx::new();
    let [x, y, z] = ["x", "y", "z"].map(|n| cx.symbol(n, SymbolKind::Coordinate));
    let q = cx.div(y, z);
    let d = cx.sub(x, q);
    let s = cx.sin(d);
    let p3 = cx.mul(&[x, y, z]);
    let e = cx.add(&[s, p3]);
    let e2 = cx.mul2(e, s);
    let p = Program::new(&cx, &[x, y, z], &[e, e2, s]).unwrap();
    for t in &p.temps {
        let by_value: Vec<Operand> = t.op.operands().into_iter().collect();
        assert_eq!(&by_value[..], &t.op.operands()[..]);
        let n = match &t.op {
            Op::Add(v) | Op::Mul(v) => v.len(),
            Op::Sub(..) | Op::Div(..) => 2,
            _ => 1,
        };
        assert_eq!(by_value.len(), n, "{:?}", t.op);
    }
    let sines = p
        .temps
        .iter()
        .filter(|t| matches!(t.op, Op::Func(..)))
        .count();
    assert_eq!(sines, 1, "sin(x - y/z) is one temp");
}
