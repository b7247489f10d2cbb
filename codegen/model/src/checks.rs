//! Numeric sanity of a model at sample configurations (deterministic), as spec diagnostics.
//!
//! The checker of the spec crate sees only syntax and structure; whether the metric is positive
//! definite on `D` or the constraints have full rank depends on values, so it is checked here on
//! a fixed set of configurations: the origin / identity, the spec's initial configuration, and
//! pseudo-random ones from a fixed seed.

// A check's error is the diagnostic a user reads, built once when a check fails: its size
// (spans, labels, notes) costs nothing on the success path that boxing it would speed up.
#![allow(clippy::result_large_err)]

use crate::blocks::Geometry;
use crate::symbols::StateSymbols;
use nalgebra::{DMatrix, SymmetricEigen};
use nhpid_spec::{Diagnostic, InitialValue, System, codes};
use nhpid_sym::HashMap;
use nhpid_sym::{Ctx, Id};

/// What the checks found out.
pub struct Report {
    pub metric_invertible: bool,
    pub warnings: Vec<Diagnostic>,
}

pub(crate) const SAMPLES: usize = 24;
pub(crate) const SEED: u64 = 0x6e68_7069_645f_6368;

/// SplitMix64: a tiny fixed-seed generator, so checks do not depend on an RNG crate's versioning.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Sample configurations as symbol values (origin, initial, then pseudo-random draws that
/// each factor kind makes for itself).
pub(crate) fn sample_configs(
    sys: &System,
    syms: &StateSymbols,
    count: usize,
    seed: u64,
) -> Vec<Vec<(Id, f64)>> {
    let mut rng = SplitMix(seed);
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        let mut vals = Vec::new();
        for (idx, fs) in syms.factors.iter().enumerate() {
            let desc = fs.kind.desc();
            let values = match (k, &sys.initial.config[idx]) {
                (0, _) => desc.identity(),
                (1, InitialValue::Scalar(x)) if fs.slots.len() == 1 => vec![*x],
                (1, InitialValue::Group(s)) if s.len() == fs.slots.len() => s.clone(),
                (1, _) => desc.identity(),
                _ => desc.sample(&mut |lo, hi| rng.uniform(lo, hi)),
            };
            vals.extend(fs.slots.iter().copied().zip(values));
        }
        out.push(vals);
    }
    out
}

pub(crate) fn describe(sys: &System, syms: &StateSymbols, vals: &HashMap<Id, f64>) -> String {
    let mut parts = Vec::new();
    for (f, fs) in sys.factors.iter().zip(&syms.factors) {
        match fs.slots.as_slice() {
            [s] => parts.push(format!("{} = {:.4}", f.name, vals[s])),
            slots => {
                let r: Vec<String> = slots.iter().map(|s| format!("{:.3}", vals[s])).collect();
                parts.push(format!("{} = [{}]", f.name, r.join(", ")))
            }
        }
    }
    parts.join(", ")
}

/// The checks with the spec's parameter defaults (warnings included).
pub fn run(
    ctx: &Ctx,
    sys: &System,
    syms: &StateSymbols,
    geo: &Geometry,
) -> Result<Report, Vec<Diagnostic>> {
    let params: Vec<f64> = sys.params.iter().map(|p| p.default.to_f64()).collect();
    run_with(ctx, sys, syms, geo, &params)
}

impl crate::Model {
    /// The spec's numeric checks (metric positive definite on `D`, constraints of full rank, `D`
    /// not `{0}`) with other parameter values, in the order of `system.params`: run-time values
    /// (`--set`, sampled parameters) must pass the same rules as the spec's defaults. Returns the
    /// errors, pointing at the spec items the values break.
    pub fn check_parameters(&self, values: &[f64]) -> Result<(), Vec<Diagnostic>> {
        run_with(
            self.ctx(),
            self.system(),
            self.syms(),
            self.geometry(),
            values,
        )?;
        let vals: HashMap<Id, f64> = self
            .syms()
            .params
            .iter()
            .copied()
            .zip(values.iter().copied())
            .collect();
        let env = |s: Id| vals.get(&s).copied().unwrap_or(f64::NAN);
        if let Some(tr) = self.tracking() {
            let a = &self.geometry().a;
            let v = crate::feasibility::worst_violation_at(
                self.ctx(),
                self.syms(),
                a,
                &tr.motion,
                values,
            );
            let d = v.and_then(|v| {
                crate::feasibility::diagnostic_for(self.system(), v, "these parameter values")
            });
            if let Some(d) = d.filter(|d| d.severity == nhpid_spec::Severity::Error) {
                return Err(vec![d]);
            }
        }
        for &d in self.divisors() {
            let x = self.ctx().eval(d, &env);
            if !(x.is_finite() && x != 0.0) {
                let route = self.route().name();
                let diag = Diagnostic::error(
                    codes::ROUTE_PIVOT_VANISHES,
                    format!("with these parameter values the {route} route divides by zero"),
                    self.system().name_span,
                )
                .with_note(&format!(
                    "its symbolic elimination divides by `{}`, which is {x} here (nonzero at the defaults, where the route was chosen)",
                    self.ctx().display(d)
                ))
                .with_help("force the `kkt` route (`--route kkt`, or `option projection = kkt;`), which divides by nothing symbolic");
                return Err(vec![diag]);
            }
        }
        Ok(())
    }
}

