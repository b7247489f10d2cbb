//! The gain certificate: the paper's constants `λ`, `μ` over `χ₀`, its main theorem's gain
//! conditions (`thmcldinv`) with margins and proposed gains, a direct check of `W` and `Ẇ` with
//! the constants the proof prescribes (random samples, a targeted search where `Ẇ` is weakest,
//! simulated runs; every violation re-checked against round-off), an optional search for
//! constants that work, and one verdict.
//!
//! Modules by job: [`gains`] (the theorem's conditions and the proof's constants), [`sup`]
//! (`λ`, `μ`), [`states`] (the state space and `W`, `Ẇ` as affine functions of the constants),
//! [`targeted`] (where `Ẇ` is weakest), [`confirm`] (round-off), [`direct`] (the direct check),
//! [`search`] (the LP), [`rest`] (where a run comes to rest), [`report`] (text).

pub mod confirm;
pub mod direct;
pub mod gains;
pub mod report;
pub mod rest;
pub mod search;
pub mod states;
pub mod sup;
pub mod targeted;

pub use direct::{DirectCheck, RunCheck, StatePoint, check_run};
pub use gains::{GainCheck, Gains, check_gains, default_constants, proof_constants, propose_gains};
pub use report::report;
pub use rest::{RestPoint, rest_point};
pub use search::{Decay, SearchOptions, SearchReport};
pub use sup::{Extremum, describe_config, lambda_at, mu_at, sup_of};

use super::AnalysisError;
use super::domain::Domain;
use super::probe::Probe;
use nhpid_runtime::{LyapunovConstants, State, System};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How [`certify`] samples and checks.
#[derive(Clone, Debug)]
pub struct CertifyOptions {
    /// The compact set `χ₀` of configurations.
    pub domain: Domain,
    /// Deterministic samples of `χ₀` for each supremum.
    pub samples: usize,
    /// Nelder–Mead refinements, started from the best samples.
    pub refine: usize,
    /// Iterations of each refinement (and of each start of the targeted search).
    pub refine_iters: usize,
    /// The random seed of every sample and start (same seed, same certificate).
    pub seed: u64,
    /// Constants of `W`; `None` takes the proof's (see [`proof_constants`]).
    pub lyapunov: Option<LyapunovConstants>,
    /// Samples of `χ₀ × D × D` for the direct check.
    pub direct_samples: usize,
    /// Largest `|ζ|` (metric norm) of the sampled velocities and integral errors; the checked
    /// set is `χ₀` with `|v|, |z| ≤ radius`.
    pub radius: f64,
    /// Starts of `critical`'s search for the D-critical points of `χ₀`.
    pub critical_starts: usize,
    /// Nelder–Mead starts of the targeted search from the best samples (besides the critical
    /// points' worst directions).
    pub starts: usize,
    /// Simulated runs for the direct check (the spec's initial state, then random ones at rest).
    pub runs: usize,
    /// The horizon of the simulated runs, seconds.
    pub t_end: f64,
    /// Safety factor of proposed gains.
    pub safety: f64,
    /// Constants `(λ, μ)` claimed elsewhere (the paper's unicycle: `(4, 1)`), checked beside ours.
    pub compare: Option<(f64, f64)>,
    /// Search for constants that work (`certify --search`).
    pub search: Option<SearchOptions>,
}

impl CertifyOptions {
    /// Defaults on a domain: 300 samples, 4 refinements of 200 iterations, seed 0, 200 direct
    /// samples of radius 1, 32 critical starts, 8 optimiser starts, 3 runs to `t = 10`, safety
    /// factor 1.5, no search.
    pub fn new(domain: Domain) -> CertifyOptions {
        CertifyOptions {
            domain,
            samples: 300,
            refine: 4,
            refine_iters: 200,
            seed: 0,
            lyapunov: None,
            direct_samples: 200,
            radius: 1.0,
            critical_starts: 32,
            starts: 8,
            runs: 3,
            t_end: 10.0,
            safety: 1.5,
            compare: None,
            search: None,
        }
    }
}

