//! The arena, hash-consing and construction-time canonicalisation.

use crate::collect::Collect;
use crate::hash::HashMap;
use crate::intern::{Interner, Key};
use crate::node::NodeData;
use crate::{Func, Id, Node, Rational, SymError, SymbolKind};

/// Name of the symbol returned by constructors after an arithmetic error. It evaluates to NaN
/// and makes [`Program::new`](crate::Program::new) fail, so an ignored error can never turn
/// into a plausible wrong number.
pub(crate) const POISON: &str = "<error>";

/// An expression context: arena of hash-consed nodes, memo tables and the sticky error.
///
/// Every constructor returns the canonical form of what it builds: sums and products are
/// flattened and sorted, constants folded, like terms collected (`2x + 3x → 5x`), powers of a
/// base merged (`x·x² → x³`), `x^0 → 1`, `0·x → 0`, `(x^a)^n → x^(a·n)` for integer `n`,
/// numeric powers evaluated when exact. Products of sums are *not* expanded (that is
/// [`Ctx::simplify`]'s job), so derivatives stay small.
///
/// ```
/// use nhpid_sym::{Ctx, SymbolKind};
/// let mut cx = Ctx::new();
/// let x = cx.symbol("x", SymbolKind::Coordinate);
/// let two_x = cx.add2(x, x);
/// let three_x = cx.add(&[x, x, x]);
/// let e = cx.add2(two_x, three_x);
/// assert_eq!(cx.display(e), "5*x");
/// let x2 = cx.mul2(x, x);
/// let x3 = cx.mul2(x, x2);
/// assert_eq!(cx.display(x3), "x^3");
/// ```
pub struct Ctx {
    pub(crate) nodes: Vec<NodeData>,
    pub(crate) hashes: Vec<u64>,
    /// Per node, a bit per symbol it contains (symbol `k` has bit `k mod 64`): 0 for constants,
    /// and no common bit with a symbol it does not contain, so derivatives and substitutions
    /// skip such subtrees without walking them.
    pub(crate) sym_mask: Vec<u64>,
    /// Symbols created so far (the next one's bit).
    symbol_count: u32,
    intern: Interner,
    symbols: HashMap<Box<str>, Id>,
    /// Scratch accumulators of [`Ctx::add`] and [`Ctx::mul`], reused so that building a node
    /// allocates nothing but the node (a pool, since `mul` can recurse through `pow`).
    scratch: Vec<Collect>,
    /// Scratch id buffers, pooled likewise.
    id_scratch: Vec<Vec<Id>>,
    pub(crate) diff_memo: HashMap<(Id, Id), Id>,
    pub(crate) simp_memo: HashMap<Id, Id>,
    /// [`Ctx::factor_common`] results (nodes are immutable, so they never go stale).
    pub(crate) factor_memo: HashMap<Id, Id>,
    /// The factored form of each sum's terms ([`Ctx::factor_common`]'s inner step).
    pub(crate) factor_sum_memo: HashMap<Id, Id>,
    pub(crate) simp_state: crate::simplify::SimpState,
    error: Option<SymError>,
}

impl Default for Ctx {
    fn default() -> Ctx {
        Ctx::new()
    }
}

impl Ctx {
    /// An empty context.
    pub fn new() -> Ctx {
        Ctx {
            nodes: Vec::new(),
            hashes: Vec::new(),
            sym_mask: Vec::new(),
            symbol_count: 0,
            intern: Interner::default(),
            symbols: HashMap::default(),
            scratch: Vec::new(),
            id_scratch: Vec::new(),
            diff_memo: HashMap::default(),
            simp_memo: HashMap::default(),
            factor_memo: HashMap::default(),
            factor_sum_memo: HashMap::default(),
            simp_state: Default::default(),
            error: None,
        }
    }

    pub(crate) fn data(&self, id: Id) -> &NodeData {
        &self.nodes[id.index()]
    }

    fn intern(&mut self, d: NodeData) -> Id {
        let key = Key::of(&d);
        let h = key.hash();
        match self.intern.find(&self.nodes, key, h) {
            Some(id) => id,
            None => self.push(d, h),
        }
    }

