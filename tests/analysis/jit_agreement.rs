//! The native back end of the tape-backed system against the interpreter on every shipped spec:
//! every block at random states (bitwise: the native blocks perform the interpreter's operations,
//! factorisations included, in its order), the same error values on non-finite states
//! and singular matrices, and the CLI's outputs (`simulate`'s CSV, `sweep`'s JSON) unchanged by
//! `--no-jit` and by `NHPID_NO_JIT=1`.

use nhpid::interp::{Backend, JitOptions, TapeSystem, initial_state};
use nhpid_model::{BlockInputs, BlockKind, InputGroup, Model};
use nhpid_runtime::System;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Every spec under `specs/`, sorted.
fn shipped_specs() -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut dirs = vec![Path::new(ROOT).join("specs")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "nhpid") {
                found.push(p);
            }
        }
    }
    found.sort();
    found
}

/// The N-trailer specs above N = 3 take long to derive in a test build; their tapes are the same
/// ops at a larger size.
fn small(p: &Path) -> bool {
    let name = p.file_name().unwrap().to_string_lossy();
    !["ntrailer_5", "ntrailer_8", "ntrailer_12"]
        .iter()
        .any(|n| name.starts_with(n))
}

fn model(p: &Path) -> Model {
    nhpid::load::model_from_path(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .model
}

/// A small deterministic generator (SplitMix64), values in [-1.5, 1.5].
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        3.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.5
    }
}

const GROUPS: [InputGroup; 11] = [
    InputGroup::Config,
    InputGroup::Velocity,
    InputGroup::Integral,
    InputGroup::Params,
    InputGroup::Gains,
    InputGroup::Disturbance,
    InputGroup::Covector,
    InputGroup::Lyapunov,
    InputGroup::SamplePeriod,
    InputGroup::Actuators,
    InputGroup::Time,
];

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// The JIT compiling every block the first time it runs (the default waits until it is hot).
fn on_first_use() -> JitOptions {
    JitOptions {
        hot_after: Some(0),
        ..JitOptions::default()
    }
}

