//! The stages wired together: a simulation, its visual-state timeline, and
//! a frame's fields ready to render or measure.

use std::sync::Arc;

use crate::fields::{FrameField, ShapeInput, ViewRay, build_shapes};
use crate::formats::ReadError;
use crate::params::Params;
use crate::sequence::{ParticleFrame, Simulation};
use crate::state::VisualFrame;

/// The earlier frames a droplet skeleton at frame `index` needs, newest first.
pub fn history_frames(
    sim: &Simulation,
    index: usize,
    count: usize,
) -> Result<Vec<Arc<ParticleFrame>>, ReadError> {
    (1..=count.min(index))
        .map(|back| sim.frame(index - back))
        .collect()
}

/// The fields of frame `index` from its visual state.
pub fn frame_field(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    view: Option<ViewRay>,
) -> Result<FrameField, ReadError> {
    let frame = sim.frame(index)?;
    let history = history_frames(sim, index, params.history_frames as usize)?;
    let shapes = build_shapes(ShapeInput {
        frame: &frame,
        visual,
        history: &history,
        params,
        radius: sim.radius(),
        dimension: sim.dimension(),
        view,
    });
    Ok(FrameField::new(shapes, sim.radius(), sim.dimension()))
}
