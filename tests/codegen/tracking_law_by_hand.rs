//! The tracking law of docs/model.md ("Tracking"), written out by hand from its Lie-algebra form
//! — matrices `hat`, `vee`, `Ad`, `ad`, `ad*`, analytic reference motions and Morse
//! differentials, nothing from the model — against the generated code (`nhpid::system!`) and the
//! tapes, at random states and times on SE(2), SO(3) and SE(3), each with a non-diagonal metric
//! and a constraint:
//!
//! `γ = −k_p P_{D*} dV(E) − k_i 𝕀 z + P_{D*}(𝕀 F_r − k_d 𝕀 ζ_E)`, with `E = g_r⁻¹ g`,
//! `η_r = Ad_{E⁻¹} ζ_r`, `ζ_E = ζ − η_r`, `η̇_r = Ad_{E⁻¹} ζ̇_r + ad_{η_r} ζ_E` and
//! `𝕀 F_r = 𝕀 η̇_r − ad*_{ζ_E} 𝕀 η_r − ad*_{η_r} 𝕀 ζ_E − ad*_{η_r} 𝕀 η_r`.
//!
//! The law the code ran before differed from this by `P_{D*} ad*_{η_r}(𝕀 ζ_E)`, which this
//! test sees (it is of order one at these states).

mod generated {
    pub mod sleigh {
        nhpid::system!("tests/data/tracking_sleigh_se2.nhpid");
    }
    pub mod body {
        nhpid::system!("tests/data/tracking_body_so3.nhpid");
    }
    pub mod space {
        nhpid::system!("tests/data/tracking_body_se3.nhpid");
    }
}

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use nhpid::interp::TapeSystem;
use nhpid_model::{BlockInputs, BlockKind};

/// `(g_r, ζ_r, ζ̇_r)`: the reference configuration, its velocity and acceleration.
type Reference = (DMatrix<f64>, Vec<f64>, Vec<f64>);

/// One group of the test: its Lie algebra as matrices, its reference motion and Morse function.
struct Case {
    name: &'static str,
    spec: &'static str,
    /// `hat(ξ)`, the Lie-algebra element of frame components `ξ`.
    hat: fn(&[f64]) -> DMatrix<f64>,
    /// The homogeneous matrix of a configuration in the state layout.
    config: fn(&[f64]) -> DMatrix<f64>,
    /// `(g_r, ζ_r, ζ̇_r)` at `t`.
    reference: fn(f64) -> Reference,
    /// `dV` at the error `E` in the left-invariant coframe: `X_a V (E)`.
    dv: fn(&DMatrix<f64>) -> Vec<f64>,
    /// The metric, the constraint rows (body frame) and the gains `k_p, k_d, k_i`.
    metric: DMatrix<f64>,
    constraints: DMatrix<f64>,
    gains: [f64; 3],
}

fn vee(case: &Case, m: &DMatrix<f64>) -> Vec<f64> {
    // `hat` is linear: read the components off against the basis.
    let n = case.metric.nrows();
    let basis: Vec<DMatrix<f64>> = (0..n).map(|k| (case.hat)(&unit(n, k))).collect();
    // least squares on the basis (exact: m is in the algebra)
    let cols: Vec<DVector<f64>> = basis
        .iter()
        .map(|b| DVector::from_column_slice(b.as_slice()))
        .collect();
    let a = DMatrix::from_columns(&cols);
    let x = (a.transpose() * &a)
        .lu()
        .solve(&(a.transpose() * DVector::from_column_slice(m.as_slice())))
        .unwrap();
    x.iter().copied().collect()
}

fn unit(n: usize, k: usize) -> Vec<f64> {
    (0..n).map(|i| if i == k { 1.0 } else { 0.0 }).collect()
}

/// `[a, b]`, the matrix commutator.
fn bracket(case: &Case, a: &[f64], b: &[f64]) -> Vec<f64> {
    let (ha, hb) = ((case.hat)(a), (case.hat)(b));
    vee(case, &(&ha * &hb - &hb * &ha))
}

/// `Ad_g ξ = g hat(ξ) g⁻¹`.
fn adjoint(case: &Case, g: &DMatrix<f64>, xi: &[f64]) -> Vec<f64> {
    vee(
        case,
        &(g * (case.hat)(xi) * g.clone().try_inverse().unwrap()),
    )
}

