//! Evidence that the `SE2` and `SE3` factor kinds are right: the same systems written in two
//! parametrisations follow the same trajectories, and a free rigid body on SE(3) conserves what it
//! must. All runs use the tape interpreter (no compile step), so they are fast in debug builds.

use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{Method, SimOptions, State, System, Trajectory, simulate, simulate_open_loop};

fn load_source(label: &str, src: &str) -> (TapeSystem, State) {
    let loaded = nhpid::load::model_from_source(label, src, &Default::default()).expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

fn load(path: &str) -> (TapeSystem, State) {
    let src = std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    load_source(path, &src)
}

fn run(sys: &TapeSystem, x0: &State, t_end: f64, method: Method) -> Trajectory {
    let opts = SimOptions::new(t_end)
        .with_method(method)
        .with_dt(1e-3)
        .with_samples(31);
    simulate(sys, x0, &opts).unwrap()
}

#[track_caller]
fn close(a: f64, b: f64, tol: f64, what: &str, t: f64) {
    assert!(
        (a - b).abs() <= tol * (1.0 + a.abs()),
        "{what} at t = {t}: {a} vs {b}"
    );
}

/// The unicycle on `R × R × S1` and on `SE2`: the slots `(x, y, θ)` are the same coordinates,
/// and the body velocity is the coordinate velocity rotated by `−θ`.
#[test]
fn unicycle_on_se2_follows_the_coordinate_unicycle() {
    let (coords, x0) = load("specs/unicycle.nhpid");
    let (group, g0) = load("specs/unicycle_se2.nhpid");
    assert_eq!(x0.q, g0.q, "the same initial configuration");
    let a = run(&coords, &x0, 30.0, Method::Rk4);
    let b = run(&group, &g0, 30.0, Method::Lie4);
    for (s, g) in a.samples.iter().zip(&b.samples) {
        let t = s.t;
        for k in 0..3 {
            close(s.state.q[k], g.state.q[k], 1e-9, "configuration", t);
        }
        let (sin, cos) = s.state.q[2].sin_cos();
        let v = &s.state.v;
        let body = [cos * v[0] + sin * v[1], -sin * v[0] + cos * v[1], v[2]];
        for (k, b) in body.iter().enumerate() {
            close(*b, g.state.v[k], 1e-9, "body velocity", t);
        }
        close(s.morse, g.morse, 1e-9, "V", t);
        close(s.control_norm, g.control_norm, 1e-8, "|γ|", t);
        assert!(g.constraint_residual < 1e-12 && g.orthogonality_error == 0.0);
    }
}

/// The spherical robot on `SO3 × R × R` and on `SE3` (body linear velocity, height constraint).
#[test]
fn sphere_on_se3_follows_the_so3_sphere() {
    let (product, x0) = load("specs/spherical_robot.nhpid");
    let (group, g0) = load("specs/spherical_robot_se3.nhpid");
    assert_eq!(x0.q[..9], g0.q[..9], "the same initial rotation");
    let a = run(&product, &x0, 60.0, Method::Lie4);
    let b = run(&group, &g0, 60.0, Method::Lie4);
    for (s, g) in a.samples.iter().zip(&b.samples) {
        let t = s.t;
        for k in 0..9 {
            close(s.state.q[k], g.state.q[k], 1e-9, "rotation", t);
        }
        close(s.state.q[9], g.state.q[9], 1e-9, "x", t);
        close(s.state.q[10], g.state.q[10], 1e-9, "y", t);
        assert!(
            g.state.q[11].abs() < 1e-9,
            "the ball stays on the plane: z = {}",
            g.state.q[11]
        );
        for k in 0..3 {
            close(s.state.v[k], g.state.v[k], 1e-9, "angular velocity", t);
        }
        close(s.morse, g.morse, 1e-9, "V", t);
        close(
            s.kinetic_energy,
            g.kinetic_energy,
            1e-9,
            "kinetic energy",
            t,
        );
        assert!(g.constraint_residual < 1e-10 && g.orthogonality_error < 1e-12);
    }
}

const FREE_BODY: &str = "
system FreeBody {
    space P: SE3(w0, w1, w2, v0, v1, v2);
    param m = 2;
    metric diag(1, 2, 3, m, m, m);
    morse 0.5*(P[0,3]^2 + P[1,3]^2 + P[2,3]^2) + (3 - P[0,0] - P[1,1] - P[2,2]);
    gains kp = 1, kd = 1, ki = 0;
    initial P = se3(0.3, -0.2, 0.1, 0.5, 0, -0.5), w0 = 0.4, w1 = 1.1, w2 = -0.7, v0 = 0.3, v1 = -0.2, v2 = 0.5;
}";

/// Spatial momentum `(R J ω + p × m R v, m R v)` of the free body.
fn momentum(q: &[f64], v: &[f64]) -> [f64; 6] {
    use nhpid::runtime::nalgebra::{Matrix3, Vector3};
    let r = Matrix3::from_row_slice(&q[..9]);
    let p = Vector3::new(q[9], q[10], q[11]);
    let jw = Vector3::new(v[0], 2.0 * v[1], 3.0 * v[2]);
    let lin = r * Vector3::new(v[3], v[4], v[5]) * 2.0;
    let ang = r * jw + p.cross(&lin);
    [ang[0], ang[1], ang[2], lin[0], lin[1], lin[2]]
}

/// No constraints, no potential, no control: energy and spatial momentum are conserved over
/// 10⁴ `lie4` steps and `R` stays a rotation.
#[test]
fn free_rigid_body_on_se3_conserves_energy_and_momentum() {
    let (sys, x0) = load_source("free_body", FREE_BODY);
    let n = sys.layout().dim();
    let opts = SimOptions::new(10.0)
        .with_method(Method::Lie4)
        .with_dt(1e-3)
        .with_samples(11);
    let traj = simulate_open_loop(&sys, &x0, &opts, &vec![0.0; n], &[]).unwrap();
    assert_eq!(traj.stats.steps, 10_000);
    let (e0, m0) = (traj.samples[0].kinetic_energy, momentum(&x0.q, &x0.v));
    assert!(e0 > 1.0, "the body moves: {e0}");
    for s in &traj.samples {
        close(s.kinetic_energy, e0, 1e-10, "energy", s.t);
        let m = momentum(&s.state.q, &s.state.v);
        for k in 0..6 {
            close(m[k], m0[k], 1e-10, "spatial momentum", s.t);
        }
        assert!(
            s.orthogonality_error < 1e-12,
            "|RᵀR − I| = {}",
            s.orthogonality_error
        );
    }
    // the body really tumbles and travels
    let last = traj.last();
    assert!((last.state.q[9] - x0.q[9]).abs() > 0.1);
}

/// The spec and the runtime describe the same kinds (the two `FactorKind`s, one per side of the
/// generator/runtime divide, docs/adding-a-factor.md): the same variants, named by the same
/// keywords, in the same order, each with as many slots and frame velocities and the same
/// identity. A kind added, renamed or reshaped on one side only fails here.
#[test]
fn every_spec_kind_has_a_runtime_kind_of_the_same_shape() {
    let (spec, runtime) = (nhpid_spec::factors::KINDS, nhpid::runtime::KINDS);
    assert_eq!(spec.len(), runtime.len(), "{spec:?} against {runtime:?}");
    for (&kind, &r) in spec.iter().zip(runtime) {
        assert_eq!(
            nhpid::interp::runtime_kind(kind),
            r,
            "{kind:?}: the same order"
        );
        assert_eq!(
            format!("{r:?}"),
            format!("{kind:?}"),
            "the same variant name"
        );
        assert_eq!(r.ops().keyword(), kind.keyword());
        assert_eq!(
            format!("{kind:?}"),
            kind.keyword(),
            "a variant is named by its keyword"
        );
        assert_eq!(
            nhpid_spec::FactorKind::from_keyword(r.ops().keyword()),
            Some(kind),
            "{r:?}: the way back"
        );
        assert_eq!(r.config_len(), kind.config_len(), "{kind:?}");
        assert_eq!(r.frame_dim(), kind.frame_dim(), "{kind:?}");
        let mut q = vec![0.0; r.config_len()];
        r.ops().identity(&mut q);
        assert_eq!(q, kind.desc().identity(), "{kind:?}: the same identity");
    }
}
