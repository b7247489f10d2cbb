//! `nhpid certify` as a library: λ and μ of the paper's unicycle, the theorem's gain conditions,
//! proposed gains, and the direct check of W.

use nhpid::analysis::certify::{self, CertifyOptions, check_gains};
use nhpid::analysis::{Domain, Gains, Probe};
use nhpid::interp::initial_state;
use nhpid::runtime::System;

fn spec(text: &str) -> (Probe, nhpid::runtime::State) {
    let loaded =
        nhpid::load::model_from_source("<test>", text, &Default::default()).expect("spec loads");
    let probe = Probe::new(&loaded.model).expect("tapes");
    (probe, initial_state(loaded.model.system()))
}

fn unicycle() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid"))
        .expect("spec")
}

fn small(probe: &Probe) -> CertifyOptions {
    let mut o = CertifyOptions::new(Domain::default_for(probe.system().layout()));
    o.samples = 120;
    o.refine = 3;
    o.refine_iters = 150;
    o.direct_samples = 40;
    o.runs = 1;
    o.t_end = 3.0;
    o.critical_starts = 16;
    o.starts = 4;
    o
}

fn knife_edge() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/knife_edge_incline.nhpid"
    ))
    .expect("spec")
}

/// The stable branch: `θ` near 0, `x, y ∈ [-1, 1]`.
fn stable_branch(probe: &Probe) -> Domain {
    let b = |name: &str, lo: f64, hi: f64| (name.to_string(), nhpid::analysis::Range::new(lo, hi));
    Domain::with_ranges(
        probe.system().layout(),
        &[b("x", -1.0, 1.0), b("y", -1.0, 1.0), b("theta", -0.7, 0.7)],
        false,
    )
    .unwrap()
}

#[test]
fn unicycle_constants_and_the_papers_gains() {
    let (probe, x0) = spec(&unicycle());
    let mut o = small(&probe);
    o.compare = Some((4.0, 1.0));
    let c = certify::certify(&probe, &x0, &o).unwrap();
    // λ: |P_D grad V|² = (x c + y s)² + s² ≤ (x² + y²) + 2(1 − cos θ) = 2V, equality on y = θ = 0.
    assert!(
        (c.lambda.value - 1.0).abs() < 1e-6,
        "λ = {}",
        c.lambda.value
    );
    // μ on the box ±2: B = [[1, −x s + y c], [0, cos θ]] in the basis ((c, s, 0), (0, 0, 1)).
    let sym = |t: f64| {
        let (s, k) = t.sin_cos();
        (1.0 + k) / 2.0 + ((1.0 - k).powi(2) / 4.0 + (s.abs() + k.abs()).powi(2)).sqrt()
    };
    let best = (0..20000)
        .map(|i| sym(i as f64 * 1e-4 * std::f64::consts::PI))
        .fold(0.0, f64::max);
    assert!(
        c.mu_sym.value <= best + 1e-6 && c.mu_sym.value > best - 2e-2,
        "{} vs {best}",
        c.mu_sym.value
    );
    assert!(c.mu_op.value >= c.mu_sym.value - 1e-9);
    assert!(
        c.mu_op.value > 3.0 && c.mu_op.value < 3.2,
        "μ_op = {}",
        c.mu_op.value
    );
    assert!(c.check.pass && c.check_sym.pass, "{}", certify::report(&c));
    let paper = c.check_compare.as_ref().unwrap();
    assert!(paper.pass && paper.lambda == 4.0 && paper.mu == 1.0);
    assert!(c.proposal.is_none());
    assert!(c.direct.w_positive == c.direct.samples);
    assert!(
        c.direct
            .runs
            .iter()
            .all(|r| r.error.is_none() && r.w_monotone)
    );
    // The proof's constants: α = k_I/k_D², β = k_I/k_D, γ = k_I(k_I + k_P k_D)/k_D², σ = 2κk_I.
    let k = &c.direct.constants;
    assert!(c.direct.derived);
    assert_eq!((k.alpha, k.beta, k.gamma), (0.125, 0.25, 5.0625));
    assert!((k.sigma - 2.0 * c.check.kappa * 0.5).abs() < 1e-15);
    // The saddle (0, 0, π) of C is in the default χ₀: B = diag(1, −1) there, and no constants
    // make Ẇ's (v, z) form negative definite, so the targeted search finds Ẇ > 0, confirmed.
    assert!(c.lemma_counterexample(), "{}", certify::report(&c));
    let f = c.direct.findings.iter().find(|f| f.confirmed).unwrap();
    assert!(
        f.w_dot > 1e3 * f.tolerance
            && (f.w_dot_fd - f.w_dot).abs() < 1e-6 * f.w_dot.abs().max(1e-3)
    );
    assert_eq!(c.verdict, certify::Verdict::Violation);
    let report = certify::report(&c);
    assert!(
        report
            .lines()
            .last()
            .unwrap()
            .starts_with("verdict: VIOLATION (exit 1)"),
        "{report}"
    );
}

