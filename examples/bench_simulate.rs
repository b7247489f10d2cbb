//! Closed-loop throughput of the implementations of the same systems side by side: the
//! generated code (`examples/generated/`), the tapes compiled to native code at run time (the
//! CLI's default), the tape interpreter (`--no-jit`) and the hand-written reference systems.
//! Prints tables; not part of the test suite.
//!
//! ```text
//! cargo run --release --example bench_simulate                 # wall clock and callgrind
//! cargo run --release --example bench_simulate -- --markdown docs/perf/bench_simulate.md
//! cargo run --release --example bench_simulate -- --n12     # callgrind on N = 12 too (slow)
//! ```
//!
//! Instructions per rhs are callgrind's count for this program's `--rhs` mode at two pass
//! counts, differenced, so model building, start-up and the JIT's compile cancel; compile
//! instructions are the `--compile` mode's count compiling the blocks minus building the
//! evaluator alone. Without valgrind those columns say so.

// The generated code's tuple return types (`clippy::type_complexity`) are the emitter's to
// change (codegen/emit); allowed in this example, where the committed files are included.
#![allow(clippy::type_complexity)]

include!("generated/unicycle.rs");
include!("generated/spherical_robot.rs");
include!("generated/ntrailer_3.rs");

#[path = "bench_support/mod.rs"]
mod bench_support;

use bench_support::{Report, callgrind_instructions_in, callgrind_instructions_of, median};
use nhpid::interp::{Backend, JitOptions, TapeSystem, initial_state};
use nhpid::runtime::reference::{HandSphere, HandUnicycle};
use nhpid::runtime::{Method, SimOptions, State, System, simulate};
use nhpid_jit::Settings;
use nhpid_model::{BlockKind, Evaluator};
use std::time::Instant;

/// The benchmarked systems: name, spec, integrator of the steps/s column.
const SYSTEMS: [(&str, &str, Method); 4] = [
    ("unicycle", "specs/unicycle.nhpid", Method::Rk4),
    (
        "spherical robot",
        "specs/spherical_robot.nhpid",
        Method::Lie4,
    ),
    (
        "N = 3 trailer",
        "specs/ntrailer/ntrailer_3.nhpid",
        Method::Rk4,
    ),
    (
        "N = 12 trailer",
        "specs/ntrailer/ntrailer_12.nhpid",
        Method::Rk4,
    ),
];

const IMPLS: [&str; 4] = ["generated", "jit", "interpreter", "hand-written"];

fn spec_path(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn model(sys: usize) -> nhpid::load::Loaded {
    nhpid::load::model_from_path(spec_path(SYSTEMS[sys].1)).expect("spec")
}

/// The implementation `imp` of system `sys`, if there is one (no generated N = 12 file is
/// committed; hand-written references exist for the unicycle and the sphere).
fn system(sys: usize, imp: &str, loaded: &nhpid::load::Loaded) -> Option<Box<dyn System>> {
    let tape = |b| -> Box<dyn System> {
        let s = TapeSystem::with_backend(&loaded.model, b).expect("tapes");
        assert_eq!(s.backend(), b, "back end available");
        Box::new(s)
    };
    Some(match (sys, imp) {
        (_, "jit") => tape(Backend::Jit),
        (_, "interpreter") => tape(Backend::Interpreter),
        (0, "generated") => Box::new(unicycle::Unicycle::default()),
        (1, "generated") => Box::new(spherical_robot::SphericalRobot::default()),
        (2, "generated") => Box::new(ntrailer3::Ntrailer3::default()),
        (0, "hand-written") => Box::new(HandUnicycle::default()),
        (1, "hand-written") => Box::new(HandSphere::default()),
        _ => return None,
    })
}

/// A fixed batch of states along a cheap run of the closed loop.
fn states(sys: &dyn System, x0: &State) -> Vec<State> {
    let opts = SimOptions::new(2.0)
        .with_method(Method::Rk4)
        .with_dt(0.02)
        .with_samples(16);
    let traj = simulate(sys, x0, &opts).expect("run");
    traj.samples.into_iter().map(|s| s.state).collect()
}

fn passes(sys: &dyn System, batch: &[State], n: usize) {
    let dim = sys.layout().dim();
    let (mut vd, mut zd) = (vec![0.0; dim], vec![0.0; dim]);
    for _ in 0..n {
        for s in batch {
            sys.rhs(&s.q, &s.v, &s.z, &mut vd, &mut zd).expect("rhs");
        }
        std::hint::black_box(&vd);
    }
}

/// [`passes`], the loop callgrind counts (`--toggle-collect`): kept out of line so that it has a
/// name of its own.
#[inline(never)]
fn measured_passes(sys: &dyn System, batch: &[State], n: usize) {
    passes(sys, batch, n);
}

/// Steps per second of a fixed-step method over 10 s at `dt = 1e-3`, best of 3.
fn steps_per_second(sys: &dyn System, x0: &State, method: Method) -> f64 {
    let opts = SimOptions::new(10.0)
        .with_method(method)
        .with_dt(1e-3)
        .with_samples(11);
    (0..3)
        .map(|_| {
            let start = Instant::now();
            let run = simulate(sys, x0, &opts).expect("run");
            run.stats.steps as f64 / start.elapsed().as_secs_f64()
        })
        .fold(0.0, f64::max)
}

/// Instructions per rhs call: callgrind inside the measured loop at two pass counts,
/// differenced.
fn rhs_instructions(sys: usize, imp: &str, batch: usize) -> Option<f64> {
    let (small, large) = (4usize, 24usize);
    let count = |p: usize| {
        callgrind_instructions_in(
            "bench_simulate::measured_passes",
            &["--rhs".into(), sys.to_string(), imp.into(), p.to_string()],
        )
    };
    let (a, b) = (count(small)?, count(large)?);
    Some((b as f64 - a as f64) / ((large - small) * batch) as f64)
}

/// Whether callgrind runs on system `sys`: the N = 12 model takes minutes to build under
/// valgrind, so only with `--n12`.
fn callgrind_this(sys: usize) -> bool {
    sys < 3 || std::env::args().any(|a| a == "--n12")
}

fn fmt_opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map_or("—".to_string(), f)
}

