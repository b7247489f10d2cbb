//! Rotations as expressions: the exponential of a rotation vector and the body velocity of a
//! rotation, in the symbolic core, for references `Q = rotvec(w(t))` (see `reference.rs`).
//!
//! Rodrigues' formula `exp(hat w) = cos θ I + (sin θ/θ) W + ((1 − cos θ)/θ²) w wᵀ`, `θ = |w|`,
//! has removable `0/0`s at `w = 0`, and derivatives of `θ = √(w·w)` are singular there. Written
//! with the Stumpff functions of `s = θ² = w·w` (`c_1 = sin θ/θ`, `c_2 = (1 − cos θ)/θ²`, …,
//! entire in `s`; [`nhpid_sym::Func::Stumpff`]) it has neither, and its
//! derivatives in `t` stay in the family (`c_k' = (k c_{k+2} − c_{k+1})/2`), so `ctx.diff` is
//! exact to any order and finite through the identity.
//!
//! Conventions are the runtime's (`runtime/src/so3.rs`): `hat(w) = [[0, −w₂, w₁], [w₂, 0, −w₀],
//! [−w₁, w₀, 0]]`, matrices row-major, body rates `Q̇ = Q hat(ω)`.

// Until `reference.rs` builds rotation references with them, only the tests call these.
#![cfg_attr(not(test), allow(dead_code))]

use nhpid_sym::{Ctx, Id};

/// `hat(w)`, row-major.
fn hat(ctx: &mut Ctx, w: [Id; 3]) -> [Id; 9] {
    let z = ctx.zero();
    let n = w.map(|x| ctx.neg(x));
    [z, n[2], w[1], w[2], z, n[0], n[1], w[0], z]
}

/// `exp(hat w)`, row-major, as `I + c_1(s) W + c_2(s) W²` with `W = hat(w)`, `s = w·w`:
/// `R_ij = δ_ij + c_1 W_ij + c_2 (w_i w_j − δ_ij s)`, the diagonal written
/// `1 − c_2 (w_j² + w_k²)` over the other two components. Two functions, `c_1` and `c_2`; the
/// body velocity ([`rotvec_body_velocity`]) shares `c_2`.
pub(crate) fn rotvec_matrix(ctx: &mut Ctx, w: [Id; 3]) -> [Id; 9] {
    let s = dot(ctx, w, w);
    let c1 = ctx.stumpff(1, s);
    let c2 = ctx.stumpff(2, s);
    let k = hat(ctx, w);
    let one = ctx.one();
    let mut r = [one; 9];
    for i in 0..3 {
        for j in 0..3 {
            r[3 * i + j] = if i == j {
                let (a, b) = ((i + 1) % 3, (i + 2) % 3);
                let (a2, b2) = (ctx.powi(w[a], 2), ctx.powi(w[b], 2));
                let rest = ctx.add2(a2, b2);
                let t = ctx.mul2(c2, rest);
                ctx.sub(one, t)
            } else {
                let skew = ctx.mul2(c1, k[3 * i + j]);
                let sym = ctx.mul(&[c2, w[i], w[j]]);
                ctx.add2(skew, sym)
            };
        }
    }
    r
}

/// `hat⁻¹(Rᵀ Ṙ)`: the body angular velocity `ω` of a rotation `R` with derivative `Ṙ`
/// (`Ṙ = R hat(ω)`), from the skew part as the runtime's `vee` takes it,
/// `ω = ½ (Ω₂₁ − Ω₁₂, Ω₀₂ − Ω₂₀, Ω₁₀ − Ω₀₁)` for `Ω = Rᵀ Ṙ`.
pub(crate) fn vee_of_rt_rdot(ctx: &mut Ctx, r: &[Id; 9], rdot: &[Id; 9]) -> [Id; 3] {
    // Ω_ij = Σ_k R_ki Ṙ_kj
    let omega = |ctx: &mut Ctx, i: usize, j: usize| {
        let terms: Vec<Id> = (0..3)
            .map(|k| ctx.mul2(r[3 * k + i], rdot[3 * k + j]))
            .collect();
        ctx.add(&terms)
    };
    let half = ctx.num(nhpid_sym::Rational::new(1, 2).expect("1/2"));
    let axial = |ctx: &mut Ctx, (a, b): (usize, usize), (c, d): (usize, usize)| {
        let p = omega(ctx, a, b);
        let m = omega(ctx, c, d);
        let diff = ctx.sub(p, m);
        ctx.mul2(half, diff)
    };
    [
        axial(ctx, (2, 1), (1, 2)),
        axial(ctx, (0, 2), (2, 0)),
        axial(ctx, (1, 0), (0, 1)),
    ]
}

