//! The accumulator of like terms ([`Ctx::add`](crate::Ctx::add)) and equal bases
//! ([`Ctx::mul`](crate::Ctx::mul)): entries in first-seen order with their summed rational.
//!
//! Most sums and products have a handful of entries, for which a linear scan beats hashing and
//! a hash map's allocations; past [`LINEAR`] entries an index map takes over, so large sums stay
//! linear in their size. The order of entries is the same either way.

use crate::hash::HashMap;
use crate::{Id, Rational, SymError};

/// Entries up to which lookups scan.
const LINEAR: usize = 16;

#[derive(Default)]
pub(crate) struct Collect {
    /// `(entry, coefficient or exponent)`, in the order entries were first met.
    pub(crate) items: Vec<(Id, Rational)>,
    /// Position of each entry once there are more than [`LINEAR`].
    index: HashMap<Id, usize>,
}

impl Collect {
    /// Where `id` is among the entries.
    pub(crate) fn position(&self, id: Id) -> Option<usize> {
        if self.items.len() <= LINEAR {
            self.items.iter().position(|(x, _)| *x == id)
        } else {
            self.index.get(&id).copied()
        }
    }

    /// Adds `r` to the entry `id`, a new entry at the end if there is none.
    pub(crate) fn add(&mut self, id: Id, r: Rational) -> Result<(), SymError> {
        match self.position(id) {
            Some(i) => {
                let acc = &mut self.items[i].1;
                *acc = acc.checked_add(r)?;
            }
            None => {
                self.items.push((id, r));
                let n = self.items.len();
                if n == LINEAR + 1 {
                    self.index
                        .extend(self.items.iter().enumerate().map(|(i, e)| (e.0, i)));
                } else if n > LINEAR + 1 {
                    self.index.insert(id, n - 1);
                }
            }
        }
        Ok(())
    }

    /// Empties it, keeping its storage.
    pub(crate) fn clear(&mut self) {
        self.items.clear();
        self.index.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_in_first_seen_order_below_and_above_the_linear_bound() {
        for n in [3usize, LINEAR, LINEAR + 1, 5 * LINEAR] {
            let mut c = Collect::default();
            // Entries 0..n, each met three times, interleaved.
            for round in 1..=3 {
                for i in (0..n).rev() {
                    c.add(Id(i as u32), Rational::from_int(round)).unwrap();
                }
            }
            let ids: Vec<u32> = c.items.iter().map(|(x, _)| x.0).collect();
            assert_eq!(ids, (0..n as u32).rev().collect::<Vec<_>>());
            assert!(c.items.iter().all(|(_, r)| *r == Rational::from_int(6)));
            assert_eq!(c.position(Id(0)), Some(n - 1));
            assert_eq!(c.position(Id(n as u32)), None);
            c.clear();
            assert!(c.items.is_empty() && c.position(Id(0)).is_none());
        }
    }
}
