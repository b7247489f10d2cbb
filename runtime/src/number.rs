//! Numbers in messages: short whatever their size.

/// `x` as the shortest text that reads back to it, in exponent form outside `[1e-4, 1e7)`, so
/// that `1e300` prints as `1e300`, not as 301 digits.
///
/// ```
/// use nhpid_runtime::number::compact;
/// assert_eq!(compact(1e300), "1e300");
/// assert_eq!(compact(0.25), "0.25");
/// assert_eq!(compact(-3e-300), "-3e-300");
/// assert_eq!(compact(30.0), "30");
/// ```
pub fn compact(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() || a == 0.0 || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
