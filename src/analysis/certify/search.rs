//! `certify --search`: constants `(α, β, γ, σ)` for which `W ≥ εN` and `Ẇ ≤ −εN` (or
//! `Ẇ ≤ −ε_W W − εN`) hold on a sample set, by linear programming (`W` and `Ẇ` are affine in the
//! constants), grown with the worst points the optimiser finds until no new violation appears,
//! then verified on fresh samples, at the targeted points and along simulated runs.
//!
//! The LP is solved by `microlp` (pure Rust, Apache-2.0, maintained fork of `minilp`).

use super::super::AnalysisError;
use super::super::probe::Probe;
use super::CertifyOptions;
use super::direct::{DirectCheck, direct_check};
use super::states::{Affine, St, big_n, from_vec};
use super::sup::describe_state;
use super::targeted::{critical_points, critical_targets, multistart, random_states};
use microlp::{ComparisonOp, OptimizationDirection, Problem};
use nhpid_runtime::{LyapunovConstants, State};

/// What decay the search asks of `Ẇ`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Decay {
    /// `Ẇ ≤ −ε N`, `N = |P_D grad V|² + |v|² + |z|²` (the Lemma's quadratic bound).
    Norm,
    /// `Ẇ ≤ −ε_W W − ε N` with the given `ε_W > 0` (exponential decay of `W`).
    W(f64),
}

/// How the search runs.
#[derive(Clone, Debug)]
pub struct SearchOptions {
    /// Which decay of `Ẇ` to ask for.
    pub decay: Decay,
    /// Initial random samples of `χ₀ × D × D`.
    pub samples: usize,
    /// Counterexample-guided rounds at most.
    pub rounds: usize,
    /// Fresh samples of the verification.
    pub verify_samples: usize,
    /// Bound on each constant (`0 ≤ c ≤ bound`).
    pub bound: f64,
}

impl Default for SearchOptions {
    /// `Ẇ ≤ −εN`, 200 samples, 8 rounds, 1000 fresh samples, constants in `[0, 100]`.
    fn default() -> SearchOptions {
        SearchOptions {
            decay: Decay::Norm,
            samples: 200,
            rounds: 8,
            verify_samples: 1000,
            bound: 100.0,
        }
    }
}

/// One round of the search.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Round {
    /// Samples in the LP of this round.
    pub samples: usize,
    /// The LP's margin `ε` on them.
    pub margin: f64,
    /// The LP's constants.
    pub constants: LyapunovConstants,
    /// Points added after this round (margin violated at them).
    pub added: usize,
}

/// A point where the search's conditions fail.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Obstruction {
    /// The state in words, for reports.
    pub at: String,
    /// The state.
    pub state: St,
    /// `N` there.
    pub n: f64,
    /// `W` and `Ẇ` there as affine functions of the constants.
    pub w_coeffs: Affine,
    /// Why: `"every candidate"` (the condition fails for all constants in the box) or
    /// `"active"` (binding at the best candidate the LP found) or `"verification"` (`Ẇ > 0`
    /// confirmed with the LP's constants off the samples).
    pub reason: String,
}

/// The outcome of `certify --search`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SearchReport {
    /// The decay asked for.
    pub decay: Decay,
    /// The bound on each constant.
    pub bound: f64,
    /// Constants with a positive margin on the final sample set, verified.
    pub found: bool,
    /// The LP's best constants and margin `ε` on the final sample set.
    pub constants: Option<LyapunovConstants>,
    /// That margin (NaN before any LP was solved).
    pub margin: f64,
    /// Samples before the counterexample rounds (random states and critical points).
    pub initial_samples: usize,
    /// Samples after them.
    pub final_samples: usize,
    /// What each round found.
    pub rounds: Vec<Round>,
    /// The direct check with the found constants on fresh samples, targeted points and runs.
    pub verification: Option<DirectCheck>,
    /// Where every candidate fails (or the binding points), when no constants were found.
    pub obstruction: Vec<Obstruction>,
}

/// A D-critical point as [`critical_points`] finds it.
type CriticalPoint = (Vec<f64>, f64, bool);

struct Row {
    state: St,
    aff: Affine,
    n: f64,
}

fn row_of(probe: &Probe, s: St) -> Result<Row, AnalysisError> {
    Ok(Row {
        aff: Affine::at(probe, &s)?,
        n: big_n(probe, &s)?,
        state: s,
    })
}

/// The decay condition of a row as `a·c + n·t ≤ b`.
fn rate_row(r: &Row, decay: Decay) -> ([f64; 4], f64, f64) {
    let ew = match decay {
        Decay::Norm => 0.0,
        Decay::W(e) => e,
    };
    let a = [0, 1, 2, 3].map(|i| r.aff.d[i] + ew * r.aff.w[i]);
    (a, r.n, -r.aff.d0 - ew * r.aff.w0)
}

/// `W ≥ tN` as `a·c + n·t ≤ b`.
fn w_row(r: &Row) -> ([f64; 4], f64, f64) {
    (r.aff.w.map(|x| -x), r.n, r.aff.w0)
}

