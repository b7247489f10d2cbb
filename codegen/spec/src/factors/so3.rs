//! `SO3`: nine slots (the rotation matrix, row-major), body frame `X_a(Q) = Q·hat(e_a)`,
//! `[X_a, X_b] = Σ_l ε_abl X_l`.

use super::*;

pub struct So3;

macro_rules! entry {
    ($s:literal, $l:literal) => {
        Slot {
            suffix: $s,
            local: $l,
            kind: SlotKind::RotationEntry,
        }
    };
}

/// The nine rotation entries, row-major (shared with `SE3`).
pub(super) const ROTATION: [Slot; 9] = [
    entry!("[0,0]", "00"),
    entry!("[0,1]", "01"),
    entry!("[0,2]", "02"),
    entry!("[1,0]", "10"),
    entry!("[1,1]", "11"),
    entry!("[1,2]", "12"),
    entry!("[2,0]", "20"),
    entry!("[2,1]", "21"),
    entry!("[2,2]", "22"),
];

/// `[X_0, X_1] = X_2`, `[X_1, X_2] = X_0`, `[X_0, X_2] = −X_1` (this order is part of the
/// generated code's determinism).
pub(super) const EPSILON: &[(usize, usize, usize, i64)] =
    &[(0, 1, 2, 1), (1, 2, 0, 1), (0, 2, 1, -1)];

/// `hat(e_a)` as a 3×3 integer matrix (0-based): `hat(w) = [[0,-w2,w1],[w2,0,-w0],[-w1,w0,0]]`.
pub fn hat_unit(a: usize) -> [[i64; 3]; 3] {
    let mut w = [0i64; 3];
    w[a] = 1;
    [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
}

/// The action of `X_a = Q·hat(e_a)` on the nine entries starting at slot `base`:
/// `(Q·hat(e_a))[i][j] = Σ_l Q[i][l]·hat[l][j]`.
// `i`, `j`, `l` are matrix indices of `Q`, `hat(e_a)` and the slots at once: an iterator over
// one of them would hide the formula above.
#[allow(clippy::needless_range_loop)]
pub(super) fn rotation_field(a: usize, base: usize) -> Field {
    let h = hat_unit(a);
    let mut field = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            let terms: Vec<Term> = (0..3)
                .filter(|&l| h[l][j] != 0)
                .map(|l| Term::new(h[l][j], Atom::Slot(base + 3 * i + l)))
                .collect();
            if !terms.is_empty() {
                field.push((base + 3 * i + j, terms));
            }
        }
    }
    field
}

/// The rotation `exp(hat(w))` (Rodrigues' formula), row-major.
///
/// ```
/// let r = nhpid_spec::rotvec([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
/// assert!((r[1][0] - 1.0).abs() < 1e-15 && (r[0][1] + 1.0).abs() < 1e-15);
/// assert_eq!(nhpid_spec::rotvec([0.0; 3]), [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
/// ```
pub fn rotvec(w: [f64; 3]) -> [[f64; 3]; 3] {
    let t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let t = t2.sqrt();
    // sin(t)/t and (1 - cos t)/t², by series near 0
    let (a, b) = if t < 1e-6 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let k = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let k2: f64 = (0..3).map(|l| k[i][l] * k[l][j]).sum();
            r[i][j] = if i == j { 1.0 } else { 0.0 } + a * k[i][j] + b * k2;
        }
    }
    r
}

/// A rotation vector drawn in the cube `[-1.8, 1.8]³` for the numeric checks, as nine slots.
pub(super) fn sample_rotation(uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64> {
    let w = [uniform(-1.8, 1.8), uniform(-1.8, 1.8), uniform(-1.8, 1.8)];
    rodrigues(w).to_vec()
}

/// `exp(hat(w))`, row-major, as the numeric checks have always sampled it (its small-angle
/// threshold differs from [`rotvec`]'s, so the sample configurations stay bit-for-bit the same).
fn rodrigues(w: [f64; 3]) -> [f64; 9] {
    let th = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let (a, b) = if th < 1e-8 {
        (1.0 - th * th / 6.0, 0.5 - th * th / 24.0)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / (th * th))
    };
    let k = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
    let mut r = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            let k2: f64 = (0..3).map(|l| k[i][l] * k[l][j]).sum();
            r[3 * i + j] = if i == j { 1.0 } else { 0.0 } + a * k[i][j] + b * k2;
        }
    }
    r
}

impl KindDesc for So3 {
    fn keyword(&self) -> &'static str {
        "SO3"
    }
    fn description(&self) -> &'static str {
        "the rotation group; a 3×3 rotation matrix with body angular velocity"
    }
    fn velocities(&self) -> VelocityNames {
        VelocityNames::Listed(3)
    }
    fn frame_role(&self, a: usize) -> &'static str {
        [
            "body angular velocity about body axis 0",
            "body angular velocity about body axis 1",
            "body angular velocity about body axis 2",
        ][a]
    }
    fn slot_role(&self) -> &'static str {
        "rotation matrix entry (body to world), row-major"
    }
    fn velocity_example(&self) -> &'static [&'static str] {
        &["w0", "w1", "w2"]
    }
    fn symbol(&self) -> SymbolKind {
        SymbolKind::Matrix { dim: 3 }
    }
    fn slots(&self) -> &'static [Slot] {
        &ROTATION
    }
    fn entry(&self, i: usize, j: usize) -> Term {
        Term::slot(3 * i + j)
    }
    fn form(&self) -> Option<Form> {
        Some(Form {
            name: "rotvec",
            args: &["a", "b", "c"],
            example: "rotvec(0.4, -0.3, 0.5)",
            meaning: "a rotation vector, exp(hat(a, b, c))",
            noun: "rotation",
            var: "Q",
        })
    }
    fn form_slots(&self, args: &[f64]) -> Vec<f64> {
        rotvec([args[0], args[1], args[2]])
            .iter()
            .flatten()
            .copied()
            .collect()
    }
    fn identity(&self) -> Vec<f64> {
        self.form_slots(&[0.0; 3])
    }
    fn sample(&self, uniform: &mut dyn FnMut(f64, f64) -> f64) -> Vec<f64> {
        sample_rotation(uniform)
    }
    fn field(&self, a: usize) -> Field {
        rotation_field(a, 0)
    }
    fn structure(&self) -> &'static [(usize, usize, usize, i64)] {
        EPSILON
    }
}
