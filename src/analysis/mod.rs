//! Analysis of a closed loop: the paper's gain certificate, the D-critical set, and Monte Carlo
//! sweeps of the basin of attraction.
//!
//! - [`certify`]: the constants `λ`, `μ` of the main theorem (`thmcldinv`) over a compact box
//!   `χ₀`, the theorem's gain conditions with margins and proposed gains, and a direct check of
//!   the Lyapunov function `W` (eq. `Wdef`) and its derivative along the closed loop;
//! - [`critical`]: points of `C = {P_{D*} dV = 0}` from many starts, their local dimension and
//!   which are minima of `V` on `C`;
//! - [`sweep`]: reproducible, shardable Monte Carlo over initial conditions (and gains).
//!
//! Everything here is numeric and reads the model through the tape-backed [`Probe`]; the
//! commands `nhpid certify`, `nhpid critical` and `nhpid sweep` are thin layers over it.
//! `docs/analysis.md` states exactly how each quantity is computed.

pub mod certify;
pub mod critical;
pub mod domain;
mod optimize;
pub mod probe;
pub mod sweep;
pub mod tune;

pub use certify::{Certificate, CertifyOptions, GainCheck, Gains, certify, check_gains};
pub use critical::{CriticalOptions, CriticalSet, critical_set};
pub use domain::{Domain, Range};
pub use probe::Probe;
pub use sweep::{SweepOptions, SweepReport, merge, sweep, sweep_with};

/// What an analysis can fail with.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The options do not fit the system (unknown names, empty ranges, bad shard).
    #[error("{0}")]
    Invalid(String),
    /// The model's tapes could not be compiled.
    #[error("cannot compile the model's tapes: {0}")]
    Tapes(#[from] nhpid_sym::SymError),
    /// A block could not be evaluated at a point the analysis needed.
    #[error("evaluation failed: {0}")]
    System(#[from] nhpid_runtime::SystemError),
    /// Shards that do not belong to one sweep, or malformed sweep JSON.
    #[error("cannot merge: {0}")]
    Merge(String),
}
