//! The null-space route: a symbolic basis of `D` (`u = E (T y + P r) + F h`), checked against the
//! full KKT system on every block, on a degenerate metric, and where no basis exists.

mod common;

use common::*;
use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model, ModelOptions, RouteKind};

#[track_caller]
fn assert_agrees_with_kkt(spec_label: &str, sys: &nhpid_spec::System, count: usize, tol: f64) {
    let (ns, kkt) = (
        model(sys, Some(RouteKind::NULL_SPACE)),
        model(sys, Some(RouteKind::KKT)),
    );
    assert_eq!(ns.route(), RouteKind::NULL_SPACE);
    assert_blocks_agree(
        &format!("{spec_label} nullspace vs kkt"),
        &ns,
        &kkt,
        count,
        tol,
    );
}

/// Pairs only (the unicycle's rolling row), pivots only (the sphere's), and pivots then a pair
/// (every N-trailer: hitch rows through `d`, then the car's rolling row).
#[test]
fn the_null_space_route_gives_the_numbers_of_the_full_kkt_system() {
    for spec in [
        "unicycle.nhpid",
        "diffdrive.nhpid",
        "knife_edge_incline.nhpid",
        "spherical_robot.nhpid",
        "ntrailer/ntrailer_1.nhpid",
        "ntrailer/ntrailer_5.nhpid",
    ] {
        assert_agrees_with_kkt(spec, &load(spec), 40, 1e-10);
    }
}

#[test]
fn the_null_space_route_agrees_on_the_larger_trailers_too() {
    let sys = load_src(&nhpid_spec::ntrailer::spec(8));
    assert_agrees_with_kkt("N = 8", &sys, 10, 1e-9);
}

/// The scale issue's sizes: the null-space, reduced and recursive routes against the full KKT system on
/// every block at N = 16 and N = 32. Slow in a debug build (a few minutes), so on demand:
/// `cargo test --release -p nhpid-model --test null_space -- --ignored`.
#[test]
#[ignore]
fn the_routes_agree_on_the_16_and_32_trailers() {
    for n in [16, 32] {
        let sys = load_src(&nhpid_spec::ntrailer::spec(n));
        let kkt = model(&sys, Some(RouteKind::KKT));
        for route in [
            RouteKind::NULL_SPACE,
            RouteKind::REDUCED,
            RouteKind::RECURSIVE,
        ] {
            let m = model(&sys, Some(route));
            assert_eq!(m.route(), route);
            assert_blocks_agree(&format!("N = {n} {route:?} vs kkt"), &m, &kkt, 3, 1e-8);
        }
    }
}

/// The reduced metric `SᵀGS` is positive definite when `G` is only positive definite on `D`.
const SLIDER: &str = "system Slider {\n    space x: R, y: R, theta: S1, s: R;\n    metric diag(1, 1, 1, 0);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    constraint ds;\n    morse 0.5 * (x^2 + y^2) + (1 - cos(theta)) + 0.5 * s^2;\n    gains kp = 20, kd = 2, ki = 0.5;\n}\n";

#[test]
fn a_degenerate_metric_positive_on_d_works_through_the_basis() {
    let sys = load_src(SLIDER);
    let m = model(&sys, Some(RouteKind::NULL_SPACE));
    assert!(!m.geometry().metric_invertible);
    let ev = Evaluator::new(&m).unwrap();
    let p = defaults(&m).0;
    let mut rng = Lcg(3);
    for _ in 0..30 {
        let q = rng.vec(4);
        let (v, z) = (rng.vec(4), rng.vec(4));
        // Admissible states: v, z in D = span{(c, s, 0, 0), (0, 0, 1, 0)}.
        let (s, c) = (q[2].sin(), q[2].cos());
        let inside = |w: &[f64]| vec![w[0] * c, w[0] * s, w[1], 0.0];
        let (v, z) = (inside(&v), inside(&z));
        let inputs = BlockInputs {
            config: &q,
            velocity: &v,
            integral: &z,
            params: &p,
            gains: &[20.0, 2.0, 0.5],
            disturbance: &[0.0; 4],
            ..Default::default()
        };
        let kkt = model(&sys, Some(RouteKind::KKT));
        let ek = Evaluator::new(&kkt).unwrap();
        let (a, b) = (
            eval(&ev, BlockKind::Rhs, &inputs),
            eval(&ek, BlockKind::Rhs, &inputs),
        );
        assert!(rel_close(&a, &b, 1e-11), "{a:?} vs {b:?}");
        assert!(a.iter().all(|x| x.is_finite()));
    }
}

