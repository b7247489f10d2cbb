//! insta snapshots of the generated unicycle and spherical-robot code: a generator change shows
//! up as a snapshot diff to review (`cargo insta review`, or `INSTA_UPDATE=always`).

fn generated(spec: &str) -> String {
    let path = format!("{}/../../{spec}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(path).expect("shipped spec");
    nhpid_emit::generate(&src, spec).expect("generates").code
}

#[test]
fn unicycle() {
    insta::assert_snapshot!("unicycle", generated("specs/unicycle.nhpid"));
}

#[test]
fn spherical_robot() {
    insta::assert_snapshot!("spherical_robot", generated("specs/spherical_robot.nhpid"));
}
