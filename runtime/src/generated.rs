//! Support for generated simulation modules: the few helpers every module that
//! `nhpid generate` / `nhpid::system!` writes would otherwise repeat.
//!
//! A generated module computes each paper quantity in a typed method over fixed-size arrays
//! (`fn rhs(&self, q: &[f64; 3], v: &[f64; 3], z: &[f64; 3]) -> (SVector<f64, 3>, SVector<f64,
//! 3>)`) and implements [`System`](crate::System) over slices by calling them. This module is
//! what those methods and that impl call:
//!
//! | item | used by |
//! |---|---|
//! | [`fixed`] | every `System` method: a slice as a `&[f64; K]`, a wrong length as [`SystemError::Shape`] |
//! | [`rows`] | methods returning or multiplying a matrix: an `SMatrix` written row by row |
//! | [`finite`] | methods that can fail, and the adapters: [`SystemError::NonFinite`] unless every value is finite |
//! | [`lu`], [`solve`], [`Lu`] | methods that solve a KKT system numerically: LU with partial pivoting, a small pivot as [`SystemError::Singular`] |
//! | [`copy_checked`] | `System::rhs`: the results copied out, then checked |
//! | [`observation`] | `System::observe`: an [`Observation`] from the block's values |
//! | [`params`], [`set_param`] | `System::params` and `System::set_param` |
//! | [`stumpff`] | methods of a system whose reference motion rotates: `exp(hat w)` from `c_1`, `c_2` of `w·w` |
//!
//! The API is small and stable on purpose: generated files committed in a user's repository call
//! it, so a change here is a change to every generated file. Everything is generic or
//! `#[inline]`, so a generated right-hand side compiles to the same straight-line code as if
//! the helpers were written out in the module.
//!
//! The standalone controller (`nhpid generate --controller`) depends on `nalgebra` only and
//! carries its own copies of `rows`, `finite`, `lu`, `solve` and `stumpff`.

use crate::system::{Observation, SystemError};
use nalgebra::{Const, DVectorView, DimMin, SMatrix, SVector, linalg::LU};

/// A pivot below this fraction of the largest entry makes [`lu`] report a singular matrix (the
/// same test as the model's tape evaluator, so generated code and interpreter fail alike).
pub const PIVOT_TOLERANCE: f64 = 1e-13;

/// A slice as a fixed-size array.
///
/// # Errors
///
/// [`SystemError::Shape`] when `x` does not have length `K` (reported as the interpreter does).
///
/// ```
/// use nhpid_runtime::{SystemError, generated::fixed};
/// let q: &[f64; 3] = fixed(&[1.0, 2.0, 3.0]).unwrap();
/// assert_eq!(q[2], 3.0);
/// assert_eq!(fixed::<3>(&[1.0]), Err(SystemError::Shape { expected: 3, got: 1 }));
/// ```
#[inline]
pub fn fixed<const K: usize>(x: &[f64]) -> Result<&[f64; K], SystemError> {
    x.try_into().map_err(|_| SystemError::Shape {
        expected: K,
        got: x.len(),
    })
}

/// A matrix from its rows (reads like the matrix it builds).
///
/// ```
/// use nhpid_runtime::generated::rows;
/// let a = rows([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]);
/// assert_eq!((a.nrows(), a.ncols()), (3, 2));
/// assert_eq!(a[(1, 0)], 3.0);
/// ```
#[inline]
pub fn rows<const R: usize, const C: usize>(rows: [[f64; C]; R]) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| rows[i][j])
}

/// `Ok` when every value of every part is finite.
///
/// # Errors
///
/// [`SystemError::NonFinite`] naming `what` otherwise.
///
/// ```
/// use nhpid_runtime::{SystemError, generated::finite};
/// assert_eq!(finite("rhs", &[&[1.0], &[2.0, 3.0]]), Ok(()));
/// assert_eq!(finite("rhs", &[&[1.0, f64::NAN]]), Err(SystemError::NonFinite { what: "rhs" }));
/// assert_eq!(finite("rhs", &[]), Ok(()));
/// ```
#[inline]
pub fn finite(what: &'static str, parts: &[&[f64]]) -> Result<(), SystemError> {
    if parts.iter().all(|p| p.iter().all(|x| x.is_finite())) {
        Ok(())
    } else {
        Err(SystemError::NonFinite { what })
    }
}

/// An LU factorisation of a `K × K` matrix, from [`lu`].
pub type Lu<const K: usize> = LU<f64, Const<K>, Const<K>>;

