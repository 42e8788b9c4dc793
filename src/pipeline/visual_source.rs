//! Where the visual state of the frames comes from: computed here from the
//! first frame on, or read from a state file that `kanagawa state` wrote
//! (so a render farm's chunks each render their frames without computing
//! the frames before them).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::formats::ReadError;
use crate::params::{AirEmitter, Params};
use crate::sequence::Simulation;
use crate::state::{StateFile, StateFileError, TimelineError, VisualFrame, VisualTimeline};

/// Why the visual state of a frame is not at hand.
#[derive(Debug, thiserror::Error)]
pub enum VisualSourceError {
    #[error(transparent)]
    Timeline(#[from] TimelineError),
    #[error(transparent)]
    File(#[from] StateFileError),
    #[error(transparent)]
    Read(#[from] ReadError),
}

/// The visual state of a simulation's frames.
pub enum VisualSource {
    /// Computed (up to the frames asked for so far).
    Computed(Box<VisualTimeline>),
    /// Read, one frame at a time, from a state file of the same inputs.
    File(StateFile),
}

impl VisualSource {
    /// The state computed up to frame `last` with `progress(done, total)`,
    /// or, with `state_file`, that file, checked against the inputs (the
    /// simulation, the state parameters and the emitters).
    pub fn prepare(
        sim: &Arc<Simulation>,
        params: &Params,
        emitters: &[AirEmitter],
        state_file: Option<&Path>,
        last: usize,
        cancel: &AtomicBool,
        progress: impl FnMut(usize, usize),
    ) -> Result<Self, VisualSourceError> {
        match state_file {
            Some(path) => Ok(Self::File(StateFile::open_for(
                path, sim, params, emitters,
            )?)),
            None => {
                let mut timeline = VisualTimeline::new(sim.clone(), params, emitters);
                timeline.compute_until(last, cancel, progress)?;
                Ok(Self::Computed(Box::new(timeline)))
            }
        }
    }

    /// The visual state of frame `index`.
    pub fn get(
        &self,
        sim: &Simulation,
        index: usize,
    ) -> Result<Arc<VisualFrame>, VisualSourceError> {
        match self {
            Self::Computed(timeline) => Ok(timeline
                .get(index)
                .ok_or(TimelineError::Missing { index })?),
            Self::File(file) => {
                let particles = sim.frame(index)?.len();
                Ok(Arc::new(file.frame(index, particles)?))
            }
        }
    }
}
