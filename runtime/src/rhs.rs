//! The closed-loop vector field on the flat integrator state `y = [q | v | z]`, in the two forms
//! the integrators use, with an evaluation counter.

use crate::state::{State, config_rate};
use crate::system::{Layout, System, SystemError};

/// The closed-loop vector field as a fixed-step method sees it (object-safe, so the method table
/// can hold constructors of boxed [`crate::method::Stepper`]s; one virtual call per stage).
pub(crate) trait Field {
    /// See [`Rhs::tangent`].
    fn tangent(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), SystemError>;
    /// See [`Rhs::embedded`].
    fn embedded(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), SystemError>;
}

impl<S: System + ?Sized> Field for Rhs<'_, S> {
    fn tangent(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), SystemError> {
        Rhs::tangent(self, t, y, out)
    }
    fn embedded(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), SystemError> {
        Rhs::embedded(self, t, y, out)
    }
}

/// A system seen by an integrator. `y` is `[q | v | z]` (lengths `nq`, `n`, `n`).
pub(crate) struct Rhs<'s, S: System + ?Sized> {
    pub sys: &'s S,
    pub layout: &'s Layout,
    pub n: usize,
    pub nq: usize,
    pub evals: u64,
}

impl<'s, S: System + ?Sized> Rhs<'s, S> {
    pub fn new(sys: &'s S) -> Self {
        let layout = sys.layout();
        Rhs {
            sys,
            layout,
            n: layout.dim(),
            nq: layout.config_len(),
            evals: 0,
        }
    }

    /// Length of the flat state.
    pub fn len(&self) -> usize {
        self.nq + 2 * self.n
    }

    /// The Lie-algebra (frame) form `F(t, y) = [v | v̇ | ż]`, length `3n`.
    pub fn tangent(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), SystemError> {
        let (n, nq) = (self.n, self.nq);
        let (q, rest) = y.split_at(nq);
        let (v, z) = rest.split_at(n);
        let (xi, rest) = out.split_at_mut(n);
        let (v_dot, z_dot) = rest.split_at_mut(n);
        xi.copy_from_slice(v);
        self.evals += 1;
        self.sys.rhs_at(t, q, v, z, v_dot, z_dot)
    }

    /// The embedding form `ẏ = [q̇ | v̇ | ż]` at time `t`, length `nq + 2n` (rotations as
    /// `Q̇ = Q·hat(ω)`).
    pub fn embedded(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), SystemError> {
        let (n, nq) = (self.n, self.nq);
        let (q, rest) = y.split_at(nq);
        let (v, z) = rest.split_at(n);
        let (q_dot, rest) = out.split_at_mut(nq);
        let (v_dot, z_dot) = rest.split_at_mut(n);
        config_rate(self.layout, q, v, q_dot);
        self.evals += 1;
        self.sys.rhs_at(t, q, v, z, v_dot, z_dot)
    }

    /// The state in `y`, boxed for an error.
    pub fn boxed_state(&self, y: &[f64]) -> Box<State> {
        Box::new(self.state(y))
    }

    pub fn state(&self, y: &[f64]) -> State {
        let (n, nq) = (self.n, self.nq);
        State {
            q: y[..nq].to_vec(),
            v: y[nq..nq + n].to_vec(),
            z: y[nq + n..].to_vec(),
        }
    }
}
