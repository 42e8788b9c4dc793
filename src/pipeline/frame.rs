//! One frame from its visual state to an image: the single entry point the
//! CLI, the editor's preview and export render through.

use std::sync::Arc;

use glam::Vec3;

use crate::fields::{FrameField, ViewRay};
use crate::formats::ReadError;
use crate::parallel::{Cancel, Execution};
use crate::params::Params;
use crate::render::{AirIndex, Camera, KeptGrid, RgbaImage, View2D, render_2d, render_3d_kept};
use crate::sequence::Simulation;
use crate::state::VisualFrame;

use super::frame_field;
use super::target::{
    Device, DeviceImage, Framing, GpuFailure, GpuFraming, GpuOutput, GpuRequest, RenderTarget,
    Renderer,
};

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
    /// 3D: keep the fields and the air index between renders of one frame.
    pub reuse: Option<FieldReuse<'a>>,
    /// A GPU-drawn image stays on the device ([`RenderedFrame::on_device`]):
    /// for a viewport drawn on the same device.
    pub on_device: bool,
}

/// What the GPU made of a frame: its image, or why it could not draw it
/// (the CPU draws it then), or nothing asked of it (the CPU target). The
/// GPU-then-CPU fallback of 2D and 3D, written once.
struct GpuAttempt {
    image: Option<GpuOutput>,
    failure: Option<GpuFailure>,
}

impl GpuAttempt {
    /// Asks `device`'s GPU for the frame's image, framed by `framing`
    /// (`on_device`: left on the device).
    fn new(
        device: Device<'_>,
        field: &FrameField,
        params: &Params,
        (width, height): (u32, u32),
        framing: GpuFraming<'_>,
        on_device: bool,
    ) -> Self {
        let request = GpuRequest {
            field,
            params,
            width,
            height,
            framing,
            on_device,
        };
        match device {
            Device::Cpu => Self {
                image: None,
                failure: None,
            },
            Device::Gpu(gpu) => match gpu.render(&request) {
                Ok(image) => Self {
                    image: Some(image),
                    failure: None,
                },
                Err(why) => Self {
                    image: None,
                    failure: Some(why),
                },
            },
        }
    }

    /// The pixels (empty when left on the device; `None`: the CPU must
    /// draw), the image on the device, who drew it, and why the GPU did
    /// not.
    fn split(
        self,
    ) -> (
        Option<RgbaImage>,
        Option<DeviceImage>,
        Renderer,
        Option<GpuFailure>,
    ) {
        let (pixels, on_device) = match self.image {
            None => (None, None),
            Some(GpuOutput::Pixels(p)) => (Some(p), None),
            Some(GpuOutput::OnDevice(d)) => (Some(RgbaImage::new(0, 0)), Some(d)),
        };
        let drawn_by = if pixels.is_some() {
            Renderer::Gpu
        } else {
            Renderer::Cpu
        };
        (pixels, on_device, drawn_by, self.failure)
    }
}

/// The fields of the last 3D frame rendered, its air index and brick grid
/// (with the bricks sampled so far), kept for the next render of the same
/// frame, visual state and look ([`RenderOptions::reuse`]).
#[derive(Default)]
pub struct FieldCache {
    entry: Option<CachedField>,
}

struct CachedField {
    index: usize,
    state: u64,
    /// The parameters with the camera's set to fixed values: the fields
    /// depend on the camera only through its eye.
    params: Params,
    eye: Vec3,
    field: Arc<FrameField>,
    air: Arc<AirIndex>,
    /// The brick grid over `field`, with the bricks sampled so far.
    grid: Option<KeptGrid>,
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

/// `params` with the camera's parameters at fixed values.
fn without_camera(params: &Params) -> Params {
    let mut p = params.clone();
    p.camera_yaw = 0.0;
    p.camera_pitch = 0.0;
    p.camera_distance = 1.0;
    p.camera_fov = 40.0;
    p.camera_target = [0.5; 3];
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
    let field = frame_field(sim, index, visual, params, None)?;
    if cancel.is_cancelled() {
        return Ok(None);
    }
    let gpu = GpuAttempt::new(
        device,
        &field,
        params,
        (width, height),
        GpuFraming::Plane(view),
        on_device,
    );
    let (gpu_image, device_image, drawn_by, gpu_fallback) = gpu.split();
    let image = gpu_image.unwrap_or_else(|| render_2d(&field, params, width, height, view));
    if cancel.is_cancelled() {
        return Ok(None);
    }
    Ok(Some(RenderedFrame {
        image,
        on_device: device_image,
        field: Arc::new(field),
        drawn_by,
        gpu_fallback,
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
        let air = AirIndex::new(&*sim.frame(index)?, visual, sim.radius(), params);
        Ok((Arc::new(field), Arc::new(air)))
    };
    // The fields, the air index and the CPU's brick grid: kept ones
    // where `reuse` allows, else built for this eye.
    let mut own_grid = None;
    let (field, air, grid) = match options.reuse {
        None => {
            let (field, air) = build()?;
            (field, air, &mut own_grid)
        }
        Some(reuse) => {
            let look = without_camera(params);
            let fits = |c: &CachedField| {
                c.index == index
                    && c.state == reuse.state
                    && c.params == look
                    && (reuse.any_eye || c.eye == eye)
            };
            if !reuse.cache.entry.as_ref().is_some_and(fits) {
                reuse.cache.entry = None; // (its memory is free before the new one is built)
                let (field, air) = build()?;
                reuse.cache.entry = Some(CachedField {
                    index,
                    state: reuse.state,
                    params: look,
                    eye,
                    field,
                    air,
                    grid: None,
                });
            }
            let kept = reuse.cache.entry.as_mut().expect("filled above");
            (kept.field.clone(), kept.air.clone(), &mut kept.grid)
        }
    };
    if cancel.is_cancelled() {
        return Ok(None);
    }
    let framing = GpuFraming::Space {
        air: &air,
        camera: &camera,
    };
    let gpu = GpuAttempt::new(device, &field, params, (width, height), framing, on_device);
    let (gpu_image, device_image, drawn_by, gpu_fallback) = gpu.split();
    // (A fresh grid gives the image a kept one does.)
    let image = match gpu_image {
        Some(image) => Some(image),
        None => render_3d_kept(
            &field,
            &air,
            params,
            &camera,
            width,
            height,
            Execution::Parallel,
            cancel,
            grid,
        ),
    };
    Ok(image.map(|image| RenderedFrame {
        image,
        on_device: device_image,
        field,
        drawn_by,
        gpu_fallback,
    }))
}
