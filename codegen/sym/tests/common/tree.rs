//! The random expressions of the property tests, shared with the native back end's tests
//! (`codegen/jit/tests/`), which include this file by path.
#![allow(dead_code)]

use nhpid_sym::{Ctx, Id, Rational, SymbolKind};
use proptest::prelude::*;

/// A random expression over x, y (coordinates), a, b (angles), m (parameter).
#[derive(Clone, Debug)]
pub enum T {
    Sym(usize),
    Int(i8),
    Add(Box<T>, Box<T>),
    Sub(Box<T>, Box<T>),
    Mul(Box<T>, Box<T>),
    Div(Box<T>, Box<T>),
    Pow(Box<T>, i8),
    Sin(Box<T>),
    Cos(Box<T>),
    Exp(Box<T>),
    Stumpff(u8, Box<T>),
    Atan(Box<T>),
    /// Only in [`tree_all_ops`]: `tan(sin a)`, `ln(1 + a²)`, `sqrt(1 + a²)`, `(1 + a²)^(1/3)`.
    Tan(Box<T>),
    Ln(Box<T>),
    Sqrt(Box<T>),
    Cbrt(Box<T>),
}

pub const NAMES: [(&str, SymbolKind); 5] = [
    ("x", SymbolKind::Coordinate),
    ("y", SymbolKind::Coordinate),
    ("a", SymbolKind::Angle),
    ("b", SymbolKind::Angle),
    ("m", SymbolKind::Parameter),
];

pub fn tree() -> impl Strategy<Value = T> {
    let leaf = prop_oneof![
        (0..NAMES.len()).prop_map(T::Sym),
        (-3i8..=3).prop_map(T::Int)
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Add(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Sub(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Mul(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Div(a.into(), b.into())),
            (inner.clone(), -2i8..=3).prop_map(|(a, k)| T::Pow(a.into(), k)),
            inner.clone().prop_map(|a| T::Sin(a.into())),
            inner.clone().prop_map(|a| T::Cos(a.into())),
            inner.clone().prop_map(|a| T::Exp(a.into())),
            inner.clone().prop_map(|a| T::Atan(a.into())),
            (0u8..5, inner).prop_map(|(k, a)| T::Stumpff(k, a.into())),
        ]
    })
}

pub fn build(cx: &mut Ctx, t: &T) -> Id {
    match t {
        T::Sym(i) => cx.symbol(NAMES[*i].0, NAMES[*i].1),
        T::Int(k) => cx.int(i64::from(*k)),
        T::Add(a, b) | T::Sub(a, b) | T::Mul(a, b) | T::Div(a, b) => {
            let (x, y) = (build(cx, a), build(cx, b));
            match t {
                T::Add(..) => cx.add2(x, y),
                T::Sub(..) => cx.sub(x, y),
                T::Mul(..) => cx.mul2(x, y),
                _ => cx.div(x, y),
            }
        }
        T::Pow(a, k) => {
            let x = build(cx, a);
            cx.powi(x, i64::from(*k))
        }
        T::Sin(a) => {
            let x = build(cx, a);
            cx.sin(x)
        }
        T::Cos(a) => {
            let x = build(cx, a);
            cx.cos(x)
        }
        T::Exp(a) => {
            let x = build(cx, a);
            // Keep magnitudes tame: exp of a bounded argument.
            let s = cx.sin(x);
            cx.exp(s)
        }
        T::Atan(a) => {
            let x = build(cx, a);
            cx.atan(x)
        }
        T::Stumpff(k, a) => {
            // An argument in [−12, 12]: both sides of 0 and of the series window.
            let x = build(cx, a);
            let s = cx.sin(x);
            let twelve = cx.int(12);
            let arg = cx.mul2(twelve, s);
            cx.stumpff(*k, arg)
        }
        T::Tan(a) => {
            let x = build(cx, a);
            let s = cx.sin(x);
            cx.tan(s)
        }
        T::Ln(a) | T::Sqrt(a) | T::Cbrt(a) => {
            // Of `1 + a²`: positive, so every value is real.
            let x = build(cx, a);
            let sq = cx.powi(x, 2);
            let one = cx.one();
            let arg = cx.add2(one, sq);
            match t {
                T::Ln(_) => cx.ln(arg),
                T::Sqrt(_) => cx.sqrt(arg),
                _ => cx.pow(arg, Rational::new(1, 3).expect("1/3")),
            }
        }
    }
}

/// [`tree`] with every function of the symbolic core (tan, ln, square and cube roots too).
pub fn tree_all_ops() -> impl Strategy<Value = T> {
    let leaf = prop_oneof![
        (0..NAMES.len()).prop_map(T::Sym),
        (-3i8..=3).prop_map(T::Int)
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Add(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Sub(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Mul(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Div(a.into(), b.into())),
            (inner.clone(), -2i8..=5).prop_map(|(a, k)| T::Pow(a.into(), k)),
            inner.clone().prop_map(|a| T::Sin(a.into())),
            inner.clone().prop_map(|a| T::Cos(a.into())),
            inner.clone().prop_map(|a| T::Exp(a.into())),
            inner.clone().prop_map(|a| T::Atan(a.into())),
            (0u8..8, inner.clone()).prop_map(|(k, a)| T::Stumpff(k, a.into())),
            inner.clone().prop_map(|a| T::Tan(a.into())),
            inner.clone().prop_map(|a| T::Ln(a.into())),
            inner.clone().prop_map(|a| T::Sqrt(a.into())),
            inner.prop_map(|a| T::Cbrt(a.into())),
        ]
    })
}
