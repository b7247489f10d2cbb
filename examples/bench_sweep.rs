//! Sweep throughput (samples per second) of the same sweeps through the generated code
//! (`examples/generated/`), the tapes compiled at run time (the CLI's default) and the tape
//! interpreter (`--no-jit`), on the unicycle and the spherical robot; then the CLI itself,
//! `nhpid sweep specs/spherical_robot.nhpid --samples 1000`, with and without `--no-jit`, and
//! whether the two give the same samples. Prints figures; not part of CI.
//!
//! ```text
//! cargo run --release --example bench_sweep                       # 2 000 unicycle samples
//! cargo run --release --example bench_sweep -- 500                # fewer
//! cargo run --release --example bench_sweep -- --markdown docs/perf/bench_sweep.md
//! ```

// The generated code's tuple return types (`clippy::type_complexity`) are the emitter's to
// change (codegen/emit); allowed in this example, where the committed files are included.
#![allow(clippy::type_complexity)]

include!("generated/unicycle.rs");
include!("generated/spherical_robot.rs");

#[path = "bench_support/mod.rs"]
mod bench_support;

use bench_support::{Report, median};
use nhpid::analysis::sweep::{SweepOptions, SweepReport, sweep, sweep_with};
use nhpid::analysis::{Domain, Probe};
use nhpid::interp::{Backend, TapeSystem};
use nhpid::runtime::System;
use std::time::Instant;

fn load(rel: &str) -> (nhpid::load::Loaded, String) {
    let path = format!("{}/specs/{rel}", env!("CARGO_MANIFEST_DIR"));
    let loaded = nhpid::load::model_from_path(&path).expect("spec loads");
    let src = loaded.source.clone();
    (loaded, src)
}

fn probe(loaded: &nhpid::load::Loaded, backend: Backend) -> Probe {
    let sys = TapeSystem::with_backend(&loaded.model, backend).expect("tapes");
    assert_eq!(sys.backend(), backend, "back end available");
    Probe::from_model_system(&loaded.model, sys)
}

fn outcome(r: &SweepReport) -> String {
    let s = &r.summary;
    format!(
        "converged {}, not {}, failed {}",
        s.converged, s.not_converged, s.failed
    )
}

/// One system's three sweeps, interleaved over `rounds` rounds; samples/s medians.
fn compare<G: System + Clone + Send + Sync + 'static>(
    report: &mut Report,
    name: &str,
    rel: &str,
    generated: G,
    samples: usize,
    rounds: usize,
) {
    let (loaded, src) = load(rel);
    let jit = probe(&loaded, Backend::Jit);
    let interp = probe(&loaded, Backend::Interpreter);
    let opts = SweepOptions::new(Domain::default_for(jit.system().layout()), samples);
    let mut rates: [Vec<f64>; 3] = Default::default();
    let mut outcomes: [String; 3] = Default::default();
    for _ in 0..rounds {
        let t = Instant::now();
        let r = sweep_with(
            generated.clone(),
            jit.clone(),
            name,
            &src,
            &opts,
            None,
            None,
        )
        .expect("sweep");
        rates[0].push(samples as f64 / t.elapsed().as_secs_f64());
        outcomes[0] = outcome(&r);
        for (k, p) in [(1, &jit), (2, &interp)] {
            let t = Instant::now();
            let r = sweep(p.clone(), name, &src, &opts, None, None).expect("sweep");
            rates[k].push(samples as f64 / t.elapsed().as_secs_f64());
            outcomes[k] = outcome(&r);
        }
    }
    let g = median(rates[0].clone());
    for (k, imp) in ["generated", "jit", "interpreter"].iter().enumerate() {
        let r = median(rates[k].clone());
        report.line(&format!(
            "| {name} | {imp} | {samples} | {r:.0} | {:.2}× | {} |",
            r / g,
            outcomes[k]
        ));
    }
}

/// `nhpid sweep specs/spherical_robot.nhpid --samples 1000 --json F` with and without `--no-jit`:
/// wall-clock medians of 3 interleaved runs, and whether the samples are identical.
fn cli(report: &mut Report) {
    let root = env!("CARGO_MANIFEST_DIR");
    let exe = std::path::Path::new(root).join("target/release/nhpid");
    if !exe.exists() {
        report.line("CLI sweep: `target/release/nhpid` not built (`cargo build --release`).");
        return;
    }
    let dir = std::env::temp_dir();
    let run = |extra: &[&str], tag: &str| {
        let json = dir.join(format!("bench_sweep_{tag}.json"));
        let t = Instant::now();
        let out = std::process::Command::new(&exe)
            .current_dir(root)
            .args(["sweep", "specs/spherical_robot.nhpid", "--samples", "1000"])
            .arg("--json")
            .arg(&json)
            .args(extra)
            .output()
            .expect("run nhpid");
        assert!(out.status.success(), "nhpid sweep failed");
        let secs = t.elapsed().as_secs_f64();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("json");
        let results = v["results"].clone();
        assert!(
            results.as_array().is_some_and(|r| r.len() == 1000),
            "1000 results"
        );
        (secs, results)
    };
    let (mut jit, mut interp) = (Vec::new(), Vec::new());
    let mut same = true;
    for _ in 0..3 {
        let (a, sa) = run(&[], "jit");
        let (b, sb) = run(&["--no-jit"], "interp");
        same &= sa == sb;
        jit.push(a);
        interp.push(b);
    }
    let (j, i) = (median(jit), median(interp));
    report.line(&format!(
        "`nhpid sweep specs/spherical_robot.nhpid --samples 1000` (median of 3 interleaved runs): \
         JIT {j:.2} s, `--no-jit` {i:.2} s, speed-up {:.2}×; samples identical: {same}.",
        i / j
    ));
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2000);
    let mut report = Report::new(
        "Sweep throughput: generated code, JIT, interpreter",
        &format!(
            "`cargo run --release --example bench_sweep -- --markdown docs/perf/bench_sweep.md`. \
             The same sweep (default options: t_end = 20 s, dopri5 rtol 1e-6 on the unicycle, \
             lie4 dt 1e-2 on the sphere) through each implementation on {} threads, the three \
             interleaved in each of 3 rounds; samples/s is the median round.",
            rayon::current_num_threads()
        ),
    );
    report.line("| system | implementation | samples | samples/s | vs generated | outcome |");
    report.line("|---|---|---:|---:|---:|---|");
    compare(
        &mut report,
        "unicycle",
        "unicycle.nhpid",
        unicycle::Unicycle::default(),
        n,
        3,
    );
    compare(
        &mut report,
        "spherical_robot",
        "spherical_robot.nhpid",
        spherical_robot::SphericalRobot::default(),
        (n / 10).max(50),
        3,
    );
    report.line("");
    cli(&mut report);
    report.finish();
}
