//! The search over the gain box: a seeded screen of it, then Nelder–Mead from the best screened
//! points in the unit cube that maps log-uniformly onto the box (gains span decades, and a
//! relative change matters the same at every scale). Every evaluation is a pure function of the
//! gains, the starts are independent, and the candidates are collected in a fixed order, so the
//! result does not depend on the thread count.

use super::score::{Plan, Score, evaluate};
use crate::analysis::domain::Range;
use crate::analysis::optimize::maximize;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::cell::RefCell;

/// The gain box as the unit cube: coordinate `u ∈ [0, 1]` is `lo·(hi/lo)^u` (log-uniform) when
/// `lo > 0`, else `lo + u·(hi − lo)`. Points outside the cube are folded back into it (so a
/// Nelder–Mead simplex near a face keeps its volume), and gains are rounded to `digits`
/// significant digits, so that the gains reported are exactly the gains evaluated and written.
#[derive(Clone, Debug)]
pub struct GainSpace {
    /// One range per gain, in the gain box's order.
    pub ranges: Vec<Range>,
    /// Significant digits of the gains.
    pub digits: usize,
}

/// Fold a real number into `[0, 1]` (a triangle wave of period 2).
fn fold(u: f64) -> f64 {
    let r = u.rem_euclid(2.0);
    if r > 1.0 { 2.0 - r } else { r }
}

impl GainSpace {
    /// The gains at a point `u` of the unit cube (folded into it, rounded to `digits`).
    pub fn gains(&self, u: &[f64]) -> Vec<f64> {
        self.ranges
            .iter()
            .zip(u)
            .map(|(r, &u)| {
                let u = fold(u);
                let g = if r.lo > 0.0 {
                    r.lo * (r.hi / r.lo).powf(u)
                } else {
                    r.lo + u * r.width()
                };
                round_gain(r.clamp(g), self.digits)
            })
            .collect()
    }

    /// The unit-cube point of gains (clamped into the box).
    pub fn unit(&self, gains: &[f64]) -> Vec<f64> {
        self.ranges
            .iter()
            .zip(gains)
            .map(|(r, &g)| {
                let g = r.clamp(g);
                if r.width() == 0.0 {
                    0.0
                } else if r.lo > 0.0 {
                    (g / r.lo).ln() / (r.hi / r.lo).ln()
                } else {
                    (g - r.lo) / r.width()
                }
            })
            .collect()
    }
}

/// A gain as the decimal with `digits` significant digits that the spec will hold.
pub fn format_gain(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (digits as i32 - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// [`format_gain`] read back.
pub fn round_gain(x: f64, digits: usize) -> f64 {
    format_gain(x, digits).parse().unwrap_or(x)
}

/// How the search spends its evaluations.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Budget {
    /// Seeded points of the screen (besides the spec's own gains).
    pub screen: usize,
    /// Nelder–Mead starts from the best distinct screened points.
    pub starts: usize,
    /// Nelder–Mead iterations per start.
    pub iterations: usize,
}

/// Every candidate the search evaluated, in a fixed order: the spec's gains (clamped into the
/// box), the screen, then each start's evaluations in its order. `progress` is called once per
/// evaluated candidate.
pub fn search(
    plan: &Plan<'_>,
    space: &GainSpace,
    spec_gains: &[f64],
    budget: Budget,
    seed: u64,
    progress: Option<&(dyn Fn() + Sync)>,
) -> Vec<Score> {
    let d = space.ranges.len();
    // Its own stream of the seed: the initial states use streams 0, 1, ….
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(u64::MAX);
    let mut points = vec![space.unit(spec_gains)];
    points.extend((0..budget.screen).map(|_| (0..d).map(|_| rng.random::<f64>()).collect()));
    let tick = || {
        if let Some(f) = progress {
            f();
        }
    };
    let screened: Vec<Score> = points
        .par_iter()
        .map(|u| {
            let s = evaluate(plan, &space.gains(u));
            tick();
            s
        })
        .collect();
    let mut order: Vec<usize> = (0..screened.len()).collect();
    order.sort_by(|&a, &b| screened[a].rank().total_cmp(&screened[b].rank()));
    let mut starts: Vec<&Score> = Vec::new();
    for i in order {
        if starts.len() == budget.starts {
            break;
        }
        if starts.iter().all(|s| s.gains != screened[i].gains) {
            starts.push(&screened[i]);
        }
    }
    let runs: Vec<Vec<Score>> = starts
        .par_iter()
        .map(|start| {
            // Nelder–Mead revisits points (shrinks, rounding): remember every evaluation.
            let seen: RefCell<Vec<Score>> = RefCell::new(vec![(*start).clone()]);
            let f = |u: &[f64]| {
                let g = space.gains(u);
                if let Some(s) = seen.borrow().iter().find(|s| s.gains == g) {
                    return -s.rank();
                }
                let s = evaluate(plan, &g);
                tick();
                let r = s.rank();
                seen.borrow_mut().push(s);
                -r
            };
            let u0 = space.unit(&start.gains);
            maximize(&f, &u0, 0.15, budget.iterations);
            let mut out = seen.into_inner();
            out.remove(0);
            out
        })
        .collect();
    screened
        .into_iter()
        .chain(runs.into_iter().flatten())
        .collect()
}

/// The best candidate: the least [`Score::rank`], the first of equals.
pub fn best(candidates: &[Score]) -> Option<&Score> {
    candidates
        .iter()
        .reduce(|a, b| if b.rank() < a.rank() { b } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_are_short_decimals_that_read_back_exactly() {
        assert_eq!(format_gain(1.23456, 4), "1.235");
        assert_eq!(format_gain(0.0123456, 4), "0.01235");
        assert_eq!(format_gain(20.0, 4), "20");
        assert_eq!(format_gain(12345.6, 4), "12346");
        assert_eq!(round_gain(0.30000000000000004, 4), 0.3);
    }

    #[test]
    fn the_unit_cube_maps_log_uniformly_and_folds_back() {
        let space = GainSpace {
            ranges: vec![Range::new(1.0, 100.0), Range::new(0.0, 2.0)],
            digits: 4,
        };
        assert_eq!(space.gains(&[0.5, 0.5]), vec![10.0, 1.0]);
        assert_eq!(space.gains(&[1.5, -0.25]), space.gains(&[0.5, 0.25]));
        let u = space.unit(&[10.0, 1.0]);
        assert!((u[0] - 0.5).abs() < 1e-12 && (u[1] - 0.5).abs() < 1e-12);
    }
}
