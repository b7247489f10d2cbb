//! The cost model that chooses a projection route: weights per operation class, calibrated by
//! measurement (`cargo run --release -p nhpid-model --example calibrate_cost` prints them).
//!
//! Counted flops (`nhpid_sym::FlopCount::total`, `SolveCost::total`) stay what the summaries
//! print; the route choice weighs each class by its measured cost instead, so that a numeric
//! LU flop (out of line, with loops, branches and pivot search) is not taken for a straight-line
//! multiply.

use crate::plan::SolveCost;
use nhpid_sym::FlopCount;

/// Estimated cost of each operation class, in units of one straight-line add.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// An addition or subtraction.
    pub add: f64,
    /// A multiplication.
    pub mul: f64,
    /// A division.
    pub div: f64,
    /// A square root.
    pub sqrt: f64,
    /// `sin`, `cos`, `tan`.
    pub trig: f64,
    /// `exp`, `ln`.
    pub exp_ln: f64,
    /// A power with a non-integer exponent.
    pub pow: f64,
    /// One counted flop of a numeric LU factorisation or solve ([`SolveCost`]).
    pub numeric: f64,
    /// One counted flop of a dense matrix–vector product ([`SolveCost::product_flops`]).
    pub product: f64,
}

impl CostModel {
    /// Weights measured on the project's 2-core x86-64 build machine by
    /// `cargo run --release -p nhpid-model --example calibrate_cost` on 2026-12-15 (shared,
    /// loaded machine; ns per operation in four independent chains, relative to the mean of an
    /// add and a multiply; the numeric weight is per counted flop of nalgebra's pivoted LU and
    /// its solves, `k = 3…12`). Re-run and update when the shape of the emitted code changes.
    pub const CALIBRATED: CostModel = CostModel {
        add: 0.7,
        mul: 1.3,
        div: 9.0,
        sqrt: 13.7,
        trig: 34.6,
        exp_ln: 37.8,
        pow: 101.6,
        numeric: 5.0,
        product: 1.0,
    };

    /// The plain flop count (every numeric flop worth a straight-line one): the model before
    /// calibration, for comparisons.
    pub const COUNTED: CostModel = CostModel {
        add: 1.0,
        mul: 1.0,
        div: 4.0,
        sqrt: 4.0,
        trig: 20.0,
        exp_ln: 20.0,
        pow: 40.0,
        numeric: 1.0,
        product: 1.0,
    };

    /// Estimated cost of a straight-line program's operations.
    ///
    /// Three adds and a sine under the plain count:
    ///
    /// ```
    /// use nhpid_model::CostModel;
    /// let f = nhpid_sym::FlopCount { add: 3, trig: 1, ..Default::default() };
    /// assert_eq!(CostModel::COUNTED.program(&f), 23.0);
    /// assert!(CostModel::CALIBRATED.program(&f) > CostModel::CALIBRATED.program(&nhpid_sym::FlopCount { add: 3, ..Default::default() }));
    /// ```
    pub fn program(&self, f: &FlopCount) -> f64 {
        self.add * f64::from(f.add)
            + self.mul * f64::from(f.mul)
            + self.div * f64::from(f.div)
            + self.sqrt * f64::from(f.sqrt)
            + self.trig * f64::from(f.trig)
            + self.exp_ln * f64::from(f.exp_ln)
            + self.pow * f64::from(f.pow)
    }

    /// Estimated cost of numeric factorisations, solves and dense products.
    pub fn numeric(&self, s: &SolveCost) -> f64 {
        self.numeric * (s.factor_flops + s.solve_flops) as f64
            + self.product * s.product_flops as f64
    }
}

impl CostModel {
    /// The weighed flops of one numeric factorisation of a `k × k` matrix and one solve with
    /// it, counted as [`crate::Block::solve_cost`] counts them: a lower bound of the estimate of
    /// a right-hand side that contains them (its other flops only add to it).
    pub(crate) fn one_numeric_solve(&self, k: usize) -> u64 {
        let k = k as u64;
        let numeric = SolveCost {
            factors: 1,
            solves: 1,
            factor_flops: 2 * k * k * k / 3,
            solve_flops: 2 * k * k,
            ..Default::default()
        };
        self.numeric(&numeric).floor() as u64
    }
}

impl Default for CostModel {
    fn default() -> Self {
        CostModel::CALIBRATED
    }
}