#[test]
fn knife_edge_on_the_stable_branch_is_certified_and_the_search_finds_constants() {
    let (probe, x0) = spec(&knife_edge());
    let mut o = small(&probe);
    o.domain = stable_branch(&probe);
    o.search = Some(certify::SearchOptions {
        samples: 150,
        rounds: 8,
        verify_samples: 120,
        ..Default::default()
    });
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let report = certify::report(&c);
    assert_eq!(c.verdict, certify::Verdict::Certified, "{report}");
    assert!(
        c.direct.critical.iter().all(|t| t.top_eigenvalue < 0.0),
        "{report}"
    );
    // The spec's start (θ = 0.6) is inside this χ₀; where it comes to rest is a point of C.
    let rest = c.direct.runs[0].rest.as_ref().unwrap();
    assert!(rest.residual <= 1e-8 && rest.q[0].abs() < 1e-6 && rest.q[2].abs() < 1e-6);
    let s = c.search.as_ref().unwrap();
    assert!(s.found && s.margin > 0.0, "{report}");
    let v = s.verification.as_ref().unwrap();
    assert!(
        v.holds && v.samples == 120 && !v.critical.is_empty(),
        "{report}"
    );
}

#[test]
fn knife_edge_on_the_default_box_has_no_constants() {
    let (probe, x0) = spec(&knife_edge());
    let mut o = small(&probe);
    o.search = Some(certify::SearchOptions {
        samples: 80,
        rounds: 3,
        verify_samples: 80,
        ..Default::default()
    });
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let report = certify::report(&c);
    assert!(c.check.pass && c.lemma_counterexample(), "{report}");
    // The worst D-critical point is on the unstable branch θ = π.
    let t = c
        .direct
        .critical
        .iter()
        .max_by(|a, b| a.top_eigenvalue.total_cmp(&b.top_eigenvalue))
        .unwrap();
    assert!(t.top_eigenvalue > 0.0 && (t.q[2].abs() - std::f64::consts::PI).abs() < 1e-6);
    let s = c.search.as_ref().unwrap();
    assert!(!s.found && !s.obstruction.is_empty(), "{report}");
    assert!(report.contains("NO constants found on this χ₀"), "{report}");
}

#[test]
fn exponential_decay_of_w_is_obstructed_by_the_critical_line() {
    let (probe, x0) = spec(&unicycle());
    let mut o = small(&probe);
    o.domain = stable_branch(&probe);
    o.direct_samples = 10;
    o.search = Some(certify::SearchOptions {
        decay: certify::Decay::W(0.01),
        samples: 40,
        rounds: 2,
        verify_samples: 40,
        ..Default::default()
    });
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let s = c.search.as_ref().unwrap();
    // At rest on C away from the minimum, Ẇ = 0 < −ε k_P V for every candidate.
    assert!(!s.found && s.constants.is_none());
    assert!(
        s.obstruction
            .iter()
            .all(|o| o.reason == "every candidate" && o.n < 1e-12)
    );
    assert!(s.obstruction.iter().any(|o| o.w_coeffs.w0 > 0.0));
}

