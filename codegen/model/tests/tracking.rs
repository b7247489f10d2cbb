//! Specs with a `reference` item: until the tracking blocks are derived, the model refuses them
//! with a located error instead of silently regulating.

use nhpid_model::{Model, ModelOptions};

const UNICYCLE: &str = include_str!("../../../specs/unicycle.nhpid");

#[test]
fn a_reference_is_refused_at_the_reference_item() {
    let end = UNICYCLE.rfind('}').unwrap();
    let src = format!(
        "{}    reference x = cos(0.2*t), y = sin(0.2*t);\n{}",
        &UNICYCLE[..end],
        &UNICYCLE[end..]
    );
    let sys = nhpid_spec::load(&src).unwrap().system;
    let errs = Model::new(&sys, &ModelOptions::default()).err().unwrap();
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].code, nhpid_spec::codes::TRACKING_NOT_BUILT);
    assert!(src[errs[0].primary.start..].starts_with("reference x = cos"));
    // the same system without the reference still builds
    assert!(
        Model::new(
            &nhpid_spec::load(UNICYCLE).unwrap().system,
            &ModelOptions::default()
        )
        .is_ok()
    );
}
