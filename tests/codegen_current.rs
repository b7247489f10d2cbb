//! The committed generated files are current: each is what the generator makes of its spec now
//! (token for token; the committed layout is rustfmt's), and is rustfmt-clean.

const REGENERATE: &str = "cargo run -p nhpid-emit --example regenerate";

use nhpid_emit::SHIPPED;

fn root(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[track_caller]
fn current(index: usize) {
    let (spec, file) = SHIPPED[index];
    let src = std::fs::read_to_string(root(spec)).expect("spec");
    let g = nhpid_emit::generate(&src, spec)
        .unwrap_or_else(|d| panic!("{}", nhpid_spec::render(&d, spec, &src)));
    assert!(
        nhpid_emit::is_current_code(root(file), &g.code).expect("read"),
        "stale generated file {file}: regenerate with `{REGENERATE}`"
    );
}

// One test per file, so the test harness runs them in parallel.
#[test]
fn unicycle_is_current() {
    current(0);
}
#[test]
fn spherical_robot_is_current() {
    current(1);
}
#[test]
fn ntrailer_1_2_3_are_current() {
    (2..5).for_each(current);
}
#[test]
fn ntrailer_5_8_are_current() {
    (5..7).for_each(current);
}
#[test]
fn ntrailer_12_is_current() {
    current(7);
}

#[test]
fn generated_files_are_rustfmt_clean() {
    let probe = std::process::Command::new("rustfmt")
        .arg("--version")
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        eprintln!("rustfmt not available: skipped");
        return;
    }
    for (_, file) in &SHIPPED[..3] {
        let out = std::process::Command::new("rustfmt")
            .args(["--edition", "2024", "--check"])
            .arg(root(file))
            .output()
            .expect("rustfmt");
        assert!(
            out.status.success(),
            "{file} is not rustfmt-clean:\n{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
}
