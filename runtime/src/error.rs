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
        /// Which vector: `"velocity v₀"` or `"integral error z₀"`.
        what: &'static str,
        /// `|A(q₀) w|`.
        residual: f64,
        /// `|w|`.
        norm: f64,
        /// The relative tolerance it was held to ([`crate::SimOptions::admissibility_tol`]).
        tol: f64,
    },
    /// The state (or a sampled diagnostic, named by `what`) became NaN or infinite.
    #[error("non-finite {what} at t = {t}: {state}")]
    NonFinite {
        /// What became non-finite (`"state"`, or the diagnostic's name).
        what: &'static str,
        /// When.
        t: f64,
        /// The last state, for the report.
        state: Box<State>,
    },
    /// The adaptive step size fell below what the time resolution allows.
    #[error("step size underflow (h = {h:.3e}) at t = {t}: {state}")]
    StepSizeUnderflow {
        /// When.
        t: f64,
        /// The step size the error control asked for.
        h: f64,
        /// The state at `t`.
        state: Box<State>,
    },
    /// The step budget `max_steps` ran out before `t_end`.
    #[error("maximum number of steps ({max_steps}) reached at t = {t}: {state}")]
    MaxSteps {
        /// The budget ([`crate::SimOptions::max_steps`]).
        max_steps: u64,
        /// How far the run got.
        t: f64,
        /// The state there.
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
        /// The sample period `h`, seconds.
        period: f64,
        /// The start of the period in which the loop diverged (its end for an energy bound).
        t: f64,
        /// What gave way: the controller, the plant's integration, or the energy.
        cause: String,
        /// What to change: the rate, or (when commands were clipped) the limits.
        advice: String,
    },
    /// The system could not evaluate its right-hand side or diagnostics.
    #[error("system error at t = {t}: {source}; state {state}")]
    System {
        /// The system's error.
        source: SystemError,
        /// When.
        t: f64,
        /// The state it failed at.
        state: Box<State>,
    },
}
