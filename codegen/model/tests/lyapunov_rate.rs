//! The exact `dW/dt` block against a central difference of `W` along the closed-loop flow.

mod common;
use common::*;
use nhpid_model::{BlockInputs, BlockKind, Evaluator, RouteKind};

/// Move a configuration along the frame velocity `w` for time `h` (scalars add, rotations
/// `Q·exp(h·hat(ω))`).
fn retract(m: &nhpid_model::Model, q: &[f64], w: &[f64], h: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let (mut c, mut f) = (0, 0);
    for fac in &m.system().factors {
        match fac.kind {
            nhpid_spec::FactorKind::SO3 => {
                let e = rotvec([h * w[f], h * w[f + 1], h * w[f + 2]]);
                for i in 0..3 {
                    for j in 0..3 {
                        out.push((0..3).map(|l| q[c + 3 * i + l] * e[3 * l + j]).sum());
                    }
                }
                c += 9;
                f += 3;
            }
            _ => {
                out.push(q[c] + h * w[f]);
                c += 1;
                f += 1;
            }
        }
    }
    out
}

#[test]
fn lyapunov_rate_matches_a_central_difference_along_the_flow() {
    for (spec, route) in [
        ("unicycle.nhpid", None),
        ("unicycle.nhpid", Some(RouteKind::KKT)),
        ("spherical_robot.nhpid", None),
        ("ntrailer/ntrailer_2.nhpid", None),
    ] {
        let sys = load(spec);
        let m = model(&sys, route);
        let ev = Evaluator::new(&m).unwrap();
        let (p, g) = defaults(&m);
        let n = m.dim();
        let mut rng = Lcg(21);
        let l = [0.3, 0.2, 1.5, 0.1];
        for _ in 0..30 {
            let q = random_config(&m, &mut rng);
            let v = project(&ev, &q, &p, &rng.vec(n));
            let z = project(&ev, &q, &p, &rng.vec(n));
            let d = rng.vec(n);
            let at = |q: &[f64], v: &[f64], z: &[f64], kind| {
                eval(
                    &ev,
                    kind,
                    &BlockInputs {
                        config: q,
                        velocity: v,
                        integral: z,
                        params: &p,
                        gains: &g,
                        disturbance: &d,
                        lyapunov: &l,
                        ..Default::default()
                    },
                )
            };
            let rate = at(&q, &v, &z, BlockKind::LyapunovRate);
            let rhs = at(&q, &v, &z, BlockKind::Rhs);
            let (vd, zd) = rhs.split_at(n);
            let h = 1e-5;
            let shifted = |s: f64| {
                let qh = retract(&m, &q, &v, s * h);
                let vh: Vec<f64> = v.iter().zip(vd).map(|(a, b)| a + s * h * b).collect();
                let zh: Vec<f64> = z.iter().zip(zd).map(|(a, b)| a + s * h * b).collect();
                at(&qh, &vh, &zh, BlockKind::Lyapunov)[0]
            };
            let fd = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
            let w = at(&q, &v, &z, BlockKind::Lyapunov)[0];
            assert!(
                (rate[1] - w).abs() <= 1e-12 * w.abs().max(1.0),
                "{spec}: W {} vs {}",
                rate[1],
                w
            );
            assert!(
                (rate[0] - fd).abs() <= 1e-6 * fd.abs().max(1.0),
                "{spec} {route:?}: dW/dt = {} vs central difference {fd}",
                rate[0]
            );
        }
    }
}
