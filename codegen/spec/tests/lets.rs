//! `let`s are kept by name in the checked system (`Expr::Let`) and seen through wherever the
//! checker compares or classifies expressions.

use nhpid_spec::Expr;

#[track_caller]
fn check(src: &str) -> nhpid_spec::System {
    match nhpid_spec::load(src) {
        Ok(c) => c.system,
        Err(d) => panic!("{}", nhpid_spec::render(&d, "<test>", src)),
    }
}

/// A `let` of a whole number is a whole-number exponent of a velocity.
#[test]
fn a_let_exponent_of_a_velocity_is_a_whole_number() {
    let s = check(
        "system S { space x: R; let two = 2; kinetic 0.5 * dx^two; morse x^2; gains kp = 1, kd = 1, ki = 0; }",
    );
    assert_eq!(s.lets.len(), 1);
    assert_eq!(s.lets[0].name, "two");
}

/// The metric's symmetry is structural, with `let`s seen through.
#[test]
fn a_metric_entry_written_through_a_let_is_symmetric_to_its_value() {
    check(
        "system S { space x: R, a: S1; let c = 0.1 * cos(a); metric [[1, c], [0.1 * cos(a), 1]]; morse x^2 + (1 - cos(a)); gains kp = 1, kd = 1, ki = 0; }",
    );
}

/// A `let` used in a constraint is kept with its name, body inlined; evaluating it is evaluating
/// the body.
#[test]
fn a_used_let_keeps_its_index_and_its_body() {
    let s = check(
        "system S { space x: R, y: R, th: S1; let px = x + cos(th); kinetic 0.5 * (dot(px)^2 + dy^2 + dth^2); constraint dot(px) - dy; morse x^2 + y^2 + (1 - cos(th)); gains kp = 1, kd = 1, ki = 0; }",
    );
    let Expr::Binary(_, a, _) = &s.constraints[0].value else {
        panic!("{:?}", s.constraints[0].value)
    };
    let Expr::Dot(inner) = &**a else {
        panic!("{a:?}")
    };
    assert!(matches!(&**inner, Expr::Let(0, _)), "{inner:?}");
    assert_eq!(s.lets[0].name, "px");
    assert!(!matches!(inner.inlined(), Expr::Let(..)));
}