/// LU with partial pivoting of `m`, the matrix `what` (named in the error).
///
/// # Errors
///
/// [`SystemError::Singular`] when a pivot is below [`PIVOT_TOLERANCE`] of the largest entry.
///
/// ```
/// use nhpid_runtime::{SystemError, generated::{lu, rows, solve}};
/// let k = lu(rows([[2.0, 1.0], [1.0, 3.0]]), "KKT").unwrap();
/// let x = solve(&k, [3.0, 4.0], "KKT").unwrap();
/// assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15);
/// let singular = lu(rows([[1.0, 2.0], [2.0, 4.0]]), "KKT");
/// assert_eq!(singular.err(), Some(SystemError::Singular { what: "KKT" }));
/// ```
#[inline]
pub fn lu<const K: usize>(m: SMatrix<f64, K, K>, what: &'static str) -> Result<Lu<K>, SystemError>
where
    Const<K>: DimMin<Const<K>, Output = Const<K>>,
{
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let lu = m.lu();
    if lu
        .u()
        .diagonal()
        .iter()
        .all(|p| p.abs() > PIVOT_TOLERANCE * scale)
    {
        Ok(lu)
    } else {
        Err(SystemError::Singular { what })
    }
}

/// `M⁻¹ b` with the factorisation `lu` of `M` (from [`lu`]; example there).
///
/// # Errors
///
/// [`SystemError::Singular`] naming `what` when nalgebra cannot solve with the factors.
#[inline]
pub fn solve<const K: usize>(
    lu: &Lu<K>,
    b: [f64; K],
    what: &'static str,
) -> Result<SVector<f64, K>, SystemError>
where
    Const<K>: DimMin<Const<K>, Output = Const<K>>,
{
    lu.solve(&SVector::from(b))
        .ok_or(SystemError::Singular { what })
}

/// `System::rhs`'s copy: `v_dot_` and `z_dot_` (a typed method's results) into the caller's
/// slices, then the check that they are finite. Checked after the copy, on the caller's slices:
/// the results then stay in registers on the way out (checking them first cost the unicycle
/// about 15 % of its right-hand-side time).
///
/// # Errors
///
/// [`SystemError::NonFinite`] (`"rhs"`) when a value is not finite; the slices are written
/// either way.
///
/// # Panics
///
/// When the slices' lengths differ from the results' (the `System` contract fixes them).
///
/// ```
/// use nhpid_runtime::{SystemError, generated::copy_checked};
/// let (mut v_dot, mut z_dot) = ([0.0; 2], [0.0; 2]);
/// assert_eq!(copy_checked(&[1.0, 2.0], &[3.0, 4.0], &mut v_dot, &mut z_dot), Ok(()));
/// assert_eq!((v_dot, z_dot), ([1.0, 2.0], [3.0, 4.0]));
/// let bad = copy_checked(&[f64::INFINITY, 0.0], &[0.0, 0.0], &mut v_dot, &mut z_dot);
/// assert_eq!(bad, Err(SystemError::NonFinite { what: "rhs" }));
/// ```
#[inline]
pub fn copy_checked(
    v_dot_: &[f64],
    z_dot_: &[f64],
    v_dot: &mut [f64],
    z_dot: &mut [f64],
) -> Result<(), SystemError> {
    v_dot.copy_from_slice(v_dot_);
    z_dot.copy_from_slice(z_dot_);
    if !v_dot.iter().chain(z_dot.iter()).all(|x| x.is_finite()) {
        return Err(SystemError::NonFinite { what: "rhs" });
    }
    Ok(())
}

/// `System::observe`'s result from the `observe` block's values: the Morse function, the
/// kinetic energy, the control `γ`, and `A v`, `A z` (whose Euclidean norms are the residuals).
///
/// # Errors
///
/// [`SystemError::NonFinite`] (`"observe"`) when a value is not finite.
///
/// ```
/// use nhpid_runtime::generated::observation;
/// let o = observation(0.5, 0.25, &[1.0, 0.0, -1.0], &[3.0, 4.0], &[-2.0]).unwrap();
/// assert_eq!((o.constraint_residual, o.integral_residual), (5.0, 2.0));
/// assert_eq!(o.control, [1.0, 0.0, -1.0]);
/// assert!(observation(f64::NAN, 0.0, &[], &[], &[]).is_err());
/// ```
pub fn observation(
    morse: f64,
    kinetic: f64,
    gamma: &[f64],
    av: &[f64],
    az: &[f64],
) -> Result<Observation, SystemError> {
    finite("observe", &[&[morse], &[kinetic], gamma, av, az])?;
    Ok(Observation {
        morse,
        kinetic_energy: kinetic,
        control: gamma.to_vec(),
        constraint_residual: norm(av),
        integral_residual: norm(az),
    })
}

/// The Euclidean norm as generated code computed it: `|x|` for one entry, nalgebra's `norm`
/// otherwise.
fn norm(x: &[f64]) -> f64 {
    match x {
        [x] => x.abs(),
        _ => DVectorView::from_slice(x, x.len()).norm(),
    }
}

/// `System::params`: each name with its value.
///
/// ```
/// use nhpid_runtime::generated::params;
/// assert_eq!(params(&["m", "kp"], [2.0, 20.0]), [("m".to_string(), 2.0), ("kp".to_string(), 20.0)]);
/// ```
pub fn params<const K: usize>(names: &[&str; K], values: [f64; K]) -> Vec<(String, f64)> {
    names
        .iter()
        .zip(values)
        .map(|(n, x)| (n.to_string(), x))
        .collect()
}

/// `System::set_param`: the slot named `name` (`slots[i]` is named `names[i]`) set to `value`.
///
/// # Errors
///
/// [`SystemError::FixedParam`] for a name in `fixed` (parameters the generator folded into the
/// code as constants, `option parameters = fixed;`), [`SystemError::UnknownParam`] (listing
/// `names`) for any other unknown name; nothing is changed then.
///
/// ```
/// use nhpid_runtime::{SystemError, generated::set_param};
/// let (mut m, mut kp) = (1.0, 20.0);
/// set_param(&["m", "kp"], [&mut m, &mut kp], &[], "kp", 5.0).unwrap();
/// assert_eq!(kp, 5.0);
/// let e = set_param(&["kp"], [&mut kp], &["m"], "m", 2.0).unwrap_err();
/// assert_eq!(e, SystemError::FixedParam { name: "m".into() });
/// let e = set_param(&["kp"], [&mut kp], &[], "mass", 2.0).unwrap_err();
/// assert!(e.to_string().contains("unknown parameter `mass`"));
/// ```
pub fn set_param<const K: usize>(
    names: &[&str; K],
    slots: [&mut f64; K],
    fixed: &[&str],
    name: &str,
    value: f64,
) -> Result<(), SystemError> {
    match names.iter().zip(slots).find(|(n, _)| **n == name) {
        Some((_, slot)) => {
            *slot = value;
            Ok(())
        }
        None if fixed.contains(&name) => Err(SystemError::FixedParam {
            name: name.to_string(),
        }),
        None => Err(SystemError::UnknownParam {
            name: name.to_string(),
            known: names.join(", "),
        }),
    }
}

/// The Stumpff function `c_k(s) = Σ_{j≥0} (−s)^j / (2j + k)!` (`c_0 = cos √s`,
/// `c_1 = sin √s / √s`, `c_2 = (1 − cos √s)/s`, …; the hyperbolic continuation for `s < 0`).
/// Generated code writes the exponential of a rotation vector as
/// `exp(hat w) = c_0 I + c_1 hat(w) + c_2 w wᵀ` at `s = w·w`, and its derivatives with higher
/// orders, so a reference through the identity (`w = 0`) needs no `0/0`.
///
/// The evaluation is the symbolic core's (`nhpid_sym::stumpff`), operation for operation, so a
/// generated module and the tape interpreter agree bit for bit: the series near 0 (`|s| ≤ 1`
/// for `k ≤ 2`, `[−2(k+1)², 1.5(k+1)²]` above), else `cos √s`, `sin √s / √s` (`cosh`, `sinh`),
/// `c_2(s) = c_1(s/4)²/2` and the recurrence `c_k = (1/(k−2)! − c_{k−2})/s`. A few ulp for
/// `k ≤ 32`; a NaN gives NaN.
///
/// ```
/// use nhpid_runtime::generated::stumpff;
/// assert_eq!(stumpff(1, 0.0), 1.0);
/// assert_eq!(stumpff(2, 0.0), 0.5);
/// let x = 0.3f64;
/// assert!((stumpff(1, x * x) - x.sin() / x).abs() < 4e-16);
/// assert!((stumpff(2, x * x) - (1.0 - x.cos()) / (x * x)).abs() < 1e-15);
/// assert!((stumpff(0, -x * x) - x.cosh()).abs() < 4e-16);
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
    fn norms_as_nalgebra_computes_them() {
        let x = [0.1, -0.2, 0.30000000000000004, 1e-3];
        assert_eq!(norm(&x), SVector::<f64, 4>::from(x).norm());
        assert_eq!(norm(&[-0.5]), 0.5);
        assert_eq!(norm(&[]), 0.0);
    }

    #[test]
    fn a_nearly_singular_matrix_is_singular() {
        let m = rows([[1.0, 1.0], [1.0, 1.0 + 1e-14]]);
        assert!(lu(m, "M").is_err());
        let m = rows([[1.0, 1.0], [1.0, 1.0 + 1e-12]]);
        assert!(lu(m, "M").is_ok());
    }
}
