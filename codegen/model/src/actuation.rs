//! Whether the `input` items actuate the system on `D`, checked numerically at the same sample
//! configurations as [`crate::checks`].
//!
//! The inputs reach `D*` fully when no admissible velocity direction is invisible to all of them:
//! with `W` an orthonormal basis of `D = ker A`, the `k × (n − m)` matrix `B W` (rows `b_i`) must
//! have rank `n − m`. A direction `w = W ξ` with `B W ξ = 0` is one no input can push; the
//! covector that would push it is `G w ∈ D*`, which the diagnostic prints.

use crate::blocks::Geometry;
use crate::checks::{SAMPLES, SEED, describe, sample_configs};
use crate::symbols::StateSymbols;
use nalgebra::{DMatrix, SymmetricEigen};
use nhpid_spec::{Actuation, Diagnostic, System, codes};
use nhpid_sym::HashMap;
use nhpid_sym::{Ctx, Id};

/// What the actuation check found.
pub struct ActuationReport {
    /// The inputs span `D*` at every sample configuration (true without inputs: nothing to map).
    pub full: bool,
    pub warnings: Vec<Diagnostic>,
}

/// Relative size below which an eigenvalue of a Gram matrix `MᵀM` counts as zero: a singular
/// value of `M` below `10⁻⁶` of the largest. (The Gram matrix resolves singular values only to
/// about `√ε ≈ 10⁻⁸` of the largest: its null eigenvalues come out as round-off near
/// `ε·λ_max`, so a threshold below that would call an unreached direction reached.)
const GRAM_TOL: f64 = 1e-12;

/// Orthonormal basis (columns) of the eigenvectors of the symmetric positive semi-definite `s`
/// whose eigenvalues are at most `rel` times the largest, and the count of the others. The
/// tolerance is relative: the computed null eigenvalues of a Gram matrix are round-off of the
/// size of `ε·λ_max`, not zero.
fn small_eigenspace(s: DMatrix<f64>, rel: f64) -> (DMatrix<f64>, usize) {
    let n = s.nrows();
    if n == 0 {
        return (DMatrix::zeros(0, 0), 0);
    }
    let eig = SymmetricEigen::new((&s + s.transpose()) * 0.5);
    let top = eig.eigenvalues.iter().fold(0.0f64, |m, &x| m.max(x));
    let small: Vec<usize> = (0..n)
        .filter(|&i| eig.eigenvalues[i] <= rel * top || top == 0.0)
        .collect();
    let basis = DMatrix::from_fn(n, small.len(), |r, c| eig.eigenvectors[(r, small[c])]);
    (basis, n - small.len())
}

