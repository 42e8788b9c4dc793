//! One frame from its visual state to an image: the single entry point the
//! CLI, the editor's preview and export render through.

use std::sync::Arc;

use glam::Vec3;

use crate::fields::{FrameField, ViewRay};
use crate::formats::ReadError;
use crate::parallel::Cancel;
use crate::params::{PARAMS, ParamGroup, Params};
use crate::render::{
    AirIndex, Camera, CpuRenderer, DeviceImage, FrameRenderer, GpuFailure, KeptGrid, RenderFailure,
    RenderOutput, RenderRequest, RgbaImage, View2D,
};
use crate::sequence::{Dimension, Simulation};
use crate::state::VisualFrame;

use super::frame_field;
use super::target::{Device, Framing, RenderTarget, Renderer};

/// A rendered frame with what was made on the way.
pub struct RenderedFrame {
    /// The pixels; empty (0×0) when the image was left on the device.
    pub image: RgbaImage,
    /// The image on the GPU device, when [`RenderOptions::on_device`]
    /// asked for it and the GPU drew it.
    pub on_device: Option<DeviceImage>,
    /// The fields the image was drawn from (3D: built for the camera, whose
    /// eye the carved crests of Eq. 8 face, or for an earlier camera when
    /// [`FieldReuse::any_eye`] allowed it), for overlays and measurements.
    pub field: Arc<FrameField>,
    pub drawn_by: Renderer,
    /// Why the GPU was asked for and the CPU drew the frame.
    pub gpu_fallback: Option<GpuFailure>,
}

/// How [`render_frame_with`] renders beyond what [`render_frame`] does.
#[derive(Default)]
pub struct RenderOptions<'a> {
    /// Stops the render early (checked between stages and per row of the
    /// 3D ray caster); a cancelled render gives `Ok(None)`.
    pub cancel: Cancel<'a>,
    /// Keep the fields (3D: and the air index) between renders of one frame.
    pub reuse: Option<FieldReuse<'a>>,
    /// A GPU-drawn image stays on the device ([`RenderedFrame::on_device`]):
    /// for a viewport drawn on the same device.
    pub on_device: bool,
}

/// A frame drawn by its target's device: the pixels (empty, 0×0, when
/// the image was left on the device), the image on the device, who drew
/// it, and why the GPU was asked for and the CPU drew it.
struct Drawn {
    image: RgbaImage,
    on_device: Option<DeviceImage>,
    drawn_by: Renderer,
    gpu_fallback: Option<GpuFailure>,
}

/// The GPU-then-CPU fallback of 2D and 3D, written once over
/// [`FrameRenderer`]: `device`'s GPU draws the request, or the CPU where
/// the GPU cannot (or where the target is the CPU). `None` when cancelled.
fn draw(device: Device<'_>, request: &RenderRequest<'_>) -> Option<Drawn> {
    let gpu = match device {
        Device::Cpu => None,
        Device::Gpu(gpu) => Some(gpu.render(request)),
    };
    let (output, drawn_by, gpu_fallback) = match gpu {
        Some(Ok(output)) => (output, Renderer::Gpu, None),
        Some(Err(RenderFailure::Cancelled)) => return None,
        Some(Err(RenderFailure::Gpu(why))) => {
            (CpuRenderer.render(request).ok()?, Renderer::Cpu, Some(why))
        }
        None => (CpuRenderer.render(request).ok()?, Renderer::Cpu, None),
    };
    let (image, on_device) = match output {
        RenderOutput::Pixels(pixels) => (pixels, None),
        RenderOutput::OnDevice(image) => (RgbaImage::new(0, 0), Some(image)),
    };
    Some(Drawn {
        image,
        on_device,
        drawn_by,
        gpu_fallback,
    })
}

/// The fields of the last frame rendered — in 3D with its air index and
/// brick grid (with the bricks sampled so far) — kept for the next render
/// of the same frame, visual state and field parameters
/// ([`RenderOptions::reuse`]): a change of colour or light, a 2D pan or
/// zoom, or a 3D camera at the same eye draws them again without building
/// them.
#[derive(Default)]
pub struct FieldCache {
    entry: Option<CachedField>,
}

