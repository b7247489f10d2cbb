//! Calibrates the route cost model (`nhpid_model::CostModel`) on this machine:
//! `cargo run --release -p nhpid-model --example calibrate_cost`.
//!
//! Straight-line code is throughput-bound: many independent operations in flight. Each class is
//! timed as such — four independent register-resident chains, median of 31 rounds, minus the
//! loop's own cost — and the numeric LU the generated code calls
//! (nalgebra's, with partial pivoting) is timed per counted flop (`2k³/3` to factorise, `2k²` per
//! solve) at the sizes the routes use. Every figure is printed relative to one add: those are
//! the weights to commit in `CostModel::CALIBRATED`, with the date.

use nalgebra::{SMatrix, SVector};
use std::hint::black_box;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// ns per application of `op` in four independent register-resident chains (throughput-bound,
/// like straight-line code), `y` laundered through `black_box` each step so nothing folds or
/// vectorises; median of 31 rounds, minus the same loop with an identity `op`.
fn per_op(op: impl Fn(f64, f64) -> f64) -> f64 {
    const STEPS: usize = 20_000;
    let run = |op: &dyn Fn(f64, f64) -> f64| {
        let mut rounds = Vec::new();
        for _ in 0..31 {
            let mut x = [0.61, 0.72, 0.83, 0.94].map(black_box);
            let t = Instant::now();
            for _ in 0..STEPS {
                let y = black_box(0.999_999);
                for xi in &mut x {
                    *xi = op(*xi, y);
                }
            }
            black_box(x);
            rounds.push(t.elapsed().as_nanos() as f64 / (4 * STEPS) as f64);
        }
        median(rounds)
    };
    let base = run(&|x, _| x);
    (run(&op) - base).max(1e-3)
}

/// ns per counted flop of a `K × K` numeric LU factorisation plus `solves` solves.
fn lu_per_flop<const K: usize>(solves: usize) -> f64
where
    nalgebra::Const<K>: nalgebra::DimMin<nalgebra::Const<K>, Output = nalgebra::Const<K>>,
{
    let mats: Vec<SMatrix<f64, K, K>> = (0..64)
        .map(|s| {
            SMatrix::from_fn(|i, j| {
                let x = ((s * 31 + i * 7 + j * 3) as f64).sin();
                if i == j { 4.0 + x } else { 0.3 * x }
            })
        })
        .collect();
    let b = SVector::<f64, K>::from_fn(|i, _| i as f64 + 1.0);
    let mut rounds = Vec::new();
    for _ in 0..31 {
        let t = Instant::now();
        for m in &mats {
            let lu = black_box(m).lu();
            for _ in 0..solves {
                black_box(lu.solve(black_box(&b)));
            }
        }
        rounds.push(t.elapsed().as_nanos() as f64 / mats.len() as f64);
    }
    let flops = (2 * K * K * K) as f64 / 3.0 + (solves * 2 * K * K) as f64;
    median(rounds) / flops
}

fn main() {
    let class = |name: &str, t: f64| {
        println!("{name:>8}: {t:.3} ns");
        t
    };
    let add = class("add", per_op(|x, y| x + y));
    let mul = class("mul", per_op(|x, y| x * y));
    let div = class("div", per_op(|x, y| y / x));
    let sqrt = class("sqrt", per_op(|x, y| (x * y).sqrt()));
    let trig = class(
        "sin_cos",
        per_op(|x, y| {
            let (s, c) = (x * y).sin_cos();
            s + c
        }),
    ) / 2.0; // one `sin_cos` gives both: generated code calls it for a pair
    let exp = class("exp", per_op(|x, y| (y - x).exp()));
    let pow = class("powf", per_op(|x, y| x.abs().powf(y)));
    // A route's numeric work: one factorisation and a few solves of a 4×4 (the reduced N-trailer)
    // to an 8×8 system; the weight is the mean per counted flop.
    let lu = [
        lu_per_flop::<3>(3),
        lu_per_flop::<4>(3),
        lu_per_flop::<6>(3),
        lu_per_flop::<8>(3),
        lu_per_flop::<12>(3),
    ];
    for (k, t) in [3, 4, 6, 8, 12].iter().zip(&lu) {
        println!("  lu {k:>2}: {t:.3} ns per counted flop");
    }
    let numeric = lu.iter().sum::<f64>() / lu.len() as f64;
    // Straight-line code mixes adds and multiplies about evenly; that is the unit.
    let unit = 0.5 * (add + mul);
    let w = |t: f64| (t / unit * 10.0).round() / 10.0;
    println!();
    println!("weights (units of one straight-line add/mul):");
    println!(
        "add: {}, mul: {}, div: {}, sqrt: {}, trig: {}, exp_ln: {}, pow: {}, numeric: {}",
        w(add),
        w(mul),
        w(div),
        w(sqrt),
        w(trig),
        w(exp),
        w(pow),
        w(numeric)
    );
}
