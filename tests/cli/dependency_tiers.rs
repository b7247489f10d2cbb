//! What each tier of the facade puts on a user's dependency graph: the firmware crate has no
//! `std` anywhere (proved by a build that defines a panic handler), a simulation user does not
//! compile the command line's dependencies, and the run-time compiler (Cranelift) is on the
//! command line's tier only.

use std::process::Command;

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// `cargo tree` lines `name version [features]` of a package's normal, non-proc-macro graph.
fn tree(args: &[&str]) -> Vec<String> {
    let out = cargo()
        .args([
            "tree",
            "--offline",
            "-e",
            "normal,no-proc-macro",
            "--prefix",
            "none",
        ])
        .args(["-f", "{p} [{f}]"])
        .args(args)
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn the_firmware_crate_has_no_std_on_its_graph() {
    let lines = tree(&["-p", "nhpid-firmware-example"]);
    assert!(
        lines.iter().any(|l| l.starts_with("nalgebra ")),
        "{lines:?}"
    );
    for l in &lines {
        let features = l.rsplit_once('[').map(|(_, f)| f).unwrap_or("");
        assert!(
            !features
                .split([',', ']'])
                .any(|f| f == "std" || f == "alloc"),
            "a crate with std or alloc enabled on the firmware graph: {l}"
        );
        assert!(!l.starts_with("nhpid-runtime "), "{l}");
        assert!(
            !l.starts_with("nhpid-jit ") && !l.starts_with("cranelift"),
            "the run-time compiler on the firmware graph: {l}"
        );
    }
}

#[test]
fn the_firmware_crate_builds_with_a_panic_handler() {
    // With `std` linked anywhere, `#[panic_handler]` is a duplicate lang item (E0152).
    let out = cargo()
        .args(["build", "--offline", "-p", "nhpid-firmware-example"])
        .args(["--features", "prove-no-std"])
        .output()
        .expect("cargo build runs");
    assert!(
        out.status.success(),
        "the no_std proof build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_simulation_user_does_not_compile_the_cli() {
    let lines = tree(&[
        "-p",
        "nhpid",
        "--no-default-features",
        "--features",
        "runtime",
    ]);
    assert!(
        lines.iter().any(|l| l.starts_with("nhpid-runtime ")),
        "{lines:?}"
    );
    for banned in [
        "clap",
        "rayon",
        "indicatif",
        "plotters",
        "csv",
        "nhpid-emit",
        "nhpid-jit",
        "cranelift-codegen",
        "cranelift-jit",
    ] {
        // nhpid-emit is a proc-macro dependency (through nhpid-macros), never linked.
        assert!(
            !lines.iter().any(|l| l.starts_with(&format!("{banned} "))),
            "{banned} on a runtime-only graph: {lines:?}"
        );
    }
}

#[test]
fn the_command_line_tier_has_the_run_time_compiler_and_the_controller_tier_does_not() {
    let cli = tree(&["-p", "nhpid"]);
    assert!(
        cli.iter().any(|l| l.starts_with("nhpid-jit ")),
        "the cli tier evaluates tapes through the JIT: {cli:?}"
    );
    let controller = tree(&["-p", "nhpid", "--no-default-features"]);
    assert!(
        !controller
            .iter()
            .any(|l| l.starts_with("nhpid-jit ") || l.starts_with("cranelift")),
        "the run-time compiler on the controller tier: {controller:?}"
    );
}