    /// [`Ctx::intern`] of a borrowed key: allocates only when the node is new.
    fn intern_key(&mut self, key: Key<'_>) -> Id {
        let h = key.hash();
        match self.intern.find(&self.nodes, key, h) {
            Some(id) => id,
            None => self.push(key.to_data(), h),
        }
    }

    /// Appends a node known not to be interned (`h` its table hash).
    fn push(&mut self, d: NodeData, h: u64) -> Id {
        let hash = self.hash_data(&d);
        let mask = match &d {
            NodeData::Num(_) => 0,
            NodeData::Sym(..) => {
                let bit = 1u64 << (self.symbol_count % 64);
                self.symbol_count += 1;
                bit
            }
            NodeData::Add(c) | NodeData::Mul(c) => {
                c.iter().fold(0, |m, x| m | self.sym_mask[x.index()])
            }
            NodeData::Pow(b, _) => self.sym_mask[b.index()],
            NodeData::Func(_, a) => self.sym_mask[a.index()],
        };
        let id = Id(u32::try_from(self.nodes.len()).expect("more than 2^32 nodes"));
        self.nodes.push(d);
        self.hashes.push(hash);
        self.sym_mask.push(mask);
        self.intern.insert(id, h);
        id
    }

    /// The canonical sum or product of `items` (already sorted, flat, at most a leading number):
    /// interned without building an owned node when it exists.
    fn intern_children(&mut self, sum: bool, items: &[Id]) -> Id {
        self.intern_key(if sum {
            Key::Add(items)
        } else {
            Key::Mul(items)
        })
    }

    /// A scratch accumulator from the pool (empty).
    pub(crate) fn take_collect(&mut self) -> Collect {
        self.scratch.pop().unwrap_or_default()
    }

    /// Returns a scratch accumulator to the pool.
    pub(crate) fn give_collect(&mut self, mut c: Collect) {
        c.clear();
        self.scratch.push(c);
    }

    /// Records `e` in the sticky slot (the first error wins) and returns the poison symbol.
    pub(crate) fn fail(&mut self, e: SymError) -> Id {
        if self.error.is_none() {
            self.error = Some(e);
        }
        self.symbol(POISON, SymbolKind::Auxiliary)
    }

    /// The sticky error (overflow etc.) recorded by any constructor since the last take.
    ///
    /// After an error, the ids returned by constructors are meaningless (they contain a poison
    /// symbol that evaluates to NaN); check this after building a batch of expressions.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymError};
    /// let mut cx = Ctx::new();
    /// let two = cx.int(2);
    /// let big = cx.powi(two, 100);
    /// let _ = cx.mul2(big, big); // 2^200 does not fit in i128
    /// assert_eq!(cx.take_error(), Some(SymError::Overflow));
    /// assert_eq!(cx.take_error(), None);
    /// ```
    pub fn take_error(&mut self) -> Option<SymError> {
        self.error.take()
    }

    /// The symbol called `name`. The same name always gives the same `Id`; the kind given at the
    /// first call wins.
    pub fn symbol(&mut self, name: &str, kind: SymbolKind) -> Id {
        if let Some(&id) = self.symbols.get(name) {
            return id;
        }
        let id = self.intern(NodeData::Sym(name.into(), kind));
        self.symbols.insert(name.into(), id);
        id
    }

    /// An exact constant.
    pub fn num(&mut self, r: Rational) -> Id {
        self.intern(NodeData::Num(r))
    }

    /// An integer constant.
    pub fn int(&mut self, i: i64) -> Id {
        self.num(Rational::from(i))
    }

    /// The constant 0.
    pub fn zero(&mut self) -> Id {
        self.num(Rational::ZERO)
    }

    /// The constant 1.
    pub fn one(&mut self) -> Id {
        self.num(Rational::ONE)
    }

    /// `e` as a coefficient and the rest: `3*x*y → (3, x*y)`, `x → (1, x)`.
    pub(crate) fn split_coeff(&mut self, e: Id) -> (Rational, Id) {
        if let NodeData::Mul(f) = self.data(e)
            && let NodeData::Num(c) = self.data(f[0])
        {
            let c = *c;
            if f.len() == 2 {
                return (c, f[1]);
            }
            // Already canonical: sorted, flat, no number.
            let key = Key::Mul(&f[1..]);
            let h = key.hash();
            if let Some(r) = self.intern.find(&self.nodes, key, h) {
                return (c, r);
            }
            let data = key.to_data();
            return (c, self.push(data, h));
        }
        (Rational::ONE, e)
    }

