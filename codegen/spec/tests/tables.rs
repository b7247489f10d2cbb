//! Table-driven tests: exact numbers, precedence, suggestions.

use nhpid_spec::ast::{ExprKind, ItemKind};
use nhpid_spec::{BinOp, Number, parse};

/// The `morse` expression of `system S { morse SRC; }`, fully parenthesised.
#[track_caller]
fn shape(src: &str) -> String {
    let f =
        parse(&format!("system S {{ morse {src}; }}")).unwrap_or_else(|d| panic!("{src}: {d:?}"));
    let ItemKind::Morse(e) = &f.items[0].kind else {
        panic!()
    };
    fn go(e: &nhpid_spec::ast::Expr) -> String {
        match &e.kind {
            ExprKind::Num(n) => n.to_string(),
            ExprKind::Name(i) => i.name.clone(),
            ExprKind::Index { base, i, j } => format!("{}[{},{}]", base.name, i.0, j.0),
            ExprKind::Neg(a) => format!("(-{})", go(a)),
            ExprKind::Binary(op, a, b) => {
                let o = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                    BinOp::Pow => "^",
                };
                format!("({}{o}{})", go(a), go(b))
            }
            ExprKind::Call(f, args) => format!(
                "{}({})",
                f.name,
                args.iter().map(go).collect::<Vec<_>>().join(",")
            ),
        }
    }
    go(e)
}

#[test]
fn precedence_and_associativity() {
    let cases = [
        ("-x^2", "(-(x^2))"),
        ("a^b^c", "(a^(b^c))"),
        ("a - b - c", "((a-b)-c)"),
        ("a / b * c", "((a/b)*c)"),
        ("a + b * c", "(a+(b*c))"),
        ("2^-x", "(2^(-x))"),
        ("-a * b", "((-a)*b)"),
        ("a * -b", "(a*(-b))"),
        ("(a + b) * c", "((a+b)*c)"),
        ("--a", "(-(-a))"),
        ("(-a)^2", "((-a)^2)"),
        ("a^2*b", "((a^2)*b)"),
        ("Q[1,2] * dot(x - d*cos(t))", "(Q[1,2]*dot((x-(d*cos(t)))))"),
        ("f(a, b + 1, 2)", "f(a,(b+1),2)"),
    ];
    for (src, want) in cases {
        assert_eq!(shape(src), want, "{src}");
    }
}

#[test]
fn decimal_literals_are_exact() {
    let cases: &[(&str, i128, i128)] = &[
        ("0.5", 1, 2),
        ("1e-3", 1, 1000),
        ("2.50", 5, 2),
        ("1E2", 100, 1),
        ("0.000", 0, 1),
        ("12.5e-1", 5, 4),
        ("100e-2", 1, 1),
        ("0.1", 1, 10),
        ("3", 3, 1),
        ("0.0625", 1, 16),
        ("2.5e+1", 25, 1),
        ("0.50000000000000000000000000000000000000000000", 1, 2),
    ];
    for &(src, num, den) in cases {
        assert_eq!(shape(src), Number::new(num, den).to_string(), "{src}");
        let f = parse(&format!("system S {{ morse {src}; }}")).unwrap();
        let ItemKind::Morse(e) = &f.items[0].kind else {
            panic!()
        };
        assert_eq!(e.kind, ExprKind::Num(Number { num, den }), "{src}");
    }
}

#[test]
fn numbers_print_as_exact_decimals() {
    let cases: &[(i128, i128, &str)] = &[
        (1, 2, "0.5"),
        (1, 1000, "0.001"),
        (5, 4, "1.25"),
        (-3, 8, "-0.375"),
        (1, 3, "1/3"),
        (42, 1, "42"),
        (0, 1, "0"),
        (123, 20, "6.15"),
    ];
    for &(n, d, want) in cases {
        assert_eq!(Number::new(n, d).to_string(), want);
    }
}

#[test]
fn too_large_numbers_are_errors_not_panics() {
    for src in [
        "1e999",
        "1e39",
        "123456789012345678901234567890123456789012",
        "1e-40",
    ] {
        let d = parse(&format!("system S {{ morse {src}; }}")).unwrap_err();
        assert_eq!(d[0].code, nhpid_spec::codes::BAD_NUMBER, "{src}");
    }
}

