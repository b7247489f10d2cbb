//! What `nhpid simulate --sample-rate` adds to the report: the samples taken, the time each
//! limited command spent saturated, and a warning when `V` grew over the run.

use crate::interp::TapeSystem;
use nhpid_runtime::number::compact;
use nhpid_runtime::{SampledReport, SampledSystem, Saturation, System, Trajectory};

/// The report lines of a sampled run.
pub fn lines(
    sys: &TapeSystem,
    traj: &Trajectory,
    report: &SampledReport,
    limits: &Saturation,
) -> String {
    let mut out = format!(
        "  sampled      {} controller samples, h = {} s ({} Hz)\n",
        report.periods,
        compact(report.period),
        compact(1.0 / report.period)
    );
    if limits.limits.is_empty() {
        return out;
    }
    let inputs = sys.input_names();
    let names: Vec<String> = if inputs.is_empty() {
        sys.layout()
            .frame_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        inputs
    };
    let duration = traj.last().t;
    let parts: Vec<String> = limits
        .limits
        .iter()
        .map(|&(i, l)| {
            let t = report.saturated_time[i];
            format!(
                "{} {:.3} s ({:.1} %, |{}| ≤ {})",
                names[i],
                t,
                100.0 * t / duration,
                names[i],
                compact(l)
            )
        })
        .collect();
    out.push_str(&format!(
        "  saturated    {} of {} s\n",
        parts.join(", "),
        compact(duration)
    ));
    out
}

/// A warning when the Morse function (at the tracking error when tracking) ends above where it
/// started: a sampled or saturated loop that does not converge from this start, although it
/// stayed within the divergence bound.
pub fn growth_warning(traj: &Trajectory) -> Option<String> {
    let (first, last) = (&traj.samples[0], traj.last());
    (last.morse > first.morse * (1.0 + 1e-6) + 1e-12).then(|| {
        format!(
            "warning: V grew from {:.4e} at t = 0 to {:.4e} at t = {}: the sampled loop does not \
             converge from this start (saturated commands, or a period too long for its gains)",
            first.morse,
            last.morse,
            compact(last.t)
        )
    })
}
