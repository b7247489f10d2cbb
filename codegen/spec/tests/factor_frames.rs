//! Every factor kind's frame, checked numerically against what it claims: the left-invariant
//! fields `X_a(g) = g·E_a` (the entries of the matrix move as `g·E_a`), and the structure
//! constants (`[X_a, X_b] = Σ_l c^l_ab X_l`, the Lie bracket of the fields on the slots by central
//! differences). The `E_a` here are written out independently of the descriptors.

use nhpid_spec::factors::{FactorKind, KINDS, SymbolKind, matrix, slot_rates};

/// Deterministic pseudo-random numbers in `[lo, hi)`.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The Lie algebra basis `E_a` of a matrix kind, `d × d` row-major.
fn algebra(kind: FactorKind) -> Vec<Vec<f64>> {
    let hat = |a: usize, d: usize| {
        let mut m = vec![0.0; d * d];
        let (i, j) = [(2, 1), (0, 2), (1, 0)][a];
        m[i * d + j] = 1.0;
        m[j * d + i] = -1.0;
        m
    };
    match kind {
        FactorKind::SO3 => (0..3).map(|a| hat(a, 3)).collect(),
        FactorKind::SE2 => vec![
            vec![0., 0., 1., 0., 0., 0., 0., 0., 0.],
            vec![0., 0., 0., 0., 0., 1., 0., 0., 0.],
            vec![0., -1., 0., 1., 0., 0., 0., 0., 0.],
        ],
        FactorKind::SE3 => {
            let mut e: Vec<Vec<f64>> = (0..3).map(|a| hat(a, 4)).collect();
            for b in 0..3 {
                let mut m = vec![0.0; 16];
                m[b * 4 + 3] = 1.0;
                e.push(m);
            }
            e
        }
        FactorKind::R | FactorKind::S1 => Vec::new(),
    }
}

fn c(kind: FactorKind, a: usize, b: usize, l: usize) -> f64 {
    let mut out = 0.0;
    for &(i, j, k, v) in kind.desc().structure() {
        if k == l && (i, j) == (a, b) {
            out += v as f64;
        }
        if k == l && (i, j) == (b, a) {
            out -= v as f64;
        }
    }
    out
}

/// `X_a` at slots `s`, as a vector of slot rates.
fn field(kind: FactorKind, s: &[f64], a: usize) -> Vec<f64> {
    let mut e = vec![0.0; kind.frame_dim()];
    e[a] = 1.0;
    slot_rates(kind, s, &e)
}

