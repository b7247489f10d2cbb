//! The hash-consing table: structural key → [`Id`], without a second copy of each node.
//!
//! A map from node data to id would hold every sum's and product's children twice (once in the
//! arena, once in the key) and make each lookup build an owned key. Here the table maps a hash
//! of the node's structure to the first id with that hash, ids with equal hashes are chained
//! through `next`, and a lookup compares a borrowed [`Key`] with the arena's nodes: a hit
//! allocates nothing, a miss allocates the node once.

use crate::hash::{FxHasher, HashMap};
use crate::node::NodeData;
use crate::{Func, Id, Rational, SymbolKind};
use std::hash::Hasher;

/// A node as looked up: like [`NodeData`], children borrowed.
#[derive(Clone, Copy)]
pub(crate) enum Key<'a> {
    Num(Rational),
    Sym(&'a str, SymbolKind),
    Add(&'a [Id]),
    Mul(&'a [Id]),
    Pow(Id, Rational),
    Func(Func, Id),
}

impl Key<'_> {
    /// The key of stored data.
    pub(crate) fn of(d: &NodeData) -> Key<'_> {
        match d {
            NodeData::Num(r) => Key::Num(*r),
            NodeData::Sym(n, k) => Key::Sym(n, *k),
            NodeData::Add(c) => Key::Add(c),
            NodeData::Mul(c) => Key::Mul(c),
            NodeData::Pow(b, e) => Key::Pow(*b, *e),
            NodeData::Func(f, a) => Key::Func(*f, *a),
        }
    }

    /// Owned data for the arena (the one allocation of a new sum or product).
    pub(crate) fn to_data(self) -> NodeData {
        match self {
            Key::Num(r) => NodeData::Num(r),
            Key::Sym(n, k) => NodeData::Sym(n.into(), k),
            Key::Add(c) => NodeData::Add(c.into()),
            Key::Mul(c) => NodeData::Mul(c.into()),
            Key::Pow(b, e) => NodeData::Pow(b, e),
            Key::Func(f, a) => NodeData::Func(f, a),
        }
    }

    /// Whether stored data is this key.
    fn is(self, d: &NodeData) -> bool {
        match (self, d) {
            (Key::Num(a), NodeData::Num(b)) => a == *b,
            (Key::Sym(n, k), NodeData::Sym(m, j)) => n == &**m && k == *j,
            (Key::Add(a), NodeData::Add(b)) | (Key::Mul(a), NodeData::Mul(b)) => a == &b[..],
            (Key::Pow(b, e), NodeData::Pow(c, f)) => b == *c && e == *f,
            (Key::Func(f, a), NodeData::Func(g, b)) => f == *g && a == *b,
            _ => false,
        }
    }

    /// The table's hash (a fast structural hash, unrelated to the content hash).
    pub(crate) fn hash(self) -> u64 {
        let mut h = FxHasher::default();
        let rational = |h: &mut FxHasher, r: Rational| {
            h.write_u64(r.num() as u64);
            h.write_u64((r.num() >> 64) as u64);
            h.write_u64(r.den() as u64);
            h.write_u64((r.den() >> 64) as u64);
        };
        match self {
            Key::Num(r) => {
                h.write_u8(0);
                rational(&mut h, r);
            }
            Key::Sym(n, k) => {
                h.write_u8(1);
                h.write_u8(k as u8);
                h.write(n.as_bytes());
            }
            Key::Add(c) | Key::Mul(c) => {
                h.write_u8(if matches!(self, Key::Add(_)) { 2 } else { 3 });
                h.write_usize(c.len());
                for x in c {
                    h.write_u32(x.0);
                }
            }
            Key::Pow(b, e) => {
                h.write_u8(4);
                h.write_u32(b.0);
                rational(&mut h, e);
            }
            Key::Func(f, a) => {
                h.write_u8(5);
                h.write_u8(f.tag());
                if let Func::Stumpff(k) = f {
                    h.write_u8(k);
                }
                h.write_u32(a.0);
            }
        }
        h.finish()
    }
}

/// End of a chain.
const NONE: u32 = u32::MAX;

/// The table: hash → first id, and per id the next id with the same hash.
#[derive(Default)]
pub(crate) struct Interner {
    heads: HashMap<u64, u32>,
    next: Vec<u32>,
}

impl Interner {
    /// The id of the node `key` (hash `h`) among `nodes`, if interned.
    pub(crate) fn find(&self, nodes: &[NodeData], key: Key<'_>, h: u64) -> Option<Id> {
        let mut i = *self.heads.get(&h)?;
        while i != NONE {
            if key.is(&nodes[i as usize]) {
                return Some(Id(i));
            }
            i = self.next[i as usize];
        }
        None
    }

    /// Records that the node just pushed as `id` has hash `h`.
    pub(crate) fn insert(&mut self, id: Id, h: u64) {
        debug_assert_eq!(id.index(), self.next.len());
        let prev = self.heads.insert(h, id.0).unwrap_or(NONE);
        self.next.push(prev);
    }
}
