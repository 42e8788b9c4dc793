//! The stages wired together, one entry point each: a frame's fields
//! ([`frame_field`]), its image ([`render_frame`], for a 2D view or a 3D
//! camera, on the CPU or the GPU), its numbers ([`frame_stats`]) and a
//! frame range exported ([`export_sequence`]). The CLI, the editor's
//! session and export all go through these.

mod export;
mod frame;
mod mesh;
mod stats;
mod target;
mod visual_source;

pub use export::{ExportProgress, ExportRequest, ExportRunError, ExportStage, export_sequence};
pub use frame::{
    FieldCache, FieldReuse, RenderOptions, RenderedFrame, render_frame, render_frame_with,
};
pub use mesh::frame_meshes_of;
pub use stats::{FrameStats, frame_stats, water_measure};
pub use target::{Device, Framing, RenderTarget, Renderer};
pub use visual_source::{VisualSource, VisualSourceError};

use std::borrow::Cow;
use std::sync::Arc;

use glam::Vec3;

use crate::fields::{FrameField, ShapeInput, ViewRay, build_shapes, build_shapes_with};
use crate::formats::ReadError;
use crate::params::Params;
use crate::render::View2D;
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

/// The particles frame `index`'s visual state is of, with their radius:
/// its coarse visual particles where it has them, else the simulation's.
pub fn visual_particles(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
) -> Result<(Arc<ParticleFrame>, f32), ReadError> {
    match &visual.coarse {
        Some(c) => Ok((c.particles.clone(), c.radius)),
        None => Ok((sim.frame(index)?, sim.radius())),
    }
}

/// Frame `index`'s values: its keyed parameters at their values there
/// (params::keys), the rest as they are.
pub fn frame_params<'a>(sim: &Simulation, index: usize, params: &'a Params) -> Cow<'a, Params> {
    params.resolved(sim.frame_number(index))
}

/// The fields of frame `index` from its visual state.
pub fn frame_field(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    view: Option<ViewRay>,
) -> Result<FrameField, ReadError> {
    let params = &*frame_params(sim, index, params);
    let (particles, radius) = visual_particles(sim, index, visual)?;
    let shapes = match &visual.coarse {
        None => {
            let history = history_frames(sim, index, params.history_frames as usize)?;
            build_shapes(ShapeInput {
                frame: &particles,
                visual,
                history: &history,
                params,
                radius,
                dimension: sim.dimension(),
                view,
            })
        }
        // The coarse visual particles' effects and body.
        Some(coarse) => {
            let shares = coarse.volume_shares();
            build_shapes_with(
                ShapeInput {
                    frame: &particles,
                    visual,
                    history: &coarse.history,
                    params,
                    radius,
                    dimension: sim.dimension(),
                    view,
                },
                Some(&shares),
            )
        }
    };
    Ok(FrameField::new(shapes, radius, sim.dimension()))
}

/// The default 2D view of the given frames at an image of `width` ×
/// `height`: their particles' box grown by 2R ([`particle_bounds`]) with
/// a margin of 3% of its size, widened to the image's aspect about its
/// centre. `kanagawa render` and `export` frame the frames they render
/// with it, the editor the frames it samples when it opens a simulation,
/// so the same frames are framed alike everywhere.
pub fn default_plane_view(
    sim: &Simulation,
    indices: impl IntoIterator<Item = usize>,
    width: u32,
    height: u32,
) -> Result<View2D, ReadError> {
    let (lo, hi) = particle_bounds(sim, indices)?;
    Ok(plane_view_of(lo.truncate(), hi.truncate(), width, height))
}

/// The default 2D view of a box of particles grown by 2R (see
/// [`default_plane_view`]).
pub fn plane_view_of(lo: glam::Vec2, hi: glam::Vec2, width: u32, height: u32) -> View2D {
    View2D::fit(lo, hi, 0.03, width, height)
}

/// The box around the particles of the given frames, grown by 2R (the
/// reach of a resting particle's field): what a default camera frames.
pub fn particle_bounds(
    sim: &Simulation,
    indices: impl IntoIterator<Item = usize>,
) -> Result<(Vec3, Vec3), ReadError> {
    use rayon::prelude::*;
    // Every frame is read for it: in parallel (a frame's inflate is
    // single-threaded), the first error in frame order reported.
    let indices: Vec<usize> = indices.into_iter().collect();
    let boxes: Vec<Result<(Vec3, Vec3), ReadError>> = indices
        .par_iter()
        .map(|&i| Ok(bounding_box(&sim.frame(i)?.positions)))
        .collect();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for b in boxes {
        let (a, b) = b?;
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return Ok((Vec3::ZERO, Vec3::ZERO));
    }
    let r = Vec3::splat(2.0 * sim.radius());
    Ok((lo - r, hi + r))
}
