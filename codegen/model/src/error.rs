//! What can go wrong while building a model.

use nhpid_spec::{Diagnostic, Span};
use thiserror::Error;

/// An error while deriving the model; converts to a spec diagnostic pointing at the cause.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ModelError {
    /// The symbolic core reported an exact-arithmetic failure (overflow, division by zero).
    #[error("symbolic arithmetic failed in {what}: {message}")]
    Symbolic {
        /// The item being derived (`the Morse function`, `a constraint`).
        what: String,
        /// The symbolic core's message.
        message: String,
        /// Where the item is in the spec.
        span: Span,
    },
    /// An exponent that is not a constant.
    #[error("exponent in {what} is not a constant number")]
    NonConstantExponent {
        /// The item with the exponent.
        what: String,
        /// Where it is in the spec.
        span: Span,
    },
    /// Forcing the closed-form route on a system where it is not available.
    #[error("the closed-form projection route needs a diagonal metric and at most 3 constraints")]
    ClosedFormUnavailable {
        /// The metric in the spec.
        span: Span,
    },
    /// A `reference` on a factor kind whose reference motion is not derived (rotations).
    #[error("a reference for the {kind} factor `{factor}` is not supported yet")]
    ReferenceKind {
        /// The factor's name.
        factor: String,
        /// Its kind's keyword.
        kind: String,
        /// The `reference` item.
        span: Span,
    },
}

impl ModelError {
    /// The error as a diagnostic on the spec text.
    pub fn to_diagnostic(&self) -> Diagnostic {
        let (span, code) = match self {
            ModelError::Symbolic { span, .. } => (*span, nhpid_spec::codes::SYMBOLIC),
            ModelError::NonConstantExponent { span, .. } => {
                (*span, nhpid_spec::codes::NON_CONSTANT_EXPONENT)
            }
            ModelError::ClosedFormUnavailable { span } => {
                (*span, nhpid_spec::codes::CLOSED_ROUTE_UNAVAILABLE)
            }
            ModelError::ReferenceKind { span, .. } => {
                (*span, nhpid_spec::codes::REFERENCE_KIND_UNSUPPORTED)
            }
        };
        let d = Diagnostic::error(code, self.to_string(), span);
        match self {
            ModelError::NonConstantExponent { .. } => {
                d.with_help("write the power with a numeric exponent, e.g. `x^2`")
            }
            ModelError::ClosedFormUnavailable { .. } => {
                d.with_help("choose the `kkt`, `reduced` or `auto` route (`option projection` in the spec, `--route` on the command line)")
            }
            ModelError::Symbolic { .. } => d,
            ModelError::ReferenceKind { .. } => d.with_note(
                "the model derives reference motions for R, S1, SO3, SE2 and SE3 factors; a new kind adds its arms in reference.rs (docs/adding-a-factor.md)",
            ),
        }
    }
}
