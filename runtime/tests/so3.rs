use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};
use nhpid_runtime::so3::{exp, hat, log, orthogonality_error, rotvec, vee};
use proptest::prelude::*;

#[test]
fn hat_matches_the_convention() {
    let w = Vector3::new(1.0, 2.0, 3.0);
    assert_eq!(
        hat(&w),
        Matrix3::new(0.0, -3.0, 2.0, 3.0, 0.0, -1.0, -2.0, 1.0, 0.0)
    );
}

#[test]
fn exp_known_rotations() {
    use std::f64::consts::PI;
    // (rotation vector, image of e_x, image of e_y)
    let cases = [
        (
            Vector3::new(0.0, 0.0, PI / 2.0),
            Vector3::y(),
            -Vector3::x(),
        ),
        (Vector3::new(PI, 0.0, 0.0), Vector3::x(), -Vector3::y()),
        (
            Vector3::new(0.0, PI / 2.0, 0.0),
            -Vector3::z(),
            Vector3::y(),
        ),
        (Vector3::zeros(), Vector3::x(), Vector3::y()),
    ];
    for (w, ex, ey) in cases {
        let q = exp(&w);
        assert_relative_eq!(q * Vector3::x(), ex, epsilon = 1e-15);
        assert_relative_eq!(q * Vector3::y(), ey, epsilon = 1e-15);
    }
}

#[test]
fn small_angle_series_is_continuous() {
    for t in [1e-3, 1e-4, 0.99e-4, 1.01e-4, 1e-5, 1e-9] {
        let w = Vector3::new(0.6, -0.8, 0.0) * t;
        let k = hat(&w);
        // Exact Taylor to O(t⁴), well below round-off for t ≤ 1e-3 relative to the O(1) identity.
        let taylor = Matrix3::identity() + k + k * k * 0.5 + k * k * k / 6.0 + k * k * k * k / 24.0;
        assert_relative_eq!(exp(&w), taylor, epsilon = 2e-16);
    }
}

#[test]
fn log_near_pi() {
    for t in [
        std::f64::consts::PI - 1e-7,
        std::f64::consts::PI - 1e-3,
        3.0,
    ] {
        let w = Vector3::new(0.48, 0.6, -0.64) * t;
        assert_relative_eq!(log(&exp(&w)), w, epsilon = 1e-8);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn exp_is_orthogonal_and_log_inverts(a in -3.0..3.0f64, b in -3.0..3.0f64, c in -3.0..3.0f64) {
        let w = Vector3::new(a, b, c);
        prop_assume!(w.norm() < 3.1);
        let q = rotvec(a, b, c);
        prop_assert!(orthogonality_error(&q) < 1e-14);
        prop_assert!((q.determinant() - 1.0).abs() < 1e-14);
        prop_assert!((log(&q) - w).norm() < 1e-10 * (1.0 + 1.0 / (std::f64::consts::PI - w.norm())));
    }

    #[test]
    fn vee_inverts_hat(a in -10.0..10.0f64, b in -10.0..10.0f64, c in -10.0..10.0f64) {
        let w = Vector3::new(a, b, c);
        prop_assert_eq!(vee(&hat(&w)), w);
    }

    #[test]
    fn exp_is_a_one_parameter_group(a in -1.0..1.0f64, b in -1.0..1.0f64, c in -1.0..1.0f64, s in -2.0..2.0f64) {
        let w = Vector3::new(a, b, c);
        prop_assert!((exp(&(w * s)) * exp(&w) - exp(&(w * (s + 1.0)))).norm() < 1e-14);
    }
}
