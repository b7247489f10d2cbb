//! The generated tracking controller (the unicycle following a circle) against the model's
//! tapes: every time-dependent block agrees at random states and times, `System::rhs_at` and
//! `System::reference` agree with the inherent methods, and a closed-loop simulation of the
//! generated code follows the tape-backed one.

mod unicycle_circle {
    // Lints of the included generated code, the emitter's to fix (tests/support/mod.rs).
    #![allow(
        dead_code,
        clippy::type_complexity,
        clippy::neg_cmp_op_on_partial_ord,
        clippy::module_inception
    )]
    include!("../../examples/generated/unicycle_circle.rs");
}

mod ctl {
    pub mod circle {
        nhpid::controller!("specs/tracking/unicycle_circle.nhpid");
    }
    pub mod free_body {
        nhpid::controller!("specs/tracking/free_body.nhpid");
    }
}

use nhpid::interp::TapeSystem;
use nhpid::runtime::{SimOptions, System, simulate};
use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model, ModelOptions};
use unicycle_circle::UnicycleCircle;

fn model() -> Model {
    model_of("unicycle_circle.nhpid")
}

fn model_of(spec: &str) -> Model {
    let path = format!("{}/specs/tracking/{spec}", env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(path).expect("spec");
    let checked = nhpid_spec::load(&src).expect("shipped spec");
    Model::new(&checked.system, &ModelOptions::default()).expect("model")
}

fn close(what: &str, got: &[f64], want: &[f64]) {
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= 1e-12 * scale,
            "{what}: {got:?} vs {want:?}"
        );
    }
    assert_eq!(got.len(), want.len(), "{what}");
}

#[test]
fn the_generated_tracking_blocks_match_the_tapes_at_random_times() {
    let model = model();
    let ev = Evaluator::new(&model).unwrap();
    let mut ws = ev.workspace();
    let sys = UnicycleCircle::default();
    let all: Vec<f64> = sys.params().into_iter().map(|(_, v)| v).collect();
    let (params, gains) = all.split_at(all.len() - 3);
    let d = sys.disturbance();
    let mut seed = 7u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    for _ in 0..200 {
        let q = [next(), next(), next()];
        // admissible v, z: along the heading and the turn
        let (c, s) = (q[2].cos(), q[2].sin());
        let (a, b, e, f) = (next(), next(), next(), next());
        let v = [a * c, a * s, b];
        let z = [e * c, e * s, f];
        let t = 10.0 * next().abs();
        let time = [t];
        let inp = BlockInputs {
            config: &q,
            velocity: &v,
            integral: &z,
            params,
            gains,
            disturbance: &d,
            time: &time,
            ..Default::default()
        };
        let mut eval = |kind: BlockKind| {
            let mut out = vec![0.0; ev.output_len(kind).unwrap()];
            ev.eval(kind, &inp, &mut ws, &mut out).unwrap();
            out
        };
        let (vd, zd) = sys.rhs(&q, &v, &z, t);
        close(
            "rhs",
            &[vd.as_slice(), zd.as_slice()].concat(),
            &eval(BlockKind::Rhs),
        );
        close(
            "pid",
            sys.pid(&q, &v, &z, t).as_slice(),
            &eval(BlockKind::Pid),
        );
        close(
            "integral",
            sys.integral(&q, &v, &z, t).as_slice(),
            &eval(BlockKind::Integral),
        );
        close(
            "dV(E)",
            sys.morse_differential(&q, t).as_slice(),
            &eval(BlockKind::MorseDifferential),
        );
        close("V(E)", &[sys.morse(&q, t)], &eval(BlockKind::Morse));
        let (g_r, zeta_r) = UnicycleCircle::reference(&sys, t);
        close(
            "reference",
            &[g_r.as_slice(), zeta_r.as_slice()].concat(),
            &eval(BlockKind::Reference),
        );
        // the trait's time-dependent methods are the inherent ones
        let (mut vd2, mut zd2) = ([0.0; 3], [0.0; 3]);
        System::rhs_at(&sys, t, &q, &v, &z, &mut vd2, &mut zd2).unwrap();
        close(
            "System::rhs_at",
            &[vd2, zd2].concat(),
            &[vd.as_slice(), zd.as_slice()].concat(),
        );
        let r = System::reference(&sys, t).unwrap().unwrap();
        close("System::reference", &r, g_r.as_slice());
    }
}

