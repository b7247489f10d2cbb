//! The commutator-free Lie-group method of order 4 of Celledoni, Marthinsen and Owren (CF4),
//! built on the classical RK4 tableau.
//!
//! The state `y = (q, v, z)` lives in the group `M × Rⁿ × Rⁿ`; the vector field in the frame is
//! `F(y) = (v, v̇, ż)`, and `y·exp(h·F)` moves `q` by each factor's retraction
//! ([`retract`](crate::state::retract): `Q ← Q·exp(hat(h·ω))`, body frame so exponentials multiply
//! on the right) and translates `v` and `z`. The stages are
//!
//! ```text
//! F1 = F(y),  Y2 = y·exp(h/2·F1),  Y3 = y·exp(h/2·F2),  Y4 = Y2·exp(h/2·(2F3 − F1)),
//! y½ = y·exp(h/12·(3F1 + 2F2 + 2F3 − F4)),  y1 = y½·exp(h/12·(−F1 + 2F2 + 2F3 + 3F4)),
//! ```
//!
//! four evaluations and five exponentials per step, no commutators. On a vector space it is
//! exactly RK4. Rotations stay on SO(3) (and rigid motions on SE(2), SE(3)) to round-off.

use crate::method::Stepper;
use crate::rhs::Field;
use crate::state::retract;
use crate::system::{Layout, SystemError};

/// Work space for one CF4 step.
pub(crate) struct Lie4 {
    layout: Layout,
    f: [Vec<f64>; 4],
    comb: Vec<f64>,
    y2: Vec<f64>,
    stage: Vec<f64>,
}

impl Lie4 {
    pub fn new(layout: &Layout) -> Self {
        let (n, len) = (layout.dim(), layout.config_len() + 2 * layout.dim());
        Lie4 {
            // a copy, so the retraction can read it while the field is borrowed mutably
            layout: layout.clone(),
            f: std::array::from_fn(|_| vec![0.0; 3 * n]),
            comb: vec![0.0; 3 * n],
            y2: vec![0.0; len],
            stage: vec![0.0; len],
        }
    }
}

impl Stepper for Lie4 {
    fn step(
        &mut self,
        rhs: &mut dyn Field,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<(), SystemError> {
        let Lie4 {
            layout,
            f,
            comb,
            y2,
            stage,
        } = self;
        let [f1, f2, f3, f4] = f;
        let layout = &*layout;
        let (nq, n) = (layout.config_len(), layout.dim());
        // `out = from·exp(a·g)` on the product group.
        let act = |out: &mut [f64], from: &[f64], a: f64, g: &[f64]| {
            out.copy_from_slice(from);
            retract(layout, &mut out[..nq], &g[..n], a);
            for (o, g) in out[nq..].iter_mut().zip(&g[n..]) {
                *o += a * g;
            }
        };
        // stage times 0, h/2, h/2, h (the nodes of the commutator-free scheme)
        rhs.tangent(t, y, f1)?;
        act(y2, y, 0.5 * h, f1);
        rhs.tangent(t + 0.5 * h, y2, f2)?;
        act(stage, y, 0.5 * h, f2);
        rhs.tangent(t + 0.5 * h, stage, f3)?;
        for i in 0..comb.len() {
            comb[i] = 2.0 * f3[i] - f1[i];
        }
        act(stage, y2, 0.5 * h, comb);
        rhs.tangent(t + h, stage, f4)?;
        for i in 0..comb.len() {
            comb[i] = 3.0 * f1[i] + 2.0 * (f2[i] + f3[i]) - f4[i];
        }
        act(stage, y, h / 12.0, comb);
        for i in 0..comb.len() {
            comb[i] = -f1[i] + 2.0 * (f2[i] + f3[i]) + 3.0 * f4[i];
        }
        act(y, stage, h / 12.0, comb);
        Ok(())
    }
}
