//! Specs with a `reference` item: the reference motion `ζ_r`, `ζ̇_r` derived in `t`, the
//! feasibility check `A(g_r) ζ_r = 0` on a window, the Morse function at the tracking error, and
//! the tracking law's blocks.

use nhpid_model::{
    BlockKind, Frame, InputGroup, Model, ModelOptions, ReferenceMotion, StateSymbols,
};
use nhpid_spec::{Severity, System, codes};
use nhpid_sym::Ctx;

const UNICYCLE: &str = include_str!("../../../specs/unicycle.nhpid");
const UNICYCLE_SE2: &str = include_str!("../../../specs/unicycle_se2.nhpid");
const SPHERE: &str = include_str!("../../../specs/spherical_robot.nhpid");

/// `base` with `line` inserted before the closing `}`.
fn with(base: &str, line: &str) -> String {
    let end = base.rfind('}').unwrap();
    format!("{}    {line}\n{}", &base[..end], &base[end..])
}

fn system(src: &str) -> System {
    nhpid_spec::load(src).unwrap().system
}

const CIRCLE: &str =
    "reference x = 2*cos(0.2*t), y = 2*sin(0.2*t), theta = 0.2*t + 1.5707963267948966;";

#[test]
fn a_feasible_circle_builds_a_tracking_model_whose_law_reads_the_time() {
    let model = Model::new(&system(&with(UNICYCLE, CIRCLE)), &ModelOptions::default()).unwrap();
    assert!(model.tracking().is_some());
    assert!(model.warnings().is_empty(), "{:?}", model.warnings());
    for kind in [
        BlockKind::Rhs,
        BlockKind::Pid,
        BlockKind::Integral,
        BlockKind::Observe,
    ] {
        let b = model.block(kind).unwrap();
        assert!(b.inputs.contains(&InputGroup::Time), "{kind:?}");
    }
    // the plant, the metric and the constraints do not depend on the reference
    for kind in [BlockKind::Plant, BlockKind::Metric, BlockKind::Constraints] {
        assert!(
            !model
                .block(kind)
                .unwrap()
                .inputs
                .contains(&InputGroup::Time)
        );
    }
    let r = model.block(BlockKind::Reference).unwrap();
    assert_eq!(r.inputs, vec![InputGroup::Params, InputGroup::Time]);
    // at rest anywhere is feasible too; without a reference there is no reference block
    let rest = Model::new(
        &system(&with(UNICYCLE, "reference x = 1, y = 2, theta = 0.5;")),
        &ModelOptions::default(),
    );
    assert!(rest.unwrap().tracking().is_some());
    let plain = Model::new(&system(UNICYCLE), &ModelOptions::default()).unwrap();
    assert!(plain.tracking().is_none() && plain.block(BlockKind::Reference).is_none());
}

#[test]
fn a_sideways_reference_is_infeasible_at_the_reference_item() {
    // heading 1 rad while moving along x: sin(1)·ẋ ≠ 0 from t = 0
    let src = with(UNICYCLE, "reference x = 0.5*t, theta = 1;");
    let errs = Model::new(&system(&src), &ModelOptions::default())
        .err()
        .unwrap();
    let d = &errs[0];
    assert_eq!(
        (d.code, d.severity),
        (codes::REFERENCE_INFEASIBLE, Severity::Error)
    );
    assert!(src[d.primary.start..].starts_with("reference x = 0.5*t"));
    // the secondary label points at the constraint, with the residual sin(1)·0.5 at t = 0
    let (span, label) = &d.secondary[0];
    assert!(src[span.start..].starts_with("sin(theta) * dx"));
    let expected = format!("{:.6e}", f64::sin(1.0) * 0.5);
    assert!(
        label.contains(&expected) && label.contains("t = 0"),
        "{label}"
    );
    assert_eq!(errs.len(), 1);
    // accepted by the option: a warning, and the model is built
    let ok = with(&src, "option reference = infeasible_ok;");
    let model = Model::new(&system(&ok), &ModelOptions::default()).unwrap();
    let w = &model.warnings()[0];
    assert_eq!(
        (w.code, w.severity),
        (codes::REFERENCE_INFEASIBLE_ACCEPTED, Severity::Warning)
    );
}

#[test]
fn a_reference_feasible_only_at_the_start_is_caught_where_it_is_worst() {
    // heading 0 and ẏ = 0.003 t²: allowed at t = 0, violated after, worst at the window's end
    let src = with(UNICYCLE, "reference x = 0.1*t, y = 0.001*t^3, theta = 0;");
    let errs = Model::new(&system(&src), &ModelOptions::default())
        .err()
        .unwrap();
    assert_eq!(errs[0].code, codes::REFERENCE_INFEASIBLE);
    let label = &errs[0].secondary[0].1;
    let expected = format!("{:.6e} at t = 20,", -0.003 * 400.0);
    assert!(label.contains(&expected), "{label}");
}

const FREE_BODY: &str = include_str!("../../../specs/tracking/free_body.nhpid");

