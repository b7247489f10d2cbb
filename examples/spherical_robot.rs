//! A ball rolling without slipping on the plane, regulated towards the origin (to the D-critical set x = y = 0) by geometric PID control on
//! SO(3) × R², run through the code `nhpid::system!` generates from `specs/spherical_robot.nhpid`.
//!
//! `cargo run --release --example spherical_robot` prints where the ball came to rest (its
//! orientation is free: the Morse function ignores it) and writes the plots to `out/`.

use nhpid::runtime::{Method, SimOptions, plot, simulate};
use std::error::Error;

nhpid::system!("specs/spherical_robot.nhpid");

fn main() -> Result<(), Box<dyn Error>> {
    let ball = SphericalRobot::default();
    let x0 = SphericalRobot::initial_state();
    // The Lie-group method keeps Q on SO(3) to round-off.
    let run = simulate(
        &ball,
        &x0,
        &SimOptions::new(60.0)
            .with_method(Method::Lie4)
            .with_dt(1e-3),
    )?;

    let last = run.last();
    let q: [f64; 11] = last.state.q.as_slice().try_into()?;
    let (_, residual) = ball.projected_gradient(&q)?;
    println!("Spherical robot under geometric PID, t = {}:", last.t);
    println!("  x = {:.3e}, y = {:.3e}", q[9], q[10]);
    println!(
        "  Q = [{:.4}, {:.4}, {:.4}; {:.4}, {:.4}, {:.4}; {:.4}, {:.4}, {:.4}]",
        q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8]
    );
    println!(
        "  max |A v| = {:.2e} (rolling without slipping), max |QᵀQ − I| = {:.2e}",
        run.max_constraint_residual(),
        run.max_orthogonality_error()
    );
    println!(
        "  |P_D* dV| = {:.2e}, V = {:.3e}",
        residual.norm(),
        last.morse
    );

    std::fs::create_dir_all("out")?;
    for (path, svg) in [
        ("out/spherical_robot.svg", plot::time_response(&run)?),
        ("out/spherical_robot-path.svg", plot::path(&run)?),
        ("out/spherical_robot-residuals.svg", plot::residuals(&run)?),
    ] {
        std::fs::write(path, svg)?;
        println!("plot: {path}");
    }
    Ok(())
}
