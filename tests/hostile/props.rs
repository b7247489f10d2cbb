//! The class-level guards of issue 13: whatever the spec text, `check` (parse, check, model) and
//! `generate` (the generator library, not the CLI) end, without a panic, within a generous bound,
//! and every error they report carries a location in the text; and whatever the `--set`
//! overrides, `simulate` either refuses them or produces only finite numbers.
//!
//! Issue 27 adds generators for irrational constant coefficients, `let` DAGs with sharing and
//! references on every factor kind, each through check, the model, the generator, the tapes
//! and a short run.
//!
//! CI runs a small number of cases; set `NHPID_PROPTEST_CASES` for a longer local run (the
//! README states how many cases one tried).

use nhpid::cli::{apply_overrides, check_run_values, parse_override};
use nhpid::interp::{TapeSystem, initial_state};
use nhpid_runtime::{SimOptions, simulate};
use proptest::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

fn cases(default: u32) -> u32 {
    std::env::var("NHPID_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Far above any real spec's time (the slowest shipped spec generates in well under a second):
/// reaching it means a hang, not a slow machine.
const HANG: Duration = Duration::from_secs(120);

const SHIPPED: &[&str] = &[
    include_str!("../../specs/unicycle.nhpid"),
    include_str!("../../specs/spherical_robot.nhpid"),
    include_str!("../../specs/ntrailer/ntrailer_1.nhpid"),
];

/// Fragments a fuzzer (or a first-time user) puts into a spec: the inputs of issue 13 among them.
const FRAGMENTS: &[&str] = &[
    "constraint dx;",
    "constraint dtheta;",
    "constraint w0; constraint w1; constraint w2;",
    "morse 0;",
    "morse x^(10^30);",
    "0*1e38^5",
    "param J = -5;",
    "param m = 0;",
    "gains kp = -1, kd = 0, ki = -2;",
    "metric diag(1, -1, 0);",
    "metric [[1, 2], [2, 1]];",
    "kinetic 0.5*dx^2;",
    "initial dx = 1;",
    "option projection = closed;",
    "option projection = kkt;",
    "sin(sin(sin(sin(x))))",
    "1/0",
    "sqrt(-1)",
    "ln(0)",
    "\u{0}\u{0}\u{0}",
    "\u{1b}[2J",
    "((((((((",
    "))))",
    "1e308*1e308",
    "x^-1",
    "Q[3,3]",
    "dot(dx)",
    ";",
    "}",
    "{",
    "let a = a;",
];

#[derive(Clone, Debug)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Duplicate(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), prop::sample::select(FRAGMENTS)).prop_map(|(a, f)| Edit::Insert(a, f)),
        (any::<usize>(), 1usize..80).prop_map(|(a, n)| Edit::Duplicate(a, n)),
    ]
}