/// Whether `a·c + n·t ≤ b` fails for every `c ∈ [0, bound]⁴` and `t ≥ 0`.
fn hopeless(a: &[f64; 4], b: f64, bound: f64) -> bool {
    let min: f64 = a.iter().map(|x| x.min(0.0) * bound).sum();
    min > b + 1e-12 * (1.0 + b.abs())
}

/// Solve the LP: maximise `t ∈ [−1, 1]` subject to both rows of every sample. `None` when the
/// LP is infeasible or the solver fails.
fn solve(rows: &[Row], decay: Decay, bound: f64) -> Option<([f64; 4], f64)> {
    let mut p = Problem::new(OptimizationDirection::Maximize);
    let c: Vec<_> = (0..4).map(|_| p.add_var(0.0, (0.0, bound))).collect();
    let t = p.add_var(1.0, (-1.0, 1.0));
    for r in rows {
        for (a, n, b) in [rate_row(r, decay), w_row(r)] {
            // Rows scaled to unit largest coefficient (the solver's tolerances are absolute).
            let s = a.iter().chain([&n, &b]).fold(0.0f64, |m, x| m.max(x.abs()));
            if s <= 1e-300 || !s.is_finite() {
                continue;
            }
            let mut terms: Vec<(microlp::Variable, f64)> =
                (0..4).map(|i| (c[i], a[i] / s)).collect();
            terms.push((t, n / s));
            p.add_constraint(terms, ComparisonOp::Le, b / s);
        }
    }
    let sol = p.solve().ok()?.into_solution().ok()?;
    Some(([0, 1, 2, 3].map(|i| sol.var_value(c[i])), sol.var_value(t)))
}

/// The violation of the margin `t` at a state for constants `c`: positive where violated.
fn violation(aff: &Affine, n: f64, c: &[f64; 4], t: f64, decay: Decay) -> f64 {
    let ew = match decay {
        Decay::Norm => 0.0,
        Decay::W(e) => e,
    };
    let rate = (aff.w_dot(c) + ew * aff.w(c)) / n + t;
    let w = t - aff.w(c) / n;
    rate.max(w)
}

/// Run the search (`opts` for χ₀, the radius, seeds and the verification's direct check), in
/// phases: the sample set, the equilibria no constants can satisfy, counterexample-guided
/// rounds of LPs, then the verification of the constants found (or the binding samples).
pub fn search(
    probe: &Probe,
    initial: &State,
    opts: &CertifyOptions,
    so: &SearchOptions,
    mu: f64,
) -> Result<SearchReport, AnalysisError> {
    let r = opts.radius;
    let (mut rows, points) = initial_rows(probe, opts, so)?;
    let initial_samples = rows.len();
    // The equilibria (N = 0 to round-off): Ẇ = 0 and W = k_P V there, whatever the constants.
    let tiny = 1e-12 * r * r;
    let mut report = SearchReport {
        decay: so.decay,
        bound: so.bound,
        found: false,
        constants: None,
        margin: f64::NAN,
        initial_samples,
        final_samples: initial_samples,
        rounds: Vec::new(),
        verification: None,
        obstruction: equilibrium_obstructions(probe, &rows, so, tiny),
    };
    if !report.obstruction.is_empty() {
        return Ok(report);
    }
    rows.retain(|row| row.n > tiny);
    let mut best = None;
    for _ in 0..so.rounds.max(1) {
        let Some((c, t)) = solve(&rows, so.decay, so.bound) else {
            break;
        };
        best = Some((c, t));
        let round = grow(probe, opts, so, &points, &mut rows, (c, t), tiny)?;
        let added = round.added;
        report.rounds.push(round);
        if added == 0 {
            break;
        }
    }
    report.final_samples = rows.len();
    let Some((c, t)) = best else {
        return Ok(report);
    };
    // A last solve on the grown set (when the loop stopped on the round limit).
    let (c, t) = if report.rounds.last().is_some_and(|r| r.added > 0) {
        solve(&rows, so.decay, so.bound).unwrap_or((c, t))
    } else {
        (c, t)
    };
    report.constants = Some(from_vec(c));
    report.margin = t;
    if t > 0.0 {
        verify(probe, initial, opts, so, mu, c, &mut report)?;
    } else {
        report.obstruction = active_obstructions(probe, &rows, (c, t), so.decay);
    }
    Ok(report)
}

/// The initial sample set: random states of `χ₀ × D × D`, and the D-critical points at rest
/// (equilibria: N = 0), which are returned too for the rounds' targeted searches.
fn initial_rows(
    probe: &Probe,
    opts: &CertifyOptions,
    so: &SearchOptions,
) -> Result<(Vec<Row>, Vec<CriticalPoint>), AnalysisError> {
    let mut rows: Vec<Row> =
        random_states(probe, &opts.domain, opts.radius, opts.seed, 7, so.samples)?
            .into_iter()
            .map(|s| row_of(probe, s))
            .collect::<Result<_, _>>()?;
    let points = critical_points(probe, &opts.domain, opts.critical_starts, opts.seed, 24)?;
    let k = probe.dim();
    for (q, _, _) in &points {
        rows.push(row_of(
            probe,
            St {
                q: q.clone(),
                v: vec![0.0; k],
                z: vec![0.0; k],
            },
        )?);
    }
    Ok((rows, points))
}

