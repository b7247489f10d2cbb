//! nhpid symbolic core: a hash-consed expression DAG with exact rational coefficients,
//! trig-aware simplification, memoised derivatives, deterministic CSE and compiled tapes.
//!
//! It knows nothing of mechanics or of Rust syntax: the geometry crate builds expressions in a
//! [`Ctx`], the emitter schedules them with [`Program`] and prints the temporaries.

mod ctx;
mod diff;
mod display;
mod error;
mod flops;
mod node;
mod order;
mod poly;
mod program;
mod rational;
mod simplify;
mod tape;

pub use ctx::Ctx;
pub use error::SymError;
pub use flops::FlopCount;
pub use node::{Func, Id, Node, SymbolKind};
pub use program::{Op, Operand, Program, Temp};
pub use rational::Rational;
pub use tape::Tape;