/// The four Cranelift configurations the settings table compares, by name.
const SETTINGS: [(&str, Settings); 4] = [
    (
        "none, backtracking",
        Settings {
            optimise: false,
            single_pass_regalloc: false,
        },
    ),
    (
        "none, single_pass",
        Settings {
            optimise: false,
            single_pass_regalloc: true,
        },
    ),
    (
        "speed, backtracking",
        Settings {
            optimise: true,
            single_pass_regalloc: false,
        },
    ),
    (
        "speed, single_pass",
        Settings {
            optimise: true,
            single_pass_regalloc: true,
        },
    ),
];

fn settings_named(name: &str) -> Settings {
    SETTINGS
        .iter()
        .find(|(n, _)| n.replace(", ", "-") == name)
        .map_or(Settings::default(), |(_, s)| *s)
}

fn settings_name(s: Settings) -> String {
    SETTINGS
        .iter()
        .find(|(_, t)| *t == s)
        .map_or("?".to_string(), |(n, _)| n.to_string())
}

/// The blocks one closed-loop rhs evaluates (the rhs block, which inlines what it calls, or the
/// under-actuated loop's blocks): those a JIT compiling on first use has compiled after one rhs.
fn closed_loop_blocks(loaded: &nhpid::load::Loaded) -> Vec<BlockKind> {
    let s = TapeSystem::with_jit(
        &loaded.model,
        JitOptions {
            hot_after: Some(0),
            ..JitOptions::default()
        },
    )
    .expect("tapes");
    let x = initial_state(loaded.model.system());
    let n = x.v.len();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    s.rhs(&x.q, &x.v, &x.z, &mut vd, &mut zd).expect("rhs");
    s.evaluator().compiled_blocks()
}

/// The largest number of interpreted evaluations before the JIT compiles a block of the
/// closed loop.
fn hot_after_max(loaded: &nhpid::load::Loaded) -> u32 {
    let s = TapeSystem::with_backend(&loaded.model, Backend::Jit).expect("tapes");
    closed_loop_blocks(loaded)
        .iter()
        .filter_map(|&k| s.evaluator().hot_after(k))
        .max()
        .unwrap_or(0)
}

/// Wall time of compiling `blocks` with `settings`, one module per block as the JIT does.
#[inline(never)]
fn compile_ms(eval: &Evaluator, blocks: &[BlockKind], settings: Settings) -> f64 {
    let t = Instant::now();
    let compiler = nhpid_jit::Compiler::new(settings).expect("host supported");
    for &k in blocks {
        if let Some(view) = eval.block_view(k) {
            std::hint::black_box(compiler.compile_block(&view).expect("compiles"));
        }
    }
    t.elapsed().as_secs_f64() * 1e3
}

