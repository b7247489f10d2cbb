//! Specs that pass the syntactic checker but are not controllable systems, or whose exact
//! arithmetic fails: each must get a located diagnostic from the numeric checks, never a panic
//! later in generate / certify / sweep (issue 13, items 1 and 7).

mod common;

use common::*;
use nhpid_model::{Model, ModelOptions};
use nhpid_spec::Diagnostic;

fn errors(src: &str) -> Vec<Diagnostic> {
    Model::new(&load_src(src), &ModelOptions::default())
        .err()
        .expect("the model must be refused")
}

fn warnings(src: &str) -> Vec<Diagnostic> {
    model(&load_src(src), None).warnings().to_vec()
}

const UNICYCLE: &str = "system U {\n    space x: R, y: R, theta: S1;\n    param J = 1, xr = 1, yr = 2;\n    metric diag(1, 1, J);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    morse MORSE;\n    gains kp = 1, kd = 1, ki = 0;\n}\n";

fn unicycle(morse: &str) -> String {
    UNICYCLE.replace("MORSE", morse)
}

#[test]
fn constraints_leaving_no_velocity_are_located_errors() {
    let line = "system D0 {\n    space x: R;\n    metric diag(1);\n    constraint dx;\n    morse 0.5*x^2;\n    gains kp = 1, kd = 1, ki = 0.1;\n}\n";
    let e = errors(line);
    assert_eq!(e[0].code, "E0905", "{e:?}");
    assert_eq!(&line[e[0].primary.start..e[0].primary.end], "dx");
    let rigid = "system R0 {\n    space Q: SO3(w0, w1, w2);\n    metric diag(1, 1, 1);\n    constraint w0;\n    constraint w1;\n    constraint w2;\n    morse 3 - Q[0,0] - Q[1,1] - Q[2,2];\n    gains kp = 1, kd = 1, ki = 0.1;\n}\n";
    let e = errors(rigid);
    assert_eq!(e[0].code, "E0905", "{e:?}");
    assert_eq!(e[0].secondary.len(), 2);
}

#[test]
fn an_indefinite_metric_is_called_indefinite_with_its_negative_eigenvalue() {
    let src = unicycle("0.5*(x^2 + y^2) + (1 - cos(theta))").replace("J = 1", "J = -5");
    let e = errors(&src);
    assert_eq!(e[0].code, "E0901");
    assert!(e[0].message.contains("indefinite"), "{}", e[0].message);
    assert!(e[0].notes[0].contains("-5.000e0"), "{:?}", e[0].notes);
    let singular = unicycle("0.5*(x^2 + y^2) + (1 - cos(theta))").replace("J = 1", "J = 0");
    let e = errors(&singular);
    assert!(
        e[0].message.contains("not positive definite"),
        "{}",
        e[0].message
    );
}

#[test]
fn run_time_parameter_values_pass_the_same_checks() {
    let m = model(
        &load_src(&unicycle("0.5*(x^2 + y^2) + (1 - cos(theta))")),
        None,
    );
    assert!(m.check_parameters(&[2.0, 1.0, 2.0]).is_ok());
    let e = m.check_parameters(&[-5.0, 1.0, 2.0]).unwrap_err();
    assert_eq!(e[0].code, "E0901");
    assert!(e[0].message.contains("indefinite"));
}

#[test]
fn a_constant_morse_function_warns_at_check_time() {
    let w = warnings(&unicycle("0"));
    assert!(w.iter().any(|d| d.code == "W0906"), "{w:?}");
    let w = warnings(&unicycle("0.5*(x^2 + y^2) + (1 - cos(theta))"));
    assert!(!w.iter().any(|d| d.code == "W0906"), "{w:?}");
}

#[test]
fn a_parametrised_set_point_is_recognised_and_a_wrong_one_warned_once() {
    let w = warnings(&unicycle(
        "0.5*((x - xr)^2 + (y - yr)^2) + (1 - cos(theta))",
    ));
    assert!(!w.iter().any(|d| d.code == "W0903"), "{w:?}");
    let w = warnings(&unicycle(
        "0.5*((x - 1)^2 + (y - 2)^2) + (1 - cos(theta)) + xr*0 + yr*0",
    ));
    assert_eq!(w.iter().filter(|d| d.code == "W0903").count(), 1, "{w:?}");
}

#[test]
fn rational_overflow_points_at_the_expression_and_an_exact_zero_absorbs_it() {
    let src = unicycle("x^(10^30)");
    let e = errors(&src);
    assert_eq!(e[0].code, "E0910");
    assert_eq!(&src[e[0].primary.start..e[0].primary.end], "x^(10^30)");
    let src = unicycle("0*1e38^5 + 0.5*(x^2 + y^2) + (1 - cos(theta))");
    assert!(Model::new(&load_src(&src), &ModelOptions::default()).is_ok());
}