    /// `c * rest` for a non-numeric `rest` known to be in canonical form.
    fn scale_term(&mut self, c: Rational, rest: Id) -> Id {
        if c.is_one() {
            return rest;
        }
        let c_id = self.num(c);
        let mut f = self.take_ids();
        f.push(c_id);
        match self.data(rest) {
            NodeData::Mul(r) => f.extend_from_slice(r),
            _ => f.push(rest),
        }
        let id = self.intern_children(false, &f);
        self.give_ids(f);
        id
    }

    /// A scratch id buffer from the pool (empty).
    pub(crate) fn take_ids(&mut self) -> Vec<Id> {
        self.id_scratch.pop().unwrap_or_default()
    }

    /// Returns a scratch id buffer to the pool.
    pub(crate) fn give_ids(&mut self, mut v: Vec<Id>) {
        v.clear();
        self.id_scratch.push(v);
    }

    /// The canonical sum of `terms` (like terms collected; empty sum is 0).
    pub fn add(&mut self, terms: &[Id]) -> Id {
        let mut acc = self.take_collect();
        let r = self.add_into(terms, &mut acc);
        self.give_collect(acc);
        r
    }

    fn add_into(&mut self, terms: &[Id], acc: &mut Collect) -> Id {
        let mut constant = Rational::ZERO;
        let collected = terms
            .iter()
            .try_for_each(|&t| self.collect_term(t, &mut constant, acc))
            .and_then(|()| self.distribute_overlapping(acc, &mut constant));
        if let Err(e) = collected {
            return self.fail(e);
        }
        let mut out = self.take_ids();
        for &(rest, c) in &acc.items {
            if !c.is_zero() {
                let t = self.scale_term(c, rest);
                out.push(t);
            }
        }
        self.sort_canonical(&mut out);
        if !constant.is_zero() {
            let k = self.num(constant);
            out.insert(0, k);
        }
        let id = match out.len() {
            0 => self.zero(),
            1 => out[0],
            _ => self.intern_children(true, &out),
        };
        self.give_ids(out);
        id
    }

    /// One term of a sum into `acc` (numbers into `constant`; nested sums flattened, in order).
    fn collect_term(
        &mut self,
        t: Id,
        constant: &mut Rational,
        acc: &mut Collect,
    ) -> Result<(), SymError> {
        match self.data(t) {
            NodeData::Num(r) => *constant = constant.checked_add(*r)?,
            NodeData::Add(c) => {
                for i in 0..c.len() {
                    let NodeData::Add(c) = self.data(t) else {
                        unreachable!("a sum")
                    };
                    self.collect_term(c[i], constant, acc)?;
                }
            }
            _ => {
                let (c, rest) = self.split_coeff(t);
                acc.add(rest, c)?;
            }
        }
        Ok(())
    }