/// An orthonormal basis of `D = ker A` (columns), from the eigenvectors of the Euclidean
/// projector onto it; `None` when `A Aᵀ` is singular.
fn d_basis(a: &DMatrix<f64>, n: usize) -> Option<DMatrix<f64>> {
    if a.nrows() == 0 {
        return Some(DMatrix::identity(n, n));
    }
    let inv = (a * a.transpose()).try_inverse()?;
    let p = DMatrix::identity(n, n) - a.transpose() * inv * a;
    let p = (&p + p.transpose()) * 0.5;
    let eig = SymmetricEigen::new(p);
    let cols: Vec<_> = (0..n)
        .filter(|&k| eig.eigenvalues[k] > 0.5)
        .map(|k| eig.eigenvectors.column(k).into_owned())
        .collect();
    Some(DMatrix::from_columns(&cols).resize(n, cols.len(), 0.0))
}

fn run_with(
    ctx: &Ctx,
    sys: &System,
    syms: &StateSymbols,
    geo: &Geometry,
    param_values: &[f64],
) -> Result<Report, Vec<Diagnostic>> {
    let (n, m) = (geo.g.rows, geo.a.rows);
    if m > 0 && m == n {
        return Err(vec![no_admissible_velocity(sys, n, m)]);
    }
    let params: Vec<(Id, f64)> = syms
        .params
        .iter()
        .zip(param_values)
        .map(|(s, x)| (*s, *x))
        .collect();
    let mut warnings = Vec::new();
    let mut metric_invertible = true;
    // |P_D* dV| at each sample: if it vanishes at all of them, no point is a nondegenerate
    // critical point of V on D (every point is D-critical, `morse 0;` for instance).
    let mut max_projected_dv = 0.0f64;
    for (k, config) in sample_configs(sys, syms, SAMPLES, SEED)
        .into_iter()
        .enumerate()
    {
        let vals: HashMap<Id, f64> = config.into_iter().chain(params.iter().copied()).collect();
        let sample = Sample::new(ctx, geo, vals);
        if k == 0 {
            match sample.set_point(ctx, sys, syms, geo) {
                Err(d) => return Err(vec![d]),
                Ok(w) => warnings.extend(w),
            }
        }
        let at_sample = sample
            .finite(sys, syms)
            .and_then(|()| sample.full_rank(sys, syms))
            .and_then(|()| sample.positive_on_d(sys, syms));
        let projected = match at_sample {
            Err(d) => return Err(vec![d]),
            Ok(projected) => projected,
        };
        if projected.is_finite() {
            max_projected_dv = max_projected_dv.max(projected);
        }
        let gs = (&sample.g + sample.g.transpose()) * 0.5;
        if SymmetricEigen::new(gs).eigenvalues.min() <= 1e-10 * sample.scale() {
            metric_invertible = false;
        }
    }
    warnings.extend(model_warnings(sys, max_projected_dv, metric_invertible));
    Ok(Report {
        metric_invertible,
        warnings,
    })
}

/// The span of the first constraint (the system's name without one).
fn constraint_span(sys: &System) -> nhpid_spec::Span {
    sys.constraints
        .first()
        .map(|c| c.span)
        .unwrap_or(sys.name_span)
}

/// `m = n` constraints: `D = {0}`.
fn no_admissible_velocity(sys: &System, n: usize, m: usize) -> Diagnostic {
    let mut d = Diagnostic::error(
        codes::NO_ADMISSIBLE_VELOCITY,
        format!("the constraints leave no admissible velocity: {m} constraints on a {n}-dimensional frame"),
        constraint_span(sys),
    )
    .with_label("with these constraints D = {0}")
    .with_note("the controller acts on velocities in D; with D = {0} the system cannot move")
    .with_help("remove a constraint (each one removes a direction of motion)");
    for c in sys.constraints.iter().skip(1) {
        d = d.with_secondary(c.span, "");
    }
    d
}

