//! What a rendered image shows and who draws it: one description for the
//! CLI, the editor's preview and export.

use glam::Vec3;

use crate::render::{FrameRenderer, View2D};

/// What the image shows of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Framing {
    /// A 2D view rectangle.
    Plane(View2D),
    /// A 3D scene in this box, seen by the orbit camera of the look
    /// parameters (`camera_yaw`, `camera_pitch`, `camera_distance`, ...).
    Space { min: Vec3, max: Vec3 },
}

/// Who draws the image.
#[derive(Clone, Copy, Default)]
pub enum Device<'a> {
    /// The CPU renderers: the reference, and what export uses.
    #[default]
    Cpu,
    /// The GPU renderers (2D and 3D behind one [`FrameRenderer`]); a
    /// frame they cannot draw falls back to the CPU.
    Gpu(&'a dyn FrameRenderer),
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