    /// Distributes the coefficient of a nested sum (`c·(x + y)`, a term of the sum being built)
    /// over its terms when one of them is like a term outside it, so like terms meet and cancel:
    /// `x + y − (x + y)` is `0`, not a sum whose two halves a scheduler then prints as `t − t`.
    /// Nested sums that share nothing stay whole (`2·(x + y)` costs one multiplication fewer
    /// than `2x + 2y`).
    fn distribute_overlapping(
        &mut self,
        acc: &mut Collect,
        constant: &mut Rational,
    ) -> Result<(), SymError> {
        loop {
            let nested: Vec<Id> = acc
                .items
                .iter()
                .filter(|(r, c)| !c.is_zero() && matches!(self.data(*r), NodeData::Add(_)))
                .map(|&(r, _)| r)
                .collect();
            if nested.is_empty() {
                return Ok(());
            }
            // Term rests of each nested sum, and how many live entries (terms of this sum, nested
            // sums among them, or terms of nested sums) mention each rest.
            let mut parts: Vec<Vec<(Rational, Id)>> = Vec::with_capacity(nested.len());
            let mut seen: HashMap<Id, usize> = HashMap::default();
            for (r, _) in acc.items.iter().filter(|(_, c)| !c.is_zero()) {
                *seen.entry(*r).or_default() += 1;
            }
            for &s in &nested {
                let NodeData::Add(ts) = self.data(s).clone() else {
                    unreachable!("filtered to sums")
                };
                let mut split: Vec<(Rational, Id)> = Vec::with_capacity(ts.len());
                for &t in ts.iter() {
                    if !matches!(self.data(t), NodeData::Num(_)) {
                        split.push(self.split_coeff(t));
                    }
                }
                for (_, r) in &split {
                    *seen.entry(*r).or_default() += 1;
                }
                parts.push(split);
            }
            let Some(k) = parts
                .iter()
                .position(|p| p.iter().any(|(_, r)| seen[r] >= 2))
            else {
                return Ok(());
            };
            let s = nested[k];
            let at = acc.position(s).expect("a nested sum is an entry");
            let c = std::mem::replace(&mut acc.items[at].1, Rational::ZERO);
            if let NodeData::Add(ts) = self.data(s)
                && let Some(&first) = ts.first()
                && let NodeData::Num(k0) = self.data(first)
            {
                // The nested sum's constant joins the outer one.
                *constant = constant.checked_add(c.checked_mul(*k0)?)?;
            }
            for (ci, r) in std::mem::take(&mut parts[k]) {
                acc.add(r, c.checked_mul(ci)?)?;
            }
        }
    }

    /// `a + b`.
    pub fn add2(&mut self, a: Id, b: Id) -> Id {
        self.add(&[a, b])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        let m1 = self.int(-1);
        self.mul(&[m1, a])
    }

    /// The canonical product of `factors` (powers of equal bases merged; empty product is 1).
    pub fn mul(&mut self, factors: &[Id]) -> Id {
        let mut acc = self.take_collect();
        let r = self.mul_into(factors, &mut acc);
        self.give_collect(acc);
        r
    }

    fn mul_into(&mut self, factors: &[Id], acc: &mut Collect) -> Id {
        let mut coeff = Rational::ONE;
        match factors
            .iter()
            .try_for_each(|&f| self.collect_factor(f, &mut coeff, acc))
        {
            Ok(()) => {}
            Err(None) => return self.zero(),
            Err(Some(e)) => return self.fail(e),
        }
        let mut out = self.take_ids();
        let mut again = false;
        for &(base, e) in &acc.items {
            if e.is_zero() {
                continue;
            }
            let p = self.pow(base, e);
            match self.data(p) {
                NodeData::Num(r) => match coeff.checked_mul(*r) {
                    Ok(c) => coeff = c,
                    Err(e) => {
                        self.give_ids(out);
                        return self.fail(e);
                    }
                },
                // A power that distributed or split (e.g. `(x^(1/2)*y)^2`) may now merge with
                // other factors: go round once more.
                NodeData::Mul(_) => {
                    again = true;
                    out.push(p);
                }
                _ => out.push(p),
            }
        }
        let id = if coeff.is_zero() {
            self.zero()
        } else if again {
            let c = self.num(coeff);
            out.push(c);
            self.mul(&out)
        } else {
            self.sort_canonical(&mut out);
            if !coeff.is_one() {
                let c = self.num(coeff);
                out.insert(0, c);
            }
            match out.len() {
                0 => self.one(),
                1 => out[0],
                _ => self.intern_children(false, &out),
            }
        };
        self.give_ids(out);
        id
    }

    /// One factor of a product into `acc` (numbers into `coeff`; nested products flattened, in
    /// order). `Err(None)`: a zero factor, the product is 0.
    fn collect_factor(
        &self,
        f: Id,
        coeff: &mut Rational,
        acc: &mut Collect,
    ) -> Result<(), Option<SymError>> {
        let (base, e) = match self.data(f) {
            NodeData::Num(r) => {
                if r.is_zero() {
                    return Err(None);
                }
                *coeff = coeff.checked_mul(*r).map_err(Some)?;
                return Ok(());
            }
            NodeData::Mul(c) => {
                return c
                    .iter()
                    .try_for_each(|&g| self.collect_factor(g, coeff, acc));
            }
            NodeData::Pow(b, e) => (*b, *e),
            _ => (f, Rational::ONE),
        };
        acc.add(base, e).map_err(Some)
    }

