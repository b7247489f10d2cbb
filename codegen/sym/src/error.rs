//! The errors the symbolic core can report.

use thiserror::Error;

/// Everything that can go wrong in `nhpid-sym`.
///
/// Arithmetic on exact rationals never wraps: an overflow is reported, never turned into a
/// wrong number. Constructors on [`Ctx`](crate::Ctx) cannot return a `Result` (they are used in
/// long chains), so they record the first error in a sticky slot read by
/// [`Ctx::take_error`](crate::Ctx::take_error).
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum SymError {
    /// An exact rational operation left the range of 128-bit integers.
    #[error("rational arithmetic overflowed 128-bit integers (exact coefficients grew too large)")]
    Overflow,
    /// A division by an exact zero (a zero denominator, `0^-1`, or a rational function whose
    /// denominator simplified to zero).
    #[error("division by zero")]
    DivisionByZero,
    /// [`Ctx::pow_expr`](crate::Ctx::pow_expr) was given an exponent that is not a constant.
    #[error("exponent is not a rational constant")]
    NonConstantExponent,
    /// [`Program::new`](crate::Program::new) found a symbol that is not among its inputs.
    #[error("output depends on symbol `{0}`, which is not an input")]
    UnboundSymbol(String),
    /// An operation that needs a symbol was given another expression.
    #[error("expected a symbol, got `{0}`")]
    NotASymbol(String),
    /// A Stumpff function `c_k` above the supported order (a derivative of too high an order
    /// of `exp(hat w)`).
    #[error(
        "Stumpff function c_{0} is above the supported order {max}",
        max = crate::STUMPFF_MAX_ORDER
    )]
    StumpffOrder(u8),
    /// A bounded computation ([`Ctx::simplify_within`](crate::Ctx::simplify_within)) would
    /// have done more work than its budget allowed.
    #[error("the expression is too large for the bounded computation")]
    TooLarge,
}
