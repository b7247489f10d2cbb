//! `nhpid generate` runs no external formatter, so no formatter can make it hang (a Morse function
//! of `sin` nested 12 deep used to send rustfmt past a minute) and `--check` formats nothing.
//!
//! Proof by construction: `PATH` holds only a fake `rustfmt` that records it was called and then
//! blocks. The command must finish with the fake never called; a deadline on the child guards
//! the test itself against a hang (it is not a timing assertion: it only turns a hang into a
//! failure).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    crate::support::scratch("cli_generate", name)
}

/// A spec whose Morse function is `sin(sin(…sin(x)…))`, `depth` calls deep.
fn nested_sin(depth: usize) -> String {
    let mut e = "x".to_string();
    for _ in 0..depth {
        e = format!("sin({e})");
    }
    format!("system S {{ space x: R; metric diag(1); morse {e}; gains kp = 1, kd = 1, ki = 0; }}\n")
}

/// A directory whose `rustfmt` writes `marker` and then sleeps.
#[cfg(unix)]
fn fake_formatter_dir(marker: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("fake-bin");
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("rustfmt");
    // `PATH` holds only this directory: the script uses a shell redirection and an absolute path.
    let sleep = ["/bin/sleep", "/usr/bin/sleep"]
        .into_iter()
        .find(|p| Path::new(p).exists())
        .expect("a sleep binary");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\necho called > '{}'\nexec {sleep} 30\n",
            marker.display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    dir
}

/// Runs nhpid with `PATH` = the fake formatter's directory; kills it at the deadline.
fn nhpid_with_fake_formatter(args: &[&str], path: &Path) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args(args)
        .env("PATH", path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn nhpid");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("nhpid {args:?} did not finish (hang guard)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

#[cfg(unix)]
#[test]
fn generate_and_check_of_deeply_nested_sin_run_no_formatter() {
    let marker = scratch("formatter-was-called");
    let _ = std::fs::remove_file(&marker);
    let bin = fake_formatter_dir(&marker);
    let spec = scratch("nested_sin_12.nhpid");
    std::fs::write(&spec, nested_sin(12)).unwrap();
    let out = scratch("nested_sin_12.rs");
    let _ = std::fs::remove_file(&out);
    let (spec_s, out_s) = (spec.to_str().unwrap(), out.to_str().unwrap());

    let stdout = nhpid_with_fake_formatter(&["generate", spec_s], &bin);
    assert!(
        stdout.status.success(),
        "{}",
        String::from_utf8_lossy(&stdout.stderr)
    );
    let written = nhpid_with_fake_formatter(&["generate", spec_s, "-o", out_s], &bin);
    assert!(
        written.status.success(),
        "{}",
        String::from_utf8_lossy(&written.stderr)
    );
    let check = nhpid_with_fake_formatter(&["generate", spec_s, "-o", out_s, "--check"], &bin);
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(
        !marker.exists(),
        "nhpid generate ran the external formatter"
    );

    // What it wrote is the generator's code, the same bytes on stdout and in the file, and
    // it contains the twelvefold composition.
    let code = std::fs::read_to_string(&out).unwrap();
    assert_eq!(code.as_bytes(), stdout.stdout.as_slice());
    let label = code
        .lines()
        .next()
        .and_then(|l| l.split(" from ").nth(1)?.split(". Do not edit").next())
        .expect("@generated header names the spec");
    assert_eq!(
        code,
        nhpid_emit::generate(&nested_sin(12), label).unwrap().code
    );
    assert!(code.matches(".sin()").count() + code.matches(".sin_cos()").count() >= 12);
}

#[test]
fn check_of_a_missing_file_says_it_does_not_exist() {
    let missing = scratch("does-not-exist.rs");
    let _ = std::fs::remove_file(&missing);
    let o = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "generate",
            "specs/unicycle.nhpid",
            "-o",
            missing.to_str().unwrap(),
            "--check",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("does not exist"), "{err}");
    assert!(!err.contains("stale"), "{err}");
}

/// The command `--check` suggests regenerates the same file: it repeats the flags that shape
/// the output (`--controller`, `--float f32`, `--fixed-params`).
#[test]
fn check_suggests_the_command_with_the_same_flags() {
    let missing = scratch("controller-f32-missing.rs");
    let _ = std::fs::remove_file(&missing);
    let o = Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "generate",
            "specs/diffdrive.nhpid",
            "--controller",
            "--float",
            "f32",
            "--fixed-params",
            "-o",
            missing.to_str().unwrap(),
            "--check",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "nhpid generate specs/diffdrive.nhpid --controller --float f32 --fixed-params -o"
        ),
        "{err}"
    );
}

/// `nhpid generate` builds only the blocks generated code prints (`Blocks::Emitted`): the
/// committed files, simulation modules and standalone controllers, are still exactly what it
/// writes.
#[test]
fn the_command_writes_the_committed_files_byte_for_byte() {
    let modules = nhpid_emit::SHIPPED.iter().map(|p| (p, false));
    let controllers = nhpid_emit::SHIPPED_CONTROLLERS.iter().map(|p| (p, true));
    for ((spec, file), controller) in modules.chain(controllers) {
        let mut args = vec!["generate", spec, "-o", file, "--check"];
        if controller {
            args.push("--controller");
        }
        let o = Command::new(env!("CARGO_BIN_EXE_nhpid"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(&args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "nhpid {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
