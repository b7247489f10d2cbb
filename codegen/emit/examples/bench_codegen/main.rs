//! Code-generation benchmark (not in CI): `cargo run --release -p nhpid-emit --example bench_codegen`
//! (`-- --no-build` skips the compile-and-run columns, which take several minutes; `--n 12,16,24`
//! picks the N-trailer sizes, default 1…12, 16, 24, 32; `--only NAME,...` the systems; `--routes` measures
//! every candidate route, not only the chosen one; `--fixed-params` generates every system with
//! `option parameters = fixed;`, its parameters compiled in as constants;
//! `BENCH_RUSTFLAGS="-C target-cpu=x86-64-v3"` builds the measured crates for that CPU level).
//!
//! For the unicycle, the spherical robot and the N-trailer (specs from
//! `nhpid_spec::ntrailer::spec`): generation time (median of five), generated lines, counted flops of the
//! closed-loop RHS and the cost model's estimate, and — for each system's generated file compiled
//! on its own in a scratch crate under the target directory — the `cargo build --release` time of
//! that crate (dependencies prebuilt), the median ns per closed-loop RHS call over a fixed
//! batch of 64 states, and instructions per RHS call by callgrind (the difference of 11 and 1
//! passes over the states, so start-up cancels; needs `valgrind`), for the hand-written
//! references too. It fits the N-trailer rhs's growth exponents (counted flops, instructions per
//! rhs) over N ≥ 12, and checks every compiled rhs against the model's tapes at eight of the
//! benchmark states (the differential check for sizes whose generated code is not committed).
//! The unicycle and the sphere are measured on every route. The committed generated unicycle and
//! sphere are also compiled in here
//! (`include!`) and timed against the hand-written references of `nhpid_runtime::reference`,
//! interleaved round by round (the ratio is the median of the per-round ratios).
//!
//! `-- --markdown docs/perf/bench_codegen.md` also writes everything it prints as that page
//! (with the command line, method, machine and date).

mod unicycle {
    // The file's own `pub mod unicycle` inside this `mod unicycle` (clippy::module_inception).
    #![allow(dead_code, clippy::module_inception)]
    include!("../../../../examples/generated/unicycle.rs");
}
mod sphere {
    #![allow(dead_code)]
    // The generated code's tuple return types (`clippy::type_complexity`) are the emitter's to
    // change (codegen/emit); allowed here, where the committed files are included.
    #![allow(clippy::type_complexity)]
    include!("../../../../examples/generated/spherical_robot.rs");
}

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

#[path = "../../../../examples/support/perf_doc.rs"]
mod perf_doc;

/// Everything the benchmark printed, for `--markdown`.
static REPORT: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());

/// `println!` that also keeps the line for the `--markdown` page.
macro_rules! out {
    () => {
        out!("")
    };
    ($($arg:tt)*) => {{
        let line = format!($($arg)*);
        println!("{line}");
        let mut report = REPORT.lock().expect("no panic while printing");
        report.push_str(&line);
        report.push('\n');
    }};
}

const METHOD: &str = "For the unicycle, the spherical robot and the N-trailer (`nhpid_spec::ntrailer::spec`): generation
time in process (median and minimum of five), generated lines, counted flops of the closed-loop
rhs (add, mul 1; div, sqrt 4; trig 20; numeric LU flops as counted) and the cost model's estimate
(what `auto` minimises). Unless run with `--no-build`, each generated file is compiled on its own
in a scratch crate (`cargo build --release`, dependencies prebuilt) and its closed-loop rhs is
timed (median ns per call over 64 fixed states, through `&dyn System`) and counted by callgrind
(instructions per call: the difference of 11 and 1 passes over the states, so start-up cancels),
for the hand-written references of `nhpid_runtime::reference` too. The CasADi column is the
figure the project's issue quotes (a C harness at `x86-64-v3`).";

