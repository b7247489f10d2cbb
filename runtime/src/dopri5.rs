//! The adaptive Dormand–Prince 5(4) pair on the flat embedding `y = [q | v | z]`, with the
//! free fourth-order dense output (Shampine's interpolant, as in Hairer's `DOPRI5`).
//!
//! Error control: the embedded 4th-order solution estimates the local error; its RMS norm with
//! weights `atol + rtol·max(|yᵢ|, |ŷᵢ|)` must be ≤ 1. Step sizes follow the PI controller of
//! Hairer–Nørsett–Wanner (exponents `0.2 − 0.75β`, `β = 0.04`, safety 0.9, growth ≤ 10,
//! shrink ≥ 0.2; no growth right after a rejection). Rotations are integrated in R⁹ and drift off
//! SO(3) by about the tolerance.

// Index loops over several stage vectors at once read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::rhs::Rhs;
use crate::system::{System, SystemError};

// Nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1); the system is autonomous, so they are not needed.
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights (also the last stage row: FSAL).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// `b − b̂` over the seven stages.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output coefficients.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

const BETA: f64 = 0.04;
const EXPO: f64 = 0.2 - 0.75 * BETA;
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;

/// Work space and controller memory of the adaptive method.
pub(crate) struct Dopri5 {
    /// Stages; `k[0]` is `f(y)` at the current point (first same as last).
    k: [Vec<f64>; 7],
    y_new: Vec<f64>,
    tmp: Vec<f64>,
    /// Interpolation coefficients of the last accepted step.
    cont: [Vec<f64>; 5],
    err_old: f64,
    pub rtol: f64,
    pub atol: f64,
}

impl Dopri5 {
    pub fn new(len: usize, rtol: f64, atol: f64) -> Self {
        Dopri5 {
            k: std::array::from_fn(|_| vec![0.0; len]),
            y_new: vec![0.0; len],
            tmp: vec![0.0; len],
            cont: std::array::from_fn(|_| vec![0.0; len]),
            err_old: 1e-4,
            rtol,
            atol,
        }
    }

    fn weight(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }

    /// Evaluate `k[0] = f(y)` (at the start, and whenever `y` changes outside [`Self::accept`]).
    pub fn start<S: System + ?Sized>(
        &mut self,
        rhs: &mut Rhs<'_, S>,
        t: f64,
        y: &[f64],
    ) -> Result<(), SystemError> {
        rhs.embedded(t, y, &mut self.k[0])
    }

    /// Hairer's starting step heuristic (needs [`Self::start`] first).
    pub fn initial_step<S: System + ?Sized>(
        &mut self,
        rhs: &mut Rhs<'_, S>,
        t: f64,
        y: &[f64],
        h_max: f64,
    ) -> Result<f64, SystemError> {
        let rms = |xs: &mut dyn Iterator<Item = f64>| {
            let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
            (s / n.max(1) as f64).sqrt()
        };
        let d0 = rms(&mut y.iter().map(|&a| a / self.weight(a, a)));
        let d1 = rms(&mut y
            .iter()
            .zip(&self.k[0])
            .map(|(&a, &f)| f / self.weight(a, a)));
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(h_max);
        for i in 0..y.len() {
            self.tmp[i] = y[i] + h0 * self.k[0][i];
        }
        let (tmp, k1) = (&self.tmp, &mut self.k[1]);
        rhs.embedded(t + h0, tmp, k1)?;
        let d2 =
            rms(&mut (0..y.len()).map(|i| (self.k[1][i] - self.k[0][i]) / self.weight(y[i], y[i])))
                / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(0.2)
        };
        Ok((100.0 * h0).min(h1).min(h_max))
    }

    /// Try a step of size `h` from `y`; returns the error norm (≤ 1 means acceptable; NaN when a
    /// stage was not finite).
    pub fn attempt<S: System + ?Sized>(
        &mut self,
        rhs: &mut Rhs<'_, S>,
        t: f64,
        y: &[f64],
        h: f64,
    ) -> Result<f64, SystemError> {
        let rows: [&[f64]; 5] = [&A2, &A3, &A4, &A5, &A6];
        // the nodes c₂…c₆ of the stages (c₇ = 1: the FSAL stage at the new point)
        const C: [f64; 5] = [0.2, 0.3, 0.8, 8.0 / 9.0, 1.0];
        for (s, row) in rows.iter().enumerate() {
            for i in 0..y.len() {
                let mut acc = 0.0;
                for (j, a) in row.iter().enumerate() {
                    acc += a * self.k[j][i];
                }
                self.tmp[i] = y[i] + h * acc;
            }
            let (tmp, k) = (&self.tmp, &mut self.k[s + 1]);
            rhs.embedded(t + C[s] * h, tmp, k)?;
        }
        for i in 0..y.len() {
            let mut acc = 0.0;
            for (j, b) in B.iter().enumerate() {
                acc += b * self.k[j][i];
            }
            self.y_new[i] = y[i] + h * acc;
        }
        let (y_new, k6) = (&self.y_new, &mut self.k[6]);
        rhs.embedded(t + h, y_new, k6)?;
        let mut sum = 0.0;
        for i in 0..y.len() {
            let mut e = 0.0;
            for (j, c) in E.iter().enumerate() {
                e += c * self.k[j][i];
            }
            let r = h * e / self.weight(y[i], self.y_new[i]);
            sum += r * r;
        }
        let err = (sum / y.len().max(1) as f64).sqrt();
        Ok(
            if err.is_finite() && self.y_new.iter().all(|x| x.is_finite()) {
                err
            } else {
                f64::NAN
            },
        )
    }

    /// The factor by which to scale `h` after a step with error `err` (PI controller).
    pub fn factor(&self, err: f64, rejected_before: bool) -> f64 {
        if !err.is_finite() {
            return FAC_MIN;
        }
        let fac = err.powf(-EXPO) * self.err_old.powf(BETA) * SAFETY;
        let hi = if rejected_before { 1.0 } else { FAC_MAX };
        if err <= 1.0 {
            fac.clamp(FAC_MIN, hi)
        } else {
            (SAFETY * err.powf(-EXPO)).clamp(FAC_MIN, 1.0)
        }
    }

    /// Accept the last attempt: build the interpolant on `[y, y_new]` and move `y` forward.
    pub fn accept(&mut self, y: &mut [f64], h: f64, err: f64) {
        self.err_old = err.max(1e-4);
        let [c0, c1, c2, c3, c4] = &mut self.cont;
        for i in 0..y.len() {
            let dy = self.y_new[i] - y[i];
            let bspl = h * self.k[0][i] - dy;
            c0[i] = y[i];
            c1[i] = dy;
            c2[i] = bspl;
            c3[i] = dy - h * self.k[6][i] - bspl;
            let mut d = 0.0;
            for (j, dj) in D.iter().enumerate() {
                d += dj * self.k[j][i];
            }
            c4[i] = h * d;
        }
        y.copy_from_slice(&self.y_new);
        self.k.swap(0, 6);
    }

    /// The dense output at `t_old + θ·h` of the last accepted step, `θ ∈ [0, 1]`.
    pub fn interpolate(&self, theta: f64, out: &mut [f64]) {
        let t1 = 1.0 - theta;
        let [c0, c1, c2, c3, c4] = &self.cont;
        for i in 0..out.len() {
            out[i] = c0[i] + theta * (c1[i] + t1 * (c2[i] + theta * (c3[i] + t1 * c4[i])));
        }
    }
}
