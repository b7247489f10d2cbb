//! Greedy common-factor extraction from sums, for code that evaluates expressions as written.
//!
//! Canonical forms keep sums of products flat (`θ̇·ẋ·c + θ̇·ẏ·s`), which costs one multiplication
//! per shared factor and term. [`Ctx::factor_common`] rewrites every sum bottom-up: the factor
//! shared by the most terms that have other factors too (at least two; ties by canonical order, so the result does not
//! depend on build order) is taken out, `a·b + a·c + d → a·(b + c) + d`, and both the cofactor
//! sum and the rest are factored again. Each extraction saves one multiplication per extra term;
//! construction never expands products of sums, so the factored form survives.

use crate::hash::HashMap;

/// A bound on [`Ctx::factor_common`]'s passes (each saves a multiplication, so it ends anyway;
/// the shipped systems reach the fixed point in two or three).
const MAX_PASSES: usize = 8;
use crate::node::NodeData;
use crate::{Ctx, Id};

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
        let r = match self.data(e).clone() {
            NodeData::Num(_) | NodeData::Sym(..) => e,
            NodeData::Add(ts) => {
                let new: Vec<Id> = ts.iter().map(|&t| self.factor_pass(t)).collect();
                let mut r = self.factor_sum(new);
                // Grouping can make a factor common that was not (`x·C + y·C` once `C` is
                // collected from `x·c₁ + x·c₂ + y·c₁ + y·c₂`): again until nothing changes, so
                // factoring is idempotent. Each round saves a multiplication, so this ends.
                while let NodeData::Add(ts) = self.data(r).clone() {
                    let again = self.factor_sum(ts.to_vec());
                    if again == r {
                        break;
                    }
                    r = again;
                }
                r
            }
            NodeData::Mul(fs) => {
                let new: Vec<Id> = fs.iter().map(|&f| self.factor_pass(f)).collect();
                if new[..] == fs[..] { e } else { self.mul(&new) }
            }
            NodeData::Pow(b, ex) => {
                let nb = self.factor_pass(b);
                if nb == b { e } else { self.pow(nb, ex) }
            }
            NodeData::Func(f, a) => {
                let na = self.factor_pass(a);
                if na == a { e } else { self.func(f, na) }
            }
        };
        self.factor_memo.insert(e, r);
        r
    }

    /// The non-numeric factors of a term (the term itself when it is not a product).
    fn term_factors(&self, t: Id) -> Vec<Id> {
        match self.data(t) {
            NodeData::Mul(fs) => fs
                .iter()
                .copied()
                .filter(|&f| !matches!(self.data(f), NodeData::Num(_)))
                .collect(),
            NodeData::Num(_) => Vec::new(),
            _ => vec![t],
        }
    }

    fn factor_sum(&mut self, terms: Vec<Id>) -> Id {
        let factors: Vec<Vec<Id>> = terms.iter().map(|&t| self.term_factors(t)).collect();
        let mut count: HashMap<Id, usize> = HashMap::default();
        // A term that is just `f` (times a number) keeps its cost when `f` is taken out, so only
        // terms with other symbolic factors count: taking `f` out of `k` of them saves `k − 1`.
        for fs in factors.iter().filter(|fs| fs.len() >= 2) {
            let mut seen: Vec<Id> = Vec::with_capacity(fs.len());
            for &f in fs {
                if !seen.contains(&f) {
                    seen.push(f);
                    *count.entry(f).or_default() += 1;
                }
            }
        }
        // Most terms first; among equals, the first factor in canonical order.
        let best = count
            .iter()
            .filter(|&(_, &k)| k >= 2)
            .max_by(|a, b| a.1.cmp(b.1).then_with(|| self.canonical_cmp(*b.0, *a.0)))
            .map(|(&f, _)| f);
        let Some(f) = best else {
            return self.add(&terms);
        };
        let mut with = Vec::new();
        let mut rest = Vec::new();
        for (&t, fs) in terms.iter().zip(&factors) {
            if !fs.contains(&f) {
                rest.push(t);
                continue;
            }
            let cofactor = match self.data(t).clone() {
                NodeData::Mul(all) => {
                    let at = all
                        .iter()
                        .position(|&g| g == f)
                        .expect("factor of the term");
                    let others: Vec<Id> = all
                        .iter()
                        .enumerate()
                        .filter(|&(i, _)| i != at)
                        .map(|(_, &g)| g)
                        .collect();
                    self.mul(&others)
                }
                _ => self.one(),
            };
            with.push(cofactor);
        }
        let inner = self.factor_sum(with);
        let product = self.mul2(f, inner);
        if rest.is_empty() {
            product
        } else {
            let rest = self.factor_sum(rest);
            self.add2(product, rest)
        }
    }
}
