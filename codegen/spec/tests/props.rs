//! Property tests: the front end never panics, and the printer round-trips generated ASTs.
//! Fixed, modest case budgets keep the whole file well under a second or two.

use nhpid_spec::ast::*;
use nhpid_spec::{Number, Span, codes, load, parse, print, render};
use proptest::prelude::*;

const SHIPPED: &[&str] = &[
    include_str!("../../../specs/unicycle.nhpid"),
    include_str!("../../../specs/spherical_robot.nhpid"),
    include_str!("../../../specs/ntrailer/ntrailer_2.nhpid"),
];

/// Runs the whole front end, rendering whatever comes out: none of it may panic.
fn front_end(src: &str) {
    match load(src) {
        Ok(c) => {
            let _ = render(&c.warnings, "p.nhpid", src);
            let text = print(&parse(src).expect("load succeeded, so parse does"));
            assert!(
                load(&text).is_ok(),
                "a spec that loads must load after printing:\n{text}"
            );
        }
        Err(d) => {
            assert!(!d.is_empty());
            let _ = render(&d, "p.nhpid", src);
        }
    }
}

/// Runs [`front_end`] on a thread with a 2 MiB stack (the default for spawned threads, set
/// explicitly so `RUST_MIN_STACK` cannot raise it) and returns the diagnostic codes. An overflow
/// would abort the whole test binary, so merely finishing is half the assertion.
fn codes_on_a_small_stack(src: String) -> Vec<&'static str> {
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            front_end(&src);
            load(&src)
                .err()
                .unwrap_or_default()
                .iter()
                .map(|d| d.code)
                .collect()
        })
        .expect("spawn")
        .join()
        .expect("the front end does not panic")
}

#[test]
fn ten_thousand_levels_are_a_diagnostic_not_a_crash() {
    let deep = [
        "(".repeat(10_000),
        "-".repeat(10_000),
        "sin(".repeat(10_000),
        "x^".repeat(10_000),
    ];
    for d in deep {
        // outside a system: only "expected `system`", but it must get that far
        assert!(!codes_on_a_small_stack(d.clone()).is_empty());
        for src in [
            format!("system S {{ space x: R; morse {d}x; }}"),
            format!("system S {{ space x: R; metric diag({d}; morse x; }}"),
        ] {
            let found = codes_on_a_small_stack(src);
            assert!(found.contains(&codes::TOO_DEEP), "{found:?}");
        }
    }
}

const TOKENS: &[&str] = &[
    "system",
    "S",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    ",",
    ";",
    ":",
    "=",
    "+",
    "-",
    "*",
    "/",
    "^",
    "space",
    "x",
    "R",
    "S1",
    "SO3",
    "Q",
    "w0",
    "dx",
    "param",
    "m",
    "1",
    "0.5",
    "1e-3",
    "let",
    "metric",
    "diag",
    "kinetic",
    "dot",
    "constraint",
    "sin",
    "morse",
    "gains",
    "kp",
    "kd",
    "ki",
    "initial",
    "reference",
    "t",
    "rotvec",
    "option",
    "projection",
    "kkt",
    "disturbance",
    "potential",
    "//c\n",
    "0",
    "3",
];

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, String),
    Replace(usize, usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let text = prop_oneof![
        proptest::sample::select(TOKENS).prop_map(str::to_string),
        any::<char>().prop_map(|c| c.to_string()),
    ];
    prop_oneof![
        (any::<usize>(), 1usize..12).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), text.clone()).prop_map(|(a, t)| Mutation::Insert(a, t)),
        (any::<usize>(), 1usize..6, text).prop_map(|(a, n, t)| Mutation::Replace(a, n, t)),
    ]
}

/// The char boundary at or before `i % (len + 1)`.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i % (s.len() + 1);
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(mut s: String, muts: &[Mutation]) -> String {
    for m in muts {
        match m {
            Mutation::Delete(a, n) => {
                let a = boundary(&s, *a);
                let b = boundary(&s, a + n);
                if b > a {
                    s.replace_range(a..b, "");
                }
            }
            Mutation::Insert(a, t) => {
                let a = boundary(&s, *a);
                s.insert_str(a, t);
            }
            Mutation::Replace(a, n, t) => {
                let a = boundary(&s, *a);
                let b = boundary(&s, a + n).max(a);
                s.replace_range(a..b, t);
            }
        }
    }
    s
}

// ---- an AST strategy for the round trip ----

fn ident() -> impl Strategy<Value = Ident> {
    proptest::sample::select(
        &[
            "x", "y", "theta", "dx", "m", "J", "a_1", "Q", "w0", "diag", "kp",
        ][..],
    )
    .prop_map(|n| Ident {
        name: n.to_string(),
        span: Span::default(),
    })
}

