//! The stages wired together: a simulation, its visual-state timeline, and
//! a frame's fields ready to render or measure.

use std::sync::Arc;

use glam::Vec3;

use crate::fields::{FrameField, ShapeInput, ViewRay, build_shapes};
use crate::formats::ReadError;
use crate::params::Params;
use crate::render::{AirIndex, Camera, RgbaImage, render_3d};
use crate::sequence::{ParticleFrame, Simulation, bounding_box};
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

/// The box around the particles of the given frames, grown by 2R (the
/// reach of a resting particle's field): what a default camera frames.
pub fn particle_bounds(
    sim: &Simulation,
    indices: impl IntoIterator<Item = usize>,
) -> Result<(Vec3, Vec3), ReadError> {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for i in indices {
        let (a, b) = bounding_box(&sim.frame(i)?.positions);
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return Ok((Vec3::ZERO, Vec3::ZERO));
    }
    let r = Vec3::splat(2.0 * sim.radius());
    Ok((lo - r, hi + r))
}

/// Frame `index` of a 3D simulation rendered by the CPU ray caster: its
/// fields built for this camera (the crests of Eq. 8 face the eye) and the
/// particles' air indexed for the surface pattern.
pub fn render_frame_3d(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    camera: &Camera,
    width: u32,
    height: u32,
) -> Result<RgbaImage, ReadError> {
    let field = frame_field(sim, index, visual, params, Some(ViewRay::Eye(camera.eye())))?;
    let frame = sim.frame(index)?;
    let air = AirIndex::new(&frame, visual, sim.radius(), params);
    Ok(render_3d(&field, &air, params, camera, width, height))
}
