//! Diagnostic codes. Each code names one kind of problem; `docs/spec-language.md` lists them all.
//!
//! `E00xx` come from the parser, `E01xx`–`E04xx` from the checker, `W0xxx` are warnings, and
//! `E09xx`/`W09xx` are reserved for the geometry layer's numeric checks, which it emits with
//! spans taken from [`crate::System`] through the constructors at the bottom of this module.
//! Code outside this module names codes by these constants, never as string literals (a test
//! scans the sources), so [`ALL`] is every code the project can emit.

use crate::diagnostic::Diagnostic;
use crate::span::Span;

// ---- lexical and syntax errors ----
/// A character that starts no token.
pub const UNEXPECTED_CHAR: &str = "E0001";
/// A token other than the one the grammar needs here.
pub const EXPECTED: &str = "E0002";
/// A name used but not defined (in scope).
pub const UNKNOWN_NAME: &str = "E0003";
/// An opening `(`, `[` or `{` without its closing partner.
pub const UNCLOSED: &str = "E0004";
/// A number literal that cannot be represented exactly (too many digits).
pub const BAD_NUMBER: &str = "E0005";
/// A word at the start of an item that is not an item keyword.
pub const UNKNOWN_ITEM: &str = "E0006";
/// Text after the closing `}` of the system.
pub const TRAILING: &str = "E0007";
/// An expression nested more than [`crate::MAX_NESTING`] levels deep.
pub const TOO_DEEP: &str = "E0008";

// ---- names ----
/// A name defined twice.
pub const DUPLICATE_NAME: &str = "E0101";
/// A keyword, function or factor name used as a user name.
pub const RESERVED_NAME: &str = "E0102";
/// `NAME: KIND` with an unknown factor kind.
pub const UNKNOWN_FACTOR: &str = "E0103";
/// A factor given the wrong number of velocity names.
pub const FACTOR_ARITY: &str = "E0104";
/// `Q[i,j]` with an index outside the matrix.
pub const INDEX_RANGE: &str = "E0105";
/// `x[i,j]` on a name that is not a matrix factor.
pub const NOT_A_MATRIX: &str = "E0106";
/// A matrix factor used as a scalar (`Q` instead of `Q[i,j]`).
pub const MATRIX_AS_SCALAR: &str = "E0107";
/// A call of something that is not a function.
pub const UNKNOWN_FUNCTION: &str = "E0108";
/// A function called with the wrong number of arguments.
pub const ARITY: &str = "E0109";
/// A `let` used before its definition.
pub const USE_BEFORE_DEF: &str = "E0110";
/// Division by the literal zero.
pub const DIV_BY_ZERO: &str = "E0111";
/// `diag`, `rotvec` or `dot` where they are not allowed.
pub const MISPLACED_FORM: &str = "E0112";

// ---- items ----
/// A required item (`space`, `metric`/`kinetic`, `morse`, `gains`) is missing.
pub const MISSING_ITEM: &str = "E0201";
/// An item that may appear once appears twice (or `metric` together with `kinetic`).
pub const DUPLICATE_ITEM: &str = "E0202";
/// `space` is not the first item.
pub const SPACE_NOT_FIRST: &str = "E0203";
/// An unknown `option` name.
pub const UNKNOWN_OPTION: &str = "E0204";
/// An `option` value outside its allowed set.
pub const BAD_OPTION_VALUE: &str = "E0205";
/// `gains` with an unknown, missing or non-positive gain.
pub const BAD_GAINS: &str = "E0206";
/// A `limit` that is not positive.
pub const BAD_LIMIT: &str = "E0207";

// ---- velocity structure ----
/// A metric that is not `n × n`, `n` the frame dimension.
pub const METRIC_SIZE: &str = "E0301";
/// A metric matrix that is not (structurally) symmetric.
pub const METRIC_ASYMMETRIC: &str = "E0302";
/// A constraint that is not linear (homogeneous degree 1) in the frame velocities.
pub const NOT_LINEAR: &str = "E0303";
/// A constraint that names no velocity.
pub const NO_VELOCITY: &str = "E0304";
/// A kinetic energy that is not quadratic in the frame velocities.
pub const NOT_QUADRATIC: &str = "E0305";
/// A frame velocity where only the configuration may appear (metric, morse, potential, `dot`'s argument).
pub const VELOCITY_NOT_ALLOWED: &str = "E0306";

