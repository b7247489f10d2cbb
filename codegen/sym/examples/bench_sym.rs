//! Benchmark of the symbolic core on the N-trailer (prints a table; not run in CI).
//!
//! `cargo run --release -p nhpid-sym --example bench_sym` (add
//! `-- --markdown docs/perf/bench_sym.md` to write the table as that page: method, machine, date).

#[path = "../tests/common/trailer.rs"]
mod trailer;

use std::time::Instant;

#[path = "../../../examples/support/perf_doc.rs"]
mod perf_doc;

const METHOD: &str = "The N-trailer's kinetic energy built in the symbolic core, its metric `g_ab = ∂²T/∂v_a∂v_b`
(upper triangle) and every entry's derivative by every coordinate: the time to build and to
simplify them (one run each), the DAG's size before and after, the CSE program's temporaries and
counted flops (add, mul, div, sqrt, trig, exp/ln, pow each 1; \"weighted\" is the generator's
count, `FlopCount::WEIGHTS`: div and sqrt 4, trig and exp/ln 20, pow 40), and one tape evaluation of all outputs (mean ns over 20,000
calls).";

use nhpid_sym::{Ctx, Id, Program, Tape};

fn main() {
    let mut table = String::from(
        "| N | build ms | simplify ms | outputs | raw nodes | simplified nodes | temps | flops | weighted | tape ns |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    print!("{table}");
    let t_all = Instant::now();
    for n in 1..=12 {
        let t0 = Instant::now();
        let mut cx = Ctx::new();
        let tr = trailer::trailer(&mut cx, n);
        // Metric: g_ab = ∂²T/∂v_a∂v_b (upper triangle), then ∂g_ab/∂s for every coordinate s.
        let dim = tr.vels.len();
        let mut outs: Vec<Id> = Vec::new();
        let mut metric = Vec::new();
        for a in 0..dim {
            let da = cx.diff(tr.energy, tr.vels[a]);
            for b in a..dim {
                metric.push(cx.diff(da, tr.vels[b]));
            }
        }
        outs.extend(&metric);
        for &g in &metric {
            for &s in &tr.coords {
                outs.push(cx.diff(g, s));
            }
        }
        let build = t0.elapsed();
        let raw_nodes = cx.dag_size(&outs);
        let t1 = Instant::now();
        let simp: Vec<Id> = outs.iter().map(|&e| cx.simplify(e)).collect();
        let simp_time = t1.elapsed();
        assert!(cx.take_error().is_none());
        let simp_nodes = cx.dag_size(&simp);
        let all = cx.add(&simp);
        let inputs = cx.symbols_in(all);
        let prog = Program::new(&cx, &inputs, &simp).expect("all symbols are inputs");
        let flops = prog.flops();
        let tape = Tape::from_program(&prog);
        let mut scratch = tape.scratch();
        let input: Vec<f64> = (0..tape.input_len())
            .map(|i| 0.3 + 0.1 * i as f64)
            .collect();
        let mut out = vec![0.0; tape.output_len()];
        let reps = 20_000;
        let t2 = Instant::now();
        for _ in 0..reps {
            tape.eval(std::hint::black_box(&input), &mut out, &mut scratch);
            std::hint::black_box(&out);
        }
        let ns = t2.elapsed().as_nanos() as f64 / reps as f64;
        let row = format!(
            "| {} | {:.2} | {:.2} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            n,
            build.as_secs_f64() * 1e3,
            simp_time.as_secs_f64() * 1e3,
            outs.len(),
            raw_nodes,
            simp_nodes,
            prog.temps.len(),
            flops.add + flops.mul + flops.div + flops.sqrt + flops.trig + flops.exp_ln + flops.pow,
            flops.total(),
            ns
        );
        print!("{row}");
        table.push_str(&row);
    }
    println!(
        "total wall time (all N, incl. tape timing loops): {:.2?}",
        t_all.elapsed()
    );
    if let Some(path) = perf_doc::markdown_path() {
        perf_doc::Page {
            title: "The symbolic core on the N-trailer",
            command: "cargo run --release -p nhpid-sym --example bench_sym -- --markdown docs/perf/bench_sym.md",
            method: METHOD,
            tables: &[table],
        }
        .write(&path);
    }
}