/// The one verdict of a certificate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The theorem applies, its conditions hold, and the direct check found no violation.
    Certified,
    /// The theorem's conditions fail, or a confirmed violation of `W > 0`, `Ẇ ≤ 0` on `χ₀`.
    Violation,
    /// The theorem's hypotheses exclude this closed loop.
    NotApplicable,
}

impl Verdict {
    /// The exit status: 0 certified, 1 violation, 2 not applicable.
    pub fn exit_code(self) -> u8 {
        match self {
            Verdict::Certified => 0,
            Verdict::Violation => 1,
            Verdict::NotApplicable => 2,
        }
    }
}

/// The full certificate.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Certificate {
    /// The system's name.
    pub system: String,
    /// `χ₀`, one `NAME=LO:HI` per axis.
    pub domain: Vec<String>,
    /// Configurations sampled for `λ` and `μ`.
    pub samples: usize,
    /// The best samples refined by local search.
    pub refine: usize,
    /// The largest `λ(q)` over `χ₀`.
    pub lambda: Extremum,
    /// Largest `|eigenvalue|` of the symmetrised `B` relative to the metric on `D`.
    pub mu_sym: Extremum,
    /// Largest operator norm of `B` relative to the metric on `D` (bounds every use of `μ`).
    pub mu_op: Extremum,
    /// Smallest `V` seen (a D-polar Morse function has minimum 0).
    pub min_v: f64,
    /// The theorem with `λ` and `μ = mu_op`.
    pub check: GainCheck,
    /// The theorem with `μ = mu_sym`.
    pub check_sym: GainCheck,
    /// The theorem with the compared constants, if any.
    pub check_compare: Option<GainCheck>,
    /// Gains that satisfy the theorem (same `k_D`), when the spec's fail, and their check.
    pub proposal: Option<GainCheck>,
    /// `W > 0` and `Ẇ ≤ 0` checked directly on samples, targeted points and runs.
    pub direct: DirectCheck,
    /// Why the theorem does not apply to this closed loop; empty when it applies.
    pub not_applicable: Vec<String>,
    /// The constants found by `--search`, when asked.
    pub search: Option<SearchReport>,
    /// What the evidence says, in one word.
    pub verdict: Verdict,
    /// The verdict in one sentence.
    pub verdict_reason: String,
}

impl Certificate {
    /// Whether the gains are certified (verdict [`Verdict::Certified`]).
    pub fn certified(&self) -> bool {
        self.verdict == Verdict::Certified
    }

    /// The theorem applies and its conditions hold, yet `Ẇ > 0` is confirmed inside `χ₀` with
    /// the proof's constants: a counterexample to the Lemma (`W` decreasing on `χ₀`).
    pub fn lemma_counterexample(&self) -> bool {
        self.not_applicable.is_empty()
            && self.check.pass
            && self.direct.derived
            && self
                .direct
                .findings
                .iter()
                .any(|f| f.confirmed && f.kind == "w_dot")
    }
}

/// Why the theorem does not apply (beyond the probe's own exceptions): `V` negative on `χ₀`,
/// or no minimum `V = 0` in `χ₀`.
fn domain_exceptions(min_v: f64, direct: &DirectCheck) -> Vec<String> {
    let mut out = Vec::new();
    if min_v < -1e-12 {
        out.push(format!(
            "V is negative on χ₀ (min V = {min_v:.3e}): the theorem needs a D-polar Morse function, \
             V ≥ 0 with V = 0 at the set point"
        ));
    }
    let vmin = direct
        .critical
        .iter()
        .map(|t| t.morse)
        .fold(f64::INFINITY, f64::min);
    if vmin.is_finite() && vmin > 1e-8 {
        out.push(format!(
            "χ₀ does not contain the set point (the least V on the D-critical points found is \
             {vmin:.3e}); the theorem's χ₀ contains (e, 0, 0)"
        ));
    }
    out
}

