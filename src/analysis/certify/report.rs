//! The text report of a certificate, ending in its one verdict line.

use super::confirm::Finding;
use super::direct::DirectCheck;
use super::gains::GainCheck;
use super::search::{Decay, SearchReport};
use super::{Certificate, Verdict};
use crate::analysis::probe::RateSource;
use std::fmt::Write as _;

fn pct(x: f64) -> String {
    format!("{:.1}%", 100.0 * x)
}

fn write_check(out: &mut String, c: &GainCheck, applies: bool) {
    let g = &c.gains;
    let _ = writeln!(
        out,
        "      κ = {:.4} (δ = {:.4}, κ ∈ (0, 2/μ = {:.4}))",
        c.kappa,
        c.delta,
        if c.mu > 0.0 {
            2.0 / c.mu
        } else {
            f64::INFINITY
        }
    );
    let _ = writeln!(
        out,
        "      0 < k_D = {}: {}",
        g.kd,
        if c.kd_ok { "holds" } else { "FAILS" }
    );
    let _ = writeln!(
        out,
        "      0 < k_I = {} < k_D³(1−δ²)/μ = {:.4}: {} (margin {})",
        g.ki,
        c.ki_bound,
        if c.ki_margin > 0.0 && g.ki > 0.0 {
            "holds"
        } else {
            "FAILS"
        },
        pct(c.ki_margin)
    );
    let _ = writeln!(
        out,
        "      k_P = {} > {:.4}: {} (margin {})",
        g.kp,
        c.kp_bound,
        if c.kp_margin > 0.0 { "holds" } else { "FAILS" },
        pct(c.kp_margin)
    );
    let word = match (c.pass, applies) {
        (true, true) => "PASS",
        (false, true) => "FAIL",
        (true, false) => "conditions hold, but the theorem does not apply (no certificate)",
        (false, false) => "conditions fail (and the theorem does not apply)",
    };
    let _ = writeln!(out, "      => {word}");
}

fn write_finding(out: &mut String, f: &Finding, indent: &str) {
    let what = if f.kind == "w" { "W ≤ 0" } else { "Ẇ > 0" };
    let _ = writeln!(
        out,
        "{indent}{what}: W = {:.6e}, Ẇ = {:.6e} (Ẇ/N = {:.3e}) at {}",
        f.w, f.w_dot, f.ratio, f.at
    );
    let _ = writeln!(
        out,
        "{indent}  re-checked: round-off bound {:.2e}, central difference of W along the flow {:.6e} ± {:.1e} => {}",
        f.tolerance,
        f.w_dot_fd,
        f.fd_error,
        if f.confirmed {
            "CONFIRMED"
        } else {
            "withdrawn (within round-off)"
        }
    );
}

