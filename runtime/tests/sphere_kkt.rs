//! HandSphere against a dense, generic evaluation of the same mathematics: the full KKT matrix,
//! `X_v A` by finite differences along the retraction, and the lowered Christoffel symbols from
//! the Koszul formula with the structure constants of so(3).

mod common;

use nalgebra::{DMatrix, DVector};
use nhpid_runtime::reference::HandSphere;
use nhpid_runtime::retract;
use nhpid_runtime::{System, so3};

fn levi_civita(i: usize, j: usize, k: usize) -> f64 {
    if i > 2 || j > 2 || k > 2 {
        return 0.0;
    }
    ((i as i64 - j as i64) * (j as i64 - k as i64) * (k as i64 - i as i64)) as f64 / 2.0
}

/// `Σ_ij Γ_ijk v_i w_j`, `Γ_ijk = ½(c^l_ij g_lk − c^l_ik g_lj − c^l_jk g_li)`, `c^l_ij = ε_ijl`.
fn christoffel(g: &DMatrix<f64>, v: &[f64], w: &[f64]) -> DVector<f64> {
    let n = v.len();
    DVector::from_fn(n, |k, _| {
        let mut acc = 0.0;
        for i in 0..n {
            for j in 0..n {
                let mut gam = 0.0;
                for l in 0..n {
                    gam += levi_civita(i, j, l) * g[(l, k)]
                        - levi_civita(i, k, l) * g[(l, j)]
                        - levi_civita(j, k, l) * g[(l, i)];
                }
                acc += 0.5 * gam * v[i] * w[j];
            }
        }
        acc
    })
}

fn a_matrix(sys: &HandSphere, q: &[f64]) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(2, 5);
    for c in 0..5 {
        let mut e = [0.0; 5];
        e[c] = 1.0;
        let mut out = [0.0; 2];
        sys.constraint_apply(q, &e, &mut out);
        a[(0, c)] = out[0];
        a[(1, c)] = out[1];
    }
    a
}

/// Solve `G x + Aᵀ λ = f`, `A x = b`.
fn kkt(g: &DMatrix<f64>, a: &DMatrix<f64>, f: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
    let mut k = DMatrix::zeros(7, 7);
    k.view_mut((0, 0), (5, 5)).copy_from(g);
    k.view_mut((0, 5), (5, 2)).copy_from(&a.transpose());
    k.view_mut((5, 0), (2, 5)).copy_from(a);
    let rhs = DVector::from_iterator(7, f.iter().chain(b.iter()).copied());
    k.lu().solve(&rhs).unwrap().rows(0, 5).into_owned()
}

#[test]
fn hand_sphere_matches_the_dense_kkt_evaluation() {
    let mut sys = HandSphere::new(4.0, 2.0, 0.3);
    sys.disturbance = [0.01, -0.02, 0.005, 0.1, -0.05];
    let cases = [
        (
            [0.4, -0.3, 0.5],
            0.6,
            -0.4,
            [0.3, -1.2, 0.8],
            [0.5, 0.1, -0.2],
        ),
        (
            [2.5, 0.7, -1.0],
            -1.3,
            0.2,
            [-2.0, 0.4, 1.5],
            [-0.3, 0.9, 0.4],
        ),
        ([0.0, 0.0, 0.0], 0.0, 0.0, [0.0, 0.0, 3.0], [1.0, 0.0, 0.0]),
    ];
    for (rv, x, y, om, zo) in cases {
        let mut q = vec![0.0; 11];
        so3::write_row_major(&so3::rotvec(rv[0], rv[1], rv[2]), &mut q);
        q[9] = x;
        q[10] = y;
        let v = sys.rolling_velocity(&q, om);
        let z = sys.rolling_velocity(&q, zo);
        let g = DMatrix::from_diagonal(&DVector::from_row_slice(&[
            sys.j[0], sys.j[1], sys.j[2], sys.m, sys.m,
        ]));
        let a = a_matrix(&sys, &q);
        // (X_v A) w by central differences along q·exp(±h v).
        let xva = |w: &[f64]| {
            let h = 1e-5;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            retract(sys.layout(), &mut qp, &v, h);
            retract(sys.layout(), &mut qm, &v, -h);
            let w = DVector::from_row_slice(w);
            (a_matrix(&sys, &qp) * &w - a_matrix(&sys, &qm) * &w) / (2.0 * h)
        };
        let dv = DVector::from_row_slice(&[0.0, 0.0, 0.0, sys.kx * x, sys.kx * y]);
        let zero = DVector::zeros(2);
        let pdv = &g * kkt(&g, &a, &dv, &zero); // P_{D*} dV = G P_D G⁻¹ dV
        let (vv, zz) = (DVector::from_row_slice(&v), DVector::from_row_slice(&z));
        let gamma = -&pdv * sys.kp - &g * &vv * sys.kd - &g * &zz * sys.ki;
        let d = DVector::from_row_slice(&sys.disturbance);
        let v_dot = kkt(&g, &a, &(&gamma + &d - christoffel(&g, &v, &v)), &-xva(&v));
        let z_dot = kkt(&g, &a, &(&pdv - christoffel(&g, &v, &z)), &-xva(&z));

        let (mut vd, mut zd) = (vec![0.0; 5], vec![0.0; 5]);
        sys.rhs(&q, &v, &z, &mut vd, &mut zd).unwrap();
        for i in 0..5 {
            approx::assert_relative_eq!(vd[i], v_dot[i], epsilon = 1e-8, max_relative = 1e-8);
            approx::assert_relative_eq!(zd[i], z_dot[i], epsilon = 1e-8, max_relative = 1e-8);
        }
        let obs = sys.observe(&q, &v, &z).unwrap();
        for i in 0..5 {
            approx::assert_relative_eq!(obs.control[i], gamma[i], epsilon = 1e-12);
        }
        assert!(obs.constraint_residual < 1e-15 && obs.integral_residual < 1e-15);
    }
}
