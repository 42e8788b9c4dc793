//! The visual state of a whole sequence, computed frame by frame from the
//! first. The frames are kept in a [`StateStore`] within a byte budget
//! (checkpoints every few frames plus the recently used ones), and a frame
//! that was let go is computed again from the nearest kept frame before it:
//! the state is a pure function of the frames and parameters, so it comes
//! out the same as the first time. A change of a state parameter (or of the
//! air emitters) invalidates it from the first frame; shape and look
//! changes leave it alone.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::VisualFrame;
use super::machine::{StepInput, step};
use super::store::{DEFAULT_STATE_BUDGET, StateMemory, StateStore};
use crate::coarse::{CoarsenInput, coarsen};
use crate::formats::ReadError;
use crate::kinematics::{Kinematics, KinematicsInput};
use crate::parallel::Execution;
use crate::params::{AirEmitter, PARAMS, ParamGroup, Params};
use crate::sequence::Simulation;

#[derive(Debug, thiserror::Error)]
pub enum TimelineError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error("cancelled")]
    Cancelled,
    /// Asked for a frame past the end of the sequence (a caller's bug,
    /// reported instead of a panic).
    #[error("frame index {index} is past the end of the sequence")]
    Missing { index: usize },
}

pub struct VisualTimeline {
    sim: Arc<Simulation>,
    params: Params,
    emitters: Vec<AirEmitter>,
    execution: Execution,
    store: StateStore,
    /// Frames computed so far (a prefix of the sequence).
    ready: usize,
    /// The state of frame `ready - 1`, which the next frame steps from.
    head: Option<Arc<VisualFrame>>,
    /// Frames computed again after they were let go.
    recomputed: u64,
}

fn same_state_params(a: &Params, b: &Params) -> bool {
    PARAMS
        .iter()
        .filter(|s| s.group == ParamGroup::State)
        .all(|s| a.get(s.key) == b.get(s.key))
}

/// The first frame of `sim` whose state parameters differ between `a` and
/// `b`, their keys' values at each frame included; `None` when no frame's
/// do.
pub fn first_state_change(a: &Params, b: &Params, sim: &Simulation) -> Option<usize> {
    let (ka, kb) = (
        a.keys.of_group(ParamGroup::State),
        b.keys.of_group(ParamGroup::State),
    );
    if ka.is_empty() && kb.is_empty() {
        return (!same_state_params(a, b)).then_some(0);
    }
    if ka == kb && same_state_params(a, b) {
        return None;
    }
    (0..sim.len()).find(|&k| {
        let n = sim.frame_number(k);
        !same_state_params(&a.at_frame(n), &b.at_frame(n))
    })
}

impl VisualTimeline {
    /// A timeline of `sim`'s frames within the default budget
    /// ([`DEFAULT_STATE_BUDGET`]).
    pub fn new(sim: Arc<Simulation>, params: &Params, emitters: &[AirEmitter]) -> Self {
        Self {
            sim,
            params: params.clone(),
            emitters: emitters.to_vec(),
            execution: Execution::Parallel,
            store: StateStore::new(DEFAULT_STATE_BUDGET),
            ready: 0,
            head: None,
            recomputed: 0,
        }
    }

    /// Keeps the computed frames within `bytes` (the frame being stepped
    /// from is always kept, whatever its size).
    pub fn with_budget(mut self, bytes: usize) -> Self {
        self.store = StateStore::new(bytes);
        self.clear();
        self
    }

    /// Single-threaded computation (the reference for determinism tests).
    pub fn sequential(mut self) -> Self {
        self.execution = Execution::Sequential;
        self
    }

    pub fn simulation(&self) -> &Arc<Simulation> {
        &self.sim
    }
    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn emitters(&self) -> &[AirEmitter] {
        &self.emitters
    }
    /// Frames in the sequence.
    pub fn len(&self) -> usize {
        self.sim.len()
    }
    pub fn is_empty(&self) -> bool {
        self.sim.is_empty()
    }
    /// Frames computed so far (always a prefix of the sequence).
    pub fn ready(&self) -> usize {
        self.ready
    }
    /// The memory the kept frames take and their budget.
    pub fn memory(&self) -> StateMemory {
        self.store.memory()
    }
    /// Frames computed again since the timeline began (let go, then asked
    /// for).
    pub fn recomputed(&self) -> u64 {
        self.recomputed
    }

    /// Takes new parameters; returns true when state had to be dropped: a
    /// state parameter or the emitters changed. A keyed state parameter
    /// whose values change only from some frame on keeps the frames before
    /// it ([`ready`](Self::ready) says how many stay).
    pub fn set_params(&mut self, params: &Params, emitters: &[AirEmitter]) -> bool {
        let from = if self.emitters != emitters {
            Some(0)
        } else {
            first_state_change(&self.params, params, &self.sim)
        };
        self.params = params.clone();
        self.emitters = emitters.to_vec();
        match from {
            Some(k) => {
                self.invalidate_from(k);
                true
            }
            None => false,
        }
    }

    /// Drops the state of frame `k` and every frame after it.
    fn invalidate_from(&mut self, k: usize) {
        if k >= self.ready {
            self.store.truncate(k);
            return;
        }
        match k
            .checked_sub(1)
            .and_then(|last| self.store.nearest_at_or_before(last))
        {
            Some((j, frame)) => {
                self.store.truncate(j + 1);
                self.ready = j + 1;
                self.head = Some(frame);
            }
            None => self.clear(),
        }
    }

    /// Drops every computed frame: the state is computed again from the
    /// first frame.
    pub fn clear(&mut self) {
        self.store.clear();
        self.ready = 0;
        self.head = None;
    }

