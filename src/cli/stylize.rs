//! What `render` and `stats` share: opening an input with a preset, the
//! frame range, and computing the visual state with a progress bar.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use clap::Args;

use super::{InputOptions, input_path, progress};
use crate::params::{Preset, resolve_preset};
use crate::pipeline::VisualSource;
use crate::sequence::{FrameRange, Simulation};
use crate::state::DEFAULT_STATE_BUDGET;

#[derive(Args, Debug, Clone)]
pub struct StylizeArgs {
    /// A simulation: folder, pattern (`ParticleData_Fluid_{}.bgeo`) or file.
    #[arg(value_name = "INPUT")]
    pub input: String,
    /// A preset file, or the name of a shipped one (wave-2d, fountain-2d, bubbles-2d, rain-2d, splash-2d, cartoon-2d, wave-3d, fountain-3d, bubbles-3d).
    #[arg(long, value_name = "PRESET")]
    pub preset: String,
    /// Frames to process, by the numbers in the file names: `A..B` (inclusive), `A..`, `..B` or `A`, with an optional step (`1..100:5`: every 5th file), or a list (`3,7,12`). The visual state is computed from the first frame on either way.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Override a parameter of the preset for the whole sequence, e.g. `--set kappa_star=2 --set water_fill=#204080` (see `kanagawa params`); a keyed parameter's keys go.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Key a parameter at a frame number, on top of the preset's keys, e.g. `--key kappa_star@1=2 --key kappa_star@41=8` (linear between keys; a preset's `[keys]` table chooses the interpolation).
    #[arg(long = "key", value_name = "KEY@FRAME=VALUE")]
    pub keys: Vec<String>,
    /// Take the visual state from a state file (`kanagawa state`) of the same simulation, state parameters and air emitters instead of computing it: any chunk of frames renders as in one whole run.
    #[arg(long, value_name = "STATE")]
    pub state: Option<std::path::PathBuf>,
    /// Memory budget of the visual state, in MB: beyond it only checkpoints every few frames and the recently used frames are kept, and the others are computed again from a checkpoint when asked for (same result).
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_STATE_BUDGET >> 20)]
    pub state_memory: usize,
    #[command(flatten)]
    pub input_options: InputOptions,
}

/// An opened simulation with its preset and the frame indices to process.
pub struct Job {
    pub sim: Arc<Simulation>,
    pub preset: Preset,
    pub frames: FrameRange,
    /// `--state`: the state file to read the visual state from.
    pub state: Option<std::path::PathBuf>,
    /// `--state-memory` in bytes.
    pub state_budget: usize,
}

/// `KEY@FRAME=VALUE` of `--key`.
fn parse_key(text: &str) -> anyhow::Result<(&'static str, i64, crate::params::ParamValue)> {
    let usage = || anyhow::anyhow!("--key {text}: expected KEY@FRAME=VALUE, e.g. kappa_star@41=8");
    let (target, value) = text.split_once('=').ok_or_else(usage)?;
    let (key, frame) = target.split_once('@').ok_or_else(usage)?;
    let frame: i64 = frame
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--key {text}: `{frame}` is not a frame number"))?;
    let (key, value) = crate::params::parse_assignment(&format!("{}={value}", key.trim()))
        .map_err(|e| anyhow::anyhow!("--key {text}: {e}"))?;
    Ok((key, frame, value))
}

impl StylizeArgs {
    pub fn open(&self) -> anyhow::Result<Job> {
        let mut preset = resolve_preset(&self.preset)?;
        for text in &self.overrides {
            let (key, value) = crate::params::parse_assignment(text)
                .map_err(|e| anyhow::anyhow!("--set {text}: {e}"))?;
            // One value for the whole sequence: the preset's keys of it go.
            preset.values.insert(key, value);
            preset.keys.clear_track(key);
        }
        for text in &self.keys {
            let (key, frame, value) = parse_key(text)?;
            preset
                .keys
                .set(key, frame, value)
                .map_err(|e| anyhow::anyhow!("--key {text}: {e}"))?;
        }
        let sim = Arc::new(Simulation::open(
            &input_path(&self.input),
            self.input_options.simulation_options(),
        )?);
        if let Some(path) = &sim.info().settings_file {
            eprintln!("note: settings from {}", path.display());
        }
        for warning in &sim.info().warnings {
            eprintln!("note: {warning}");
        }
        if let Some(d) = preset.dimension
            && d != sim.dimension()
        {
            eprintln!(
                "note: preset {} is made for {} scenes; this simulation is {}",
                preset.name,
                d.name(),
                sim.dimension().name()
            );
        }
        let numbers = &sim.info().frame_numbers;
        let frames = match &self.frames {
            Some(text) => FrameRange::parse(text, numbers)
                .map_err(|e| anyhow::anyhow!("--frames {text}: {e}"))?,
            None => FrameRange::all(numbers.len()),
        };
        Ok(Job {
            sim,
            preset,
            frames,
            state: self.state.clone(),
            state_budget: self.state_memory.saturating_mul(1 << 20),
        })
    }
}

impl Job {
    /// The preset's air emitters, or the scene's when the preset has none.
    pub fn emitters(&self) -> Vec<crate::params::AirEmitter> {
        crate::sequence::emitters_in_use(&self.preset.emitters, &self.sim.info().air_emitters)
    }

    pub fn params(&self) -> crate::params::Params {
        self.preset.params(self.sim.dimension())
    }

    /// The visual state: computed up to the first frame of the range (the
    /// rest as it is asked for), or read from `--state`'s file.
    pub fn visual_state(&self) -> anyhow::Result<VisualSource> {
        let first = self.frames.first;
        let bar = progress::bar(first + 1, "visual state");
        let never = AtomicBool::new(false);
        let source = VisualSource::prepare(
            &self.sim,
            &self.params(),
            &self.emitters(),
            self.state.as_deref(),
            first,
            self.state_budget,
            &never,
            |done, _| bar.set_position(done as u64),
        )?;
        bar.finish_and_clear();
        Ok(source)
    }
}
