//! The main theorem's gain conditions (`thmcldinv`) for given `λ`, `μ`, the best `κ`, proposed
//! gains, and the constants of `W` its proof prescribes.

use nhpid_runtime::LyapunovConstants;

/// PID gains `(k_P, k_D, k_I)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gains {
    /// The proportional gain.
    pub kp: f64,
    /// The derivative gain.
    pub kd: f64,
    /// The integral gain.
    pub ki: f64,
}

/// The main theorem's conditions for one set of gains and constants, at the best `κ`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct GainCheck {
    /// The gains checked.
    pub gains: Gains,
    /// The theorem's `λ` over `χ₀` ([`super::lambda_at`]).
    pub lambda: f64,
    /// The theorem's `μ` over `χ₀` ([`super::mu_at`]).
    pub mu: f64,
    /// The `κ ∈ (0, 2/μ)` with the best smaller margin, and `δ = κμ − 1`.
    pub kappa: f64,
    /// `κμ − 1` at that `κ`.
    pub delta: f64,
    /// `k_D³(1 − δ²)/μ`, the upper bound on `k_I`.
    pub ki_bound: f64,
    /// `max[2κk_D², (λk_I²/(2k_D⁴))(1 + √(1 + 4k_D³(k_I² + 4κ²k_D⁶)/(λk_I³)))]`, the lower bound on `k_P`.
    pub kp_bound: f64,
    /// `1 − k_I/ki_bound` (positive when the condition holds).
    pub ki_margin: f64,
    /// `1 − kp_bound/k_P` (positive when the condition holds).
    pub kp_margin: f64,
    /// Whether `k_D` is in the range the conditions need.
    pub kd_ok: bool,
    /// Whether every condition holds.
    pub pass: bool,
}

/// `k_D³ κ (2 − κμ)`, which is `k_D³(1 − δ²)/μ` with `δ = κμ − 1` (and stays finite at `μ = 0`).
fn ki_bound(g: &Gains, mu: f64, kappa: f64) -> f64 {
    g.kd.powi(3) * kappa * (2.0 - kappa * mu)
}

/// The theorem's lower bound on `k_P`, in a form finite at `λ = 0` and `k_I = 0`:
/// `a + √(a² + λk_I(k_I² + 4κ²k_D⁶)/k_D⁵)` with `a = λk_I²/(2k_D⁴)`.
fn kp_bound(g: &Gains, lambda: f64, kappa: f64) -> f64 {
    let (kd, ki) = (g.kd, g.ki);
    let a = lambda * ki * ki / (2.0 * kd.powi(4));
    let t = a
        + (a * a + lambda * ki * (ki * ki + 4.0 * kappa * kappa * kd.powi(6)) / kd.powi(5)).sqrt();
    (2.0 * kappa * kd * kd).max(t)
}

fn kappa_grid(mu: f64) -> Vec<f64> {
    const N: usize = 4000;
    if mu > 1e-12 {
        (0..N)
            .map(|i| (i as f64 + 0.5) / N as f64 * 2.0 / mu)
            .collect()
    } else {
        (0..N)
            .map(|i| 10f64.powf(-6.0 + 12.0 * i as f64 / N as f64))
            .collect()
    }
}

fn check_at(g: &Gains, lambda: f64, mu: f64, kappa: f64) -> GainCheck {
    let kib = ki_bound(g, mu, kappa);
    let kpb = kp_bound(g, lambda, kappa);
    let ki_margin = if g.ki > 0.0 { 1.0 - g.ki / kib } else { -1.0 };
    let kp_margin = 1.0 - kpb / g.kp;
    let kd_ok = g.kd > 0.0;
    GainCheck {
        gains: *g,
        lambda,
        mu,
        kappa,
        delta: kappa * mu - 1.0,
        ki_bound: kib,
        kp_bound: kpb,
        ki_margin,
        kp_margin,
        kd_ok,
        pass: kd_ok && g.ki > 0.0 && g.kp > 0.0 && ki_margin > 0.0 && kp_margin > 0.0,
    }
}

