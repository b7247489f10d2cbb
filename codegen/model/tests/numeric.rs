//! Numeric cross-checks of the model: two forms of the constraint force, both projection
//! routes, the integral dynamics, Euler's equations, Christoffel symbols against finite
//! differences, and degenerate metrics.

mod common;
use common::*;
use nhpid_model::{BlockInputs, BlockKind, Evaluator, RouteKind};

fn specs() -> Vec<&'static str> {
    vec![
        "unicycle.nhpid",
        "spherical_robot.nhpid",
        "ntrailer/ntrailer_3.nhpid",
    ]
}

#[test]
fn both_constraint_force_forms_agree_at_admissible_states() {
    for spec in specs() {
        let sys = load(spec);
        let m = model(&sys, None);
        let ev = Evaluator::new(&m).unwrap();
        let (p, _) = defaults(&m);
        let mut rng = Lcg(7);
        let n = m.dim();
        for _ in 0..200 {
            let q = random_config(&m, &mut rng);
            let v = project(&ev, &q, &p, &rng.vec(n));
            let gamma = rng.vec(n);
            let out = eval(
                &ev,
                BlockKind::ConstraintForce,
                &BlockInputs {
                    config: &q,
                    velocity: &v,
                    params: &p,
                    covector: &gamma,
                    ..Default::default()
                },
            );
            let (paper, mult) = out.split_at(n);
            assert!(
                rel_close(paper, mult, 1e-12),
                "{spec}: paper {paper:?} vs multiplier {mult:?}"
            );
        }
    }
}

/// Every block of route `a` equals route `b` at `count` random admissible states.
#[track_caller]
fn assert_routes_agree(spec: &str, a: RouteKind, b: RouteKind, count: usize, tol: f64) {
    let sys = load(spec);
    let (ma, mb) = (model(&sys, Some(a)), model(&sys, Some(b)));
    assert_blocks_agree(&format!("{spec} {a:?} vs {b:?}"), &ma, &mb, count, tol);
}

#[test]
fn closed_and_kkt_routes_give_the_same_numbers() {
    for spec in ["unicycle.nhpid", "spherical_robot.nhpid"] {
        assert_routes_agree(spec, RouteKind::CLOSED, RouteKind::KKT, 100, 1e-11);
    }
}

#[test]
fn reduced_and_full_kkt_routes_give_the_same_numbers() {
    for spec in [
        "spherical_robot.nhpid",
        "ntrailer/ntrailer_1.nhpid",
        "ntrailer/ntrailer_5.nhpid",
    ] {
        assert_routes_agree(spec, RouteKind::REDUCED, RouteKind::KKT, 50, 1e-10);
    }
}

/// Both elimination routes are candidates for every trailer, one of them is chosen, and it
/// is cheaper than the full KKT system.
#[test]
fn an_elimination_route_is_chosen_for_trailers_and_is_cheaper() {
    for n in [1, 3, 12] {
        let m = model(&load(&format!("ntrailer/ntrailer_{n}.nhpid")), None);
        assert!(
            matches!(
                m.route(),
                RouteKind::REDUCED | RouteKind::NULL_SPACE | RouteKind::RECURSIVE
            ),
            "N = {n}: {:?}",
            m.route_costs()
        );
        // The estimate: a route `auto` did not build reports a lower bound of it.
        let cost = |r| {
            m.route_costs()
                .iter()
                .find(|c| c.route == r)
                .unwrap()
                .estimate
        };
        assert!(
            cost(m.route()) < cost(RouteKind::KKT),
            "N = {n}: {:?}",
            m.route_costs()
        );
        assert!(
            m.route_costs()
                .iter()
                .any(|c| c.route == RouteKind::NULL_SPACE),
            "N = {n}: every trailer has a basis of D: {:?}",
            m.route_costs()
        );
    }
}

