//! CSV output of a trajectory: one row per sample.
//!
//! Columns, in order: `t`; each scalar factor by name; each SO3 factor `Q` as `Q_00 … Q_22`
//! (row-major); `v` by frame name; `z` as `z_<frame name>`; `V`; `W` (only when monitored);
//! `control_norm` (`|γ|`); `constraint_residual` (`|A v|`); `integral_residual` (`|A z|`);
//! `orthogonality_error`; `kinetic_energy`; for a tracking run (a spec with a `reference`) then
//! the reference's columns as `ref_<column>` and the tracking error as `err_<name>` (`V` is then
//! `V(E)`); with [`write_with_inputs`], the actuator commands as `u_<input name>` last.

use crate::trajectory::Trajectory;

/// The column names (see the [module documentation](self)).
///
/// ```
/// use nhpid_runtime::{simulate, table, SimOptions, State, System, reference::HandSphere};
/// let sys = HandSphere::default();
/// let traj = simulate(&sys, &State::zeros(sys.layout()), &SimOptions::new(0.1).with_samples(2)).unwrap();
/// let h = table::header(&traj);
/// assert_eq!(&h[..3], ["t", "Q_00", "Q_01"]);
/// assert!(h.contains(&"z_omega2".to_string()));
/// ```
pub fn header(traj: &Trajectory) -> Vec<String> {
    let layout = &traj.layout;
    let mut h = vec!["t".to_string()];
    for f in layout.factors() {
        h.extend(f.kind.ops().columns(&f.name));
    }
    let frame = layout.frame_names();
    h.extend(frame.iter().map(|n| n.to_string()));
    h.extend(frame.iter().map(|n| format!("z_{n}")));
    h.push("V".into());
    if traj.samples.first().is_some_and(|s| s.lyapunov.is_some()) {
        h.push("W".into());
    }
    for c in [
        "control_norm",
        "constraint_residual",
        "integral_residual",
        "orthogonality_error",
        "kinetic_energy",
    ] {
        h.push(c.into());
    }
    if let Some(s) = traj.samples.first().filter(|s| s.reference.is_some()) {
        for f in layout.factors() {
            h.extend(
                f.kind
                    .ops()
                    .columns(&f.name)
                    .iter()
                    .map(|c| format!("ref_{c}")),
            );
        }
        h.extend(s.tracking_error.iter().map(|(n, _)| format!("err_{n}")));
    }
    h
}

/// The CSV values of each factor of a configuration, in layout order.
fn columns(traj: &Trajectory, q: &[f64]) -> Vec<f64> {
    traj.layout
        .offsets()
        .flat_map(|(c, _, f)| f.kind.ops().column_values(&q[c..c + f.kind.config_len()]))
        .collect()
}

/// Write the trajectory as CSV.
pub fn write<W: std::io::Write>(traj: &Trajectory, w: W) -> csv::Result<()> {
    write_with_inputs(traj, &[], w)
}

/// Write the trajectory as CSV with the actuator commands (`Sample::inputs`) as columns
/// `u_<name>` after the others, one per name of `inputs` (the system's `input` items; none when
/// empty).
///
/// ```
/// use nhpid_runtime::{simulate, table, SimOptions, State, System, reference::HandSphere};
/// let sys = HandSphere::default();
/// let traj = simulate(&sys, &State::zeros(sys.layout()), &SimOptions::new(0.1).with_samples(2)).unwrap();
/// let mut buf = Vec::new();
/// table::write_with_inputs(&traj, &[], &mut buf).unwrap();
/// assert_eq!(String::from_utf8(buf).unwrap(), table::to_string(&traj));
/// ```
pub fn write_with_inputs<W: std::io::Write>(
    traj: &Trajectory,
    inputs: &[String],
    w: W,
) -> csv::Result<()> {
    let mut out = csv::Writer::from_writer(w);
    let mut head = header(traj);
    head.extend(inputs.iter().map(|n| format!("u_{n}")));
    out.write_record(head)?;
    let mut row: Vec<String> = Vec::new();
    for s in &traj.samples {
        row.clear();
        let q = columns(traj, &s.state.q);
        let reference = s
            .reference
            .as_deref()
            .map(|r| columns(traj, r))
            .unwrap_or_default();
        let nums = std::iter::once(s.t)
            .chain(q)
            .chain(s.state.v.iter().copied())
            .chain(s.state.z.iter().copied())
            .chain(std::iter::once(s.morse))
            .chain(s.lyapunov)
            .chain([
                s.control_norm,
                s.constraint_residual,
                s.integral_residual,
                s.orthogonality_error,
                s.kinetic_energy,
            ])
            .chain(reference)
            .chain(s.tracking_error.iter().map(|(_, e)| *e))
            .chain((0..inputs.len()).map(|i| s.inputs.get(i).copied().unwrap_or(f64::NAN)));
        row.extend(nums.map(|x| x.to_string()));
        out.write_record(&row)?;
    }
    out.flush()?;
    Ok(())
}

/// The trajectory as a CSV string.
pub fn to_string(traj: &Trajectory) -> String {
    let mut buf = Vec::new();
    write(traj, &mut buf).expect("writing CSV to memory cannot fail");
    String::from_utf8(buf).expect("CSV of numbers and names is UTF-8")
}