/// Check the main theorem's gain conditions, choosing `κ ∈ (0, 2/μ)` for the largest smaller
/// relative margin.
///
/// ```
/// use nhpid::analysis::{Gains, check_gains};
/// let c = check_gains(Gains { kp: 20.0, kd: 2.0, ki: 0.5 }, 4.0, 1.0);
/// assert!(c.pass);
/// let c = check_gains(Gains { kp: 0.1, kd: 2.0, ki: 0.5 }, 4.0, 1.0);
/// assert!(!c.pass && c.kp_margin < 0.0);
/// ```
pub fn check_gains(g: Gains, lambda: f64, mu: f64) -> GainCheck {
    if g.kd.is_nan() || g.kd <= 0.0 {
        return check_at(&g, lambda, mu, 1.0 / mu.max(1e-12));
    }
    kappa_grid(mu)
        .into_iter()
        .map(|k| check_at(&g, lambda, mu, k))
        .max_by(|a, b| {
            a.ki_margin
                .min(a.kp_margin)
                .total_cmp(&b.ki_margin.min(b.kp_margin))
        })
        .expect("non-empty grid")
}

/// Gains that satisfy the theorem with safety factor `s > 1`: `k_D` kept (1 if not positive),
/// `k_I` lowered to at most `ki_bound/s`, `k_P` raised to at least `s·kp_bound`, at the `κ` that
/// changes the gains least (in `|log|` ratio).
pub fn propose_gains(g: Gains, lambda: f64, mu: f64, s: f64) -> Gains {
    let kd = if g.kd > 0.0 { g.kd } else { 1.0 };
    let base = Gains { kd, ..g };
    let cost = |a: f64, b: f64| if b > 0.0 { (a / b).ln().abs() } else { 10.0 };
    kappa_grid(mu)
        .into_iter()
        .map(|k| {
            let bound = ki_bound(&base, mu, k) / s;
            let ki = if g.ki > 0.0 {
                g.ki.min(bound)
            } else {
                bound / 2.0
            };
            let kp = g.kp.max(s * kp_bound(&Gains { ki, ..base }, lambda, k));
            let c = cost(ki, g.ki) + cost(kp, g.kp);
            (Gains { kp, kd, ki }, c)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("non-empty grid")
        .0
}

/// The constants of `W` the paper's proof prescribes for the gains and the `κ` of the theorem
/// (`docs/analysis.md` §1.3 derives them): the Euclidean design (eq. `designofW`)
/// `α = k_I/k_D²`, `β = k_I/k_D`, `γ = k_I(k_I + k_P k_D)/k_D²`, with `σ = 2κk_I`. With these,
/// the cross terms `⟨P_D grad V, ζ_E⟩`, `⟨ζ_I, P_D grad V⟩` of the lemma's bound on `−Ẇ` vanish,
/// its `⟨ζ_I, ζ_E⟩` coefficient is `−2δk_I` (`δ = κμ − 1`), and its positivity is exactly the
/// theorem's `k_I < k_D³(1 − δ²)/μ` and `k_P > 2κk_D²`.
pub fn proof_constants(g: Gains, kappa: f64) -> LyapunovConstants {
    let (kp, kd, ki) = (g.kp, g.kd, g.ki);
    LyapunovConstants {
        alpha: ki / (kd * kd),
        beta: ki / kd,
        gamma: ki * (ki + kp * kd) / (kd * kd),
        sigma: 2.0 * kappa * ki,
    }
}

/// The default constants of `W` for gains and constants `(λ, μ)`: the proof's
/// ([`proof_constants`]) at the `κ` [`check_gains`] picks.
pub fn default_constants(g: Gains, lambda: f64, mu: f64) -> LyapunovConstants {
    proof_constants(g, check_gains(g, lambda, mu).kappa)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The proof's constants make the lemma's bound diagonal in `(u, ζ_E)` and `(u, ζ_I)`, with
    /// the `⟨ζ_I, ζ_E⟩` coefficient `k_I + βk_D − σμ = −2δk_I`.
    #[test]
    fn proof_constants_cancel_the_cross_terms() {
        let g = Gains {
            kp: 20.0,
            kd: 2.0,
            ki: 0.5,
        };
        let (kappa, mu) = (0.3, 3.0);
        let c = proof_constants(g, kappa);
        assert!((c.beta - c.alpha * g.kd).abs() < 1e-15);
        assert!((c.gamma - c.alpha * g.ki - c.beta * g.kp).abs() < 1e-12);
        let delta = kappa * mu - 1.0;
        let cross = g.ki + c.beta * g.kd - c.sigma * mu;
        assert!((cross + 2.0 * delta * g.ki).abs() < 1e-12);
        // 4(k_D − αμ)βk_I > cross² ⇔ k_I < k_D³(1 − δ²)/μ.
        let lhs = 4.0 * (g.kd - c.alpha * mu) * c.beta * g.ki - cross * cross;
        let rhs = g.kd.powi(3) * (1.0 - delta * delta) / mu - g.ki;
        assert!(lhs > 0.0 && rhs > 0.0);
    }
}
