//! Turning a frame's fields into pictures: the CPU 2D renderer, the CPU 3D
//! ray caster with its camera, field grid and surface pattern, the GPU 2D
//! and 3D renderers (feature `gpu`, the CPU renderers' twins), all behind
//! one request and one trait ([`request`]: [`RenderRequest`],
//! [`FrameRenderer`]).

pub mod body_lattice;
pub mod camera;
pub mod cpu2d;
pub mod cpu3d;
#[cfg(feature = "gpu")]
pub mod gpu;
#[cfg(feature = "gpu")]
pub mod gpu2d;
#[cfg(feature = "gpu")]
pub mod gpu3d;
#[cfg(feature = "gpu")]
pub mod gpu_data;
#[cfg(feature = "gpu")]
pub mod gpu_frame;
pub mod grid3d;
pub mod layers2d;
pub mod pattern;
pub mod request;
pub mod srgb;

/// The image the renderers draw into (it lives in [`crate::util`]).
pub use crate::util::RgbaImage;
pub use camera::Camera;
pub use cpu2d::View2D;
pub use cpu3d::KeptGrid;
#[cfg(feature = "gpu")]
pub use gpu::GpuError;
#[cfg(feature = "gpu")]
pub use gpu2d::GpuRenderer2D;
#[cfg(feature = "gpu")]
pub use gpu3d::GpuRenderer3D;
pub use layers2d::{LAYER_PASSES, render_2d_passes};
pub use pattern::AirIndex;
pub use request::{
    CpuRenderer, DeviceImage, FrameRenderer, FrameView, GpuFailure, RenderFailure, RenderOutput,
    RenderRequest,
};
