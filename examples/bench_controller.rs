//! Cost of one `Controller::update` of the standalone controllers (unicycle, spherical robot,
//! N-trailer N = 3; f64 and f32), next to the simulation module's closed-loop right-hand side.
//! Prints tables; not part of the test suite.
//!
//! `cargo run --release --example bench_controller` — wall clock: median ns per call over
//! interleaved rounds (every case once per round, 64 fixed states each).
//!
//! `cargo run --release --example bench_controller -- --callgrind` — instructions per call:
//! runs itself under `valgrind --tool=callgrind` with `--count CASE K` for two call counts and
//! prints the difference divided by the extra calls (set-up and exit cancel out), so the figure
//! is repeatable whatever the machine's load.
//!
//! `cargo run --release --example bench_controller -- --markdown docs/perf/bench_controller.md`
//! — both tables, written as that page (method, machine, date).

mod sim {
    // The generated code's tuple return types (`clippy::type_complexity`) are the emitter's to
    // change (codegen/emit), and each file's `pub mod unicycle` sits in a `mod unicycle` here.
    #![allow(dead_code, clippy::type_complexity, clippy::module_inception)]
    pub mod unicycle {
        include!("generated/unicycle.rs");
    }
    pub mod sphere {
        include!("generated/spherical_robot.rs");
    }
    pub mod trailer3 {
        include!("generated/ntrailer_3.rs");
    }
}
mod ctl {
    pub mod unicycle {
        nhpid::controller!("specs/unicycle.nhpid");
    }
    pub mod unicycle_f32 {
        nhpid::controller!("specs/unicycle.nhpid", float = f32);
    }
    pub mod sphere {
        nhpid::controller!("specs/spherical_robot.nhpid");
    }
    pub mod sphere_f32 {
        nhpid::controller!("specs/spherical_robot.nhpid", float = f32);
    }
    pub mod trailer3 {
        nhpid::controller!("specs/ntrailer/ntrailer_3.nhpid");
    }
    pub mod trailer3_f32 {
        nhpid::controller!("specs/ntrailer/ntrailer_3.nhpid", float = f32);
    }
}

use nhpid::runtime::System;
use std::hint::black_box;
use std::time::Instant;

const STATES: usize = 64;

/// Fixed pseudo-random numbers in [−1, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Admissible states `(q, v)` of a system: configurations from `config`, velocities projected
/// onto D by the simulation module's `P_D`.
fn states<S: System, const CL: usize, const N: usize>(
    sys: &S,
    config: impl Fn(&mut Lcg) -> [f64; CL],
    p_d: impl Fn(&S, &[f64; CL]) -> [[f64; N]; N],
) -> Vec<([f64; CL], [f64; N])> {
    let mut rng = Lcg(42);
    (0..STATES)
        .map(|_| {
            let q = config(&mut rng);
            let p = p_d(sys, &q);
            let raw: Vec<f64> = (0..N).map(|_| rng.next()).collect();
            let v = std::array::from_fn(|i| (0..N).map(|j| p[i][j] * raw[j]).sum());
            (q, v)
        })
        .collect()
}

fn rows<const N: usize>(m: nhpid::runtime::nalgebra::SMatrix<f64, N, N>) -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn sphere_config(r: &mut Lcg) -> [f64; 11] {
    let rot = nhpid::runtime::so3::rotvec(r.next(), r.next(), r.next());
    let mut q = [0.0; 11];
    nhpid::runtime::so3::write_row_major(&rot, &mut q[..9]);
    q[9] = r.next();
    q[10] = r.next();
    q
}

/// One benchmark case: a closure running `calls` calls over the case's fixed states.
struct Case {
    name: &'static str,
    run: Box<dyn Fn(usize)>,
}

macro_rules! controller_case {
    ($name:literal, $ty:ty, $float:ty, $states:expr) => {{
        let states: Vec<_> = $states
            .iter()
            .map(|(q, v)| (q.map(|x| x as $float), v.map(|x| x as $float)))
            .collect();
        Case {
            name: $name,
            run: Box::new(move |calls| {
                let mut c = <$ty>::default();
                for k in 0..calls {
                    let (q, v) = &states[k % STATES];
                    if k % STATES == 0 && std::env::var("BENCH_RESET").is_ok() {
                        c.reset();
                    }
                    match c.update(black_box(q), black_box(v), 0.01) {
                        Ok(out) => {
                            black_box(out);
                        }
                        Err(e) => {
                            if std::env::var("BENCH_DEBUG").is_ok() {
                                eprintln!("{e}");
                            }
                            c.reset()
                        }
                    }
                }
            }),
        }
    }};
}

macro_rules! rhs_case {
    ($name:literal, $sys:expr, $states:expr) => {{
        let states = $states.clone();
        Case {
            name: $name,
            run: Box::new(move |calls| {
                let sys = $sys;
                let n = states[0].1.len();
                let (mut vd, mut zd) = ([0.0; 16], [0.0; 16]);
                for k in 0..calls {
                    let (q, v) = &states[k % STATES];
                    let z = [0.0; 16];
                    let _ = System::rhs(
                        &sys,
                        black_box(&q[..]),
                        black_box(&v[..]),
                        &z[..n],
                        &mut vd[..n],
                        &mut zd[..n],
                    );
                    black_box((&vd, &zd));
                }
            }),
        }
    }};
}

