//! The Christoffel symbols of left-invariant metrics on SE(2) and SE(3), which the model derives
//! from the structure constants alone, against the Euler–Poincaré equations written out by hand:
//! with `μ = G ξ`, `G ξ̇ = ad*_ξ μ`, so `Γ(ξ, ξ) = −ad*_ξ μ`:
//! on SE(2), `ad*_(vx, vy, w) μ = (μ_y w, −μ_x w, μ_x vy − μ_y vx)`; on SE(3) (Kirchhoff),
//! `ad*_(ω, v) (π, P) = (π × ω + P × v, P × ω)`. Full (non-diagonal) constant metrics, random
//! configurations and velocities.

mod common;
use common::*;
use nhpid_model::{BlockInputs, BlockKind, Evaluator};

/// A symmetric positive definite `n × n` matrix as spec text, and its entries.
fn metric(n: usize, rng: &mut Lcg) -> (String, Vec<f64>) {
    // G = Lᵀ L + n I with L's entries on a 1/8 grid, so the spec's decimals are exact
    let l: Vec<f64> = (0..n * n)
        .map(|_| (rng.next() * 8.0).round() / 8.0)
        .collect();
    let g: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            (0..n).map(|r| l[r * n + i] * l[r * n + j]).sum::<f64>()
                + if i == j { n as f64 } else { 0.0 }
        })
        .collect();
    let rows: Vec<String> = (0..n)
        .map(|i| {
            let r: Vec<String> = (0..n).map(|j| format!("{}", g[i * n + j])).collect();
            format!("[{}]", r.join(", "))
        })
        .collect();
    (format!("[{}]", rows.join(", ")), g)
}

fn coriolis(spec: &str, rng: &mut Lcg, v: &[f64]) -> Vec<f64> {
    let sys = load_src(spec);
    let m = model(&sys, None);
    let ev = Evaluator::new(&m).unwrap();
    let q = random_config(&m, rng);
    eval(
        &ev,
        BlockKind::Coriolis,
        &BlockInputs {
            config: &q,
            velocity: v,
            ..Default::default()
        },
    )
}

fn mul(g: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| (0..n).map(|j| g[i * n + j] * x[j]).sum())
        .collect()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[test]
fn se2_christoffel_symbols_are_euler_poincare() {
    let mut rng = Lcg(21);
    for _ in 0..5 {
        let (text, g) = metric(3, &mut rng);
        let spec = format!(
            "system S {{ space P: SE2(vx, vy, w); metric {text}; morse 0.5*(P[0,2]^2 + P[1,2]^2) + (1 - P[0,0]); gains kp = 1, kd = 1, ki = 0; }}"
        );
        for _ in 0..4 {
            let xi = rng.vec(3);
            let mu = mul(&g, &xi);
            let want = [
                -mu[1] * xi[2],
                mu[0] * xi[2],
                -(mu[0] * xi[1] - mu[1] * xi[0]),
            ];
            let got = coriolis(&spec, &mut rng, &xi);
            assert!(
                rel_close(&got, &want, 1e-12),
                "Γ(ξ,ξ) = {got:?}, −ad* μ = {want:?}"
            );
        }
    }
}

#[test]
fn se3_christoffel_symbols_are_kirchhoffs_equations() {
    let mut rng = Lcg(22);
    for _ in 0..3 {
        let (text, g) = metric(6, &mut rng);
        let spec = format!(
            "system S {{ space P: SE3(w0, w1, w2, v0, v1, v2); metric {text}; morse 0.5*(P[0,3]^2 + P[1,3]^2 + P[2,3]^2) + (3 - P[0,0] - P[1,1] - P[2,2]); gains kp = 1, kd = 1, ki = 0; }}"
        );
        for _ in 0..3 {
            let xi = rng.vec(6);
            let mu = mul(&g, &xi);
            let (w, v) = ([xi[0], xi[1], xi[2]], [xi[3], xi[4], xi[5]]);
            let (pi, p) = ([mu[0], mu[1], mu[2]], [mu[3], mu[4], mu[5]]);
            let (a, b, c) = (cross(w, pi), cross(v, p), cross(w, p));
            let want = [a[0] + b[0], a[1] + b[1], a[2] + b[2], c[0], c[1], c[2]];
            let got = coriolis(&spec, &mut rng, &xi);
            assert!(
                rel_close(&got, &want, 1e-12),
                "Γ(ξ,ξ) = {got:?}, Kirchhoff {want:?}"
            );
        }
    }
}
