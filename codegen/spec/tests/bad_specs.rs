//! The catalogue of bad specs: each case's rendered diagnostics are an insta snapshot
//! (`tests/snapshots/bad_specs__NAME.snap`). Review new snapshots by eye: the carets must sit under
//! the offending text. Update with `INSTA_UPDATE=always cargo test -p nhpid-spec --test bad_specs`.

use nhpid_spec::{load, render};

const UNICYCLE: &str = include_str!("../../../specs/unicycle.nhpid");
const SPHERE: &str = include_str!("../../../specs/spherical_robot.nhpid");

/// `base` with each `(from, to)` replaced once; `from` must occur.
#[track_caller]
fn edit(base: &str, edits: &[(&str, &str)]) -> String {
    let mut s = base.to_string();
    for (from, to) in edits {
        assert!(
            s.contains(from),
            "edit target {from:?} not in the base spec"
        );
        s = s.replacen(from, to, 1);
    }
    s
}

fn u(edits: &[(&str, &str)]) -> String {
    edit(UNICYCLE, edits)
}

fn sph(edits: &[(&str, &str)]) -> String {
    edit(SPHERE, edits)
}

/// `e` inside `MAX_NESTING` pairs of parentheses.
fn nested(e: &str) -> String {
    let n = nhpid_spec::MAX_NESTING as usize;
    format!("{}{e}{}", "(".repeat(n), ")".repeat(n))
}

