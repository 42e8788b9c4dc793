//! Sequences of frames: discovering them on disk, reading them lazily
//! through a bounded cache, and resolving each frame's particles by id.

pub mod air_emitter;
pub mod discover;
pub mod frame_cache;
pub mod frame_range;
pub mod id_hash;
pub mod particle_frame;
pub mod scene_json;
pub mod simulation;

pub use crate::spatial::{Dimension, ParseDimensionError};
pub use air_emitter::{AirEmitter, AirEmitterError, emitters_in_use};
pub use discover::{Discovered, FrameFile, discover};
pub use frame_range::{FrameRange, FrameRangeError};
pub use particle_frame::{ParticleFrame, VelocitySource};
pub use simulation::{
    AttributeSummary, DEFAULT_CACHE_BYTES, Simulation, SimulationInfo, SimulationOptions,
    bounding_box, detect_dimension, estimate_radius,
};

/// Where a simulation setting came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Provenance {
    /// Given by the user.
    Given,
    /// From a SPlisHSPlasH `scene.json` beside the frames.
    SceneFile,
    /// Estimated from the first frame.
    Estimated,
    Default,
}
