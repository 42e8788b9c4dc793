//! A least-recently-used cache of decoded frames with a byte budget, so that
//! a sequence larger than memory is only ever partly resident.

use std::collections::HashMap;
use std::hash::Hash;
use std::sync::Arc;

pub struct FrameCache<K, V> {
    budget_bytes: usize,
    used_bytes: usize,
    tick: u64,
    entries: HashMap<K, Entry<V>>,
}

struct Entry<V> {
    value: Arc<V>,
    bytes: usize,
    last_use: u64,
}

impl<K: Hash + Eq + Clone, V> FrameCache<K, V> {
    pub fn new(budget_bytes: usize) -> Self {
        Self {
            budget_bytes,
            used_bytes: 0,
            tick: 0,
            entries: HashMap::new(),
        }
    }

    pub fn get(&mut self, key: &K) -> Option<Arc<V>> {
        self.tick += 1;
        let tick = self.tick;
        self.entries.get_mut(key).map(|e| {
            e.last_use = tick;
            e.value.clone()
        })
    }

    /// Inserts a value, evicting the least recently used entries until the
    /// budget holds (the newest entry always stays, even if over budget).
    pub fn insert(&mut self, key: K, value: Arc<V>, bytes: usize) {
        self.tick += 1;
        if let Some(old) = self.entries.insert(
            key.clone(),
            Entry {
                value,
                bytes,
                last_use: self.tick,
            },
        ) {
            self.used_bytes -= old.bytes;
        }
        self.used_bytes += bytes;
        while self.used_bytes > self.budget_bytes && self.entries.len() > 1 {
            let oldest = self
                .entries
                .iter()
                .filter(|(k, _)| **k != key)
                .min_by_key(|(_, e)| e.last_use)
                .map(|(k, _)| k.clone())
                .expect("more than one entry");
            let removed = self.entries.remove(&oldest).expect("entry exists");
            self.used_bytes -= removed.bytes;
        }
    }

    pub fn used_bytes(&self) -> usize {
        self.used_bytes
    }
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    pub fn contains(&self, key: &K) -> bool {
        self.entries.contains_key(key)
    }
    /// Keeps only the entries whose key passes `keep`.
    pub fn retain(&mut self, mut keep: impl FnMut(&K) -> bool) {
        let mut freed = 0;
        self.entries.retain(|k, e| {
            let kept = keep(k);
            if !kept {
                freed += e.bytes;
            }
            kept
        });
        self.used_bytes -= freed;
    }
    /// The keys held, in no particular order (without touching their use).
    pub fn keys(&self) -> impl Iterator<Item = &K> {
        self.entries.keys()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evicts_least_recently_used_within_budget() {
        let mut cache = FrameCache::new(30);
        cache.insert(1, Arc::new("a"), 10);
        cache.insert(2, Arc::new("b"), 10);
        cache.insert(3, Arc::new("c"), 10);
        assert!(cache.get(&1).is_some()); // 1 is now newer than 2
        cache.insert(4, Arc::new("d"), 10);
        assert!(!cache.contains(&2));
        assert!(cache.contains(&1) && cache.contains(&3) && cache.contains(&4));
        assert_eq!(cache.used_bytes(), 30);
        cache.insert(5, Arc::new("huge"), 100);
        assert_eq!(cache.len(), 1);
        assert!(cache.contains(&5));
    }
}
