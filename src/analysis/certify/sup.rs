//! The suprema `λ` and `μ` over `χ₀` (samples, then Nelder–Mead) and readable states.

use super::super::domain::{Axis, Domain};
use super::super::optimize::maximize;
use super::super::probe::Probe;
use super::CertifyOptions;
use nhpid_runtime::so3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A supremum and where it is attained.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Extremum {
    /// The supremum (the largest value found).
    pub value: f64,
    /// The maximiser (flat configuration).
    pub q: Vec<f64>,
    /// The maximiser, readable (`x = …, theta = …`, rotations as rotation vectors).
    pub at: String,
}

/// A configuration in readable form.
pub fn describe_config(probe: &Probe, q: &[f64]) -> String {
    let mut parts = Vec::new();
    for axis in Domain::default_for(probe.layout()).axes {
        match axis {
            Axis::Rotation { name, slot: c, .. } => {
                let w = so3::log(&so3::from_row_slice(&q[c..c + 9]));
                parts.push(format!(
                    "{name} = rotvec({:.4}, {:.4}, {:.4})",
                    w[0], w[1], w[2]
                ));
            }
            Axis::Scalar { name, slot: c, .. } => parts.push(format!("{name} = {:.6}", q[c])),
            Axis::Velocity { .. } => {}
        }
    }
    parts.join(", ")
}

/// A state `(q, v, z)` in readable form.
pub fn describe_state(probe: &Probe, q: &[f64], v: &[f64], z: &[f64]) -> String {
    let f = |x: &[f64]| {
        x.iter()
            .map(|a| format!("{a:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{}; v = [{}]; z = [{}]",
        describe_config(probe, q),
        f(v),
        f(z)
    )
}

/// The supremum of `f` (salted stream `salt` of the seed) over the configurations of `χ₀`: the
/// best of `samples` deterministic samples, then Nelder–Mead (in frame coordinates
/// `q = q₀·exp(p)`, scalars clamped to the box) from the best `refine` of them.
pub fn sup_of(
    probe: &Probe,
    opts: &CertifyOptions,
    salt: u64,
    f: &dyn Fn(&[f64]) -> f64,
) -> Extremum {
    let layout = probe.layout();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(salt);
    let mut pts: Vec<(Vec<f64>, f64)> = (0..opts.samples.max(1))
        .map(|_| {
            let (q, _, _) = opts.domain.sample(layout, &mut rng);
            let y = f(&q);
            (q, if y.is_finite() { y } else { f64::NEG_INFINITY })
        })
        .collect();
    pts.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut best = pts[0].clone();
    let n = probe.dim();
    for (q0, _) in pts.iter().take(opts.refine) {
        let at = |p: &[f64]| {
            let mut q = probe.moved(q0, p, 1.0);
            opts.domain.clamp(&mut q);
            q
        };
        let g = |p: &[f64]| f(&at(p));
        let (p, y) = maximize(&g, &vec![0.0; n], 0.1, opts.refine_iters);
        if y > best.1 {
            best = (at(&p), y);
        }
    }
    Extremum {
        value: best.1,
        at: describe_config(probe, &best.0),
        q: best.0,
    }
}

/// `λ(q) = |P_D grad V|²/(2V)` (metric norm: `|u|² = u·P_{D*}dV`), `-∞` where `V ≤ 1e-12`.
pub fn lambda_at(probe: &Probe, q: &[f64]) -> f64 {
    let (Ok(v), Ok((u, pdv))) = (probe.morse(q), probe.projected_gradient(q)) else {
        return f64::NEG_INFINITY;
    };
    if v <= 1e-12 {
        return f64::NEG_INFINITY;
    }
    u.iter().zip(&pdv).map(|(a, b)| a * b).sum::<f64>() / (2.0 * v)
}

/// `(largest |eig| of sym B, operator norm of B)` at `q`, `B` in a `G`-orthonormal basis of `D`.
pub fn mu_at(probe: &Probe, q: &[f64]) -> (f64, f64) {
    let Ok(b) = probe.hessian_form(q) else {
        return (f64::NEG_INFINITY, f64::NEG_INFINITY);
    };
    if b.is_empty() {
        return (0.0, 0.0);
    }
    let sym = (&b + b.transpose()) * 0.5;
    let eig = sym
        .symmetric_eigenvalues()
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let op = b.singular_values().iter().fold(0.0f64, |m, x| m.max(*x));
    (eig, op)
}
