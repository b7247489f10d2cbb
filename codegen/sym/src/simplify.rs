//! Simplification to a rational trig-polynomial normal form.
//!
//! An expression is converted to a fraction `num/den` of Laurent polynomials over *atoms*:
//! symbols, `sin θ`/`cos θ` of angles, `sin u`/`cos u` of other simplified arguments,
//! other function applications with simplified arguments, and roots `b^(1/q)`. On the way,
//! `sin`/`cos` of sums and integer multiples of angles are expanded into per-angle atoms, and
//! every `sin² u` is rewritten as `1 − cos² u` (the choice is made once, so this is an exact
//! Gröbner reduction: trig polynomials in independent angles that are equal become identical).
//! Denominators are made monomial-free (their monomial content moves into negative exponents
//! of the numerator), constant denominators are divided out and the remaining ones are
//! normalised to a leading coefficient of 1, chosen by content hash so the result does not
//! depend on ids.

use crate::hash::HashMap;
use std::collections::BTreeMap;
use std::sync::Arc;

use crate::node::NodeData;
use crate::poly::{Mono, Poly};
use crate::{Ctx, Func, Id, Rational, SymError, SymbolKind};

/// Largest `|k|` for which `sin(kθ)` is expanded (larger multiples stay atoms).
const MAX_MULTIPLE: i128 = 32;

#[derive(Clone, Debug, PartialEq)]
struct Frac {
    num: Poly,
    den: Poly,
}

impl Frac {
    fn poly(p: Poly) -> Frac {
        Frac {
            num: p,
            den: Poly::one(),
        }
    }
}

/// State kept across `simplify` calls so that shared subexpressions are converted once.
#[derive(Default)]
pub(crate) struct SimpState {
    atoms: Vec<Id>,
    atom_of: HashMap<Id, u32>,
    /// For the atom `sin u`, the atom `cos u`.
    cos_of_sin: HashMap<u32, u32>,
    cache: HashMap<Id, Arc<Frac>>,
}

struct Simp<'c> {
    cx: &'c mut Ctx,
    st: SimpState,
    /// Term products the conversion may still form ([`Ctx::simplify_within`]); `u64::MAX`
    /// for the unbounded [`Ctx::simplify`].
    budget: u64,
}

impl Ctx {
    /// Canonical simplified form: expanded polynomial / rational normal form with the trig
    /// reduction `sin²θ → 1 − cos²θ`, `sin`/`cos` of sums and integer multiples of angles
    /// expanded, like terms collected, monomial and constant denominators cancelled.
    /// Idempotent, value-preserving and memoised. On an arithmetic error (recorded in the
    /// sticky slot) `e` is returned unchanged.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let t = cx.symbol("t", SymbolKind::Angle);
    /// let s = cx.sin(t);
    /// let c = cx.cos(t);
    /// let s2 = cx.powi(s, 2);
    /// let c2 = cx.powi(c, 2);
    /// let one = cx.add2(s2, c2);
    /// assert_eq!(cx.display(one), "sin(t)^2 + cos(t)^2"); // order by content hash
    /// let r = cx.simplify(one);
    /// assert_eq!(cx.display(r), "1");
    /// let r = cx.simplify(s2);
    /// assert_eq!(cx.display(r), "1 - cos(t)^2");
    /// ```
    pub fn simplify(&mut self, e: Id) -> Id {
        if let Some(&r) = self.simp_memo.get(&e) {
            return r;
        }
        match self.simplify_budgeted(&[e], u64::MAX) {
            Ok(r) => r[0],
            Err(err) => {
                self.fail(err);
                e
            }
        }
    }

