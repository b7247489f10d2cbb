//! Whether the constraints allow the reference: `A(g_r(t)) ζ_r(t) = 0` on a time window. A
//! reference the constraints forbid cannot be tracked exactly (the tracking error cannot vanish).

use crate::matrix::Mat;
use crate::reference::ReferenceMotion;
use crate::symbols::StateSymbols;
use nhpid_spec::{Diagnostic, Severity, System, codes};
use nhpid_sym::{Ctx, Id};
use std::collections::HashMap;

/// The checked window `[0, WINDOW]` (seconds), sampled at `SAMPLES + 1` equally spaced times.
pub const WINDOW: f64 = 20.0;
/// The number of intervals of the window.
pub const SAMPLES: usize = 400;
/// A constraint counts as violated where `|Σ_k A_ik ζ_k| > TOLERANCE · |A_i| |ζ|` (Euclidean
/// norms of the row and of the frame components: the cosine of their angle, so rounding in a
/// value like `π/2` written as a decimal does not count).
pub const TOLERANCE: f64 = 1e-9;

/// The worst violation found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation {
    /// The time of the largest residual.
    pub time: f64,
    /// Its constraint (index into [`System::constraints`]).
    pub constraint: usize,
    /// `Σ_k A_ik(g_r) ζ_r,k` there (NaN when not finite).
    pub residual: f64,
}

/// Where the reference motion stops being finite: the first checked time, the factor, and
/// what is not finite there (`g_r`, `ζ_r` or `ζ̇_r`).
#[derive(Clone, Debug, PartialEq)]
pub struct NotFinite {
    /// The first time of the window where a value is not finite.
    pub time: f64,
    /// The factor's name.
    pub factor: String,
    /// `"the reference"`, `"its velocity"` or `"its acceleration"`.
    pub what: &'static str,
}

/// The first time on the window (parameter defaults) where `g_r`, `ζ_r` or `ζ̇_r` is not
/// finite, `None` when all three are finite at every checked time. Checked before the
/// constraints: a residual that is not finite says nothing about feasibility.
pub fn first_non_finite(
    ctx: &Ctx,
    sys: &System,
    syms: &StateSymbols,
    motion: &ReferenceMotion,
) -> Option<NotFinite> {
    let mut env: HashMap<Id, f64> = HashMap::new();
    for (s, p) in syms.params.iter().zip(&sys.params) {
        env.insert(*s, p.default.to_f64());
    }
    // the factor of each frame component
    let owner: Vec<usize> = sys
        .factors
        .iter()
        .enumerate()
        .flat_map(|(i, f)| std::iter::repeat_n(i, f.kind.frame_dim()))
        .collect();
    for step in 0..=SAMPLES {
        let time = WINDOW * step as f64 / SAMPLES as f64;
        env.insert(syms.time[0], time);
        let finite = |e: &Id| {
            ctx.eval(*e, &|s| env.get(&s).copied().unwrap_or(f64::NAN))
                .is_finite()
        };
        let found = |factor: usize, what| NotFinite {
            time,
            factor: sys.factors[factor].name.clone(),
            what,
        };
        if let Some(f) = motion.config.iter().position(|c| !c.iter().all(finite)) {
            return Some(found(f, "the reference"));
        }
        for (values, what) in [
            (&motion.velocity, "its velocity"),
            (&motion.acceleration, "its acceleration"),
        ] {
            if let Some(k) = values.iter().position(|e| !finite(e)) {
                return Some(found(owner[k], what));
            }
        }
    }
    None
}

/// [`codes::REFERENCE_NOT_FINITE`] at the `reference` item (an error under every
/// `option reference`: the run would fail there).
pub fn not_finite_diagnostic(sys: &System, n: &NotFinite) -> Option<Diagnostic> {
    let reference = sys.reference.as_ref()?;
    let at = if n.time == 0.0 {
        "at t = 0, where every run starts".to_string()
    } else {
        format!("at t = {}", n.time)
    };
    let what = if n.what == "the reference" {
        format!("the reference of `{}` is not finite {at}", n.factor)
    } else {
        format!(
            "the reference of `{}`: {} is not finite {at}",
            n.factor, n.what
        )
    };
    Some(
        Diagnostic::error(codes::REFERENCE_NOT_FINITE, what, reference.span)
            .with_label("reference set here")
            .with_note(&format!(
                "checked on t ∈ [0, {WINDOW}] at {} times with the parameter defaults (a division by t, ln(t) or sqrt(t - 1) is not finite at t = 0)",
                SAMPLES + 1
            ))
            .with_help("choose a reference that is finite, with its first two time derivatives, from t = 0 on (shift the time: 1/(1 + t), ln(1 + t))"),
    )
}

