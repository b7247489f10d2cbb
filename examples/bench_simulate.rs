//! Closed-loop throughput of the three implementations of the same systems: the generated code
//! (`examples/generated/`), the tape-backed interpreter (`nhpid simulate`) and the hand-written
//! reference systems. Prints a table; not part of the test suite.
//!
//! `cargo run --release --example bench_simulate`

include!("generated/unicycle.rs");
include!("generated/spherical_robot.rs");

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::reference::{HandSphere, HandUnicycle};
use nhpid::runtime::{Method, SimOptions, State, System, simulate};
use std::time::Instant;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// Median ns per right-hand-side call over a fixed batch of states along a run.
fn rhs_ns(sys: &dyn System, x0: &State) -> f64 {
    let traj = simulate(sys, x0, &SimOptions::new(5.0).with_samples(64)).expect("run");
    let n = sys.layout().dim();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    let mut samples = Vec::new();
    for _ in 0..15 {
        let reps = 2000;
        let t = Instant::now();
        for _ in 0..reps {
            for s in &traj.samples {
                sys.rhs(&s.state.q, &s.state.v, &s.state.z, &mut vd, &mut zd)
                    .expect("rhs");
            }
        }
        samples.push(t.elapsed().as_secs_f64() * 1e9 / (reps * traj.samples.len()) as f64);
        std::hint::black_box(&vd);
    }
    median(samples)
}

/// Steps per second of a fixed-step method over `t` seconds at `dt = 1e-3`, best of 5.
fn steps_per_second(sys: &dyn System, x0: &State, method: Method, t: f64) -> f64 {
    let opts = SimOptions::new(t)
        .with_method(method)
        .with_dt(1e-3)
        .with_samples(11);
    (0..5)
        .map(|_| {
            let start = Instant::now();
            let run = simulate(sys, x0, &opts).expect("run");
            run.stats.steps as f64 / start.elapsed().as_secs_f64()
        })
        .fold(0.0, f64::max)
}

fn load(path: &str) -> (TapeSystem, State) {
    let loaded = nhpid::load::model_from_path(path).expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

fn main() {
    let (tape_u, x0u) = load("specs/unicycle.nhpid");
    let (tape_s, x0s) = load("specs/spherical_robot.nhpid");
    let gen_u = unicycle::Unicycle::default();
    let gen_s = spherical_robot::SphericalRobot::default();
    let hand_u = HandUnicycle::default();
    let hand_s = HandSphere::default();
    let rows: [(&str, &str, &dyn System, &State, Method); 6] = [
        ("unicycle", "generated", &gen_u, &x0u, Method::Rk4),
        ("unicycle", "tape", &tape_u, &x0u, Method::Rk4),
        ("unicycle", "hand-written", &hand_u, &x0u, Method::Rk4),
        ("spherical robot", "generated", &gen_s, &x0s, Method::Lie4),
        ("spherical robot", "tape", &tape_s, &x0s, Method::Lie4),
        (
            "spherical robot",
            "hand-written",
            &hand_s,
            &x0s,
            Method::Lie4,
        ),
    ];
    println!(
        "| system | implementation | rhs ns/call | steps/s ({}) |",
        "rk4 / lie4, dt = 1e-3"
    );
    println!("|---|---|---|---|");
    for (name, kind, sys, x0, method) in rows {
        let ns = rhs_ns(sys, x0);
        let sps = steps_per_second(sys, x0, method, 10.0);
        println!(
            "| {name} | {kind} | {ns:.1} | {sps:.3e} ({}) |",
            method.name()
        );
    }
    println!();
    for (kind, sys) in [
        ("generated", &gen_u as &dyn System),
        ("tape", &tape_u),
        ("hand-written", &hand_u),
    ] {
        let walls: Vec<f64> = (0..9)
            .map(|_| {
                let t = Instant::now();
                simulate(sys, &x0u, &SimOptions::new(30.0)).expect("run");
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        println!(
            "30 s unicycle run, default tolerance (dopri5, rtol 1e-10), {kind}: {:.3} ms median",
            median(walls)
        );
    }
}
