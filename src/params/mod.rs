//! The parameter table (one definition per parameter, grouped by the stage
//! it invalidates), presets, and air emitters.

pub mod builtin;
pub mod error;
pub mod keys;
pub mod preset;
pub mod table;
pub mod value;

pub use crate::sequence::AirEmitter;
pub use builtin::{BUILTIN_PRESETS, builtin_preset, resolve_preset, shipped_preset};
pub use error::ParamError;
pub use keys::{Interpolation, KeyError, Keys, Track};
pub use preset::{Preset, PresetError, PresetErrorKind, parse_assignment};
pub use table::{BubbleBlend, BubblePop, PARAMS, Params, StreakPlacement, spec};
pub use value::{Choice, ParamGroup, ParamKind, ParamSpec, ParamValue, Rgba};
