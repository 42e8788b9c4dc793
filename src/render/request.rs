//! One render request and one door for every renderer (DESIGN.md §7): a
//! [`RenderRequest`] (the fields, the look, how the image sees the frame,
//! its size, how the CPU runs, when to stop) and the [`FrameRenderer`]
//! trait the CPU renderers ([`CpuRenderer`], 2D and 3D) and their GPU twins
//! (feature `gpu`) implement, so a caller that falls back from the GPU to
//! the CPU writes that once.

use crate::fields::FrameField;
use crate::parallel::{Cancel, Execution};
use crate::params::Params;
use crate::util::RgbaImage;

use super::camera::Camera;
use super::cpu2d::{View2D, render_2d};
use super::cpu3d::{KeptGrid, render_3d};
use super::pattern::AirIndex;

/// How the image sees the frame: a 2D view rectangle, or a 3D camera with
/// the air index of the surface pattern (DESIGN.md §7, paper §5.3).
#[derive(Clone, Copy)]
pub enum FrameView<'a> {
    Plane(View2D),
    Space {
        camera: &'a Camera,
        air: &'a AirIndex,
    },
}

/// One frame for a renderer to draw, 2D or 3D, on the CPU or the GPU.
/// [`plane`](Self::plane) and [`space`](Self::space) fill in the rest as
/// most callers want it: all cores, never cancelled, no kept grid, the
/// pixels read back.
#[derive(Clone, Copy)]
pub struct RenderRequest<'a> {
    pub field: &'a FrameField,
    pub params: &'a Params,
    pub view: FrameView<'a>,
    pub width: u32,
    pub height: u32,
    /// All cores or one on the CPU (the same image either way); the GPU
    /// ignores it.
    pub execution: Execution,
    /// Stops the render early: [`RenderFailure::Cancelled`], never a
    /// partial image (the CPU 3D ray caster checks it per row of samples).
    pub cancel: Cancel<'a>,
    /// 3D on the CPU: the brick grid kept between renders of these fields
    /// (the same image as a fresh grid, sooner); ignored elsewhere.
    pub kept_grid: Option<&'a KeptGrid>,
    /// Leave the image on the device (a texture for a viewport drawn on
    /// the same device) instead of reading its pixels back; the CPU always
    /// gives pixels.
    pub on_device: bool,
}

impl<'a> RenderRequest<'a> {
    /// A 2D frame seen through `view`.
    pub fn plane(
        field: &'a FrameField,
        params: &'a Params,
        (width, height): (u32, u32),
        view: View2D,
    ) -> Self {
        Self::new(field, params, (width, height), FrameView::Plane(view))
    }

    /// A 3D frame seen by `camera`; `air` holds the particles' states and
    /// air for the surface pattern ([`AirIndex::new`]).
    pub fn space(
        field: &'a FrameField,
        params: &'a Params,
        (width, height): (u32, u32),
        camera: &'a Camera,
        air: &'a AirIndex,
    ) -> Self {
        Self::new(
            field,
            params,
            (width, height),
            FrameView::Space { camera, air },
        )
    }

    fn new(
        field: &'a FrameField,
        params: &'a Params,
        (width, height): (u32, u32),
        view: FrameView<'a>,
    ) -> Self {
        Self {
            field,
            params,
            view,
            width,
            height,
            execution: Execution::Parallel,
            cancel: Cancel::NEVER,
            kept_grid: None,
            on_device: false,
        }
    }
}

/// An image left on the GPU device: `Rgba8Unorm`, sRGB-encoded values
/// premultiplied by alpha, as the editor's viewport draws it (no read-back).
#[cfg(feature = "gpu")]
pub type DeviceImage = std::sync::Arc<super::gpu::GpuImage>;

/// Without the `gpu` feature no image is ever left on a device.
#[cfg(not(feature = "gpu"))]
#[derive(Debug, Clone)]
pub enum DeviceImage {}

/// What a renderer drew: the pixels read back, or the image left on the
/// device ([`RenderRequest::on_device`]).
pub enum RenderOutput {
    Pixels(RgbaImage),
    OnDevice(DeviceImage),
}

impl RenderOutput {
    /// The pixels, unless the image was left on the device.
    pub fn into_pixels(self) -> Option<RgbaImage> {
        match self {
            RenderOutput::Pixels(pixels) => Some(pixels),
            RenderOutput::OnDevice(_) => None,
        }
    }
}

/// Why a GPU renderer did not draw a frame (the CPU can).
#[derive(Debug, Clone, thiserror::Error)]
pub enum GpuFailure {
    /// This build has no GPU renderers.
    #[error("built without the `gpu` feature")]
    NotBuilt,
    /// The renderer could not be built on the device, cannot draw this
    /// kind of frame, or failed on this one (the GPU error's message).
    #[error("{0}")]
    Gpu(String),
}

/// Why a renderer drew no image.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RenderFailure {
    /// The request's [`cancel`](RenderRequest::cancel) was set.
    #[error("cancelled")]
    Cancelled,
    /// The GPU cannot draw the frame; the CPU can.
    #[error(transparent)]
    Gpu(#[from] GpuFailure),
}

#[cfg(feature = "gpu")]
impl From<super::gpu::GpuError> for RenderFailure {
    fn from(error: super::gpu::GpuError) -> Self {
        RenderFailure::Gpu(GpuFailure::Gpu(error.to_string()))
    }
}

/// A renderer of frames: the CPU renderers, the reference, and their GPU
/// twins, 2D and 3D, behind one request.
pub trait FrameRenderer: Sync {
    /// The frame's image, or why there is none.
    fn render(&self, request: &RenderRequest<'_>) -> Result<RenderOutput, RenderFailure>;
}

/// The CPU renderers, 2D ([`cpu2d`](super::cpu2d)) and 3D
/// ([`cpu3d`](super::cpu3d)): the reference the GPU twins are held to, and
/// what export uses. They draw every request (only a cancel stops them).
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuRenderer;

impl FrameRenderer for CpuRenderer {
    fn render(&self, request: &RenderRequest<'_>) -> Result<RenderOutput, RenderFailure> {
        if request.cancel.is_cancelled() {
            return Err(RenderFailure::Cancelled);
        }
        let image = match request.view {
            FrameView::Plane(view) => Some(render_2d(request, view)),
            FrameView::Space { camera, air } => render_3d(request, camera, air),
        };
        image
            .map(RenderOutput::Pixels)
            .ok_or(RenderFailure::Cancelled)
    }
}
