//! The SE(2) and SE(3) exponentials against the flow they stand for (a constant body velocity,
//! integrated by fine RK4 steps, whose round-off is about 1e-13), near angle 0 — where the closed forms switch to series — and
//! near π; the group laws; and the retraction of each kind through the `KindOps` table.

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};
use nhpid_runtime::KINDS;
use nhpid_runtime::{se2, se3, so3};

/// `(x, y, θ)` after unit time at constant body velocity `xi`, by 2000 RK4 steps.
fn se2_flow(xi: [f64; 3]) -> [f64; 3] {
    let f = |g: [f64; 3]| {
        let (s, c) = g[2].sin_cos();
        [c * xi[0] - s * xi[1], s * xi[0] + c * xi[1], xi[2]]
    };
    let (mut g, h) = ([0.0; 3], 1.0 / 2000.0);
    for _ in 0..2000 {
        let add = |g: [f64; 3], k: [f64; 3], a: f64| std::array::from_fn(|i| g[i] + a * k[i]);
        let k1 = f(g);
        let k2 = f(add(g, k1, h / 2.0));
        let k3 = f(add(g, k2, h / 2.0));
        let k4 = f(add(g, k3, h));
        g = std::array::from_fn(|i| g[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    g
}

#[test]
fn se2_exp_is_the_flow_of_a_constant_body_velocity() {
    let pi = std::f64::consts::PI;
    for w in [
        0.0,
        1e-12,
        1e-8,
        9.9e-5,
        1e-4,
        1.01e-4,
        1e-3,
        0.5,
        pi - 1e-7,
        pi,
        pi + 1e-7,
        -3.0,
    ] {
        for (vx, vy) in [(1.0, 0.0), (0.3, -0.7), (-2.0, 1.5)] {
            let g = se2::exp([vx, vy, w]);
            let want = se2_flow([vx, vy, w]);
            for k in 0..3 {
                assert!((g[k] - want[k]).abs() < 1e-12, "w = {w}: {g:?} vs {want:?}");
            }
        }
    }
}

#[test]
fn se2_group_laws() {
    let (g, h, k) = ([0.3, -1.0, 2.5], [1.2, 0.4, -0.9], [-0.5, 2.0, 0.1]);
    let l = se2::compose(se2::compose(g, h), k);
    let r = se2::compose(g, se2::compose(h, k));
    for i in 0..3 {
        assert_relative_eq!(l[i], r[i], epsilon = 1e-14);
    }
    let e = se2::compose(se2::inverse(g), g);
    assert!(e.iter().all(|x| x.abs() < 1e-15));
    // the matrix of a product is the product of the matrices
    let m = |g| Matrix3::from_fn(|i, j| se2::matrix(g)[i][j]);
    assert_relative_eq!(m(se2::compose(g, h)), m(g) * m(h), epsilon = 1e-14);
}

/// `(R, p)` after unit time at constant body velocity `(w, v)`, by 2000 RK4 steps.
fn se3_flow(w: Vector3<f64>, v: Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let f = |r: &Matrix3<f64>| (r * so3::hat(&w), r * v);
    let (mut r, mut p, h) = (Matrix3::identity(), Vector3::zeros(), 1.0 / 2000.0);
    for _ in 0..2000 {
        let (k1r, k1p) = f(&r);
        let (k2r, k2p) = f(&(r + k1r * (h / 2.0)));
        let (k3r, k3p) = f(&(r + k2r * (h / 2.0)));
        let (k4r, k4p) = f(&(r + k3r * h));
        r += (k1r + k2r * 2.0 + k3r * 2.0 + k4r) * (h / 6.0);
        p += (k1p + k2p * 2.0 + k3p * 2.0 + k4p) * (h / 6.0);
    }
    (r, p)
}

#[test]
fn se3_exp_is_the_flow_of_a_constant_body_velocity() {
    let pi = std::f64::consts::PI;
    let axis = Vector3::new(0.36, -0.48, 0.8);
    for t in [
        0.0,
        1e-12,
        1e-6,
        9.9e-3,
        1e-2,
        1.01e-2,
        0.3,
        pi - 1e-7,
        pi,
        3.5,
    ] {
        for v in [Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.3, -0.7, 2.0)] {
            let (r, p) = se3::exp(&(axis * t), &v);
            let (rw, pw) = se3_flow(axis * t, v);
            assert_relative_eq!(r, rw, epsilon = 1e-12);
            assert!((p - pw).norm() < 1e-12, "θ = {t}: {p} vs {pw}");
        }
    }
}

#[test]
fn se3_group_laws() {
    let g = (so3::rotvec(0.3, -1.0, 2.5), Vector3::new(1.0, 2.0, 3.0));
    let h = (so3::rotvec(-0.2, 0.4, 0.1), Vector3::new(-1.0, 0.5, 0.0));
    let e = se3::compose(&se3::inverse(&g), &g);
    assert_relative_eq!(e.0, Matrix3::identity(), epsilon = 1e-15);
    assert!(e.1.norm() < 1e-15);
    let gh = se3::compose(&g, &h);
    assert_relative_eq!(gh.1, g.1 + g.0 * h.1, epsilon = 1e-15);
}

#[test]
fn every_kind_retracts_along_its_kinematics_and_starts_at_the_identity() {
    // q·exp(hξ) − q ≈ h q̇ for small h, and a retraction by 0 is the identity map
    for &kind in KINDS {
        let ops = kind.ops();
        let (nq, n) = (ops.config_len(), ops.frame_dim());
        let mut q = vec![0.0; nq];
        ops.identity(&mut q);
        assert_eq!(ops.group_error(&q), 0.0, "{kind:?}");
        let xi: Vec<f64> = (0..n).map(|a| 0.3 + 0.2 * a as f64).collect();
        ops.retract(&mut q, &xi, 0.7); // somewhere off the identity
        let mut rate = vec![0.0; nq];
        ops.config_rate(&q, &xi, &mut rate);
        let h = 1e-6;
        let mut moved = q.clone();
        ops.retract(&mut moved, &xi, h);
        for k in 0..nq {
            assert!(
                ((moved[k] - q[k]) / h - rate[k]).abs() < 1e-5,
                "{kind:?} slot {k}: {} vs {}",
                (moved[k] - q[k]) / h,
                rate[k]
            );
        }
        assert!(ops.group_error(&q) < 1e-14, "{kind:?}");
        assert_eq!(
            ops.columns("P").len(),
            ops.column_values(&q).len(),
            "{kind:?}"
        );
        assert_eq!(
            nhpid_runtime::FactorKind::from_keyword(ops.keyword()),
            Some(kind)
        );
    }
}