fn cases() -> Vec<(&'static str, String)> {
    vec![
        // ---- lexical and syntax errors ----
        ("unexpected_char", u(&[("0.5 * (x^2", "0.5 · (x^2")])),
        (
            "missing_semicolon",
            u(&[("diag(m, m, J);", "diag(m, m, J)")]),
        ),
        (
            "unclosed_paren",
            u(&[("- cos(theta) * dy", "- cos(theta * dy")]),
        ),
        (
            "unclosed_brace",
            u(&[("theta = 0.6;\n}", "theta = 0.6;\n")]),
        ),
        ("unknown_item", u(&[("morse 0.5", "morze 0.5")])),
        (
            "missing_system_keyword",
            u(&[("system Unicycle", "sytem Unicycle")]),
        ),
        ("empty_file", String::new()),
        ("trailing_text", format!("{UNICYCLE}system Other {{}}\n")),
        (
            "number_too_large",
            u(&[("param m = 1,", "param m = 1e999,")]),
        ),
        (
            "expected_expression",
            u(&[(
                "morse 0.5 * (x^2 + y^2) + (1 - cos(theta));",
                "morse 0.5 * ;",
            )]),
        ),
        (
            "several_syntax_errors",
            u(&[
                ("metric diag(m, m, J);", "metric diag(m, m J);"),
                ("gains kp = 20", "gains kp 20"),
            ]),
        ),
        (
            "constraint_with_equals",
            u(&[("cos(theta) * dy;", "cos(theta) * dy = 0;")]),
        ),
        ("param_not_a_number", u(&[("J = 1;", "J = m;")])),
        ("index_missing_comma", sph(&[("Q[1,0]*w0", "Q[1 0]*w0")])),
        (
            "metric_not_a_matrix",
            u(&[("metric diag(m, m, J);", "metric m;")]),
        ),
        ("factor_missing_kind", u(&[("theta: S1", "theta")])),
        (
            // the spec's own `(` becomes the level past the limit
            "nesting_too_deep",
            u(&[("(1 - cos(theta))", &nested("(1 - cos(theta))"))]),
        ),
        // ---- names ----
        (
            "unknown_name",
            u(&[("cos(theta) * dy", "cos(thetta) * dy")]),
        ),
        (
            "unknown_velocity",
            u(&[("sin(theta) * dx", "sin(theta) * vx")]),
        ),
        ("duplicate_param", u(&[("J = 1;", "J = 1, m = 2;")])),
        (
            "velocity_clashes_with_coordinate",
            u(&[("y: R,", "y: R, dx: R,")]),
        ),
        (
            "reserved_function_name",
            u(&[("J = 1;", "J = 1, sin = 2;")]),
        ),
        (
            "reserved_gain_name",
            u(&[("param m = 1,", "param kp = 3, m = 1,")]),
        ),
        (
            "reserved_keyword_let",
            u(&[("    metric", "    let morse = 1;\n    metric")]),
        ),
        ("unknown_factor_kind", u(&[("theta: S1", "theta: s1")])),
        (
            "so3_wrong_velocity_count",
            sph(&[("SO3(w0, w1, w2)", "SO3(w0, w1)")]),
        ),
        ("r_with_velocity_names", u(&[("x: R,", "x: R(vx),")])),
        ("index_out_of_range", sph(&[("Q[1,2]*w2", "Q[1,3]*w2")])),
        ("index_on_scalar", u(&[("(x^2 + y^2)", "(x[0,0]^2 + y^2)")])),
        (
            "matrix_used_as_number",
            sph(&[("0.5*kx*(x^2 + y^2)", "0.5*kx*(x^2 + y^2) + Q")]),
        ),
        (
            "unknown_function",
            u(&[("sin(theta) * dx", "sine(theta) * dx")]),
        ),
        (
            "wrong_arity",
            u(&[("(1 - cos(theta))", "(1 - cos(theta, 2))")]),
        ),
        (
            "call_of_a_value",
            u(&[("(1 - cos(theta))", "(1 - m(theta))")]),
        ),
        ("function_as_value", u(&[("(1 - cos(theta))", "(1 - cos)")])),
        (
            "let_used_before_definition",
            u(&[(
                "    metric",
                "    let a = b + 1;\n    let b = x;\n    metric",
            )]),
        ),
        ("division_by_zero", u(&[("0.5 * (x^2", "x / 0 * (x^2")])),
        (
            "diag_in_expression",
            u(&[("(1 - cos(theta))", "diag(theta)")]),
        ),
        (
            "rotvec_in_expression",
            sph(&[("0.5*kx*", "rotvec(x, y, 0)*kx*")]),
        ),
        // ---- items ----
        (
            "missing_space",
            u(&[("    space x: R, y: R, theta: S1;\n", "")]),
        ),
        ("missing_metric", u(&[("    metric diag(m, m, J);\n", "")])),
        (
            "missing_morse",
            u(&[("    morse 0.5 * (x^2 + y^2) + (1 - cos(theta));\n", "")]),
        ),
        (
            "missing_gains",
            u(&[("    gains kp = 20, kd = 2, ki = 0.5;\n", "")]),
        ),
        (
            "metric_and_kinetic",
            u(&[(
                "    constraint",
                "    kinetic 0.5 * m * (dx^2 + dy^2);\n    constraint",
            )]),
        ),
        (
            "duplicate_morse",
            u(&[("    gains", "    morse x^2;\n    gains")]),
        ),
        (
            "space_not_first",
            u(&[(
                "    space x: R, y: R, theta: S1;\n    param m = 1, J = 1;",
                "    param m = 1, J = 1;\n    space x: R, y: R, theta: S1;",
            )]),
        ),
        (
            "unknown_option",
            u(&[("    gains", "    option projecton = kkt;\n    gains")]),
        ),
        (
            "bad_option_value",
            u(&[("    gains", "    option actuation = parital;\n    gains")]),
        ),
        (
            "option_set_twice",
            u(&[(
                "    gains",
                "    option projection = kkt;\n    option projection = closed;\n    gains",
            )]),
        ),
        ("unknown_gain", u(&[("kp = 20", "kq = 20")])),
        ("missing_gain", u(&[(", ki = 0.5", "")])),
        ("negative_gain", u(&[("kd = 2", "kd = -2")])),
        ("gain_set_twice", u(&[("ki = 0.5", "ki = 0.5, kp = 3")])),
        // ---- metric, kinetic, constraints ----
        ("metric_wrong_size", u(&[("diag(m, m, J)", "diag(m, m)")])),
        (
            "metric_row_wrong_size",
            u(&[("diag(m, m, J)", "[[m, 0, 0], [0, m], [0, 0, J]]")]),
        ),
        (
            "metric_not_symmetric",
            u(&[("diag(m, m, J)", "[[m, x, 0], [0, m, 0], [0, 0, J]]")]),
        ),
        (
            "constraint_quadratic",
            u(&[("sin(theta) * dx", "sin(theta) * dx^2")]),
        ),
        (
            "constraint_velocity_in_function",
            u(&[("sin(theta) * dx", "sin(dx)")]),
        ),
        (
            "constraint_affine",
            u(&[("cos(theta) * dy;", "cos(theta) * dy + x;")]),
        ),
        (
            "constraint_no_velocity",
            u(&[(
                "sin(theta) * dx - cos(theta) * dy",
                "sin(theta) - cos(theta)",
            )]),
        ),
        (
            "constraint_velocity_in_denominator",
            u(&[("cos(theta) * dy", "cos(theta) / dy")]),
        ),
        (
            "kinetic_not_quadratic",
            u(&[(
                "metric diag(m, m, J);",
                "kinetic 0.5 * m * (dx^2 + dy^2) + J * dtheta;",
            )]),
        ),
        (
            "velocity_in_morse",
            u(&[("(1 - cos(theta))", "(1 - cos(theta)) + dx")]),
        ),
        (
            "velocity_in_metric",
            u(&[("diag(m, m, J)", "diag(m, m, J * dtheta)")]),
        ),
        (
            "let_with_velocity_in_morse",
            u(&[
                ("    metric", "    let v = dx + dy;\n    metric"),
                ("(1 - cos(theta))", "v^2"),
            ]),
        ),
        ("dot_in_morse", u(&[("(1 - cos(theta))", "dot(theta)")])),
        (
            "dot_of_velocity",
            u(&[("sin(theta) * dx", "sin(theta) * dot(dx)")]),
        ),
        // ---- initial state and disturbance ----
        (
            "initial_inadmissible",
            u(&[("theta = 0.6;", "theta = 0.6, dx = 1;")]),
        ),
        ("initial_unknown_name", u(&[("y = -0.1", "z = -0.1")])),
        ("initial_parameter", u(&[("y = -0.1", "m = 2")])),
        ("initial_not_constant", u(&[("theta = 0.6", "theta = x")])),
        ("initial_not_finite", u(&[("theta = 0.6", "theta = ln(0)")])),
        (
            "initial_set_twice",
            u(&[("theta = 0.6", "theta = 0.6, x = 2")]),
        ),
        (
            "initial_rotvec_on_scalar",
            u(&[("theta = 0.6", "theta = rotvec(0, 0, 0.6)")]),
        ),
        (
            "initial_rotation_not_rotvec",
            sph(&[("Q = rotvec(0.4, -0.3, 0.5)", "Q = 1")]),
        ),
        (
            "disturbance_on_coordinate",
            u(&[("    initial", "    disturbance x = 0.1;\n    initial")]),
        ),
        // ---- actuator inputs ----
        (
            "input_no_velocity",
            u(&[("    morse", "    input tau = cos(theta);\n    morse")]),
        ),
        (
            "input_quadratic",
            u(&[("    morse", "    input tau = dx * dtheta;\n    morse")]),
        ),
        (
            "input_defined_twice",
            u(&[(
                "    morse",
                "    input tau = dx;\n    input tau = dtheta;\n    morse",
            )]),
        ),
        (
            "input_reserved_name",
            u(&[("    morse", "    input kp = dx;\n    morse")]),
        ),
        (
            "input_missing_equals",
            u(&[("    morse", "    input dx + dtheta;\n    morse")]),
        ),
        (
            "actuation_bad_value",
            u(&[("    morse", "    option actuation = under;\n    morse")]),
        ),
        (
            "several_check_errors",
            u(&[
                ("cos(theta) * dy", "cos(thetta) * dy"),
                ("diag(m, m, J)", "diag(m, m)"),
                ("kp = 20", "kq = 20"),
            ]),
        ),
    ]
}

#[test]
fn bad_specs_render_as_snapshotted() {
    let mut seen = std::collections::HashSet::new();
    for (name, src) in cases() {
        assert!(seen.insert(name), "duplicate case name {name}");
        let diags = match load(&src) {
            Ok(_) => panic!("case {name} unexpectedly loads"),
            Err(d) => d,
        };
        assert!(
            diags.iter().all(|d| d.is_error()),
            "{name}: only errors are returned on failure"
        );
        let text = render(&diags, &format!("bad/{name}.nhpid"), &src);
        insta::assert_snapshot!(name, text);
    }
    assert!(seen.len() >= 40);
}

#[test]
fn warnings_ride_along() {
    let src = u(&[
        ("J = 1;", "J = 1, unused = 3;"),
        ("    metric", "    let spare = x;\n    metric"),
    ]);
    let checked = load(&src).expect("warnings do not fail");
    insta::assert_snapshot!("warnings", render(&checked.warnings, "warn.nhpid", &src));
}
