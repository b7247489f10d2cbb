//! nhpid symbolic core: a hash-consed expression DAG with exact rational coefficients,
//! trig-aware simplification, memoised derivatives, deterministic CSE and compiled tapes.
//!
//! It knows nothing of mechanics or of Rust syntax: the geometry crate builds expressions in a
//! [`Ctx`], the emitter schedules them with [`Program`] and prints the temporaries, the
//! simulator evaluates them with a [`Tape`].
//!
//! # Contract
//!
//! * **Representation.** [`Ctx`] is an arena; structurally equal nodes are one [`Id`].
//!   [`Node`] documents the invariants of canonical forms (flattened, sorted n-ary sums and
//!   products, at most one leading number, merged powers). Coefficients are exact
//!   [`Rational`]s over checked `i128`; overflow is [`SymError::Overflow`] in the sticky slot
//!   ([`Ctx::take_error`]), and the returned expression then evaluates to NaN and is refused by
//!   [`Program::new`] — never a silent wrong number.
//! * **Determinism.** The canonical order ([`Ctx::canonical_cmp`]) and [`Ctx::content_hash`]
//!   depend only on structure and symbol names (FNV-1a, no seeds, never ids), so displays,
//!   programs and temp keys are byte-identical across runs and build orders.
//! * **Construction** canonicalises but never expands products of sums; [`Ctx::simplify`]
//!   expands into the rational trig-polynomial normal form (`sin² → 1 − cos²` for every
//!   sine atom; `sin`/`cos` of sums and integer multiples of [`SymbolKind::Angle`]s expanded).
//! * **Derivatives** ([`Ctx::diff`], [`Ctx::directional`]) are memoised per (node, symbol).
//! * **CSE** ([`Program`]) is a post-order DFS over the outputs with children in canonical
//!   order; [`FlopCount`] documents the cost model.
//!
//! ```
//! use nhpid_sym::{Ctx, Program, SymbolKind, Tape};
//! let mut cx = Ctx::new();
//! let t = cx.symbol("t", SymbolKind::Angle);
//! let m = cx.symbol("m", SymbolKind::Parameter);
//! let two_t = { let two = cx.int(2); cx.mul2(two, t) };
//! let c2 = cx.cos(two_t);
//! let e = cx.mul2(m, c2);                  // m*cos(2*t)
//! let s = cx.simplify(e);
//! assert_eq!(cx.display(s), "-m + 2*m*cos(t)^2");
//! let d = cx.diff(e, t);
//! let p = Program::new(&cx, &[t, m], &[s, d]).unwrap();
//! let tape = Tape::from_program(&p);
//! let (mut out, mut scratch) = ([0.0; 2], tape.scratch());
//! tape.eval(&[0.3, 2.0], &mut out, &mut scratch);
//! assert!((out[0] - 2.0 * 0.6f64.cos()).abs() < 1e-12);
//! assert!((out[1] + 4.0 * 0.6f64.sin()).abs() < 1e-12);
//! ```

#![warn(missing_docs)]

mod collect;
mod ctx;
mod diff;
mod display;
mod error;
mod factor;
mod flops;
mod hash;
mod intern;
mod node;
mod order;
mod poly;
mod program;
mod rational;
mod simplify;
mod stumpff;
mod tape;

pub use ctx::Ctx;
pub use error::SymError;
pub use flops::FlopCount;
// The deterministic (seedless) hash maps the nhpid crates share: an implementation detail, not
// part of the CAS's API (the hasher itself stays private).
#[doc(hidden)]
pub use hash::{HashMap, HashSet};
pub use node::{Func, Id, Node, SymbolKind};
pub use program::{Op, Operand, Operands, OperandsIter, Program, Temp};
pub use rational::Rational;
pub use stumpff::{STUMPFF_MAX_ORDER, stumpff};
pub use tape::{Instr, Tape};
