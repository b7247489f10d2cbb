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
    (probe, initial_state(&loaded.model.system))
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
    o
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
