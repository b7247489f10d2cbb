//! No expression swell: derivative DAGs stay linear in the size of what they differentiate.

mod common;

use common::trailer::trailer;
use nhpid_sym::{Ctx, Id, Program, SymbolKind};

#[test]
fn derivative_of_a_product_of_50_factors_is_linear() {
    let n = 50;
    let mut cx = Ctx::new();
    let t = cx.symbol("t", SymbolKind::Coordinate);
    // f_i = t + i: distinct factors that all depend on t.
    let factors: Vec<Id> = (1..=n)
        .map(|i| {
            let c = cx.int(i);
            cx.add2(t, c)
        })
        .collect();
    let p = cx.mul(&factors);
    let d = cx.diff(p, t);
    let before = cx.dag_size(&[p]);
    let after = cx.dag_size(&[p, d]);
    // The product has n factors, n constants, t and the product: 2n + 2 nodes. Its derivative
    // adds exactly one new product per factor (Π_{j≠i} f_j, sharing all the f_j) and one sum:
    // n + 1 nodes. Anything superlinear (nested products, expanded sums) would break this.
    assert_eq!(before, 2 * n as usize + 2);
    assert!(after <= before + n as usize + 1, "{after} nodes");
    // Second derivative: n(n-1)/2 pair products are unavoidable in this representation, so
    // bound it by that (and not by anything exponential).
    let d2 = cx.diff(d, t);
    let nn = n as usize;
    assert!(cx.dag_size(&[d2]) <= nn * (nn - 1) / 2 + nn + 2 * nn + 2);
}

fn hessian_size(n: usize) -> (usize, usize, Vec<Id>, Ctx) {
    let mut cx = Ctx::new();
    let tr = trailer(&mut cx, n);
    let angles = [tr.coords[2], tr.coords[1 + n.div_ceil(2)], tr.coords[n + 1]];
    let mut h = Vec::new();
    for &a in &angles {
        let da = cx.diff(tr.energy, a);
        for &b in &angles {
            h.push(cx.diff(da, b));
        }
    }
    let t_size = cx.dag_size(&[tr.energy]);
    (t_size, cx.dag_size(&h), h, cx)
}

#[test]
fn n_trailer_hessian_stays_linear() {
    let (t12, h12, h, mut cx) = hessian_size(12);
    let (_, h6, _, _) = hessian_size(6);
    // T has O(N) distinct nodes (p_i are flat sums of N+2 terms, ṗ_i share the per-angle
    // terms d·sin th_j·dth_j). Each Hessian entry ∂²T/∂th_a∂th_b is a sum over the i ≥ max(a,b)
    // trailers of a fixed number of products of shared nodes, so the 3×3 Hessian is at most a
    // constant times N nodes. Measured at N = 12: T = 180 nodes (15 N), H = 215 (18 N, H at
    // N = 6: 130); the bounds leave about 2× headroom, and doubling N must not more than (a bit
    // over) double the size.
    assert!(t12 <= 30 * 12, "T: {t12} nodes");
    assert!(h12 <= 36 * 12, "H: {h12} nodes");
    assert!(
        h12 as f64 <= 2.5 * h6 as f64,
        "H grows superlinearly: {h6} -> {h12}"
    );
    // Symmetry of the Hessian is exact after simplification.
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let diff = cx.sub(h[3 * i + j], h[3 * j + i]);
        assert!(cx.is_zero(diff));
    }
    // Simplified entries schedule into a program; it is small too.
    let all = cx.add(&h);
    let syms = cx.symbols_in(all);
    let s: Vec<Id> = h.iter().map(|&e| cx.simplify(e)).collect();
    let p = Program::new(&cx, &syms, &s).unwrap();
    assert!(p.temps.len() < 2000, "{} temps", p.temps.len());
}
