//! Rust emission for nhpid: a checked spec's [`Model`](nhpid_model::Model) becomes specialised,
//! pretty-printed Rust — a struct holding the parameters, one method per paper quantity over
//! fixed-size arrays and `nalgebra` types, and an implementation of `nhpid::runtime::System`.
//!
//! The generator is a library first (as `prost-build` is): [`generate`] is a pure function from
//! spec text to source text; [`write_if_changed`] and [`is_current`] are the thin file layer the
//! CLI (`nhpid generate SPEC -o FILE [--check]`), the tests and the `regenerate` example share;
//! the `nhpid::system!` proc-macro calls [`generate`] too, so the macro's expansion and the
//! committed file are the same code by construction.
//!
//! Generated code is written to be read in review:
//!
//! * **Deterministic.** The same spec gives the same bytes; no timestamps.
//! * **Local.** Temporaries are named by meaning (`s_theta = theta.sin()`) or by content hash
//!   (`t_3fa91c`), never by a counter, so a one-coefficient edit changes a few lines.
//! * **Shaped like the maths.** One common-subexpression-eliminated program per block, with
//!   single-use temporaries inlined, `x * x` for squares and `a - b` for negative coefficients;
//!   each method's doc names the paper quantity and equation it computes.
//! * **Fast.** No allocation and no dynamic dispatch on the right-hand side; numeric KKT solves
//!   are LU factorisations of fixed-size `SMatrix`es, singular → `SystemError::Singular`.
//!
//! ```
//! let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../specs/unicycle.nhpid")).unwrap();
//! let g = nhpid_emit::generate(&src, "specs/unicycle.nhpid").unwrap();
//! assert!(g.code.contains("let s_theta = theta.sin();"));
//! assert!(g.stats.block(nhpid_model::BlockKind::Rhs).unwrap().flops.total() > 0);
//! ```

#![warn(missing_docs)]

mod block;
mod c_api;
mod controller;
mod expr;
mod file;
mod generate;
mod helpers;
mod layout;
mod names;
mod parallel;
mod print;
mod shipped;
mod splice;
mod system;
mod target;

pub use controller::{
    ControllerOptions, Float, NALGEBRA_REQUIREMENT, SHIPPED_CONTROLLERS, generate_controller,
    generate_controller_c_api, generate_controller_model,
};
pub use file::{is_current, same_code, write_if_changed};
pub use generate::{
    BlockStats, Generated, Stats, VERSION, generate, generate_in_proc_macro, generate_model,
    generate_with,
};
pub use print::header;
pub use shipped::SHIPPED;
