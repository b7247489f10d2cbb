//! nhpid runtime: the [`System`] contract, Lie-group integrators, closed-loop simulation with
//! diagnostics, and output (JSON, CSV, SVG plots).
//!
//! Generated controllers (and the tape interpreter) implement [`System`]; [`simulate()`] runs
//! them. The crate re-exports [`nalgebra`] so that generated code can name it through the
//! runtime.
//!
//! The contract, the simulator and its results are items at the crate root; the modules that
//! stay public are namespaces whose items are named through them:
//!
//! | at the root / module | purpose |
//! |---|---|
//! | [`System`], [`Layout`], [`Observation`], [`SystemError`], [`KINDS`] | the contract a closed loop implements |
//! | [`State`], [`retract`], [`config_rate`], [`reduce_angles`] | the state `(q, v, z)`, the retraction and the kinematics `q̇ = Σ v_a X_a(q)` |
//! | [`KindOps`], [`AxisShape`] | each factor kind's operations (retraction, kinematics, outputs, sampling axes) |
//! | [`so3`], [`se2`], [`se3`] | the groups: `hat`, `vee`, `exp` (Rodrigues), `log`, `rotvec`, `orthogonality_error`; SE(2) and SE(3) `exp`, `compose`, `inverse` |
//! | [`Method`], [`SimOptions`], [`simulate()`] | the integrators (`Rk4`, `Dopri5` adaptive with dense output, `Lie4` CF4 on SO(3)) and the entry point |
//! | [`Trajectory`], [`Sample`], [`Stats`], [`SimError`] | results |
//! | [`SampledSystem`], [`simulate_sampled`], [`Saturation`] | the sampled-data loop with actuator limits ([`saturation`]: the clipping rule) |
//! | [`json`], [`table`], [`plot`], [`number`] | JSON (schema in [`json`]), CSV, SVG plots, number formatting |
//! | [`generated`] | the helpers generated simulation modules call (`fixed`, `rows`, `finite`, `lu`, `solve`, the `System` adapters) |
//! | [`reference`](mod@reference) | hand-written [`HandUnicycle`](crate::reference::HandUnicycle) and [`HandSphere`](crate::reference::HandSphere) |
//! | [`forward_system!`] | the methods a wrapper of a [`System`] passes on |
//!
//! ```
//! use nhpid_runtime::{simulate, SimOptions, State, System, reference::HandUnicycle};
//! let sys = HandUnicycle::default();
//! let l = sys.layout();
//! let x0 = State::zeros(l).with_scalar(l, "x", 1.0).unwrap().with_scalar(l, "theta", 0.6).unwrap();
//! let traj = simulate(&sys, &x0, &SimOptions::new(30.0)).unwrap();
//! assert!(traj.last().state.q[0].abs() < 1e-2);
//! let _json = nhpid_runtime::json::to_string(&traj);
//! ```

#![warn(missing_docs)]

pub mod generated;
pub mod json;
pub mod number;
#[cfg(feature = "plot")]
pub mod plot;
pub mod reference;
pub mod saturation;
pub mod se2;
pub mod se3;
pub mod so3;
#[cfg(feature = "csv")]
pub mod table;

mod dopri5;
mod error;
mod factor;
mod forward;
mod lie4;
mod method;
mod options;
mod rhs;
mod rk4;
mod sampled;
mod simulate;
mod state;
mod system;
mod trajectory;

pub use nalgebra;

pub use error::SimError;
pub use factor::{Axis, AxisShape, rotation_distance, wrap_angle};
pub use method::Method;
pub use options::{DEFAULT_SAMPLES, SimOptions};
pub use sampled::{
    GROWTH, SampleOutput, SampledOptions, SampledReport, SampledSystem, Saturation,
    closed_loop_energy, controller_sample, proportional_gain, simulate_open_loop, simulate_sampled,
    simulate_sampled_report,
};
pub use simulate::{simulate, tracking_error};
pub use state::{State, config_rate, reduce_angles, retract};
pub use system::{
    FactorKind, FactorLayout, FactorSpan, KINDS, KindOps, Layout, LyapunovConstants, Observation,
    System, SystemError,
};
pub use trajectory::{Sample, Stats, Trajectory};
