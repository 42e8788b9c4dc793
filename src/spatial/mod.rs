//! The lowest layer: what every stage shares about space — planar or
//! spatial simulations ([`Dimension`]) and the uniform-grid neighbour
//! search ([`grid`]) used by the readers (to estimate a particle radius),
//! kinematics, the fields, the renderers and the solver's twin.

pub mod components;
pub mod distance;
pub mod grid;

pub use grid::{NeighbourLists, UniformGrid, nearest_neighbour_distances};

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

/// Text that is not a dimension (`2`, `2d`, `3` or `3d`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("dimension must be 2d or 3d, not `{text}`")]
pub struct ParseDimensionError {
    /// The text as given.
    pub text: String,
}

impl std::str::FromStr for Dimension {
    type Err = ParseDimensionError;
    fn from_str(s: &str) -> Result<Self, ParseDimensionError> {
        match s.to_ascii_lowercase().as_str() {
            "2" | "2d" => Ok(Dimension::Two),
            "3" | "3d" => Ok(Dimension::Three),
            _ => Err(ParseDimensionError {
                text: s.to_string(),
            }),
        }
    }
}