/// `ad*_a μ`: `⟨ad*_a μ, b⟩ = ⟨μ, [a, b]⟩`.
fn coadjoint(case: &Case, a: &[f64], mu: &[f64]) -> Vec<f64> {
    let n = mu.len();
    (0..n)
        .map(|k| dot(mu, &bracket(case, a, &unit(n, k))))
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn lin(terms: &[(f64, &[f64])]) -> Vec<f64> {
    let n = terms[0].1.len();
    (0..n)
        .map(|i| terms.iter().map(|(c, v)| c * v[i]).sum())
        .collect()
}

fn apply(m: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (m * DVector::from_column_slice(x))
        .iter()
        .copied()
        .collect()
}

/// The law of docs/model.md at one state and time.
fn law_by_hand(case: &Case, q: &[f64], v: &[f64], z: &[f64], t: f64) -> Vec<f64> {
    let [kp, kd, ki] = case.gains;
    let g = &case.metric;
    let (gr, zeta_r, zeta_r_dot) = (case.reference)(t);
    let e = gr.try_inverse().unwrap() * (case.config)(q);
    let e_inv = e.clone().try_inverse().unwrap();
    let eta = adjoint(case, &e_inv, &zeta_r);
    let ze = lin(&[(1.0, v), (-1.0, &eta)]);
    // d/dt Ad_{E⁻¹} ζ_r = Ad_{E⁻¹} ζ̇_r − ad_{ζ_E} η_r   (Ė = E ζ_E)
    let eta_dot = lin(&[
        (1.0, &adjoint(case, &e_inv, &zeta_r_dot)),
        (1.0, &bracket(case, &eta, &ze)),
    ]);
    let (g_eta, g_ze) = (apply(g, &eta), apply(g, &ze));
    let feedforward = lin(&[
        (1.0, &apply(g, &eta_dot)),
        (-1.0, &coadjoint(case, &ze, &g_eta)),
        (-1.0, &coadjoint(case, &eta, &g_ze)),
        (-1.0, &coadjoint(case, &eta, &g_eta)),
    ]);
    // P_{D*} = I − Aᵀ (A G⁻¹ Aᵀ)⁻¹ A G⁻¹ on covectors
    let a = &case.constraints;
    let gi = g.clone().try_inverse().unwrap();
    let n = g.nrows();
    let p = DMatrix::identity(n, n)
        - a.transpose() * (a * &gi * a.transpose()).try_inverse().unwrap() * a * &gi;
    let dv = (case.dv)(&e);
    let w = lin(&[(1.0, &feedforward), (-kd, &g_ze)]);
    lin(&[
        (-kp, &apply(&p, &dv)),
        (-ki, &apply(g, z)),
        (1.0, &apply(&p, &w)),
    ])
}

fn so3_hat(w: &[f64]) -> Matrix3<f64> {
    Matrix3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

fn dyn3(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(3, 3, |i, j| m[(i, j)])
}

fn se3_of(r: &Matrix3<f64>, p: &[f64]) -> DMatrix<f64> {
    let mut m = DMatrix::identity(4, 4);
    for i in 0..3 {
        for j in 0..3 {
            m[(i, j)] = r[(i, j)];
        }
        m[(i, 3)] = p[i];
    }
    m
}

fn se2_of(x: f64, y: f64, th: f64) -> DMatrix<f64> {
    let (s, c) = th.sin_cos();
    DMatrix::from_row_slice(3, 3, &[c, -s, x, s, c, y, 0.0, 0.0, 1.0])
}

/// `−Σ k_i (R hat(e_a))_ii`, the differential of `Σ k_i (1 − R_ii)` along `X_a`.
fn trace_morse_dv(r: &Matrix3<f64>, k: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|a| {
        let m = r * so3_hat(&unit(3, a));
        -(0..3).map(|i| k[i] * m[(i, i)]).sum::<f64>()
    })
}

fn cases() -> Vec<Case> {
    let (m, j, a) = (1.0, 0.2, 0.5);
    vec![
        Case {
            name: "SE(2) sleigh",
            spec: "tests/data/tracking_sleigh_se2.nhpid",
            hat: |x| {
                DMatrix::from_row_slice(3, 3, &[0.0, -x[2], x[0], x[2], 0.0, x[1], 0.0, 0.0, 0.0])
            },
            config: |q| se2_of(q[0], q[1], q[2]),
            reference: |t| {
                let (p, pd, pdd) = (
                    [2.0 * (0.3 * t).cos(), (0.7 * t).sin()],
                    [-0.6 * (0.3 * t).sin(), 0.7 * (0.7 * t).cos()],
                    [-0.18 * (0.3 * t).cos(), -0.49 * (0.7 * t).sin()],
                );
                let (th, thd, thdd) =
                    (0.3 * t + 0.5 * t.sin(), 0.3 + 0.5 * t.cos(), -0.5 * t.sin());
                let (s, c) = th.sin_cos();
                let rt = |x: [f64; 2]| [c * x[0] + s * x[1], -s * x[0] + c * x[1]];
                let (u, ud) = (rt(pd), rt(pdd));
                // d/dt (R(θ)ᵀ ṗ) = R(θ)ᵀ p̈ − θ̇ J R(θ)ᵀ ṗ,  J = [[0, −1], [1, 0]]
                let acc = [ud[0] + thd * u[1], ud[1] - thd * u[0]];
                (
                    se2_of(p[0], p[1], th),
                    vec![u[0], u[1], thd],
                    vec![acc[0], acc[1], thdd],
                )
            },
            dv: |e| {
                let (px, py, c, s) = (e[(0, 2)], e[(1, 2)], e[(0, 0)], e[(1, 0)]);
                // V = ½|p|² + 1 − cos θ; X_vx, X_vy move p along the body axes, X_w turns θ
                vec![px * c + py * s, -px * s + py * c, s]
            },
            metric: DMatrix::from_row_slice(
                3,
                3,
                &[m, 0.0, 0.0, 0.0, m, m * a, 0.0, m * a, j + m * a * a],
            ),
            constraints: DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 0.0]),
            gains: [4.0, 2.0, 0.3],
        },
        Case {
            name: "SO(3) body",
            spec: "tests/data/tracking_body_so3.nhpid",
            hat: |w| dyn3(&so3_hat(w)),
            config: |q| DMatrix::from_row_slice(3, 3, &q[..9]),
            reference: |t| {
                let n = Vector3::new(0.6, 0.8, 0.0);
                let (phi, phid, phidd) =
                    (0.3 * t.sin() + 0.2 * t, 0.3 * t.cos() + 0.2, -0.3 * t.sin());
                let r = Rotation3::from_scaled_axis(n * phi).into_inner();
                // a fixed axis: body and spatial angular velocity are both n φ̇
                (
                    dyn3(&r),
                    (n * phid).as_slice().to_vec(),
                    (n * phidd).as_slice().to_vec(),
                )
            },
            dv: |e| {
                let r = Matrix3::from_fn(|i, j| e[(i, j)]);
                trace_morse_dv(&r, [1.0, 2.0, 3.0]).to_vec()
            },
            metric: DMatrix::from_row_slice(3, 3, &[1.0, 0.2, 0.0, 0.2, 2.0, 0.1, 0.0, 0.1, 3.0]),
            constraints: DMatrix::from_row_slice(1, 3, &[0.0, 0.0, 1.0]),
            gains: [4.0, 3.0, 0.5],
        },
        Case {
            name: "SE(3) body",
            spec: "tests/data/tracking_body_se3.nhpid",
            hat: |x| {
                let r = so3_hat(&x[..3]);
                se3_of(&r, &x[3..])
                    - DMatrix::from_fn(4, 4, |i, j| if i == 3 && j == 3 { 1.0 } else { 0.0 })
            },
            config: |q| {
                let r = Matrix3::from_row_slice(&q[..9]);
                se3_of(&r, &q[9..12])
            },
            reference: |t| {
                let n = Vector3::new(0.0, 0.6, 0.8);
                let (phi, phid, phidd) =
                    (0.4 * t.sin() + 0.3 * t, 0.4 * t.cos() + 0.3, -0.4 * t.sin());
                let r = Rotation3::from_scaled_axis(n * phi).into_inner();
                let pd = Vector3::new(-t.sin(), 0.5 * (0.5 * t).cos(), 0.1);
                let pdd = Vector3::new(-t.cos(), -0.25 * (0.5 * t).sin(), 0.0);
                let p = [t.cos(), (0.5 * t).sin(), 0.1 * t];
                let w = n * phid;
                let lin_v = r.transpose() * pd;
                // d/dt (R_rᵀ ṗ_r) = R_rᵀ p̈_r − hat(ω_r) R_rᵀ ṗ_r
                let lin_a = r.transpose() * pdd - w.cross(&lin_v);
                let wd = n * phidd;
                (
                    se3_of(&r, &p),
                    [w.as_slice(), lin_v.as_slice()].concat(),
                    [wd.as_slice(), lin_a.as_slice()].concat(),
                )
            },
            dv: |e| {
                let r = Matrix3::from_fn(|i, j| e[(i, j)]);
                let p = Vector3::new(e[(0, 3)], e[(1, 3)], e[(2, 3)]);
                let mut out = trace_morse_dv(&r, [1.0, 2.0, 3.0]).to_vec();
                // X_{v_a} moves p along the body axis a: p ↦ p + R e_a
                out.extend((0..3).map(|k| p.dot(&r.column(k))));
                out
            },
            metric: DMatrix::from_row_slice(
                6,
                6,
                &[
                    1.0, 0.0, 0.0, 0.0, 0.0, 0.0, //
                    0.0, 1.5, 0.0, 0.0, 0.0, 0.3, //
                    0.0, 0.0, 2.0, 0.0, -0.2, 0.0, //
                    0.0, 0.0, 0.0, 2.0, 0.0, 0.0, //
                    0.0, 0.0, -0.2, 0.0, 2.0, 0.0, //
                    0.0, 0.3, 0.0, 0.0, 0.0, 2.0,
                ],
            ),
            constraints: DMatrix::from_row_slice(1, 6, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
            gains: [3.0, 2.0, 0.4],
        },
    ]
}

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

