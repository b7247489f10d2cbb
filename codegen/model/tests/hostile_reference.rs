//! References that used to be reported wrongly or to cost without bound: a reference not finite
//! at t = 0 has its own located error (E0944) under every `option reference`.

mod common;

use common::spec_path;
use nhpid_model::{Model, ModelOptions};
use nhpid_spec::Diagnostic;

fn spec_with(rel: &str, reference: &str, extra: &str) -> String {
    let src = std::fs::read_to_string(spec_path(rel)).expect("spec file");
    let start = src.find("    reference ").expect("a reference item");
    let end = start + src[start..].find(";\n").expect("its end") + 2;
    let at = src.rfind('}').expect("closing brace");
    format!(
        "{}    {reference};\n{}{extra}{}",
        &src[..start],
        &src[end..at],
        &src[at..]
    )
}

fn model_errors(src: &str) -> Vec<Diagnostic> {
    let system = nhpid_spec::load(src)
        .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, "<test>", src)))
        .system;
    match Model::new(&system, &ModelOptions::default()) {
        Ok(_) => Vec::new(),
        Err(d) => d,
    }
}

#[test]
fn a_reference_not_finite_at_the_start_is_its_own_located_error() {
    let cases = [
        (
            "tracking/unicycle_se2_circle.nhpid",
            "reference P = se2(0, 0, 1/t)",
            "`P`",
        ),
        (
            "tracking/unicycle_se2_circle.nhpid",
            "reference P = se2(sqrt(t - 1), 0, 0)",
            "`P`",
        ),
        (
            "tracking/unicycle_circle.nhpid",
            "reference x = ln(t)",
            "`x`",
        ),
        (
            "tracking/free_body.nhpid",
            "reference Q = rotvec(0, 0, 1/t)",
            "`Q`",
        ),
        // finite itself, its velocity is not: sqrt(t)' = 1/(2 sqrt(t))
        (
            "tracking/unicycle_circle.nhpid",
            "reference x = sqrt(t)",
            "velocity",
        ),
    ];
    for (rel, reference, names) in cases {
        for extra in ["", "    option reference = infeasible_ok;\n"] {
            let src = spec_with(rel, reference, extra);
            let errors = model_errors(&src);
            let [d] = &errors[..] else {
                panic!("{reference} {extra}: {errors:?}")
            };
            let rendered = nhpid_spec::render(std::slice::from_ref(d), "r.nhpid", &src);
            assert_eq!(
                d.code,
                nhpid_spec::codes::REFERENCE_NOT_FINITE,
                "{rendered}"
            );
            assert!(
                rendered.contains(names) && rendered.contains("t = 0"),
                "{rendered}"
            );
            assert!(
                src[d.primary.start..d.primary.end].starts_with(reference),
                "{rendered}"
            );
        }
    }
    // a reference finite from t = 0 on is not refused by this check
    let shifted = spec_with(
        "tracking/unicycle_circle.nhpid",
        "reference x = ln(1 + t)",
        "    option reference = infeasible_ok;\n",
    );
    assert!(model_errors(&shifted).is_empty());
}

/// `Model::new` on a spec file under `tests/data/`, on its own thread: `Err` names a hang (far
/// above any real spec's time: these took 0.3 s once fixed, minutes before).
fn model_within(
    rel: &str,
    route: Option<nhpid_model::RouteKind>,
) -> Result<Result<(nhpid_model::RouteKind, usize), Vec<Diagnostic>>, String> {
    let path = format!("{}/../../tests/data/{rel}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(&path).expect("spec file");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let system = nhpid_spec::load(&src).expect("checks").system;
        let options = ModelOptions {
            route,
            ..Default::default()
        };
        let _ = tx.send(Model::new(&system, &options).map(|m| (m.route(), m.route_costs().len())));
    });
    rx.recv_timeout(std::time::Duration::from_secs(120))
        .map_err(|_| format!("{rel} on {route:?}: no model within 120 s, a hang"))
}

/// An offset centre of mass (a metric with off-diagonal entries) tracking the shipped figure
/// eight: `check` never finished (the null-space candidate's normal form swelled), and with the
/// metric in decimals it refused the spec with E0910 at the system name after a minute, through
/// a route nobody chose. Every candidate is now bounded, and one that fails is dropped.
#[test]
fn an_offset_centre_of_mass_tracking_the_figure_eight_checks_on_every_route() {
    for rel in [
        "offset_com_se2_eight.nhpid",
        "offset_com_se2_eight_decimal.nhpid",
    ] {
        let (route, built) = model_within(rel, None)
            .unwrap()
            .unwrap_or_else(|d| panic!("{rel}: {d:?}"));
        assert_ne!(
            route,
            nhpid_model::RouteKind::CLOSED,
            "{rel}: the metric is not diagonal"
        );
        assert!(
            built >= 3,
            "{rel}: kkt, reduced and null-space are all costed ({built})"
        );
        for forced in [
            nhpid_model::RouteKind::KKT,
            nhpid_model::RouteKind::REDUCED,
            nhpid_model::RouteKind::NULL_SPACE,
        ] {
            let (r, _) = model_within(rel, Some(forced))
                .unwrap()
                .unwrap_or_else(|d| panic!("{rel} on {forced:?}: {d:?}"));
            assert_eq!(r, forced);
        }
    }
}

/// A rotation reference with an irrational constant and a rational function of time, on SO(3):
/// `auto` ran for minutes in the null-space candidate (`--route kkt`: 0.03 s).
#[test]
fn a_rotation_reference_with_irrational_constants_checks_on_auto() {
    let src = spec_with(
        "tracking/free_body.nhpid",
        "reference Q = rotvec(t, sin(1), 1/(1 + t))",
        "",
    );
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(model_errors(&src));
    });
    let errors = rx
        .recv_timeout(std::time::Duration::from_secs(120))
        .expect("no hang");
    assert!(errors.is_empty(), "{errors:?}");
}
