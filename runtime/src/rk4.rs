//! The classical fourth-order Runge–Kutta method on the flat embedding `y = [q | v | z]`.
//!
//! Rotation factors are integrated as matrices in R⁹ (`Q̇ = Q·hat(ω)`), so `Q` drifts off SO(3)
//! by the local truncation error, `O(h⁵)` per step; use [`Method::Lie4`](crate::Method::Lie4)
//! (the default for such systems) to keep it on the group to round-off.

use crate::method::Stepper;
use crate::rhs::Field;
use crate::system::{Layout, SystemError};

/// Work space for one RK4 step.
pub(crate) struct Rk4 {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(layout: &Layout) -> Self {
        let len = layout.config_len() + 2 * layout.dim();
        Rk4 {
            k: std::array::from_fn(|_| vec![0.0; len]),
            tmp: vec![0.0; len],
        }
    }
}

impl Stepper for Rk4 {
    fn step(
        &mut self,
        rhs: &mut dyn Field,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), SystemError> {
        let [k1, k2, k3, k4] = &mut self.k;
        let tmp = &mut self.tmp;
        rhs.embedded(t, y, k1)?;
        axpy(tmp, y, 0.5 * h, k1);
        rhs.embedded(t + 0.5 * h, tmp, k2)?;
        axpy(tmp, y, 0.5 * h, k2);
        rhs.embedded(t + 0.5 * h, tmp, k3)?;
        axpy(tmp, y, h, k3);
        rhs.embedded(t + h, tmp, k4)?;
        let h6 = h / 6.0;
        for i in 0..y.len() {
            y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        Ok(())
    }
}

/// `out = y + a·k`.
fn axpy(out: &mut [f64], y: &[f64], a: f64, k: &[f64]) {
    for ((o, y), k) in out.iter_mut().zip(y).zip(k) {
        *o = y + a * k;
    }
}
