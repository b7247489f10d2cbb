//! What a simulation can fail with. Every run-time variant carries the time and the state, so
//! the message says where the run went wrong.

use thiserror::Error;

use crate::state::State;
use crate::system::SystemError;

/// A failed simulation. (The state is boxed to keep `Result<_, SimError>` small.)
#[derive(Clone, Debug, PartialEq, Error)]
pub enum SimError {
    /// The options or the initial state do not fit the system.
    #[error("invalid input: {0}")]
    Invalid(String),
    /// The initial velocity (`what = "velocity v₀"`) or integral error (`"integral error z₀"`)
    /// violates the constraints: `|A q₀ w| = residual` for `|w| = norm`.
    #[error(
        "initial {what} is not admissible: |A(q₀)·w| = {residual:.3e} for |w| = {norm:.3e} \
         (tolerance {tol:.1e}·(1 + |w|)); project it onto D = ker A first"
    )]
    NotAdmissible {
        what: &'static str,
        residual: f64,
        norm: f64,
        tol: f64,
    },
    /// The state (or a sampled diagnostic, named by `what`) became NaN or infinite.
    #[error("non-finite {what} at t = {t}: {state}")]
    NonFinite {
        what: &'static str,
        t: f64,
        state: Box<State>,
    },
    /// The adaptive step size fell below what the time resolution allows.
    #[error("step size underflow (h = {h:.3e}) at t = {t}: {state}")]
    StepSizeUnderflow { t: f64, h: f64, state: Box<State> },
    /// The step budget `max_steps` ran out before `t_end`.
    #[error("maximum number of steps ({max_steps}) reached at t = {t}: {state}")]
    MaxSteps {
        max_steps: u64,
        t: f64,
        state: Box<State>,
    },
    /// The sampled-data loop diverged: the controller or the plant failed, or the energy left
    /// every physical scale. The period is usually too long for the loop's bandwidth.
    #[error(
        "the sampled-data loop diverged at t = {t} with sample period h = {period} s \
         ({rate} Hz): {cause}; {advice}",
        t = crate::number::compact(*t),
        period = crate::number::compact(*period),
        rate = crate::number::compact(1.0 / period)
    )]
    SampledDiverged {
        period: f64,
        t: f64,
        cause: String,
        /// What to change: the rate, or (when commands were clipped) the limits.
        advice: String,
    },
    /// The system could not evaluate its right-hand side or diagnostics.
    #[error("system error at t = {t}: {source}; state {state}")]
    System {
        source: SystemError,
        t: f64,
        state: Box<State>,
    },
}
