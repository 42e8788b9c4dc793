//! The command line: `kanagawa info`, and the commands of later stages.

mod export;
mod gallery;
mod info;
mod interrupt;
mod mesh;
mod params;
mod progress;
mod render;
mod simulate;
mod state;
mod stats;
mod stylize;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::sequence::{Dimension, SimulationOptions};

#[derive(Parser, Debug)]
#[command(
    name = "kanagawa",
    version,
    about = "Stylized 2D and 3D liquid animations from particle simulations"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Export stylized frames of a 2D simulation as MP4 (H.264), animated GIF or PNG sequence.
    Export(export::ExportArgs),
    /// A contact sheet per shipped preset: its built-in scene and the real data, a few frames each.
    Gallery(gallery::GalleryArgs),
    /// Describe simulations: format, frames, particles, attributes, dimension, radius, bounds.
    Info(info::InfoArgs),
    /// Open the editor on a simulation (a path, a built-in scene name) or the default scene.
    #[cfg(feature = "gui")]
    Edit(EditArgs),
    /// Export the stylized water and foam surfaces of a 3D simulation as triangle meshes: PLY or OBJ per frame, or one USD stage for Blender.
    Mesh(mesh::MeshArgs),
    /// List every parameter: key, default, range, unit and what it does.
    Params(params::ParamsArgs),
    /// Render stylized frames of a 2D or 3D simulation to PNG images.
    Render(render::RenderArgs),
    /// Per frame: particles per state, total air, water area (2D) or volume (3D).
    Stats(stats::StatsArgs),
    /// Simulate a built-in scene with the built-in solver (SPlisHSPlasH-style .bgeo frames).
    Simulate(simulate::SimulateArgs),
    /// Compute the visual state of every frame once into a file, for `render --state` / `export --state` to render any chunk of frames from (render farms).
    State(state::StateArgs),
}

#[cfg(feature = "gui")]
#[derive(Args, Debug, Clone, Default)]
pub struct EditArgs {
    /// A folder, pattern or file, or a built-in scene (wave-2d, fountain-2d, ...). Default: the last one, else the embedded scene.
    #[arg(value_name = "INPUT|SCENE")]
    pub input: Option<String>,
    /// A preset file or shipped preset name.
    #[arg(long, value_name = "PRESET")]
    pub preset: Option<String>,
}

#[cfg(feature = "gui")]
fn edit(args: EditArgs) -> anyhow::Result<()> {
    crate::gui::run(crate::gui::EditorOptions {
        input: args
            .input
            .as_deref()
            .map(crate::session::InputSource::from_argument),
        preset: args.preset,
        ignore_saved: false,
        simulation_cache: None,
    })
}

/// How to read a simulation: overrides of what is read or estimated.
#[derive(Args, Debug, Clone)]
pub struct InputOptions {
    /// Frame rate of the sequence (default: from scene.json, else 25).
    #[arg(long, value_name = "FPS")]
    pub fps: Option<f32>,
    /// Force 2d or 3d (default: 2d when every |z| is below 1e-6 of the extent).
    #[arg(long, value_name = "2d|3d")]
    pub dimension: Option<Dimension>,
    /// Particle radius (default: from scene.json, else estimated from the number density in the bulk of the first frame: R = V^(1/d)/2, V the volume per particle).
    #[arg(long, value_name = "R")]
    pub radius: Option<f32>,
    /// Rest density ρ0 (default: from scene.json, else 1000).
    #[arg(long, value_name = "RHO0")]
    pub rest_density: Option<f32>,
    /// Memory for decoded frames, in MB: the least recently used are read again when needed.
    #[arg(long, value_name = "MB", default_value_t = crate::sequence::DEFAULT_CACHE_BYTES >> 20)]
    pub frame_cache: usize,
}

impl Default for InputOptions {
    fn default() -> Self {
        Self {
            fps: None,
            dimension: None,
            radius: None,
            rest_density: None,
            frame_cache: crate::sequence::DEFAULT_CACHE_BYTES >> 20,
        }
    }
}

impl InputOptions {
    pub fn simulation_options(&self) -> SimulationOptions {
        SimulationOptions {
            fps: self.fps,
            dimension: self.dimension,
            radius: self.radius,
            rest_density: self.rest_density,
            cache_bytes: self.frame_cache.saturating_mul(1 << 20),
        }
    }
}

/// Runs the command line; returns the process exit code.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Export(args)) => export::run(args),
        Some(Command::Gallery(args)) => gallery::run(args),
        Some(Command::Info(args)) => info::run(args),
        Some(Command::Mesh(args)) => mesh::run(args),
        Some(Command::Params(args)) => params::run(args),
        Some(Command::Render(args)) => render::run(args),
        Some(Command::Stats(args)) => stats::run(args),
        Some(Command::Simulate(args)) => simulate::run(args),
        Some(Command::State(args)) => state::run(args),
        #[cfg(feature = "gui")]
        Some(Command::Edit(args)) => edit(args),
        #[cfg(feature = "gui")]
        None => edit(EditArgs::default()),
        #[cfg(not(feature = "gui"))]
        None => {
            use clap::CommandFactory;
            Cli::command().print_help()?;
            Ok(())
        }
    }
}

/// Inputs are paths or patterns; kept as given so patterns survive.
pub(crate) fn input_path(s: &str) -> PathBuf {
    PathBuf::from(s)
}