    /// [`Ctx::simplify`] of every entry of `exprs` with a bound on the work: `None` when the
    /// normal forms would need more than `budget` products of polynomial terms (an expansion
    /// that swells: the trig normal form of a long product grows as the product of its
    /// factors' lengths), or on an arithmetic error. Nothing is recorded in the sticky error
    /// slot: for a caller that simplifies only to save flops, a form too large to find is one
    /// not worth having, not a failure of the model.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let x = cx.symbol("x", SymbolKind::Angle);
    /// let mut terms = Vec::new();
    /// for k in 1..=12 {
    ///     let y = cx.symbol(&format!("y{k}"), SymbolKind::Coordinate);
    ///     terms.push(cx.add2(x, y));
    /// }
    /// let product = cx.mul(&terms); // 2¹² terms when expanded
    /// assert_eq!(cx.simplify_within(&[product], 1_000), None);
    /// assert_eq!(cx.simplify_within(&[product], 1_000), None);
    /// assert_eq!(cx.take_error(), None);
    /// let s = cx.sin(x);
    /// let s2 = cx.powi(s, 2);
    /// let simple = cx.simplify_within(&[s2], 1_000).unwrap();
    /// assert_eq!(cx.display(simple[0]), "1 - cos(x)^2");
    /// ```
    pub fn simplify_within(&mut self, exprs: &[Id], budget: u64) -> Option<Vec<Id>> {
        self.simplify_budgeted(exprs, budget).ok()
    }

    fn simplify_budgeted(&mut self, exprs: &[Id], budget: u64) -> Result<Vec<Id>, SymError> {
        let st = std::mem::take(&mut self.simp_state);
        let mut s = Simp {
            cx: self,
            st,
            budget,
        };
        let mut out = Vec::with_capacity(exprs.len());
        let mut result = Ok(());
        for &e in exprs {
            if let Some(&r) = s.cx.simp_memo.get(&e) {
                out.push(r);
                continue;
            }
            match s.expr_of(e) {
                Ok(r) => {
                    s.cx.simp_memo.insert(e, r);
                    out.push(r);
                }
                Err(err) => {
                    result = Err(err);
                    break;
                }
            }
        }
        let st = std::mem::take(&mut s.st);
        self.simp_state = st;
        result.map(|()| out)
    }

    /// Whether `e` is zero; exact for the supported normal forms (rational functions of
    /// independent symbols and angles' sines and cosines), conservative beyond them.
    pub fn is_zero(&mut self, e: Id) -> bool {
        let s = self.simplify(e);
        self.is_zero_num(s)
    }
}

