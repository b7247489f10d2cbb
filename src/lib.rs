//! **nhpid** turns a short description of a nonholonomic mechanical system — configuration space,
//! metric, constraint one-forms, a Morse error function, gains — into a *geometric PID
//! controller* (Sharma, Sinha & Banavar's construction on Lie groups) as specialised Rust, and runs
//! the closed loop.
//!
//! This facade re-exports the pieces a user needs:
//! - [`system!`]: the proc-macro that compiles a `.nhpid` spec into a struct implementing
//!   [`runtime::System`];
//! - [`runtime`]: integrators (RK4, Dormand–Prince 5(4), a commutator-free Lie-group method of
//!   order 4), simulation with diagnostics, JSON/CSV output and SVG plots;
//! - [`interp::TapeSystem`]: the same closed loop evaluated from the model's tapes, with no
//!   compile step (what `nhpid simulate` runs);
//! - [`load`]: reading a spec file and building its model, with rustc-style diagnostics.
//!
//! ```
//! use nhpid::runtime::{simulate, SimOptions, System};
//! let model = nhpid::load::model_from_path("specs/unicycle.nhpid").unwrap();
//! let sys = nhpid::interp::TapeSystem::new(&model.model).unwrap();
//! let x0 = nhpid::interp::initial_state(&model.model.system);
//! let run = simulate(&sys, &x0, &SimOptions::new(1.0)).unwrap();
//! assert!(run.max_constraint_residual() < 1e-9); // Dopri5 at rtol 1e-10 holds A v = 0 to about its tolerance
//! ```

pub mod analysis;
pub mod cli;
pub mod interp;
pub mod load;

pub use nhpid_macros::system;
pub use nhpid_runtime as runtime;
