//! Sweep throughput (samples per second): the unicycle through its generated code
//! (`examples/generated/unicycle.rs`) and tape-backed, the spherical robot tape-backed and
//! generated. Prints figures; not part of CI.
//!
//! ```text
//! cargo run --release --example bench_sweep            # 100 000 generated unicycle samples
//! cargo run --release --example bench_sweep -- 20000   # fewer
//! ```

include!("generated/unicycle.rs");
include!("generated/spherical_robot.rs");

use nhpid::analysis::sweep::{SweepOptions, SweepReport, sweep, sweep_with};
use nhpid::analysis::{Domain, Probe};
use nhpid::runtime::System;
use std::time::Instant;

fn load(rel: &str) -> (Probe, String) {
    let path = format!("{}/specs/{rel}", env!("CARGO_MANIFEST_DIR"));
    let loaded = nhpid::load::model_from_path(&path).expect("spec loads");
    (Probe::new(&loaded.model).expect("tapes"), loaded.source)
}

fn line(what: &str, r: &SweepReport, secs: f64) {
    let s = &r.summary;
    println!(
        "{what:<38} {:>7} samples in {:>7.2} s: {:>9.0} samples/s  (converged {}, not {}, failed {}, W monotone {})",
        s.total,
        secs,
        s.total as f64 / secs,
        s.converged,
        s.not_converged,
        s.failed,
        s.w_monotone
    );
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    println!(
        "sweep throughput on {} threads, t_end = 20 s, default sweep options (dopri5 rtol 1e-6 / lie4 dt 1e-2)",
        rayon::current_num_threads()
    );

    let (probe, src) = load("unicycle.nhpid");
    let opts = SweepOptions::new(Domain::default_for(probe.system().layout()), n);
    let t = Instant::now();
    let r = sweep_with(
        unicycle::Unicycle::default(),
        probe.clone(),
        "unicycle",
        &src,
        &opts,
        None,
        None,
    )
    .expect("sweep");
    line("unicycle, generated code", &r, t.elapsed().as_secs_f64());

    let m = (n / 20).max(100);
    let opts_m = SweepOptions {
        samples: m,
        ..opts.clone()
    };
    let t = Instant::now();
    let r = sweep(probe.clone(), "unicycle", &src, &opts_m, None, None).expect("sweep");
    line("unicycle, tape-backed (CLI)", &r, t.elapsed().as_secs_f64());

    let (probe, src) = load("spherical_robot.nhpid");
    let k = (n / 100).max(50);
    let opts = SweepOptions::new(Domain::default_for(probe.system().layout()), k);
    let t = Instant::now();
    let r = sweep_with(
        spherical_robot::SphericalRobot::default(),
        probe.clone(),
        "spherical_robot",
        &src,
        &opts,
        None,
        None,
    )
    .expect("sweep");
    line(
        "spherical robot, generated code",
        &r,
        t.elapsed().as_secs_f64(),
    );
    let t = Instant::now();
    let r = sweep(probe, "spherical_robot", &src, &opts, None, None).expect("sweep");
    line(
        "spherical robot, tape-backed (CLI)",
        &r,
        t.elapsed().as_secs_f64(),
    );
}
