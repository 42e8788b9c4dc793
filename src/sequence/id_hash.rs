//! A fast hasher for particle ids. SipHash (std's default) guards against
//! adversarial keys, which ids from a simulation file are not; id lookups
//! sit on hot paths (visual state, droplet trails), where this is ~5× faster.

use std::hash::{BuildHasherDefault, Hasher};

/// Multiplicative (Fibonacci) hashing of a 64-bit key, folded for HashMap.
#[derive(Default, Clone, Copy)]
pub struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_i64(&mut self, id: i64) {
        let h = (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
    fn write_u64(&mut self, id: u64) {
        self.write_i64(id as i64);
    }
}

/// A HashMap keyed by particle id.
pub type IdMap<V> = std::collections::HashMap<i64, V, BuildHasherDefault<IdHasher>>;
