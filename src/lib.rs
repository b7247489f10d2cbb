//! **nhpid** turns a short description of a nonholonomic mechanical system — configuration space,
//! metric, constraint one-forms, a Morse error function, gains — into a *geometric PID
//! controller* (Sharma, Sinha & Banavar's construction on Lie groups) as specialised Rust, and runs
//! the closed loop.
//!
//! This facade re-exports the pieces a user needs, in three tiers of features so that a crate
//! compiles only what it uses:
//!
//! | features | what you get | for |
//! |---|---|---|
//! | none (`default-features = false`) | [`controller!`]: the standalone controller; the facade is `#![no_std]` | firmware |
//! | `runtime` | [`system!`] and [`runtime`]: the simulation module, integrators (RK4, Dormand–Prince 5(4), a commutator-free Lie-group method of order 4), JSON output | simulation in your crate |
//! | `cli` (default) | the `nhpid` command, `interp::TapeSystem` (the closed loop from the model's tapes, no compile step), `load`, `analysis`, CSV and SVG plots | the toolchain |
//!
//! ```
//! # #[cfg(feature = "cli")] {
//! use nhpid::runtime::{simulate, SimOptions, System};
//! let model = nhpid::load::model_from_path("specs/unicycle.nhpid").unwrap();
//! let sys = nhpid::interp::TapeSystem::new(&model.model).unwrap();
//! let x0 = nhpid::interp::initial_state(model.model.system());
//! let run = simulate(&sys, &x0, &SimOptions::new(1.0)).unwrap();
//! assert!(run.max_constraint_residual() < 1e-9); // Dopri5 at rtol 1e-10 holds A v = 0 to about its tolerance
//! # }
//! ```

#![cfg_attr(not(feature = "runtime"), no_std)]
#![warn(missing_docs)]

#[cfg(feature = "cli")]
pub mod analysis;
// The `nhpid` binary's implementation: public only because the binary is its own crate target
// and the integration tests drive its argument handling; not part of the library's API.
#[cfg(feature = "cli")]
#[doc(hidden)]
pub mod cli;
#[cfg(feature = "cli")]
pub mod interp;
#[cfg(feature = "cli")]
pub mod load;

pub use nhpid_macros::controller;
#[cfg(feature = "runtime")]
pub use nhpid_macros::system;
#[cfg(feature = "runtime")]
pub use nhpid_runtime as runtime;
