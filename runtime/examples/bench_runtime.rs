//! Runtime benchmark of the hand-written reference systems (prints figures; not run in CI).
//!
//! `cargo run --release -p nhpid-runtime --example bench_runtime`

use std::hint::black_box;
use std::time::{Duration, Instant};

use nhpid_runtime::reference::{HandSphere, HandUnicycle};
use nhpid_runtime::{Method, SimOptions, State, System, simulate, so3};

/// Median over `reps` of the time per call of `f`, run `n` times per repetition.
fn per_call(reps: usize, n: usize, mut f: impl FnMut(usize)) -> Duration {
    let mut times: Vec<Duration> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for i in 0..n {
                f(i);
            }
            t.elapsed() / n as u32
        })
        .collect();
    times.sort();
    times[reps / 2]
}

fn rhs_ns<S: System>(sys: &S, x: &State) -> f64 {
    let n = sys.layout().dim();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    let mut v = x.v.clone();
    per_call(7, 200_000, |i| {
        v[0] = 1e-3 * (i & 15) as f64;
        sys.rhs(
            black_box(&x.q),
            black_box(&v),
            black_box(&x.z),
            &mut vd,
            &mut zd,
        )
        .unwrap();
        black_box(&vd);
    })
    .as_nanos() as f64
}

/// Accepted steps per second (best of 5 runs) and the evaluations of one run.
fn steps_per_second<S: System>(sys: &S, x: &State, method: Method, opts: SimOptions) -> (f64, u64) {
    let opts = opts.with_method(method).with_samples(2);
    let mut best = 0.0f64;
    let mut evals = 0;
    for _ in 0..5 {
        let t = Instant::now();
        let traj = simulate(sys, x, &opts).unwrap();
        best = best.max(traj.stats.steps as f64 / t.elapsed().as_secs_f64());
        evals = traj.stats.rhs_evals;
    }
    (best, evals)
}

fn main() {
    let uni = HandUnicycle::default();
    let l = uni.layout();
    let mut u0 = State::zeros(l)
        .with_scalar(l, "x", 1.0)
        .and_then(|s| s.with_scalar(l, "y", -0.1))
        .and_then(|s| s.with_scalar(l, "theta", 0.6))
        .unwrap();
    let sph = HandSphere::default();
    let l = sph.layout();
    let s0 = State::zeros(l)
        .with_rotation(l, "Q", &so3::rotvec(0.4, -0.3, 0.5))
        .and_then(|s| s.with_scalar(l, "x", 0.6))
        .and_then(|s| s.with_scalar(l, "y", -0.4))
        .unwrap();

    println!("closed-loop right-hand side (median of 7 × 200k calls)");
    let mut s_moving = s0.clone();
    s_moving.v = sph.rolling_velocity(&s0.q, [0.3, -0.2, 0.5]);
    u0.v = vec![0.2 * 0.6f64.cos(), 0.2 * 0.6f64.sin(), 0.1];
    println!("  HandUnicycle  {:8.1} ns/call", rhs_ns(&uni, &u0));
    println!("  HandSphere    {:8.1} ns/call", rhs_ns(&sph, &s_moving));
    u0.v = vec![0.0; 3];

    println!("integration throughput");
    for (name, m, o) in [
        (
            "lie4 dt=1e-3, 100 s",
            Method::Lie4,
            SimOptions::new(100.0).with_dt(1e-3),
        ),
        (
            "rk4  dt=1e-3, 100 s",
            Method::Rk4,
            SimOptions::new(100.0).with_dt(1e-3),
        ),
        (
            "dopri5 default tol, 300 s",
            Method::Dopri5,
            SimOptions::new(300.0),
        ),
    ] {
        let (u, ue) = steps_per_second(&uni, &u0, m, o.clone());
        let (s, se) = steps_per_second(&sph, &s0, m, o);
        println!(
            "  {name:28} HandUnicycle {:>10.3e} steps/s ({ue} evals)   HandSphere {:>10.3e} steps/s ({se} evals)",
            u, s
        );
    }

    let opts = SimOptions::new(30.0);
    let reps = 21;
    let mut times: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            black_box(simulate(&uni, &u0, &opts).unwrap());
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let traj = simulate(&uni, &u0, &opts).unwrap();
    println!(
        "30 s unicycle run, default method (dopri5) and tolerance (rtol {:e}, atol {:e}), 201 samples: \
         {:.3} ms median of {reps} ({} steps, {} rejected, {} evals)",
        opts.rtol,
        opts.atol,
        times[reps / 2] * 1e3,
        traj.stats.steps,
        traj.stats.rejected,
        traj.stats.rhs_evals
    );
}
