//! The nesting limit: an expression may nest `MAX_NESTING` levels deep, and one level more is a
//! clean E0008 at the opener that passes the limit, never a stack overflow.

use nhpid_spec::ast::ItemKind;
use nhpid_spec::{MAX_NESTING, codes, parse};

const N: usize = MAX_NESTING as usize;

/// `system S { morse EXPR; }`, with the byte offset where `EXPR` starts.
fn morse(expr: &str) -> (String, usize) {
    let head = "system S { morse ";
    (format!("{head}{expr}; }}"), head.len())
}

/// An expression nesting `levels` deep, with the offset of its last opener.
type Shape = fn(usize) -> (String, usize);

/// Each way of nesting.
fn shapes() -> Vec<(&'static str, Shape)> {
    vec![
        ("parentheses", |n| {
            (format!("{}x{}", "(".repeat(n), ")".repeat(n)), n - 1)
        }),
        ("unary minus", |n| (format!("{}x", "-".repeat(n)), n - 1)),
        ("calls", |n| {
            (format!("{}x{}", "sin(".repeat(n), ")".repeat(n)), 4 * n - 1)
        }),
        ("exponents", |n| (format!("x{}", "^x".repeat(n)), 2 * n - 1)),
        ("mixed", |n| {
            let openers = ["(", "-", "cos(", "2^"];
            let mut s = String::new();
            let mut last = 0;
            for k in 0..n {
                last = s.len() + openers[k % 4].len() - 1;
                s.push_str(openers[k % 4]);
            }
            s.push('x');
            for k in (0..n).rev() {
                if openers[k % 4].ends_with('(') {
                    s.push(')');
                }
            }
            (s, last)
        }),
    ]
}

#[test]
fn the_limit_parses_and_one_level_more_is_an_error() {
    for (what, shape) in shapes() {
        let (src, _) = morse(&shape(N).0);
        let f = parse(&src).unwrap_or_else(|d| panic!("{what}: {N} levels must parse: {d:?}"));
        assert!(matches!(f.items[0].kind, ItemKind::Morse(_)), "{what}");

        let (expr, last) = shape(N + 1);
        let (src, at) = morse(&expr);
        let d = parse(&src).expect_err(what);
        assert_eq!(
            d.len(),
            1,
            "{what}: one diagnostic, recovery skips the item: {d:?}"
        );
        assert_eq!(d[0].code, codes::TOO_DEEP, "{what}");
        let opener = d[0].primary;
        assert_eq!(
            opener.start,
            at + last,
            "{what}: the caret is at the opener past the limit"
        );
        assert_eq!(opener.end, opener.start + 1, "{what}");
    }
}

#[test]
fn metric_brackets_count_as_levels() {
    let parens = |n: usize| format!("{}m{}", "(".repeat(n), ")".repeat(n));
    let spec = |metric: String| format!("system S {{ metric {metric}; }}");
    // `diag(` is one level, `[[` two
    assert!(parse(&spec(format!("diag({})", parens(N - 1)))).is_ok());
    assert!(parse(&spec(format!("[[{}]]", parens(N - 2)))).is_ok());
    for too_deep in [
        format!("diag({})", parens(N)),
        format!("[[{}]]", parens(N - 1)),
    ] {
        let d = parse(&spec(too_deep)).unwrap_err();
        assert_eq!(d[0].code, codes::TOO_DEEP);
    }
}

#[test]
fn errors_after_a_too_deep_item_are_still_reported() {
    let src = format!(
        "system S {{ morse {}x{}; gains kp 1; }}",
        "(".repeat(N + 1),
        ")".repeat(N + 1)
    );
    let d = parse(&src).unwrap_err();
    let found: Vec<_> = d.iter().map(|d| d.code).collect();
    assert_eq!(found, [codes::TOO_DEEP, codes::EXPECTED]);
}

#[test]
fn the_docs_level_count_example_holds() {
    // docs/spec-language.md: `x` sits at level 3 in `-sin((x))^2`
    let wrap = |n: usize| format!("{}-sin((x))^2{}", "(".repeat(n), ")".repeat(n));
    assert!(parse(&morse(&wrap(N - 3)).0).is_ok());
    assert_eq!(
        parse(&morse(&wrap(N - 2)).0).unwrap_err()[0].code,
        codes::TOO_DEEP
    );
}