// ---- initial state and disturbance ----
/// `initial`/`disturbance` names something that is not a coordinate, rotation or velocity.
pub const BAD_TARGET: &str = "E0401";
/// An initial value that is not constant (uses coordinates or velocities).
pub const NOT_CONSTANT: &str = "E0402";
/// An initial value that evaluates to NaN or infinity.
pub const NOT_FINITE: &str = "E0403";
/// The initial velocities violate a constraint.
pub const INADMISSIBLE_INITIAL: &str = "E0404";
/// A name given a value twice in `initial` / `disturbance`.
pub const DUPLICATE_VALUE: &str = "E0405";
/// A `reference` value that depends on the configuration (it may use only `t` and parameters).
pub const REFERENCE_NOT_OF_TIME: &str = "E0406";
/// The time `t` outside a `reference` item.
pub const TIME_OUTSIDE_REFERENCE: &str = "E0407";

// ---- warnings ----
/// A parameter that is never used.
pub const UNUSED_PARAM: &str = "W0501";
/// A `let` that is never used.
pub const UNUSED_LET: &str = "W0502";
/// `option parameters = fixed;` in a spec without `param` items: there is nothing to fix.
pub const NOTHING_TO_FIX: &str = "W0503";

// ---- reserved for the geometry layer (numeric checks on a System) ----
/// The metric is not positive definite on the constraint distribution `D`
/// (the KKT matrix is singular although `A` has full rank).
pub const METRIC_NOT_PD_ON_D: &str = "E0901";
/// The constraint one-forms are not linearly independent (rank of `A` below `m`).
pub const CONSTRAINTS_RANK: &str = "E0902";
/// The differential of the Morse function is not zero at the identity / origin, so the set point
/// is not a critical point.
pub const MORSE_NOT_CRITICAL: &str = "W0903";
/// The metric is degenerate but a quantity needing `G⁻¹` (closed-form projection) was requested.
pub const DEGENERATE_METRIC: &str = "E0904";
/// Exact arithmetic failed (128-bit overflow, division by zero) while deriving the model.
pub const SYMBOLIC: &str = "E0910";
/// An exponent that is not a constant number.
pub const NON_CONSTANT_EXPONENT: &str = "E0911";
/// The closed projection route was forced where it does not exist.
pub const CLOSED_ROUTE_UNAVAILABLE: &str = "E0912";
/// The reduced projection route was forced where no constraint has a constant pivot.
pub const REDUCED_ROUTE_UNAVAILABLE: &str = "E0913";
/// The Morse function or its differential is not finite at the set point.
pub const MORSE_NOT_FINITE: &str = "E0914";
/// The null-space projection route was forced where no symbolic basis of `D` is found.
pub const NULL_SPACE_ROUTE_UNAVAILABLE: &str = "E0915";
/// The recursive projection route was forced where the spec's `let`s give no structure to
/// recurse through, or no constraint has a constant pivot.
pub const RECURSIVE_ROUTE_UNAVAILABLE: &str = "E0917";
/// Run-time parameter values make a parameter-only pivot of the chosen elimination route zero.
pub const ROUTE_PIVOT_VANISHES: &str = "E0916";
/// (emitter) The system name would shadow a type name the generated Rust uses.
pub const NAME_CLASH: &str = "E0920";
/// The `input` items do not span `D*` at a sample configuration (under-actuated on `D`) and the
/// spec does not say `option actuation = partial;`.
pub const UNDER_ACTUATED: &str = "E0930";
/// `option actuation = partial;` on a system its inputs do not fully actuate: the paper's theorem
/// does not cover the least-squares law (warning).
pub const PARTIAL_ACTUATION: &str = "W0931";
/// A `reference` on a factor kind whose reference motion is not derived (rotations).
pub const REFERENCE_KIND_UNSUPPORTED: &str = "E0941";
/// The constraints forbid the reference: `A(g_r(t)) ζ_r(t) ≠ 0` at some checked time.
pub const REFERENCE_INFEASIBLE: &str = "E0942";
/// [`REFERENCE_INFEASIBLE`] under `option reference = infeasible_ok;` (warning).
pub const REFERENCE_INFEASIBLE_ACCEPTED: &str = "W0943";
/// The reference, its velocity or its acceleration is not finite at a checked time (`1/t`,
/// `ln(t)` at `t = 0`): no run can start or go on there, whatever `option reference` says.
pub const REFERENCE_NOT_FINITE: &str = "E0944";
/// The commands at the spec's initial state exceed the `limit`s (the controller starts
/// saturated).
pub const LIMIT_EXCEEDED_AT_INITIAL: &str = "W0950";

/// The constraints leave no admissible velocity (`D = {0}`: as many constraints as frame
/// directions), so there is nothing to control.
pub const NO_ADMISSIBLE_VELOCITY: &str = "E0905";
/// The Morse function has no nondegenerate critical point on `D`: `P_D* dV` vanishes at every
/// sample configuration (`morse 0;`), so the proportional term never acts.
pub const MORSE_NO_CRITICAL_POINT: &str = "W0906";

