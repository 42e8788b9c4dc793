//! Where the visual state of the frames comes from: computed here from the
//! first frame on, or read from a state file that `kanagawa state` wrote
//! (so a render farm's chunks each render their frames without computing
//! the frames before them).

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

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
    /// Computed as the frames are asked for, within the timeline's memory
    /// budget (frames let go are computed again from a checkpoint).
    Computed(Box<Mutex<VisualTimeline>>),
    /// Read, one frame at a time, from a state file of the same inputs.
    File(StateFile),
}

impl VisualSource {
    /// The state computed up to frame `first` (the first frame a job
    /// wants) with `progress(done, total)`, the rest computed as it is
    /// asked for; or, with `state_file`, that file, checked against the
    /// inputs (the simulation, the state parameters and the emitters).
    /// Computed state is kept within `budget` bytes.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        sim: &Arc<Simulation>,
        params: &Params,
        emitters: &[AirEmitter],
        state_file: Option<&Path>,
        first: usize,
        budget: usize,
        cancel: &AtomicBool,
        progress: impl FnMut(usize, usize),
    ) -> Result<Self, VisualSourceError> {
        match state_file {
            Some(path) => Ok(Self::File(StateFile::open_for(
                path, sim, params, emitters,
            )?)),
            None => {
                let mut timeline =
                    VisualTimeline::new(sim.clone(), params, emitters).with_budget(budget);
                timeline.compute_until(first, cancel, progress)?;
                Ok(Self::Computed(Box::new(Mutex::new(timeline))))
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
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .get(index)?),
            Self::File(file) => {
                let particles = sim.frame(index)?.len();
                Ok(Arc::new(file.frame(index, particles)?))
            }
        }
    }
}
