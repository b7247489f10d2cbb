//! Simulate the two reference systems and write JSON, CSV and SVG plots into a directory.
//!
//! `cargo run --release -p nhpid-runtime --example plots -- [DIR]` (default `target/nhpid-plots`)

use std::path::PathBuf;

use nhpid_runtime::reference::{HandSphere, HandUnicycle};
use nhpid_runtime::{SimOptions, State, System, Trajectory, json, plot, simulate, so3, table};

fn save(
    traj: &Trajectory,
    dir: &std::path::Path,
    stem: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::write(
        dir.join(format!("{stem}.json")),
        json::to_string_pretty(traj),
    )?;
    std::fs::write(dir.join(format!("{stem}.csv")), table::to_string(traj))?;
    for p in plot::write_all(traj, dir, stem)? {
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/nhpid-plots".into()),
    );
    std::fs::create_dir_all(&dir)?;

    let uni = HandUnicycle::default();
    let l = uni.layout();
    let u0 = State::zeros(l)
        .with_scalar(l, "x", 1.0)
        .and_then(|s| s.with_scalar(l, "y", -0.1))
        .and_then(|s| s.with_scalar(l, "theta", 0.6))
        .ok_or("unicycle layout")?;
    save(
        &simulate(&uni, &u0, &SimOptions::new(30.0).with_samples(601))?,
        &dir,
        "unicycle",
    )?;

    let sph = HandSphere::default();
    let l = sph.layout();
    let s0 = State::zeros(l)
        .with_rotation(l, "Q", &so3::rotvec(0.4, -0.3, 0.5))
        .and_then(|s| s.with_scalar(l, "x", 0.6))
        .and_then(|s| s.with_scalar(l, "y", -0.4))
        .ok_or("sphere layout")?;
    save(
        &simulate(&sph, &s0, &SimOptions::new(60.0).with_samples(601))?,
        &dir,
        "sphere",
    )?;
    Ok(())
}