fn cases() -> Vec<Case> {
    let uni_sys = sim::unicycle::Unicycle::default();
    let uni = states(
        &uni_sys,
        |r| [r.next(), r.next(), 2.0 * r.next()],
        |s, q| rows(s.projections(q).0),
    );
    let ball_sys = sim::sphere::SphericalRobot::default();
    let ball = states(&ball_sys, sphere_config, |s, q| {
        rows(s.projections(q).expect("projections").0)
    });
    let tr_sys = sim::trailer3::Ntrailer3::default();
    let tr = states(
        &tr_sys,
        |r| std::array::from_fn(|_| r.next()),
        |s, q| rows(s.projections(q).expect("projections").0),
    );
    vec![
        controller_case!(
            "unicycle update f64",
            ctl::unicycle::UnicycleController,
            f64,
            uni
        ),
        controller_case!(
            "unicycle update f32",
            ctl::unicycle_f32::UnicycleController,
            f32,
            uni
        ),
        rhs_case!(
            "unicycle rhs (simulation)",
            sim::unicycle::Unicycle::default(),
            uni
        ),
        controller_case!(
            "spherical_robot update f64",
            ctl::sphere::SphericalRobotController,
            f64,
            ball
        ),
        controller_case!(
            "spherical_robot update f32",
            ctl::sphere_f32::SphericalRobotController,
            f32,
            ball
        ),
        rhs_case!(
            "spherical_robot rhs (simulation)",
            sim::sphere::SphericalRobot::default(),
            ball
        ),
        controller_case!(
            "ntrailer_3 update f64",
            ctl::trailer3::Ntrailer3Controller,
            f64,
            tr
        ),
        controller_case!(
            "ntrailer_3 update f32",
            ctl::trailer3_f32::Ntrailer3Controller,
            f32,
            tr
        ),
        rhs_case!(
            "ntrailer_3 rhs (simulation)",
            sim::trailer3::Ntrailer3::default(),
            tr
        ),
    ]
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn wall_clock(cases: &[Case]) -> String {
    let calls = 64 * 500;
    let mut times = vec![Vec::new(); cases.len()];
    for round in 0..15 {
        // Alternate the order so no case always runs first after a pause.
        let order: Vec<usize> = if round % 2 == 0 {
            (0..cases.len()).collect()
        } else {
            (0..cases.len()).rev().collect()
        };
        for i in order {
            let t = Instant::now();
            (cases[i].run)(calls);
            times[i].push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
        }
    }
    let mut table =
        String::from("| case | ns per call (median of 15 interleaved rounds) |\n|---|---|\n");
    for (c, t) in cases.iter().zip(times) {
        table.push_str(&format!("| {} | {:.1} |\n", c.name, median(t)));
    }
    table
}

fn callgrind(cases: &[Case]) -> String {
    let exe = std::env::current_exe().expect("own path");
    let (small, large) = (6400usize, 12800usize);
    let mut table = format!(
        "| case | instructions per call (callgrind, ({large} − {small} calls) difference) |\n|---|---|\n"
    );
    for (i, c) in cases.iter().enumerate() {
        let count = |calls: usize| -> Option<u64> {
            let out = std::process::Command::new("valgrind")
                .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
                .arg(&exe)
                .args(["--count", &i.to_string(), &calls.to_string()])
                .output()
                .ok()?;
            let err = String::from_utf8_lossy(&out.stderr);
            let line = err.lines().find(|l| l.contains("Collected :"))?;
            line.rsplit(':').next()?.trim().parse().ok()
        };
        match (count(small), count(large)) {
            (Some(a), Some(b)) => {
                let per = (b as f64 - a as f64) / (large - small) as f64;
                table.push_str(&format!("| {} | {per:.0} |\n", c.name));
            }
            _ => table.push_str(&format!("| {} | (valgrind not available) |\n", c.name)),
        }
    }
    table
}

#[path = "support/perf_doc.rs"]
mod perf_doc;

const METHOD: &str =
    "One `Controller::update` of each standalone controller (f64 and f32) and, beside it, one
closed-loop `rhs` of the simulation module of the same spec, over 64 fixed states. Instructions:
the program runs itself under `valgrind --tool=callgrind` for two call counts and divides the
difference by the extra calls, so set-up and exit cancel. Wall clock: every case once per round,
15 rounds, the order reversed every other round; the median ns per call.";

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cases = cases();
    if let Some(at) = args.iter().position(|a| a == "--count") {
        let i: usize = args[at + 1].parse().expect("case index");
        let calls: usize = args[at + 2].parse().expect("call count");
        (cases[i].run)(calls);
    } else if let Some(path) = perf_doc::markdown_path() {
        let tables = [callgrind(&cases), wall_clock(&cases)];
        for t in &tables {
            println!("{t}");
        }
        perf_doc::Page {
            title: "One controller update against one simulation rhs",
            command: "cargo run --release --example bench_controller -- --markdown docs/perf/bench_controller.md",
            method: METHOD,
            tables: &tables,
        }
        .write(&path);
    } else if args.iter().any(|a| a == "--callgrind") {
        print!("{}", callgrind(&cases));
    } else {
        print!("{}", wall_clock(&cases));
    }
}