#[test]
fn uncompensated_potential_is_not_applicable_but_still_checked() {
    let text = knife_edge().replace(
        "initial",
        "option compensate_potential = false;\n    initial",
    );
    let (probe, x0) = spec(&text);
    let mut o = small(&probe);
    o.domain = stable_branch(&probe);
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let report = certify::report(&c);
    assert_eq!(c.verdict, certify::Verdict::NotApplicable, "{report}");
    assert_eq!(c.verdict.exit_code(), 2);
    assert!(!report.contains("=> PASS"), "{report}");
    assert!(report.contains("compensate_potential"), "{report}");
    assert!(c.direct.samples > 0 && !c.direct.runs.is_empty());
    // The command line too (it once printed `=> PASS` and exited 0 here).
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("uncompensated.nhpid");
    std::fs::write(&path, &text).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args([
            "certify",
            path.to_str().unwrap(),
            "--json",
            "--samples",
            "40",
        ])
        .args(["--direct-samples", "10", "--runs", "1", "--t-end", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["verdict"], "not_applicable");
}

#[test]
fn certify_flags_out_of_range_are_errors() {
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/unicycle.nhpid");
    for args in [
        &["--radius=-1"][..],
        &["--radius", "-1"],
        &["--samples", "0"],
        &["--direct-samples", "0"],
        &["--t-end", "0"],
        &["--search", "--decay", "w:-1"],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_nhpid"))
            .arg("certify")
            .arg(spec)
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("range") || err.contains("needs a rate"),
            "{args:?}: {err}"
        );
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn too_small_kp_fails_with_a_margin_and_the_proposal_passes() {
    let text = unicycle().replace("kp = 20", "kp = 0.1");
    let (mut probe, x0) = spec(&text);
    let o = small(&probe);
    let c = certify::certify(&probe, &x0, &o).unwrap();
    assert!(!c.check.pass);
    assert!(c.check.kp_margin < 0.0, "{:?}", c.check);
    let report = certify::report(&c);
    assert!(report.contains("FAILS (margin -"), "{report}");
    let p = c.proposal.expect("a proposal");
    assert!(p.pass && p.gains.kd == 2.0 && p.gains.kp > 0.1);
    // Re-certify with the proposed gains.
    for (name, v) in [("kp", p.gains.kp), ("ki", p.gains.ki)] {
        probe.system_mut().set_param(name, v).unwrap();
    }
    let again = certify::certify(&probe, &x0, &o).unwrap();
    assert!(again.check.pass, "{}", certify::report(&again));
}

#[test]
fn gain_conditions_table() {
    #[track_caller]
    fn case(kp: f64, kd: f64, ki: f64, lambda: f64, mu: f64, pass: bool) {
        let c = check_gains(Gains { kp, kd, ki }, lambda, mu);
        assert_eq!(c.pass, pass, "{c:?}");
        assert!(c.kappa > 0.0 && (mu == 0.0 || c.kappa < 2.0 / mu));
    }
    case(20.0, 2.0, 0.5, 4.0, 1.0, true);
    case(20.0, 2.0, 9.0, 4.0, 1.0, false); // k_I above k_D³/μ = 8
    case(0.1, 2.0, 0.5, 4.0, 1.0, false); // k_P below 2κk_D² for every admissible κ
    case(20.0, -1.0, 0.5, 4.0, 1.0, false);
    case(20.0, 2.0, 0.0, 4.0, 1.0, false); // 0 < k_I is required
    case(20.0, 2.0, 0.5, 0.0, 1.0, true); // λ = 0: only 2κk_D² < k_P
}

#[test]
fn exact_w_dot_matches_a_central_difference() {
    use nhpid::analysis::probe::RateSource;
    use nhpid::runtime::LyapunovConstants;
    let (probe, _) = spec(&unicycle());
    assert_eq!(probe.rate_source(), RateSource::Block);
    let c = LyapunovConstants {
        alpha: 0.3,
        beta: 0.2,
        gamma: 2.0,
        sigma: 0.1,
    };
    for (q, v, z) in [
        ([0.3f64, -0.7, 1.1], [0.5, 0.2], [-0.4, 0.3]),
        ([-1.5, 0.4, -2.6], [-1.0, 0.7], [0.2, 0.9]),
    ] {
        // v = a (cos θ, sin θ, 0) + b (0, 0, 1) ∈ D, likewise z.
        let d = |w: [f64; 2]| vec![w[0] * q[2].cos(), w[0] * q[2].sin(), w[1]];
        let (v, z) = (d(v), d(z));
        let exact = probe.lyapunov_rate_exact(&q, &v, &z, &c).unwrap();
        let fd = probe.lyapunov_rate_fd(&q, &v, &z, &c).unwrap();
        assert!(
            (exact - fd).abs() < 1e-6 * (1.0 + exact.abs()),
            "{exact} vs {fd}"
        );
    }
}

#[test]
fn where_a_run_comes_to_rest() {
    let (probe, _) = spec(&unicycle());
    // Near the origin: the nearest point of C is the minimum of V.
    let r = certify::rest_point(&probe, &[1e-3, 0.0, 1e-3]);
    assert!(
        r.residual <= 1e-8 && r.minimum_of_v && r.morse < 1e-10,
        "{r:?}"
    );
    // Near (0, 0.3, 0): a point of C, not a minimum of V (dV = (0, y, 0) ≠ 0 there).
    let r = certify::rest_point(&probe, &[1e-3, 0.3, 2e-3]);
    assert!(
        r.residual <= 1e-8 && !r.minimum_of_v && r.q[0].abs() < 1e-8,
        "{r:?}"
    );
    assert!(r.describe().contains("NOT a minimum of V"));
    // Near the saddle (0, 0, π): dV = 0 but V has no minimum there.
    let r = certify::rest_point(&probe, &[1e-3, 1e-3, 3.1]);
    assert!(!r.minimum_of_v && r.hessian_min < 0.0, "{r:?}");
    // simulate says it too (at t = 30, where the run is at rest).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nhpid"))
        .args(["simulate", "specs/unicycle.nhpid", "--t-end", "30"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("comes to rest: nearest D-critical point")
            && text.contains("NOT a minimum of V"),
        "{text}"
    );
}

#[test]
fn unicycle_search_finds_constants_on_the_stable_branch_only() {
    let (probe, x0) = spec(&unicycle());
    let search = certify::SearchOptions {
        samples: 200,
        rounds: 10,
        verify_samples: 120,
        ..Default::default()
    };
    let mut o = small(&probe);
    o.domain = stable_branch(&probe);
    o.starts = 8;
    o.refine_iters = 200;
    o.search = Some(search.clone());
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let s = c.search.as_ref().unwrap();
    assert!(s.found && s.margin > 0.0, "{}", certify::report(&c));
    let k = s.constants.unwrap();
    assert!(
        [k.alpha, k.beta, k.gamma, k.sigma]
            .iter()
            .all(|x| *x >= 0.0 && *x <= 100.0)
    );
    // On the default box the saddle branch θ = π defeats every candidate.
    let mut o = small(&probe);
    o.search = Some(certify::SearchOptions {
        samples: 80,
        rounds: 3,
        verify_samples: 80,
        ..search
    });
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let s = c.search.as_ref().unwrap();
    assert!(
        !s.found && !s.obstruction.is_empty(),
        "{}",
        certify::report(&c)
    );
}

/// One wheel of the differential drive under `option actuation = partial`: the theorem assumes
/// the control force is applied as computed, so the verdict is "does not apply", naming why.
#[test]
fn an_under_actuated_spec_is_not_applicable() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/diffdrive.nhpid"
    ))
    .unwrap();
    let text = src
        .lines()
        .filter(|l| !l.trim_start().starts_with("input tau_l"))
        .collect::<Vec<_>>()
        .join("\n")
        .replace(
            "    initial",
            "    option actuation = partial;\n    initial",
        );
    let (probe, x0) = spec(&text);
    assert!(
        probe
            .theorem_exceptions()
            .iter()
            .any(|e| e.contains("do not span D*")),
        "{:?}",
        probe.theorem_exceptions()
    );
    let mut o = small(&probe);
    o.domain = stable_branch(&probe);
    let c = certify::certify(&probe, &x0, &o).unwrap();
    let report = certify::report(&c);
    assert_eq!(c.verdict, certify::Verdict::NotApplicable, "{report}");
    assert!(!report.contains("=> PASS"), "{report}");
}
