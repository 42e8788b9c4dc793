//! kanagawa: stylized 2D and 3D liquid animations from particle simulations.
//!
//! The core is headless: reading simulations ([`formats`], [`sequence`]),
//! per-frame kinematics ([`kinematics`]), and everything after it. The
//! desktop editor is a thin layer behind the `gui` feature.

pub mod cli;
pub mod coarse;
pub mod export;
pub mod fields;
pub mod formats;
pub mod fuzzing;
#[cfg(feature = "gui")]
pub mod gui;
pub mod kinematics;
pub mod measure;
pub mod palette;
pub mod parallel;
pub mod params;
pub mod pipeline;
pub mod render;
pub mod scenes;
pub mod sequence;
pub mod session;
pub mod solver;
pub mod spatial;
pub mod state;
pub mod synthetic;
pub mod util;
