//! One frame from its visual state to an image: the single entry point the
//! CLI, the editor's preview and export render through.

use crate::fields::{FrameField, ViewRay};
use crate::formats::ReadError;
use crate::params::Params;
use crate::render::{AirIndex, Camera, RgbaImage, render_2d, render_3d};
use crate::sequence::Simulation;
use crate::state::VisualFrame;

use super::frame_field;
use super::target::{Device, Framing, GpuFailure, RenderTarget, Renderer2D};

/// A rendered frame with what was made on the way.
pub struct RenderedFrame {
    pub image: RgbaImage,
    /// The fields the image was drawn from (3D: built for the camera, whose
    /// eye the carved crests of Eq. 8 face), for overlays and measurements.
    pub field: FrameField,
    pub drawn_by: Renderer2D,
    /// Why the GPU was asked for and the CPU drew the frame.
    pub gpu_fallback: Option<GpuFailure>,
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
    (width, height): (u32, u32),
) -> Result<RenderedFrame, ReadError> {
    match target.framing {
        Framing::Plane(view) => {
            let field = frame_field(sim, index, visual, params, None)?;
            let (gpu_image, gpu_fallback) = match target.device {
                Device::Cpu => (None, None),
                Device::Gpu(gpu) => match gpu.render_2d(&field, params, width, height, view) {
                    Ok(image) => (Some(image), None),
                    Err(why) => (None, Some(why)),
                },
            };
            let drawn_by = if gpu_image.is_some() {
                Renderer2D::Gpu
            } else {
                Renderer2D::Cpu
            };
            let image = gpu_image.unwrap_or_else(|| render_2d(&field, params, width, height, view));
            Ok(RenderedFrame {
                image,
                field,
                drawn_by,
                gpu_fallback,
            })
        }
        Framing::Space { min, max } => {
            let camera = Camera::from_params(params, min, max, width, height);
            let field = frame_field(sim, index, visual, params, Some(ViewRay::Eye(camera.eye())))?;
            let frame = sim.frame(index)?;
            let air = AirIndex::new(&frame, visual, sim.radius(), params);
            let (gpu_image, gpu_fallback) = match target.device {
                Device::Cpu => (None, None),
                Device::Gpu(gpu) => {
                    match gpu.render_3d(&field, &air, params, &camera, width, height) {
                        Ok(image) => (Some(image), None),
                        Err(why) => (None, Some(why)),
                    }
                }
            };
            let drawn_by = if gpu_image.is_some() {
                Renderer2D::Gpu
            } else {
                Renderer2D::Cpu
            };
            let image = gpu_image
                .unwrap_or_else(|| render_3d(&field, &air, params, &camera, width, height));
            Ok(RenderedFrame {
                image,
                field,
                drawn_by,
                gpu_fallback,
            })
        }
    }
}
