//! nhpid runtime: the [`System`] contract, Lie-group integrators, closed-loop simulation with
//! diagnostics, and output (JSON, CSV, SVG plots).
//!
//! Generated controllers implement [`System`]; [`simulate`] runs them. The crate re-exports
//! [`nalgebra`] so that generated code can name it through the runtime.

pub mod error;
pub mod json;
pub mod method;
pub mod options;
pub mod plot;
pub mod reference;
pub mod simulate;
pub mod so3;
pub mod state;
pub mod system;
pub mod table;
pub mod trajectory;

mod dopri5;
mod lie4;
mod rhs;
mod rk4;

pub use nalgebra;

pub use error::SimError;
pub use method::Method;
pub use options::SimOptions;
pub use simulate::simulate;
pub use state::State;
pub use system::{
    FactorKind, FactorLayout, Layout, LyapunovConstants, Observation, System, SystemError,
};
pub use trajectory::{Sample, Stats, Trajectory};
