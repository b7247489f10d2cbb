//! The actuation map and the sampled-data controller step: `u` reproduces `P_{D*} γ` exactly
//! when the inputs span `D*` (minimum `|u|` when they are redundant), the least-squares property
//! when they do not, the under-actuation check, and `z_next ∈ D` to first order.

mod common;

use common::{Lcg, load, load_src, model};
use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model, ModelOptions, RouteKind};

const DIFFDRIVE: &str = include_str!("../../../specs/diffdrive.nhpid");

/// The diff-drive spec with its `input` items replaced by `inputs` (and extra items appended).
fn diffdrive_with(inputs: &str, extra: &str) -> String {
    let start = DIFFDRIVE.find("    input tau_r").expect("inputs");
    let end = DIFFDRIVE.find("    morse").expect("morse");
    format!(
        "{}{inputs}{extra}{}",
        &DIFFDRIVE[..start],
        &DIFFDRIVE[end..]
    )
}

struct Eval {
    ev: Evaluator,
    params: Vec<f64>,
    gains: Vec<f64>,
    n: usize,
}

impl Eval {
    fn new(m: &Model) -> Eval {
        Eval {
            ev: Evaluator::new(m).expect("tapes"),
            params: m
                .system()
                .params
                .iter()
                .map(|p| p.default.to_f64())
                .collect(),
            gains: vec![20.0, 2.0, 0.5],
            n: m.dim(),
        }
    }

    fn run(&self, kind: BlockKind, inp: BlockInputs) -> Vec<f64> {
        let mut ws = self.ev.workspace();
        let mut out = vec![0.0; self.ev.output_len(kind).expect("block")];
        let zero = vec![0.0; self.n];
        let inp = BlockInputs {
            params: &self.params,
            gains: &self.gains,
            disturbance: &zero,
            ..inp
        };
        self.ev.eval(kind, &inp, &mut ws, &mut out).expect("eval");
        out
    }

    /// `P_{D*}` at `q`, row-major.
    fn p_dstar(&self, q: &[f64]) -> Vec<f64> {
        let n = self.n;
        let p = self.run(
            BlockKind::Projections,
            BlockInputs {
                config: q,
                ..Default::default()
            },
        );
        p[n * n..2 * n * n].to_vec()
    }

    fn mul(&self, p: &[f64], x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| (0..self.n).map(|j| p[i * self.n + j] * x[j]).sum())
            .collect()
    }
}

/// The inputs' covectors `Σ u_i b_i` at `q`, read off the plant block: with `γ = 0` and
/// `v = 0` the plant's `G v̇` is `P_{D*}(Σ u_i b_i)`... which is what the map must match, so the
/// tests compute `Σ u_i b_i` independently from the spec's formulas instead.
fn diffdrive_force(q: &[f64], u: &[f64], extra_push: bool) -> Vec<f64> {
    let (r, b) = (0.1, 0.2);
    let (s, c) = q[2].sin_cos();
    let fwd = (u[0] + u[1]) / r + if extra_push { u[2] } else { 0.0 };
    vec![c * fwd, s * fwd, b * (u[0] - u[1]) / r]
}

#[track_caller]
fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= tol * scale, "{what}: {got:?} vs {want:?}");
    }
}

#[test]
fn wheel_torques_reproduce_the_projected_force_on_every_route() {
    let sys = load("diffdrive.nhpid");
    for route in [RouteKind::CLOSED, RouteKind::KKT] {
        let m = model(&sys, Some(route));
        assert!(m.warnings().is_empty(), "{:?}", m.warnings());
        let e = Eval::new(&m);
        let mut rng = Lcg(7);
        for _ in 0..200 {
            let q = [2.0 * rng.next(), 2.0 * rng.next(), 3.0 * rng.next()];
            let gamma = rng.vec(3);
            let u = e.run(
                BlockKind::Actuation,
                BlockInputs {
                    config: &q,
                    covector: &gamma,
                    ..Default::default()
                },
            );
            let p = e.p_dstar(&q);
            let got = e.mul(&p, &diffdrive_force(&q, &u, false));
            close("P_D*(Bᵀu) = P_D* γ", &got, &e.mul(&p, &gamma), 1e-12);
        }
    }
}

