//! The frame `X_a` of the configuration space, as the action of each vector field on the symbols.
//!
//! One table entry per factor kind: a scalar coordinate `s` has `X(s) = 1`; a rotation `Q` has the
//! body frame `X_a(Q) = Q·hat(e_a)` with structure constants `[X_a, X_b] = Σ_l ε_abl X_l`.
//! A new factor (`SO2`, `SE2`, ...) adds its symbols, its field action and its constants here.

use crate::matrix::Mat;
use crate::symbols::{FactorSymbols, StateSymbols};
use nhpid_sym::{Ctx, Id};

/// The frame: for each frame index `a`, the pairs `(symbol, X_a(symbol))` with a non-zero action,
/// and the structure constants `c^l_ab` (sparse).
#[derive(Clone, Debug)]
pub struct Frame {
    fields: Vec<Vec<(Id, Id)>>,
    /// `(a, b, l, c^l_ab)`, for `a < b` only (antisymmetric).
    structure: Vec<(usize, usize, usize, i64)>,
}

/// `hat(e_a)` as a 3×3 integer matrix (0-based): `hat(w) = [[0,-w2,w1],[w2,0,-w0],[-w1,w0,0]]`.
pub fn hat_unit(a: usize) -> [[i64; 3]; 3] {
    let mut w = [0i64; 3];
    w[a] = 1;
    [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
}

impl Frame {
    /// The frame of the factors of `syms`: `X(s) = 1` for a scalar coordinate, the body frame
    /// `X_a(Q) = Q·hat(e_a)` for a rotation.
    ///
    /// ```
    /// let src = "system S { space x: R, theta: S1; metric diag(1, 1); morse 1 - cos(theta); gains kp = 1, kd = 1, ki = 0; }";
    /// let sys = nhpid_spec::load(src).unwrap().system;
    /// let mut cx = nhpid_sym::Ctx::new();
    /// let syms = nhpid_model::StateSymbols::new(&mut cx, &sys);
    /// let frame = nhpid_model::Frame::new(&mut cx, &syms);
    /// assert_eq!(frame.dim(), 2);
    /// let c = cx.cos(syms.config[1]);
    /// let d = frame.derivative(&mut cx, c, 1); // X_theta(cos θ) = −sin θ
    /// let minus_sin = { let s = cx.sin(syms.config[1]); cx.neg(s) };
    /// assert_eq!(cx.simplify(d), cx.simplify(minus_sin));
    /// assert_eq!(frame.derivative(&mut cx, c, 0), cx.zero());
    /// ```
    pub fn new(ctx: &mut Ctx, syms: &StateSymbols) -> Self {
        let mut fields = Vec::new();
        let mut structure = Vec::new();
        for f in &syms.factors {
            match f {
                FactorSymbols::Scalar(s) => {
                    let one = ctx.one();
                    fields.push(vec![(*s, one)]);
                }
                FactorSymbols::Rotation(q) => {
                    let base = fields.len();
                    for a in 0..3 {
                        let h = hat_unit(a);
                        let mut field = Vec::new();
                        for i in 0..3 {
                            for j in 0..3 {
                                // (Q·hat(e_a))[i][j] = Σ_l Q[i][l]·hat[l][j]
                                let terms: Vec<Id> = (0..3)
                                    .filter(|&l| h[l][j] != 0)
                                    .map(|l| {
                                        let c = ctx.int(h[l][j]);
                                        ctx.mul2(c, q[3 * i + l])
                                    })
                                    .collect();
                                if !terms.is_empty() {
                                    let e = ctx.add(&terms);
                                    field.push((q[3 * i + j], e));
                                }
                            }
                        }
                        fields.push(field);
                    }
                    // [X_a, X_b] = X_{e_a × e_b}: c^l_ab = ε_abl.
                    structure.push((base, base + 1, base + 2, 1));
                    structure.push((base + 1, base + 2, base, 1));
                    structure.push((base, base + 2, base + 1, -1));
                }
            }
        }
        Frame { fields, structure }
    }

    /// The frame dimension `n` (the number of fields).
    pub fn dim(&self) -> usize {
        self.fields.len()
    }

    /// `X_a(e)`.
    pub fn derivative(&self, ctx: &mut Ctx, e: Id, a: usize) -> Id {
        ctx.directional(e, &self.fields[a])
    }

    /// `Σ_a w_a X_a(e)`: the derivative of `e` along the frame vector with components `w`
    /// (for `w = v`, the time derivative along the motion).
    pub fn along(&self, ctx: &mut Ctx, e: Id, w: &[Id]) -> Id {
        let field = self.field_of(ctx, w);
        ctx.directional(e, &field)
    }

    /// [`Self::along`] for every entry of a matrix, building the field once.
    pub fn along_matrix(&self, ctx: &mut Ctx, m: &Mat, w: &[Id]) -> Mat {
        let field = self.field_of(ctx, w);
        m.map(|e| ctx.directional(e, &field))
    }

    /// The action of `Σ_a w_a X_a` on each symbol, merged per symbol (zero components skipped).
    pub fn field_of(&self, ctx: &mut Ctx, w: &[Id]) -> Vec<(Id, Id)> {
        let mut merged: Vec<(Id, Vec<Id>)> = Vec::new();
        for (a, field) in self.fields.iter().enumerate() {
            if ctx.as_rational(w[a]).is_some_and(|r| r.is_zero()) {
                continue;
            }
            for &(s, xs) in field {
                let t = ctx.mul2(w[a], xs);
                match merged.iter_mut().find(|(m, _)| *m == s) {
                    Some((_, ts)) => ts.push(t),
                    None => merged.push((s, vec![t])),
                }
            }
        }
        merged
            .into_iter()
            .map(|(s, ts)| (s, ctx.add(&ts)))
            .collect()
    }

    /// Structure constant `c^l_ab`.
    pub fn structure_constant(&self, a: usize, b: usize, l: usize) -> i64 {
        for &(i, j, k, c) in &self.structure {
            if k == l {
                if (i, j) == (a, b) {
                    return c;
                }
                if (i, j) == (b, a) {
                    return -c;
                }
            }
        }
        0
    }

    /// `c(v, w)^l = Σ_ab c^l_ab v_a w_b` (the Lie bracket of frame vectors).
    pub fn bracket(&self, ctx: &mut Ctx, v: &[Id], w: &[Id]) -> Vec<Id> {
        let n = self.dim();
        let mut out = vec![Vec::new(); n];
        for &(a, b, l, c) in &self.structure {
            let k = ctx.int(c);
            let t1 = ctx.mul(&[k, v[a], w[b]]);
            let mk = ctx.int(-c);
            let t2 = ctx.mul(&[mk, v[b], w[a]]);
            out[l].push(t1);
            out[l].push(t2);
        }
        out.into_iter().map(|ts| ctx.add(&ts)).collect()
    }

    /// Whether the frame has any non-zero structure constants (a non-abelian factor).
    pub fn is_abelian(&self) -> bool {
        self.structure.is_empty()
    }
}
