//! The future-work examples on the new factor kinds, and the analyses on them: the Chaplygin
//! sleigh against its known reduced equations, the spherical pendulum's D-critical set, and
//! `certify`, `critical` and `sweep` on `SE2`/`SE3` agreeing with the same systems written in
//! coordinates.

use nhpid::analysis::certify::{CertifyOptions, certify};
use nhpid::analysis::critical::{CriticalOptions, critical_set, report};
use nhpid::analysis::domain::parse_range;
use nhpid::analysis::sweep::{SweepOptions, sweep};
use nhpid::analysis::{Domain, Probe};
use nhpid::interp::{TapeSystem, initial_state};
use nhpid::runtime::{Method, SimOptions, State, System, simulate, simulate_open_loop};

fn path(rel: &str) -> String {
    format!("{}/specs/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn tape(rel: &str) -> (TapeSystem, State) {
    let loaded = nhpid::load::model_from_path(path(rel)).expect("spec");
    (
        TapeSystem::new(&loaded.model).expect("tapes"),
        initial_state(loaded.model.system()),
    )
}

fn probe(rel: &str) -> Probe {
    let loaded = nhpid::load::model_from_path(path(rel)).expect("spec");
    Probe::new(&loaded.model).expect("tapes")
}

/// The free sleigh (no control) against `(m a² + J) ω̇ = −m a u ω`, `u̇ = a ω²` (u the forward
/// velocity), integrated by RK4 with the same step.
#[test]
fn free_chaplygin_sleigh_follows_its_reduced_equations() {
    let (sys, mut x0) = tape("chaplygin_sleigh.nhpid");
    let (m, j, a) = (1.0, 0.2, 0.5);
    x0.v = vec![0.4, 0.0, 1.5];
    let opts = SimOptions::new(5.0)
        .with_method(Method::Lie4)
        .with_dt(1e-3)
        .with_samples(51);
    let traj = simulate_open_loop(&sys, &x0, &opts, &[0.0; 3], &[]).unwrap();
    let f = |[u, w]: [f64; 2]| [a * w * w, -m * a * u * w / (m * a * a + j)];
    let (mut y, h) = ([0.4, 1.5], 1e-3);
    let mut t = 0.0;
    for s in &traj.samples {
        while t < s.t - 1e-12 {
            let k1 = f(y);
            let k2 = f([y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]]);
            let k3 = f([y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]]);
            let k4 = f([y[0] + h * k3[0], y[1] + h * k3[1]]);
            for i in 0..2 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
        }
        let v = &s.state.v;
        assert!(
            (v[0] - y[0]).abs() < 1e-10 && (v[2] - y[1]).abs() < 1e-10 && v[1] == 0.0,
            "t = {}: (u, ω) = ({}, {}) vs reduced ({}, {})",
            s.t,
            v[0],
            v[2],
            y[0],
            y[1]
        );
        // the energy ½ m u² + ½ (J + m a²) ω² is conserved
        let e = 0.5 * m * v[0] * v[0] + 0.5 * (j + m * a * a) * v[2] * v[2];
        assert!(
            (e - s.kinetic_energy).abs() < 1e-12
                && (e - 1.0 / 2.0 * (m * 0.16 + (j + m * a * a) * 2.25)).abs() < 1e-9
        );
    }
    // the sleigh straightens out: the turning rate decays and the forward speed grows
    let last = traj.last();
    assert!(last.state.v[2].abs() < 0.5 && last.state.v[0] > 0.4);
}

/// The closed loop drives the sleigh to its D-critical set (x = 0, θ ∈ {0, π}) with the knife
/// edge held.
#[test]
fn controlled_sleigh_comes_to_rest_on_the_critical_line() {
    let (sys, x0) = tape("chaplygin_sleigh.nhpid");
    let traj = simulate(&sys, &x0, &SimOptions::new(30.0).with_samples(31)).unwrap();
    let last = traj.last();
    assert!(traj.max_constraint_residual() < 1e-12);
    assert!(
        last.state.q[0].abs() < 1e-2 && last.state.q[2].sin().abs() < 1e-2,
        "{:?}",
        last.state.q
    );
}

/// The pendulum's D-critical set is the axis vertical: two circles (up, V = 0; down, V = 2),
/// each of local dimension 1, and the closed loop stops on the upright one.
#[test]
fn spherical_pendulum_critical_set_and_rest_point() {
    let p = probe("spherical_pendulum.nhpid");
    let mut o = CriticalOptions::new(Domain::default_for(p.system().layout()));
    o.starts = 24;
    let c = critical_set(&p, &o).unwrap();
    assert!(c.points.len() >= 10, "{}", report(&c));
    let (mut up, mut down) = (0, 0);
    for pt in &c.points {
        let q = &pt.q;
        assert!(
            q[6].abs() < 1e-8 && q[7].abs() < 1e-8,
            "axis not vertical: {pt:?}"
        );
        assert_eq!(pt.dimension, 1);
        if q[8] > 0.0 {
            assert!(pt.morse.abs() < 1e-8);
            up += 1;
        } else {
            assert!((pt.morse - 2.0).abs() < 1e-8);
            down += 1;
        }
    }
    assert!(up > 0 && down > 0, "both circles: {up} up, {down} down");
    let (sys, x0) = tape("spherical_pendulum.nhpid");
    let traj = simulate(&sys, &x0, &SimOptions::new(30.0).with_samples(31)).unwrap();
    let last = traj.last();
    assert!(
        last.state.q[8] > 1.0 - 1e-5,
        "upright: Q[2,2] = {}",
        last.state.q[8]
    );
    assert!(traj.max_constraint_residual() < 1e-12);
    assert!(last.state.v.iter().all(|w| w.abs() < 1e-3));
}

