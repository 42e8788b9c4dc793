//! One 3D frame's stylized surfaces as meshes (for `kanagawa mesh`).

use crate::export::mesh::{FrameMeshes, frame_meshes};
use crate::formats::ReadError;
use crate::params::Params;
use crate::render::AirIndex;
use crate::sequence::Simulation;
use crate::state::VisualFrame;

use super::frame_field;

/// The water and foam meshes of frame `index` of a 3D simulation from its
/// visual state. No camera: the concave crests are carved along the
/// particles' velocity (the view-free form of Eq. 8), as a mesh is seen
/// from anywhere.
pub fn frame_meshes_of(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
) -> Result<FrameMeshes, ReadError> {
    let params = &*super::frame_params(sim, index, params);
    let field = frame_field(sim, index, visual, params, None)?;
    let (particles, radius) = super::visual_particles(sim, index, visual)?;
    let air = AirIndex::new(&particles, visual, radius, params);
    Ok(frame_meshes(&field, &air, params))
}