#[test]
fn did_you_mean() {
    let cases = [
        ("thetta", "did you mean `theta`?"),
        ("dteta", "did you mean `dtheta`?"),
        ("cso", "did you mean `cos`?"),
        ("J1", "did you mean `J`?"),
    ];
    let base = include_str!("../../../specs/unicycle.nhpid");
    for (bad, help) in cases {
        let src = base.replace("+ (1 - cos(theta))", &format!("+ {bad}"));
        let d = nhpid_spec::load(&src).unwrap_err();
        assert_eq!(d[0].help.as_deref(), Some(help), "{bad}");
    }
}

#[test]
fn options_reach_the_system() {
    let base = include_str!("../../../specs/unicycle.nhpid");
    let c = nhpid_spec::load(base).unwrap();
    assert_eq!(c.system.options, nhpid_spec::Options::default());
    let src = base.replace(
        "    gains",
        "    option projection = kkt;\n    option compensate_potential = false;\n    gains",
    );
    let o = nhpid_spec::load(&src).unwrap().system.options;
    assert!(!o.compensate_potential);
    // `projection` is `auto` or any name, kept as written with its span: the geometry layer's
    // route table says which names are routes (and refuses the others there).
    for value in ["auto", "kkt", "recursive", "no_such_route"] {
        let src = base.replace(
            "    gains",
            &format!("    option projection = {value};\n    gains"),
        );
        let projection = nhpid_spec::load(&src).unwrap().system.options.projection;
        match projection {
            nhpid_spec::ProjectionRoute::Auto => assert_eq!(value, "auto"),
            nhpid_spec::ProjectionRoute::Named(name) => {
                assert_eq!(name.value, value);
                assert_eq!(&src[name.span.start..name.span.end], value);
            }
        }
    }
}

#[test]
fn admissible_nonzero_initial_velocity_passes() {
    // rolling along the heading is admissible: (dx, dy) = (cos θ, sin θ)
    let base = include_str!("../../../specs/unicycle.nhpid");
    let src = base.replace(
        "theta = 0.6;",
        "theta = 0.6, dx = cos(0.6), dy = sin(0.6), dtheta = 2;",
    );
    let c = nhpid_spec::load(&src).unwrap();
    assert_eq!(c.system.initial.velocity[2], 2.0);
    // the trailer's dot() constraints are evaluated exactly too
    let src = nhpid_spec::ntrailer::spec(1)
        .replace("th0 = 0.3;", "th0 = 0.3, dx = cos(0.3), dy = sin(0.3);");
    let d = nhpid_spec::load(&src).unwrap_err();
    assert_eq!(
        d[0].code,
        nhpid_spec::codes::INADMISSIBLE_INITIAL,
        "trailer 1 at th1 = 0 is dragged sideways"
    );
}

#[test]
fn dot_matches_a_finite_difference() {
    use nhpid_spec::{EvalEnv, Expr, InitialValue, rotvec};
    let sys = nhpid_spec::load(include_str!("../../../specs/spherical_robot.nhpid"))
        .unwrap()
        .system;
    // V = Q[1,0]*x + Q[2,2]: check dot(V) against (V(q(h)) - V(q(-h)))/2h along v
    let v_expr = Expr::Binary(
        BinOp::Add,
        Box::new(Expr::Binary(
            BinOp::Mul,
            Box::new(Expr::Entry {
                factor: 0,
                i: 1,
                j: 0,
            }),
            Box::new(Expr::Coord(1)),
        )),
        Box::new(Expr::Entry {
            factor: 0,
            i: 2,
            j: 2,
        }),
    );
    let mut env = EvalEnv::initial(&sys);
    env.velocity = vec![0.3, -0.2, 0.7, 0.5, 0.1];
    let exact = Expr::Dot(Box::new(v_expr.clone())).eval(&env);
    let at = |h: f64| {
        let mut e = env.clone();
        let InitialValue::Group(r) = &env.config[0] else {
            panic!()
        };
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[3 * i + j]));
        let step = rotvec([0.3 * h, -0.2 * h, 0.7 * h]);
        let mut q = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                q[i][j] = (0..3).map(|k| r[i][k] * step[k][j]).sum();
            }
        }
        e.config[0] = InitialValue::Group(q.iter().flatten().copied().collect());
        if let InitialValue::Scalar(x) = env.config[1] {
            e.config[1] = InitialValue::Scalar(x + 0.5 * h);
        }
        v_expr.eval(&e)
    };
    let h = 1e-5;
    let fd = (at(h) - at(-h)) / (2.0 * h);
    assert!((exact - fd).abs() < 1e-8, "{exact} vs {fd}");
}
