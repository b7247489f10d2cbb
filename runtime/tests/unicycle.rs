//! The paper's mobile robot (HandUnicycle): convergence to the D-critical line, the paper's
//! closed forms, and disturbance rejection by the integral term.

mod common;

use common::{norm, unicycle_start};
use nhpid_runtime::reference::HandUnicycle;
use nhpid_runtime::{Method, SimOptions, State, System, simulate};

/// `|P_{D*} dV|`: the distance from the D-critical set `{x cos θ + y sin θ = 0, sin θ = 0}`.
fn critical_defect(q: &[f64]) -> f64 {
    let (s, c) = q[2].sin_cos();
    let ad = s * q[0] - c * q[1];
    norm(&[q[0] - s * ad, q[1] + c * ad, s])
}

#[test]
fn converges_slowly_to_the_d_critical_line() {
    let sys = HandUnicycle::default();
    let x0 = unicycle_start(&sys);
    let opts = SimOptions::new(300.0)
        .with_samples(3001)
        .with_tolerances(1e-11, 1e-13);
    let traj = simulate(&sys, &x0, &opts).unwrap();
    let s30 = traj.nearest(30.0);
    assert_eq!(s30.t, 30.0);
    let (x, sin, v) = (s30.state.q[0], s30.state.q[2].sin(), norm(&s30.state.v));
    eprintln!(
        "t = 30: x = {x:.4e}, y = {:.5}, sin θ = {sin:.4e}, |v| = {v:.4e}",
        s30.state.q[1]
    );
    assert!(x.abs() < 2e-3, "|x| = {x}");
    assert!(sin.abs() < 1e-3, "|sin θ| = {sin}");
    assert!(v < 1e-4, "|v| = {v}");
    let end = traj.last();
    eprintln!(
        "t = 300: x = {:.4e}, sin θ = {:.4e}, |v| = {:.4e}; max |A v| = {:.3e}, max |A z| = {:.3e}; {:?}",
        end.state.q[0],
        end.state.q[2].sin(),
        norm(&end.state.v),
        traj.max_constraint_residual(),
        traj.max_integral_residual(),
        traj.stats
    );
    assert!(end.state.q[0].abs() < 1e-5, "|x(300)| = {}", end.state.q[0]);
    assert!(critical_defect(&end.state.q) < 1e-5);
    assert!(traj.max_constraint_residual() < 1e-10);
    assert!(traj.max_integral_residual() < 1e-10);
}

#[test]
fn fixed_step_methods_agree_with_the_adaptive_run() {
    let sys = HandUnicycle::default();
    let x0 = unicycle_start(&sys);
    let run = |o: SimOptions| {
        simulate(&sys, &x0, &o.with_at(vec![10.0]))
            .unwrap()
            .last()
            .state
            .clone()
    };
    let a = run(SimOptions::new(10.0).with_tolerances(1e-12, 1e-14));
    for m in [Method::Rk4, Method::Lie4] {
        let b = run(SimOptions::new(10.0).with_method(m).with_dt(2e-3));
        let d: Vec<f64> = a.q.iter().zip(&b.q).map(|(x, y)| x - y).collect();
        assert!(norm(&d) < 1e-8, "{m:?}: {d:?}");
    }
}

