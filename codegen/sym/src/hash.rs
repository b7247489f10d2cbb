//! A fast, fixed hasher for the core's maps (keys are node ids and node data, never input an
//! adversary controls): the multiply-rotate scheme of rustc's `FxHasher`. SipHash was a fifth of
//! the time of building the N = 12 trailer's model.

use std::hash::{BuildHasherDefault, Hasher};

/// `std`'s `HashMap` with [`FxHasher`].
pub type HashMap<K, V> = std::collections::HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// `std`'s `HashSet` with [`FxHasher`].
pub type HashSet<K> = std::collections::HashSet<K, BuildHasherDefault<FxHasher>>;

/// One word of state; each write folds a word in with a rotate, xor and multiply.
#[derive(Clone, Copy, Default)]
pub struct FxHasher {
    hash: u64,
}

const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl FxHasher {
    #[inline]
    fn add(&mut self, word: u64) {
        self.hash = (self.hash.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.add(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut w = [0u8; 8];
            w[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(w));
        }
    }

    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }

    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.add(u64::from(i));
    }

    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }

    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }

    #[inline]
    fn finish(&self) -> u64 {
        self.hash
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::{BuildHasher, Hash};

    #[test]
    fn equal_keys_hash_equal_and_small_changes_spread() {
        let b = BuildHasherDefault::<FxHasher>::default();
        let h = |x: &dyn Fn(&mut FxHasher)| {
            let mut s = b.build_hasher();
            x(&mut s);
            s.finish()
        };
        assert_eq!(h(&|s| (1u32, 2u32).hash(s)), h(&|s| (1u32, 2u32).hash(s)));
        assert_ne!(h(&|s| (1u32, 2u32).hash(s)), h(&|s| (2u32, 1u32).hash(s)));
        assert_ne!(h(&|s| "ab".hash(s)), h(&|s| "ba".hash(s)));
        let mut m: HashMap<u32, u32> = HashMap::default();
        for i in 0..1000 {
            m.insert(i, i * i);
        }
        assert_eq!(m[&999], 998001);
    }
}
