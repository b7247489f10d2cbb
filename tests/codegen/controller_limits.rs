//! A controller whose `limit`s read a parameter (`tests/data/limit_reads_param.nhpid`; no shipped
//! spec has one): `set_param` moves the saturation bound as `nhpid simulate --set` does, and
//! refuses a value that makes a limit negative or not finite by the rule the CLI applies
//! (`nhpid_spec::rules::LIMIT_BOUND`).

mod ctl {
    nhpid::controller!("tests/data/limit_reads_param.nhpid");
}

mod chain {
    nhpid::controller!("tests/data/limit_let_chain.nhpid");
}

use crate::support::deadline::nhpid_within;
use crate::support::{nhpid, scratch, status_and_text};
use ctl::{ControlError, LimitReadsParamController as Controller};
use std::time::Duration;

const SPEC: &str = "tests/data/limit_reads_param.nhpid";

/// The spec's initial state (`x = 1, y = -0.1, theta = 0.6`, at rest), where the gains ask
/// more torque than either limit.
const Q0: [f64; 3] = [1.0, -0.1, 0.6];

/// `nhpid simulate` of the spec sampled at 100 Hz for 0.02 s with `--set SET` and `extra`.
fn sampled_run(set: &str, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "simulate",
        SPEC,
        "--sample-rate",
        "100",
        "--t-end",
        "0.02",
        "--set",
        set,
    ];
    args.extend(extra);
    status_and_text(&nhpid(&args))
}

#[test]
fn set_param_moves_the_limits_that_read_the_parameter() {
    let mut c = Controller::default();
    assert_eq!(Controller::LIMITS, [1.5, 1.5]);
    assert_eq!(c.limits(), &[1.5, 1.5]);
    c.set_param("tau_max", 0.5).unwrap();
    // `tau_l = tau_max * (r / 0.1)^2`, at r = 0.1.
    assert_eq!(c.limits(), &[0.5, 0.5]);
    let out = c.update(&Q0, &[0.0; 3], 0.01).unwrap();
    assert_eq!(out.saturated, [true, true]);
    assert_eq!(out.u.map(f64::abs), [0.5, 0.5], "clipped at the new limits");
    // A parameter only the second limit reads moves only it.
    c.set_param("r", 0.2).unwrap();
    assert_eq!(c.limits(), &[0.5, 2.0]);
    // A parameter no limit reads leaves them alone, and the last call decides.
    c.set_limits([1.0, 1.0]).unwrap();
    c.set_param("m", 2.0).unwrap();
    assert_eq!(c.limits(), &[1.0, 1.0]);
    c.set_param("tau_max", 0.25).unwrap();
    assert_eq!(c.limits(), &[0.25, 1.0]);
}

#[test]
fn a_value_that_makes_a_limit_invalid_is_refused_and_changes_nothing() {
    let mut c = Controller::default();
    let before = c;
    for bad in [-1.0, -1e-9] {
        assert_eq!(
            c.set_param("tau_max", bad),
            Err(ControlError::InvalidParam { name: "tau_max" })
        );
        assert_eq!(
            c, before,
            "refused: neither the parameter nor a limit moved"
        );
    }
    // Zero holds the command at zero (the rule is `≥ 0`, as for `--limit`).
    c.set_param("tau_max", 0.0).unwrap();
    assert_eq!(c.limits(), &[0.0, 0.0]);
    let (code, _, err) = sampled_run("tau_max=-1", &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("the limit of `tau_r` is -1 with these parameter values (--set)"),
        "{err}"
    );
}

/// The controller after `set_param` and the CLI's sampled run under `--set` clip the first
/// command at the same bound.
#[test]
fn the_controller_and_the_cli_set_run_clip_at_the_same_bound() {
    let json = scratch("controller_limits", "set.json");
    let json_arg = json.to_str().unwrap();
    let (code, out, err) = sampled_run("tau_max=0.5", &["--json", json_arg]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("|tau_r| ≤ 0.5") && out.contains("|tau_l| ≤ 0.5"),
        "{out}"
    );
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let first: Vec<f64> = run["samples"][0]["inputs"]
        .as_array()
        .expect("inputs")
        .iter()
        .map(|u| u.as_f64().unwrap())
        .collect();
    let mut c = Controller::default();
    c.set_param("tau_max", 0.5).unwrap();
    let u = c.update(&Q0, &[0.0; 3], 0.01).unwrap().u;
    assert!(
        u.iter().all(|x| x.abs() == 0.5),
        "both commands saturated: {u:?}"
    );
    assert_eq!(
        first, u,
        "the CLI's first held command and the controller's"
    );
}

/// `tests/data/limit_let_chain.nhpid`'s `tau_l` limit at `tau_max`: the chain of means, in the
/// spec's order of operations.
fn chain_limit(tau_max: f64) -> f64 {
    let (mut prev, mut last) = (tau_max, 2.0 * tau_max);
    for _ in 2..40 {
        (prev, last) = (last, (last + prev) * 0.5);
    }
    last
}

/// A limit read through a chain of `let`s that share their bodies is emitted at the chain's
/// size, each `let` bound once: expanding the DAG into its tree (about 2^40 nodes here) never
/// finished.
#[test]
fn a_limit_read_through_a_let_chain_is_emitted_at_the_chains_size() {
    let spec = "tests/data/limit_let_chain.nhpid";
    let out = nhpid_within(
        &["generate", "--controller", spec],
        Duration::from_secs(120),
    )
    .expect("generate --controller finished");
    let (stdout, stderr) = crate::support::text(&out);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(
        stdout.matches("let let_a39: f64 =").count(),
        1,
        "the last `let` bound once, in the one `set_param` arm that reads it"
    );
    assert!(stdout.len() < 200_000, "{} bytes", stdout.len());

    let mut c = chain::LimitLetChainController::default();
    assert_eq!(c.limits(), &[1.5, chain_limit(1.5)]);
    c.set_param("tau_max", 0.5).unwrap();
    assert_eq!(c.limits(), &[0.5, chain_limit(0.5)]);
}

mod exprs {
    nhpid::controller!("tests/data/limit_exprs.nhpid");
}

/// `tests/data/limit_exprs.nhpid`'s limits at `(r, tau_max)`, written as the spec's tree
/// evaluates them (`pow` with an integer exponent is `powi`).
fn exprs_limits(r: f64, tau_max: f64) -> [f64; 2] {
    let s2 = 2f64.sqrt();
    [
        tau_max * (r / 0.1),
        (tau_max - (r - 0.1)) * r.powi(-1) * 0.1 * 2f64.sqrt() / s2,
    ]
}

/// The emitted limit is the spec's expression bit for bit: parentheses a right operand of the
/// same precedence needs, float methods on numbers and on a `let` of numbers, a negative
/// integer power; setting a parameter to the value it has changes no bit.
#[test]
fn limit_expressions_are_evaluated_as_the_spec_evaluates_them() {
    let mut c = exprs::LimitExprsController::default();
    assert_eq!(c.limits(), &exprs_limits(0.1, 1.5));
    c.set_param("r", 0.1).unwrap();
    assert_eq!(c.limits(), &exprs_limits(0.1, 1.5), "the same value");
    c.set_param("r", 0.3).unwrap();
    c.set_param("tau_max", 0.7).unwrap();
    assert_eq!(c.limits(), &exprs_limits(0.3, 0.7));
}
