//! The paper's example: the two-wheeled mobile robot under geometric PID control, run through
//! the code `nhpid::system!` generates from `specs/unicycle.nhpid`.
//!
//! `cargo run --release --example unicycle` prints where the robot came to rest and writes the
//! paper's figure (time response of the states and magnitude of the control force) to
//! `out/unicycle-example.svg`, with the path in the plane and the residuals beside it. Then it
//! drives the same robot with its wheel torques (`specs/diffdrive.nhpid`) from a 100 Hz
//! sampled-data controller, and writes `out/unicycle-example-wheels.svg`.

use nhpid::runtime::{SampledOptions, SimOptions, plot, simulate, simulate_sampled};
use std::error::Error;

nhpid::system!("specs/unicycle.nhpid");
nhpid::system!("specs/diffdrive.nhpid");

fn main() -> Result<(), Box<dyn Error>> {
    // The spec's gains k_P = 20, k_D = 2, k_I = 0.5 and its initial state x = 1, y = −0.1, θ = 0.6.
    let robot = Unicycle::default();
    let x0 = Unicycle::initial_state();
    let run = simulate(&robot, &x0, &SimOptions::new(30.0))?;

    let last = run.last();
    let q: [f64; 3] = last.state.q.as_slice().try_into()?;
    let (_, residual) = robot.projected_gradient(&q);
    println!("Unicycle under geometric PID, t = {}:", last.t);
    println!("  x = {:.3e}, y = {:.4}, θ = {:.3e}", q[0], q[1], q[2]);
    println!(
        "  |v| = {:.3e}, V = {:.4e}",
        last.state.v.iter().map(|v| v * v).sum::<f64>().sqrt(),
        last.morse
    );
    println!(
        "  max |A v| over the run = {:.2e} (the rolling constraint)",
        run.max_constraint_residual()
    );
    println!(
        "  |P_D* dV| = {:.2e}: approaching the D-critical line x = 0, sin θ = 0 (Brockett: no isolated equilibrium)",
        residual.norm()
    );
    println!(
        "  {} steps, {} right-hand-side evaluations",
        run.stats.steps, run.stats.rhs_evals
    );

    std::fs::create_dir_all("out")?;
    for (path, svg) in [
        ("out/unicycle-example.svg", plot::time_response(&run)?),
        ("out/unicycle-example-path.svg", plot::path(&run)?),
        ("out/unicycle-example-residuals.svg", plot::residuals(&run)?),
    ] {
        std::fs::write(path, svg)?;
        println!("plot: {path}");
    }
    wheel_torques()
}

// ---- The same robot on its wheels, as firmware runs it (issue 11) ----

/// The controller sampled at 100 Hz, its wheel torques held between samples and clipped to
/// ±1.5 N·m, the plant integrated continuously.
fn wheel_torques() -> Result<(), Box<dyn Error>> {
    let robot = DiffDrive::default();
    let x0 = DiffDrive::initial_state();
    let mut rate = SampledOptions::new(100.0);
    rate.saturation.limits = vec![(0, 1.5), (1, 1.5)];
    let run = simulate_sampled(&robot, &x0, &SimOptions::new(30.0), &rate)?;
    let last = run.last();
    let peak = run
        .samples
        .iter()
        .flat_map(|s| s.inputs.iter().map(|u| u.abs()))
        .fold(0.0, f64::max);
    println!(
        "DiffDrive on its wheel torques, 100 Hz sampled controller, t = {}:",
        last.t
    );
    println!(
        "  x = {:.3e}, y = {:.4}, θ = {:.3e}; peak |τ| = {peak:.3} N·m (limit 1.5)",
        last.state.q[0], last.state.q[1], last.state.q[2]
    );
    let path = "out/unicycle-example-wheels.svg";
    std::fs::write(path, plot::time_response(&run)?)?;
    println!("plot: {path}");
    Ok(())
}