fn write_direct(out: &mut String, d: &DirectCheck, radius_note: &str) {
    let k = &d.constants;
    let _ = writeln!(
        out,
        "      α = {:.6}, β = {:.6}, γ = {:.6}, σ = {:.6} ({}; Ẇ by {}){radius_note}",
        k.alpha,
        k.beta,
        k.gamma,
        k.sigma,
        if d.derived {
            "the proof's: α = k_I/k_D², β = k_I/k_D, γ = k_I(k_I + k_P k_D)/k_D², σ = 2κk_I"
        } else {
            "given"
        },
        match d.rate_source {
            RateSource::Block => "the lyapunov_rate block",
            RateSource::CentralDifference => "central difference along the flow",
        }
    );
    let _ = writeln!(
        out,
        "      {} samples of χ₀ × D × D: W > 0 at {}, Ẇ ≤ 0 at {}",
        d.samples, d.w_positive, d.w_dot_nonpositive
    );
    if let Some(p) = &d.min_w {
        let _ = writeln!(out, "      min W = {:.4e} at {}", p.value, p.at);
    }
    if let Some(p) = &d.max_w_dot {
        let _ = writeln!(out, "      max Ẇ = {:.4e} at {}", p.value, p.at);
    }
    let positive = d.critical.iter().filter(|t| t.top_eigenvalue > 0.0).count();
    let _ = writeln!(
        out,
        "      targeted: {} D-critical points of χ₀; Ẇ's (v, z) form has a positive eigenvalue at {} of them",
        d.critical.len(),
        positive
    );
    if let Some(t) = d
        .critical
        .iter()
        .max_by(|a, b| a.top_eigenvalue.total_cmp(&b.top_eigenvalue))
    {
        let _ = writeln!(
            out,
            "        largest eigenvalue {:.4e} at {} (V = {:.4}{})",
            t.top_eigenvalue,
            t.at,
            t.morse,
            if t.local_min {
                ", a minimum of V on C"
            } else {
                ""
            }
        );
    }
    if let Some(w) = &d.worst {
        let _ = writeln!(
            out,
            "      optimiser ({} starts over χ₀ × D × D): largest Ẇ/N = {:.4e} (Ẇ = {:.4e}) at {}",
            d.starts, w.ratio, w.w_dot, w.at
        );
    }
    let confirmed = d.findings.iter().filter(|f| f.confirmed).count();
    if !d.findings.is_empty() {
        let _ = writeln!(
            out,
            "      {} state(s) with Ẇ > 0 or W ≤ 0 found, {} confirmed; the largest:",
            d.findings.len(),
            confirmed
        );
        for f in d.findings.iter().take(3) {
            write_finding(out, f, "        ");
        }
    }
    for r in &d.runs {
        match &r.error {
            Some(e) => {
                let _ = writeln!(out, "      run from {}: failed: {e}", r.initial);
            }
            None => {
                let _ = writeln!(
                    out,
                    "      run from {}: W {:.4e} → {:.4e}, {}, max Ẇ {:.3e}, final |P_D* dV| {:.2e}{}",
                    r.initial,
                    r.w_start,
                    r.w_end,
                    if r.w_monotone {
                        "monotone"
                    } else {
                        "NOT monotone"
                    },
                    r.max_w_dot,
                    r.converged_residual,
                    match (r.leaves_at, r.exceeds_radius_at) {
                        (Some(t), _) =>
                            format!("; LEAVES χ₀ at t = {t:.3} (the certificate covers χ₀ only)"),
                        (None, Some(t)) =>
                            format!("; |v| or |z| above the sampled radius from t = {t:.3}"),
                        (None, None) => String::new(),
                    }
                );
                if let Some(f) = &r.finding {
                    write_finding(out, f, "        along the run inside χ₀, ");
                }
                if let Some(rest) = &r.rest {
                    let _ = writeln!(out, "        comes to rest: {}", rest.describe());
                }
            }
        }
    }
}

fn write_search(out: &mut String, s: &SearchReport) {
    let decay = match s.decay {
        Decay::Norm => "W ≥ εN and Ẇ ≤ −εN, N = |P_D grad V|² + |v|² + |z|²".to_string(),
        Decay::W(e) => format!(
            "W ≥ εN and Ẇ ≤ −{}·W − εN",
            nhpid_runtime::number::compact(e)
        ),
    };
    let _ = writeln!(
        out,
        "  (3) search for constants (LP over samples, 0 ≤ α, β, γ, σ ≤ {}): {decay}",
        s.bound
    );
    let _ = writeln!(
        out,
        "      samples: {} initial (with the D-critical points at rest), {} after {} round(s) of counterexample-guided refinement",
        s.initial_samples,
        s.final_samples,
        s.rounds.len()
    );
    for (i, r) in s.rounds.iter().enumerate() {
        let _ = writeln!(
            out,
            "      round {}: {} samples, ε = {:.4e}, {} violating point(s) added",
            i + 1,
            r.samples,
            r.margin,
            r.added
        );
    }
    if let Some(c) = &s.constants {
        let _ = writeln!(
            out,
            "      best: α = {:.6}, β = {:.6}, γ = {:.6}, σ = {:.6}, margin ε = {:.4e}",
            c.alpha, c.beta, c.gamma, c.sigma, s.margin
        );
    }
    if let Some(v) = &s.verification {
        let _ = writeln!(
            out,
            "      verification with these constants (fresh samples, targeted points, runs):"
        );
        write_direct(out, v, "");
    }
    if !s.obstruction.is_empty() {
        let _ = writeln!(
            out,
            "      obstruction: no constants of this form with ε > 0 on this χ₀; the conditions fail at:"
        );
        for o in &s.obstruction {
            let _ = writeln!(
                out,
                "        {} ({}; N = {:.3e}, W = {:.4e} + c·{:?})",
                o.at,
                match o.reason.as_str() {
                    "every candidate" => "fails for every candidate",
                    "verification" => "Ẇ > 0 confirmed with the LP's constants",
                    _ => "binding at the LP's best candidate",
                },
                o.n,
                o.w_coeffs.w0,
                o.w_coeffs.w.map(|x| (x * 1e4).round() / 1e4)
            );
        }
    }
    let _ = writeln!(
        out,
        "      => {}",
        if s.found {
            "constants found and verified"
        } else {
            "NO constants found on this χ₀"
        }
    );
}

