//! Where the visual state of computed frames is kept, within a byte budget,
//! so that a sequence of any length fits: checkpoints every `interval`
//! frames, plus the frames used most recently. The interval starts at one
//! (every frame kept, as long as they fit) and doubles whenever the
//! checkpoints outgrow their share of the budget, dropping every other one.
//! A frame that is not kept is computed again from the nearest kept frame
//! before it ([`super::VisualTimeline::get`]).

use std::collections::BTreeMap;
use std::sync::Arc;

use super::VisualFrame;
use crate::sequence::frame_cache::FrameCache;

/// The default byte budget of the visual state of a sequence: 1 GiB.
pub const DEFAULT_STATE_BUDGET: usize = 1 << 30;

/// The share of the budget the checkpoints may take; the rest holds the
/// recently used frames.
const CHECKPOINT_SHARE: f64 = 0.75;

/// How much memory the visual state of a sequence takes, for the editor's
/// status bar and for tools.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StateMemory {
    /// Bytes held by the kept frames (checkpoints and recent ones).
    pub used: usize,
    /// The budget they are kept within.
    pub budget: usize,
    /// Frames between two checkpoints (1: every frame is kept).
    pub interval: usize,
    /// Checkpoints kept.
    pub checkpoints: usize,
}

/// Checkpoints plus recently used frames, within a byte budget.
pub struct StateStore {
    budget: usize,
    interval: usize,
    checkpoints: BTreeMap<usize, Arc<VisualFrame>>,
    checkpoint_bytes: usize,
    recent: FrameCache<usize, VisualFrame>,
}

fn frame_bytes(frame: &VisualFrame) -> usize {
    std::mem::size_of::<VisualFrame>() + frame.heap_bytes()
}

impl StateStore {
    pub fn new(budget: usize) -> Self {
        let recent = budget - (budget as f64 * CHECKPOINT_SHARE) as usize;
        Self {
            budget,
            interval: 1,
            checkpoints: BTreeMap::new(),
            checkpoint_bytes: 0,
            recent: FrameCache::new(recent),
        }
    }

    pub fn memory(&self) -> StateMemory {
        StateMemory {
            used: self.checkpoint_bytes + self.recent.used_bytes(),
            budget: self.budget,
            interval: self.interval,
            checkpoints: self.checkpoints.len(),
        }
    }

    /// Frame `index`, if it is kept.
    pub fn get(&mut self, index: usize) -> Option<Arc<VisualFrame>> {
        match self.checkpoints.get(&index) {
            Some(frame) => Some(frame.clone()),
            None => self.recent.get(&index),
        }
    }

    /// The kept frame nearest before or at `index`.
    pub fn nearest_at_or_before(&mut self, index: usize) -> Option<(usize, Arc<VisualFrame>)> {
        let checkpoint = self
            .checkpoints
            .range(..=index)
            .next_back()
            .map(|(&k, _)| k);
        let recent = self.recent.keys().copied().filter(|&k| k <= index).max();
        let best = checkpoint.max(recent)?;
        self.get(best).map(|frame| (best, frame))
    }

    /// Keeps frame `index`: as a checkpoint when it falls on the interval,
    /// else among the recent frames (evicting the least recently used).
    pub fn insert(&mut self, index: usize, frame: Arc<VisualFrame>) {
        if index.is_multiple_of(self.interval) {
            if !self.checkpoints.contains_key(&index) {
                self.checkpoint_bytes += frame_bytes(&frame);
                self.checkpoints.insert(index, frame);
                self.thin_out();
            }
        } else {
            let bytes = frame_bytes(&frame);
            self.recent.insert(index, frame, bytes);
        }
    }

    /// Doubles the interval until the checkpoints fit their share (at least
    /// the first frame stays).
    fn thin_out(&mut self) {
        let share = (self.budget as f64 * CHECKPOINT_SHARE) as usize;
        while self.checkpoint_bytes > share && self.checkpoints.len() > 1 {
            self.interval *= 2;
            let interval = self.interval;
            let mut freed = 0;
            self.checkpoints.retain(|&k, frame| {
                let keep = k.is_multiple_of(interval);
                if !keep {
                    freed += frame_bytes(frame);
                }
                keep
            });
            self.checkpoint_bytes -= freed;
        }
    }

    /// Forgets frame `from` and every frame after it.
    pub fn truncate(&mut self, from: usize) {
        let mut freed = 0;
        self.checkpoints.retain(|&k, frame| {
            let keep = k < from;
            if !keep {
                freed += frame_bytes(frame);
            }
            keep
        });
        self.checkpoint_bytes -= freed;
        self.recent.retain(|&k| k < from);
    }

    /// Forgets every frame (the state is computed again).
    pub fn clear(&mut self) {
        *self = Self::new(self.budget);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::ParticleState;

    fn frame(particles: usize) -> Arc<VisualFrame> {
        Arc::new(VisualFrame::settled(
            vec![ParticleState::Droplet; particles],
            vec![0.0; particles],
        ))
    }

    #[test]
    fn keeps_every_frame_while_they_fit_then_thins_the_checkpoints() {
        let one = frame_bytes(&frame(1000));
        // Room for 40 checkpoints and ~13 recent frames.
        let mut store = StateStore::new(53 * one + one / 2);
        for k in 0..30 {
            store.insert(k, frame(1000));
        }
        assert_eq!(store.memory().interval, 1);
        assert!((0..30).all(|k| store.get(k).is_some()));
        for k in 30..1000 {
            store.insert(k, frame(1000));
            assert!(store.memory().used <= store.memory().budget, "frame {k}");
        }
        let memory = store.memory();
        assert!(
            memory.interval >= 16 && memory.checkpoints <= 40,
            "{memory:?}"
        );
        // The first frame always stays, so every frame can be recomputed.
        assert!(store.get(0).is_some());
        let (k, _) = store.nearest_at_or_before(517).unwrap();
        assert!(k <= 517 && 517 - k < memory.interval);
        // The most recent frames are kept whatever the interval.
        assert!((990..1000).all(|k| store.get(k).is_some()));
    }
}
