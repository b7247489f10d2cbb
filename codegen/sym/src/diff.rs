//! Derivatives, directional derivatives and substitution.

use crate::hash::HashMap;

use crate::node::NodeData;
use crate::{Ctx, Func, Id, Rational, SymError};

impl Ctx {
    /// `∂e/∂sym`, memoised per `(node, sym)` so repeated use is linear in the DAG size.
    /// Products differentiate to a flat sum of products (never expanded), so the result shares
    /// every factor with `e`. A non-symbol `sym` records [`SymError::NotASymbol`] and gives 0.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let t = cx.symbol("t", SymbolKind::Angle);
    /// let m = cx.symbol("m", SymbolKind::Parameter);
    /// let s = cx.sin(t);
    /// let e = cx.mul2(m, s);
    /// let d = cx.diff(e, t);
    /// assert_eq!(cx.display(d), "m*cos(t)");
    /// ```
    pub fn diff(&mut self, e: Id, sym: Id) -> Id {
        if !matches!(self.data(sym), NodeData::Sym(..)) {
            let shown = self.display(sym);
            self.fail(SymError::NotASymbol(shown));
            return self.zero();
        }
        self.diff_rec(e, sym)
    }

    fn diff_rec(&mut self, e: Id, s: Id) -> Id {
        if e == s {
            return self.one();
        }
        // No symbol of `e` shares a bit with `s`: `e` does not contain it (the walk would build
        // nothing but zeros).
        if self.sym_mask[e.index()] & self.sym_mask[s.index()] == 0 {
            return self.zero();
        }
        if let Some(&d) = self.diff_memo.get(&(e, s)) {
            return d;
        }
        let d = match *self.data(e) {
            NodeData::Num(_) | NodeData::Sym(..) => self.zero(),
            NodeData::Add(_) => {
                let mut ds = self.take_ids();
                if let NodeData::Add(t) = self.data(e) {
                    ds.extend_from_slice(t);
                }
                for x in ds.iter_mut() {
                    *x = self.diff_rec(*x, s);
                }
                let r = self.add(&ds);
                self.give_ids(ds);
                r
            }
            NodeData::Mul(_) => {
                let mut f = self.take_ids();
                if let NodeData::Mul(c) = self.data(e) {
                    f.extend_from_slice(c);
                }
                let mut terms = self.take_ids();
                let mut parts = self.take_ids();
                for i in 0..f.len() {
                    let di = self.diff_rec(f[i], s);
                    if self.is_zero_num(di) {
                        continue;
                    }
                    parts.clear();
                    parts.extend(f[..i].iter().copied());
                    parts.extend(f[i + 1..].iter().copied());
                    parts.push(di);
                    let t = self.mul(&parts);
                    terms.push(t);
                }
                let r = self.add(&terms);
                self.give_ids(parts);
                self.give_ids(terms);
                self.give_ids(f);
                r
            }
            NodeData::Pow(b, ex) => {
                let db = self.diff_rec(b, s);
                if self.is_zero_num(db) {
                    self.zero()
                } else {
                    match ex.checked_sub(Rational::ONE) {
                        Ok(em1) => {
                            let c = self.num(ex);
                            let p = self.pow(b, em1);
                            self.mul(&[c, p, db])
                        }
                        Err(err) => self.fail(err),
                    }
                }
            }
            NodeData::Func(f, a) => {
                let da = self.diff_rec(a, s);
                if self.is_zero_num(da) {
                    self.zero()
                } else {
                    let outer = match f {
                        Func::Sin => self.cos(a),
                        Func::Cos => {
                            let sn = self.sin(a);
                            self.neg(sn)
                        }
                        Func::Tan => {
                            let t = self.tan(a);
                            let t2 = self.powi(t, 2);
                            let one = self.one();
                            self.add2(one, t2)
                        }
                        Func::Exp => e,
                        Func::Ln => self.powi(a, -1),
                        // atan' = 1/(1 + a²)
                        Func::Atan => {
                            let a2 = self.powi(a, 2);
                            let one = self.one();
                            let s = self.add2(one, a2);
                            self.powi(s, -1)
                        }
                        // c_k' = (k c_{k+2} − c_{k+1})/2 (for k = 0: −c_1/2)
                        Func::Stumpff(k) => {
                            let next = self.stumpff(k.saturating_add(1), a);
                            let next2 = self.stumpff(k.saturating_add(2), a);
                            let kk = self.int(i64::from(k));
                            let kc = self.mul2(kk, next2);
                            let d = self.sub(kc, next);
                            let half = self.num(Rational::new(1, 2).expect("1/2"));
                            self.mul2(half, d)
                        }
                        Func::Sqrt => {
                            // Never stored (sqrt is a power), kept for completeness.
                            let h = Rational::new(-1, 2).expect("-1/2");
                            let p = self.pow(a, h);
                            let half = self.num(Rational::new(1, 2).expect("1/2"));
                            self.mul2(half, p)
                        }
                    };
                    self.mul2(outer, da)
                }
            }
        };
        self.diff_memo.insert((e, s), d);
        d
    }

