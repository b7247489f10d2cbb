//! The text report of a tuning.

use super::score::Score;
use super::{TuneReport, describe_state, gain_list};
use crate::analysis::certify::Verdict;
use std::fmt::Write as _;

fn objective_name(r: &TuneReport) -> String {
    if r.options.quantile >= 1.0 {
        "worst settling time".into()
    } else {
        format!("settling time at quantile {}", r.options.quantile)
    }
}

/// How a candidate settles, in words.
fn settling(r: &TuneReport, s: &Score) -> String {
    let runs = format!("{} of {} runs settled", s.settled, s.runs);
    if s.failed > 0 {
        format!("{runs}, {} failed", s.failed)
    } else if s.settles {
        format!("{} {:.3} s ({runs})", objective_name(r), s.objective)
    } else {
        format!("does not settle by t_end ({runs})")
    }
}

/// How a candidate uses its limits, in words.
fn limits_line(r: &TuneReport, s: &Score) -> String {
    let uses: Vec<String> = s
        .usage
        .iter()
        .map(|b| {
            format!(
                "peak |{}| = {:.4} ({:.1}%)",
                b.limit,
                b.peak,
                100.0 * b.usage
            )
        })
        .collect();
    let verdict = match r.options.max_saturated {
        Some(t) if s.violation > 0.0 => {
            format!(
                "saturated {:.3} s: MORE than the {t} s allowed",
                s.saturated
            )
        }
        Some(t) => format!("saturated {:.3} s, within the {t} s allowed", s.saturated),
        None if s.violation > 0.0 => "BEYOND the limits".into(),
        None => "within the limits".into(),
    };
    format!("{}: {verdict}", uses.join(", "))
}

/// The text summary: setting, the spec's gains and the tuned ones, the limits' worst-case use,
/// the certificate's verdict and the trade-off table.
pub fn report(r: &TuneReport, elapsed: Option<std::time::Duration>) -> String {
    let o = &r.options;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "tune {} ({}): {} initial states, seed {}, t_end {}, {}",
        r.system,
        r.spec,
        r.states.len(),
        o.seed,
        o.t_end,
        match o.sample_rate {
            Some(hz) => format!("controller sampled at {hz} Hz"),
            None => "continuous controller (commands checked at the report times)".into(),
        }
    );
    let _ = writeln!(out, "  box: {}", o.domain.describe().join(", "));
    for (name, g) in &o.gain_box {
        let _ = writeln!(out, "  gain box: {name} ∈ [{}, {}]", g.lo, g.hi);
    }
    let limits: Vec<String> = r
        .limits
        .iter()
        .map(|l| format!("|{}| ≤ {}", l.name, l.value))
        .collect();
    let _ = writeln!(
        out,
        "  limits: {} ({})",
        limits.join(", "),
        match o.max_saturated {
            Some(t) => format!("clipped; at most {t} s saturated per run"),
            None => "no command may exceed its limit".into(),
        }
    );
    let _ = writeln!(
        out,
        "  objective: the {} over the box (|P_D* dV| ≤ {} and |v| ≤ {} from then on to t_end)",
        objective_name(r),
        o.tol,
        o.tol
    );
    let _ = writeln!(
        out,
        "  searched {} candidates: a screen of {} seeded points and the spec's gains, Nelder–Mead from {} of them ({} iterations each){}",
        r.candidates.len(),
        o.budget.screen,
        o.budget.starts,
        o.budget.iterations,
        elapsed.map_or(String::new(), |e| format!(", {:.1} s", e.as_secs_f64()))
    );
    for (what, s) in [("spec's gains", &r.spec_gains), ("tuned gains ", &r.best)] {
        let _ = writeln!(
            out,
            "{what}  {}: {}",
            gain_list(&o.gain_box, &s.gains),
            settling(r, s)
        );
        let _ = writeln!(out, "                {}", limits_line(r, s));
    }
    let _ = writeln!(out, "worst-case use of the limits at the tuned gains:");
    for b in &r.best.usage {
        let _ = writeln!(
            out,
            "  |{}|: {:.4} ({:.1}% of {}) at t = {:.3} s from {} (state {})",
            b.limit,
            b.peak,
            100.0 * b.usage,
            r.limits
                .iter()
                .find(|l| l.name == b.limit)
                .map_or(f64::NAN, |l| l.value),
            b.t,
            describe_state(&r.dims, &r.states[b.state]),
            b.state
        );
    }
    let verdict = match r.certify.verdict {
        Some(Verdict::Certified) => "CERTIFIED",
        Some(Verdict::Violation) => "VIOLATION",
        Some(Verdict::NotApplicable) => "NOT APPLICABLE",
        None => "not given",
    };
    let _ = writeln!(
        out,
        "certify at the tuned gains: {verdict}: {}",
        r.certify.reason
    );
    out.push_str(&pareto_table(r));
    out
}

/// At most this many rows of the front are printed (the JSON has all of it).
pub const TABLE_ROWS: usize = 12;

/// `TABLE_ROWS` indices spread evenly over `0..n`, the first and the last among them.
fn spread(n: usize) -> Vec<usize> {
    if n <= TABLE_ROWS {
        return (0..n).collect();
    }
    let mut out: Vec<usize> = (0..TABLE_ROWS)
        .map(|k| (k * (n - 1) + (TABLE_ROWS - 1) / 2) / (TABLE_ROWS - 1))
        .collect();
    out.dedup();
    out
}

/// The trade-off as a table: the Pareto front, fastest last (at most [`TABLE_ROWS`] rows,
/// spread evenly along it).
pub fn pareto_table(r: &TuneReport) -> String {
    let mut out = String::new();
    let rows_shown = spread(r.pareto.len());
    let _ = writeln!(
        out,
        "trade-off (Pareto front of {} against the peak command: {} of {} candidates{}):",
        objective_name(r),
        r.pareto.len(),
        r.candidates.len(),
        if rows_shown.len() < r.pareto.len() {
            format!(", {} shown, all in --json", rows_shown.len())
        } else {
            String::new()
        }
    );
    let mut header: Vec<String> = r.options.gain_box.iter().map(|(n, _)| n.clone()).collect();
    header.push("settle (s)".into());
    header.extend(r.limits.iter().map(|l| format!("peak |{}|", l.name)));
    header.push("use".into());
    let rows: Vec<Vec<String>> = rows_shown
        .iter()
        .map(|&k| {
            let c = &r.candidates[r.pareto[k]];
            let mut row: Vec<String> = c.gains.iter().map(|g| format!("{g}")).collect();
            row.push(format!("{:.3}", c.objective));
            row.extend(c.usage.iter().map(|b| format!("{:.4}", b.peak)));
            row.push(format!("{:.1}%", 100.0 * c.peak_use()));
            row
        })
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|k| {
            rows.iter()
                .map(|row| row[k].chars().count())
                .chain([header[k].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect();
        format!("  {}\n", padded.join("  "))
    };
    out.push_str(&line(&header));
    for row in &rows {
        out.push_str(&line(row));
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn long_fronts_are_shown_evenly_with_both_ends() {
        assert_eq!(super::spread(3), vec![0, 1, 2]);
        let s = super::spread(30);
        assert_eq!((s.len(), s[0], s[s.len() - 1]), (super::TABLE_ROWS, 0, 29));
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }
}