/// The metric, the constraints and `dV` evaluated at one sample configuration.
struct Sample {
    vals: HashMap<Id, f64>,
    g: DMatrix<f64>,
    a: DMatrix<f64>,
    dv: Vec<f64>,
}

impl Sample {
    fn new(ctx: &Ctx, geo: &Geometry, vals: HashMap<Id, f64>) -> Sample {
        let (n, m) = (geo.g.rows, geo.a.rows);
        let env = |s: Id| vals.get(&s).copied().unwrap_or(0.0);
        let g = DMatrix::from_fn(n, n, |i, j| ctx.eval(geo.g.get(i, j), &env));
        let a = DMatrix::from_fn(m, n, |i, j| ctx.eval(geo.a.get(i, j), &env));
        let dv = geo.dv.iter().map(|&e| ctx.eval(e, &env)).collect();
        Sample { vals, g, a, dv }
    }

    fn scale(&self) -> f64 {
        self.g.amax().max(1e-300)
    }

    /// At the set point (the first sample): `V` and `dV` finite (an error otherwise), zero
    /// and critical (a warning otherwise, unless parameters place the set point).
    fn set_point(
        &self,
        ctx: &Ctx,
        sys: &System,
        syms: &StateSymbols,
        geo: &Geometry,
    ) -> Result<Option<Diagnostic>, Diagnostic> {
        let vals = &self.vals;
        let env = |s: Id| vals.get(&s).copied().unwrap_or(0.0);
        let norm = self.dv.iter().map(|x| x * x).sum::<f64>().sqrt();
        let v0 = ctx.eval(geo.morse, &env);
        let at = describe(sys, syms, vals);
        if !norm.is_finite() || !v0.is_finite() {
            return Err(Diagnostic::error(nhpid_spec::codes::MORSE_NOT_FINITE, "the Morse function or its differential is not finite at the origin / identity", sys.morse.span)
                .with_label("not finite at q = 0")
                .with_note(&format!("V = {v0}, |dV| = {norm} at {at}; the set point must be a smooth minimum of V"))
                .with_help("write V so that it is smooth at the set point, e.g. `x^2 + y^2` instead of `sqrt(x^2 + y^2)`"));
        }
        if (norm > 1e-9 || v0.abs() > 1e-9) && !parametrised_set_point(ctx, syms, geo, vals) {
            return Ok(Some(
                Diagnostic::warning(codes::MORSE_NOT_CRITICAL, "the origin / identity is not a zero and critical point of the Morse function", sys.morse.span)
                    .with_label("V ≠ 0 or dV ≠ 0 at q = 0")
                    .with_note(&format!("V = {v0:.6e}, |dV| = {norm:.3e} at {at}; the closed loop regulates to where P_D* dV = 0, which may not contain the origin, and the paper's error function vanishes at the set point (λ = sup |P_D grad V|²/(2V) needs V > 0 elsewhere)"))
                    .with_help("subtract the constant or shift the set point; a set point given by parameters (`(x - xr)^2`) is recognised when V and dV vanish at q = 0 with those parameters 0"),
            ));
        }
        Ok(None)
    }

    /// The metric and the constraints are finite here.
    fn finite(&self, sys: &System, syms: &StateSymbols) -> Result<(), Diagnostic> {
        if self.g.iter().chain(self.a.iter()).all(|x| x.is_finite()) {
            return Ok(());
        }
        Err(Diagnostic::error(
            codes::METRIC_NOT_PD_ON_D,
            "the metric or the constraints are not finite at a sample configuration",
            sys.metric.span(),
        )
        .with_note(&format!("at {}", describe(sys, syms, &self.vals))))
    }

    /// `A` has full row rank here.
    fn full_rank(&self, sys: &System, syms: &StateSymbols) -> Result<(), Diagnostic> {
        let (m, n) = (self.a.nrows(), self.a.ncols());
        if m == 0 {
            return Ok(());
        }
        let sv = self.a.clone().singular_values();
        let smax = sv.max();
        let smin = if m > n { 0.0 } else { sv.min() };
        if m <= n && smin > 1e-10 * smax.max(1.0) {
            return Ok(());
        }
        let mut d = Diagnostic::error(
            codes::CONSTRAINTS_RANK,
            "the constraints are not of full rank",
            constraint_span(sys),
        )
        .with_label("these constraint one-forms are linearly dependent")
        .with_note(&format!(
            "at {} the smallest singular value of A is {smin:.3e}",
            describe(sys, syms, &self.vals)
        ))
        .with_help("remove a dependent constraint, or check its coefficients");
        for c in sys.constraints.iter().skip(1) {
            d = d.with_secondary(c.span, "");
        }
        Err(d)
    }

