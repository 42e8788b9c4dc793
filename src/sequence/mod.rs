//! Sequences of frames: discovering them on disk, reading them lazily
//! through a bounded cache, and resolving each frame's particles by id.

pub mod discover;
pub mod frame_cache;
pub mod id_hash;
pub mod particle_frame;
pub mod scene_json;
pub mod simulation;

pub use discover::{Discovered, FrameFile, discover};
pub use particle_frame::{ParticleFrame, VelocitySource};
pub use simulation::{
    AttributeSummary, Simulation, SimulationInfo, SimulationOptions, bounding_box,
    detect_dimension, estimate_radius,
};

/// Whether a simulation is planar or spatial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Dimension {
    #[serde(rename = "2d")]
    Two,
    #[serde(rename = "3d")]
    Three,
}

impl Dimension {
    /// 2 or 3.
    pub fn count(self) -> usize {
        match self {
            Dimension::Two => 2,
            Dimension::Three => 3,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Dimension::Two => "2d",
            Dimension::Three => "3d",
        }
    }
}

impl std::str::FromStr for Dimension {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "2" | "2d" => Ok(Dimension::Two),
            "3" | "3d" => Ok(Dimension::Three),
            _ => Err(format!("dimension must be 2d or 3d, not `{s}`")),
        }
    }
}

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
