//! The Stumpff functions `c_k(s) = Σ_{j≥0} (−s)^j / (2j + k)!`, entire in `s`.
//!
//! `c_0(s) = cos √s`, `c_1(s) = sin √s / √s`, `c_2(s) = (1 − cos √s)/s`,
//! `c_3(s) = (√s − sin √s)/s^{3/2}`, …, and for `s < 0` the hyperbolic continuation
//! (`c_0(−y²) = cosh y`). With `s = θ² = w·w` they give the exponential of a rotation vector
//! without a square root or a removable `0/0`: `exp(hat w) = c_0 I + c_1 W + c_2 w wᵀ`.
//! They close under differentiation, `c_k'(s) = (k c_{k+2}(s) − c_{k+1}(s))/2`, so derivatives of
//! any order stay in the family.
//!
//! The numeric evaluation is copied, operation for operation, in
//! `nhpid_runtime::generated::stumpff` and in the standalone controller's helper (the emitter's
//! tests check that the three agree bit for bit).

/// The largest order `k` of [`Func::Stumpff`](crate::Func::Stumpff): `c_32` still evaluates to
/// about 2 ulp, and a derivative of `c_k` needs `c_{k+2}`, so `c_2` (in `exp(hat w)`) can be
/// differentiated fifteen times.
pub const STUMPFF_MAX_ORDER: u8 = 32;

/// `c_k(s)`, to a few ulp for every `k ≤ STUMPFF_MAX_ORDER` and every `s` where the value is well
/// conditioned (measured against 60-digit references on a dense sample, `k ≤ 32`: at most 3
/// ulp; `tests/stumpff.rs` checks a table).
///
/// Method: the Taylor series, summed from its first term until a term is below an eighth of
/// an ulp of the sum, where it does not cancel — `|s| ≤ 1` for `k ≤ 2`, and for `k ≥ 3` from
/// `−2(k+1)²` to `1.5(k+1)²` (its terms grow before they fall only past `s ≈ (k+1)²`; for
/// `s < 0` they never cancel) —, else the closed forms: `cos √s` (`cosh`), `sin √s / √s`
/// (`sinh`), `c_2(s) = c_1(s/4)²/2` (no `1 − cos` cancellation), and for `k ≥ 3` the
/// recurrence `c_k = (1/(k−2)! − c_{k−2})/s` from `c_1` or `c_2`, which does not cancel
/// that far from 0. A NaN gives NaN.
///
/// ```
/// use nhpid_sym::stumpff;
/// assert_eq!(stumpff(2, 0.0), 0.5);
/// let s = 2.0f64;
/// assert!((stumpff(1, s) - s.sqrt().sin() / s.sqrt()).abs() < 4e-16);
/// assert!((stumpff(0, -4.0) - 2.0f64.cosh()).abs() < 1e-15);
/// // c_k(s) = 1/k! − s c_{k+2}(s)
/// assert!((stumpff(3, 7.0) - (1.0 / 6.0 - 7.0 * stumpff(5, 7.0))).abs() < 4e-16);
/// ```
pub fn stumpff(k: u32, s: f64) -> f64 {
    if s.is_nan() {
        return s;
    }
    let kf = (k + 1) as f64;
    let (lo, hi) = if k <= 2 {
        (-1.0, 1.0)
    } else {
        (-2.0 * kf * kf, 1.5 * kf * kf)
    };
    if s >= lo && s <= hi {
        let mut inv_fact = 1.0;
        for i in 2..=k {
            inv_fact /= i as f64;
        }
        let mut term = inv_fact;
        let mut sum = term;
        // At most 42 terms (at s = −2·33², k = 32); the bound only guards the loop.
        for j in 1..=200 {
            let a = (2 * j + k - 1) as f64 * (2 * j + k) as f64;
            term = term * -s / a;
            sum += term;
            if term.abs() <= 0.125 * f64::EPSILON * sum.abs() {
                break;
            }
        }
        return sum;
    }
    // Outside the window: closed forms, then the upward recurrence.
    let (mut c, mut order) = if k == 0 {
        return if s > 0.0 {
            s.sqrt().cos()
        } else {
            (-s).sqrt().cosh()
        };
    } else if k % 2 == 1 {
        let v = if s > 0.0 {
            let x = s.sqrt();
            x.sin() / x
        } else {
            let y = (-s).sqrt();
            y.sinh() / y
        };
        (v, 1)
    } else {
        let h = if s > 0.0 {
            let x = 0.5 * s.sqrt();
            x.sin() / x
        } else {
            let y = 0.5 * (-s).sqrt();
            y.sinh() / y
        };
        (0.5 * h * h, 2)
    };
    let mut inv_fact = if order == 1 { 1.0 } else { 0.5 };
    for _ in 0..(k - order) / 2 {
        // c_{order+2} = (1/order! − c_order)/s
        c = (inv_fact - c) / s;
        inv_fact /= ((order + 1) * (order + 2)) as f64;
        order += 2;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_at_zero_are_the_reciprocal_factorials() {
        let mut f = 1.0f64;
        for k in 0..=u32::from(STUMPFF_MAX_ORDER) {
            if k > 1 {
                f *= f64::from(k);
            }
            for s in [0.0, -0.0, 1e-300, -1e-300] {
                let got = stumpff(k, s);
                assert!(
                    (got - 1.0 / f).abs() <= f64::EPSILON / f,
                    "c_{k}({s}) = {got}"
                );
            }
        }
        assert_eq!(stumpff(0, 0.0), 1.0);
        assert_eq!(stumpff(1, 0.0), 1.0);
        assert_eq!(stumpff(2, 0.0), 0.5);
    }

    #[test]
    fn nan_in_nan_out() {
        for k in [0, 1, 2, 5] {
            assert!(stumpff(k, f64::NAN).is_nan());
        }
    }
}