/// A random configuration in the state layout of `case` and a velocity and integral state in
/// `D` (the constraint rows are single body components: zero them).
fn random_state(case: &Case, rng: &mut Lcg) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = case.metric.nrows();
    let q = match n {
        3 if case.name.starts_with("SE(2)") => {
            vec![2.0 * rng.next(), 2.0 * rng.next(), 3.0 * rng.next()]
        }
        3 => {
            let r = Rotation3::from_scaled_axis(Vector3::from_vec(rng.vec(3)) * 1.5).into_inner();
            (0..9).map(|k| r[(k / 3, k % 3)]).collect()
        }
        _ => {
            let r = Rotation3::from_scaled_axis(Vector3::from_vec(rng.vec(3)) * 1.5).into_inner();
            let mut q: Vec<f64> = (0..9).map(|k| r[(k / 3, k % 3)]).collect();
            q.extend(rng.vec(3).iter().map(|x| 2.0 * x));
            q
        }
    };
    let admissible = |mut x: Vec<f64>| {
        for row in case.constraints.row_iter() {
            let k = row.iter().position(|c| *c != 0.0).unwrap();
            x[k] = 0.0;
        }
        x
    };
    (q, admissible(rng.vec(n)), admissible(rng.vec(n)))
}

fn tape_of(case: &Case) -> TapeSystem {
    let path = format!("{}/{}", env!("CARGO_MANIFEST_DIR"), case.spec);
    let loaded = nhpid::load::model_from_path(path).expect("spec");
    TapeSystem::new(&loaded.model).expect("tapes")
}