fn floor(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(src: &str, edits: &[Edit]) -> String {
    let mut s = src.to_string();
    for e in edits {
        match *e {
            Edit::Delete(a, n) => {
                let a = floor(&s, a % (s.len() + 1));
                let b = floor(&s, a + n);
                s.replace_range(a..b, "");
            }
            Edit::Insert(a, f) => {
                let a = floor(&s, a % (s.len() + 1));
                s.insert_str(a, f);
            }
            Edit::Duplicate(a, n) => {
                let a = floor(&s, a % (s.len() + 1));
                let b = floor(&s, a + n);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
        }
    }
    s
}

/// What one run of check + generate found, or the panic message.
fn check_and_generate(src: String) -> Result<Vec<(usize, usize, String)>, String> {
    let (tx, rx) = mpsc::channel();
    let text = src.clone();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let result = std::panic::catch_unwind(|| {
                let mut errors = Vec::new();
                let mut note = |d: &[nhpid_spec::Diagnostic]| {
                    for d in d.iter().filter(|d| d.is_error()) {
                        let rendered =
                            nhpid_spec::render(std::slice::from_ref(d), "p.nhpid", &text);
                        errors.push((d.primary.start, d.primary.end, rendered));
                    }
                };
                match nhpid_spec::load(&text) {
                    Err(d) => note(&d),
                    Ok(c) => match nhpid_model::Model::new(&c.system, &Default::default()) {
                        Err(d) => note(&d),
                        Ok(_) => {
                            if let Err(d) = nhpid_emit::generate(&text, "p.nhpid") {
                                note(&d);
                            }
                        }
                    },
                }
                errors
            });
            let _ = tx.send(result.map_err(|p| {
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            }));
        })
        .expect("spawn");
    match rx.recv_timeout(HANG) {
        Ok(r) => r.map_err(|p| format!("panic: {p}")),
        Err(_) => Err(format!("no answer within {HANG:?}: a hang")),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(24)))]

    #[test]
    fn check_and_generate_end_without_panic_and_locate_every_error(
        which in 0..SHIPPED.len(),
        edits in prop::collection::vec(edit(), 1..4),
    ) {
        let src = apply(SHIPPED[which], &edits);
        let errors = check_and_generate(src.clone()).map_err(|e| TestCaseError::fail(format!("{e}\n--- spec:\n{src}")))?;
        for (start, end, rendered) in errors {
            prop_assert!(start <= end && end <= src.len(), "span {start}..{end} outside the text\n{rendered}");
            prop_assert!(rendered.contains("--> p.nhpid:"), "no location:\n{rendered}");
            prop_assert!(!rendered.contains('\u{1b}') && !rendered.contains('\u{0}'), "raw control bytes:\n{rendered:?}");
        }
    }
}

const NAMES: &[&str] = &[
    "kp", "kd", "ki", "m", "J", "x", "y", "theta", "dx", "dy", "dtheta",
];
const VALUES: &[&str] = &[
    "0", "-1", "1", "2.5", "-0.02", "1e15", "-1e15", "1e-300", "1e300", "cos(0.6)", "sin(0.6)",
    "-2^-3", "1/3", "sqrt(2)", "exp(40)", "1e308*10", "ln(0)", "0/0",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(24)))]

    #[test]
    fn simulate_overrides_are_refused_or_give_finite_output(
        sets in prop::collection::vec((prop::sample::select(NAMES), prop::sample::select(VALUES)), 1..4),
    ) {
        let loaded = nhpid::load::model_from_path(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid")).unwrap();
        let mut sys = TapeSystem::new(&loaded.model).unwrap();
        let mut x0 = initial_state(loaded.model.system());
        let parsed: Result<Vec<_>, String> = sets.iter().map(|(n, v)| parse_override(&format!("{n}={v}"))).collect();
        let Ok(parsed) = parsed else { return Ok(()) };
        if apply_overrides(&mut sys, &mut x0, &parsed).is_err() || check_run_values(&loaded, &sys).is_err() {
            return Ok(());
        }
        // a step budget bounds a stiff case (kp = 1e15) to a refused run instead of minutes
        let opts = SimOptions::new(1.0).with_samples(11).with_dt(1e-2).with_max_steps(20_000);
        let Ok(traj) = simulate(&sys, &x0, &opts) else { return Ok(()) };
        for s in &traj.samples {
            let numbers = s.state.q.iter().chain(&s.state.v).chain(&s.state.z).chain(&s.control)
                .chain([&s.morse, &s.kinetic_energy, &s.constraint_residual, &s.integral_residual, &s.control_norm]);
            for x in numbers {
                prop_assert!(x.is_finite(), "{x} in the output at t = {} with {sets:?}", s.t);
            }
        }
    }
}

// ---- issue 27: irrational constants, let DAGs with sharing, references on every factor kind ----

/// Constant expressions that are not rational: every model consumer must take them as numbers.
const IRRATIONAL: &[&str] = &[
    "sqrt(2)",
    "2^0.5",
    "3^(1/3)",
    "sin(1)",
    "cos(2)",
    "tan(0.5)",
    "atan(3)",
    "exp(1)",
    "ln(3)",
    "sqrt(2)*sin(1)",
    "(1 + sqrt(5))/2",
    "exp(-0.5)*cos(1)",
];

