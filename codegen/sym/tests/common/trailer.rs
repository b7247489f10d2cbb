//! The N-trailer kinetic energy, built the way the geometry layer will build it.
#![allow(dead_code)]

use nhpid_sym::{Ctx, Id, SymbolKind};

/// Symbols and kinetic energy of the N-trailer.
pub struct Trailer {
    /// `x, y, th1..thN`.
    pub coords: Vec<Id>,
    /// `vx, vy, dth1..dthN`, matching `coords`.
    pub vels: Vec<Id>,
    /// `T = Σ_i ½ m |ṗ_i|² + Σ_i ½ J dth_i²`.
    pub energy: Id,
}

/// `p0 = (x, y)`, `p_i = p_{i-1} − d (cos th_i, sin th_i)`, `ṗ_i` by `directional` along the
/// coordinate field with the velocity symbols.
pub fn trailer(cx: &mut Ctx, n: usize) -> Trailer {
    let x = cx.symbol("x", SymbolKind::Coordinate);
    let y = cx.symbol("y", SymbolKind::Coordinate);
    let vx = cx.symbol("vx", SymbolKind::Velocity);
    let vy = cx.symbol("vy", SymbolKind::Velocity);
    let m = cx.symbol("m", SymbolKind::Parameter);
    let d = cx.symbol("d", SymbolKind::Parameter);
    let j = cx.symbol("J", SymbolKind::Parameter);
    let mut coords = vec![x, y];
    let mut vels = vec![vx, vy];
    for i in 1..=n {
        coords.push(cx.symbol(&format!("th{i}"), SymbolKind::Angle));
        vels.push(cx.symbol(&format!("dth{i}"), SymbolKind::Velocity));
    }
    let field: Vec<(Id, Id)> = coords.iter().copied().zip(vels.iter().copied()).collect();
    let half = cx.num(nhpid_sym::Rational::new(1, 2).unwrap());
    let (mut px, mut py) = (x, y);
    let mut terms = Vec::new();
    for i in 0..=n {
        if i > 0 {
            let th = coords[i + 1];
            let c = cx.cos(th);
            let s = cx.sin(th);
            let dc = cx.mul2(d, c);
            let ds = cx.mul2(d, s);
            px = cx.sub(px, dc);
            py = cx.sub(py, ds);
            let w2 = cx.powi(vels[i + 1], 2);
            terms.push(cx.mul(&[half, j, w2]));
        }
        let vxi = cx.directional(px, &field);
        let vyi = cx.directional(py, &field);
        let sx = cx.powi(vxi, 2);
        let sy = cx.powi(vyi, 2);
        let sq = cx.add2(sx, sy);
        terms.push(cx.mul(&[half, m, sq]));
    }
    let energy = cx.add(&terms);
    Trailer {
        coords,
        vels,
        energy,
    }
}