fn number() -> impl Strategy<Value = Number> {
    (0i128..100_000, 0u32..5).prop_map(|(m, k)| Number::new(m, 10i128.pow(k)))
}

fn signed() -> impl Strategy<Value = Number> {
    (number(), any::<bool>()).prop_map(|(n, neg)| if neg { Number::new(-n.num, n.den) } else { n })
}

fn e(kind: ExprKind) -> Expr {
    Expr::new(kind, Span::default())
}

fn expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        number().prop_map(|n| e(ExprKind::Num(n))),
        ident().prop_map(|i| e(ExprKind::Name(i))),
        (ident(), 0u32..4, 0u32..4).prop_map(|(b, i, j)| e(ExprKind::Index {
            base: b,
            i: (i, Span::default()),
            j: (j, Span::default())
        })),
    ];
    leaf.prop_recursive(5, 40, 3, |inner| {
        let op = proptest::sample::select(
            &[BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div, BinOp::Pow][..],
        );
        prop_oneof![
            inner.clone().prop_map(|a| e(ExprKind::Neg(Box::new(a)))),
            (op, inner.clone(), inner.clone()).prop_map(|(o, a, b)| e(ExprKind::Binary(
                o,
                Box::new(a),
                Box::new(b)
            ))),
            (ident(), proptest::collection::vec(inner, 0..3))
                .prop_map(|(f, args)| e(ExprKind::Call(f, args))),
        ]
    })
}

fn num_assigns() -> impl Strategy<Value = Vec<NumAssign>> {
    proptest::collection::vec(
        (ident(), signed()).prop_map(|(name, value)| NumAssign {
            name,
            value,
            value_span: Span::default(),
            span: Span::default(),
        }),
        1..3,
    )
}

fn item() -> impl Strategy<Value = Item> {
    let z = Span::default();
    let factor = (
        ident(),
        ident(),
        proptest::option::of(proptest::collection::vec(ident(), 0..3)),
    )
        .prop_map(move |(name, kind, args)| FactorDecl {
            name,
            kind,
            args,
            span: z,
        });
    let kind = prop_oneof![
        proptest::collection::vec(factor, 1..4).prop_map(ItemKind::Space),
        num_assigns().prop_map(ItemKind::Param),
        num_assigns().prop_map(ItemKind::Gains),
        num_assigns().prop_map(ItemKind::Disturbance),
        (ident(), expr()).prop_map(|(n, x)| ItemKind::Let(n, x)),
        proptest::collection::vec(expr(), 0..3)
            .prop_map(move |v| ItemKind::Metric(MetricExpr::Diag(v, z))),
        proptest::collection::vec(
            proptest::collection::vec(expr(), 0..3).prop_map(move |r| (r, z)),
            1..3
        )
        .prop_map(move |rows| ItemKind::Metric(MetricExpr::Matrix(rows, z))),
        expr().prop_map(ItemKind::Kinetic),
        expr().prop_map(ItemKind::Constraint),
        expr().prop_map(ItemKind::Morse),
        expr().prop_map(ItemKind::Potential),
        proptest::collection::vec(
            (ident(), expr()).prop_map(move |(name, value)| Assign {
                name,
                value,
                span: z
            }),
            1..3
        )
        .prop_map(ItemKind::Initial),
        proptest::collection::vec(
            (ident(), expr()).prop_map(move |(name, value)| Assign {
                name,
                value,
                span: z
            }),
            1..3
        )
        .prop_map(ItemKind::Reference),
        (ident(), ident()).prop_map(|(a, b)| ItemKind::Option(a, b)),
    ];
    kind.prop_map(move |kind| Item {
        kind,
        keyword: z,
        span: z,
    })
}

fn spec_file() -> impl Strategy<Value = SpecFile> {
    (
        proptest::collection::vec("[a-z0-9]{0,8}", 0..2),
        ident(),
        proptest::collection::vec(item(), 0..6),
    )
        .prop_map(|(comments, name, items)| SpecFile {
            comments,
            name,
            items,
            span: Span::default(),
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_strings_never_panic(s in "\\PC{0,120}") {
        front_end(&s);
    }

    #[test]
    fn token_soup_never_panics(toks in proptest::collection::vec(proptest::sample::select(TOKENS), 0..40)) {
        front_end(&toks.join(" "));
    }

    #[test]
    fn mutated_specs_never_panic(which in 0..SHIPPED.len(), muts in proptest::collection::vec(mutation(), 1..4)) {
        front_end(&apply(SHIPPED[which].to_string(), &muts));
    }

    #[test]
    fn printer_round_trips_generated_asts(f in spec_file()) {
        let text = print(&f);
        let back = parse(&text).map_err(|d| TestCaseError::fail(render(&d, "gen.nhpid", &text)))?;
        prop_assert_eq!(back.without_spans(), f.without_spans(), "printed:\n{}", text);
    }
}
