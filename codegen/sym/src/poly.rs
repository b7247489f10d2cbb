//! Sparse Laurent polynomials over numbered atoms with exact coefficients.

use std::collections::BTreeMap;

use crate::{Rational, SymError};

/// A monomial: `(atom, exponent)` pairs sorted by atom, exponents non-zero (negative allowed).
pub(crate) type Mono = Vec<(u32, i32)>;

/// `Σ c·m` keyed by monomial. Zero coefficients are never stored.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub(crate) struct Poly {
    pub(crate) terms: BTreeMap<Mono, Rational>,
}

pub(crate) fn mono_mul(a: &Mono, b: &Mono) -> Result<Mono, SymError> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        if j == b.len() || (i < a.len() && a[i].0 < b[j].0) {
            out.push(a[i]);
            i += 1;
        } else if i == a.len() || b[j].0 < a[i].0 {
            out.push(b[j]);
            j += 1;
        } else {
            let e = a[i].1.checked_add(b[j].1).ok_or(SymError::Overflow)?;
            if e != 0 {
                out.push((a[i].0, e));
            }
            i += 1;
            j += 1;
        }
    }
    Ok(out)
}

impl Poly {
    pub(crate) fn constant(c: Rational) -> Poly {
        Poly::term(Vec::new(), c)
    }

    pub(crate) fn one() -> Poly {
        Poly::constant(Rational::ONE)
    }

    pub(crate) fn term(m: Mono, c: Rational) -> Poly {
        let mut p = Poly::default();
        if !c.is_zero() {
            p.terms.insert(m, c);
        }
        p
    }

    pub(crate) fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    pub(crate) fn is_one(&self) -> bool {
        self.as_const() == Some(Rational::ONE)
    }

    pub(crate) fn as_const(&self) -> Option<Rational> {
        match self.terms.len() {
            0 => Some(Rational::ZERO),
            1 => self.terms.get(&Vec::new()).copied(),
            _ => None,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.terms.len()
    }

    pub(crate) fn add_term(&mut self, m: Mono, c: Rational) -> Result<(), SymError> {
        if c.is_zero() {
            return Ok(());
        }
        match self.terms.get_mut(&m) {
            Some(acc) => {
                *acc = acc.checked_add(c)?;
                if acc.is_zero() {
                    self.terms.remove(&m);
                }
            }
            None => {
                self.terms.insert(m, c);
            }
        }
        Ok(())
    }

    pub(crate) fn add(&self, o: &Poly) -> Result<Poly, SymError> {
        let (big, small) = if self.len() >= o.len() {
            (self, o)
        } else {
            (o, self)
        };
        let mut r = big.clone();
        for (m, c) in &small.terms {
            r.add_term(m.clone(), *c)?;
        }
        Ok(r)
    }

    pub(crate) fn scale(&self, k: Rational) -> Result<Poly, SymError> {
        if k.is_zero() {
            return Ok(Poly::default());
        }
        let mut r = Poly::default();
        for (m, c) in &self.terms {
            r.terms.insert(m.clone(), c.checked_mul(k)?);
        }
        Ok(r)
    }

    pub(crate) fn mul(&self, o: &Poly) -> Result<Poly, SymError> {
        let mut r = Poly::default();
        for (ma, ca) in &self.terms {
            for (mb, cb) in &o.terms {
                r.add_term(mono_mul(ma, mb)?, ca.checked_mul(*cb)?)?;
            }
        }
        Ok(r)
    }

    pub(crate) fn mul_mono(&self, m: &Mono, k: Rational) -> Result<Poly, SymError> {
        let mut r = Poly::default();
        for (ma, ca) in &self.terms {
            r.add_term(mono_mul(ma, m)?, ca.checked_mul(k)?)?;
        }
        Ok(r)
    }
}
