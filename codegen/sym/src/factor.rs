//! Greedy common-factor extraction from sums, for code that evaluates expressions as written.
//!
//! Canonical forms keep sums of products flat (`θ̇·ẋ·c + θ̇·ẏ·s`), which costs one multiplication
//! per shared factor and term. [`Ctx::factor_common`] rewrites every sum bottom-up: the factor
//! shared by the most terms that have other factors too (at least two; ties by canonical order, so the result does not
//! depend on build order) is taken out, `a·b + a·c + d → a·(b + c) + d`, and both the cofactor
//! sum and the rest are factored again. Each extraction saves one multiplication per extra term;
//! construction never expands products of sums, so the factored form survives.

/// A bound on [`Ctx::factor_common`]'s passes (each saves a multiplication, so it ends anyway;
/// the shipped systems reach the fixed point in two or three).
const MAX_PASSES: usize = 8;
use crate::node::NodeData;
use crate::{Ctx, Id, Rational};

impl Ctx {
    /// `e` with common factors pulled out of every sum (see the module docs).
    ///
    /// ```
    /// use nhpid_sym::{Ctx, SymbolKind};
    /// let mut cx = Ctx::new();
    /// let [w, x, y, s, c] = ["w", "x", "y", "s", "c"].map(|n| cx.symbol(n, SymbolKind::Coordinate));
    /// let t1 = cx.mul(&[w, x, c]);
    /// let t2 = cx.mul(&[w, y, s]);
    /// let e = cx.add(&[t1, t2, s]);
    /// let f = cx.factor_common(e);
    /// assert_eq!(cx.display(f), "s + w*(s*y + c*x)");
    /// assert_eq!(cx.factor_common(f), f, "idempotent");
    /// ```
    pub fn factor_common(&mut self, e: Id) -> Id {
        // One bottom-up pass can leave work for the next: a sum rebuilt from factored children
        // (a cofactor sum that now shares a factor with its siblings) is not revisited in the
        // same pass. Repeat to the fixed point, so the result is idempotent; each round that
        // changes anything saves a multiplication, and passes over unchanged nodes are memoised.
        let mut r = self.factor_pass(e);
        for _ in 0..MAX_PASSES {
            let again = self.factor_pass(r);
            if again == r {
                break;
            }
            r = again;
        }
        self.factor_memo.insert(e, r);
        r
    }

    /// One bottom-up pass of [`Ctx::factor_common`].
    fn factor_pass(&mut self, e: Id) -> Id {
        if let Some(&r) = self.factor_memo.get(&e) {
            return r;
        }
        let r = match self.data(e) {
            NodeData::Num(_) | NodeData::Sym(..) => e,
            NodeData::Add(_) => {
                let new = self.factor_children(e);
                let same = matches!(self.data(e), NodeData::Add(ts) if ts[..] == new[..]);
                let mut r = if same {
                    self.factor_sum_of(e)
                } else {
                    self.factor_sum(&new)
                };
                self.give_ids(new);
                // Grouping can make a factor common that was not (`x·C + y·C` once `C` is
                // collected from `x·c₁ + x·c₂ + y·c₁ + y·c₂`): again until nothing changes, so
                // factoring is idempotent. Each round saves a multiplication, so this ends.
                while let NodeData::Add(_) = self.data(r) {
                    let again = self.factor_sum_of(r);
                    if again == r {
                        break;
                    }
                    r = again;
                }
                r
            }
            NodeData::Mul(_) => {
                let new = self.factor_children(e);
                let same = matches!(self.data(e), NodeData::Mul(fs) if fs[..] == new[..]);
                let r = if same { e } else { self.mul(&new) };
                self.give_ids(new);
                r
            }
            &NodeData::Pow(b, ex) => {
                let nb = self.factor_pass(b);
                if nb == b { e } else { self.pow(nb, ex) }
            }
            &NodeData::Func(f, a) => {
                let na = self.factor_pass(a);
                if na == a { e } else { self.func(f, na) }
            }
        };
        self.factor_memo.insert(e, r);
        r
    }

    /// One pass over each child of the sum or product `e`, in a pooled buffer.
    fn factor_children(&mut self, e: Id) -> Vec<Id> {
        let mut new = self.take_ids();
        if let NodeData::Add(c) | NodeData::Mul(c) = self.data(e) {
            new.extend_from_slice(c);
        }
        for x in new.iter_mut() {
            *x = self.factor_pass(*x);
        }
        new
    }

    /// [`Ctx::factor_sum`] of the terms of the sum `s`, memoised: it is a function of the terms
    /// alone, and the passes of [`Ctx::factor_common`] ask for the same sums again (the fixed
    /// point check of each rebuilt sum, and every later pass over it).
    fn factor_sum_of(&mut self, s: Id) -> Id {
        if let Some(&r) = self.factor_sum_memo.get(&s) {
            return r;
        }
        let mut terms = self.take_ids();
        if let NodeData::Add(ts) = self.data(s) {
            terms.extend_from_slice(ts);
        }
        let r = self.factor_sum(&terms);
        self.give_ids(terms);
        self.factor_sum_memo.insert(s, r);
        r
    }

    fn factor_sum(&mut self, terms: &[Id]) -> Id {
        let is_num = |cx: &Ctx, f: Id| matches!(cx.data(f), NodeData::Num(_));
        // A term that is just `f` (times a number) keeps its cost when `f` is taken out, so only
        // terms with other symbolic factors count: taking `f` out of `k` of them saves `k − 1`.
        // (Only products have two factors or more; a product's factors are distinct, the
        // `contains` is a guard.)
        let mut count = self.take_collect();
        for &t in terms {
            let NodeData::Mul(fs) = self.data(t) else {
                continue;
            };
            if fs.iter().filter(|&&f| !is_num(self, f)).count() < 2 {
                continue;
            }
            for (j, &f) in fs.iter().enumerate() {
                if !is_num(self, f) && !fs[..j].contains(&f) {
                    count.add(f, Rational::ONE).expect("a count of terms fits");
                }
            }
        }
        // Most terms first; among equals, the first factor in canonical order (a total order,
        // so the choice does not depend on the order the factors were met).
        let best = count
            .items
            .iter()
            .filter(|&&(_, k)| k.num() >= 2)
            .max_by(|a, b| {
                a.1.num()
                    .cmp(&b.1.num())
                    .then_with(|| self.canonical_cmp(b.0, a.0))
            })
            .map(|&(f, _)| f);
        self.give_collect(count);
        let Some(f) = best else {
            return self.add(terms);
        };
        let mut with = self.take_ids();
        let mut rest = self.take_ids();
        let mut others = self.take_ids();
        for &t in terms {
            let has = match self.data(t) {
                NodeData::Mul(fs) => fs.contains(&f),
                NodeData::Num(_) => false,
                _ => t == f,
            };
            if !has {
                rest.push(t);
                continue;
            }
            let cofactor = match self.data(t) {
                NodeData::Mul(all) => {
                    let at = all
                        .iter()
                        .position(|&g| g == f)
                        .expect("factor of the term");
                    others.clear();
                    others.extend(
                        all.iter()
                            .enumerate()
                            .filter(|&(i, _)| i != at)
                            .map(|(_, &g)| g),
                    );
                    self.mul(&others)
                }
                _ => self.one(),
            };
            with.push(cofactor);
        }
        self.give_ids(others);
        let inner = self.factor_sum(&with);
        self.give_ids(with);
        let product = self.mul2(f, inner);
        let r = if rest.is_empty() {
            product
        } else {
            let rest = self.factor_sum(&rest);
            self.add2(product, rest)
        };
        self.give_ids(rest);
        r
    }
}