/// A sample as an obstruction, with why it is one.
fn obstruction_at(probe: &Probe, row: &Row, reason: &str) -> Obstruction {
    Obstruction {
        at: describe_state(probe, &row.state.q, &row.state.v, &row.state.z),
        state: row.state.clone(),
        n: row.n,
        w_coeffs: row.aff.clone(),
        reason: reason.into(),
    }
}

/// The samples at an equilibrium (`N ≤ tiny`) where a condition fails for every candidate in
/// the box: no constants can be found then (at most six, for the report).
fn equilibrium_obstructions(
    probe: &Probe,
    rows: &[Row],
    so: &SearchOptions,
    tiny: f64,
) -> Vec<Obstruction> {
    rows.iter()
        .filter(|row| {
            [rate_row(row, so.decay), w_row(row)]
                .iter()
                .any(|(a, n, b)| *n <= tiny && hopeless(a, *b, so.bound))
        })
        .take(6)
        .map(|row| obstruction_at(probe, row, "every candidate"))
        .collect()
}

/// One counterexample-guided round for the LP's constants `c` and margin `t`: the worst points
/// for them (from the worst samples, the targeted critical points and a multistart search)
/// that violate the margin are added to `rows`.
fn grow(
    probe: &Probe,
    opts: &CertifyOptions,
    so: &SearchOptions,
    points: &[CriticalPoint],
    rows: &mut Vec<Row>,
    (c, t): ([f64; 4], f64),
    tiny: f64,
) -> Result<Round, AnalysisError> {
    let r = opts.radius;
    let score = |s: &St| -> Result<f64, AnalysisError> {
        let aff = Affine::at(probe, s)?;
        let ew = match so.decay {
            Decay::Norm => 0.0,
            Decay::W(e) => e,
        };
        Ok(aff.w_dot(&c) + ew * aff.w(&c))
    };
    let targets = critical_targets(probe, points, r, &score)?;
    let mut worst: Vec<(f64, St)> = rows
        .iter()
        .map(|row| {
            (
                violation(&row.aff, row.n, &c, t, so.decay),
                row.state.clone(),
            )
        })
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut starts: Vec<St> = worst
        .iter()
        .take(opts.starts)
        .map(|w| w.1.clone())
        .collect();
    starts.extend(targets.iter().map(|t| t.worst.clone()));
    let mut added = 0;
    let mut fresh: Vec<St> = targets.into_iter().map(|t| t.worst).collect();
    fresh.extend(
        multistart(probe, &opts.domain, r, &starts, opts.refine_iters, &score)
            .into_iter()
            .map(|x| x.0),
    );
    for s in fresh {
        let row = row_of(probe, s)?;
        if row.n > tiny && violation(&row.aff, row.n, &c, t, so.decay) > 1e-9 {
            rows.push(row);
            added += 1;
        }
    }
    Ok(Round {
        samples: rows.len() - added,
        margin: t,
        constants: from_vec(c),
        added,
    })
}

/// The direct check of the constants `c` on fresh samples, targeted points and runs. A failed
/// verification shows its confirmed violations: the LP's margin was an artefact of the samples
/// there.
fn verify(
    probe: &Probe,
    initial: &State,
    opts: &CertifyOptions,
    so: &SearchOptions,
    mu: f64,
    c: [f64; 4],
    report: &mut SearchReport,
) -> Result<(), AnalysisError> {
    let mut vo = opts.clone();
    vo.seed = opts.seed.wrapping_add(1);
    vo.direct_samples = so.verify_samples;
    let v = direct_check(probe, initial, &vo, from_vec(c), false, mu)?;
    report.found = v.holds;
    report.obstruction = v
        .findings
        .iter()
        .filter(|f| f.confirmed)
        .take(6)
        .map(|f| {
            Ok(Obstruction {
                at: f.at.clone(),
                state: f.state.clone(),
                n: big_n(probe, &f.state)?,
                w_coeffs: Affine::at(probe, &f.state)?,
                reason: "verification".into(),
            })
        })
        .collect::<Result<_, AnalysisError>>()?;
    report.verification = Some(v);
    Ok(())
}

/// The binding samples at the LP's best candidate `(c, t)` with no positive margin: every
/// candidate fails on them jointly (at most six, worst first).
fn active_obstructions(
    probe: &Probe,
    rows: &[Row],
    (c, t): ([f64; 4], f64),
    decay: Decay,
) -> Vec<Obstruction> {
    let mut active: Vec<(f64, &Row)> = rows
        .iter()
        .map(|row| (violation(&row.aff, row.n, &c, t, decay), row))
        .collect();
    active.sort_by(|a, b| b.0.total_cmp(&a.0));
    active
        .into_iter()
        .filter(|(v, _)| *v > -1e-7)
        .take(6)
        .map(|(_, row)| obstruction_at(probe, row, "active"))
        .collect()
}