#[test]
fn the_generated_tracking_loop_follows_the_tape_loop() {
    let tape = TapeSystem::new(&model()).unwrap();
    let generated = UnicycleCircle::default();
    let x0 = UnicycleCircle::initial_state();
    let opts = SimOptions::new(30.0).with_samples(31);
    let (a, b) = (
        simulate(&tape, &x0, &opts).unwrap(),
        simulate(&generated, &x0, &opts).unwrap(),
    );
    for (s, u) in a.samples.iter().zip(&b.samples) {
        let dq: f64 = s
            .state
            .q
            .iter()
            .zip(&u.state.q)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(dq < 1e-9, "t = {}: {dq}", s.t);
        assert_eq!(s.reference.is_some(), u.reference.is_some());
        assert!((s.morse - u.morse).abs() < 1e-9);
    }
    // the reference is reported, and the tracking error shrinks from the start
    let (first, last) = (&a.samples[0], a.last());
    assert!(last.reference.is_some() && last.tracking_error.len() == 3);
    assert!(
        last.morse < 0.01 * first.morse,
        "{} → {}",
        first.morse,
        last.morse
    );
}

/// The standalone tracking controllers (the unicycle's, and the free body's with the Stumpff
/// helper in its `no_std` copy): `update(q, v, t, dt)` from `z = 0` returns the tapes' PID law at
/// that time, and `pid` equals the tapes at random states.
#[test]
fn the_standalone_tracking_controllers_follow_the_reference_clock() {
    let mut seed = 11u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    // the unicycle on the circle
    let model = model();
    let ev = Evaluator::new(&model).unwrap();
    let mut ws = ev.workspace();
    let mut c = ctl::circle::unicycle_circle_controller::UnicycleCircleController::default();
    for _ in 0..50 {
        let q = [2.0 * next(), 2.0 * next(), 3.0 * next()];
        let (a, b) = (next(), next());
        let v = [a * q[2].cos(), a * q[2].sin(), b];
        let t = 20.0 * next().abs();
        let (p, g) = ([1.0, 1.0, 2.0, 0.2], [20.0, 2.0, 0.5]);
        let inp = BlockInputs {
            config: &q,
            velocity: &v,
            integral: &[0.0; 3],
            params: &p,
            gains: &g,
            time: &[t],
            ..Default::default()
        };
        let mut want = vec![0.0; 3];
        ev.eval(BlockKind::Pid, &inp, &mut ws, &mut want).unwrap();
        c.reset();
        let out = c.update(&q, &v, t, 0.01).unwrap();
        close("controller γ", &out.gamma, &want);
    }
    assert!(c.update(&[0.0; 3], &[0.0; 3], f64::NAN, 0.01).is_err());
    // the free body: rotations through the identity, Stumpff functions in the controller
    let model = model_of("free_body.nhpid");
    let ev = Evaluator::new(&model).unwrap();
    let mut ws = ev.workspace();
    let c = ctl::free_body::free_body_controller::FreeBodyController::default();
    for k in 0..20 {
        let w = nhpid::runtime::nalgebra::Vector3::new(next(), next(), next());
        let r = nhpid::runtime::so3::exp(&w);
        let q: [f64; 9] = std::array::from_fn(|i| r[(i / 3, i % 3)]);
        let (v, z) = ([next(), next(), next()], [next(), next(), next()]);
        let t = if k == 0 { 0.0 } else { 10.0 * next().abs() };
        let inp = BlockInputs {
            config: &q,
            velocity: &v,
            integral: &z,
            params: &[1.0, 2.0, 3.0],
            gains: &[4.0, 3.0, 0.5],
            time: &[t],
            ..Default::default()
        };
        let mut want = vec![0.0; 3];
        ev.eval(BlockKind::Pid, &inp, &mut ws, &mut want).unwrap();
        close(
            "free body pid",
            c.pid(&q, &v, &z, t).unwrap().as_slice(),
            &want,
        );
    }
}
