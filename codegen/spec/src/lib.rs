//! The nhpid spec language: a `.nhpid` file describing a nonholonomic mechanical system is
//! [`parse`]d into an [`ast::SpecFile`] (surface syntax with spans), [`check`]ed into a validated
//! [`System`] (names resolved, `let`s inlined, structure verified), and every problem on the way
//! is a [`Diagnostic`] that [`render`] prints rustc-style. The language is documented in
//! `docs/spec-language.md`.
//!
//! ```
//! let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
//! let checked = nhpid_spec::load(&src).unwrap();
//! assert_eq!((checked.system.dim(), checked.system.constraint_count()), (3, 1));
//! ```

#![warn(missing_docs)]

pub mod ast;
mod check;
pub mod codes;
mod constant;
mod degree;
mod diagnostic;
mod eval;
pub mod factors;
mod lexer;
// The N-trailer family of example specs, for benchmarks, tests and `write_ntrailer_specs`: not
// part of the language's API.
#[doc(hidden)]
pub mod ntrailer;
mod parser;
mod printer;
pub mod rules;
mod span;
mod suggest;
mod system;
mod view;
pub mod vocab;

pub use check::{Checked, check};
pub use constant::eval_constant;
pub use diagnostic::{Diagnostic, Severity, render};
pub use eval::{EvalEnv, rotvec};
pub use parser::{MAX_NESTING, parse, parse_expr};
pub use printer::print;
pub use span::Span;
pub use suggest::closest;
pub use system::{
    Actuation, BinOp, Expr, Factor, FactorKind, Func, Gains, Initial, InitialValue, Input,
    LayoutSlot, Let, Limit, Metric, Number, Options, Param, Parameters, ProjectionRoute, Reference,
    ReferenceValue, SlotLayout, Spanned, System,
};

/// Parses and checks: the usual entry point.
pub fn load(src: &str) -> Result<Checked, Vec<Diagnostic>> {
    check(&parse(src)?)
}
