//! Code-generation benchmark (not in CI): `cargo run --release -p nhpid-emit --example bench_codegen`
//! (`-- --no-build` skips the compile-and-run columns, which take several minutes).
//!
//! For the unicycle, the spherical robot and the N-trailer (N = 1…12, specs from
//! `nhpid_spec::ntrailer::spec`): generation time (median of five), generated lines, counted flops of the
//! closed-loop RHS under each projection route, and — for each system's generated file compiled
//! on its own in a scratch crate under the target directory — the `cargo build --release` time of
//! that crate (dependencies prebuilt) and the median ns per closed-loop RHS call over a fixed
//! batch of 64 states. The committed generated unicycle and sphere are also compiled in here
//! (`include!`) and timed against the hand-written references of `nhpid_runtime::reference`,
//! interleaved round by round (the ratio is the median of the per-round ratios).

mod unicycle {
    #![allow(dead_code)]
    include!("../../../../examples/generated/unicycle.rs");
}
mod sphere {
    #![allow(dead_code)]
    include!("../../../../examples/generated/spherical_robot.rs");
}

use nhpid_model::BlockKind;
use nhpid_runtime::System;
use std::hint::black_box;
use std::time::Instant;

fn spec(rel: &str) -> String {
    std::fs::read_to_string(format!("{}/../../specs/{rel}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// ns per `rhs` call of each system over a fixed batch of states: 61 rounds, the systems
/// interleaved within each round, first one then the other (so a slow phase of a shared machine
/// hits both alike); the median per system and the median of the per-round ratios.
fn ns_per_rhs(
    systems: [&dyn System; 2],
    states: &[(Vec<f64>, Vec<f64>, Vec<f64>)],
) -> ([f64; 2], f64) {
    let n = states[0].1.len();
    let (mut vd, mut zd) = (vec![0.0; n], vec![0.0; n]);
    let mut samples = [Vec::new(), Vec::new()];
    let mut ratios = Vec::new();
    for r in 0..61 {
        let mut round = [0.0; 2];
        // Alternate which system goes first, so neither always runs on a cold start.
        let order = if r % 2 == 0 { [0, 1] } else { [1, 0] };
        for k in order {
            let sys = systems[k];
            let t = Instant::now();
            for _ in 0..200 {
                for (q, v, z) in states {
                    sys.rhs(black_box(q), black_box(v), black_box(z), &mut vd, &mut zd)
                        .unwrap();
                    black_box(&vd);
                }
            }
            round[k] = t.elapsed().as_nanos() as f64 / (200 * states.len()) as f64;
            samples[k].push(round[k]);
        }
        ratios.push(round[0] / round[1]);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let [a, b] = &mut samples;
    ([median(a), median(b)], median(&mut ratios))
}

mod scratch;

fn main() {
    let compile = !std::env::args().any(|a| a == "--no-build");
    let scratch = compile.then(scratch::Scratch::new);
    println!(
        "| system | gen ms (median / min of 5) | lines | route | rhs flops (closed / kkt / chosen) | build s | ns/rhs |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut cases = vec![
        ("unicycle".to_string(), spec("unicycle.nhpid")),
        ("spherical_robot".to_string(), spec("spherical_robot.nhpid")),
    ];
    for n in 1..=12 {
        cases.push((format!("ntrailer_{n}"), nhpid_spec::ntrailer::spec(n)));
    }
    for (name, src) in &cases {
        // Median of five generations.
        let mut times = Vec::new();
        let mut g = None;
        for _ in 0..5 {
            let t = Instant::now();
            g = Some(nhpid_emit::generate(src, name).unwrap());
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        let (g, ms, min_ms) = (g.expect("generated"), times[2], times[0]);
        let cost = |r: &str| {
            g.stats
                .route_costs
                .iter()
                .find(|c| c.route.name() == r)
                .map(|c| c.total().to_string())
                .unwrap_or_else(|| "–".into())
        };
        let rhs = g.stats.block(BlockKind::Rhs).unwrap();
        let (build_s, ns) = match &scratch {
            Some(s) => {
                let ty = nhpid_spec::load(src).unwrap().system.name;
                let r = s.run(&g.code, &ty);
                (format!("{:.1}", r.build_s), format!("{:.0}", r.ns_per_rhs))
            }
            None => ("–".into(), "–".into()),
        };
        println!(
            "| {name} | {ms:.1} / {min_ms:.1} | {} | {} | {} / {} / {} | {build_s} | {ns} |",
            g.stats.lines,
            g.stats.route.name(),
            cost("closed"),
            cost("kkt"),
            rhs.flops.total() as u64 + rhs.solve.total()
        );
    }
    // Where the time goes for the largest system: the model (symbolic derivation, route choice)
    // versus emission (CSE programs, tokens, pretty-printing).
    let src = nhpid_spec::ntrailer::spec(12);
    let sys = nhpid_spec::load(&src).unwrap().system;
    let t = Instant::now();
    let model = nhpid_model::Model::new(&sys, &Default::default()).unwrap();
    let model_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    let _ = nhpid_emit::generate_model(&model, "ntrailer_12").unwrap();
    let emit_ms = t.elapsed().as_secs_f64() * 1e3;
    println!();
    println!("ntrailer_12: model {model_ms:.0} ms, emission {emit_ms:.0} ms");
    // Closed-loop RHS timing.
    let mut s = 0x1234_5678u64;
    let mut r = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let uni: Vec<_> = (0..64)
        .map(|_| {
            let q = vec![r(), r(), 2.0 * r()];
            let (sn, c) = q[2].sin_cos();
            let (a, w) = (r(), r());
            (q, vec![a * c, a * sn, w], vec![0.1 * c, 0.1 * sn, 0.0])
        })
        .collect();
    let generated = unicycle::Unicycle::default();
    let hand = nhpid_runtime::reference::HandUnicycle::default();
    let ([gen_u, hand_u], ratio) = ns_per_rhs([&generated, &hand], &uni);
    println!();
    println!("| system | generated ns/rhs | hand-written ns/rhs | ratio (median of rounds) |");
    println!("|---|---|---|---|");
    println!("| unicycle | {gen_u:.1} | {hand_u:.1} | {ratio:.2} |");
    // The sphere: q = (Q row-major, x, y), frame (ω, ẋ, ẏ).
    let ball: Vec<_> = (0..64)
        .map(|_| {
            let rot = nhpid_runtime::so3::rotvec(r(), r(), r());
            let mut q = vec![0.0; 11];
            nhpid_runtime::so3::write_row_major(&rot, &mut q[..9]);
            q[9] = r();
            q[10] = r();
            let v: Vec<f64> = (0..5).map(|_| r()).collect();
            let z: Vec<f64> = (0..5).map(|_| 0.1 * r()).collect();
            (q, v, z)
        })
        .collect();
    let generated = sphere::SphericalRobot::default();
    let hand = nhpid_runtime::reference::HandSphere::default();
    let ([gen_s, hand_s], ratio) = ns_per_rhs([&generated, &hand], &ball);
    println!("| spherical_robot | {gen_s:.1} | {hand_s:.1} | {ratio:.2} |");
}
