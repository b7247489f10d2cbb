//! Deterministic content hashes and the canonical order of nodes.
//!
//! Both depend only on structure and symbol names — never on `Id` numbering, insertion order
//! or a random seed — so canonical forms, CSE schedules and temporary names are reproducible
//! across runs and across the order in which expressions were built.

use std::cmp::Ordering;

use crate::node::NodeData;
use crate::{Ctx, Func, Id, Node, Rational};

/// 64-bit FNV-1a: tiny, fixed and seedless, which is all a structural key needs.
#[derive(Clone, Copy)]
pub(crate) struct Fnv(u64);

impl Fnv {
    pub(crate) fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    pub(crate) fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    pub(crate) fn rational(&mut self, r: Rational) {
        self.bytes(&r.num().to_le_bytes());
        self.bytes(&r.den().to_le_bytes());
    }
    pub(crate) fn finish(self) -> u64 {
        self.0
    }
}

/// Rank of a node kind in the canonical order: numbers first, then symbols, powers, products,
/// function applications and sums (so `2*x*y^2*sin(t)` reads naturally).
fn rank(n: &NodeData) -> u8 {
    match n {
        NodeData::Num(_) => 0,
        NodeData::Sym(..) => 1,
        NodeData::Pow(..) => 2,
        NodeData::Mul(_) => 3,
        NodeData::Func(..) => 4,
        NodeData::Add(_) => 5,
    }
}

impl Ctx {
    /// Content hash of a node about to be interned (children are already interned).
    pub(crate) fn hash_data(&self, d: &NodeData) -> u64 {
        let mut h = Fnv::new();
        h.bytes(&[rank(d)]);
        match d {
            NodeData::Num(r) => h.rational(*r),
            NodeData::Sym(name, kind) => {
                h.bytes(&[*kind as u8]);
                h.bytes(name.as_bytes());
            }
            NodeData::Add(c) | NodeData::Mul(c) => {
                h.u64(c.len() as u64);
                for &x in c.iter() {
                    h.u64(self.hashes[x.index()]);
                }
            }
            NodeData::Pow(b, e) => {
                h.u64(self.hashes[b.index()]);
                h.rational(*e);
            }
            NodeData::Func(f, a) => {
                h.bytes(&[f.tag()]);
                if let Func::Stumpff(k) = f {
                    h.bytes(&[*k]);
                }
                h.u64(self.hashes[a.index()]);
            }
        }
        h.finish()
    }

    /// The canonical total order on nodes: kind rank; numbers by value, symbols by name, other
    /// nodes by content hash, ties (hash collisions) broken by a deep structural comparison.
    pub fn canonical_cmp(&self, a: Id, b: Id) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        let (da, db) = (self.data(a), self.data(b));
        rank(da).cmp(&rank(db)).then_with(|| match (da, db) {
            (NodeData::Num(x), NodeData::Num(y)) => x.cmp(y),
            (NodeData::Sym(x, kx), NodeData::Sym(y, ky)) => x.cmp(y).then(kx.cmp(ky)),
            _ => self.hashes[a.index()]
                .cmp(&self.hashes[b.index()])
                .then_with(|| self.deep_cmp(a, b)),
        })
    }

    fn deep_cmp(&self, a: Id, b: Id) -> Ordering {
        match (self.node(a), self.node(b)) {
            (Node::Add(x), Node::Add(y)) | (Node::Mul(x), Node::Mul(y)) => {
                for (&p, &q) in x.iter().zip(y.iter()) {
                    let o = self.canonical_cmp(p, q);
                    if o != Ordering::Equal {
                        return o;
                    }
                }
                x.len().cmp(&y.len())
            }
            (Node::Pow(x, e), Node::Pow(y, f)) => self.canonical_cmp(x, y).then(e.cmp(&f)),
            (Node::Func(f, x), Node::Func(g, y)) => {
                f.cmp(&g).then_with(|| self.canonical_cmp(x, y))
            }
            _ => Ordering::Equal,
        }
    }

    pub(crate) fn sort_canonical(&self, v: &mut [Id]) {
        v.sort_by(|&a, &b| self.canonical_cmp(a, b));
    }
}
