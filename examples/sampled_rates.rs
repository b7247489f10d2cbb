//! The lowest controller rate at which the sampled-data loop still converges, for the paper's
//! unicycle, its wheel-torque version and the spherical robot; and how far the sampled runs stay
//! from the continuous loop. Prints a table; not part of the test suite.
//!
//! `cargo run --release --example sampled_rates` (add `-- --markdown PATH` to write the table as
//! a page of `docs/perf/`: method, machine, date).
//!
//! "Converges" here: the run reaches t_end without diverging, its final kinetic energy is at most
//! ten times the continuous run's (or 1e-6), and its final Morse value is within 0.05·V(0) of the
//! continuous run's (the unicycle comes to rest on its D-critical line, not at V = 0).

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{SampledOptions, SimOptions, State, Trajectory, simulate, simulate_sampled};

fn tape(path: &str) -> (TapeSystem, State) {
    let loaded = nhpid::load::model_from_path(format!("{}/{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

#[path = "support/perf_doc.rs"]
mod perf_doc;

const METHOD: &str = "Each system's sampled-data loop (`simulate_sampled`, the controller at a fixed rate, zero-order
hold) against its continuous closed loop, from the spec's initial state to t = 30. The gap is the
largest difference of a configuration coordinate between the two runs at the report times.
\"Converges\": the sampled run reaches t = 30 without diverging, its final kinetic energy is at
most ten times the continuous run's (or 1e-6), and its final Morse value is within 0.05·V(0) of
the continuous run's. The lowest converging rate: a scan down from 1000 Hz, then bisection to 1 %.";

fn gap(a: &Trajectory, b: &Trajectory) -> f64 {
    a.samples
        .iter()
        .zip(&b.samples)
        .flat_map(|(x, y)| x.state.q.iter().zip(&y.state.q).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

fn main() {
    let t_end = 30.0;
    let opts = SimOptions::new(t_end);
    let mut table = String::from(
        "| system | continuous final V | gap at 100 Hz | gap at 1000 Hz | lowest converging rate |\n|---|---|---|---|---|\n",
    );
    print!("{table}");
    for spec in [
        "specs/unicycle.nhpid",
        "specs/diffdrive.nhpid",
        "specs/spherical_robot.nhpid",
    ] {
        let (sys, x0) = tape(spec);
        let continuous = simulate(&sys, &x0, &opts).expect("continuous run");
        let v0 = continuous.samples[0].morse;
        let v_end = continuous.last().morse;
        let k_end = continuous.last().kinetic_energy;
        let run = |rate: f64| simulate_sampled(&sys, &x0, &opts, &SampledOptions::new(rate));
        let converges = |rate: f64| match run(rate) {
            Ok(t) => {
                let last = t.last();
                last.kinetic_energy <= (10.0 * k_end).max(1e-6)
                    && (last.morse - v_end).abs() < 0.05 * v0
            }
            Err(_) => false,
        };
        let g100 = run(100.0).map(|t| gap(&t, &continuous)).unwrap_or(f64::NAN);
        let g1000 = run(1000.0)
            .map(|t| gap(&t, &continuous))
            .unwrap_or(f64::NAN);
        // Scan down from 1000 Hz, then bisect between the last rate that converges and the
        // first that does not (to 1 %).
        let rates = [
            1000.0, 300.0, 100.0, 50.0, 30.0, 20.0, 15.0, 10.0, 7.0, 5.0, 3.0, 2.0, 1.0,
        ];
        let mut hi = rates[0];
        let mut lo = None;
        for &r in &rates[1..] {
            if converges(r) {
                hi = r;
            } else {
                lo = Some(r);
                break;
            }
        }
        let lowest = match lo {
            None => format!("≤ {hi} Hz (all tried converge)"),
            Some(mut lo) => {
                let mut hi = hi;
                while hi / lo > 1.01 {
                    let mid = (hi * lo).sqrt();
                    if converges(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                format!("{hi:.2} Hz (h = {:.4} s)", 1.0 / hi)
            }
        };
        let row = format!("| {spec} | {v_end:.4e} | {g100:.3e} | {g1000:.3e} | {lowest} |\n");
        print!("{row}");
        table.push_str(&row);
    }
    if let Some(path) = perf_doc::markdown_path() {
        perf_doc::Page {
            title: "The sampled-data loop: lowest converging rate and distance from the continuous loop",
            command: "cargo run --release --example sampled_rates -- --markdown docs/perf/sampled_rates.md",
            method: METHOD,
            tables: &[table],
        }
        .write(&path);
    }
}