    /// `G` is positive definite on `D` here; returns `|P_D* dV|` (in an orthonormal basis of
    /// `D`).
    fn positive_on_d(&self, sys: &System, syms: &StateSymbols) -> Result<f64, Diagnostic> {
        let n = self.g.nrows();
        // G restricted to D is Nᵀ G N for an orthonormal basis N of D = ker A.
        let basis = d_basis(&self.a, n).unwrap_or_else(|| DMatrix::identity(n, n));
        let gd = basis.transpose() * &self.g * &basis;
        let gd = (&gd + gd.transpose()) * 0.5;
        let on_d = SymmetricEigen::new(gd)
            .eigenvalues
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let scale = self.scale();
        if on_d > 1e-10 * scale {
            let dv = DMatrix::from_column_slice(n, 1, &self.dv);
            return Ok((basis.transpose() * dv).norm());
        }
        let indefinite = on_d < -1e-10 * scale;
        let (message, label, what) = if indefinite {
            (
                "the metric is indefinite on the constraint distribution D",
                "indefinite on D",
                "negative",
            )
        } else {
            (
                "the metric is not positive definite on the constraint distribution D",
                "singular on D",
                "zero",
            )
        };
        Err(
            Diagnostic::error(codes::METRIC_NOT_PD_ON_D, message, sys.metric.span())
                .with_label(label)
                .with_note(&format!(
                    "at {} the smallest eigenvalue of G restricted to D is {on_d:.3e} ({what}): some admissible velocity has {} kinetic energy",
                    describe(sys, syms, &self.vals),
                    if indefinite { "negative" } else { "zero" }
                ))
                .with_help("every admissible velocity needs positive kinetic energy: check the inertias"),
        )
    }
}

/// The warnings over all samples: no nondegenerate critical point on `D`, a degenerate metric.
fn model_warnings(sys: &System, max_projected_dv: f64, metric_invertible: bool) -> Vec<Diagnostic> {
    let mut warnings = Vec::new();
    if max_projected_dv <= 1e-12 {
        warnings.push(
            Diagnostic::warning(codes::MORSE_NO_CRITICAL_POINT, "the Morse function has no nondegenerate critical point on D", sys.morse.span)
                .with_label("P_D* dV = 0 at every sample configuration")
                .with_note(&format!("|P_D* dV| ≤ {max_projected_dv:.1e} at all {SAMPLES} sample configurations: every configuration is D-critical, so the proportional term never acts and `certify` cannot bound λ"))
                .with_help("give the Morse function a nondegenerate minimum at the set point, e.g. `0.5*(x^2 + y^2) + (1 - cos(theta))`"),
        );
    }
    if !metric_invertible {
        warnings.push(
            Diagnostic::warning(codes::DEGENERATE_METRIC, "the metric is degenerate (positive semi-definite)", sys.metric.span())
                .with_label("not invertible at some configurations")
                .with_note("the explicit ∇_v P_D*⊥ block and the paper's form of the constraint force need G⁻¹ and are not generated; projections, the PID law and the closed loop use the KKT route, which needs only G positive on D"),
        );
    }
    warnings
}

/// Whether a Morse function that is not zero and critical at q = 0 depends on parameters that
/// place its set point: with those parameters 0 it is (`(x - xr)^2` is at the origin for
/// `xr = 0`), so its set point is the parameters' choice, normal use and no mistake.
fn parametrised_set_point(
    ctx: &Ctx,
    syms: &StateSymbols,
    geo: &Geometry,
    vals: &HashMap<Id, f64>,
) -> bool {
    let used: Vec<Id> = syms
        .params
        .iter()
        .copied()
        .filter(|p| ctx.depends_on(geo.morse, *p))
        .collect();
    if used.is_empty() {
        return false;
    }
    let env = |s: Id| {
        if used.contains(&s) {
            0.0
        } else {
            vals.get(&s).copied().unwrap_or(0.0)
        }
    };
    let v0 = ctx.eval(geo.morse, &env);
    let norm = geo
        .dv
        .iter()
        .map(|&e| ctx.eval(e, &env).powi(2))
        .sum::<f64>()
        .sqrt();
    v0.abs() <= 1e-9 && norm <= 1e-9
}
