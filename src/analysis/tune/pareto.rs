//! The trade-off between speed and peak command: of the candidates whose objective is a
//! settling time (the quantile run settled by `t_end`), those that no other candidate beats on
//! both the settling time and the peak command (the most used limit, as a fraction of it).

use super::score::Score;

/// Indices of the non-dominated candidates, by increasing peak command (so by decreasing
/// settling time); of candidates with equal scores, the first.
pub fn front(candidates: &[Score]) -> Vec<usize> {
    let mut settled: Vec<usize> = (0..candidates.len())
        .filter(|&i| candidates[i].failed == 0 && candidates[i].settles)
        .collect();
    // A stable sort: equal candidates keep the search's order.
    settled.sort_by(|&a, &b| {
        let (a, b) = (&candidates[a], &candidates[b]);
        a.peak_use()
            .total_cmp(&b.peak_use())
            .then(a.objective.total_cmp(&b.objective))
    });
    let mut out: Vec<usize> = Vec::new();
    let mut fastest = f64::INFINITY;
    for i in settled {
        if candidates[i].objective < fastest {
            fastest = candidates[i].objective;
            out.push(i);
        }
    }
    out
}
