//! What a frame's visual state and water amount to, in numbers: the
//! `stats` command's rows and the editor's timeline plot.

use crate::fields::measure_spacing;
use crate::formats::ReadError;
use crate::params::Params;
use crate::sequence::Simulation;
use crate::state::VisualFrame;

use super::frame_field;

/// The numbers of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameStats {
    /// Particles per state (droplet, concave, bubble, foam).
    pub counts: [usize; 4],
    /// Air carried by all particles, in particle volumes.
    pub air: f64,
    /// Area (2D) or volume (3D) of the water layer in simulation units;
    /// `None` until measured.
    pub water: Option<f64>,
}

impl FrameStats {
    /// The state counts and air of a frame, its water not yet measured.
    pub fn of_state(visual: &VisualFrame) -> Self {
        Self {
            counts: visual.counts(),
            air: visual.total_air(),
            water: None,
        }
    }
}

/// The area (2D) or volume (3D) of frame `index`'s water layer, by the
/// midpoint rule at [`measure_spacing`] particle radii.
pub fn water_measure(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
) -> Result<f64, ReadError> {
    let field = frame_field(sim, index, visual, params, None)?;
    Ok(field.water_measure(measure_spacing(sim.dimension()) * sim.radius()))
}

/// Every number of frame `index`, its water measured.
pub fn frame_stats(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
) -> Result<FrameStats, ReadError> {
    Ok(FrameStats {
        water: Some(water_measure(sim, index, visual, params)?),
        ..FrameStats::of_state(visual)
    })
}
