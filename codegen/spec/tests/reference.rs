//! The `reference` item: the reference configuration as functions of the time `t`, its values,
//! and its located diagnostics.

use nhpid_spec::{EvalEnv, Expr, ReferenceValue, System, codes, load, parse, print};

const UNICYCLE: &str = include_str!("../../../specs/unicycle.nhpid");
const SPHERE: &str = include_str!("../../../specs/spherical_robot.nhpid");

/// `base` with `line` inserted before the closing `}`.
fn with(base: &str, line: &str) -> String {
    let end = base.rfind('}').unwrap();
    format!("{}    {line}\n{}", &base[..end], &base[end..])
}

fn system(src: &str) -> System {
    match load(src) {
        Ok(c) => c.system,
        Err(d) => panic!("{d:#?}"),
    }
}

/// The codes of the errors `src` gets, with the text under each primary span.
fn errors(src: &str) -> Vec<(&'static str, String)> {
    let diags = load(src).expect_err("the spec must be rejected");
    diags
        .iter()
        .filter(|d| d.is_error())
        .map(|d| (d.code, src[d.primary.start..d.primary.end].to_string()))
        .collect()
}

fn at(e: &Expr, sys: &System, t: f64) -> f64 {
    let mut env = EvalEnv::initial(sys);
    env.time = t;
    e.eval(&env)
}

fn scalar(sys: &System, k: usize) -> &Expr {
    match &sys.reference.as_ref().unwrap().config[k] {
        ReferenceValue::Scalar(e) => e,
        other => panic!("factor {k} is {other:?}"),
    }
}

#[test]
fn a_circle_for_the_unicycle_evaluates_in_t_and_the_parameters() {
    let src = with(
        &UNICYCLE.replace(
            "param m = 1, J = 1;",
            "param m = 1, J = 1, rad = 2, w = 0.2;",
        ),
        "reference x = rad*cos(w*t), y = rad*sin(w*t), theta = w*t + 1.5707963267948966;",
    );
    let sys = system(&src);
    for t in [0.0, 0.7, 3.0] {
        assert!((at(scalar(&sys, 0), &sys, t) - 2.0 * (0.2 * t).cos()).abs() < 1e-15);
        assert!((at(scalar(&sys, 1), &sys, t) - 2.0 * (0.2 * t).sin()).abs() < 1e-15);
        let th = 0.2 * t + std::f64::consts::FRAC_PI_2;
        assert!((at(scalar(&sys, 2), &sys, t) - th).abs() < 1e-15);
    }
    let r = sys.reference.as_ref().unwrap();
    assert_eq!(&src[r.span.start..r.span.start + 9], "reference");
}

#[test]
fn unset_factors_stay_at_the_identity_and_no_item_means_regulation() {
    assert!(system(UNICYCLE).reference.is_none());
    let sys = system(&with(UNICYCLE, "reference x = 0.5*t;"));
    for k in [1, 2] {
        assert_eq!(at(scalar(&sys, k), &sys, 4.0), 0.0);
    }
    let sys = system(&with(SPHERE, "reference x = 0.1*t;"));
    match &sys.reference.as_ref().unwrap().config[0] {
        ReferenceValue::Form(args) => {
            assert_eq!(args.len(), 3);
            assert!(args.iter().all(|a| at(a, &sys, 2.0) == 0.0));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_rotation_is_given_by_the_arguments_of_rotvec() {
    let sys = system(&with(SPHERE, "reference Q = rotvec(0.3*sin(t), 0.2*t, 0);"));
    let ReferenceValue::Form(args) = &sys.reference.as_ref().unwrap().config[0] else {
        panic!()
    };
    let t = 1.3;
    let got: Vec<f64> = args.iter().map(|a| at(a, &sys, t)).collect();
    assert_eq!(got, vec![0.3 * f64::sin(t), 0.2 * t, 0.0]);
}

#[test]
fn the_printer_round_trips_a_reference() {
    let src = with(SPHERE, "reference Q = rotvec(0, 0, 0.3*t), x = cos(t);");
    let a = parse(&src).unwrap();
    let b = parse(&print(&a)).unwrap();
    assert_eq!(a.without_spans(), b.without_spans());
}

#[test]
fn bad_references_get_located_errors() {
    let cases: Vec<(String, &str, &str)> = vec![
        (
            with(UNICYCLE, "reference x = cos(theta);"),
            codes::REFERENCE_NOT_OF_TIME,
            "cos(theta)",
        ),
        (
            with(
                &UNICYCLE.replace("morse 0.5 * (x^2", "morse 0.5 * (t*x^2"),
                "reference x = 0;",
            ),
            codes::TIME_OUTSIDE_REFERENCE,
            "t",
        ),
        (
            with(
                &UNICYCLE.replace("param m = 1, J = 1;", "param m = 1, J = 1, t = 2;"),
                "reference x = 0;",
            ),
            codes::RESERVED_NAME,
            "t",
        ),
        (with(UNICYCLE, "reference dx = t;"), codes::BAD_TARGET, "dx"),
        (with(UNICYCLE, "reference m = t;"), codes::BAD_TARGET, "m"),
        (
            with(UNICYCLE, "reference x = dx;"),
            codes::VELOCITY_NOT_ALLOWED,
            "dx",
        ),
        (
            with(UNICYCLE, "reference x = t, x = 2*t;"),
            codes::DUPLICATE_VALUE,
            "x",
        ),
        (with(SPHERE, "reference Q = t;"), codes::MISPLACED_FORM, "t"),
        (
            with(&with(UNICYCLE, "reference x = t;"), "reference y = t;"),
            codes::DUPLICATE_ITEM,
            "reference",
        ),
    ];
    for (src, code, under) in cases {
        let errs = errors(&src);
        assert!(
            errs.iter().any(|(c, text)| *c == code && text == under),
            "expected {code} under `{under}`, got {errs:?}\n{src}"
        );
    }
}

/// `t` is the time only in a spec with a `reference`: a regulating spec may still use it as a
/// name (a coordinate or parameter called `t`), as before references existed.
#[test]
fn without_a_reference_t_is_an_ordinary_name() {
    let src = UNICYCLE
        .replace("param m = 1, J = 1;", "param m = 1, J = 1, t = 2;")
        .replace("morse 0.5 * (x^2", "morse 0.5 * (t*x^2");
    let sys = system(&src);
    assert!(sys.reference.is_none());
    assert!(sys.params.iter().any(|p| p.name == "t"));
}