/// The body angular velocity of `exp(hat w)` moving with `ẇ`, in closed form: the right
/// Jacobian, `ω = J_r(w) ẇ = ẇ − c_2(s) (w × ẇ) + c_3(s) w × (w × ẇ)`. Equal to
/// [`vee_of_rt_rdot`] of [`rotvec_matrix`] and its derivative (tested), and a much smaller
/// expression.
pub(crate) fn rotvec_body_velocity(ctx: &mut Ctx, w: [Id; 3], wdot: [Id; 3]) -> [Id; 3] {
    let s = dot(ctx, w, w);
    let c2 = ctx.stumpff(2, s);
    let c3 = ctx.stumpff(3, s);
    let a = cross(ctx, w, wdot);
    let b = cross(ctx, w, a);
    [0, 1, 2].map(|i| {
        let t2 = ctx.mul2(c2, a[i]);
        let t3 = ctx.mul2(c3, b[i]);
        let d = ctx.sub(wdot[i], t2);
        ctx.add2(d, t3)
    })
}

fn dot(ctx: &mut Ctx, a: [Id; 3], b: [Id; 3]) -> Id {
    let terms: Vec<Id> = (0..3).map(|i| ctx.mul2(a[i], b[i])).collect();
    ctx.add(&terms)
}

/// `a × b`.
pub(crate) fn cross(ctx: &mut Ctx, a: [Id; 3], b: [Id; 3]) -> [Id; 3] {
    [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
        let p = ctx.mul2(a[i], b[j]);
        let m = ctx.mul2(a[j], b[i]);
        ctx.sub(p, m)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};
    use nhpid_runtime::so3;
    use nhpid_sym::{Program, SymbolKind, Tape};

    /// A small deterministic generator (xorshift64*), so failures reproduce.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
        /// A direction times `norm`.
        fn vector(&mut self, norm: f64) -> Vector3<f64> {
            loop {
                let v = Vector3::new(self.uniform(), self.uniform(), self.uniform()) * 2.0
                    - Vector3::repeat(1.0);
                if v.norm() > 0.1 {
                    return v.normalize() * norm;
                }
            }
        }
    }

    /// `exp(hat w)` compiled to a tape over the symbols `w`.
    struct Compiled {
        tape: Tape,
    }

    impl Compiled {
        fn new() -> Compiled {
            let mut cx = Ctx::new();
            let w = ["w0", "w1", "w2"].map(|n| cx.symbol(n, SymbolKind::Auxiliary));
            let r = rotvec_matrix(&mut cx, w);
            assert!(cx.take_error().is_none());
            let p = Program::new(&cx, &w, &r).unwrap();
            Compiled {
                tape: Tape::from_program(&p),
            }
        }

        fn eval(&self, w: &Vector3<f64>) -> Matrix3<f64> {
            let (mut out, mut scratch) = ([0.0; 9], self.tape.scratch());
            self.tape.eval(w.as_slice(), &mut out, &mut scratch);
            Matrix3::from_row_slice(&out)
        }
    }

    /// Norms of the sample: tiny (around the runtime's own series switch, `|w|² < 1e-8`),
    /// ordinary, near and beyond π.
    fn norms(rng: &mut Rng) -> Vec<f64> {
        let pi = std::f64::consts::PI;
        let mut v = vec![0.0, 1e-300, 1e-12, 1e-9, 5e-9, 1e-8, 1e-4, 0.5, 1.0];
        v.extend([pi - 1e-9, pi - 1e-6, pi, pi + 1e-6, 2.0 * pi, 10.0]);
        v.extend((0..200).map(|_| 4.0 * rng.uniform()));
        v
    }

    #[test]
    fn the_exponential_is_a_rotation_and_agrees_with_the_runtime() {
        let exp = Compiled::new();
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut worst_orth, mut worst_det, mut worst_runtime) = (0.0f64, 0.0f64, 0.0f64);
        for n in norms(&mut rng) {
            let w = rng.vector(n);
            let r = exp.eval(&w);
            assert!(r.iter().all(|x| x.is_finite()), "w = {w}");
            worst_orth = worst_orth.max((r.transpose() * r - Matrix3::identity()).amax());
            worst_det = worst_det.max((r.determinant() - 1.0).abs());
            worst_runtime = worst_runtime.max((r - so3::exp(&w)).amax());
        }
        assert!(worst_orth < 1e-13, "RᵀR − I: {worst_orth:e}");
        assert!(worst_det < 1e-13, "det R − 1: {worst_det:e}");
        // Measured: 1.1e-15 (a few ulp of entries of size one); orthogonality 1.8e-15, det 1.6e-15.
        assert!(worst_runtime < 1e-13, "against so3::exp: {worst_runtime:e}");
        assert_eq!(exp.eval(&Vector3::zeros()), Matrix3::identity());
    }

    /// A reference rotation vector `w(t)` with its numeric value, for derivative tests.
    struct Path {
        cx: Ctx,
        t: Id,
        w: [Id; 3],
        numeric: fn(f64) -> Vector3<f64>,
    }

    /// `w(t)`: through the identity at `t = 0` along a fixed axis, through it along a turning
    /// axis, and the issue's `(0.3 sin t, 0.2 t, 0)`.
    fn paths() -> Vec<Path> {
        type Build = fn(&mut Ctx, Id) -> [Id; 3];
        type Numeric = fn(f64) -> Vector3<f64>;
        let cases: [(Build, Numeric); 3] = [
            (
                |cx, t| {
                    let z = cx.zero();
                    let k = cx.num(nhpid_sym::Rational::new(3, 10).unwrap());
                    [z, z, cx.mul2(k, t)]
                },
                |t| Vector3::new(0.0, 0.0, 0.3 * t),
            ),
            (
                |cx, t| {
                    let t2 = cx.powi(t, 2);
                    let m2 = cx.int(-2);
                    let s = cx.sin(t);
                    [cx.mul2(m2, t), t2, cx.mul2(s, t)]
                },
                |t| Vector3::new(-2.0 * t, t * t, t.sin() * t),
            ),
            (
                |cx, t| {
                    let k3 = cx.num(nhpid_sym::Rational::new(3, 10).unwrap());
                    let k2 = cx.num(nhpid_sym::Rational::new(1, 5).unwrap());
                    let s = cx.sin(t);
                    let z = cx.zero();
                    [cx.mul2(k3, s), cx.mul2(k2, t), z]
                },
                |t| Vector3::new(0.3 * t.sin(), 0.2 * t, 0.0),
            ),
        ];
        cases
            .into_iter()
            .map(|(build, numeric)| {
                let mut cx = Ctx::new();
                let t = cx.symbol("t", SymbolKind::Parameter);
                let w = build(&mut cx, t);
                Path { cx, t, w, numeric }
            })
            .collect()
    }

    /// Times through `w = 0` (`t = 0`), near it and away from it.
    const TIMES: [f64; 9] = [0.0, 1e-12, -1e-9, 1e-5, -0.01, 0.3, 1.0, 2.5, -4.0];

    fn eval_all(cx: &Ctx, t: Id, exprs: &[Id], at: f64) -> Vec<f64> {
        let p = Program::new(cx, &[t], exprs).unwrap();
        let tape = Tape::from_program(&p);
        let (mut out, mut scratch) = (vec![0.0; exprs.len()], tape.scratch());
        tape.eval(&[at], &mut out, &mut scratch);
        out
    }

    #[test]
    fn derivatives_in_t_match_finite_differences_through_the_identity() {
        for mut path in paths() {
            let (cx, t) = (&mut path.cx, path.t);
            let r = rotvec_matrix(cx, path.w);
            let d1: Vec<Id> = r.iter().map(|&e| cx.diff(e, t)).collect();
            let d2: Vec<Id> = d1.iter().map(|&e| cx.diff(e, t)).collect();
            assert!(cx.take_error().is_none());
            let exact = |at: f64| so3::exp(&(path.numeric)(at));
            for at in TIMES {
                let v1 = eval_all(cx, t, &d1, at);
                let v2 = eval_all(cx, t, &d2, at);
                assert!(v1.iter().chain(&v2).all(|x| x.is_finite()), "t = {at}");
                // Central differences with one Richardson step: O(h⁴) truncation plus
                // round-off ε/h (ε/h² for the second derivative).
                let d1 = |h: f64| (exact(at + h) - exact(at - h)) / (2.0 * h);
                let d2 = |h: f64| (exact(at + h) - 2.0 * exact(at) + exact(at - h)) / (h * h);
                let richardson =
                    |d: &dyn Fn(f64) -> Matrix3<f64>, h: f64| (d(h / 2.0) * 4.0 - d(h)) / 3.0;
                let (fd1, fd2) = (richardson(&d1, 1e-3), richardson(&d2, 2e-3));
                let e1 = (Matrix3::from_row_slice(&v1) - fd1).amax();
                let e2 = (Matrix3::from_row_slice(&v2) - fd2).amax();
                let scale = 1.0 + fd2.amax();
                assert!(e1 < 1e-10 * scale, "dR/dt at t = {at}: {e1:e}");
                assert!(e2 < 1e-7 * scale, "d²R/dt² at t = {at}: {e2:e}");
            }
        }
    }

    #[test]
    fn simplifying_and_factoring_keep_the_values() {
        // The model's pipeline may pass reference expressions through both; the Stumpff
        // functions are atoms to them, their argument `w·w` is rewritten like any other.
        for mut path in paths() {
            let (cx, t) = (&mut path.cx, path.t);
            let r = rotvec_matrix(cx, path.w);
            let d: Vec<Id> = r.iter().map(|&e| cx.diff(e, t)).collect();
            let all: Vec<Id> = r.iter().copied().chain(d).collect();
            let simplified: Vec<Id> = all.iter().map(|&e| cx.simplify(e)).collect();
            let factored: Vec<Id> = all.iter().map(|&e| cx.factor_common(e)).collect();
            assert!(cx.take_error().is_none());
            for at in TIMES {
                let want = eval_all(cx, t, &all, at);
                for got in [
                    eval_all(cx, t, &simplified, at),
                    eval_all(cx, t, &factored, at),
                ] {
                    for (a, b) in want.iter().zip(&got) {
                        assert!(
                            (a - b).abs() < 1e-13 * (1.0 + a.abs()),
                            "t = {at}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn at_the_identity_the_entries_and_their_derivatives_are_exact_numbers() {
        let mut path = paths().remove(1);
        let (cx, t) = (&mut path.cx, path.t);
        let r = rotvec_matrix(cx, path.w);
        let zero = cx.zero();
        for (i, &e) in r.iter().enumerate() {
            let d = cx.diff(e, t);
            let at0 = cx.substitute(e, &[(t, zero)]);
            let want = if i % 4 == 0 { "1" } else { "0" };
            assert_eq!(cx.display(at0), want, "R[{i}] at t = 0");
            let d0 = cx.substitute(d, &[(t, zero)]);
            assert!(
                cx.as_rational(d0).is_some(),
                "Ṙ[{i}](0) = {}",
                cx.display(d0)
            );
        }
        // w(t) = (−2t, t², t sin t): ẇ(0) = (−2, 0, 0), so Ṙ(0) = hat(ẇ(0)).
        let d = cx.diff(r[7], t);
        let d0 = cx.substitute(d, &[(t, zero)]);
        assert_eq!(cx.display(d0), "-2");
    }

    #[test]
    fn the_body_velocity_matches_a_finite_difference_of_the_rotation() {
        // ζ for w(t) = (0.3 sin t, 0.2 t, 0), as the unconstrained rigid-body reference.
        let mut path = paths().remove(2);
        let (cx, t) = (&mut path.cx, path.t);
        let r = rotvec_matrix(cx, path.w);
        let rdot = r.map(|e| cx.diff(e, t));
        let zeta = vee_of_rt_rdot(cx, &r, &rdot);
        let wdot = path.w.map(|e| cx.diff(e, t));
        let closed = rotvec_body_velocity(cx, path.w, wdot);
        let zeta_dot = zeta.map(|e| cx.diff(e, t));
        let closed_dot = closed.map(|e| cx.diff(e, t));
        assert!(cx.take_error().is_none());
        let q = |at: f64| so3::exp(&(path.numeric)(at));
        for at in TIMES {
            let v = eval_all(cx, t, &zeta, at);
            let c = eval_all(cx, t, &closed, at);
            let vd = eval_all(cx, t, &zeta_dot, at);
            let cd = eval_all(cx, t, &closed_dot, at);
            // ω ≈ (log(Q(t)ᵀQ(t+h)) − log(Q(t)ᵀQ(t−h)))/2h, O(h²).
            let h = 1e-5;
            let fwd = so3::log(&(q(at).transpose() * q(at + h)));
            let bwd = so3::log(&(q(at).transpose() * q(at - h)));
            let fd = (fwd - bwd) / (2.0 * h);
            let v = Vector3::from_column_slice(&v);
            assert!((v - fd).amax() < 1e-9, "ζ at t = {at}: {v} vs {fd}");
            assert!(
                (v - Vector3::from_column_slice(&c)).amax() < 1e-14,
                "J_r ẇ at t = {at}"
            );
            assert!(
                vd.iter()
                    .zip(&cd)
                    .all(|(a, b)| (a - b).abs() < 1e-13 && a.is_finite()),
                "ζ̇ at t = {at}: {vd:?} vs {cd:?}"
            );
        }
    }

    #[test]
    fn the_closed_form_body_velocity_is_the_smaller_program() {
        let mut path = paths().remove(2);
        let (cx, t) = (&mut path.cx, path.t);
        let r = rotvec_matrix(cx, path.w);
        let rdot = r.map(|e| cx.diff(e, t));
        let zeta = vee_of_rt_rdot(cx, &r, &rdot);
        let wdot = path.w.map(|e| cx.diff(e, t));
        let closed = rotvec_body_velocity(cx, path.w, wdot);
        let flops = |cx: &Ctx, e: &[Id]| Program::new(cx, &[t], e).unwrap().flops().total();
        let (a, b) = (flops(cx, &zeta), flops(cx, &closed));
        assert!(b < a, "J_r ẇ: {b} flops, vee(RᵀṘ): {a}");
    }
}
