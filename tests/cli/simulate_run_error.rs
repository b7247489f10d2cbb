//! `simulate::closed_loop` says what kind of error stopped a run: `Usage` for arguments that do
//! not describe a run of the system, `Failed` for a run that failed. The Python package raises
//! `ValueError` or `SimulationError` by that kind (python/tests/test_errors.py), and the command
//! prints either with its message and exit status unchanged.

use clap::Parser;
use nhpid::cli::simulate::{RunError, closed_loop};
use nhpid::cli::{Cli, CliError, Command, apply_overrides};
use nhpid::interp::{TapeSystem, initial_state};
use nhpid::load::model_from_path;

/// `closed_loop` of `nhpid simulate specs/unicycle.nhpid FLAGS…`.
fn run(flags: &[&str]) -> Result<(), RunError> {
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid");
    let head = ["nhpid", "simulate", spec];
    let argv = head.iter().chain(flags);
    let Command::Simulate(args) = Cli::try_parse_from(argv).expect("flags parse").command else {
        unreachable!("argv names the simulate command")
    };
    let loaded = model_from_path(spec).expect("the unicycle loads");
    let mut sys = TapeSystem::new(&loaded.model).expect("tapes compile");
    let mut x0 = initial_state(loaded.model.system());
    apply_overrides(&mut sys, &mut x0, &args.set).expect("the overrides apply");
    closed_loop(&args, &loaded.model, sys, x0, None).map(|_| ())
}

#[test]
fn arguments_that_do_not_describe_a_run_are_usage_errors_with_the_commands_status() {
    for (flags, text, code) in [
        (
            &["--disturbance", "failed=1"][..],
            "unknown frame velocity `failed`",
            1,
        ),
        (&["--lyapunov", "1,2,3"][..], "takes four numbers", 2),
        (
            &["--open-loop", "--sample-rate", "100"][..],
            "--sample-rate",
            2,
        ),
    ] {
        match run(flags) {
            Err(RunError::Usage(e)) => {
                assert!(e.message.contains(text), "{flags:?}: {}", e.message);
                assert_eq!(e.code, code, "{flags:?}");
            }
            other => panic!("{flags:?}: expected a usage error, got {other:?}"),
        }
    }
}

#[test]
fn a_run_that_fails_is_a_failed_run_printed_as_the_command_prints_it() {
    match run(&["--set", "x=1e200", "--t-end", "1"]) {
        Err(e @ RunError::Failed(_)) => {
            let e = CliError::from(e);
            assert!(
                e.message.starts_with("error: the simulation failed: "),
                "{}",
                e.message
            );
            assert_eq!(e.code, 1);
        }
        other => panic!("expected a failed run, got {other:?}"),
    }
    assert!(run(&["--t-end", "1"]).is_ok(), "the unicycle itself runs");
}