#[test]
fn integral_dynamics_keep_z_in_d_to_first_order() {
    // d/dt (A z) = (X_v A) z + A ż must vanish for z ∈ D.
    for spec in specs() {
        let sys = load(spec);
        let m = model(&sys, None);
        let ev = Evaluator::new(&m).unwrap();
        let (p, g) = defaults(&m);
        let (n, k) = (m.dim(), m.constraint_count());
        let mut rng = Lcg(3);
        for _ in 0..100 {
            let q = random_config(&m, &mut rng);
            let v = project(&ev, &q, &p, &rng.vec(n));
            let z = project(&ev, &q, &p, &rng.vec(n));
            let inputs = BlockInputs {
                config: &q,
                velocity: &v,
                integral: &z,
                params: &p,
                gains: &g,
                ..Default::default()
            };
            let zdot = eval(&ev, BlockKind::Integral, &inputs);
            let a = eval(&ev, BlockKind::Constraints, &inputs);
            let xa = eval(&ev, BlockKind::ConstraintRate, &inputs);
            for r in 0..k {
                let s: f64 = (0..n)
                    .map(|c| xa[r * n + c] * z[c] + a[r * n + c] * zdot[c])
                    .sum();
                assert!(s.abs() < 1e-10, "{spec}: d/dt(Az)[{r}] = {s:e}");
            }
            // And the plant keeps A v = 0 the same way.
            let d = vec![0.0; n];
            let rhs = eval(
                &ev,
                BlockKind::Rhs,
                &BlockInputs {
                    disturbance: &d,
                    ..inputs
                },
            );
            for r in 0..k {
                let s: f64 = (0..n)
                    .map(|c| xa[r * n + c] * v[c] + a[r * n + c] * rhs[c])
                    .sum();
                assert!(s.abs() < 1e-10, "{spec}: d/dt(Av)[{r}] = {s:e}");
            }
        }
    }
}

#[test]
fn integral_dynamics_match_the_papers_form() {
    // G ż + Γ(v, z) = P_D* dV − (∇_v P_D*⊥) G z   (eq. interrorcons)
    for spec in specs() {
        let sys = load(spec);
        let m = model(&sys, None);
        let ev = Evaluator::new(&m).unwrap();
        let (p, g) = defaults(&m);
        let n = m.dim();
        let mut rng = Lcg(5);
        for _ in 0..50 {
            let q = random_config(&m, &mut rng);
            let v = project(&ev, &q, &p, &rng.vec(n));
            let z = project(&ev, &q, &p, &rng.vec(n));
            let inputs = BlockInputs {
                config: &q,
                velocity: &v,
                integral: &z,
                params: &p,
                gains: &g,
                ..Default::default()
            };
            let zdot = eval(&ev, BlockKind::Integral, &inputs);
            let gm = eval(&ev, BlockKind::Metric, &inputs);
            let gam = eval(&ev, BlockKind::Christoffel, &inputs);
            let nab = eval(&ev, BlockKind::NablaProjection, &inputs);
            let pdv = eval(&ev, BlockKind::ProjectedGradient, &inputs);
            let gz: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| gm[i * n + j] * z[j]).sum())
                .collect();
            let lhs: Vec<f64> = (0..n)
                .map(|k| {
                    let gzd: f64 = (0..n).map(|j| gm[k * n + j] * zdot[j]).sum();
                    let c: f64 = (0..n)
                        .flat_map(|i| (0..n).map(move |j| (i, j)))
                        .map(|(i, j)| gam[(i * n + j) * n + k] * v[i] * z[j])
                        .sum();
                    gzd + c
                })
                .collect();
            let rhs: Vec<f64> = (0..n)
                .map(|k| pdv[n + k] - (0..n).map(|l| nab[k * n + l] * gz[l]).sum::<f64>())
                .collect();
            assert!(rel_close(&lhs, &rhs, 1e-10), "{spec}: {lhs:?} vs {rhs:?}");
        }
    }
}

