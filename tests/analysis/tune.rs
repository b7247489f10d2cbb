//! `nhpid tune` as a library: the known optimum of a double integrator under a force limit,
//! reproducibility on any thread count, the error when no gains meet the limits, saturation
//! allowed for a bounded time, and the shipped diffdrive gains against its wheel limits.

use nhpid::analysis::domain::Range;
use nhpid::analysis::tune::{self, TuneOptions, TuneReport};
use nhpid::analysis::{Domain, Probe};
use nhpid::runtime::System;

fn spec(name: &str) -> String {
    format!("{}/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Tune `path` with `opts` built from its default box, on `threads` threads.
fn run(path: &str, threads: usize, edit: impl Fn(&mut TuneOptions, &Probe)) -> TuneReport {
    let loaded = nhpid::load::model_from_path(spec(path)).expect("spec");
    let probe = Probe::from_model_system(
        &loaded.model,
        nhpid::interp::TapeSystem::new(&loaded.model).expect("tapes"),
    );
    let x0 = nhpid::interp::initial_state(loaded.model.system());
    let mut o = TuneOptions::new(Domain::default_for(probe.system().layout()), Vec::new());
    edit(&mut o, &probe);
    let limits = tune::spec_limits(loaded.model.system());
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| tune::tune(probe, path, &loaded.source, &limits, &x0, &o, None))
        .expect("tune")
}

/// The double integrator from x = 1 at rest, the force limited to |F| ≤ 2.
fn double_integrator(o: &mut TuneOptions, p: &Probe) {
    o.domain = Domain::with_ranges(
        p.system().layout(),
        &[("x".into(), Range::new(1.0, 1.0))],
        true,
    )
    .unwrap();
    o.samples = 1;
    o.t_end = 10.0;
    o.limits = vec![("F".into(), 2.0)];
    o.gain_box = vec![
        ("kp".into(), Range::new(0.1, 10.0)),
        ("kd".into(), Range::new(0.1, 10.0)),
    ];
}

/// The settling time of `ẍ = −kp x − kd ẋ` from `x = 1` at rest: the last time on a 1 ms grid
/// (RK4) at which `max(|x|, |ẋ|) > tol`, and the largest force `|kp x + kd ẋ|` on the way.
fn settle_by_hand(kp: f64, kd: f64, t_end: f64, tol: f64) -> (f64, f64) {
    let f = |x: f64, v: f64| (v, -kp * x - kd * v);
    let (mut x, mut v, h) = (1.0f64, 0.0f64, 1e-3);
    let (mut last_out, mut peak) = (0.0, kp);
    let steps = (t_end / h).round() as usize;
    for k in 1..=steps {
        let (a1, b1) = f(x, v);
        let (a2, b2) = f(x + 0.5 * h * a1, v + 0.5 * h * b1);
        let (a3, b3) = f(x + 0.5 * h * a2, v + 0.5 * h * b2);
        let (a4, b4) = f(x + h * a3, v + h * b3);
        x += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        v += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        peak = f64::max(peak, (kp * x + kd * v).abs());
        if x.abs().max(v.abs()) > tol {
            last_out = k as f64 * h;
        }
    }
    (last_out, peak)
}

#[test]
fn double_integrator_reaches_the_optimum_a_grid_finds() {
    let r = run("tests/data/double_integrator.nhpid", 2, double_integrator);
    assert!(r.feasible(), "{}", tune::report::report(&r, None));
    let (kp, kd) = (r.best.gains[0], r.best.gains[1]);
    // The force at t = 0 is kp·x(0): the limit allows kp ≤ 2, and the fastest gains use it all.
    assert!(kp <= 2.0 && kp > 1.96, "kp = {kp}");
    // The grid at kp = 2: the fastest kd and its settling time, with the force within the
    // limit all the way (so the largest force is the one at t = 0).
    let (mut best_kd, mut best_t) = (0.0, f64::INFINITY);
    for k in 0..=600 {
        let kd = 1.0 + 0.005 * k as f64;
        let (t, peak) = settle_by_hand(2.0, kd, 10.0, 1e-2);
        assert!(peak <= 2.0 + 1e-9, "kd = {kd}: peak {peak}");
        if t < best_t {
            (best_kd, best_t) = (kd, t);
        }
    }
    // A smaller kp with its best kd is slower: the limit binds.
    let slower = (0..=600)
        .map(|k| settle_by_hand(1.8, 1.0 + 0.005 * k as f64, 10.0, 1e-2).0)
        .fold(f64::INFINITY, f64::min);
    assert!(slower > best_t, "{slower} vs {best_t}");
    // The tuned gains settle within a few report intervals (10 ms) of the grid's optimum.
    assert!(
        (r.best.objective - best_t).abs() < 0.06,
        "tuned {kp}, {kd}: {} s; grid kd = {best_kd}: {best_t} s",
        r.best.objective
    );
    assert!((kd - best_kd).abs() < 0.15, "kd = {kd}, grid {best_kd}");
    // The peak is the force at t = 0 and the limit's use is reported where it binds.
    let b = &r.best.usage[0];
    assert_eq!((b.limit.as_str(), b.t, b.state), ("F", 0.0, 0));
    assert!((b.peak - kp).abs() < 1e-9);
    // The Pareto front trades peak for speed.
    let front: Vec<_> = r.pareto.iter().map(|&i| &r.candidates[i]).collect();
    assert!(front.len() >= 2);
    assert!(
        front
            .windows(2)
            .all(|w| w[0].peak_use() <= w[1].peak_use() && w[0].objective > w[1].objective)
    );
    let svg = tune::plot::trade_off_svg(&r).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Pareto front"));
}

/// A small sampled tuning of the double integrator.
fn sampled(o: &mut TuneOptions, p: &Probe) {
    double_integrator(o, p);
    o.domain = Domain::with_ranges(
        p.system().layout(),
        &[("x".into(), Range::new(0.5, 1.0))],
        true,
    )
    .unwrap();
    o.samples = 3;
    o.t_end = 6.0;
    o.sample_rate = Some(50.0);
    o.budget.screen = 6;
    o.budget.starts = 2;
    o.budget.iterations = 6;
}

#[test]
fn the_same_result_on_one_and_two_threads() {
    let a = serde_json::to_string(&run("tests/data/double_integrator.nhpid", 1, sampled)).unwrap();
    let b = serde_json::to_string(&run("tests/data/double_integrator.nhpid", 2, sampled)).unwrap();
    assert_eq!(a, b);
    let seeded = run("tests/data/double_integrator.nhpid", 2, |o, p| {
        sampled(o, p);
        o.seed = 5;
    });
    assert_ne!(serde_json::to_string(&seeded).unwrap(), a);
}

#[test]
fn no_gains_in_the_box_name_the_binding_limit_and_state() {
    let r = run("tests/data/double_integrator.nhpid", 2, |o, p| {
        sampled(o, p);
        o.limits = vec![("F".into(), 0.1)];
        o.gain_box[0].1 = Range::new(1.0, 10.0);
    });
    assert!(!r.feasible());
    let m = tune::infeasible_message(&r);
    let b = r.best.binding().unwrap();
    // The least violating gains are the smallest, and the state that binds is the farthest.
    assert_eq!(r.best.gains[0], 1.0);
    let x = r.states[b.state][0];
    assert!(r.states.iter().all(|s| s[0] <= x));
    assert!(
        m.contains("the binding limit is |F| ≤ 0.1")
            && m.contains(&format!("x = {x:.4}"))
            && m.contains("at t = 0.000 s"),
        "{m}"
    );
}

#[test]
fn saturation_allowed_for_a_bounded_time() {
    let r = run("tests/data/double_integrator.nhpid", 2, |o, p| {
        sampled(o, p);
        o.limits = vec![("F".into(), 0.5)];
        o.max_saturated = Some(1.5);
    });
    assert!(r.feasible(), "{}", tune::report::report(&r, None));
    assert!(r.best.saturated <= 1.5);
    // Candidates that ask more than the limit (and are clipped) count as meeting it when they
    // saturate for at most 1.5 s per run; those saturated longer do not.
    let clipped = |c: &tune::Score| c.usage[0].usage > 1.0;
    assert!(r.candidates.iter().any(|c| clipped(c) && c.feasible()));
    assert!(
        r.candidates
            .iter()
            .all(|c| c.feasible() == (c.saturated <= 1.5 && c.failed == 0))
    );
    // Without saturation the same search is no faster.
    let strict = run("tests/data/double_integrator.nhpid", 2, |o, p| {
        sampled(o, p);
        o.limits = vec![("F".into(), 0.5)];
    });
    assert!(strict.feasible());
    assert!(strict.candidates.iter().all(|c| c.feasible() != clipped(c)));
    assert!(strict.best.objective >= r.best.objective);
}

#[test]
fn shipped_diffdrive_gains_exceed_the_wheel_limits_and_tuned_ones_do_not() {
    let r = run("specs/diffdrive.nhpid", 2, |o, _| {
        o.samples = 4;
        o.t_end = 4.0;
        o.tol = 0.2;
        o.sample_rate = Some(100.0);
        o.limits = vec![("tau_r".into(), 1.5), ("tau_l".into(), 1.5)];
        o.gain_box = vec![
            ("kp".into(), Range::new(0.5, 40.0)),
            ("kd".into(), Range::new(0.1, 4.0)),
        ];
        o.budget.screen = 4;
        o.budget.starts = 1;
        o.budget.iterations = 3;
    });
    assert!(r.spec_gains.violation > 0.0 && !r.spec_gains.feasible());
    assert!(r.feasible(), "{}", tune::report::report(&r, None));
    assert!(r.best.usage.iter().all(|b| b.usage <= 1.0));
}

#[test]
fn limits_name_commands_and_must_be_positive() {
    let commands = vec!["tau_r".to_string(), "tau_l".to_string()];
    let spec = vec![("tau_r".to_string(), 2.0)];
    let l = tune::resolve_limits(
        &commands,
        &spec,
        &[("tau_r".into(), 1.5), ("tau_l".into(), 1.0)],
    )
    .unwrap();
    assert_eq!(
        l.iter().map(|l| (l.command, l.value)).collect::<Vec<_>>(),
        vec![(0, 1.5), (1, 1.0)]
    );
    let e = tune::resolve_limits(&commands, &[], &[("tau".into(), 1.0)]).unwrap_err();
    assert!(e.to_string().contains("tau_r, tau_l"), "{e}");
    assert!(tune::resolve_limits(&commands, &[], &[("tau_l".into(), 0.0)]).is_err());
}

#[test]
fn the_spec_s_limits_are_read_and_an_override_replaces_one() {
    let loaded = nhpid::load::model_from_path(spec("specs/diffdrive_wheels.nhpid")).expect("spec");
    let from_spec = tune::spec_limits(loaded.model.system());
    assert_eq!(
        from_spec,
        vec![("tau_r".to_string(), 1.5), ("tau_l".to_string(), 1.5)]
    );
    let commands = vec!["tau_r".to_string(), "tau_l".to_string()];
    let l = tune::resolve_limits(&commands, &from_spec, &[("tau_l".into(), 0.75)]).unwrap();
    assert_eq!(
        l.iter().map(|l| (l.command, l.value)).collect::<Vec<_>>(),
        vec![(0, 1.5), (1, 0.75)]
    );
    // A spec without limits states none.
    let plain = nhpid::load::model_from_path(spec("specs/diffdrive.nhpid")).expect("spec");
    assert!(tune::spec_limits(plain.model.system()).is_empty());
}

/// Run the `nhpid` binary: exit code, stdout, stderr.
fn nhpid(args: &[&str]) -> (i32, String, String) {
    crate::support::status_and_text(
        &crate::support::command(args)
            .env("CI", "1")
            .output()
            .expect("run nhpid"),
    )
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nhpid-tune-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SMALL: &[&str] = &[
    "tune",
    "tests/data/double_integrator.nhpid",
    "--box",
    "x=0.5:1",
    "--samples",
    "2",
    "--t-end",
    "8",
    "--gain-box",
    "kp=0.1:10",
    "--gain-box",
    "kd=0.1:10",
    "--screen",
    "4",
    "--starts",
    "1",
    "--iterations",
    "8",
];

#[test]
fn cli_writes_the_spec_with_the_tuned_gains_the_json_and_the_svg() {
    let dir = scratch("write");
    let (json, svg, out) = (
        dir.join("r.json"),
        dir.join("r.svg"),
        dir.join("tuned.nhpid"),
    );
    let mut args = SMALL.to_vec();
    let (j, s, o) = (
        json.to_str().unwrap(),
        svg.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    args.extend(["--limit", "F=2", "--json", j, "--svg", s, "--write", o]);
    let (code, stdout, stderr) = nhpid(&args);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("tuned gains") && stdout.contains("certify at the tuned gains:"));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["format"], "nhpid-tune/1");
    let best: Vec<f64> = report["best"]["gains"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_f64().unwrap())
        .collect();
    // Only the gains' numbers changed, and the written spec holds exactly the reported gains.
    let source = std::fs::read_to_string(spec("tests/data/double_integrator.nhpid")).unwrap();
    let written = std::fs::read_to_string(&out).unwrap();
    let changed: Vec<(&str, &str)> = source
        .lines()
        .zip(written.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(source.lines().count(), written.lines().count());
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert!(changed[0].1.trim_start().starts_with("gains kp = "));
    let checked = nhpid_spec::load(&written).expect("the written spec loads");
    assert_eq!(checked.system.gains.kp.to_f64(), best[0]);
    assert_eq!(checked.system.gains.kd.to_f64(), best[1]);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn cli_refuses_when_no_gains_meet_the_limits() {
    let dir = scratch("none");
    let out = dir.join("tuned.nhpid");
    let mut args = SMALL.to_vec();
    args.extend(["--limit", "F=0.01", "--write", out.to_str().unwrap()]);
    let (code, _, stderr) = nhpid(&args);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("no gains in the box meet the limits")
            && stderr.contains("the binding limit is |F| ≤ 0.01")
            && stderr.contains("from the initial state x = "),
        "{stderr}"
    );
    assert!(
        !out.exists(),
        "nothing is written for gains that do not meet the limits"
    );
    // A limit on a name that is not a command lists the commands.
    let mut args = SMALL.to_vec();
    args.extend(["--limit", "G=1"]);
    let (code, _, stderr) = nhpid(&args);
    assert_eq!(code, 1);
    assert!(stderr.contains("its commands are: F"), "{stderr}");
    let _ = std::fs::remove_dir_all(dir);
}
