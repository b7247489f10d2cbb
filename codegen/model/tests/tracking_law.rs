//! The tracking law against regulation: with a constant reference at the identity every block
//! equals the regulation block (Corollary `cor`: `ζ_E = ζ`, `F_r = 0`), on every route; the
//! feedforward vanishes for any constant reference; and the velocity error and feedforward are
//! what Lemma `errorlemma` says, checked on a free particle where everything is explicit.

mod common;

use common::*;
use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model, RouteKind};
use nhpid_sym::Id;
use std::collections::HashMap;

const UNICYCLE: &str = include_str!("../../../specs/unicycle.nhpid");
const UNICYCLE_SE2: &str = include_str!("../../../specs/unicycle_se2.nhpid");
const SPHERE: &str = include_str!("../../../specs/spherical_robot.nhpid");
/// The free body without its reference line (a `reference` is appended per test).
const FREE_BODY: &str = "system FreeBody {
    space Q: SO3(w0, w1, w2);
    param J0 = 1, J1 = 2, J2 = 3;
    metric diag(J0, J1, J2);
    morse (1 - Q[0,0]) + 2 * (1 - Q[1,1]) + 3 * (1 - Q[2,2]);
    gains kp = 4, kd = 3, ki = 0.5;
}";

/// `base` with `line` inserted before the closing `}`.
fn with(base: &str, line: &str) -> String {
    let end = base.rfind('}').unwrap();
    format!("{}    {line}\n{}", &base[..end], &base[end..])
}

#[test]
fn a_constant_reference_at_the_identity_is_regulation_on_every_route() {
    let cases = [
        (UNICYCLE, "reference x = 0, y = 0, theta = 0;"),
        (UNICYCLE_SE2, "reference P = se2(0, 0, 0);"),
        (SPHERE, "reference x = 0;"),
    ];
    for (base, line) in cases {
        let (plain, track) = (load_src(base), load_src(&with(base, line)));
        let mut built = 0;
        for route in [
            None,
            Some(RouteKind::KKT),
            Some(RouteKind::REDUCED),
            Some(RouteKind::NULL_SPACE),
            Some(RouteKind::CLOSED),
        ] {
            let opts = nhpid_model::ModelOptions {
                route,
                ..Default::default()
            };
            let (Ok(a), Ok(b)) = (Model::new(&track, &opts), Model::new(&plain, &opts)) else {
                continue; // a route this system does not have
            };
            assert!(a.tracking().is_some());
            assert_blocks_agree(&format!("{line} {route:?}"), &a, &b, 20, 1e-12);
            built += 1;
        }
        assert!(built >= 2, "{line}: only {built} routes built");
    }
}

/// The symbols of a model's state, parameters, gains and time bound to values.
fn env(model: &Model, q: &[f64], v: &[f64], z: &[f64], t: f64) -> HashMap<Id, f64> {
    let s = &model.syms();
    let (p, g) = defaults(model);
    let mut env = HashMap::new();
    for (sym, x) in s.config.iter().zip(q) {
        env.insert(*sym, *x);
    }
    for (sym, x) in s.velocity.iter().zip(v) {
        env.insert(*sym, *x);
    }
    for (sym, x) in s.integral.iter().zip(z) {
        env.insert(*sym, *x);
    }
    for (sym, x) in s.params.iter().zip(&p) {
        env.insert(*sym, *x);
    }
    for (sym, x) in s.gains.iter().zip(&g) {
        env.insert(*sym, *x);
    }
    env.insert(s.time[0], t);
    env
}

#[test]
fn the_feedforward_vanishes_for_a_constant_reference() {
    for (base, line) in [
        (UNICYCLE, "reference x = 1, y = 2, theta = 0.5;"),
        (UNICYCLE_SE2, "reference P = se2(1, -2, 0.7);"),
        (FREE_BODY, "reference Q = rotvec(0.1, -0.2, 0.3);"),
    ] {
        let model = model(&load_src(&with(base, line)), None);
        let ctx = &model.ctx();
        let tr = model.tracking().unwrap();
        let ff = &tr.feedforward;
        let mut rng = Lcg(5);
        for _ in 0..20 {
            let q = random_config(&model, &mut rng);
            let (v, z) = (rng.vec(model.dim()), rng.vec(model.dim()));
            let e = env(&model, &q, &v, &z, 3.0 * rng.vec(1)[0]);
            for (k, f) in ff.iter().enumerate() {
                let x = ctx.eval(*f, &|s| env_get(&e, s));
                assert!(x.abs() < 1e-12, "{line}: F_r[{k}] = {x}");
            }
            // and the frozen-error velocity is zero
            for eta in &tr.eta {
                assert!(ctx.eval(*eta, &|s| env_get(&e, s)).abs() < 1e-12);
            }
        }
    }
}

fn env_get(e: &HashMap<Id, f64>, s: Id) -> f64 {
    e.get(&s).copied().unwrap_or(f64::NAN)
}