    /// The state of frame `k` from the state of frame `k - 1` (`None` for
    /// the first frame).
    fn compute(
        &self,
        k: usize,
        previous: Option<&VisualFrame>,
    ) -> Result<VisualFrame, TimelineError> {
        let frame = self.sim.frame(k)?;
        // This frame's state parameters (their keys' values here).
        let params = &*self.params.resolved(self.sim.frame_number(k));
        // The next frame's file is read while this one's state is computed,
        // and the one after it (the next frame's velocities, where the
        // files have none, are differences with it).
        self.sim.prefetch(k + 1);
        self.sim.prefetch(k + 2);
        let previous_frame = if k > 0 {
            Some(self.sim.frame(k - 1)?)
        } else {
            None
        };
        // With an effect radius, the state is of the coarse visual
        // particles, which follow the frame before's clusters.
        let coarse = (params.effect_radius > 1.0).then(|| {
            let before = previous_frame
                .as_deref()
                .zip(previous.and_then(|v| v.coarse.as_deref()));
            Arc::new(coarsen(CoarsenInput {
                frame: &frame,
                previous: before,
                radius: self.sim.radius(),
                effect_radius: params.effect_radius,
                dimension: self.sim.dimension(),
            }))
        });
        let masses = coarse.as_ref().map(|c| c.volume_shares());
        let (particles, radius, before) = match &coarse {
            Some(c) => (
                c.particles.clone(),
                c.radius,
                previous.and_then(|v| v.coarse.as_ref().map(|c| c.particles.clone())),
            ),
            // (A previous state of coarse particles — an effect radius keyed
            // down to 1 here — is of other particles: the state starts afresh.)
            None if previous.is_some_and(|v| v.coarse.is_some()) => {
                (frame.clone(), self.sim.radius(), None)
            }
            None => (frame.clone(), self.sim.radius(), previous_frame.clone()),
        };
        let kinematics = Kinematics::compute_with(
            KinematicsInput {
                positions: &particles.positions,
                velocities: &particles.velocities,
                dimension: self.sim.dimension(),
                radius,
                rest_density: self.sim.info().rest_density,
                masses: masses.as_deref(),
            },
            &params.kinematics(),
            self.execution,
        );
        let dt = if k > 0 {
            self.sim.time(k) - self.sim.time(k - 1)
        } else {
            1.0 / self.sim.fps()
        };
        let mut visual = step(StepInput {
            frame_index: k,
            frame: &particles,
            kinematics: &kinematics,
            previous: before.as_deref().zip(previous),
            dt,
            radius,
            rest_density: self.sim.info().rest_density,
            dimension: self.sim.dimension(),
            params,
            emitters: &self.emitters,
            execution: self.execution,
        });
        visual.coarse = coarse;
        Ok(visual)
    }

    /// Computes the next frame's state; `None` when every frame is done.
    pub fn step(&mut self) -> Result<Option<usize>, TimelineError> {
        let k = self.ready;
        if k >= self.sim.len() {
            return Ok(None);
        }
        let visual = Arc::new(self.compute(k, self.head.as_deref())?);
        self.store.insert(k, visual.clone());
        self.head = Some(visual);
        self.ready = k + 1;
        Ok(Some(k))
    }

    /// Frame `index`'s state if it is at hand, without computing anything.
    pub fn cached(&mut self, index: usize) -> Option<Arc<VisualFrame>> {
        if index + 1 == self.ready {
            return self.head.clone();
        }
        self.store.get(index)
    }

    /// Frame `index`'s state: kept, computed again from the nearest kept
    /// frame before it, or computed for the first time (with the frames
    /// before it).
    pub fn get(&mut self, index: usize) -> Result<Arc<VisualFrame>, TimelineError> {
        self.get_cancellable(index, &AtomicBool::new(false))
    }

    /// [`get`](Self::get), stopping early when `cancel` is set.
    pub fn get_cancellable(
        &mut self,
        index: usize,
        cancel: &AtomicBool,
    ) -> Result<Arc<VisualFrame>, TimelineError> {
        if index >= self.sim.len() {
            return Err(TimelineError::Missing { index });
        }
        if index >= self.ready {
            return self.compute_until(index, cancel, |_, _| {});
        }
        if let Some(frame) = self.cached(index) {
            return Ok(frame);
        }
        // Let go: from the nearest kept frame before it (the first frame
        // is always kept once computed).
        let (mut k, mut frame) = match self.store.nearest_at_or_before(index) {
            Some(found) => found,
            None => {
                let first = Arc::new(self.compute(0, None)?);
                self.recomputed += 1;
                self.store.insert(0, first.clone());
                (0, first)
            }
        };
        while k < index {
            if cancel.load(Ordering::Relaxed) {
                return Err(TimelineError::Cancelled);
            }
            k += 1;
            frame = Arc::new(self.compute(k, Some(&frame))?);
            self.recomputed += 1;
            self.store.insert(k, frame.clone());
        }
        Ok(frame)
    }

    /// Computes the state up to and including frame `index`, reporting
    /// `(done, total)` after each frame; stops early when `cancel` is set.
    pub fn compute_until(
        &mut self,
        index: usize,
        cancel: &AtomicBool,
        mut progress: impl FnMut(usize, usize),
    ) -> Result<Arc<VisualFrame>, TimelineError> {
        if self.sim.is_empty() {
            return Err(TimelineError::Missing { index });
        }
        let index = index.min(self.sim.len() - 1);
        while self.ready <= index {
            if cancel.load(Ordering::Relaxed) {
                return Err(TimelineError::Cancelled);
            }
            self.step()?;
            progress(self.ready, index + 1);
        }
        self.get_cancellable(index, cancel)
    }
}