/// The largest relative difference between the compiled generated rhs (`values`, at the
/// benchmark states) and the model's tapes (`nhpid_model::Evaluator`) for the same route.
fn rhs_vs_tapes(
    src: &str,
    options: &nhpid_model::ModelOptions,
    values: &[scratch::RhsValue],
) -> f64 {
    let sys = nhpid_spec::load(src).unwrap().system;
    let model = nhpid_model::Model::new(&sys, options).unwrap();
    let ev = nhpid_model::Evaluator::new(&model).unwrap();
    let params: Vec<f64> = sys.params.iter().map(|p| p.default.to_f64()).collect();
    let g = &sys.gains;
    let gains = [g.kp.to_f64(), g.kd.to_f64(), g.ki.to_f64()];
    let mut ws = ev.workspace();
    let kind = nhpid_model::BlockKind::Rhs;
    let mut out = vec![0.0; ev.output_len(kind).expect("an rhs block")];
    let mut worst = 0.0f64;
    for x in values {
        let disturbance = vec![0.0; x.v.len()];
        let inputs = nhpid_model::BlockInputs {
            config: &x.q,
            velocity: &x.v,
            integral: &x.z,
            params: &params,
            gains: &gains,
            disturbance: &disturbance,
            ..Default::default()
        };
        ev.eval(kind, &inputs, &mut ws, &mut out)
            .expect("the tapes evaluate");
        let generated: Vec<f64> = x.v_dot.iter().chain(&x.z_dot).copied().collect();
        let scale = out
            .iter()
            .chain(&generated)
            .fold(1.0f64, |m, a| m.max(a.abs()));
        for (a, b) in out.iter().zip(&generated) {
            worst = worst.max((a - b).abs() / scale);
        }
    }
    worst
}

/// The differential check: every compiled rhs against the tapes (relative to the largest entry).
fn print_differential(rows: &[(String, f64)]) {
    if rows.is_empty() {
        return;
    }
    out!();
    out!(
        "Generated rhs against the model's tapes, 8 benchmark states each (max relative difference):"
    );
    for (what, worst) in rows {
        let verdict = if *worst <= 1e-9 { "agree" } else { "DIFFER" };
        out!("  {what}: {worst:.1e} ({verdict})");
    }
}

