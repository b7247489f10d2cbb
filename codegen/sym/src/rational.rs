//! Exact rationals over checked `i128`.

use std::cmp::Ordering;
use std::fmt;

use crate::SymError;

/// An exact rational number `num/den` with `den > 0` and `gcd(num, den) = 1`.
///
/// All arithmetic is checked: a result outside `i128` is [`SymError::Overflow`], never a wrapped
/// value. Because the representation is reduced, derived equality and hashing are exact.
///
/// ```
/// use nhpid_sym::Rational;
/// let a = Rational::new(2, -4).unwrap();
/// assert_eq!(a.to_string(), "-1/2");
/// assert_eq!(a.checked_add(Rational::from_int(1)).unwrap(), Rational::new(1, 2).unwrap());
/// assert!(Rational::new(1, 0).is_err());
/// ```
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub struct Rational {
    num: i128,
    den: i128,
}

fn gcd(a: i128, b: i128) -> i128 {
    // Works on magnitudes; `unsigned_abs` avoids overflow at i128::MIN. The only gcd that does
    // not fit is 2^127 (both arguments i128::MIN); clamping it to a power of two below keeps
    // the division exact.
    let (mut x, mut y) = (a.unsigned_abs(), b.unsigned_abs());
    // Most operands are small: 64-bit remainders are several times cheaper than 128-bit ones.
    if let (Ok(mut x), Ok(mut y)) = (u64::try_from(x), u64::try_from(y)) {
        while y != 0 {
            (x, y) = (y, x % y);
        }
        return i128::from(x);
    }
    while y != 0 {
        (x, y) = (y, x % y);
    }
    if x > i128::MAX as u128 {
        1 << 126
    } else {
        x as i128
    }
}

impl Rational {
    /// Zero.
    pub const ZERO: Rational = Rational { num: 0, den: 1 };
    /// One.
    pub const ONE: Rational = Rational { num: 1, den: 1 };

    /// `num/den`, reduced. `den == 0` is [`SymError::DivisionByZero`].
    pub fn new(num: i128, den: i128) -> Result<Rational, SymError> {
        if den == 0 {
            return Err(SymError::DivisionByZero);
        }
        if den == 1 {
            return Ok(Rational { num, den });
        }
        let g = gcd(num, den);
        let (mut n, mut d) = if g == 1 {
            (num, den)
        } else {
            (num / g, den / g)
        };
        if d < 0 {
            n = n.checked_neg().ok_or(SymError::Overflow)?;
            d = d.checked_neg().ok_or(SymError::Overflow)?;
        }
        Ok(Rational { num: n, den: d })
    }

    /// The integer `i`.
    pub fn from_int(i: i128) -> Rational {
        Rational { num: i, den: 1 }
    }

    /// Numerator (carries the sign).
    pub fn num(&self) -> i128 {
        self.num
    }

    /// Denominator, always positive.
    pub fn den(&self) -> i128 {
        self.den
    }

