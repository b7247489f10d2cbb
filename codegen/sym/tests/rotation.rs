//! Directional derivatives on rotation entries agree with finite differences along
//! `Q·exp(t·hat(e_a))`.
#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

use nhpid_sym::{Ctx, Id, SymbolKind};
use proptest::prelude::*;

type M3 = [[f64; 3]; 3];

fn hat(w: [f64; 3]) -> M3 {
    [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
}

fn matmul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// Rodrigues: exp(hat(w)) = I + sin|w|/|w| hat(w) + (1 − cos|w|)/|w|² hat(w)².
fn rodrigues(w: [f64; 3]) -> M3 {
    let th = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    let k = hat(w);
    let k2 = matmul(&k, &k);
    let (a, b) = if th < 1e-12 {
        (1.0, 0.5)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / (th * th))
    };
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = f64::from(u8::from(i == j)) + a * k[i][j] + b * k2[i][j];
        }
    }
    r
}

struct Setup {
    cx: Ctx,
    q: [[Id; 3]; 3],
    exprs: Vec<Id>,
}

fn setup() -> Setup {
    let mut cx = Ctx::new();
    let q: [[Id; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| cx.symbol(&format!("q{i}{j}"), SymbolKind::RotationEntry))
    });
    let x = cx.symbol("x", SymbolKind::Coordinate);
    let tr = cx.add(&[q[0][0], q[1][1], q[2][2]]);
    let a = cx.mul(&[q[0][1], q[1][2], q[2][0]]);
    let s = cx.sin(q[2][1]);
    let sx = cx.mul2(s, x);
    let e2 = cx.add(&[a, sx]);
    let sq = cx.powi(q[0][2], 2);
    let den = cx.add2(sq, x);
    let e3 = cx.div(q[1][0], den);
    Setup {
        cx,
        q,
        exprs: vec![tr, e2, e3],
    }
}

fn eval_at(s: &Setup, e: Id, q: &M3, x: f64) -> f64 {
    s.cx.eval(e, &|id| {
        for i in 0..3 {
            for j in 0..3 {
                if s.q[i][j] == id {
                    return q[i][j];
                }
            }
        }
        x
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn directional_on_rotation_entries_matches_flow(
        w in prop::array::uniform3(-2.0f64..2.0),
        axis in 0usize..3,
        x in 0.5f64..2.0,
    ) {
        let mut s = setup();
        let mut e_a = [0.0; 3];
        e_a[axis] = 1.0;
        let h_a = hat(e_a);
        // Field Q[i,j] ↦ (Q·hat(e_a))[i,j] = Σ_k Q[i,k] hat(e_a)[k,j], as expressions.
        let mut field = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                let mut terms = Vec::new();
                for k in 0..3 {
                    let c = h_a[k][j] as i64;
                    if c != 0 {
                        let ck = s.cx.int(c);
                        terms.push(s.cx.mul2(ck, s.q[i][k]));
                    }
                }
                let comp = s.cx.add(&terms);
                field.push((s.q[i][j], comp));
            }
        }
        let q0 = rodrigues(w);
        let h = 1e-5;
        let qp = matmul(&q0, &rodrigues([e_a[0] * h, e_a[1] * h, e_a[2] * h]));
        let qm = matmul(&q0, &rodrigues([-e_a[0] * h, -e_a[1] * h, -e_a[2] * h]));
        for k in 0..s.exprs.len() {
            let e = s.exprs[k];
            let d = s.cx.directional(e, &field);
            let fd = (eval_at(&s, e, &qp, x) - eval_at(&s, e, &qm, x)) / (2.0 * h);
            let dv = eval_at(&s, d, &q0, x);
            prop_assert!((fd - dv).abs() <= 1e-6 * (1.0 + dv.abs()), "expr {k}: fd {fd} vs {dv}");
        }
    }
}
