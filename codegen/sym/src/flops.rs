//! Operation counts and the cost model.

use std::ops::Add;

/// Operations by kind in a [`Program`](crate::Program).
///
/// Counting rules: an n-ary sum is `n-1` adds, `Sub` and `Neg` one add each; an n-ary product
/// `n-1` muls; `Powi(x, n)` the muls of binary exponentiation (`x^2`: 1, `x^3`: 2, `x^4`: 2);
/// `Div` one div; `Sqrt` one sqrt; `sin cos tan` one trig; `exp ln` one exp_ln; a non-integer
/// `Pow` one pow; a Stumpff function `c_k` its closed form, one sqrt, one trig and one div, plus
/// one add and one div per step of its recurrence (`⌊(k−1)/2⌋` steps; the series it uses near
/// 0 costs about as much).
///
/// Cost model of [`FlopCount::total`] (rough latencies of a modern x86-64 core, in units of one
/// add): add 1, mul 1, div 4, sqrt 4, trig 20, exp_ln 20, pow 40.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct FlopCount {
    /// Additions, subtractions, negations.
    pub add: u32,
    /// Multiplications (including those of integer powers).
    pub mul: u32,
    /// Divisions.
    pub div: u32,
    /// Square roots.
    pub sqrt: u32,
    /// `sin`, `cos`, `tan`.
    pub trig: u32,
    /// `exp`, `ln`.
    pub exp_ln: u32,
    /// Non-integer powers.
    pub pow: u32,
}

impl FlopCount {
    /// Weight of each kind in [`FlopCount::total`].
    pub const WEIGHTS: FlopCount = FlopCount {
        add: 1,
        mul: 1,
        div: 4,
        sqrt: 4,
        trig: 20,
        exp_ln: 20,
        pow: 40,
    };

    /// The weighted total under the documented cost model.
    ///
    /// ```
    /// use nhpid_sym::FlopCount;
    /// let f = FlopCount { add: 2, div: 1, trig: 1, ..FlopCount::default() };
    /// assert_eq!(f.total(), 2 + 4 + 20);
    /// ```
    pub fn total(&self) -> u32 {
        let w = FlopCount::WEIGHTS;
        self.add * w.add
            + self.mul * w.mul
            + self.div * w.div
            + self.sqrt * w.sqrt
            + self.trig * w.trig
            + self.exp_ln * w.exp_ln
            + self.pow * w.pow
    }

    /// Multiplications used by `x^n` with binary exponentiation.
    pub fn powi_muls(n: u32) -> u32 {
        if n <= 1 {
            return 0;
        }
        (31 - n.leading_zeros()) + n.count_ones() - 1
    }
}

impl Add for FlopCount {
    type Output = FlopCount;
    fn add(self, o: FlopCount) -> FlopCount {
        FlopCount {
            add: self.add + o.add,
            mul: self.mul + o.mul,
            div: self.div + o.div,
            sqrt: self.sqrt + o.sqrt,
            trig: self.trig + o.trig,
            exp_ln: self.exp_ln + o.exp_ln,
            pow: self.pow + o.pow,
        }
    }
}
