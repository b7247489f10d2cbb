//! What the integration tests share: running the `nhpid` binary in the repository (with or
//! without a deadline), reading its output, scratch files under Cargo's temporary directory.
//!
//! The modules that include the committed generated files allow three clippy lints there, each
//! a property of the emitted code that the emitter (codegen/emit) should change, not the tests:
//! `type_complexity` (tuple return types such as `Result<(SMatrix, SMatrix, SMatrix), _>`),
//! `neg_cmp_op_on_partial_ord` (the controllers' NaN-rejecting `!(x > 0.0)`) and
//! `module_inception` (a file's `pub mod unicycle` inside the test's `mod unicycle`).

// Each test binary uses a different subset of these helpers; the rest would be dead code there.
#![allow(dead_code)]

pub mod deadline;

use std::path::PathBuf;
use std::process::{Command, Output};

/// `nhpid ARGS` as a command, run from the repository root (where the specs' paths start).
pub fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_nhpid"));
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs `nhpid ARGS` from the repository root to completion.
pub fn nhpid(args: &[&str]) -> Output {
    command(args).output().expect("run nhpid")
}

/// A run's stdout and stderr as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A run's exit code (-1 when killed by a signal), stdout and stderr.
pub fn status_and_text(o: &Output) -> (i32, String, String) {
    let (out, err) = text(o);
    (o.status.code().unwrap_or(-1), out, err)
}

/// `NAME` in a directory `DIR` of Cargo's temporary directory for integration tests (created).
pub fn scratch(dir: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Two runs agree sample by sample: the same number of samples, and every `q`, `v`, `z` entry
/// within `tol` relative (`|a − b| ≤ tol (1 + |a|)`).
#[track_caller]
pub fn assert_trajectories_agree(
    a: &nhpid::runtime::Trajectory,
    b: &nhpid::runtime::Trajectory,
    tol: f64,
) {
    assert_eq!(a.samples.len(), b.samples.len());
    for (x, y) in a.samples.iter().zip(&b.samples) {
        let (sx, sy) = (&x.state, &y.state);
        for (u, w) in
            sx.q.iter()
                .chain(&sx.v)
                .chain(&sx.z)
                .zip(sy.q.iter().chain(&sy.v).chain(&sy.z))
        {
            assert!(
                (u - w).abs() <= tol * (1.0 + u.abs()),
                "t = {}: {u} vs {w}",
                x.t
            );
        }
    }
}
