//! The visual state of a whole sequence, computed frame by frame from the
//! first and kept per frame. A change of a state parameter (or of the air
//! emitters) invalidates it from the first frame; shape and look changes
//! leave it alone.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use super::VisualFrame;
use super::machine::{StepInput, step};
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
    /// Asked for a frame past the computed prefix (a caller's bug, reported
    /// instead of a panic).
    #[error("the visual state of frame index {index} has not been computed")]
    Missing { index: usize },
}

pub struct VisualTimeline {
    sim: Arc<Simulation>,
    params: Params,
    emitters: Vec<AirEmitter>,
    frames: Vec<Arc<VisualFrame>>,
    execution: Execution,
}

fn same_state_params(a: &Params, b: &Params) -> bool {
    PARAMS
        .iter()
        .filter(|s| s.group == ParamGroup::State)
        .all(|s| a.get(s.key) == b.get(s.key))
}

impl VisualTimeline {
    pub fn new(sim: Arc<Simulation>, params: &Params, emitters: &[AirEmitter]) -> Self {
        Self {
            sim,
            params: params.clone(),
            emitters: emitters.to_vec(),
            frames: Vec::new(),
            execution: Execution::Parallel,
        }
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
        self.frames.len()
    }
    pub fn get(&self, index: usize) -> Option<Arc<VisualFrame>> {
        self.frames.get(index).cloned()
    }

    /// Takes new parameters; returns true when the state had to be dropped
    /// (a state parameter or the emitters changed).
    pub fn set_params(&mut self, params: &Params, emitters: &[AirEmitter]) -> bool {
        let invalid = !same_state_params(&self.params, params) || self.emitters != emitters;
        self.params = params.clone();
        self.emitters = emitters.to_vec();
        if invalid {
            self.frames.clear();
        }
        invalid
    }

    /// Computes the next frame's state; `None` when every frame is done.
    pub fn step(&mut self) -> Result<Option<usize>, TimelineError> {
        let k = self.frames.len();
        if k >= self.sim.len() {
            return Ok(None);
        }
        let frame = self.sim.frame(k)?;
        let kinematics = Kinematics::compute_with(
            KinematicsInput {
                positions: &frame.positions,
                velocities: &frame.velocities,
                dimension: self.sim.dimension(),
                radius: self.sim.radius(),
                rest_density: self.sim.info().rest_density,
            },
            &self.params.kinematics(),
            self.execution,
        );
        let previous_frame = if k > 0 {
            Some(self.sim.frame(k - 1)?)
        } else {
            None
        };
        let dt = if k > 0 {
            self.sim.time(k) - self.sim.time(k - 1)
        } else {
            1.0 / self.sim.fps()
        };
        let visual = step(StepInput {
            frame_index: k,
            frame: &frame,
            kinematics: &kinematics,
            previous: previous_frame
                .as_deref()
                .map(|f| (f, self.frames[k - 1].as_ref())),
            dt,
            radius: self.sim.radius(),
            rest_density: self.sim.info().rest_density,
            dimension: self.sim.dimension(),
            params: &self.params,
            emitters: &self.emitters,
            execution: self.execution,
        });
        self.frames.push(Arc::new(visual));
        Ok(Some(k))
    }

    /// Computes the state up to and including frame `index`, reporting
    /// `(done, total)` after each frame; stops early when `cancel` is set.
    pub fn compute_until(
        &mut self,
        index: usize,
        cancel: &AtomicBool,
        mut progress: impl FnMut(usize, usize),
    ) -> Result<Arc<VisualFrame>, TimelineError> {
        let index = index.min(self.sim.len().saturating_sub(1));
        while self.frames.len() <= index {
            if cancel.load(Ordering::Relaxed) {
                return Err(TimelineError::Cancelled);
            }
            self.step()?;
            progress(self.frames.len(), index + 1);
        }
        Ok(self.frames[index].clone())
    }
}