struct CachedField {
    index: usize,
    state: u64,
    /// The parameters the fields and air index were built from
    /// ([`field_inputs`]): the camera, colours and light at fixed values.
    params: Params,
    field: Arc<FrameField>,
    /// 3D: the eye the fields were built for, the air index and the brick
    /// grid over `field` (with the bricks sampled so far). `None`: a 2D
    /// frame's fields, which no view changes.
    space: Option<KeptSpace>,
}

struct KeptSpace {
    eye: Vec3,
    air: Arc<AirIndex>,
    grid: KeptGrid,
}

impl FieldCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the kept fields.
    pub fn clear(&mut self) {
        self.entry = None;
    }
}

/// A [`FieldCache`] for one render.
pub struct FieldReuse<'a> {
    pub cache: &'a mut FieldCache,
    /// The version of the visual state `visual` belongs to (the session's
    /// generation): kept fields of another version are built again.
    pub state: u64,
    /// The kept fields may have been built for another eye: their carved
    /// crests face the earlier camera. Good enough for a coarse image while
    /// the camera moves (the fields take longer than the coarse image); the
    /// full image is asked for without it.
    pub any_eye: bool,
}

/// The look parameters the kept fields depend on: the air index's kernel
/// (the surface pattern's gathered air). The fields themselves depend on
/// the state and shape parameters and the camera's eye only; the brick
/// grid checks its own spacing and layers.
const FIELD_LOOK_KEYS: [&str; 2] = ["pattern_radius", "pattern_weights"];

/// What the kept fields and air index are built from: `params` with every
/// look parameter but [`FIELD_LOOK_KEYS`] at its default — a colour, the
/// light or the camera (whose eye is compared apart) changes the image,
/// not the fields, so it re-shades them instead of building them again.
fn field_inputs(params: &Params) -> Params {
    let mut p = params.clone();
    for spec in PARAMS
        .iter()
        .filter(|s| s.group == ParamGroup::Look && !FIELD_LOOK_KEYS.contains(&s.key))
    {
        p.set(spec.key, spec.kind.default_for(Dimension::Three))
            .expect("a default of the table");
    }
    p
}

/// Frame `index` of `sim` rendered from its visual state: a 2D view or a 3D
/// camera (with the particles' air indexed for the surface pattern), by the
/// CPU renderers or their GPU twins (falling back to the CPU, with the
/// reason, where the GPU cannot draw the frame).
pub fn render_frame(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    target: &RenderTarget,
    size: (u32, u32),
) -> Result<RenderedFrame, ReadError> {
    let frame = render_frame_with(
        sim,
        index,
        visual,
        params,
        target,
        size,
        RenderOptions::default(),
    )?;
    Ok(frame.expect("never cancelled"))
}

/// [`render_frame`], cancellable and reusing fields as `options` say:
/// `Ok(None)` when cancelled. Without options, the same image.
pub fn render_frame_with(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    target: &RenderTarget,
    (width, height): (u32, u32),
    options: RenderOptions<'_>,
) -> Result<Option<RenderedFrame>, ReadError> {
    if options.cancel.is_cancelled() {
        return Ok(None);
    }
    let params = &*super::frame_params(sim, index, params);
    match target.framing {
        Framing::Plane(view) => render_plane(
            sim,
            index,
            visual,
            params,
            target.device,
            (width, height),
            view,
            options,
        ),
        Framing::Space { min, max } => render_space(
            sim,
            index,
            visual,
            params,
            target.device,
            (width, height),
            (min, max),
            options,
        ),
    }
}