    /// Nearest `f64` (exact for small numerators and denominators).
    pub fn to_f64(&self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// `self == 0`.
    pub fn is_zero(&self) -> bool {
        self.num == 0
    }

    /// `self == 1`.
    pub fn is_one(&self) -> bool {
        self.num == 1 && self.den == 1
    }

    /// Whether the denominator is 1.
    pub fn is_integer(&self) -> bool {
        self.den == 1
    }

    /// `self < 0`.
    pub fn is_negative(&self) -> bool {
        self.num < 0
    }

    /// Checked sum.
    pub fn checked_add(self, o: Rational) -> Result<Rational, SymError> {
        if self.den == 1 && o.den == 1 {
            let n = self.num.checked_add(o.num).ok_or(SymError::Overflow)?;
            return Ok(Rational { num: n, den: 1 });
        }
        if self.den == o.den {
            let n = self.num.checked_add(o.num).ok_or(SymError::Overflow)?;
            return Rational::new(n, self.den);
        }
        let g = gcd(self.den, o.den);
        let (da, db) = (self.den / g, o.den / g);
        let a = self.num.checked_mul(db).ok_or(SymError::Overflow)?;
        let b = o.num.checked_mul(da).ok_or(SymError::Overflow)?;
        let n = a.checked_add(b).ok_or(SymError::Overflow)?;
        let d = self.den.checked_mul(db).ok_or(SymError::Overflow)?;
        Rational::new(n, d)
    }

    /// Checked difference.
    pub fn checked_sub(self, o: Rational) -> Result<Rational, SymError> {
        self.checked_add(o.checked_neg()?)
    }

    /// Checked product (cross-reduces first, so only true overflows are reported).
    pub fn checked_mul(self, o: Rational) -> Result<Rational, SymError> {
        if self.den == 1 && o.den == 1 {
            let n = self.num.checked_mul(o.num).ok_or(SymError::Overflow)?;
            return Ok(Rational { num: n, den: 1 });
        }
        let g1 = gcd(self.num, o.den);
        let g2 = gcd(o.num, self.den);
        let n = (self.num / g1)
            .checked_mul(o.num / g2)
            .ok_or(SymError::Overflow)?;
        let d = (self.den / g2)
            .checked_mul(o.den / g1)
            .ok_or(SymError::Overflow)?;
        Rational::new(n, d)
    }

    /// Checked quotient; dividing by zero is [`SymError::DivisionByZero`].
    pub fn checked_div(self, o: Rational) -> Result<Rational, SymError> {
        self.checked_mul(o.checked_recip()?)
    }

    /// Checked negation.
    pub fn checked_neg(self) -> Result<Rational, SymError> {
        Ok(Rational {
            num: self.num.checked_neg().ok_or(SymError::Overflow)?,
            den: self.den,
        })
    }

    /// Checked reciprocal.
    pub fn checked_recip(self) -> Result<Rational, SymError> {
        if self.num == 0 {
            return Err(SymError::DivisionByZero);
        }
        Rational::new(self.den, self.num)
    }

    /// Absolute value (checked).
    pub fn checked_abs(self) -> Result<Rational, SymError> {
        if self.num < 0 {
            self.checked_neg()
        } else {
            Ok(self)
        }
    }

    /// Checked integer power; `0^-k` is [`SymError::DivisionByZero`].
    pub fn checked_powi(self, e: i64) -> Result<Rational, SymError> {
        let base = if e < 0 { self.checked_recip()? } else { self };
        let mut k = e.unsigned_abs();
        let (mut acc, mut sq) = (Rational::ONE, base);
        while k > 0 {
            if k & 1 == 1 {
                acc = acc.checked_mul(sq)?;
            }
            k >>= 1;
            if k > 0 {
                sq = sq.checked_mul(sq)?;
            }
        }
        Ok(acc)
    }

    /// `self^e` when it is an exact rational (e.g. `(4/9)^(1/2) = 2/3`), else `None`.
    /// Negative bases with even roots give `None`.
    pub fn exact_pow(self, e: Rational) -> Option<Rational> {
        if e.is_integer() {
            return self.checked_powi(i64::try_from(e.num).ok()?).ok();
        }
        let q = u32::try_from(e.den).ok()?;
        let n = iroot(self.num, q)?;
        let d = iroot(self.den, q)?;
        Rational::new(n, d)
            .ok()?
            .checked_powi(i64::try_from(e.num).ok()?)
            .ok()
    }
}

/// Exact integer `q`-th root of `x`, if there is one.
fn iroot(x: i128, q: u32) -> Option<i128> {
    if x < 0 {
        if q.is_multiple_of(2) {
            return None;
        }
        return iroot(x.checked_neg()?, q).map(|r| -r);
    }
    if x < 2 {
        return Some(x);
    }
    let guess = (x as f64).powf(1.0 / q as f64).round() as i128;
    (guess.saturating_sub(1)..=guess.saturating_add(1))
        .filter(|r| *r >= 0)
        .find(|r| r.checked_pow(q) == Some(x))
}

impl Ord for Rational {
    /// Exact comparison by continued fractions (no cross-multiplication, so no overflow).
    fn cmp(&self, o: &Rational) -> Ordering {
        let (mut a, mut b, mut c, mut d) = (self.num, self.den, o.num, o.den);
        let mut flip = false;
        loop {
            let (q1, q2) = (a.div_euclid(b), c.div_euclid(d));
            if q1 != q2 {
                let r = q1.cmp(&q2);
                return if flip { r.reverse() } else { r };
            }
            let (r1, r2) = (a.rem_euclid(b), c.rem_euclid(d));
            let r = match (r1 == 0, r2 == 0) {
                (true, true) => return Ordering::Equal,
                (true, false) => Ordering::Less,
                (false, true) => Ordering::Greater,
                (false, false) => {
                    // a/b = q + r1/b: compare r1/b with r2/d, i.e. b/r1 with d/r2 reversed.
                    (a, b, c, d) = (b, r1, d, r2);
                    flip = !flip;
                    continue;
                }
            };
            return if flip { r.reverse() } else { r };
        }
    }
}

impl PartialOrd for Rational {
    fn partial_cmp(&self, o: &Rational) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

impl From<i64> for Rational {
    fn from(i: i64) -> Rational {
        Rational::from_int(i as i128)
    }
}