/// Callgrind's count inside [`compile_ms`] compiling `scope` (`loop`, `all`) minus setting up
/// the code generator alone.
fn compile_instructions(sys: usize, scope: &str, settings: Settings) -> Option<f64> {
    let name = settings_name(settings).replace(", ", "-");
    let count = |sc: &str| {
        callgrind_instructions_in(
            "bench_simulate::compile_ms",
            &["--compile".into(), sys.to_string(), sc.into(), name.clone()],
        )
    };
    Some(count(scope)? as f64 - count("none")? as f64)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(at) = args.iter().position(|a| a == "--rhs") {
        let sys: usize = args[at + 1].parse().expect("system index");
        let n: usize = args[at + 3].parse().expect("pass count");
        let loaded = model(sys);
        let s = system(sys, &args[at + 2], &loaded).expect("implementation");
        let batch = states(s.as_ref(), &initial_state(loaded.model.system()));
        // Past the JIT's thresholds first, so that both counts include the compile.
        let warm = hot_after_max(&loaded);
        passes(s.as_ref(), &batch, 1 + warm as usize / batch.len());
        measured_passes(s.as_ref(), &batch, n);
        return;
    }
    if let Some(at) = args.iter().position(|a| a == "--compile") {
        let sys: usize = args[at + 1].parse().expect("system index");
        let loaded = model(sys);
        let eval = Evaluator::new(&loaded.model).expect("tapes");
        // Every scope finds the closed loop's blocks, so that their finding cancels.
        let closed_loop = closed_loop_blocks(&loaded);
        let blocks = match args[at + 2].as_str() {
            "loop" => closed_loop,
            "all" => BlockKind::ALL.to_vec(),
            _ => Vec::new(),
        };
        std::hint::black_box(compile_ms(&eval, &blocks, settings_named(&args[at + 3])));
        return;
    }
    let mut report = Report::new(
        "Closed-loop rhs: generated code, JIT, interpreter",
        &format!(
            "`cargo run --release --example bench_simulate -- {}--markdown docs/perf/bench_simulate.md`. {}",
            if callgrind_this(3) { "--n12 " } else { "" },
            "ns per closed-loop rhs: median over 15 interleaved rounds (each round times every \
         implementation once over a fixed batch of states along a run); instructions per rhs: \
         callgrind inside the measured loop only (`--toggle-collect`; the model's build varies from run to run), the difference of 24 and 4 passes over the batch after a warm-up past the JIT's threshold (N = 12 only with `--n12`); steps/s: best of 3 runs of \
         10 s at dt = 1e-3 (rk4, lie4 on the sphere). The JIT compiles each block on its own when it becomes hot; \
         the compile tables below time that per block. Once the closed loop's rhs block is compiled, `TapeSystem::rhs` \
         calls its native code directly with the state's slices (no evaluator, counter or copy in between)."
        ),
    );
    report.line(
        "| system | implementation | rhs ns/call | instructions/rhs | vs generated | steps/s |",
    );
    report.line("|---|---|---:|---:|---:|---:|");
    // Per system: ns an rhs costs the interpreter more than the JIT (the rent-or-buy figure).
    let mut interp_saving = Vec::new();
    // Per system: (instructions, median ns) of generated, JIT, interpreter.
    let mut summary: Vec<[(Option<f64>, Option<f64>); 3]> = Vec::new();
    for (si, &(name, _, method)) in SYSTEMS.iter().enumerate() {
        let loaded = model(si);
        let x0 = initial_state(loaded.model.system());
        let impls: Vec<(&str, Box<dyn System>)> = IMPLS
            .iter()
            .filter_map(|&i| system(si, i, &loaded).map(|s| (i, s)))
            .collect();
        let batch = states(impls[0].1.as_ref(), &x0);
        let mut ns: Vec<Vec<f64>> = vec![Vec::new(); impls.len()];
        for _ in 0..15 {
            for (k, (_, s)) in impls.iter().enumerate() {
                let reps = if si == 3 { 20 } else { 200 };
                let t = Instant::now();
                passes(s.as_ref(), &batch, reps);
                ns[k].push(t.elapsed().as_secs_f64() * 1e9 / (reps * batch.len()) as f64);
            }
        }
        let instr: Vec<Option<f64>> = impls
            .iter()
            .map(|(i, _)| {
                (callgrind_this(si) && *i != "hand-written")
                    .then(|| rhs_instructions(si, i, batch.len()))
                    .flatten()
            })
            .collect();
        let generated = impls
            .iter()
            .position(|(i, _)| *i == "generated")
            .and_then(|k| instr[k]);
        let med = |imp: &str| {
            impls
                .iter()
                .position(|(i, _)| *i == imp)
                .map(|k| median(ns[k].clone()))
        };
        interp_saving.push(med("interpreter").zip(med("jit")).map(|(i, j)| i - j));
        summary.push(["generated", "jit", "interpreter"].map(|imp| {
            let k = impls.iter().position(|(i, _)| *i == imp);
            (k.and_then(|k| instr[k]), med(imp))
        }));
        for (k, (imp, s)) in impls.iter().enumerate() {
            let sps = steps_per_second(s.as_ref(), &x0, method);
            let ratio = match (instr[k], generated) {
                (Some(a), Some(g)) => format!("{:.2}×", a / g),
                _ => "—".to_string(),
            };
            report.line(&format!(
                "| {name} | {imp} | {:.1} | {} | {ratio} | {sps:.3e} ({}) |",
                median(ns[k].clone()),
                fmt_opt(instr[k], |x| format!("{x:.0}")),
                method.name()
            ));
        }
    }
    report.line("");
    summary_table(&mut report, &summary);
    report.line("");
    compile_tables(&mut report, &interp_saving);
    report.line("");
    startup(&mut report);
    report.finish();
}