/// `Q_r = rotvec(0.3 sin t, 0.2 t, 0)` passes through the identity at `t = 0`: its entries, `ζ_r`
/// and `ζ̇_r` are finite there and match the runtime's exponential and central differences of
/// `vee(R_rᵀ Ṙ_r)`; and spinning the sphere in place is a feasible reference.
#[test]
fn rotation_references_are_exact_through_the_identity() {
    use nhpid_runtime::nalgebra::Vector3;
    use nhpid_runtime::so3;
    let sys = system(FREE_BODY);
    let mut ctx = Ctx::new();
    let syms = StateSymbols::new(&mut ctx, &sys);
    let frame = Frame::new(&mut ctx, &syms);
    let motion = ReferenceMotion::new(&mut ctx, &sys, &syms, &frame)
        .unwrap()
        .unwrap();
    let eval = |e, t: f64| ctx.eval(e, &|s| if s == syms.time[0] { t } else { 1.0 });
    let rot = |t: f64| so3::exp(&Vector3::new(0.3 * t.sin(), 0.2 * t, 0.0));
    let omega = |t: f64| {
        let h = 1e-5;
        let rdot = (rot(t + h) - rot(t - h)) / (2.0 * h);
        so3::vee(&(rot(t).transpose() * rdot))
    };
    for t in [0.0, 1e-9, 0.7, 3.1, 12.0] {
        let r = rot(t);
        for k in 0..9 {
            let got = eval(motion.config[0][k], t);
            assert!(
                (got - r[(k / 3, k % 3)]).abs() < 1e-15,
                "R_r[{k}] at {t}: {got}"
            );
        }
        let w = omega(t);
        for k in 0..3 {
            let z = eval(motion.velocity[k], t);
            assert!((z - w[k]).abs() < 1e-8, "ζ_r[{k}] at {t}: {z} vs {}", w[k]);
            let h = 1e-4;
            let fd = (omega(t + h)[k] - omega(t - h)[k]) / (2.0 * h);
            let a = eval(motion.acceleration[k], t);
            assert!(
                a.is_finite() && (a - fd).abs() < 1e-5,
                "ζ̇_r[{k}] at {t}: {a} vs {fd}"
            );
        }
    }
    let spin = with(SPHERE, "reference Q = rotvec(0, 0, 0.3*t);");
    assert!(Model::new(&system(&spin), &ModelOptions::default()).is_ok());
}

/// `ζ_r` and `ζ̇_r` from the symbolic core against central differences of the reference.
#[test]
fn the_reference_velocity_is_the_body_velocity_of_the_reference() {
    let rate = 0.3;
    let se2 = with(
        &UNICYCLE_SE2.replace("param m = 1, J = 1;", "param m = 1, J = 1, rate = 0.3;"),
        "reference P = se2(2*cos(rate*t), 2*sin(rate*t), rate*t + 1.5707963267948966 + 0.2*sin(t));",
    );
    let sys = system(&se2);
    let mut ctx = Ctx::new();
    let syms = StateSymbols::new(&mut ctx, &sys);
    let frame = Frame::new(&mut ctx, &syms);
    let motion = ReferenceMotion::new(&mut ctx, &sys, &syms, &frame)
        .unwrap()
        .unwrap();
    let eval = |ctx: &Ctx, e, t: f64| {
        ctx.eval(e, &|s| {
            if s == syms.time[0] {
                t
            } else if s == syms.params[2] {
                rate
            } else {
                1.0
            }
        })
    };
    let pose = |t: f64| {
        let th = rate * t + std::f64::consts::FRAC_PI_2 + 0.2 * t.sin();
        (2.0 * (rate * t).cos(), 2.0 * (rate * t).sin(), th)
    };
    // body velocity from differences: R(θ)ᵀ ṗ, θ̇
    let body = |t: f64| {
        let h = 1e-5;
        let (a, b) = (pose(t - h), pose(t + h));
        let (xd, yd, thd) = (
            (b.0 - a.0) / (2.0 * h),
            (b.1 - a.1) / (2.0 * h),
            (b.2 - a.2) / (2.0 * h),
        );
        let th = pose(t).2;
        [
            th.cos() * xd + th.sin() * yd,
            -th.sin() * xd + th.cos() * yd,
            thd,
        ]
    };
    for t in [0.0, 1.1, 4.7] {
        let slots: Vec<f64> = motion.config[0].iter().map(|e| eval(&ctx, *e, t)).collect();
        let p = pose(t);
        assert!((slots[0] - p.0).abs() + (slots[1] - p.1).abs() + (slots[2] - p.2).abs() < 1e-14);
        let fd = body(t);
        for (k, fd_k) in fd.iter().enumerate() {
            let z = eval(&ctx, motion.velocity[k], t);
            assert!(
                (z - fd_k).abs() < 1e-8,
                "ζ_r[{k}] at {t}: {z} against {fd_k}"
            );
            let h = 1e-5;
            let zd = (body(t + h)[k] - body(t - h)[k]) / (2.0 * h);
            let a = eval(&ctx, motion.acceleration[k], t);
            assert!((a - zd).abs() < 1e-4, "ζ̇_r[{k}] at {t}: {a} against {zd}");
        }
    }
    // and the SE2 circle with its heading along the velocity is feasible (vy = 0)
    let circle = with(
        UNICYCLE_SE2,
        "reference P = se2(2*cos(0.2*t), 2*sin(0.2*t), 0.2*t + 1.5707963267948966);",
    );
    assert!(Model::new(&system(&circle), &ModelOptions::default()).is_ok());
}