/// The eigenvectors of the `count` smallest eigenvalues of the symmetric `s`, as columns.
fn smallest_eigenvectors(s: DMatrix<f64>, count: usize) -> DMatrix<f64> {
    let n = s.nrows();
    if n == 0 || count == 0 {
        return DMatrix::zeros(n, 0);
    }
    let eig = SymmetricEigen::new((&s + s.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    DMatrix::from_fn(n, count, |r, c| eig.eigenvectors[(r, order[c])])
}

/// `(dx: 0.707, dy: -0.707, ...)`, the largest entry made positive.
fn covector_text(sys: &System, w: &[f64]) -> String {
    let names = sys.frame_names();
    let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
    let big = w
        .iter()
        .copied()
        .fold(0.0f64, |m, x| if x.abs() > m.abs() { x } else { m });
    let sign = if big < 0.0 { -1.0 } else { 1.0 };
    let parts: Vec<String> = names
        .iter()
        .zip(w)
        .map(|(n, x)| {
            let x = sign * x / norm;
            format!("{n}: {:.3}", if x.abs() < 5e-4 { 0.0 } else { x })
        })
        .collect();
    format!("({})", parts.join(", "))
}

pub fn check(
    ctx: &mut Ctx,
    sys: &System,
    syms: &StateSymbols,
    geo: &Geometry,
) -> Result<ActuationReport, Vec<Diagnostic>> {
    let (n, m, k) = (geo.g.rows, geo.a.rows, geo.b.rows);
    let partial = sys.options.actuation == Actuation::Partial;
    let mut report = ActuationReport {
        full: true,
        warnings: Vec::new(),
    };
    if k == 0 {
        return Ok(report);
    }
    let params: Vec<(Id, f64)> = syms
        .params
        .iter()
        .zip(&sys.params)
        .map(|(s, p)| (*s, p.default.to_f64()))
        .collect();
    let first = &sys.inputs[0];
    let located = |d: Diagnostic| {
        sys.inputs
            .iter()
            .skip(1)
            .fold(d, |d, i| d.with_secondary(i.form.span, ""))
    };
    for sample in sample_configs(sys, syms, SAMPLES, SEED) {
        let vals: HashMap<Id, f64> = sample.into_iter().chain(params.iter().copied()).collect();
        let env = |s: Id| vals.get(&s).copied().unwrap_or(0.0);
        let g = DMatrix::from_fn(n, n, |i, j| ctx.eval(geo.g.get(i, j), &env));
        let a = DMatrix::from_fn(m, n, |i, j| ctx.eval(geo.a.get(i, j), &env));
        let b = DMatrix::from_fn(k, n, |i, j| ctx.eval(geo.b.get(i, j), &env));
        let at = describe(sys, syms, &vals);
        if !b.iter().all(|x| x.is_finite()) {
            let d = Diagnostic::error(
                codes::UNDER_ACTUATED,
                "an input covector is not finite at a sample configuration",
                first.form.span,
            )
            .with_note(&format!("at {at}"));
            return Err(vec![located(d)]);
        }
        // D = ker A: the eigenvectors of the n − m smallest eigenvalues of AᵀA (all of R^n
        // without constraints). The rank check before this one established rank A = m; a
        // threshold on the null eigenvalues would have to beat their round-off.
        let n = a.ncols();
        let w = smallest_eigenvectors(a.transpose() * &a, n - a.nrows().min(n));
        let dim_d = w.ncols();
        let bw = &b * &w;
        let (unreached, rank) = small_eigenspace(bw.transpose() * &bw, GRAM_TOL);
        let dirs: Vec<String> = (0..unreached.ncols())
            .map(|c| {
                let wv = &w * unreached.column(c);
                let gw = &g * wv;
                covector_text(sys, gw.as_slice())
            })
            .collect();
        let span_note = format!(
            "at {at} the {k} input(s) span a {rank}-dimensional subspace of the {dim_d}-dimensional D*"
        );
        if !dirs.is_empty() {
            report.full = false;
            let unreached_note = format!(
                "no input reaches the direction(s) {} of D* (velocities in D that every input's covector annihilates)",
                dirs.join(", ")
            );
            if !partial {
                let d = Diagnostic::error(
                    codes::UNDER_ACTUATED,
                    "the inputs do not span D*: the system is under-actuated on D",
                    first.form.span,
                )
                .with_label("these inputs")
                .with_note(&span_note)
                .with_note(&unreached_note)
                .with_help("add an input that reaches those directions, or write `option actuation = partial;` to apply the law through a least-squares map (outside the paper's theorem)");
                return Err(vec![located(d)]);
            }
            if rank < k {
                let d = Diagnostic::error(
                    codes::UNDER_ACTUATED,
                    "the inputs are dependent on D and do not span D*: the least-squares actuation map is not unique",
                    first.form.span,
                )
                .with_label("these inputs")
                .with_note(&span_note)
                .with_help("remove an input that duplicates another on D");
                return Err(vec![located(d)]);
            }
            if report.warnings.is_empty() {
                let d = Diagnostic::warning(
                    codes::PARTIAL_ACTUATION,
                    "the inputs do not span D*: the paper's theorem does not cover this controller",
                    first.form.span,
                )
                .with_label("under-actuated on D")
                .with_note(&span_note)
                .with_note(&unreached_note)
                .with_note("the PID law is applied through the least-squares actuation map (in the metric's norm on D*); convergence is not guaranteed");
                report.warnings.push(located(d));
            }
        }
    }
    Ok(report)
}