    /// `a * b`.
    pub fn mul2(&mut self, a: Id, b: Id) -> Id {
        self.mul(&[a, b])
    }

    /// `a / b`, i.e. `a * b^-1`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let ib = self.powi(b, -1);
        self.mul(&[a, ib])
    }

    /// `base^exp` for an integer exponent.
    pub fn powi(&mut self, base: Id, exp: i64) -> Id {
        self.pow(base, Rational::from(exp))
    }

    /// `base^exp` with an exact exponent: numeric powers are evaluated when exact,
    /// `(x^a)^n → x^(a·n)` for integer `n` (or non-integer `a`, where `x ≥ 0` anyway),
    /// integer powers of products distribute.
    pub fn pow(&mut self, base: Id, exp: Rational) -> Id {
        if exp.is_zero() {
            return self.one();
        }
        if exp.is_one() {
            return base;
        }
        match self.data(base) {
            &NodeData::Num(r) => self.pow_num(r, exp),
            &NodeData::Pow(b, a) if exp.is_integer() || !a.is_integer() => {
                match a.checked_mul(exp) {
                    Ok(e) => self.pow(b, e),
                    Err(e) => self.fail(e),
                }
            }
            NodeData::Mul(f) if exp.is_integer() => {
                let mut parts = self.id_scratch.pop().unwrap_or_default();
                let NodeData::Mul(f) = &self.nodes[base.index()] else {
                    unreachable!("a product")
                };
                parts.extend_from_slice(f);
                for p in parts.iter_mut() {
                    *p = self.pow(*p, exp);
                }
                let r = self.mul(&parts);
                self.give_ids(parts);
                r
            }
            _ => self.intern(NodeData::Pow(base, exp)),
        }
    }

    fn pow_num(&mut self, r: Rational, exp: Rational) -> Id {
        if exp.is_integer() {
            let Ok(k) = i64::try_from(exp.num()) else {
                return self.fail(SymError::Overflow);
            };
            return match r.checked_powi(k) {
                Ok(v) => self.num(v),
                Err(e) => self.fail(e),
            };
        }
        if r.is_zero() {
            return if exp.is_negative() {
                self.fail(SymError::DivisionByZero)
            } else {
                self.zero()
            };
        }
        if let Some(v) = r.exact_pow(exp) {
            return self.num(v);
        }
        if r.is_negative() || r.is_one() {
            let b = self.num(r);
            return self.intern(NodeData::Pow(b, exp));
        }
        // r^(p/q) = r^k · r^(s/q) with 0 < s < q, so equal values get one form.
        let (p, q) = (exp.num(), exp.den());
        let k = p.div_euclid(q);
        let s = p.rem_euclid(q);
        let b = self.num(r);
        let Ok(frac) = Rational::new(s, q) else {
            return self.fail(SymError::Overflow);
        };
        let root = self.intern(NodeData::Pow(b, frac));
        if k == 0 {
            return root;
        }
        let Ok(k) = i64::try_from(k) else {
            return self.fail(SymError::Overflow);
        };
        match r.checked_powi(k) {
            Ok(v) => {
                let c = self.num(v);
                self.intern_mul_coeff(c, root)
            }
            Err(e) => self.fail(e),
        }
    }

    fn intern_mul_coeff(&mut self, c: Id, f: Id) -> Id {
        if let NodeData::Num(r) = self.data(c)
            && r.is_one()
        {
            return f;
        }
        self.intern_children(false, &[c, f])
    }

    /// `base^exp` where `exp` must be a constant expression, else
    /// [`SymError::NonConstantExponent`].
    pub fn pow_expr(&mut self, base: Id, exp: Id) -> Result<Id, SymError> {
        match self.as_rational(exp) {
            Some(r) => Ok(self.pow(base, r)),
            None => Err(SymError::NonConstantExponent),
        }
    }

    /// Whether `e` is a negative number or a product with a negative coefficient.
    pub(crate) fn is_negative_form(&self, e: Id) -> bool {
        match self.data(e) {
            NodeData::Num(r) => r.is_negative(),
            NodeData::Mul(f) => matches!(self.data(f[0]), NodeData::Num(r) if r.is_negative()),
            _ => false,
        }
    }

    /// `f(a)`, with `sqrt(x) = x^(1/2)`, exact values at 0 (and `ln 1 = 0`, `c_k(0) = 1/k!`),
    /// odd/even symmetry for sin, tan, cos of negated arguments, and `exp∘ln`, `ln∘exp`
    /// cancelled. A Stumpff order above [`STUMPFF_MAX_ORDER`](crate::STUMPFF_MAX_ORDER) records
    /// [`SymError::StumpffOrder`].
    pub fn func(&mut self, f: Func, a: Id) -> Id {
        if f == Func::Sqrt {
            return self.pow(a, Rational::new(1, 2).expect("1/2"));
        }
        if let Func::Stumpff(k) = f
            && k > crate::STUMPFF_MAX_ORDER
        {
            return self.fail(SymError::StumpffOrder(k));
        }
        if let NodeData::Num(r) = self.data(a) {
            let r = *r;
            match f {
                Func::Stumpff(k) if r.is_zero() => {
                    let mut fact = Rational::ONE;
                    for i in 2..=i128::from(k) {
                        fact = match fact.checked_mul(Rational::from_int(i)) {
                            Ok(x) => x,
                            Err(e) => return self.fail(e),
                        };
                    }
                    return match fact.checked_recip() {
                        Ok(x) => self.num(x),
                        Err(e) => self.fail(e),
                    };
                }
                Func::Sin | Func::Tan | Func::Atan if r.is_zero() => return self.zero(),
                Func::Cos | Func::Exp if r.is_zero() => return self.one(),
                Func::Ln if r.is_one() => return self.zero(),
                _ => {}
            }
        }
        match (f, self.data(a)) {
            (Func::Exp, NodeData::Func(Func::Ln, x)) | (Func::Ln, NodeData::Func(Func::Exp, x)) => {
                return *x;
            }
            _ => {}
        }
        if matches!(f, Func::Sin | Func::Tan | Func::Atan | Func::Cos) && self.is_negative_form(a) {
            let na = self.neg(a);
            let v = self.func(f, na);
            return if f == Func::Cos { v } else { self.neg(v) };
        }
        self.intern(NodeData::Func(f, a))
    }

    /// `sin(a)`.
    pub fn sin(&mut self, a: Id) -> Id {
        self.func(Func::Sin, a)
    }
    /// `cos(a)`.
    pub fn cos(&mut self, a: Id) -> Id {
        self.func(Func::Cos, a)
    }
    /// `tan(a)`.
    pub fn tan(&mut self, a: Id) -> Id {
        self.func(Func::Tan, a)
    }
    /// `atan(a)`.
    pub fn atan(&mut self, a: Id) -> Id {
        self.func(Func::Atan, a)
    }
    /// `exp(a)`.
    pub fn exp(&mut self, a: Id) -> Id {
        self.func(Func::Exp, a)
    }
    /// `ln(a)`.
    pub fn ln(&mut self, a: Id) -> Id {
        self.func(Func::Ln, a)
    }
    /// The Stumpff function `c_k(a)` ([`Func::Stumpff`]).
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let s = cx.symbol("s", SymbolKind::Auxiliary);
    /// let c = cx.stumpff(2, s);
    /// assert_eq!(cx.display(c), "stumpff(2, s)");
    /// let zero = cx.zero();
    /// let c3 = cx.stumpff(3, zero);
    /// assert_eq!(cx.display(c3), "1/6");
    /// ```
    pub fn stumpff(&mut self, k: u8, a: Id) -> Id {
        self.func(Func::Stumpff(k), a)
    }
    /// `sqrt(a)`, stored as `a^(1/2)`.
    pub fn sqrt(&mut self, a: Id) -> Id {
        self.func(Func::Sqrt, a)
    }

    /// Read-only view of a node.
    pub fn node(&self, id: Id) -> Node<'_> {
        self.data(id).view()
    }

    /// The value of a numeric node.
    pub fn as_rational(&self, id: Id) -> Option<Rational> {
        match self.data(id) {
            NodeData::Num(r) => Some(*r),
            _ => None,
        }
    }

    /// No symbols inside (`sin(1/2)` is constant but not a number).
    pub fn is_const(&self, id: Id) -> bool {
        self.sym_mask[id.index()] == 0
    }

    /// Whether the symbol `sym` occurs in `e`.
    pub fn depends_on(&self, e: Id, sym: Id) -> bool {
        self.symbols_in(e).contains(&sym)
    }

    /// The symbols occurring in `e`, sorted by name (deterministic).
    pub fn symbols_in(&self, e: Id) -> Vec<Id> {
        let mut seen = crate::hash::HashSet::default();
        let mut out = Vec::new();
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if self.sym_mask[x.index()] == 0 || !seen.insert(x) {
                continue;
            }
            match self.data(x) {
                NodeData::Sym(..) => out.push(x),
                NodeData::Add(c) | NodeData::Mul(c) => stack.extend(c.iter()),
                NodeData::Pow(b, _) => stack.push(*b),
                NodeData::Func(_, a) => stack.push(*a),
                NodeData::Num(_) => {}
            }
        }
        self.sort_canonical(&mut out);
        out
    }

    /// Deterministic structural hash: depends only on the expression's structure and symbol
    /// names, never on Id numbering, insertion order or a random seed (FNV-1a over the node
    /// tag, symbol names, exact numbers and the children's hashes in canonical order).
    /// Emitters name temporaries from it.
    pub fn content_hash(&self, id: Id) -> u64 {
        self.hashes[id.index()]
    }

    /// Number of distinct nodes reachable from `roots`.
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        let mut n = 0;
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            n += 1;
            match self.data(x) {
                NodeData::Add(c) | NodeData::Mul(c) => stack.extend(c.iter()),
                NodeData::Pow(b, _) => stack.push(*b),
                NodeData::Func(_, a) => stack.push(*a),
                _ => {}
            }
        }
        n
    }

    /// Total number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Tree evaluation, the reference semantics (shared subexpressions are evaluated once).
    /// `env` gives the value of each symbol; the poison symbol is NaN.
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let x = cx.symbol("x", SymbolKind::Coordinate);
    /// let s = cx.sin(x);
    /// let e = cx.powi(s, 2);
    /// let v = cx.eval(e, &|_| 0.5);
    /// assert!((v - 0.5f64.sin().powi(2)).abs() < 1e-15);
    /// ```
    pub fn eval(&self, e: Id, env: &dyn Fn(Id) -> f64) -> f64 {
        let mut memo: HashMap<Id, f64> = HashMap::default();
        self.eval_memo(e, env, &mut memo)
    }

    fn eval_memo(&self, e: Id, env: &dyn Fn(Id) -> f64, memo: &mut HashMap<Id, f64>) -> f64 {
        if let Some(&v) = memo.get(&e) {
            return v;
        }
        let v = match self.data(e) {
            NodeData::Num(r) => r.to_f64(),
            NodeData::Sym(name, _) if &**name == POISON => f64::NAN,
            NodeData::Sym(..) => env(e),
            NodeData::Add(c) => c.iter().map(|&t| self.eval_memo(t, env, memo)).sum(),
            NodeData::Mul(c) => c.iter().map(|&t| self.eval_memo(t, env, memo)).product(),
            NodeData::Pow(b, ex) => {
                let x = self.eval_memo(*b, env, memo);
                pow_f64(x, *ex)
            }
            NodeData::Func(f, a) => f.apply(self.eval_memo(*a, env, memo)),
        };
        memo.insert(e, v);
        v
    }
}

/// `x^e` in floating point: `powi` for integers, `sqrt` for halves, else `powf`.
pub(crate) fn pow_f64(x: f64, e: Rational) -> f64 {
    if e.is_integer() {
        x.powi(e.num() as i32)
    } else if e.den() == 2 && e.num() == 1 {
        x.sqrt()
    } else if e.den() == 2 && e.num() == -1 {
        1.0 / x.sqrt()
    } else {
        x.powf(e.to_f64())
    }
}
