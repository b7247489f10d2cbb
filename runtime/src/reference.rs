//! Hand-written reference implementations of [`System`](crate::System).
//!
//! They are written from the paper's closed forms, independently of the code generator, and
//! serve two purposes: an oracle for the generated code (same right-hand side to round-off), and
//! the hand-written baseline of the runtime benchmark. Both use the multiplier (KKT / Schur
//! complement) form of the constraint force, `G v̇ + Γ(v, v) = γ + Aᵀλ` with λ enforcing
//! `A v̇ + (X_v A) v = 0`, which agrees with the paper's `γ_λ = −P_{D*⊥}γ − (∇_v P_{D*⊥}) G v` on
//! admissible velocities.

mod sphere;
mod unicycle;

pub use sphere::{HandSphere, christoffel_so3};
pub use unicycle::HandUnicycle;

use crate::system::SystemError;

/// The error for a parameter name a reference system does not have.
fn unknown(name: &str, known: &[&str]) -> SystemError {
    SystemError::UnknownParam {
        name: name.to_string(),
        known: known.join(", "),
    }
}
