//! What a rendered image shows and who draws it: one description for the
//! CLI, the editor's preview and export.

use glam::Vec3;

use crate::fields::FrameField;
use crate::params::Params;
use crate::render::{AirIndex, Camera, RgbaImage, View2D};

/// What the image shows of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Framing {
    /// A 2D view rectangle.
    Plane(View2D),
    /// A 3D scene in this box, seen by the orbit camera of the look
    /// parameters (`camera_yaw`, `camera_pitch`, `camera_distance`, ...).
    Space { min: Vec3, max: Vec3 },
}

/// Why a GPU renderer did not draw a frame.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GpuFailure {
    /// This build has no GPU renderers.
    #[error("built without the `gpu` feature")]
    NotBuilt,
    /// The renderer could not be built on the device, or failed on this
    /// frame (the GPU error's message).
    #[error("{0}")]
    Gpu(String),
}

/// An image left on the GPU device: `Rgba8Unorm`, sRGB-encoded values
/// premultiplied by alpha, as the editor's viewport draws it (no read-back).
#[cfg(feature = "gpu")]
pub type DeviceImage = std::sync::Arc<crate::render::gpu::GpuImage>;

/// Without the `gpu` feature no image is ever left on a device.
#[cfg(not(feature = "gpu"))]
#[derive(Debug, Clone)]
pub enum DeviceImage {}

/// How a frame the GPU draws is framed: a 2D view, or a 3D camera with
/// the air index of the surface pattern.
#[derive(Clone, Copy)]
pub enum GpuFraming<'a> {
    Plane(View2D),
    Space {
        air: &'a AirIndex,
        camera: &'a Camera,
    },
}

/// One frame for a GPU renderer to draw, 2D or 3D.
#[derive(Clone, Copy)]
pub struct GpuRequest<'a> {
    pub field: &'a FrameField,
    pub params: &'a Params,
    pub width: u32,
    pub height: u32,
    pub framing: GpuFraming<'a>,
    /// Leave the image on the device (a texture for the viewport) instead
    /// of reading its pixels back.
    pub on_device: bool,
}

/// What a GPU renderer drew: the pixels read back, or the image left on
/// the device.
pub enum GpuOutput {
    Pixels(RgbaImage),
    OnDevice(DeviceImage),
}

/// The GPU twins of the CPU renderers, 2D and 3D, behind one request (the
/// editor's preview holds them, built lazily on its device).
pub trait GpuRenderer: Sync {
    /// The frame's image, or why the GPU cannot draw it.
    fn render(&self, request: &GpuRequest<'_>) -> Result<GpuOutput, GpuFailure>;
}

/// Who draws the image.
#[derive(Clone, Copy, Default)]
pub enum Device<'a> {
    /// The CPU renderers: the reference, and what export uses.
    #[default]
    Cpu,
    /// The GPU renderers; a frame they cannot draw falls back to the CPU.
    Gpu(&'a dyn GpuRenderer),
}

impl std::fmt::Debug for Device<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Device::Cpu => "Cpu",
            Device::Gpu(_) => "Gpu",
        })
    }
}

/// Where and how a frame is rendered.
#[derive(Debug, Clone, Copy)]
pub struct RenderTarget<'a> {
    pub framing: Framing,
    pub device: Device<'a>,
}

impl RenderTarget<'_> {
    /// Drawn by the CPU.
    pub fn cpu(framing: Framing) -> Self {
        Self {
            framing,
            device: Device::Cpu,
        }
    }
}

/// Which renderer draws a frame. The CPU renderers are the reference (and
/// what export uses); the GPU ones are their wgpu twins, held to the same
/// images by `tests/gpu2d.rs` and `tests/gpu3d.rs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Renderer {
    #[default]
    Cpu,
    Gpu,
}

impl Renderer {
    pub fn label(self) -> &'static str {
        match self {
            Renderer::Cpu => "CPU",
            Renderer::Gpu => "GPU",
        }
    }
}
