//! nhpid runtime: the [`System`] contract, Lie-group integrators, closed-loop simulation with
//! diagnostics, and output (JSON, CSV, SVG plots).
//!
//! Generated controllers (and the tape interpreter) implement [`System`]; [`simulate()`] runs
//! them. The crate re-exports [`nalgebra`] so that generated code can name it through the
//! runtime.
//!
//! | module | purpose |
//! |---|---|
//! | [`system`] | the contract: [`System`], [`Layout`], [`Observation`], [`SystemError`] |
//! | [`state`] | [`State`] `(q, v, z)`, the retraction and the kinematics `q̇ = Σ v_a X_a(q)` |
//! | [`factor`] | [`KindOps`](factor::KindOps): each factor kind's operations (retraction, kinematics, outputs) |
//! | [`so3`], [`se2`], [`se3`] | the groups: `hat`, `vee`, `exp` (Rodrigues), `log`, `rotvec`, `orthogonality_error`; SE(2) and SE(3) `exp`, `compose`, `inverse` |
//! | [`method`] | [`Method`]: `Rk4`, `Dopri5` (adaptive, dense output), `Lie4` (CF4 on SO(3)) |
//! | [`options`], [`mod@simulate`] | [`SimOptions`] and the entry point [`simulate()`] |
//! | [`trajectory`], [`error`] | results ([`Trajectory`], [`Sample`], [`Stats`]) and [`SimError`] |
//! | [`json`], [`table`], [`plot`] | JSON (schema in [`json`]), CSV, SVG plots |
//! | [`generated`] | the helpers generated simulation modules call (`fixed`, `rows`, `finite`, `lu`, `solve`, the `System` adapters) |
//! | [`reference`](mod@reference) | hand-written [`HandUnicycle`](crate::reference::HandUnicycle) and [`HandSphere`](crate::reference::HandSphere) |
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

pub mod error;
pub mod factor;
pub mod generated;
pub mod json;
pub mod method;
pub mod number;
pub mod options;
#[cfg(feature = "plot")]
pub mod plot;
pub mod reference;
pub mod sampled;
pub mod saturation;
pub mod se2;
pub mod se3;
pub mod simulate;
pub mod so3;
pub mod state;
pub mod system;
#[cfg(feature = "csv")]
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
pub use sampled::{
    GROWTH, SampleOutput, SampledOptions, SampledReport, SampledSystem, Saturation,
    closed_loop_energy, controller_sample, proportional_gain, simulate_open_loop, simulate_sampled,
    simulate_sampled_report,
};
pub use simulate::simulate;
pub use state::State;
pub use system::{
    FactorKind, FactorLayout, FactorSpan, KindOps, Layout, LyapunovConstants, Observation, System,
    SystemError,
};
pub use trajectory::{Sample, Stats, Trajectory};