/// [`render_frame_with`] of a 2D view.
#[allow(clippy::too_many_arguments)]
fn render_plane(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    device: Device<'_>,
    (width, height): (u32, u32),
    view: View2D,
    options: RenderOptions<'_>,
) -> Result<Option<RenderedFrame>, ReadError> {
    let (cancel, on_device) = (options.cancel, options.on_device);
    // The fields kept where `reuse` allows (a pan, a zoom, a colour), else built.
    let field = match options.reuse {
        None => Arc::new(frame_field(sim, index, visual, params, None)?),
        Some(reuse) => {
            let inputs = field_inputs(params);
            let fits = |c: &CachedField| {
                c.index == index
                    && c.state == reuse.state
                    && c.params == inputs
                    && c.space.is_none()
            };
            if !reuse.cache.entry.as_ref().is_some_and(fits) {
                reuse.cache.entry = None; // (its memory is free before the new one is built)
                let field = Arc::new(frame_field(sim, index, visual, params, None)?);
                reuse.cache.entry = Some(CachedField {
                    index,
                    state: reuse.state,
                    params: inputs,
                    field,
                    space: None,
                });
            }
            reuse
                .cache
                .entry
                .as_ref()
                .expect("filled above")
                .field
                .clone()
        }
    };
    if cancel.is_cancelled() {
        return Ok(None);
    }
    let request = RenderRequest {
        cancel,
        on_device,
        ..RenderRequest::plane(&field, params, (width, height), view)
    };
    let Some(drawn) = draw(device, &request) else {
        return Ok(None);
    };
    if cancel.is_cancelled() {
        return Ok(None);
    }
    Ok(Some(RenderedFrame {
        image: drawn.image,
        on_device: drawn.on_device,
        field,
        drawn_by: drawn.drawn_by,
        gpu_fallback: drawn.gpu_fallback,
    }))
}

/// [`render_frame_with`] of a 3D scene in the box (`min`, `max`): the
/// fields built for the camera's eye or kept from the last render
/// ([`RenderOptions::reuse`]), then the GPU or the CPU ray caster.
#[allow(clippy::too_many_arguments)]
fn render_space(
    sim: &Simulation,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    device: Device<'_>,
    (width, height): (u32, u32),
    (min, max): (Vec3, Vec3),
    options: RenderOptions<'_>,
) -> Result<Option<RenderedFrame>, ReadError> {
    let (cancel, on_device) = (options.cancel, options.on_device);
    let camera = Camera::from_params(params, min, max, width, height);
    let eye = camera.eye();
    let build = || -> Result<(Arc<FrameField>, Arc<AirIndex>), ReadError> {
        let field = frame_field(sim, index, visual, params, Some(ViewRay::Eye(eye)))?;
        let (particles, radius) = super::visual_particles(sim, index, visual)?;
        let air = AirIndex::new(&particles, visual, radius, params);
        Ok((Arc::new(field), Arc::new(air)))
    };
    // The fields, the air index and the CPU's brick grid: kept ones
    // where `reuse` allows, else built for this eye.
    let (field, air, kept_grid) = match options.reuse {
        None => {
            let (field, air) = build()?;
            (field, air, None)
        }
        Some(reuse) => {
            let look = field_inputs(params);
            let fits = |c: &CachedField| {
                c.index == index
                    && c.state == reuse.state
                    && c.params == look
                    && c.space
                        .as_ref()
                        .is_some_and(|k| reuse.any_eye || k.eye == eye)
            };
            if !reuse.cache.entry.as_ref().is_some_and(fits) {
                reuse.cache.entry = None; // (its memory is free before the new one is built)
                let (field, air) = build()?;
                reuse.cache.entry = Some(CachedField {
                    index,
                    state: reuse.state,
                    params: look,
                    space: Some(KeptSpace {
                        eye,
                        grid: KeptGrid::new(field.clone()),
                        air,
                    }),
                    field,
                });
            }
            let kept = reuse.cache.entry.as_ref().expect("filled above");
            let space = kept.space.as_ref().expect("a 3D entry");
            (kept.field.clone(), space.air.clone(), Some(&space.grid))
        }
    };
    if cancel.is_cancelled() {
        return Ok(None);
    }
    // (A fresh grid gives the image a kept one does.)
    let request = RenderRequest {
        cancel,
        on_device,
        kept_grid,
        ..RenderRequest::space(&field, params, (width, height), &camera, &air)
    };
    Ok(draw(device, &request).map(|drawn| RenderedFrame {
        image: drawn.image,
        on_device: drawn.on_device,
        field: field.clone(),
        drawn_by: drawn.drawn_by,
        gpu_fallback: drawn.gpu_fallback,
    }))
}