/// A row with three coefficients has no global smooth kernel basis in general; the route is
/// unavailable, `auto` does without it, and forcing it is E0915 at the system's name.
#[test]
fn no_basis_means_no_null_space_route() {
    let src = SLIDER
        .replace("metric diag(1, 1, 1, 0)", "metric diag(1, 1, 1, 1)")
        .replace(
            "constraint ds;",
            "constraint ds + cos(theta) * dx + sin(theta) * dy + dtheta;",
        )
        .replace(
            "constraint sin(theta) * dx - cos(theta) * dy;",
            "constraint sin(theta) * dx - cos(theta) * dy + sin(s) * dtheta;",
        );
    let sys = load_src(&src);
    let auto = model(&sys, None);
    assert!(
        auto.route_costs()
            .iter()
            .all(|c| c.route != RouteKind::NULL_SPACE),
        "{:?}",
        auto.route_costs()
    );
    let err = Model::new(
        &sys,
        &ModelOptions {
            route: Some(RouteKind::NULL_SPACE),
            ..Default::default()
        },
    )
    .err()
    .expect("no basis: an error");
    assert_eq!(err[0].code, nhpid_spec::codes::NULL_SPACE_ROUTE_UNAVAILABLE);
    assert!(err[0].message.contains("null-space"), "{}", err[0].message);
    // The help suggests exactly the routes this system has (the ones `auto` weighed).
    let help = err[0].help.clone().unwrap_or_default();
    for r in RouteKind::all() {
        let offered = auto.route_costs().iter().any(|c| c.route == r);
        assert_eq!(
            help.contains(&format!("`{}`", r.name())),
            offered,
            "{r:?} in {help}"
        );
    }
}

/// A pivot that depends on a parameter is chosen because it is nonzero at the defaults; a
/// run-time value that makes it zero is E0916 before any division happens (the metric and the
/// constraints stay fine: only the elimination breaks).
pub const PARAM_PIVOT: &str = "system ParamPivot {\n    space x: R, y: R, theta: S1, z: R;\n    param k = 1;\n    metric [[1, 0.1, 0, 0], [0.1, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]];\n    constraint k * dz + sin(theta) * dx - cos(theta) * dy;\n    morse 0.5 * (x^2 + y^2 + z^2) + (1 - cos(theta));\n    gains kp = 20, kd = 2, ki = 0.5;\n}\n";

#[test]
fn a_parameter_that_zeroes_a_pivot_is_refused_at_run_time() {
    let sys = load_src(PARAM_PIVOT);
    for route in [None, Some(RouteKind::REDUCED), Some(RouteKind::NULL_SPACE)] {
        let m = model(&sys, route);
        assert!(
            matches!(m.route(), RouteKind::REDUCED | RouteKind::NULL_SPACE),
            "{:?}",
            m.route_costs()
        );
        assert!(!m.divisors().is_empty());
        assert!(m.check_parameters(&[2.0]).is_ok());
        let err = m
            .check_parameters(&[0.0])
            .expect_err("k = 0 zeroes the pivot");
        assert_eq!(err[0].code, nhpid_spec::codes::ROUTE_PIVOT_VANISHES);
        assert!(err[0].help.as_deref().unwrap_or("").contains("kkt"));
    }
    // The full KKT system divides by nothing symbolic: k = 0 is a valid value there.
    let kkt = model(&sys, Some(RouteKind::KKT));
    assert!(kkt.divisors().is_empty());
    assert!(kkt.check_parameters(&[0.0]).is_ok());
}
