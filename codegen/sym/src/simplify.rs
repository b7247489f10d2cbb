//! Simplification to a canonical normal form.

use crate::{Ctx, Id};

impl Ctx {
    /// Canonical simplified form (construction-time canonicalisation for now).
    pub fn simplify(&mut self, e: Id) -> Id {
        e
    }

    /// Whether `e` simplifies to 0.
    pub fn is_zero(&mut self, e: Id) -> bool {
        let s = self.simplify(e);
        self.is_zero_num(s)
    }
}