/// The paper's closed forms for unit mass and inertia: `v̇ = γ − P_{D*⊥}γ − (∇_v P_{D*⊥}) v`,
/// `ż = P_{D*} dV − (∇_v P_{D*⊥}) z`, on admissible `v`, `z`.
#[test]
fn matches_the_paper_closed_form() {
    let sys = HandUnicycle::default();
    let cases = [
        ([1.0f64, -0.1, 0.6], 0.7, -0.3, 0.2, 0.5),
        ([-0.4, 2.0, 2.5], -1.2, 0.8, -0.9, 0.1),
        ([0.0, 0.3, -1.4], 0.05, 2.0, 0.3, -0.7),
    ];
    for (q, speed, thd, zs, zt) in cases {
        let (s, c) = q[2].sin_cos();
        let v = [speed * c, speed * s, thd];
        let z = [zs * c, zs * s, zt];
        let mut vd = [0.0; 3];
        let mut zd = [0.0; 3];
        sys.rhs(&q, &v, &z, &mut vd, &mut zd).unwrap();
        let perp = [[s * s, -s * c, 0.0], [-s * c, c * c, 0.0], [0.0, 0.0, 0.0]];
        let dp = [
            [2.0 * s * c * thd, (s * s - c * c) * thd, 0.0],
            [(s * s - c * c) * thd, -2.0 * s * c * thd, 0.0],
            [0.0, 0.0, 0.0],
        ];
        let mul = |m: &[[f64; 3]; 3], x: &[f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| (0..3).map(|j| m[i][j] * x[j]).sum())
        };
        let dv = [q[0], q[1], s];
        let pdv: [f64; 3] = std::array::from_fn(|i| dv[i] - mul(&perp, &dv)[i]);
        let gamma: [f64; 3] = std::array::from_fn(|i| -20.0 * pdv[i] - 2.0 * v[i] - 0.5 * z[i]);
        let (pg, dpv, dpz) = (mul(&perp, &gamma), mul(&dp, &v), mul(&dp, &z));
        for i in 0..3 {
            approx::assert_relative_eq!(vd[i], gamma[i] - pg[i] - dpv[i], epsilon = 1e-13);
            approx::assert_relative_eq!(zd[i], pdv[i] - dpz[i], epsilon = 1e-13);
        }
        // And the paper's explicit constraint force γ_λ = −(∇P)v on D (P_{D*⊥}γ = 0 here).
        let gl = [
            -2.0 * thd * v[0] * s * c + thd * v[1] * (c * c - s * s),
            thd * v[0] * (c * c - s * s) + 2.0 * thd * v[1] * s * c,
        ];
        approx::assert_relative_eq!(gl[0], -dpv[0], epsilon = 1e-13);
        approx::assert_relative_eq!(gl[1], -dpv[1], epsilon = 1e-13);
    }
}

#[test]
fn general_mass_and_inertia_keep_the_constraint() {
    let mut sys = HandUnicycle::default();
    sys.set_param("m", 3.0).unwrap();
    sys.set_param("J", 0.4).unwrap();
    let traj = simulate(&sys, &unicycle_start(&sys), &SimOptions::new(30.0)).unwrap();
    assert!(traj.max_constraint_residual() < 1e-9);
    assert!(critical_defect(&traj.last().state.q) < 1e-2);
    assert!(
        sys.set_param("mass", 1.0)
            .unwrap_err()
            .to_string()
            .contains("kp")
    );
}

/// A constant disturbance: PD settles where `k_p P_{D*} dV = P_{D*} d`, off the D-critical set;
/// the integral term drives `P_{D*} dV` to zero.
#[test]
fn integral_action_rejects_a_constant_disturbance() {
    let d = [0.4, -0.2, 0.5];
    let run = |ki: f64| {
        let mut sys = HandUnicycle::new(20.0, 2.0, ki);
        for (i, di) in d.iter().enumerate() {
            sys.set_disturbance(i, *di);
        }
        let traj = simulate(&sys, &unicycle_start(&sys), &SimOptions::new(400.0)).unwrap();
        let end = traj.last().state.clone();
        (critical_defect(&end.q), norm(&end.v), end)
    };
    let (pd, pd_v, pd_end) = run(0.0);
    let (pid, pid_v, pid_end) = run(0.5);
    eprintln!(
        "|P_D* dV| at t = 400: PD {pd:.3e} (|v| {pd_v:.1e}), PID {pid:.3e} (|v| {pid_v:.1e})"
    );
    // PD: sin θ = d_θ / k_p at rest.
    approx::assert_relative_eq!(pd_end.q[2].sin(), 0.5 / 20.0, epsilon = 1e-6);
    assert!(pd > 2e-2, "PD should settle off the D-critical set: {pd}");
    // Slowly (the approach is along the weakly damped direction): 2e-4 at t = 200, 1.4e-6 at 400.
    assert!(pid < 1e-5, "PID should reach the D-critical set: {pid}");
    // There the integral term balances the disturbance: k_i G z = P_{D*} d (θ row: z_θ = d_θ/k_i).
    approx::assert_relative_eq!(pid_end.z[2], 0.5 / 0.5, epsilon = 1e-3);
}