/// Where a coefficient goes in the differential drive (its constraint, metric, inputs): a
/// template with `K` for the constant.
const COEFFICIENT_SITES: &[(&str, &str)] = &[
    (
        "constraint sin(theta) * dx",
        "constraint K * sin(theta) * dx",
    ),
    ("metric diag(m, m, J);", "metric diag(K * m, m, J);"),
    ("metric diag(m, m, J);", "metric diag(m, m, K * J);"),
    (
        "input tau_r = (cos(theta)*dx",
        "input tau_r = (K * cos(theta)*dx",
    ),
    ("- b*dtheta) / r;", "- K*b*dtheta) / r;"),
    ("morse 0.5 * (x^2", "morse 0.5 * K * (x^2"),
];

/// Check, the model, the tapes and the generator on `src`, on a thread with the hang bound;
/// then a short run. `Ok(None)`: refused with located errors; `Ok(Some(finite))`: built.
fn through_every_consumer(src: String) -> Result<Option<bool>, String> {
    let (tx, rx) = mpsc::channel();
    let text = src.clone();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let result = std::panic::catch_unwind(|| -> Result<Option<bool>, String> {
                let located = |d: &[nhpid_spec::Diagnostic]| {
                    let rendered = nhpid_spec::render(d, "p.nhpid", &text);
                    if d.iter()
                        .filter(|d| d.is_error())
                        .all(|d| d.primary.end <= text.len())
                        && rendered.contains("--> p.nhpid:")
                    {
                        Ok(None)
                    } else {
                        Err(format!("an error without a location:\n{rendered}"))
                    }
                };
                let checked = match nhpid_spec::load(&text) {
                    Ok(c) => c,
                    Err(d) => return located(&d),
                };
                let model = match nhpid_model::Model::new(&checked.system, &Default::default()) {
                    Ok(m) => m,
                    Err(d) => return located(&d),
                };
                nhpid_emit::generate_model(&model, "p.nhpid").map_err(|d| format!("{d:?}"))?;
                let sys = TapeSystem::new(&model).map_err(|e| format!("tapes: {e}"))?;
                let x0 = initial_state(model.system());
                let opts = SimOptions::new(0.2)
                    .with_samples(3)
                    .with_dt(1e-2)
                    .with_max_steps(2_000);
                Ok(Some(match simulate(&sys, &x0, &opts) {
                    Ok(traj) => traj.samples.iter().all(|s| {
                        s.state
                            .q
                            .iter()
                            .chain(&s.state.v)
                            .chain(&s.state.z)
                            .all(|x| x.is_finite())
                    }),
                    Err(_) => true, // a refused run is reported, not a NaN
                }))
            });
            let _ = tx.send(result.unwrap_or_else(|p| {
                Err(format!(
                    "panic: {}",
                    p.downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default()
                ))
            }));
        })
        .expect("spawn");
    rx.recv_timeout(HANG)
        .unwrap_or_else(|_| Err(format!("no answer within {HANG:?}: a hang")))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(12)))]

    #[test]
    fn irrational_constant_coefficients_reach_every_consumer(
        sites in prop::collection::vec((prop::sample::select(COEFFICIENT_SITES), prop::sample::select(IRRATIONAL)), 1..4),
    ) {
        let mut src = include_str!("../../specs/diffdrive.nhpid").to_string();
        for ((from, to), k) in &sites {
            src = src.replacen(from, &to.replace('K', &format!("({k})")), 1);
        }
        let built = through_every_consumer(src.clone()).map_err(|e| TestCaseError::fail(format!("{e}\n--- spec:\n{src}")))?;
        prop_assert!(built != Some(false), "a non-finite run\n{src}");
    }

    /// A random DAG of `let`s, each of one or two earlier ones (so shared many times over),
    /// used or not in the Morse function: linear work, whatever the depth.
    #[test]
    fn let_dags_with_sharing_end_without_panic(
        steps in prop::collection::vec((0usize..4, any::<usize>(), any::<usize>()), 4..48),
        used in any::<bool>(),
    ) {
        let mut lets = String::from("    let a0 = x;\n    let a1 = y + 0.5 * cos(theta);\n");
        for (i, (op, j, k)) in steps.iter().enumerate() {
            let i = i + 2;
            let (j, k) = (j % i, k % i);
            let body = match op {
                0 => format!("(a{j} + a{k}) * 0.5"),
                1 => format!("sin(a{j}) + a{k}"),
                2 => format!("a{j} * a{k} * 0.25"),
                _ => format!("sqrt(2) * a{j} - a{k}"),
            };
            lets.push_str(&format!("    let a{i} = {body};\n"));
        }
        let last = steps.len() + 1;
        let morse = if used { format!(" + 0.001 * sin(a{last})^2") } else { String::new() };
        let src = include_str!("../../specs/unicycle.nhpid")
            .replacen("    metric", &format!("{lets}    metric"), 1)
            .replacen("(1 - cos(theta));", &format!("(1 - cos(theta)){morse};"), 1);
        through_every_consumer(src.clone()).map_err(|e| TestCaseError::fail(format!("{e}\n--- spec:\n{src}")))?;
    }
}