/// The text report of a certificate.
pub fn report(c: &Certificate) -> String {
    let mut out = String::new();
    let applies = c.not_applicable.is_empty();
    let _ = writeln!(out, "certify {}", c.system);
    let _ = writeln!(
        out,
        "  χ₀: {}   ({} samples, Nelder–Mead from the best {})",
        c.domain.join(", "),
        c.samples,
        c.refine
    );
    let _ = writeln!(out, "  min V on χ₀ (sampled)          {:.3e}", c.min_v);
    let _ = writeln!(
        out,
        "  λ = sup |P_D grad V|²/(2V)      {:.6}   at {}",
        c.lambda.value, c.lambda.at
    );
    let _ = writeln!(
        out,
        "  μ_sym = sup |eig sym B|_D       {:.6}   at {}",
        c.mu_sym.value, c.mu_sym.at
    );
    let _ = writeln!(
        out,
        "  μ_op  = sup ‖B‖_D               {:.6}   at {}",
        c.mu_op.value, c.mu_op.at
    );
    let _ = writeln!(
        out,
        "    (B(ζ, ξ) = ⟨ζ, ∇_ξ P_D grad V⟩ on D, relative to the metric)"
    );
    let g = &c.check.gains;
    let _ = writeln!(
        out,
        "  gains k_P = {}, k_D = {}, k_I = {}",
        g.kp, g.kd, g.ki
    );
    let _ = writeln!(out, "  (1) theorem thmcldinv with λ and μ = μ_op:");
    for why in &c.not_applicable {
        let _ = writeln!(out, "      the theorem does not apply: {why}");
    }
    write_check(&mut out, &c.check, applies);
    let _ = writeln!(out, "    with μ = μ_sym:");
    write_check(&mut out, &c.check_sym, applies);
    if let Some(cc) = &c.check_compare {
        let _ = writeln!(
            out,
            "    with the compared constants λ = {}, μ = {}:",
            cc.lambda, cc.mu
        );
        write_check(&mut out, cc, applies);
        let _ = writeln!(
            out,
            "      computed λ is {:.4}× the compared, computed μ_op {:.4}× (μ_sym {:.4}×)",
            c.lambda.value / cc.lambda,
            c.mu_op.value / cc.mu,
            c.mu_sym.value / cc.mu
        );
    }
    if let Some(p) = &c.proposal {
        let _ = writeln!(
            out,
            "    proposed gains: kp = {:.4}, kd = {}, ki = {:.4}  (re-checked: {}, margins k_I {}, k_P {})",
            p.gains.kp,
            p.gains.kd,
            p.gains.ki,
            if p.pass { "PASS" } else { "FAIL" },
            pct(p.ki_margin),
            pct(p.kp_margin)
        );
    }
    let _ = writeln!(
        out,
        "  (2) direct check of W > 0, Ẇ ≤ 0 on χ₀ × D × D{}:",
        if applies {
            ""
        } else {
            " (evidence only: the theorem does not apply)"
        }
    );
    write_direct(&mut out, &c.direct, "");
    let d = &c.direct;
    let lemma = if d.holds {
        "no violation found"
    } else if c.lemma_counterexample() {
        "COUNTEREXAMPLE: Ẇ > 0 confirmed inside χ₀ with the proof's constants while the gain conditions hold"
    } else {
        "violated (confirmed Ẇ > 0 or W ≤ 0 inside χ₀)"
    };
    let _ = writeln!(out, "      the Lemma (W > 0, Ẇ ≤ 0 on χ₀): {lemma}");
    let rested = d
        .runs
        .iter()
        .filter(|r| r.rest.as_ref().is_some_and(|p| p.residual <= 1e-8))
        .count();
    let at_min = d
        .runs
        .iter()
        .filter(|r| r.rest.as_ref().is_some_and(|p| p.minimum_of_v))
        .count();
    let _ = writeln!(
        out,
        "      the theorem's conclusion (runs converge to C): {} run(s), final |P_D* dV| ≤ {:.2e}; nearest points of C found for {}, {} of them a minimum of V",
        d.runs.len(),
        d.runs
            .iter()
            .map(|r| r.converged_residual)
            .fold(0.0f64, |m, x| if x.is_nan() { m } else { m.max(x) }),
        rested,
        at_min
    );
    if let Some(s) = &c.search {
        write_search(&mut out, s);
    }
    let word = match c.verdict {
        Verdict::Certified => "CERTIFIED",
        Verdict::Violation => "VIOLATION",
        Verdict::NotApplicable => "NOT APPLICABLE",
    };
    let _ = writeln!(
        out,
        "verdict: {word} (exit {}): {}",
        c.verdict.exit_code(),
        c.verdict_reason
    );
    out
}