/// A free unit mass on a line, `V = ½(x − x_r)²`: the law is classical PID with feedforward,
/// `γ = −k_p (x − x_r) − k_d (ẋ − ẋ_r) − k_i z + ẍ_r`.
#[test]
fn on_a_free_particle_the_law_is_pid_with_acceleration_feedforward() {
    let src = "system Line {
        space x: R;
        param w = 0.7;
        metric diag(1);
        morse 0.5 * x^2;
        gains kp = 3, kd = 2, ki = 0.5;
        initial x = 1;
        reference x = sin(w*t);
    }";
    let model = model(&load_src(src), None);
    let ev = Evaluator::new(&model).unwrap();
    let mut ws = ev.workspace();
    let (p, g) = defaults(&model);
    let mut rng = Lcg(3);
    for _ in 0..10 {
        let (q, v, z, t) = (rng.vec(1), rng.vec(1), rng.vec(1), 5.0 * rng.vec(1)[0]);
        let inputs = BlockInputs {
            config: &q,
            velocity: &v,
            integral: &z,
            params: &p,
            gains: &g,
            time: &[t],
            ..Default::default()
        };
        let mut gamma = vec![0.0];
        ev.eval(BlockKind::Pid, &inputs, &mut ws, &mut gamma)
            .unwrap();
        let w = p[0];
        let (xr, vr, ar) = ((w * t).sin(), w * (w * t).cos(), -w * w * (w * t).sin());
        let want = -g[0] * (q[0] - xr) - g[1] * (v[0] - vr) - g[2] * z[0] + ar;
        assert!((gamma[0] - want).abs() < 1e-12, "{} vs {want}", gamma[0]);
        let mut r = vec![0.0; 2];
        ev.eval(BlockKind::Reference, &inputs, &mut ws, &mut r)
            .unwrap();
        assert!((r[0] - xr).abs() < 1e-15 && (r[1] - vr).abs() < 1e-15);
    }
}

/// The homogeneous matrix of one group factor's slots (SE2 `(x, y, θ)`, SO3 row-major, SE3
/// rotation then position).
fn homogeneous(kind: nhpid_spec::FactorKind, s: &[f64]) -> nalgebra::DMatrix<f64> {
    use nhpid_spec::FactorKind::*;
    match kind {
        SE2 => {
            let (sn, c) = s[2].sin_cos();
            nalgebra::DMatrix::from_row_slice(3, 3, &[c, -sn, s[0], sn, c, s[1], 0.0, 0.0, 1.0])
        }
        SO3 => nalgebra::DMatrix::from_row_slice(3, 3, &s[..9]),
        SE3 => {
            let mut m = nalgebra::DMatrix::identity(4, 4);
            for i in 0..3 {
                for j in 0..3 {
                    m[(i, j)] = s[3 * i + j];
                }
                m[(i, 3)] = s[9 + i];
            }
            m
        }
        _ => unreachable!("group factors only"),
    }
}

/// Frame components of a body velocity `g⁻¹ ġ` (SE2 `(vx, vy, w)`, SO3 `ω`, SE3 `(ω, v)`).
fn body(kind: nhpid_spec::FactorKind, m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    use nhpid_spec::FactorKind::*;
    let w = |m: &nalgebra::DMatrix<f64>| {
        vec![
            0.5 * (m[(2, 1)] - m[(1, 2)]),
            0.5 * (m[(0, 2)] - m[(2, 0)]),
            0.5 * (m[(1, 0)] - m[(0, 1)]),
        ]
    };
    match kind {
        SE2 => vec![m[(0, 2)], m[(1, 2)], 0.5 * (m[(1, 0)] - m[(0, 1)])],
        SO3 => w(m),
        SE3 => {
            let mut out = w(m);
            out.extend([m[(0, 3)], m[(1, 3)], m[(2, 3)]]);
            out
        }
        _ => unreachable!("group factors only"),
    }
}

/// `η_r = Ad_{E⁻¹} ζ_r` against its definition, independently of the formulas in the model: the
/// body velocity of `g(t) = g_r(t) E` with `E = g_r(t₀)⁻¹ g` frozen, by central differences of
/// the reference's matrices, at random states and times, on SE2, SO3 and SE3.
#[test]
fn the_frozen_error_velocity_is_the_body_velocity_of_the_frozen_error_motion() {
    let cases = [
        (
            UNICYCLE_SE2,
            "reference P = se2(2*cos(0.3*t), sin(0.7*t), 0.3*t + 0.5*sin(t)); option reference = infeasible_ok;",
        ),
        (FREE_BODY, "reference Q = rotvec(0.3*sin(t), 0.2*t, 0.1);"),
        (
            "system B { space P: SE3(w0, w1, w2, v0, v1, v2); metric diag(1, 1, 1, 1, 1, 1);
              morse 0.5 * (P[0,3]^2 + P[1,3]^2 + P[2,3]^2); gains kp = 1, kd = 1, ki = 0; }",
            "reference P = se3(0.3*sin(t), 0.2*t, 0, cos(t), sin(0.5*t), 0.1*t);",
        ),
    ];
    for (base, line) in cases {
        let model = model(&load_src(&with(base, line)), None);
        let tr = model.tracking().unwrap();
        let kind = model.system().factors[0].kind;
        let mut rng = Lcg(21);
        for _ in 0..10 {
            let q = random_config(&model, &mut rng);
            let t = 5.0 * rng.vec(1)[0];
            let reference = |t: f64| -> Vec<f64> {
                let e = env(&model, &q, &[], &[], t);
                tr.motion.config[0]
                    .iter()
                    .map(|x| model.ctx().eval(*x, &|s| env_get(&e, s)))
                    .collect()
            };
            let g = homogeneous(kind, &q);
            let frozen = homogeneous(kind, &reference(t)).try_inverse().unwrap() * &g;
            let h = 1e-5;
            let at = |t: f64| homogeneous(kind, &reference(t)) * &frozen;
            let gdot = (at(t + h) - at(t - h)) / (2.0 * h);
            let want = body(kind, &(g.clone().try_inverse().unwrap() * gdot));
            let e = env(&model, &q, &[], &[], t);
            for (k, eta) in tr.eta.iter().enumerate() {
                let got = model.ctx().eval(*eta, &|s| env_get(&e, s));
                assert!(
                    (got - want[k]).abs() < 1e-8,
                    "{line}: η[{k}] = {got}, want {}",
                    want[k]
                );
            }
        }
    }
}