#[test]
fn so3_with_constant_inertia_gives_eulers_equations() {
    let sys = load_src(
        "system Top {\n space R0: SO3(w0, w1, w2);\n param J0 = 1, J1 = 2, J2 = 3.5;\n metric diag(J0, J1, J2);\n morse 3 - R0[0,0] - R0[1,1] - R0[2,2];\n gains kp = 1, kd = 1, ki = 0;\n}\n",
    );
    let m = model(&sys, None);
    let ev = Evaluator::new(&m).unwrap();
    let p = [1.0, 2.0, 3.5];
    let mut rng = Lcg(9);
    for _ in 0..50 {
        let q = rotvec([rng.next(), rng.next(), rng.next()]);
        let w = rng.vec(3);
        let c = eval(
            &ev,
            BlockKind::Coriolis,
            &BlockInputs {
                config: &q,
                velocity: &w,
                params: &p,
                ..Default::default()
            },
        );
        let jw = [p[0] * w[0], p[1] * w[1], p[2] * w[2]];
        let cross = [
            w[1] * jw[2] - w[2] * jw[1],
            w[2] * jw[0] - w[0] * jw[2],
            w[0] * jw[1] - w[1] * jw[0],
        ];
        assert!(
            rel_close(&c, &cross, 1e-13),
            "Γ(ω,ω) = {c:?}, ω × Jω = {cross:?}"
        );
    }
}

#[test]
fn ntrailer_christoffel_symbols_match_finite_differences_of_the_metric() {
    let sys = load("ntrailer/ntrailer_3.nhpid");
    let m = model(&sys, None);
    let ev = Evaluator::new(&m).unwrap();
    let (p, _) = defaults(&m);
    let n = m.dim();
    let mut rng = Lcg(13);
    let metric = |q: &[f64]| {
        eval(
            &ev,
            BlockKind::Metric,
            &BlockInputs {
                config: q,
                params: &p,
                ..Default::default()
            },
        )
    };
    for _ in 0..10 {
        let q = random_config(&m, &mut rng);
        let gam = eval(
            &ev,
            BlockKind::Christoffel,
            &BlockInputs {
                config: &q,
                params: &p,
                ..Default::default()
            },
        );
        // ∂_a g_bc by central differences (coordinate frame: no structure constants).
        let h = 1e-5;
        let dg: Vec<Vec<f64>> = (0..n)
            .map(|a| {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[a] += h;
                qm[a] -= h;
                metric(&qp)
                    .iter()
                    .zip(metric(&qm))
                    .map(|(x, y)| (x - y) / (2.0 * h))
                    .collect()
            })
            .collect();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let fd = 0.5 * (dg[i][j * n + k] + dg[j][i * n + k] - dg[k][i * n + j]);
                    let got = gam[(i * n + j) * n + k];
                    assert!(
                        (fd - got).abs() < 1e-7,
                        "Γ_{i}{j}{k} = {got} vs finite difference {fd}"
                    );
                }
            }
        }
    }
}

const DEGENERATE: &str = "// A unicycle carrying a massless slider that its second constraint locks.\nsystem Slider {\n    space x: R, y: R, theta: S1, s: R;\n    metric diag(1, 1, 1, 0);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    constraint ds;\n    morse 0.5 * (x^2 + y^2) + (1 - cos(theta)) + 0.5 * s^2;\n    gains kp = 20, kd = 2, ki = 0.5;\n}\n";

#[test]
fn degenerate_metric_positive_on_d_works_through_kkt() {
    let sys = load_src(DEGENERATE);
    for route in [None, Some(RouteKind::KKT), Some(RouteKind::REDUCED)] {
        let m = model(&sys, route);
        assert_ne!(m.route(), RouteKind::CLOSED, "the closed form needs G⁻¹");
        assert!(!m.geometry().metric_invertible);
        assert!(
            m.warnings()
                .iter()
                .any(|w| w.message.contains("degenerate")),
            "{:?}",
            m.warnings()
        );
        assert!(m.block(BlockKind::NablaProjection).is_none(), "needs G⁻¹");
        let ev = Evaluator::new(&m).unwrap();
        let mut rng = Lcg(17);
        for _ in 0..50 {
            let q = rng.vec(4);
            let out = eval(
                &ev,
                BlockKind::Projections,
                &BlockInputs {
                    config: &q,
                    ..Default::default()
                },
            );
            let (s, c) = (q[2].sin(), q[2].cos());
            // D = span{(c, s, 0, 0), (0, 0, 1, 0)}; P_D is the G-orthogonal projector onto it.
            let w = rng.vec(4);
            let pd: Vec<f64> = (0..4)
                .map(|i| (0..4).map(|j| out[i * 4 + j] * w[j]).sum())
                .collect();
            let fwd = c * w[0] + s * w[1];
            let want = [fwd * c, fwd * s, w[2], 0.0];
            assert!(
                rel_close(&pd, &want, 1e-12),
                "{route:?}: P_D w = {pd:?}, want {want:?}"
            );
        }
    }
}