/// `critical` on the unicycle written on SE(2) finds the same line, named by the kind's axes.
#[test]
fn critical_on_se2_is_the_unicycles_line() {
    let p = probe("unicycle_se2.nhpid");
    let mut o = CriticalOptions::new(Domain::default_for(p.system().layout()));
    o.starts = 24;
    let c = critical_set(&p, &o).unwrap();
    assert!(c.points.len() >= 10, "{}", report(&c));
    for pt in &c.points {
        assert!(pt.q[0].abs() < 1e-8 && pt.q[2].sin().abs() < 1e-8, "{pt:?}");
        assert_eq!(pt.dimension, 1);
    }
    let text = report(&c);
    assert!(
        text.contains("P.x ∈ {0}") && text.contains("P.theta ∈ {0, π}"),
        "{text}"
    );
}

/// `certify` computes the same λ and μ on the unicycle in either parametrisation: the samples of
/// `(x, y, θ)` are the same, and the quantities are geometric.
#[test]
fn certify_gives_the_same_constants_on_se2() {
    let cert = |rel: &str, names: [&str; 2]| {
        let p = probe(rel);
        let layout = p.system().layout().clone();
        let ranges = [
            parse_range(&format!("{}=-1:1", names[0])).unwrap(),
            parse_range(&format!("{}=-0.7:0.7", names[1])).unwrap(),
        ];
        let mut o = CertifyOptions::new(Domain::with_ranges(&layout, &ranges, false).unwrap());
        o.samples = 60;
        o.refine = 1;
        o.refine_iters = 40;
        o.direct_samples = 20;
        o.critical_starts = 8;
        o.starts = 2;
        o.runs = 1;
        o.t_end = 2.0;
        let (_, x0) = tape(rel);
        certify(&p, &x0, &o).unwrap()
    };
    let a = cert("unicycle.nhpid", ["x", "theta"]);
    let b = cert("unicycle_se2.nhpid", ["P.x", "P.theta"]);
    for (x, y, what) in [
        (a.lambda.value, b.lambda.value, "λ"),
        (a.mu_op.value, b.mu_op.value, "μ"),
        (a.mu_sym.value, b.mu_sym.value, "μ_sym"),
    ] {
        assert!(
            (x - y).abs() <= 1e-6 * (1.0 + x.abs()),
            "{what}: {x} vs {y}"
        );
    }
    assert_eq!(a.verdict, b.verdict);
    assert!(
        b.domain.iter().any(|d| d.contains("P.theta")),
        "{:?}",
        b.domain
    );
}

/// `sweep` samples an SE(3) factor by parts (a ball of rotations, positions in a box) and runs.
#[test]
fn sweep_samples_se3_by_parts() {
    let loaded = nhpid::load::model_from_path(path("spherical_robot_se3.nhpid")).unwrap();
    let p = Probe::new(&loaded.model).unwrap();
    let layout = p.system().layout().clone();
    let ranges = [
        parse_range("P.rot=0:0.5").unwrap(),
        parse_range("P.z=0:0").unwrap(),
    ];
    let d = Domain::with_ranges(&layout, &ranges, false).unwrap();
    assert_eq!(
        d.dim_names(),
        ["P.rot.0", "P.rot.1", "P.rot.2", "P.x", "P.y", "P.z"]
    );
    let mut o = SweepOptions::new(d, 4);
    o.t_end = 1.0;
    o.report_points = 5;
    let r = sweep(p, "sphere_se3", &loaded.source, &o, None, None).unwrap();
    assert_eq!(r.results.len(), 4);
    let err = Domain::with_ranges(&layout, &[parse_range("P.w=0:1").unwrap()], false).unwrap_err();
    assert!(err.to_string().contains("P.rot, P.x, P.y, P.z"), "{err}");
}

/// The Segway's two wheel torques cannot span its three-dimensional D*: refused with E0930
/// unless `option actuation = partial`, and then applied through the least-squares map.
#[test]
fn segway_is_under_actuated_on_d() {
    let src = std::fs::read_to_string(path("segway.nhpid")).unwrap();
    let partial = nhpid::load::model_from_source("segway", &src, &Default::default()).unwrap();
    assert!(partial.warnings.contains("W0931"), "{}", partial.warnings);
    let full = src.replace("    option actuation = partial;\n", "");
    let err = nhpid::load::model_from_source("segway", &full, &Default::default())
        .err()
        .expect("refused");
    let text = err.to_string();
    assert!(
        text.contains("E0930") && text.contains("2-dimensional subspace of the 3-dimensional D*"),
        "{text}"
    );
}