#[test]
fn redundant_inputs_give_the_minimum_norm_torques() {
    let src = diffdrive_with(
        "    input tau_r = (cos(theta)*dx + sin(theta)*dy + b*dtheta) / r;\n    input tau_l = (cos(theta)*dx + sin(theta)*dy - b*dtheta) / r;\n    input push = cos(theta)*dx + sin(theta)*dy;\n",
        "",
    );
    let m = model(&load_src(&src), None);
    let e = Eval::new(&m);
    let mut rng = Lcg(11);
    for _ in 0..100 {
        let q = [rng.next(), rng.next(), 3.0 * rng.next()];
        let gamma = rng.vec(3);
        let u = e.run(
            BlockKind::Actuation,
            BlockInputs {
                config: &q,
                covector: &gamma,
                ..Default::default()
            },
        );
        let p = e.p_dstar(&q);
        let got = e.mul(&p, &diffdrive_force(&q, &u, true));
        close("exact", &got, &e.mul(&p, &gamma), 1e-12);
        // The map's kernel on D is (1, 1, −2/r): the minimum-norm u is orthogonal to it.
        let kernel = [1.0, 1.0, -2.0 / 0.1];
        let dot: f64 = u.iter().zip(kernel).map(|(a, b)| a * b).sum();
        let scale = u.iter().map(|x| x.abs()).fold(1.0, f64::max);
        assert!(dot.abs() < 1e-10 * scale * 20.0, "u = {u:?} not minimal");
    }
}

#[test]
fn under_actuation_is_an_error_that_shows_the_span_and_the_unreached_direction() {
    let src = diffdrive_with(
        "    input tau_r = (cos(theta)*dx + sin(theta)*dy + b*dtheta) / r;\n",
        "",
    );
    let sys = load_src(&src);
    let err = Model::new(&sys, &ModelOptions::default())
        .err()
        .expect("under-actuated");
    let text = nhpid_spec::render(&err, "one_wheel.nhpid", &src);
    assert!(text.contains("error[E0930]"), "{text}");
    assert!(
        text.contains("span a 1-dimensional subspace of the 2-dimensional D*"),
        "{text}"
    );
    assert!(text.contains("no input reaches the direction"), "{text}");
    assert!(text.contains("option actuation = partial"), "{text}");
    assert!(text.contains("one_wheel.nhpid:10:19"), "{text}");
}

#[test]
fn partial_actuation_warns_and_maps_by_least_squares_in_the_metric_norm() {
    let src = diffdrive_with(
        "    input tau_r = (cos(theta)*dx + sin(theta)*dy + b*dtheta) / r;\n",
        "    option actuation = partial;\n",
    );
    let sys = load_src(&src);
    let m = model(&sys, None);
    let text = nhpid_spec::render(m.warnings(), "one_wheel.nhpid", &src);
    assert!(text.contains("warning[W0931]"), "{text}");
    assert!(text.contains("paper's theorem does not cover"), "{text}");
    let e = Eval::new(&m);
    let mut rng = Lcg(5);
    for _ in 0..100 {
        let q = [rng.next(), rng.next(), 3.0 * rng.next()];
        let gamma = rng.vec(3);
        let u = e.run(
            BlockKind::Actuation,
            BlockInputs {
                config: &q,
                covector: &gamma,
                ..Default::default()
            },
        );
        // Normal equations: the residual force, mapped to a velocity change by the KKT primal
        // map U, is G-orthogonal to what the input can produce: b·U(Bᵀu − γ) = 0. With G = I
        // here U = P_D (Euclidean projector onto D), so test b·P_D(Bᵀu − γ) = 0.
        let f = diffdrive_force(&q, &[u[0], 0.0], false);
        let res: Vec<f64> = f.iter().zip(&gamma).map(|(a, b)| a - b).collect();
        let pd = e.p_dstar(&q); // G = I: P_D = P_D*ᵀ = P_D* (symmetric)
        let ur = e.mul(&pd, &res);
        let b1 = diffdrive_force(&q, &[1.0, 0.0], false);
        let dot: f64 = b1.iter().zip(&ur).map(|(a, b)| a * b).sum();
        assert!(dot.abs() < 1e-10 * (1.0 + u[0].abs()), "b·U r = {dot}");
    }
}

