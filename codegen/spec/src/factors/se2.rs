//! `SE2`: planar rigid motions `g = [[cos θ, −sin θ, x], [sin θ, cos θ, y], [0, 0, 1]]`, stored as
//! the three slots `(x, y, θ)` (so the runtime state is on the group exactly), with the
//! left-invariant body frame `X_a(g) = g·E_a` for the velocities `(vx, vy, w)`:
//! `ẋ = cos θ·vx − sin θ·vy`, `ẏ = sin θ·vx + cos θ·vy`, `θ̇ = w`. Brackets
//! `[E_w, E_vx] = E_vy`, `[E_w, E_vy] = −E_vx`, `[E_vx, E_vy] = 0`.

use super::*;

pub struct Se2;

const SLOTS: &[Slot] = &[
    Slot {
        suffix: ".x",
        local: "_x",
        kind: SlotKind::Coordinate,
    },
    Slot {
        suffix: ".y",
        local: "_y",
        kind: SlotKind::Coordinate,
    },
    Slot {
        suffix: ".theta",
        local: "_theta",
        kind: SlotKind::Angle,
    },
];

const X: usize = 0;
const Y: usize = 1;
const TH: usize = 2;

impl KindDesc for Se2 {
    fn keyword(&self) -> &'static str {
        "SE2"
    }
    fn description(&self) -> &'static str {
        "planar rigid motions; a 3×3 homogeneous matrix with body velocities (forward, lateral, turning rate)"
    }
    fn velocities(&self) -> VelocityNames {
        VelocityNames::Listed(3)
    }
    fn frame_role(&self, a: usize) -> &'static str {
        [
            "body velocity: forward (body x axis)",
            "body velocity: lateral (body y axis)",
            "turning rate (body angular velocity)",
        ][a]
    }
    fn slot_role(&self) -> &'static str {
        "planar pose: x, y (world), heading theta (rad)"
    }
    fn velocity_example(&self) -> &'static [&'static str] {
        &["vx", "vy", "w"]
    }
    fn symbol(&self) -> SymbolKind {
        SymbolKind::Matrix { dim: 3 }
    }
    fn slots(&self) -> &'static [Slot] {
        SLOTS
    }
    fn entry(&self, i: usize, j: usize) -> Term {
        match (i, j) {
            (0, 0) | (1, 1) => Term::new(1, Atom::Cos(TH)),
            (0, 1) => Term::new(-1, Atom::Sin(TH)),
            (1, 0) => Term::new(1, Atom::Sin(TH)),
            (0, 2) => Term::slot(X),
            (1, 2) => Term::slot(Y),
            (2, 2) => Term::constant(1),
            _ => Term::constant(0),
        }
    }
    fn form(&self) -> Option<Form> {
        Some(Form {
            name: "se2",
            args: &["x", "y", "theta"],
            example: "se2(1, -0.1, 0.6)",
            meaning: "position (x, y) and heading theta",
            noun: "rigid motion",
            var: "P",
        })
    }
    fn identity(&self) -> Vec<f64> {
        vec![0.0; 3]
    }
    fn sample(&self, uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64> {
        let pi = std::f64::consts::PI;
        vec![uniform(-2.0, 2.0), uniform(-2.0, 2.0), uniform(-pi, pi)]
    }
    fn field(&self, a: usize) -> Field {
        let (c, s) = (Atom::Cos(TH), Atom::Sin(TH));
        match a {
            // X_vx = g·E_vx: the first column of the rotation
            0 => vec![(X, vec![Term::new(1, c)]), (Y, vec![Term::new(1, s)])],
            // X_vy: the second column
            1 => vec![(X, vec![Term::new(-1, s)]), (Y, vec![Term::new(1, c)])],
            _ => vec![(TH, vec![Term::constant(1)])],
        }
    }
    fn structure(&self) -> &'static [(usize, usize, usize, i64)] {
        // [X_vx, X_w] = −X_vy, [X_vy, X_w] = X_vx
        &[(0, 2, 1, -1), (1, 2, 0, 1)]
    }
}