/// Generated code, JIT and interpreter side by side: callgrind instructions per closed-loop rhs
/// and their ratios to the generated code's, next to the wall-clock medians.
fn summary_table(report: &mut Report, summary: &[[(Option<f64>, Option<f64>); 3]]) {
    report.line(
        "Per closed-loop rhs, side by side: instructions (callgrind, as above) and ns (median of \
         the interleaved rounds above). No generated file for N = 12 is committed (it is 0.9 MB \
         of Rust), so its ratio has no denominator.",
    );
    report.line("");
    report.line(
        "| system | generated instructions | JIT instructions | interpreter instructions | JIT ÷ generated | interpreter ÷ generated | generated ns | JIT ns | interpreter ns |",
    );
    report.line("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (&(name, ..), row) in SYSTEMS.iter().zip(summary) {
        let [(gi, gn), (ji, jn), (ii, inn)] = *row;
        let count = |x: Option<f64>| fmt_opt(x, |v| format!("{v:.0}"));
        let ns = |x: Option<f64>| fmt_opt(x, |v| format!("{v:.1}"));
        let ratio = |a: Option<f64>| fmt_opt(a.zip(gi).map(|(a, g)| a / g), |r| format!("{r:.2}×"));
        report.line(&format!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} |",
            count(gi),
            count(ji),
            count(ii),
            ratio(ji),
            ratio(ii),
            ns(gn),
            ns(jn),
            ns(inn)
        ));
    }
}