#[test]
fn lyapunov_function_is_monitored_and_decreases() {
    let sys = HandUnicycle::default();
    let c = nhpid_runtime::LyapunovConstants {
        alpha: 0.1,
        beta: 0.01,
        gamma: 1.0,
        sigma: 0.05,
    };
    let traj = simulate(
        &sys,
        &unicycle_start(&sys),
        &SimOptions::new(20.0).with_lyapunov(c),
    )
    .unwrap();
    let w: Vec<f64> = traj.samples.iter().map(|s| s.lyapunov.unwrap()).collect();
    assert!(w[0] > 10.0 * w[w.len() - 1]);
    // W(0) = k_p V(0) at rest with z = 0.
    approx::assert_relative_eq!(w[0], 20.0 * traj.samples[0].morse, epsilon = 1e-12);
}

#[test]
fn state_accessors() {
    let sys = HandUnicycle::default();
    let l = sys.layout();
    let s = unicycle_start(&sys);
    assert_eq!(s.scalar(l, "theta"), Some(0.6));
    assert_eq!(s.scalar(l, "Q"), None);
    assert!(State::zeros(l).with_scalar(l, "nope", 1.0).is_none());
    assert!(State::try_new(l, vec![0.0; 2], vec![0.0; 3], vec![0.0; 3]).is_none());
}

/// General `m`, `J` against the dense KKT system `[[G, aᵀ], [a, 0]]` with `ȧ` by finite
/// differences.
#[test]
fn general_metric_matches_the_dense_kkt_evaluation() {
    use nalgebra::{Matrix4, Vector3, Vector4};
    let mut sys = HandUnicycle::new(20.0, 2.0, 0.5);
    sys.m = 2.5;
    sys.j = 0.3;
    sys.disturbance = [0.2, -0.1, 0.05];
    for (q, speed, thd, zs, zt) in [
        ([0.3f64, -0.8, 1.1], 0.9, -0.4, -0.2, 0.6),
        ([-1.0, 0.5, -2.9], -0.3, 1.7, 0.4, 0.0),
    ] {
        let (s, c) = q[2].sin_cos();
        let v = [speed * c, speed * s, thd];
        let z = [zs * c, zs * s, zt];
        let a_of = |th: f64| Vector3::new(th.sin(), -th.cos(), 0.0);
        let a = a_of(q[2]);
        let a_dot = (a_of(q[2] + 1e-6 * thd) - a_of(q[2] - 1e-6 * thd)) / 2e-6;
        let g = Vector3::new(sys.m, sys.m, sys.j);
        let solve = |f: Vector3<f64>, b: f64| {
            let mut k = Matrix4::zeros();
            for i in 0..3 {
                k[(i, i)] = g[i];
                k[(i, 3)] = a[i];
                k[(3, i)] = a[i];
            }
            let x = k.lu().solve(&Vector4::new(f[0], f[1], f[2], b)).unwrap();
            Vector3::new(x[0], x[1], x[2])
        };
        let dv = Vector3::new(q[0], q[1], s);
        let pdv = g.component_mul(&solve(dv, 0.0));
        let (vv, zz) = (Vector3::from(v), Vector3::from(z));
        let gamma = -pdv * 20.0 - g.component_mul(&vv) * 2.0 - g.component_mul(&zz) * 0.5;
        let v_dot = solve(gamma + Vector3::from(sys.disturbance), -a_dot.dot(&vv));
        let z_dot = solve(pdv, -a_dot.dot(&zz));
        let (mut vd, mut zd) = ([0.0; 3], [0.0; 3]);
        sys.rhs(&q, &v, &z, &mut vd, &mut zd).unwrap();
        for i in 0..3 {
            approx::assert_relative_eq!(vd[i], v_dot[i], epsilon = 1e-8);
            approx::assert_relative_eq!(zd[i], z_dot[i], epsilon = 1e-8);
        }
        let obs = sys.observe(&q, &v, &z).unwrap();
        for i in 0..3 {
            approx::assert_relative_eq!(obs.control[i], gamma[i], epsilon = 1e-12);
        }
    }
}