impl Simp<'_> {
    fn atom(&mut self, id: Id) -> u32 {
        if let Some(&a) = self.st.atom_of.get(&id) {
            return a;
        }
        let a = self.st.atoms.len() as u32;
        self.st.atoms.push(id);
        self.st.atom_of.insert(id, a);
        a
    }

    fn atom_poly(&mut self, id: Id) -> Poly {
        let a = self.atom(id);
        Poly::term(vec![(a, 1)], Rational::ONE)
    }

    fn expr_of(&mut self, e: Id) -> Result<Id, SymError> {
        let f = self.convert(e)?;
        self.frac_expr(&f)
    }

    fn convert(&mut self, e: Id) -> Result<Arc<Frac>, SymError> {
        if let Some(f) = self.st.cache.get(&e) {
            return Ok(f.clone());
        }
        let f = match self.cx.data(e).clone() {
            NodeData::Num(r) => Frac::poly(Poly::constant(r)),
            NodeData::Sym(..) => Frac::poly(self.atom_poly(e)),
            NodeData::Add(t) => {
                let mut acc = Frac::poly(Poly::default());
                for &x in t.iter() {
                    let fx = self.convert(x)?;
                    acc = self.f_add(&acc, &fx)?;
                }
                acc
            }
            NodeData::Mul(t) => {
                let mut acc = Frac::poly(Poly::one());
                for &x in t.iter() {
                    let fx = self.convert(x)?;
                    acc = self.f_mul(&acc, &fx)?;
                }
                acc
            }
            NodeData::Pow(b, ex) if ex.is_integer() => {
                let fb = self.convert(b)?;
                let k = i64::try_from(ex.num()).map_err(|_| SymError::Overflow)?;
                self.f_pow(&fb, k)?
            }
            NodeData::Pow(b, ex) => {
                let sb = self.expr_of(b)?;
                let root = self.cx.pow(sb, Rational::new(1, ex.den())?);
                let k = i64::try_from(ex.num()).map_err(|_| SymError::Overflow)?;
                if matches!(self.cx.data(root), NodeData::Pow(..)) {
                    let a = self.atom(root);
                    let k = i32::try_from(k).map_err(|_| SymError::Overflow)?;
                    self.f_normalize(Poly::term(vec![(a, k)], Rational::ONE), Poly::one())?
                } else {
                    let fr = self.convert(root)?;
                    self.f_pow(&fr, k)?
                }
            }
            NodeData::Func(f @ (Func::Sin | Func::Cos | Func::Tan), a) => {
                let (s, c) = self.sin_cos(a)?;
                match f {
                    Func::Sin => Frac::poly(s),
                    Func::Cos => Frac::poly(c),
                    _ => {
                        let ic = self.f_inv(&Frac::poly(c))?;
                        self.f_mul(&Frac::poly(s), &ic)?
                    }
                }
            }
            NodeData::Func(f, a) => {
                let sa = self.expr_of(a)?;
                let r = self.cx.func(f, sa);
                if matches!(self.cx.data(r), NodeData::Func(..)) {
                    Frac::poly(self.atom_poly(r))
                } else {
                    (*self.convert(r)?).clone()
                }
            }
        };
        let f = Arc::new(f);
        self.st.cache.insert(e, f.clone());
        Ok(f)
    }

    /// Expanded `(sin a, cos a)` as polynomials in atoms.
    fn sin_cos(&mut self, a: Id) -> Result<(Poly, Poly), SymError> {
        let sa = self.expr_of(a)?;
        let terms: Vec<Id> = match self.cx.data(sa) {
            NodeData::Add(t) => t.to_vec(),
            _ => vec![sa],
        };
        let mut s = Poly::default();
        let mut c = Poly::one();
        let mut rest = Vec::new();
        for t in terms {
            match self.angle_multiple(t) {
                Some((th, k)) => {
                    let (sk, ck) = self.multiple(th, k)?;
                    (s, c) = self.angle_sum((&s, &c), (&sk, &ck))?;
                }
                None => rest.push(t),
            }
        }
        if !rest.is_empty() {
            let mut r = self.cx.add(&rest);
            let neg = self.cx.is_negative_form(r);
            if neg {
                r = self.cx.neg(r);
            }
            let (ps, pc) = self.sin_cos_atoms(r);
            let ps = if neg {
                ps.scale(Rational::from_int(-1))?
            } else {
                ps
            };
            (s, c) = self.angle_sum((&s, &c), (&ps, &pc))?;
        }
        Ok((s, c))
    }

    /// `t = k·θ` for an angle `θ` and a small integer `k`.
    fn angle_multiple(&self, t: Id) -> Option<(Id, i128)> {
        let is_angle = |cx: &Ctx, x: Id| matches!(cx.data(x), NodeData::Sym(_, SymbolKind::Angle));
        if is_angle(self.cx, t) {
            return Some((t, 1));
        }
        if let NodeData::Mul(f) = self.cx.data(t)
            && f.len() == 2
            && let NodeData::Num(k) = self.cx.data(f[0])
            && k.is_integer()
            && k.num().abs() <= MAX_MULTIPLE
            && is_angle(self.cx, f[1])
        {
            return Some((f[1], k.num()));
        }
        None
    }

    /// Atoms `sin u`, `cos u` for an argument `u` that is not a negative form.
    fn sin_cos_atoms(&mut self, u: Id) -> (Poly, Poly) {
        let si = self.cx.sin(u);
        let ci = self.cx.cos(u);
        let (sa, ca) = (self.atom(si), self.atom(ci));
        self.st.cos_of_sin.insert(sa, ca);
        (
            Poly::term(vec![(sa, 1)], Rational::ONE),
            Poly::term(vec![(ca, 1)], Rational::ONE),
        )
    }

    fn multiple(&mut self, th: Id, k: i128) -> Result<(Poly, Poly), SymError> {
        let (s1, c1) = self.sin_cos_atoms(th);
        let (mut s, mut c) = (s1.clone(), c1.clone());
        for _ in 1..k.abs() {
            (s, c) = self.angle_sum((&s, &c), (&s1, &c1))?;
        }
        if k < 0 {
            s = s.scale(Rational::from_int(-1))?;
        }
        Ok((s, c))
    }

    /// `(sin(x+y), cos(x+y))` from `(sin x, cos x)`, `(sin y, cos y)`.
    fn angle_sum(&self, x: (&Poly, &Poly), y: (&Poly, &Poly)) -> Result<(Poly, Poly), SymError> {
        if x.0.is_zero() && x.1.is_one() {
            return Ok((y.0.clone(), y.1.clone()));
        }
        let s = x.0.mul(y.1)?.add(&x.1.mul(y.0)?)?;
        let c =
            x.1.mul(y.1)?
                .add(&x.0.mul(y.0)?.scale(Rational::from_int(-1))?)?;
        Ok((self.reduce(s)?, self.reduce(c)?))
    }

    /// Rewrites `sin^k u` (k ≥ 2) as `sin^(k mod 2) u · (1 − cos² u)^(k div 2)`.
    fn reduce(&self, p: Poly) -> Result<Poly, SymError> {
        let high = |m: &Mono| {
            m.iter()
                .any(|(a, e)| *e >= 2 && self.st.cos_of_sin.contains_key(a))
        };
        if !p.terms.keys().any(high) {
            return Ok(p);
        }
        let mut out = Poly::default();
        for (m, c) in p.terms {
            if !high(&m) {
                out.add_term(m, c)?;
                continue;
            }
            let mut base: Mono = Vec::with_capacity(m.len());
            let mut pending: Vec<(u32, i32)> = Vec::new();
            for &(a, e) in &m {
                match self.st.cos_of_sin.get(&a) {
                    Some(&ca) if e >= 2 => {
                        if e % 2 == 1 {
                            base.push((a, 1));
                        }
                        pending.push((ca, e / 2));
                    }
                    _ => base.push((a, e)),
                }
            }
            let mut t = Poly::term(base, c);
            for (ca, k) in pending {
                let mut one_minus = Poly::one();
                one_minus.add_term(vec![(ca, 2)], Rational::from_int(-1))?;
                for _ in 0..k {
                    t = t.mul(&one_minus)?;
                }
            }
            out = out.add(&t)?;
        }
        Ok(out)
    }

    /// Charges `work` term products against the budget.
    fn spend(&mut self, work: usize) -> Result<(), SymError> {
        let work = work as u64;
        if work > self.budget {
            return Err(SymError::TooLarge);
        }
        if self.budget != u64::MAX {
            self.budget -= work;
        }
        Ok(())
    }

    fn f_add(&mut self, a: &Frac, b: &Frac) -> Result<Frac, SymError> {
        self.spend(
            a.num.len() + b.num.len() + a.num.len() * b.den.len() + b.num.len() * a.den.len(),
        )?;
        match (a.den.is_one(), b.den.is_one()) {
            (true, true) => Ok(Frac::poly(a.num.add(&b.num)?)),
            _ if a.den == b.den => self.f_normalize(a.num.add(&b.num)?, a.den.clone()),
            (true, false) => {
                let n = self.reduce(a.num.mul(&b.den)?)?.add(&b.num)?;
                self.f_normalize(n, b.den.clone())
            }
            (false, true) => {
                let n = self.reduce(b.num.mul(&a.den)?)?.add(&a.num)?;
                self.f_normalize(n, a.den.clone())
            }
            (false, false) => {
                let n = a.num.mul(&b.den)?.add(&b.num.mul(&a.den)?)?;
                let d = a.den.mul(&b.den)?;
                let (n, d) = (self.reduce(n)?, self.reduce(d)?);
                self.f_normalize(n, d)
            }
        }
    }

    fn f_mul(&mut self, a: &Frac, b: &Frac) -> Result<Frac, SymError> {
        self.spend(a.num.len() * b.num.len() + a.den.len() * b.den.len())?;
        if a.den.is_one() && b.den.is_one() {
            return Ok(Frac::poly(self.reduce(a.num.mul(&b.num)?)?));
        }
        // Cheap exact cancellations before multiplying out.
        if a.num == b.den {
            return self.f_normalize(b.num.clone(), a.den.clone());
        }
        if b.num == a.den {
            return self.f_normalize(a.num.clone(), b.den.clone());
        }
        let n = self.reduce(a.num.mul(&b.num)?)?;
        let d = self.reduce(a.den.mul(&b.den)?)?;
        self.f_normalize(n, d)
    }

    fn f_inv(&mut self, a: &Frac) -> Result<Frac, SymError> {
        if a.num.is_zero() {
            return Err(SymError::DivisionByZero);
        }
        self.f_normalize(a.den.clone(), a.num.clone())
    }

    fn f_pow(&mut self, a: &Frac, k: i64) -> Result<Frac, SymError> {
        let base = if k < 0 { self.f_inv(a)? } else { a.clone() };
        let mut n = k.unsigned_abs();
        let mut acc = Frac::poly(Poly::one());
        let mut sq = base;
        while n > 0 {
            if n & 1 == 1 {
                acc = self.f_mul(&acc, &sq)?;
            }
            n >>= 1;
            if n > 0 {
                sq = self.f_mul(&sq, &sq)?;
            }
        }
        Ok(acc)
    }

    fn f_normalize(&mut self, mut num: Poly, mut den: Poly) -> Result<Frac, SymError> {
        for _ in 0..4 {
            if den.is_zero() {
                return Err(SymError::DivisionByZero);
            }
            if num.is_zero() {
                return Ok(Frac::poly(Poly::default()));
            }
            if den.is_one() {
                return Ok(Frac { num, den });
            }
            // Monomial content of the denominator (per-atom minimum exponent, absent = 0).
            let mut mins: BTreeMap<u32, i32> = BTreeMap::new();
            for m in den.terms.keys() {
                for &(a, e) in m {
                    let v = mins.entry(a).or_insert(e);
                    *v = (*v).min(e);
                }
            }
            for m in den.terms.keys() {
                for (a, v) in mins.iter_mut() {
                    if !m.iter().any(|(b, _)| b == a) {
                        *v = (*v).min(0);
                    }
                }
            }
            let content: Mono = mins.into_iter().filter(|(_, e)| *e != 0).collect();
            if !content.is_empty() {
                let inv: Mono = content.iter().map(|&(a, e)| (a, -e)).collect();
                num = self.reduce(num.mul_mono(&inv, Rational::ONE)?)?;
                den = self.reduce(den.mul_mono(&inv, Rational::ONE)?)?;
                continue;
            }
            if let Some(c) = den.as_const() {
                return Ok(Frac::poly(num.scale(c.checked_recip()?)?));
            }
            // Leading term: the monomial with the smallest content hash (id-independent).
            let mut lead: Option<(u64, Rational, Mono)> = None;
            for (m, c) in &den.terms {
                let h = self.mono_hash(m);
                if lead.as_ref().is_none_or(|(lh, _, _)| h < *lh) {
                    lead = Some((h, *c, m.clone()));
                }
            }
            let (_, lc, lm) = lead.expect("non-empty denominator");
            if !lc.is_one() {
                let k = lc.checked_recip()?;
                num = num.scale(k)?;
                den = den.scale(k)?;
            }
            // A numerator proportional to the denominator cancels to a constant.
            if num.len() == den.len()
                && let Some(&cn) = num.terms.get(&lm)
                && num == den.scale(cn)?
            {
                return Ok(Frac::poly(Poly::constant(cn)));
            }
            return Ok(Frac { num, den });
        }
        Ok(Frac { num, den })
    }

    fn mono_hash(&mut self, m: &Mono) -> u64 {
        let e = self.mono_expr(m, Rational::ONE);
        self.cx.content_hash(e)
    }

    fn mono_expr(&mut self, m: &Mono, c: Rational) -> Id {
        let mut f = Vec::with_capacity(m.len() + 1);
        f.push(self.cx.num(c));
        for &(a, e) in m {
            let base = self.st.atoms[a as usize];
            f.push(self.cx.powi(base, i64::from(e)));
        }
        self.cx.mul(&f)
    }

    fn poly_expr(&mut self, p: &Poly) -> Id {
        let terms: Vec<Id> = p.terms.iter().map(|(m, c)| self.mono_expr(m, *c)).collect();
        self.cx.add(&terms)
    }

    fn frac_expr(&mut self, f: &Frac) -> Result<Id, SymError> {
        let n = self.poly_expr(&f.num);
        if f.den.is_one() {
            return Ok(n);
        }
        let d = self.poly_expr(&f.den);
        let inv = self.cx.powi(d, -1);
        Ok(self.cx.mul2(n, inv))
    }
}
