//! Irrational constant coefficients (`sqrt(2)`, `2^0.5`, `sin(1)`, `exp(1)`, ...) in constraints,
//! metrics, `let`s and inputs: every model consumer takes them as it takes rational ones. They
//! used to pass `check` and then panic the tapes and the emitter ("plan operands are symbols or
//! constants") on every route but `closed`.

mod diffdrive {
    #![allow(dead_code)]
    nhpid::system!("tests/data/irrational_diffdrive.nhpid");
}
mod se2 {
    #![allow(dead_code)]
    nhpid::system!("tests/data/irrational_se2.nhpid");
}
mod trailer {
    #![allow(dead_code)]
    nhpid::system!("tests/data/irrational_trailer.nhpid");
}

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{SimOptions, State, System, Trajectory, simulate};
use nhpid_model::{Model, ModelOptions, RouteKind};
use std::process::Command;

const SPECS: &[&str] = &[
    "tests/data/irrational_diffdrive.nhpid",
    "tests/data/irrational_se2.nhpid",
    "tests/data/irrational_trailer.nhpid",
];

fn path(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn tape(rel: &str) -> (TapeSystem, State) {
    let loaded = nhpid::load::model_from_path(path(rel)).expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

fn run(sys: &dyn System, x0: &State) -> Trajectory {
    let opts = SimOptions::new(2.0).with_dt(1e-3).with_samples(11);
    simulate(sys, x0, &opts).expect("a finite run")
}

#[track_caller]
fn assert_agree(a: &Trajectory, b: &Trajectory) {
    crate::support::assert_trajectories_agree(a, b, 1e-9);
}

#[test]
fn the_generated_code_compiles_and_runs_as_the_tapes_do() {
    let (t, x) = tape(SPECS[0]);
    assert_agree(
        &run(&diffdrive::IrrationalDiffDrive::default(), &x),
        &run(&t, &x),
    );
    let (t, x) = tape(SPECS[1]);
    assert_agree(&run(&se2::IrrationalSE2::default(), &x), &run(&t, &x));
    let (t, x) = tape(SPECS[2]);
    assert_agree(
        &run(&trailer::IrrationalTrailer::default(), &x),
        &run(&t, &x),
    );
}

/// Every route a spec admits gives tapes, generated code and a finite run; the routes agree.
#[test]
fn every_available_route_takes_irrational_constants() {
    for rel in SPECS {
        let text = std::fs::read_to_string(path(rel)).unwrap();
        let system = nhpid_spec::load(&text).expect("checks").system;
        let mut runs: Vec<(RouteKind, Trajectory)> = Vec::new();
        for route in RouteKind::all() {
            let options = ModelOptions {
                route: Some(route),
                ..Default::default()
            };
            let Ok(model) = Model::new(&system, &options) else {
                continue;
            };
            let tapes = TapeSystem::new(&model).expect("tapes");
            let x0 = initial_state(model.system());
            runs.push((route, run(&tapes, &x0)));
            let generated = nhpid_emit::generate_with(&text, rel, &options)
                .unwrap_or_else(|e| panic!("{rel} on {route:?}: {e:?}"));
            assert!(generated.code.contains("pub struct"), "{rel} on {route:?}");
        }
        assert!(runs.len() >= 2, "{rel}: {} routes", runs.len());
        let (first, reference) = &runs[0];
        for (route, r) in &runs[1..] {
            let (a, b) = (
                &reference.samples.last().unwrap().state,
                &r.samples.last().unwrap().state,
            );
            for (u, w) in a.q.iter().chain(&a.v).zip(b.q.iter().chain(&b.v)) {
                assert!(
                    (u - w).abs() <= 1e-6 * (1.0 + u.abs()),
                    "{rel}: {first:?} {u} vs {route:?} {w}"
                );
            }
        }
    }
}

/// The commands that used to panic end with a verdict (0, or 1 for a certificate violation) and
/// print no panic.
#[test]
fn every_command_ends_without_a_panic() {
    let out = std::env::temp_dir().join("nhpid_hostile_constants.rs");
    for rel in SPECS {
        for args in [
            vec!["simulate", "--t-end", "1"],
            vec!["generate", "-o", out.to_str().unwrap()],
            vec!["critical"],
            vec!["certify"],
            vec!["sweep", "--samples", "8"],
        ] {
            let o = Command::new(env!("CARGO_BIN_EXE_nhpid"))
                .args(&args)
                .arg(rel)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .output()
                .expect("run nhpid");
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!err.contains("panicked"), "{args:?} {rel}:\n{err}");
            assert!(
                matches!(o.status.code(), Some(0 | 1)),
                "{args:?} {rel}: {:?}\n{err}",
                o.status
            );
        }
    }
}