/// The largest violation of the constraints by the reference on the window (parameter
/// defaults), `None` when the reference is feasible there.
pub fn worst_violation(
    ctx: &Ctx,
    sys: &System,
    syms: &StateSymbols,
    a: &Mat,
    motion: &ReferenceMotion,
) -> Option<Violation> {
    let defaults: Vec<f64> = sys.params.iter().map(|p| p.default.to_f64()).collect();
    worst_violation_at(ctx, syms, a, motion, &defaults)
}

/// [`worst_violation`] with other parameter values (in the order of `System::params`): a
/// reference feasible at the defaults need not be at the values `--set` or a sweep gives.
pub fn worst_violation_at(
    ctx: &Ctx,
    syms: &StateSymbols,
    a: &Mat,
    motion: &ReferenceMotion,
    params: &[f64],
) -> Option<Violation> {
    let mut worst: Option<Violation> = None;
    for step in 0..=SAMPLES {
        let time = WINDOW * step as f64 / SAMPLES as f64;
        let mut env: HashMap<Id, f64> = HashMap::new();
        env.insert(syms.time[0], time);
        for (s, p) in syms.params.iter().zip(params) {
            env.insert(*s, *p);
        }
        let base = env.clone();
        let at = |e: Id, env: &HashMap<Id, f64>| {
            ctx.eval(e, &|s| env.get(&s).copied().unwrap_or(f64::NAN))
        };
        for (f, slots) in syms.factors.iter().zip(&motion.config) {
            for (s, e) in f.slots.iter().zip(slots) {
                env.insert(*s, at(*e, &base));
            }
        }
        let zeta: Vec<f64> = motion.velocity.iter().map(|e| at(*e, &base)).collect();
        for i in 0..a.rows {
            let row: Vec<f64> = (0..a.cols)
                .map(|k| at(a.data[i * a.cols + k], &env))
                .collect();
            let residual: f64 = row.iter().zip(&zeta).map(|(r, z)| r * z).sum();
            let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
            let scale = norm(&row) * norm(&zeta);
            let bad =
                !residual.is_finite() || residual.abs() > TOLERANCE * scale.max(f64::MIN_POSITIVE);
            let worse = match worst {
                None => true,
                Some(w) => {
                    !w.residual.is_nan() && (residual.is_nan() || residual.abs() > w.residual.abs())
                }
            };
            if bad && worse {
                worst = Some(Violation {
                    time,
                    constraint: i,
                    residual: if residual.is_finite() {
                        residual
                    } else {
                        f64::NAN
                    },
                });
            }
        }
    }
    worst
}

/// The diagnostic for a violation, at the `reference` item: an error, or a warning under
/// `option reference = infeasible_ok;`.
pub fn diagnostic(sys: &System, v: Violation) -> Option<Diagnostic> {
    diagnostic_for(sys, v, "the parameter defaults")
}

/// [`diagnostic`], saying which parameter values were checked.
pub fn diagnostic_for(sys: &System, v: Violation, values: &str) -> Option<Diagnostic> {
    let reference = sys.reference.as_ref()?;
    let constraint = sys.constraints.get(v.constraint)?;
    let (severity, code) = if sys.options.infeasible_reference_ok {
        (Severity::Warning, codes::REFERENCE_INFEASIBLE_ACCEPTED)
    } else {
        (Severity::Error, codes::REFERENCE_INFEASIBLE)
    };
    let what = if v.residual.is_nan() {
        format!("is not finite at t = {}", v.time)
    } else {
        format!("is {:.6e} at t = {}, not 0", v.residual, v.time)
    };
    let mut d = Diagnostic::new(
        severity,
        code,
        "the constraints forbid the reference: it cannot be tracked exactly",
        reference.span,
    )
    .with_label("reference set here")
    .with_secondary(
        constraint.span,
        &format!("A(g_r) ζ_r for this constraint {what}"),
    )
    .with_note(&format!(
        "checked on t ∈ [0, {WINDOW}] at {} times with {values}",
        SAMPLES + 1
    ));
    if !sys.options.infeasible_reference_ok {
        d = d.with_help(
            "choose a reference the constraints allow, or write `option reference = infeasible_ok;` to track it approximately",
        );
    }
    Some(d)
}