#[test]
fn every_block_of_every_shipped_spec_agrees_bitwise_at_random_states() {
    let mut checked = 0;
    for path in shipped_specs().into_iter().filter(|p| small(p)) {
        let m = model(&path);
        let jit = TapeSystem::with_jit(&m, on_first_use()).unwrap();
        let interp = TapeSystem::with_backend(&m, Backend::Interpreter).unwrap();
        assert_eq!(jit.backend(), Backend::Jit, "{}", path.display());
        assert!(jit.evaluator().has_compiler() && !interp.evaluator().has_compiler());
        let (mut ws_j, mut ws_i) = (jit.evaluator().workspace(), interp.evaluator().workspace());
        let mut rng = Rng(7);
        for _ in 0..6 {
            let values: Vec<Vec<f64>> = GROUPS
                .iter()
                .map(|&g| (0..m.input_symbols(g).len()).map(|_| rng.next()).collect())
                .collect();
            let inputs = BlockInputs {
                config: &values[0],
                velocity: &values[1],
                integral: &values[2],
                params: &values[3],
                gains: &values[4],
                disturbance: &values[5],
                covector: &values[6],
                lyapunov: &values[7],
                sample_period: &values[8],
                actuators: &values[9],
                time: &values[10],
            };
            for kind in BlockKind::ALL {
                let Some(len) = jit.evaluator().output_len(kind) else {
                    continue;
                };
                let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
                let ra = jit.evaluator().eval(kind, &inputs, &mut ws_j, &mut a);
                let rb = interp.evaluator().eval(kind, &inputs, &mut ws_i, &mut b);
                assert_eq!(ra, rb, "{} {kind:?}: results", path.display());
                assert!(
                    jit.evaluator().compiled_blocks().contains(&kind),
                    "{} {kind:?}: not compiled on first use",
                    path.display()
                );
                assert!(
                    same(&a, &b),
                    "{} {kind:?}: jit {a:?} vs interpreter {b:?}",
                    path.display()
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "only {checked} block evaluations");
}

#[test]
fn non_finite_states_and_singular_matrices_give_the_interpreters_errors() {
    for spec in [
        "specs/unicycle.nhpid",
        "specs/spherical_robot.nhpid",
        "specs/segway.nhpid",
    ] {
        let m = model(&Path::new(ROOT).join(spec));
        let x0 = initial_state(m.system());
        let mut systems = [
            TapeSystem::with_jit(&m, on_first_use()).unwrap(),
            TapeSystem::with_backend(&m, Backend::Interpreter).unwrap(),
        ];
        let n = x0.v.len();
        let rhs = |s: &TapeSystem, q: &[f64], v: &[f64]| {
            let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
            s.rhs(q, v, &x0.z, &mut vd, &mut zd).map(|()| (vd, zd))
        };
        let mut nan_q = x0.q.clone();
        nan_q[0] = f64::NAN;
        let inf_v = vec![f64::INFINITY; n];
        let outcomes = |s: &TapeSystem| {
            [
                format!("{:?}", rhs(s, &nan_q, &x0.v)),
                format!("{:?}", rhs(s, &x0.q, &inf_v)),
                format!("{:?}", s.observe(&nan_q, &x0.v, &x0.z).map(|o| o.morse)),
            ]
        };
        let (a, b) = (outcomes(&systems[0]), outcomes(&systems[1]));
        assert_eq!(a, b, "{spec}");
        assert!(a.iter().all(|o| o.starts_with("Err")), "{spec}: {a:?}");
        // Zero inertia: the metric (and every KKT matrix built on it) is singular.
        let zero: Vec<String> = m.system().params.iter().map(|p| p.name.clone()).collect();
        for s in &mut systems {
            for name in &zero {
                let _ = s.set_param(name, 0.0);
            }
        }
        let (a, b) = (outcomes(&systems[0]), outcomes(&systems[1]));
        assert_eq!(a, b, "{spec} with zero parameters");
        assert_eq!(
            format!("{:?}", rhs(&systems[0], &x0.q, &x0.v)),
            format!("{:?}", rhs(&systems[1], &x0.q, &x0.v)),
            "{spec} with zero parameters"
        );
    }
}

fn scratch(name: &str) -> PathBuf {
    crate::support::scratch("jit_agreement", name)
}

fn nhpid(args: &[&str], no_jit_env: bool) -> std::process::Output {
    let mut c = crate::support::command(args);
    if no_jit_env {
        c.env("NHPID_NO_JIT", "1");
    } else {
        c.env_remove("NHPID_NO_JIT");
    }
    c.output().expect("nhpid runs")
}

#[test]
fn cli_outputs_on_shipped_specs_do_not_depend_on_the_back_end() {
    for spec in [
        "specs/unicycle.nhpid",
        "specs/spherical_robot.nhpid",
        "specs/segway.nhpid",
    ] {
        let stem = Path::new(spec)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .to_string();
        let mut csvs = Vec::new();
        for (tag, extra, env) in [
            ("jit", &[][..], false),
            ("flag", &["--no-jit"][..], false),
            ("env", &[][..], true),
        ] {
            let csv = scratch(&format!("{stem}_{tag}.csv"));
            let mut args = vec![
                "simulate",
                spec,
                "--t-end",
                "3",
                "--csv",
                csv.to_str().unwrap(),
            ];
            args.extend(extra);
            let o = nhpid(&args, env);
            assert!(
                o.status.success(),
                "{spec} {tag}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            csvs.push(std::fs::read_to_string(&csv).unwrap());
        }
        assert_eq!(csvs[0], csvs[1], "{spec}: --no-jit changed the trajectory");
        assert_eq!(
            csvs[0], csvs[2],
            "{spec}: NHPID_NO_JIT=1 changed the trajectory"
        );
    }
    let mut reports = Vec::new();
    for extra in [&[][..], &["--no-jit"][..]] {
        let json = scratch(&format!("sweep{}.json", extra.len()));
        let mut args = vec![
            "sweep",
            "specs/unicycle.nhpid",
            "--samples",
            "12",
            "--t-end",
            "5",
            "--threads",
            "2",
            "--json",
            json.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = nhpid(&args, false);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let results = v["results"].clone();
        assert!(results.as_array().is_some_and(|r| r.len() == 12), "{v}");
        reports.push(results);
    }
    assert_eq!(
        reports[0], reports[1],
        "sweep samples depend on the back end"
    );
}

#[test]
fn the_environment_variable_and_the_default() {
    assert_eq!(Backend::from_env_value(None), Backend::Jit);
    assert_eq!(Backend::from_env_value(Some("")), Backend::Jit);
    assert_eq!(Backend::from_env_value(Some("0")), Backend::Jit);
    assert_eq!(Backend::from_env_value(Some("1")), Backend::Interpreter);
    assert_eq!(Backend::from_env_value(Some("yes")), Backend::Interpreter);
}

/// A random state of `m`'s closed loop (`z` too) around its initial state.
fn random_state(m: &Model, rng: &mut Rng) -> nhpid_runtime::State {
    let mut x = initial_state(m.system());
    for a in x.q.iter_mut().chain(&mut x.v).chain(&mut x.z) {
        *a += 0.3 * rng.next();
    }
    x
}

/// Every output the system's methods give at `x`, as bits (errors as their text).
fn outcomes_at(s: &TapeSystem, x: &nhpid_runtime::State) -> Vec<String> {
    let n = x.v.len();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    let bits = |xs: &[f64]| xs.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
    let rhs = s
        .rhs_at(0.25, &x.q, &x.v, &x.z, &mut vd, &mut zd)
        .map(|()| (bits(&vd), bits(&zd)));
    let obs = s
        .observe(&x.q, &x.v, &x.z)
        .map(|o| (o.morse.to_bits(), bits(&o.control)));
    let pot = s.potential_energy(&x.q).map(f64::to_bits);
    vec![format!("{rhs:?}"), format!("{obs:?}"), format!("{pot:?}")]
}

#[test]
fn the_direct_native_path_agrees_bitwise_on_every_shipped_spec() {
    let mut direct = 0;
    for path in shipped_specs().into_iter().filter(|p| small(p)) {
        let m = model(&path);
        let jit = TapeSystem::with_jit(&m, on_first_use()).unwrap();
        let interp = TapeSystem::with_backend(&m, Backend::Interpreter).unwrap();
        let mut rng = Rng(11);
        for call in 0..5 {
            let x = random_state(&m, &mut rng);
            // The first call compiles through the evaluator; the later ones call the native
            // code directly.
            assert_eq!(
                outcomes_at(&jit, &x),
                outcomes_at(&interp, &x),
                "{} call {call}",
                path.display()
            );
        }
        let blocks = jit.direct_blocks();
        assert!(
            blocks.contains(&BlockKind::Observe) && blocks.contains(&BlockKind::Energy),
            "{}: direct {blocks:?}",
            path.display()
        );
        assert!(interp.direct_blocks().is_empty());
        direct += blocks.len();
    }
    assert!(direct > 20, "only {direct} direct blocks");
}

#[test]
fn a_block_not_yet_compiled_is_evaluated_through_the_interpreter() {
    let m = model(&Path::new(ROOT).join("specs/unicycle.nhpid"));
    let never = TapeSystem::with_jit(
        &m,
        JitOptions {
            hot_after: Some(u32::MAX),
            ..JitOptions::default()
        },
    )
    .unwrap();
    let interp = TapeSystem::with_backend(&m, Backend::Interpreter).unwrap();
    let mut rng = Rng(5);
    for _ in 0..4 {
        let x = random_state(&m, &mut rng);
        assert_eq!(outcomes_at(&never, &x), outcomes_at(&interp, &x));
    }
    assert!(never.direct_blocks().is_empty());
    assert!(never.evaluator().compiled_blocks().is_empty());
}

#[test]
fn wrong_input_lengths_give_the_interpreters_error_on_the_direct_path() {
    let m = model(&Path::new(ROOT).join("specs/spherical_robot.nhpid"));
    let jit = TapeSystem::with_jit(&m, on_first_use()).unwrap();
    let interp = TapeSystem::with_backend(&m, Backend::Interpreter).unwrap();
    let x = initial_state(m.system());
    let short = &x.q[..x.q.len() - 1];
    for kind in [BlockKind::Morse, BlockKind::Energy, BlockKind::Rhs] {
        let good = BlockInputs {
            config: &x.q,
            velocity: &x.v,
            integral: &x.z,
            ..Default::default()
        };
        let bad = BlockInputs {
            config: short,
            ..good
        };
        let bad_v = BlockInputs {
            velocity: &x.v[1..],
            ..good
        };
        for _ in 0..2 {
            // Once through the evaluator (compiling), once directly.
            assert_eq!(
                jit.eval_block(kind, good),
                interp.eval_block(kind, good),
                "{kind:?}"
            );
            assert_eq!(
                jit.eval_block(kind, bad),
                interp.eval_block(kind, bad),
                "{kind:?}"
            );
            assert_eq!(
                jit.eval_block(kind, bad_v),
                interp.eval_block(kind, bad_v),
                "{kind:?}"
            );
        }
        assert!(jit.eval_block(kind, bad).is_err(), "{kind:?}");
        assert!(jit.direct_blocks().contains(&kind), "{kind:?}");
    }
}