/// The least-squares slope of `ln y` against `ln x`: the exponent `p` of `y ∝ xᵖ`.
fn fitted_exponent(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// How the N-trailer's rhs grows with N (the scale issue's target is at most N^1.2), fitted over
/// N ≥ 12 (the small trailers are far from the asymptote) when there are two such sizes.
fn print_growth(growth: &[(f64, f64, Option<f64>)]) {
    let large: Vec<_> = growth.iter().copied().filter(|g| g.0 >= 12.0).collect();
    let growth = if large.len() >= 2 { &large[..] } else { growth };
    if growth.len() < 2 {
        return;
    }
    let flops: Vec<(f64, f64)> = growth.iter().map(|&(n, f, _)| (n, f)).collect();
    let ns: Vec<String> = growth.iter().map(|g| g.0.to_string()).collect();
    out!();
    out!(
        "N-trailer rhs growth over N = {}: counted flops ∝ N^{:.2}",
        ns.join(", "),
        fitted_exponent(&flops)
    );
    let instr: Option<Vec<(f64, f64)>> = growth.iter().map(|&(n, _, i)| Some((n, i?))).collect();
    if let Some(instr) = instr {
        out!(
            "  callgrind instructions per rhs ∝ N^{:.2}",
            fitted_exponent(&instr)
        );
    }
}

/// Instructions per evaluation of CasADi 3.x (`SX`, symbolic LDL of the KKT matrix,
/// `cse=True`, gcc -O3) measured in the performance issue, for the target column.
fn casadi_instructions(name: &str) -> Option<u32> {
    match name {
        "unicycle" => Some(222),
        "ntrailer_1" => Some(656),
        "ntrailer_3" => Some(1941),
        "ntrailer_12" => Some(19260),
        _ => None,
    }
}

/// `--flag a,b,c` as a list.
fn list_arg(flag: &str) -> Option<Vec<String>> {
    let args: Vec<String> = std::env::args().collect();
    let i = args.iter().position(|a| a == flag)?;
    Some(args.get(i + 1)?.split(',').map(str::to_string).collect())
}

fn main() {
    let compile = !std::env::args().any(|a| a == "--no-build");
    let every_route = std::env::args().any(|a| a == "--routes");
    let scratch = compile.then(scratch::Scratch::new);
    out!(
        "| system | route | gen ms (median / min of 5) | lines | rhs flops (counted) | estimate | build s | ns/rhs | instr/rhs | hand instr/rhs | CasADi instr/rhs (issue) |"
    );
    out!("|---|---|---|---|---|---|---|---|---|---|---|");
    let mut results = Results::default();
    for (name, src, hand) in &cases() {
        let auto = nhpid_emit::generate(src, name).unwrap();
        // The chosen route first; the others too for the two reference systems (or `--routes`).
        let mut routes = vec![None];
        if every_route || hand.is_some() {
            routes.extend(
                auto.stats
                    .route_costs
                    .iter()
                    .filter(|c| c.route != auto.stats.route)
                    .map(|c| Some(c.route)),
            );
        }
        for route in routes {
            bench_route(name, src, *hand, route, scratch.as_ref(), &mut results);
        }
    }
    print_growth(&results.growth);
    print_differential(&results.differential);
    print_model_vs_emission();
    print_generated_vs_hand();
    if let Some(path) = perf_doc::markdown_path() {
        write_page(&path);
    }
}

/// The benchmarked systems `(name, spec, hand-written reference)`: the unicycle, the spherical
/// robot and the N-trailers of `--n` (default 1–12, 16, 24, 32), restricted to `--only`, with
/// `option parameters = fixed;` under `--fixed-params`.
fn cases() -> Vec<(String, String, Option<&'static str>)> {
    let mut cases = vec![
        (
            "unicycle".to_string(),
            spec("unicycle.nhpid"),
            Some("HandUnicycle"),
        ),
        (
            "spherical_robot".to_string(),
            spec("spherical_robot.nhpid"),
            Some("HandSphere"),
        ),
    ];
    let sizes: Vec<usize> = list_arg("--n")
        .map(|v| v.iter().map(|n| n.parse().expect("--n N,N,...")).collect())
        .unwrap_or_else(|| (1..=12).chain([16, 24, 32]).collect());
    for n in sizes {
        cases.push((format!("ntrailer_{n}"), nhpid_spec::ntrailer::spec(n), None));
    }
    if let Some(only) = list_arg("--only") {
        cases.retain(|(name, _, _)| only.contains(name));
    }
    if std::env::args().any(|a| a == "--fixed-params") {
        out!("(every system generated with `option parameters = fixed;`)");
        for (_, src, _) in &mut cases {
            let end = src.rfind('}').expect("a spec ends with `}`");
            src.insert_str(end, "    option parameters = fixed;\n");
        }
    }
    cases
}

/// What the table's rows leave for the summaries after it.
#[derive(Default)]
struct Results {
    /// (N, counted rhs flops, instructions per rhs) of the N-trailers on their chosen route,
    /// for the fitted growth exponents.
    growth: Vec<(f64, f64, Option<f64>)>,
    /// Per compiled system and route: the generated rhs's largest relative difference from the
    /// model's tapes.
    differential: Vec<(String, f64)>,
}

/// One row of the table: `src` generated on `route` (`None`: the chosen one) five times, and,
/// with a scratch crate, compiled, timed and counted.
fn bench_route(
    name: &str,
    src: &str,
    hand: Option<&str>,
    route: Option<nhpid_model::RouteKind>,
    scratch: Option<&scratch::Scratch>,
    results: &mut Results,
) {
    let options = nhpid_model::ModelOptions {
        route,
        ..Default::default()
    };
    // Median of five generations.
    let mut times = Vec::new();
    let mut g = None;
    for _ in 0..5 {
        let t = Instant::now();
        g = Some(nhpid_emit::generate_with(src, name, &options).unwrap());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let (g, ms, min_ms) = (g.expect("generated"), times[2], times[0]);
    let chosen = g.stats.route;
    let cost = g
        .stats
        .route_costs
        .iter()
        .find(|c| c.route == chosen)
        .expect("the chosen route is costed");
    let label = match route {
        None => format!("{} (auto)", chosen.name()),
        Some(r) => r.name().to_string(),
    };
    let trailer = name.strip_prefix("ntrailer_").filter(|_| route.is_none());
    let trailer = trailer.map(|n| n.parse::<f64>().expect("ntrailer_N"));
    let (build_s, ns, instr, hand_instr) = match scratch {
        Some(s) => {
            let ty = nhpid_spec::load(src).unwrap().system.name;
            let r = s.run(&g.code, &ty, if route.is_none() { hand } else { None });
            if let Some(n) = trailer {
                results
                    .growth
                    .push((n, cost.total() as f64, r.instr_per_rhs));
            }
            results.differential.push((
                format!("{name} {label}"),
                rhs_vs_tapes(src, &options, &s.values()),
            ));
            let f = |x: Option<f64>| x.map_or("–".into(), |x| format!("{x:.0}"));
            (
                format!("{:.1}", r.build_s),
                format!("{:.0}", r.ns_per_rhs),
                f(r.instr_per_rhs),
                f(r.hand_instr_per_rhs),
            )
        }
        None => {
            if let Some(n) = trailer {
                results.growth.push((n, cost.total() as f64, None));
            }
            ("–".into(), "–".into(), "–".into(), "–".into())
        }
    };
    let casadi = casadi_instructions(name).map_or("–".into(), |c| c.to_string());
    out!(
        "| {name} | {label} | {ms:.1} / {min_ms:.1} | {} | {} | {} | {build_s} | {ns} | {instr} | {hand_instr} | {casadi} |",
        g.stats.lines,
        cost.total(),
        cost.estimate,
    );
}

/// Where the time goes for the largest system: the model (symbolic derivation, route choice)
/// versus emission (CSE programs, tokens, pretty-printing).
fn print_model_vs_emission() {
    let src = nhpid_spec::ntrailer::spec(12);
    let sys = nhpid_spec::load(&src).unwrap().system;
    let t = Instant::now();
    let model = nhpid_model::Model::new(&sys, &Default::default()).unwrap();
    let model_ms = t.elapsed().as_secs_f64() * 1e3;
    let t = Instant::now();
    let _ = nhpid_emit::generate_model(&model, "ntrailer_12").unwrap();
    let emit_ms = t.elapsed().as_secs_f64() * 1e3;
    out!();
    out!("ntrailer_12: model {model_ms:.0} ms, emission {emit_ms:.0} ms");
}

/// The closed-loop rhs of the committed generated unicycle and spherical robot against the
/// hand-written references, at 64 random states each.
fn print_generated_vs_hand() {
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
    out!();
    out!("| system | generated ns/rhs | hand-written ns/rhs | ratio (median of rounds) |");
    out!("|---|---|---|---|");
    out!("| unicycle | {gen_u:.1} | {hand_u:.1} | {ratio:.2} |");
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
    out!("| spherical_robot | {gen_s:.1} | {hand_s:.1} | {ratio:.2} |");
}

/// The `--markdown` page: everything printed, with the command that printed it.
fn write_page(path: &std::path::Path) {
    let command =
        std::iter::once("cargo run --release -p nhpid-emit --example bench_codegen --".to_string())
            .chain(std::env::args().skip(1))
            .collect::<Vec<_>>()
            .join(" ");
    let report = REPORT.lock().expect("no panic while printing").clone();
    perf_doc::Page {
        title: "Code generation: size, cost and speed of the generated rhs",
        command: &command,
        method: METHOD,
        tables: &[report],
    }
    .write(path);
}