/// A small deterministic generator for sample states.
fn uniform(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
}

/// `V(E)` and its differential against the closed forms at the error configuration, on random
/// states and times: the identity reference gives `V` itself, a constant offset the shifted `V`.
#[test]
fn the_morse_function_is_evaluated_at_the_tracking_error() {
    for (src, shift) in [
        (
            with(UNICYCLE, "reference x = 0, theta = 0;"),
            [0.0, 0.0, 0.0],
        ),
        (
            with(UNICYCLE, "reference x = 0.7, y = -1.2, theta = 0.4;"),
            [0.7, -1.2, 0.4],
        ),
    ] {
        let sys = system(&src);
        let mut ctx = Ctx::new();
        let syms = StateSymbols::new(&mut ctx, &sys);
        let frame = Frame::new(&mut ctx, &syms);
        let motion = ReferenceMotion::new(&mut ctx, &sys, &syms, &frame)
            .unwrap()
            .unwrap();
        let (ve, dve) = motion.error_morse(&mut ctx, &sys, &syms, &frame).unwrap();
        let mut seed = 7;
        for _ in 0..20 {
            let q: Vec<f64> = (0..3).map(|_| uniform(&mut seed)).collect();
            let t = uniform(&mut seed).abs() * 5.0;
            let env = |s| {
                if s == syms.time[0] {
                    t
                } else if let Some(k) = syms.config.iter().position(|c| *c == s) {
                    q[k]
                } else {
                    1.0 // m = J = 1
                }
            };
            // the unicycle's Morse function and its differential (x, y, sin θ) at q − shift
            let e: Vec<f64> = (0..3).map(|k| q[k] - shift[k]).collect();
            let ve_num = ctx.eval(ve, &env);
            let (x, y, th) = (e[0], e[1], e[2]);
            let v_ref = 0.5 * (x * x + y * y) + (1.0 - th.cos());
            assert!((ve_num - v_ref).abs() < 1e-12, "{ve_num} against {v_ref}");
            let dv_ref = [x, y, th.sin()];
            for a in 0..3 {
                assert!((ctx.eval(dve[a], &env) - dv_ref[a]).abs() < 1e-12);
            }
        }
    }
}

/// On SE(2), `E = g_r⁻¹ g` (not the difference of the slots): `V(E)` against the closed form
/// of the left-invariant error on random states and times.
#[test]
fn on_se2_the_error_is_the_left_invariant_one() {
    let sys = system(&with(
        UNICYCLE_SE2,
        "reference P = se2(2*cos(0.2*t), 2*sin(0.2*t), 0.2*t + 1.5707963267948966);",
    ));
    let mut ctx = Ctx::new();
    let syms = StateSymbols::new(&mut ctx, &sys);
    let frame = Frame::new(&mut ctx, &syms);
    let motion = ReferenceMotion::new(&mut ctx, &sys, &syms, &frame)
        .unwrap()
        .unwrap();
    let (ve, _) = motion.error_morse(&mut ctx, &sys, &syms, &frame).unwrap();
    let mut seed = 11;
    for _ in 0..20 {
        let g: Vec<f64> = (0..3).map(|_| uniform(&mut seed)).collect();
        let t = uniform(&mut seed).abs() * 5.0;
        let env = |s| {
            if s == syms.time[0] {
                t
            } else if let Some(k) = syms.config.iter().position(|c| *c == s) {
                g[k]
            } else {
                1.0
            }
        };
        let (xr, yr, thr) = (
            2.0 * (0.2 * t).cos(),
            2.0 * (0.2 * t).sin(),
            0.2 * t + std::f64::consts::FRAC_PI_2,
        );
        // E = g_r⁻¹ g: position R(θ_r)ᵀ (p − p_r), angle θ − θ_r
        let (dx, dy) = (g[0] - xr, g[1] - yr);
        let (ex, ey) = (
            thr.cos() * dx + thr.sin() * dy,
            -thr.sin() * dx + thr.cos() * dy,
        );
        let eth = g[2] - thr;
        // the spec's morse: 0.5 (P[0,2]² + P[1,2]²) + (1 − P[0,0])
        let expected = 0.5 * (ex * ex + ey * ey) + (1.0 - eth.cos());
        let got = ctx.eval(ve, &env);
        assert!((got - expected).abs() < 1e-12, "{got} against {expected}");
    }
}