fn verdict(c: &Certificate) -> (Verdict, String) {
    let confirmed = |d: &DirectCheck| {
        d.findings.iter().filter(|f| f.confirmed).count()
            + d.runs
                .iter()
                .filter(|r| r.finding.as_ref().is_some_and(|f| f.confirmed))
                .count()
    };
    if !c.not_applicable.is_empty() {
        return (
            Verdict::NotApplicable,
            format!(
                "the theorem does not apply: {}",
                c.not_applicable.join("; ")
            ),
        );
    }
    if !c.check.pass {
        return (
            Verdict::Violation,
            "the theorem's gain conditions fail with μ = μ_op".into(),
        );
    }
    let n = confirmed(&c.direct);
    if n > 0 || !c.direct.holds {
        let what = if c.direct.derived {
            "a counterexample to the Lemma (W decreasing on χ₀) with the constants its proof prescribes"
        } else {
            "a violation with the given constants"
        };
        return (
            Verdict::Violation,
            format!(
                "the gain conditions hold, but Ẇ > 0 (or W ≤ 0) is confirmed at {n} state(s) inside χ₀: {what}"
            ),
        );
    }
    (
        Verdict::Certified,
        "the theorem applies, its conditions hold, and the direct check found no violation".into(),
    )
}

/// Run the certificate on a probe (its current gains and parameters).
pub fn certify(
    probe: &Probe,
    initial: &State,
    opts: &CertifyOptions,
) -> Result<Certificate, AnalysisError> {
    probe.regulating("a certificate")?;
    let [kp, kd, ki] = probe.gains();
    let gains = Gains { kp, kd, ki };
    let lambda = sup_of(probe, opts, 1, &|q| lambda_at(probe, q));
    if !lambda.value.is_finite() {
        return Err(AnalysisError::Invalid(
            "λ = sup |P_D grad V|²/(2V) is undefined on this χ₀: V ≤ 1e-12 at every sample \
             (a box that is only the set point?); widen --box"
                .into(),
        ));
    }
    let mu_sym = sup_of(probe, opts, 2, &|q| mu_at(probe, q).0);
    let mu_op = sup_of(probe, opts, 2, &|q| mu_at(probe, q).1);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(3);
    let min_v = (0..opts.samples)
        .filter_map(|_| {
            probe
                .morse(&opts.domain.sample(probe.layout(), &mut rng).0)
                .ok()
        })
        .fold(f64::INFINITY, f64::min);
    let check = check_gains(gains, lambda.value, mu_op.value);
    let check_sym = check_gains(gains, lambda.value, mu_sym.value);
    let check_compare = opts.compare.map(|(l, m)| check_gains(gains, l, m));
    let proposal = (!check.pass).then(|| {
        let g = propose_gains(gains, lambda.value, mu_op.value, opts.safety);
        check_gains(g, lambda.value, mu_op.value)
    });
    let (constants, derived) = match opts.lyapunov {
        Some(c) => (c, false),
        None => (proof_constants(gains, check.kappa), true),
    };
    let direct = direct::direct_check(probe, initial, opts, constants, derived, mu_op.value)?;
    let mut not_applicable = probe.theorem_exceptions();
    not_applicable.extend(domain_exceptions(min_v, &direct));
    let search = match &opts.search {
        Some(so) => Some(search::search(probe, initial, opts, so, mu_op.value)?),
        None => None,
    };
    let mut cert = Certificate {
        system: probe.system().name().to_string(),
        domain: opts.domain.describe(),
        samples: opts.samples,
        refine: opts.refine,
        lambda,
        mu_sym,
        mu_op,
        min_v,
        check,
        check_sym,
        check_compare,
        proposal,
        direct,
        not_applicable,
        search,
        verdict: Verdict::Certified,
        verdict_reason: String::new(),
    };
    let (v, why) = verdict(&cert);
    cert.verdict = v;
    cert.verdict_reason = why;
    Ok(cert)
}
