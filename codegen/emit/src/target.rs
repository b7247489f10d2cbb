//! What the printed code is for: the scalar type and the error type its methods name.
//!
//! The simulation module computes in `f64` and fails with the runtime's `SystemError`; the
//! standalone controller has its own `ControlError` and, for microcontrollers with a
//! single-precision FPU, may compute in `f32`. Every emitting function that writes a scalar type,
//! an error type or a typed literal takes them from a [`Target`], so each method is built for its
//! target and laid out once.

use crate::controller::Float;
use proc_macro2::{Ident, Literal, Span};

/// The scalar type and error type of the emitted code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Target {
    float: Float,
    /// Whether the error type is the controller's `ControlError` (else `SystemError`).
    control_error: bool,
}

impl Target {
    /// The simulation module: `f64`, `SystemError`.
    pub const SIMULATION: Target = Target {
        float: Float::F64,
        control_error: false,
    };

    /// The standalone controller in `float`: `ControlError`.
    pub fn controller(float: Float) -> Target {
        Target {
            float,
            control_error: true,
        }
    }

    /// The scalar type's name (`f64`, `f32`).
    pub fn real_name(self) -> &'static str {
        self.float.name()
    }

    /// The scalar type.
    pub fn real(self) -> Ident {
        Ident::new(self.real_name(), Span::call_site())
    }

    /// The error type's name (`SystemError`, `ControlError`).
    pub fn error_name(self) -> &'static str {
        if self.control_error {
            "ControlError"
        } else {
            "SystemError"
        }
    }

    /// The error type.
    pub fn error(self) -> Ident {
        Ident::new(self.error_name(), Span::call_site())
    }

    /// Whether the scalar type is `f32`.
    pub fn single_precision(self) -> bool {
        self.float == Float::F32
    }

    /// A literal of the scalar type with the digits of `x` (non-negative) as
    /// [`Literal::f64_suffixed`] writes them: `2f64`, `2f32` (a method receiver, so the call
    /// resolves).
    pub fn typed_literal(self, x: f64) -> Literal {
        format!("{x}{}", self.real_name())
            .parse()
            .expect("digits and a suffix are a literal")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typed_literals_keep_their_digits_and_take_the_suffix() {
        let single = Target::controller(Float::F32);
        assert_eq!(single.typed_literal(2.0).to_string(), "2f32");
        assert_eq!(single.typed_literal(1.5e-3).to_string(), "0.0015f32");
        for x in [2.0, 0.1, 1.5e-3, 1e20] {
            assert_eq!(
                Target::SIMULATION.typed_literal(x).to_string(),
                Literal::f64_suffixed(x).to_string()
            );
        }
    }

    #[test]
    fn names_follow_the_target() {
        assert_eq!(Target::SIMULATION.real().to_string(), "f64");
        assert_eq!(Target::SIMULATION.error().to_string(), "SystemError");
        let c = Target::controller(Float::F64);
        assert_eq!((c.real_name(), c.error_name()), ("f64", "ControlError"));
        assert!(Target::controller(Float::F32).single_precision());
    }
}