/// Reference values of time: smooth, with irrational constants, growing, and singular at
/// t = 0 (E0944) or before t = 1.
const OF_TIME: &[&str] = &[
    "0",
    "0.3 * sin(t)",
    "0.2 * t",
    "sin(1) * t",
    "1/(1 + t)",
    "exp(-t)",
    "atan(t)",
    "sqrt(2) * cos(0.5 * t)",
    "1/t",
    "ln(t)",
    "sqrt(t - 1)",
    "t^2",
    "0.1 * sin(t)^3",
];

/// A spec of each factor kind with a `reference` whose values come from [`OF_TIME`].
fn reference_spec(kind: usize, v: &[&str]) -> String {
    let with = |spec: &str, line: String| {
        let start = spec
            .find("    reference ")
            .map_or(spec.rfind('}').unwrap(), |s| s);
        let end = spec[start..].find(";\n").map_or(start, |e| start + e + 2);
        format!("{}    {line};\n{}", &spec[..start], &spec[end..])
    };
    match kind {
        0 => with(
            include_str!("../../specs/tracking/unicycle_circle.nhpid"),
            format!("reference x = {}, y = {}, theta = {}", v[0], v[1], v[2]),
        ),
        1 => with(
            include_str!("../../specs/tracking/unicycle_se2_circle.nhpid"),
            format!("reference P = se2({}, {}, {})", v[0], v[1], v[2]),
        ),
        2 => with(
            include_str!("../../specs/tracking/free_body.nhpid"),
            format!("reference Q = rotvec({}, {}, {})", v[0], v[1], v[2]),
        ),
        _ => with(
            include_str!("../../specs/spherical_robot_se3.nhpid"),
            format!(
                "reference P = se3({}, {}, {}, {}, {}, {})",
                v[0], v[1], v[2], v[3], v[4], v[5]
            ),
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(16)))]

    /// References on R × R × S1, SE(2), SO(3) and SE(3): check ends, bounded, with located
    /// errors (E0944 for a reference not finite at t = 0, E0942 for one the constraints
    /// forbid), and a built model runs or refuses the run, never NaN.
    #[test]
    fn references_on_every_factor_kind_end_bounded_and_located(
        kind in 0usize..4,
        values in prop::collection::vec(prop::sample::select(OF_TIME), 6),
    ) {
        let src = reference_spec(kind, &values);
        let built = through_every_consumer(src.clone()).map_err(|e| TestCaseError::fail(format!("{e}\n--- spec:\n{src}")))?;
        prop_assert!(built != Some(false), "a non-finite run\n{src}");
    }
}
