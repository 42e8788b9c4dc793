//! Meters of the look, measured on rendered frames: pinholes and hair of
//! the 2D water layer ([`artifacts`]) and the shading roughness of 3D water
//! ([`roughness`]); and the motion of the bubbles along a sequence
//! ([`bubbles`]). They are the definitions the presets are tuned against
//! (issue "The look"; reference scripts in `../shared/tools/`).

pub mod artifacts;
pub mod bubbles;
pub mod mask;
pub mod roughness;

pub use artifacts::{Artifacts, flat_look_overrides, measure_artifacts, water_mask};
pub use bubbles::{BubbleMotion, BubbleTracker};
pub use roughness::{lambert_look_overrides, shading_roughness};
