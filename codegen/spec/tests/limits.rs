//! The `limit` item: actuator limits on the spec's inputs, with located errors.

use nhpid_spec::{load, render};

const DIFFDRIVE: &str = include_str!("../../../specs/diffdrive.nhpid");

fn with(item: &str) -> String {
    DIFFDRIVE.replacen("    morse", &format!("    {item}\n    morse"), 1)
}

/// The rendered errors of a spec that must fail.
fn errors(src: &str) -> String {
    let diags = load(src).expect_err("the spec must be refused");
    render(&diags, "d.nhpid", src)
}

#[test]
fn limits_attach_to_their_inputs_with_parameters_evaluated() {
    let sys = load(&with("limit tau_r = 1.5, tau_l = 15 * r;"))
        .unwrap()
        .system;
    let limits: Vec<Option<f64>> = sys
        .inputs
        .iter()
        .map(|i| i.limit.as_ref().map(|l| l.value))
        .collect();
    assert_eq!(limits, [Some(1.5), Some(1.5)]);
    // An input left out is unlimited.
    let sys = load(&with("limit tau_l = 2;")).unwrap().system;
    assert!(sys.inputs[0].limit.is_none());
    assert_eq!(sys.inputs[1].limit.as_ref().unwrap().value, 2.0);
}

#[test]
fn a_limit_may_come_before_the_input_it_names() {
    let src = DIFFDRIVE.replacen(
        "    input tau_r",
        "    limit tau_r = 3;\n    input tau_r",
        1,
    );
    let sys = load(&src).unwrap().system;
    assert_eq!(sys.inputs[0].limit.as_ref().unwrap().value, 3.0);
}

#[test]
fn bad_limits_are_located_errors() {
    let e = errors(&with("limit tau_r = -1;"));
    assert!(
        e.contains("error[E0207]: the limit of `tau_r` must be positive, got -1"),
        "{e}"
    );
    assert!(e.contains("d.nhpid:12:19"), "{e}");
    let e = errors(&with("limit tau_r = 0;"));
    assert!(e.contains("E0207"), "{e}");
    let e = errors(&with("limit tau_x = 1;"));
    assert!(e.contains("error[E0401]: `tau_x` is not an input"), "{e}");
    assert!(e.contains("did you mean `tau_r`?"), "{e}");
    let e = errors(&with("limit tau_r = 1, tau_r = 2;"));
    assert!(e.contains("the input `tau_r` is limited twice"), "{e}");
    let e = errors(&with("limit tau_r = x;"));
    assert!(
        e.contains("E0402") && e.contains("limits must be constant"),
        "{e}"
    );
    let e = errors(&with("limit tau_r = ln(0);"));
    assert!(
        e.contains("E0403") && e.contains("a limit is not a finite number"),
        "{e}"
    );
    let e = errors(&with("limit tau_r = dx;"));
    assert!(e.contains("E0306"), "{e}");
}

#[test]
fn a_spec_without_inputs_has_nothing_to_limit() {
    let src = include_str!("../../../specs/unicycle.nhpid").replacen(
        "    morse",
        "    limit dx = 1;\n    morse",
        1,
    );
    let e = errors(&src);
    assert!(e.contains("`dx` is not an input"), "{e}");
    assert!(e.contains("this spec has no `input` item"), "{e}");
}

#[test]
fn the_printer_keeps_the_limit_item() {
    let src = with("limit tau_r = 1.5, tau_l = 2 * b;");
    let printed = nhpid_spec::print(&nhpid_spec::parse(&src).unwrap());
    assert!(
        printed.contains("limit tau_r = 1.5, tau_l = 2 * b;"),
        "{printed}"
    );
}