#[test]
fn dependent_inputs_under_partial_actuation_are_refused() {
    let src = diffdrive_with(
        "    input tau_r = (cos(theta)*dx + sin(theta)*dy) / r;\n    input twice = 2 * (cos(theta)*dx + sin(theta)*dy) / r;\n",
        "    option actuation = partial;\n",
    );
    let err = Model::new(&load_src(&src), &ModelOptions::default())
        .err()
        .expect("dependent");
    let text = nhpid_spec::render(&err, "dep.nhpid", &src);
    assert!(text.contains("not unique"), "{text}");
}

#[test]
fn the_controller_step_projects_z_and_keeps_z_next_in_d_to_first_order() {
    let sys = load("unicycle.nhpid");
    for route in [RouteKind::CLOSED, RouteKind::KKT] {
        let m = model(&sys, Some(route));
        let e = Eval::new(&m);
        let mut rng = Lcg(3);
        for _ in 0..50 {
            let q = [rng.next(), rng.next(), 3.0 * rng.next()];
            let p = e.p_dstar(&q);
            // Admissible v (G = I: P_D = P_D*), an arbitrary z (off D, as after a step).
            let v = e.mul(&p, &rng.vec(3));
            let z = rng.vec(3);
            let zp = e.mul(&p, &z);
            let step = |h: f64| {
                e.run(
                    BlockKind::ControllerStep,
                    BlockInputs {
                        config: &q,
                        velocity: &v,
                        integral: &z,
                        sample_period: &[h],
                        ..Default::default()
                    },
                )
            };
            // γ is the PID law at the projected z.
            let pid = e.run(
                BlockKind::Pid,
                BlockInputs {
                    config: &q,
                    velocity: &v,
                    integral: &zp,
                    ..Default::default()
                },
            );
            let out = step(0.01);
            close("γ = PID(q, v, P_D z)", &out[..3], &pid, 1e-12);
            // z_next is in D(q + h v) up to O(h²): A(q_next) z_next shrinks 4× when h halves.
            let residual = |h: f64| {
                let zn = &step(h)[3..6];
                let th = q[2] + h * v[2];
                (th.sin() * zn[0] - th.cos() * zn[1]).abs()
            };
            let (r1, r2) = (residual(1e-2), residual(5e-3));
            if r1 > 1e-12 {
                let ratio = r1 / r2;
                assert!(
                    (3.0..5.0).contains(&ratio),
                    "order: {r1:e} / {r2:e} = {ratio}"
                );
            }
            // h = 0: z_next is the projection itself, exactly in D(q).
            close("z_next(h = 0) = P_D z", &step(0.0)[3..6], &zp, 1e-12);
        }
    }
}

/// A system whose constraint matrix is far from unit scale in places (round-off in `AᵀA`'s null
/// eigenvalues above an absolute tolerance) used to find `D = {0}` and panic in the eigen
/// decomposition of an empty matrix; `D` has the dimension `n − m` the rank check established.
#[test]
fn the_actuation_check_finds_d_whatever_the_round_off() {
    let src = "system Chain {
    space x: R, y: R, a: S1, b: S1;
    param l = 0.7, m = 1.3, J = 0.2;
    let px = x + l * cos(a);
    let py = y + l * sin(a);
    let qx = px + l * cos(b) * (1 + 0.1 * sin(a));
    let qy = py + l * sin(b);
    kinetic 0.5 * m * (dot(px)^2 + dot(py)^2) + 0.5 * J * db^2 + 0.5 * m * (dot(qx)^2 + dot(qy)^2) + 0.5 * dx^2 + 0.1 * da^2;
    constraint dot(qx) * sin(b) - dot(qy) * cos(b);
    constraint dy - 0.5 * dot(px);
    input u2 = da;
    input u3 = db;
    morse 0.5 * (x^2 + y^2) + (1 - cos(a)) + (1 - cos(b));
    gains kp = 4, kd = 2, ki = 0.3;
}";
    let sys = nhpid_spec::load(src).unwrap().system;
    match nhpid_model::Model::new(&sys, &Default::default()) {
        Ok(m) => assert_eq!(m.dim(), 4),
        Err(d) => panic!("{d:?}"),
    }
}
