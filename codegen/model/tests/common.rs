//! Shared helpers for the model tests.
#![allow(dead_code)]

use nhpid_model::{BlockInputs, BlockKind, Evaluator, Model, ModelOptions, RouteKind};
use nhpid_spec::System;

pub fn spec_path(rel: &str) -> String {
    format!("{}/../../specs/{rel}", env!("CARGO_MANIFEST_DIR"))
}

#[track_caller]
pub fn load_src(src: &str) -> System {
    match nhpid_spec::load(src) {
        Ok(c) => c.system,
        Err(d) => panic!("{}", nhpid_spec::render(&d, "<test>", src)),
    }
}

#[track_caller]
pub fn load(rel: &str) -> System {
    let src = std::fs::read_to_string(spec_path(rel)).expect("spec file");
    load_src(&src)
}

#[track_caller]
pub fn model(sys: &System, route: Option<RouteKind>) -> Model {
    match Model::new(
        sys,
        &ModelOptions {
            route,
            ..Default::default()
        },
    ) {
        Ok(m) => m,
        Err(d) => panic!("{d:?}"),
    }
}

/// Deterministic pseudo-random numbers for tests.
pub struct Lcg(pub u64);

impl Lcg {
    // The generator's next number, not an iterator's next item (it never ends).
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    pub fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

pub fn rotvec(w: [f64; 3]) -> Vec<f64> {
    let r = nhpid_spec::rotvec(w);
    r.iter().flatten().copied().collect()
}

/// A random configuration in the model's layout.
pub fn random_config(m: &Model, rng: &mut Lcg) -> Vec<f64> {
    let mut q = Vec::new();
    for f in &m.system().factors {
        match f.kind {
            nhpid_spec::FactorKind::SO3 => q.extend(rotvec([
                2.0 * rng.next(),
                2.0 * rng.next(),
                2.0 * rng.next(),
            ])),
            // other group kinds sample themselves (rotations in a cube of rotation vectors)
            k if k.config_len() > 1 => q.extend(
                k.desc()
                    .sample(&mut |lo, hi| lo + (hi - lo) * 0.5 * (rng.next() + 1.0)),
            ),
            _ => q.push(2.0 * rng.next()),
        }
    }
    q
}

pub fn defaults(m: &Model) -> (Vec<f64>, Vec<f64>) {
    let p = m
        .system()
        .params
        .iter()
        .map(|p| p.default.to_f64())
        .collect();
    let g = &m.system().gains;
    (p, vec![g.kp.to_f64(), g.kd.to_f64(), g.ki.to_f64()])
}

/// Evaluate a block.
pub fn eval(ev: &Evaluator, kind: BlockKind, inputs: &BlockInputs) -> Vec<f64> {
    let mut ws = ev.workspace();
    let mut out = vec![0.0; ev.output_len(kind).expect("block")];
    ev.eval(kind, inputs, &mut ws, &mut out).expect("eval");
    out
}

/// Project a frame vector onto D with the projections block (`P_D w`).
pub fn project(ev: &Evaluator, q: &[f64], p: &[f64], w: &[f64]) -> Vec<f64> {
    let n = w.len();
    let out = eval(
        ev,
        BlockKind::Projections,
        &BlockInputs {
            config: q,
            params: p,
            ..Default::default()
        },
    );
    (0..n)
        .map(|i| (0..n).map(|j| out[i * n + j] * w[j]).sum())
        .collect()
}

pub fn rel_close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = a.iter().chain(b).fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale)
}

/// Every block both models have gives the same numbers (relative `tol`) at `count` random
/// admissible states (`v`, `z` projected onto D with `b`'s evaluator).
#[track_caller]
pub fn assert_blocks_agree(what: &str, a: &Model, b: &Model, count: usize, tol: f64) {
    let (ea, eb) = (Evaluator::new(a).unwrap(), Evaluator::new(b).unwrap());
    let (p, g) = defaults(a);
    let n = a.dim();
    let mut rng = Lcg(11);
    for _ in 0..count {
        let q = random_config(a, &mut rng);
        let v = project(&eb, &q, &p, &rng.vec(n));
        let z = project(&eb, &q, &p, &rng.vec(n));
        let d = rng.vec(n);
        let gam = rng.vec(n);
        let l = [0.1, 0.2, 0.3, 0.4];
        let u = rng.vec(a.syms().actuators.len());
        let t = [4.0 * rng.vec(1)[0]];
        let inputs = BlockInputs {
            config: &q,
            velocity: &v,
            integral: &z,
            params: &p,
            gains: &g,
            disturbance: &d,
            covector: &gam,
            lyapunov: &l,
            sample_period: &[0.01],
            actuators: &u,
            time: &t,
        };
        for kind in BlockKind::ALL {
            if !ea.has_block(kind) || !eb.has_block(kind) {
                continue;
            }
            let (x, y) = (eval(&ea, kind, &inputs), eval(&eb, kind, &inputs));
            assert!(rel_close(&x, &y, tol), "{what} {kind:?}: {x:?} vs {y:?}");
        }
    }
}

/// A degenerate metric (so every KKT system is solved numerically) with a constraint, `ds`,
/// that the reduced route eliminates.
pub const SLIDER: &str = "system Slider {\n    space x: R, y: R, theta: S1, s: R;\n    metric diag(1, 1, 1, 0);\n    constraint sin(theta) * dx - cos(theta) * dy;\n    constraint ds + x * dx + y * dy + theta * dtheta;\n    morse 0.5 * (x^2 + y^2) + (1 - cos(theta)) + 0.5 * s^2;\n    gains kp = 20, kd = 2, ki = 0.5;\n}\n";
