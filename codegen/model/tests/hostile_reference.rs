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
    format!("{}    {reference};\n{}{extra}{}", &src[..start], &src[end..at], &src[at..])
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
        ("tracking/unicycle_se2_circle.nhpid", "reference P = se2(0, 0, 1/t)", "`P`"),
        ("tracking/unicycle_se2_circle.nhpid", "reference P = se2(sqrt(t - 1), 0, 0)", "`P`"),
        ("tracking/unicycle_circle.nhpid", "reference x = ln(t)", "`x`"),
        ("tracking/free_body.nhpid", "reference Q = rotvec(0, 0, 1/t)", "`Q`"),
        // finite itself, its velocity is not: sqrt(t)' = 1/(2 sqrt(t))
        ("tracking/unicycle_circle.nhpid", "reference x = sqrt(t)", "velocity"),
    ];
    for (rel, reference, names) in cases {
        for extra in ["", "    option reference = infeasible_ok;\n"] {
            let src = spec_with(rel, reference, extra);
            let errors = model_errors(&src);
            let [d] = &errors[..] else {
                panic!("{reference} {extra}: {errors:?}")
            };
            let rendered = nhpid_spec::render(std::slice::from_ref(d), "r.nhpid", &src);
            assert_eq!(d.code, nhpid_spec::codes::REFERENCE_NOT_FINITE, "{rendered}");
            assert!(rendered.contains(names) && rendered.contains("t = 0"), "{rendered}");
            assert!(src[d.primary.start..d.primary.end].starts_with(reference), "{rendered}");
        }
    }
    // a reference finite from t = 0 on is not refused by this check
    let shifted = spec_with("tracking/unicycle_circle.nhpid", "reference x = ln(1 + t)", "    option reference = infeasible_ok;\n");
    assert!(model_errors(&shifted).is_empty());
}