/// Every code above, in order: the one list the docs' code tables are checked against
/// (`docs/spec-language.md` lists them all, `docs/model.md` the `E09xx`/`W09xx` ones).
pub const ALL: &[&str] = &[
    UNEXPECTED_CHAR,
    EXPECTED,
    UNKNOWN_NAME,
    UNCLOSED,
    BAD_NUMBER,
    UNKNOWN_ITEM,
    TRAILING,
    TOO_DEEP,
    DUPLICATE_NAME,
    RESERVED_NAME,
    UNKNOWN_FACTOR,
    FACTOR_ARITY,
    INDEX_RANGE,
    NOT_A_MATRIX,
    MATRIX_AS_SCALAR,
    UNKNOWN_FUNCTION,
    ARITY,
    USE_BEFORE_DEF,
    DIV_BY_ZERO,
    MISPLACED_FORM,
    MISSING_ITEM,
    DUPLICATE_ITEM,
    SPACE_NOT_FIRST,
    UNKNOWN_OPTION,
    BAD_OPTION_VALUE,
    BAD_GAINS,
    BAD_LIMIT,
    METRIC_SIZE,
    METRIC_ASYMMETRIC,
    NOT_LINEAR,
    NO_VELOCITY,
    NOT_QUADRATIC,
    VELOCITY_NOT_ALLOWED,
    BAD_TARGET,
    NOT_CONSTANT,
    NOT_FINITE,
    INADMISSIBLE_INITIAL,
    DUPLICATE_VALUE,
    REFERENCE_NOT_OF_TIME,
    TIME_OUTSIDE_REFERENCE,
    UNUSED_PARAM,
    UNUSED_LET,
    NOTHING_TO_FIX,
    METRIC_NOT_PD_ON_D,
    CONSTRAINTS_RANK,
    MORSE_NOT_CRITICAL,
    DEGENERATE_METRIC,
    NO_ADMISSIBLE_VELOCITY,
    MORSE_NO_CRITICAL_POINT,
    SYMBOLIC,
    NON_CONSTANT_EXPONENT,
    CLOSED_ROUTE_UNAVAILABLE,
    REDUCED_ROUTE_UNAVAILABLE,
    MORSE_NOT_FINITE,
    NULL_SPACE_ROUTE_UNAVAILABLE,
    ROUTE_PIVOT_VANISHES,
    RECURSIVE_ROUTE_UNAVAILABLE,
    NAME_CLASH,
    UNDER_ACTUATED,
    PARTIAL_ACTUATION,
    REFERENCE_KIND_UNSUPPORTED,
    REFERENCE_INFEASIBLE,
    REFERENCE_INFEASIBLE_ACCEPTED,
    REFERENCE_NOT_FINITE,
    LIMIT_EXCEEDED_AT_INITIAL,
];

/// [`METRIC_NOT_PD_ON_D`], pointing at the metric (or kinetic) item.
pub fn metric_not_pd_on_d(metric: Span, detail: &str) -> Diagnostic {
    Diagnostic::error(
        METRIC_NOT_PD_ON_D,
        "the metric is not positive definite on the constraint distribution",
        metric,
    )
    .with_label("this metric")
    .with_note(detail)
    .with_help("every admissible velocity needs positive kinetic energy: check the inertia entries")
}

/// [`CONSTRAINTS_RANK`], pointing at the constraint that is dependent on the others.
pub fn constraints_rank(constraint: Span, detail: &str) -> Diagnostic {
    Diagnostic::error(
        CONSTRAINTS_RANK,
        "the constraints are not of full rank",
        constraint,
    )
    .with_label("this constraint depends on the others")
    .with_note(detail)
    .with_help("remove the redundant constraint or fix its coefficients")
}

/// [`MORSE_NOT_CRITICAL`], a warning pointing at the morse item.
pub fn morse_not_critical(morse: Span, detail: &str) -> Diagnostic {
    Diagnostic::warning(
        MORSE_NOT_CRITICAL,
        "the Morse function's differential is not zero at the set point",
        morse,
    )
    .with_label("dV ≠ 0 at the identity")
    .with_note(detail)
    .with_help(
        "the controller drives to a critical point of this function; shift it so the target is one",
    )
}

/// [`DEGENERATE_METRIC`], pointing at the metric; `what` names the quantity that needed `G⁻¹`.
pub fn degenerate_metric(metric: Span, what: &str) -> Diagnostic {
    Diagnostic::error(
        DEGENERATE_METRIC,
        format!("the metric is degenerate, but {what} needs its inverse"),
        metric,
    )
    .with_label("this metric is singular")
    .with_help("use `option projection = kkt;`, which needs the metric to be definite only on D")
}