fn generated_pid(case: &Case, q: &[f64], v: &[f64], z: &[f64], t: f64) -> Vec<f64> {
    macro_rules! pid_of {
        ($sys:ty) => {
            <$sys>::default()
                .pid(
                    q.try_into().unwrap(),
                    v.try_into().unwrap(),
                    z.try_into().unwrap(),
                    t,
                )
                .unwrap()
                .as_slice()
                .to_vec()
        };
    }
    match case.spec {
        s if s.ends_with("se2.nhpid") => pid_of!(generated::sleigh::SleighTrack),
        s if s.ends_with("so3.nhpid") => pid_of!(generated::body::BodyTrack),
        _ => pid_of!(generated::space::SpaceTrack),
    }
}

#[test]
fn the_tracking_law_is_the_documented_one_on_se2_so3_and_se3() {
    for case in cases() {
        let tape = tape_of(&case);
        let mut rng = Lcg(41);
        let mut largest_term = 0.0f64;
        for _ in 0..40 {
            let (q, v, z) = random_state(&case, &mut rng);
            let t = 10.0 * rng.next().abs();
            let want = law_by_hand(&case, &q, &v, &z, t);
            let inputs = BlockInputs {
                config: &q,
                velocity: &v,
                integral: &z,
                time: &[t],
                ..Default::default()
            };
            let from_tape = tape.eval_block(BlockKind::Pid, inputs).unwrap();
            let from_code = generated_pid(&case, &q, &v, &z, t);
            let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for (what, got) in [("tapes", &from_tape), ("generated", &from_code)] {
                assert_eq!(got.len(), want.len());
                for k in 0..want.len() {
                    assert!(
                        (got[k] - want[k]).abs() <= 1e-11 * scale,
                        "{}: {what} γ[{k}] = {} by hand {} (t = {t}, q = {q:?}, v = {v:?})",
                        case.name,
                        got[k],
                        want[k]
                    );
                }
            }
            // the term the two candidate laws differ by is not small here, so the test tells
            // them apart
            let (gr, zeta_r, _) = (case.reference)(t);
            let e = gr.try_inverse().unwrap() * (case.config)(&q);
            let eta = adjoint(&case, &e.try_inverse().unwrap(), &zeta_r);
            let ze = lin(&[(1.0, &v), (-1.0, &eta)]);
            let term = coadjoint(&case, &eta, &apply(&case.metric, &ze));
            largest_term = term.iter().fold(largest_term, |m, x| m.max(x.abs()));
        }
        assert!(
            largest_term > 0.1,
            "{}: ad*_η 𝕀ζ_E at most {largest_term}",
            case.name
        );
    }
}