/// What compiling costs: the closed loop's blocks and every block, wall and callgrind, with the
/// default settings, and how many interpreted rhs calls that pays for; then the four Cranelift
/// configurations side by side (compile of the closed loop, rhs time).
fn compile_tables(report: &mut Report, interp_saving: &[Option<f64>]) {
    report.line(&format!(
        "JIT compile, default settings ({}; each block compiles after the interpreted evaluations \
         its size in operations predicts to repay the compile, `nhpid_jit::hot_after`): median of 3, one module per block. \
         Break-even: closed-loop compile ÷ (interpreter − JIT ns per rhs), measured; threshold: the closed loop's blocks' predicted counts.",
        settings_name(Settings::default())
    ));
    report.line("");
    report.line(
        "| system | closed-loop blocks | operations | compile ms | compile instructions | every block: ms | instructions | break-even rhs calls | threshold |",
    );
    report.line("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for (si, &(name, ..)) in SYSTEMS.iter().enumerate() {
        let loaded = model(si);
        let eval = Evaluator::new(&loaded.model).expect("tapes");
        let blocks = closed_loop_blocks(&loaded);
        let timed = |bs: &[BlockKind]| {
            median(
                (0..3)
                    .map(|_| compile_ms(&eval, bs, Settings::default()))
                    .collect(),
            )
        };
        let (ms_loop, ms_all) = (timed(&blocks), timed(&BlockKind::ALL));
        let instr = |scope: &str| {
            // Every block of N = 12 compiles for 20 s; under valgrind that is most of an hour.
            if callgrind_this(si) && (si < 3 || scope == "loop") {
                fmt_opt(compile_instructions(si, scope, Settings::default()), |x| {
                    format!("{x:.3e}")
                })
            } else if callgrind_this(si) {
                "— (not run under valgrind)".to_string()
            } else {
                "— (`--n12`)".to_string()
            }
        };
        let names: Vec<&str> = blocks.iter().map(|b| b.name()).collect();
        let views: Vec<_> = blocks.iter().filter_map(|&k| eval.block_view(k)).collect();
        let ops: Vec<String> = views
            .iter()
            .map(|v| nhpid_jit::block_ops(v).to_string())
            .collect();
        let thresholds: Vec<String> = views
            .iter()
            .map(|v| nhpid_jit::hot_after(v).to_string())
            .collect();
        report.line(&format!(
            "| {name} | {} | {} | {ms_loop:.2} | {} | {ms_all:.2} | {} | {} | {} |",
            names.join(", "),
            ops.join(", "),
            instr("loop"),
            instr("all"),
            fmt_opt(interp_saving[si], |d| format!("{:.0}", ms_loop * 1e6 / d)),
            thresholds.join(", "),
        ));
    }
    report.line("");
    report.line(
        "Cranelift settings (opt_level, regalloc_algorithm): closed-loop compile ms (median of 3) \
         and JIT ns per rhs (median of 7 interleaved rounds).",
    );
    report.line("");
    report.line("| system | settings | closed-loop compile ms | rhs ns/call |");
    report.line("|---|---|---:|---:|");
    for (si, &(name, ..)) in SYSTEMS.iter().enumerate() {
        let loaded = model(si);
        let eval = Evaluator::new(&loaded.model).expect("tapes");
        let blocks = closed_loop_blocks(&loaded);
        let systems: Vec<TapeSystem> = SETTINGS
            .iter()
            .map(|(_, s)| {
                TapeSystem::with_jit(
                    &loaded.model,
                    JitOptions {
                        settings: *s,
                        hot_after: Some(0),
                    },
                )
                .expect("tapes")
            })
            .collect();
        let batch = states(&systems[0], &initial_state(loaded.model.system()));
        let reps = if si == 3 { 10 } else { 100 };
        let mut ns: Vec<Vec<f64>> = vec![Vec::new(); SETTINGS.len()];
        for _ in 0..7 {
            for (k, s) in systems.iter().enumerate() {
                let t = Instant::now();
                passes(s, &batch, reps);
                ns[k].push(t.elapsed().as_secs_f64() * 1e9 / (reps * batch.len()) as f64);
            }
        }
        for (k, (sname, settings)) in SETTINGS.iter().enumerate() {
            let ms = median(
                (0..3)
                    .map(|_| compile_ms(&eval, &blocks, *settings))
                    .collect(),
            );
            report.line(&format!(
                "| {name} | {sname} | {ms:.2} | {:.1} |",
                median(ns[k].clone())
            ));
        }
    }
}

/// Wall time of `nhpid simulate specs/unicycle.nhpid --t-end 1` through the CLI, with and
/// without the JIT: median of 9 interleaved runs (start-up, model, compile, 1 s of dopri5).
fn startup(report: &mut Report) {
    let exe = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release/nhpid");
    if !exe.exists() {
        report.line("CLI start-up: `target/release/nhpid` not built (`cargo build --release`).");
        return;
    }
    let spec = spec_path("specs/unicycle.nhpid");
    let run = |extra: &[&str]| {
        let t = Instant::now();
        let out = std::process::Command::new(&exe)
            .args(["simulate", &spec, "--t-end", "1"])
            .args(extra)
            .output()
            .expect("run nhpid");
        assert!(out.status.success(), "nhpid simulate failed");
        t.elapsed().as_secs_f64() * 1e3
    };
    let (mut jit, mut interp) = (Vec::new(), Vec::new());
    for _ in 0..9 {
        jit.push(run(&[]));
        interp.push(run(&["--no-jit"]));
    }
    let instr = |extra: &[&str]| {
        let mut args: Vec<String> = ["simulate", &spec, "--t-end", "1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        args.extend(extra.iter().map(|s| s.to_string()));
        fmt_opt(
            callgrind_instructions_of(&exe, &args).map(|x| x as f64),
            |x| format!("{x:.3e} instructions"),
        )
    };
    report.line(&format!(
        "CLI start-up, `nhpid simulate specs/unicycle.nhpid --t-end 1` (median of 9 interleaved runs; callgrind): \
         JIT {:.1} ms, {}; interpreter (`--no-jit`) {:.1} ms, {}.",
        median(jit),
        instr(&[]),
        median(interp),
        instr(&["--no-jit"])
    ));
}
