//! `SE3`: rigid motions in space `g = [[R, p], [0, 1]]`, stored as twelve slots (`R` row-major,
//! then `p`), with the left-invariant body frame for `(ω, v)`: `Ṙ = R·hat(ω)`, `ṗ = R v`.
//! Brackets `[E_ωa, E_ωb] = ε_abl E_ωl`, `[E_ωa, E_vb] = ε_abl E_vl`, `[E_va, E_vb] = 0`.

use super::so3::{ROTATION, rotation_field, rotvec, sample_rotation};
use super::*;

pub struct Se3;

const SLOTS: [Slot; 12] = {
    let mut s = [Slot {
        suffix: "",
        local: "",
        kind: SlotKind::Coordinate,
    }; 12];
    let mut k = 0;
    while k < 9 {
        s[k] = ROTATION[k];
        k += 1;
    }
    s[9] = Slot {
        suffix: ".x",
        local: "_x",
        kind: SlotKind::Coordinate,
    };
    s[10] = Slot {
        suffix: ".y",
        local: "_y",
        kind: SlotKind::Coordinate,
    };
    s[11] = Slot {
        suffix: ".z",
        local: "_z",
        kind: SlotKind::Coordinate,
    };
    s
};

/// `ε` on the rotation block and on (rotation, translation) pairs.
const STRUCTURE: &[(usize, usize, usize, i64)] = &[
    (0, 1, 2, 1),
    (1, 2, 0, 1),
    (0, 2, 1, -1),
    // [E_ωa, E_vb] = ε_abl E_vl (v indices are 3 + b)
    (0, 4, 5, 1),
    (0, 5, 4, -1),
    (1, 3, 5, -1),
    (1, 5, 3, 1),
    (2, 3, 4, 1),
    (2, 4, 3, -1),
];

impl KindDesc for Se3 {
    fn keyword(&self) -> &'static str {
        "SE3"
    }
    fn description(&self) -> &'static str {
        "rigid motions in space; a 4×4 homogeneous matrix with body angular then body linear velocity"
    }
    fn velocities(&self) -> VelocityNames {
        VelocityNames::Listed(6)
    }
    fn frame_role(&self, a: usize) -> &'static str {
        [
            "body angular velocity about body axis 0",
            "body angular velocity about body axis 1",
            "body angular velocity about body axis 2",
            "body linear velocity along body axis 0",
            "body linear velocity along body axis 1",
            "body linear velocity along body axis 2",
        ][a]
    }
    fn slot_role(&self) -> &'static str {
        "rigid motion: rotation entries (body to world, row-major), then position x, y, z (world)"
    }
    fn velocity_example(&self) -> &'static [&'static str] {
        &["w0", "w1", "w2", "v0", "v1", "v2"]
    }
    fn symbol(&self) -> SymbolKind {
        SymbolKind::Matrix { dim: 4 }
    }
    fn slots(&self) -> &'static [Slot] {
        &SLOTS
    }
    fn entry(&self, i: usize, j: usize) -> Term {
        match (i, j) {
            (0..3, 0..3) => Term::slot(3 * i + j),
            (0..3, 3) => Term::slot(9 + i),
            (3, 3) => Term::constant(1),
            _ => Term::constant(0),
        }
    }
    fn form(&self) -> Option<Form> {
        Some(Form {
            name: "se3",
            args: &["a", "b", "c", "px", "py", "pz"],
            example: "se3(0.4, -0.3, 0.5, 1, 0, 0.1)",
            meaning: "a rotation vector, exp(hat(a, b, c)), then the position",
            noun: "rigid motion",
            var: "P",
        })
    }
    fn form_slots(&self, args: &[f64]) -> Vec<f64> {
        let mut s: Vec<f64> = rotvec([args[0], args[1], args[2]])
            .iter()
            .flatten()
            .copied()
            .collect();
        s.extend_from_slice(&args[3..6]);
        s
    }
    fn identity(&self) -> Vec<f64> {
        self.form_slots(&[0.0; 6])
    }
    fn sample(&self, uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64> {
        let mut s = sample_rotation(uniform);
        s.extend((0..3).map(|_| uniform(-2.0, 2.0)));
        s
    }
    fn field(&self, a: usize) -> Field {
        if a < 3 {
            return rotation_field(a, 0);
        }
        // X_{v_b}: ṗ_i = R[i][b]
        let b = a - 3;
        (0..3)
            .map(|i| (9 + i, vec![Term::slot(3 * i + b)]))
            .collect()
    }
    fn structure(&self) -> &'static [(usize, usize, usize, i64)] {
        STRUCTURE
    }
}