#[test]
fn metric_singular_on_d_is_rejected_with_a_clear_message() {
    let src = DEGENERATE.replace("constraint ds;", "constraint dtheta;");
    let sys = load_src(&src);
    let err = nhpid_model::Model::new(&sys, &Default::default())
        .err()
        .expect("rejected");
    let text = nhpid_spec::render(&err, "slider.nhpid", &src);
    assert!(
        text.contains("not positive definite on the constraint distribution"),
        "{text}"
    );
    assert!(
        text.contains("slider.nhpid:4:"),
        "points at the metric: {text}"
    );
}

#[test]
fn rank_deficient_constraints_are_rejected() {
    let src = "system Twice {\n    space x: R, y: R, theta: S1;\n    metric diag(1, 1, 1);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    constraint 2 * sin(theta) * dx - 2 * cos(theta) * dy;\n    morse 0.5 * (x^2 + y^2);\n    gains kp = 1, kd = 1, ki = 0;\n}\n";
    let sys = load_src(src);
    let err = nhpid_model::Model::new(&sys, &Default::default())
        .err()
        .expect("rejected");
    let text = nhpid_spec::render(&err, "twice.nhpid", src);
    assert!(text.contains("not of full rank"), "{text}");
}

#[test]
fn morse_not_critical_at_the_origin_warns() {
    let src = "system Offset {\n    space x: R, y: R, theta: S1;\n    metric diag(1, 1, 1);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    morse 0.5 * ((x - 1)^2 + y^2);\n    gains kp = 1, kd = 1, ki = 0;\n}\n";
    let m = model(&load_src(src), None);
    assert!(
        m.warnings()
            .iter()
            .any(|w| w.code == "W0903" && w.notes.iter().any(|n| n.contains("|dV| = 1.000e0"))),
        "{:?}",
        m.warnings()
    );
}

#[test]
fn forcing_the_closed_route_on_a_trailer_is_an_error() {
    let sys = load("ntrailer/ntrailer_3.nhpid");
    let err = nhpid_model::Model::new(
        &sys,
        &nhpid_model::ModelOptions {
            route: Some(RouteKind::CLOSED),
            ..Default::default()
        },
    )
    .err();
    assert!(err.is_some());
}

#[test]
fn a_morse_function_not_zero_or_not_smooth_at_the_origin_is_reported() {
    let base = "system Offset {\n    space x: R, y: R, theta: S1;\n    metric diag(1, 1, 1);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    morse MORSE;\n    gains kp = 1, kd = 1, ki = 0;\n}\n";
    let m = model(
        &load_src(&base.replace("MORSE", "0.5 * (x^2 + y^2) + (1 - cos(theta)) - 0.1")),
        None,
    );
    assert!(
        m.warnings()
            .iter()
            .any(|w| w.code == "W0903" && w.notes.iter().any(|n| n.contains("V = -1.000000e-1"))),
        "{:?}",
        m.warnings()
    );
    let src = base.replace("MORSE", "sqrt(x^2 + y^2) + (1 - cos(theta))");
    let err = nhpid_model::Model::new(&load_src(&src), &Default::default())
        .err()
        .expect("rejected");
    assert!(
        err[0].message.contains("not finite at the origin"),
        "{:?}",
        err
    );
}
