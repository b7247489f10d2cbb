//! `R` and `S1`: one scalar slot, the coordinate field `X(s) = 1`, abelian.

use super::*;

pub struct Real;
pub struct Circle;

const REAL: &[Slot] = &[Slot {
    suffix: "",
    local: "",
    kind: SlotKind::Coordinate,
}];
const ANGLE: &[Slot] = &[Slot {
    suffix: "",
    local: "",
    kind: SlotKind::Angle,
}];

macro_rules! scalar_kind {
    ($t:ty, $kw:literal, $desc:literal, $role:literal, $slot:literal, $slots:expr, $lo:expr, $hi:expr) => {
        impl KindDesc for $t {
            fn keyword(&self) -> &'static str {
                $kw
            }
            fn description(&self) -> &'static str {
                $desc
            }
            fn velocities(&self) -> VelocityNames {
                VelocityNames::Prefixed
            }
            fn frame_role(&self, _a: usize) -> &'static str {
                $role
            }
            fn slot_role(&self) -> &'static str {
                $slot
            }
            fn symbol(&self) -> SymbolKind {
                SymbolKind::Scalar
            }
            fn slots(&self) -> &'static [Slot] {
                $slots
            }
            fn identity(&self) -> Vec<f64> {
                vec![0.0]
            }
            fn sample(&self, uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64> {
                vec![uniform($lo, $hi)]
            }
            fn field(&self, _a: usize) -> Field {
                vec![(0, vec![Term::constant(1)])]
            }
        }
    };
}

scalar_kind!(
    Real,
    "R",
    "the real line; a scalar coordinate",
    "coordinate rate d/dt (not a body velocity)",
    "coordinate",
    REAL,
    -2.0,
    2.0
);
scalar_kind!(
    Circle,
    "S1",
    "the circle; a scalar angle",
    "angle rate d/dt, rad/s (not a body velocity)",
    "angle, rad",
    ANGLE,
    -std::f64::consts::PI,
    std::f64::consts::PI
);