    pub(crate) fn is_zero_num(&self, e: Id) -> bool {
        matches!(self.data(e), NodeData::Num(r) if r.is_zero())
    }

    /// `Σ_s ∂e/∂s · field_s` over the listed `(symbol, component)` pairs (others have zero
    /// derivative). The geometry layer uses it with, for a rotation entry,
    /// `Q[i,j] ↦ (Q·hat(e_a))[i,j]`.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let x = cx.symbol("x", SymbolKind::Coordinate);
    /// let v = cx.symbol("v", SymbolKind::Velocity);
    /// let e = cx.powi(x, 2);
    /// let d = cx.directional(e, &[(x, v)]);
    /// assert_eq!(cx.display(d), "2*v*x");
    /// ```
    pub fn directional(&mut self, e: Id, field: &[(Id, Id)]) -> Id {
        let mut terms = Vec::with_capacity(field.len());
        for &(s, comp) in field {
            if self.is_zero_num(comp) {
                continue;
            }
            let d = self.diff(e, s);
            if !self.is_zero_num(d) {
                terms.push(self.mul2(d, comp));
            }
        }
        self.add(&terms)
    }

    /// Replaces each symbol in `map` by its expression (simultaneously), rebuilding canonical
    /// forms on the way. Unchanged subtrees keep their ids.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let x = cx.symbol("x", SymbolKind::Coordinate);
    /// let y = cx.symbol("y", SymbolKind::Coordinate);
    /// let e = cx.add2(x, y);
    /// let m = cx.neg(y);
    /// let z = cx.substitute(e, &[(x, m)]);
    /// assert_eq!(cx.display(z), "0");
    /// ```
    pub fn substitute(&mut self, e: Id, map: &[(Id, Id)]) -> Id {
        let mut memo: HashMap<Id, Id> = map.iter().copied().collect();
        let keys = map.iter().fold(0, |m, (k, _)| m | self.sym_mask[k.index()]);
        self.subst_rec(e, keys, &mut memo)
    }

    /// `keys`: the symbol bits of the replaced nodes; a subtree with none of them is unchanged.
    fn subst_rec(&mut self, e: Id, keys: u64, memo: &mut HashMap<Id, Id>) -> Id {
        if self.sym_mask[e.index()] & keys == 0 {
            return e;
        }
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.data(e).clone() {
            NodeData::Num(_) | NodeData::Sym(..) => e,
            NodeData::Add(c) | NodeData::Mul(c) => {
                let n: Vec<Id> = c.iter().map(|&x| self.subst_rec(x, keys, memo)).collect();
                if n[..] == c[..] {
                    e
                } else if matches!(self.data(e), NodeData::Add(_)) {
                    self.add(&n)
                } else {
                    self.mul(&n)
                }
            }
            NodeData::Pow(b, ex) => {
                let nb = self.subst_rec(b, keys, memo);
                if nb == b { e } else { self.pow(nb, ex) }
            }
            NodeData::Func(f, a) => {
                let na = self.subst_rec(a, keys, memo);
                if na == a { e } else { self.func(f, na) }
            }
        };
        memo.insert(e, r);
        r
    }
}