#[test]
fn matrix_entries_move_as_g_times_e_a() {
    let mut rng = Lcg(7);
    for &kind in KINDS {
        let SymbolKind::Matrix { dim } = kind.desc().symbol() else {
            continue;
        };
        let d = dim as usize;
        let basis = algebra(kind);
        assert_eq!(basis.len(), kind.frame_dim(), "{kind:?}");
        for _ in 0..20 {
            let s = kind.desc().sample(&mut |lo, hi| rng.uniform(lo, hi));
            let g = matrix(kind, &s);
            for (a, e) in basis.iter().enumerate() {
                // d/dt g along X_a, by central differences of the slots moving along X_a
                let x = field(kind, &s, a);
                let h = 1e-6;
                let at = |t: f64| {
                    let st: Vec<f64> = s.iter().zip(&x).map(|(s, x)| s + t * x).collect();
                    matrix(kind, &st)
                };
                let (gp, gm) = (at(h), at(-h));
                for i in 0..d {
                    for j in 0..d {
                        let want: f64 = (0..d).map(|k| g[i * d + k] * e[k * d + j]).sum();
                        let fd = (gp[i * d + j] - gm[i * d + j]) / (2.0 * h);
                        assert!(
                            (fd - want).abs() < 1e-8,
                            "{kind:?}: (X_{a} g)[{i},{j}] = {fd}, (g E_{a}) = {want}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn structure_constants_are_the_brackets_of_the_fields() {
    let mut rng = Lcg(11);
    for &kind in KINDS {
        let n = kind.frame_dim();
        for _ in 0..20 {
            let s = kind.desc().sample(&mut |lo, hi| rng.uniform(lo, hi));
            let h = 1e-6;
            // ∂_i X_b: Jacobian of the field b in the slots
            let jac = |b: usize| -> Vec<Vec<f64>> {
                (0..s.len())
                    .map(|i| {
                        let (mut sp, mut sm) = (s.clone(), s.clone());
                        sp[i] += h;
                        sm[i] -= h;
                        let (fp, fm) = (field(kind, &sp, b), field(kind, &sm, b));
                        fp.iter()
                            .zip(&fm)
                            .map(|(p, m)| (p - m) / (2.0 * h))
                            .collect()
                    })
                    .collect()
            };
            for a in 0..n {
                for b in 0..n {
                    let (xa, xb) = (field(kind, &s, a), field(kind, &s, b));
                    let (ja, jb) = (jac(a), jac(b));
                    for k in 0..s.len() {
                        let bracket: f64 = (0..s.len())
                            .map(|i| xa[i] * jb[i][k] - xb[i] * ja[i][k])
                            .sum();
                        let want: f64 = (0..n)
                            .map(|l| c(kind, a, b, l) * field(kind, &s, l)[k])
                            .sum();
                        assert!(
                            (bracket - want).abs() < 1e-7,
                            "{kind:?}: [X_{a}, X_{b}] slot {k}: {bracket} vs Σ c X = {want}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn the_algebra_brackets_give_the_same_constants() {
    // [E_a, E_b] = Σ_l c^l_ab E_l with the matrix commutator
    for &kind in KINDS {
        let SymbolKind::Matrix { dim } = kind.desc().symbol() else {
            continue;
        };
        let d = dim as usize;
        let e = algebra(kind);
        let mul = |x: &[f64], y: &[f64]| -> Vec<f64> {
            (0..d * d)
                .map(|k| (0..d).map(|m| x[(k / d) * d + m] * y[m * d + k % d]).sum())
                .collect()
        };
        for a in 0..e.len() {
            for b in 0..e.len() {
                let (ab, ba) = (mul(&e[a], &e[b]), mul(&e[b], &e[a]));
                for k in 0..d * d {
                    let want: f64 = (0..e.len()).map(|l| c(kind, a, b, l) * e[l][k]).sum();
                    assert_eq!(ab[k] - ba[k], want, "{kind:?}: [E_{a}, E_{b}] entry {k}");
                }
            }
        }
    }
}

#[test]
fn forms_build_the_identity_and_the_documented_values() {
    use std::f64::consts::FRAC_PI_2;
    for &kind in KINDS {
        let d = kind.desc();
        assert_eq!(d.identity().len(), d.slots().len(), "{kind:?}");
        if let Some(form) = d.form() {
            let zero = d.form_slots(&vec![0.0; form.args.len()]);
            assert_eq!(
                zero,
                d.identity(),
                "{kind:?}: the form at 0 is the identity"
            );
            assert_eq!(FactorKind::from_form(form.name), Some(kind));
        }
    }
    let g = matrix(
        FactorKind::SE2,
        &FactorKind::SE2.desc().form_slots(&[1.0, -2.0, FRAC_PI_2]),
    );
    let want = [0.0, -1.0, 1.0, 1.0, 0.0, -2.0, 0.0, 0.0, 1.0];
    assert!(
        g.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15),
        "{g:?}"
    );
    let g = matrix(
        FactorKind::SE3,
        &FactorKind::SE3
            .desc()
            .form_slots(&[0.0, 0.0, FRAC_PI_2, 1.0, 2.0, 3.0]),
    );
    let want = [
        0.0, -1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 1.0,
    ];
    assert!(
        g.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15),
        "{g:?}"
    );
}
