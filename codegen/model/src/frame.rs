//! The frame `X_a` of the configuration space, as the action of each vector field on the symbols.
//!
//! Built from each factor kind's description ([`nhpid_spec::factors::KindDesc`]): the action of
//! each left-invariant field on the kind's slots, and its structure constants (a scalar coordinate
//! `s` has `X(s) = 1`; a rotation `Q` has `X_a(Q) = Q·hat(e_a)` and `[X_a, X_b] = Σ_l ε_abl X_l`).
//! Nothing here depends on the kind.

use crate::matrix::Mat;
use crate::symbols::StateSymbols;
use nhpid_spec::factors::{Atom, Term};
use nhpid_sym::{Ctx, Id};

/// The frame: for each frame index `a`, the pairs `(symbol, X_a(symbol))` with a non-zero action,
/// and the structure constants `c^l_ab` (sparse).
#[derive(Clone, Debug)]
pub struct Frame {
    fields: Vec<Vec<(Id, Id)>>,
    /// `(a, b, l, c^l_ab)`, for `a < b` only (antisymmetric).
    structure: Vec<(usize, usize, usize, i64)>,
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
            let desc = f.kind.desc();
            let base = fields.len();
            for a in 0..f.kind.frame_dim() {
                let field = desc
                    .field(a)
                    .into_iter()
                    .map(|(k, terms)| {
                        let ts: Vec<Id> = terms
                            .iter()
                            .map(|t| field_term(ctx, *t, &f.slots))
                            .collect();
                        // a lone constant is the action itself (`X(s) = 1`); sums are canonical
                        let e = match (terms.as_slice(), ts.as_slice()) {
                            (
                                [
                                    Term {
                                        atom: Atom::One, ..
                                    },
                                ],
                                [t],
                            ) => *t,
                            _ => ctx.add(&ts),
                        };
                        (f.slots[k], e)
                    })
                    .collect();
                fields.push(field);
            }
            for &(a, b, l, c) in desc.structure() {
                structure.push((base + a, base + b, base + l, c));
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

/// One term of a field's action: `c·slot` as a product with an explicit integer coefficient
/// (the form the rotation fields have always been built in, which the generated code's
/// determinism depends on), trig atoms and constants as [`crate::symbols::term`] builds them.
fn field_term(ctx: &mut Ctx, t: Term, slots: &[Id]) -> Id {
    match t.atom {
        Atom::Slot(k) => {
            let c = ctx.int(t.coef);
            ctx.mul2(c, slots[k])
        }
        _ => crate::symbols::term(ctx, t, slots),
    }
}
