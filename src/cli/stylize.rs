//! What `render` and `stats` share: opening an input with a preset, the
//! frame range, and computing the visual state with a progress bar.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, bail};
use clap::Args;

use super::{InputOptions, input_path, progress};
use crate::params::{Preset, resolve_preset};
use crate::sequence::Simulation;
use crate::state::VisualTimeline;

#[derive(Args, Debug, Clone)]
pub struct StylizeArgs {
    /// A simulation: folder, pattern (`ParticleData_Fluid_{}.bgeo`) or file.
    #[arg(value_name = "INPUT")]
    pub input: String,
    /// A preset file, or the name of a shipped one (wave-2d, fountain-2d, bubbles-2d, rain-2d, splash-2d, wave-3d, fountain-3d, bubbles-3d).
    #[arg(long, value_name = "PRESET")]
    pub preset: String,
    /// Frames to process, by the numbers in the file names: `A..B` (inclusive), `A..`, `..B` or `A`.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<String>,
    /// Override a parameter of the preset, e.g. `--set kappa_star=2 --set water_fill=#204080` (see `kanagawa params`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    #[command(flatten)]
    pub input_options: InputOptions,
}

/// An opened simulation with its preset and the frame indices to process.
pub struct Job {
    pub sim: Arc<Simulation>,
    pub preset: Preset,
    pub indices: std::ops::RangeInclusive<usize>,
}

/// Parses `A..B`, `A..`, `..B` or `A` into an inclusive range of numbers.
pub fn parse_range(text: &str) -> anyhow::Result<(Option<i64>, Option<i64>)> {
    let parse = |s: &str| -> anyhow::Result<Option<i64>> {
        let s = s.trim();
        if s.is_empty() {
            Ok(None)
        } else {
            s.parse::<i64>()
                .map(Some)
                .with_context(|| format!("`{s}` is not a frame number"))
        }
    };
    match text.split_once("..") {
        Some((a, b)) => Ok((parse(a)?, parse(b.trim_start_matches('='))?)),
        None => {
            let n = parse(text)?;
            Ok((n, n))
        }
    }
}

impl StylizeArgs {
    pub fn open(&self) -> anyhow::Result<Job> {
        let mut preset = resolve_preset(&self.preset)?;
        for text in &self.overrides {
            let (key, value) = crate::params::parse_assignment(text)
                .map_err(|e| anyhow::anyhow!("--set {text}: {e}"))?;
            preset.values.insert(key, value);
        }
        let sim = Arc::new(Simulation::open(
            &input_path(&self.input),
            self.input_options.simulation_options(),
        )?);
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
        let (first, last) = match &self.frames {
            Some(text) => {
                let (a, b) = parse_range(text)?;
                let a = a.unwrap_or(numbers[0]);
                let b = b.unwrap_or(numbers[numbers.len() - 1]);
                if a > b {
                    bail!("--frames {text}: the first frame is after the last");
                }
                let first = numbers.iter().position(|&n| n >= a);
                let last = numbers.iter().rposition(|&n| n <= b);
                match (first, last) {
                    (Some(f), Some(l)) if f <= l => (f, l),
                    _ => bail!(
                        "--frames {text}: the sequence has frames {}–{} only",
                        numbers[0],
                        numbers[numbers.len() - 1]
                    ),
                }
            }
            None => (0, numbers.len() - 1),
        };
        Ok(Job {
            sim,
            preset,
            indices: first..=last,
        })
    }
}

impl Job {
    /// The preset's air emitters, or the scene's when the preset has none.
    pub fn emitters(&self) -> Vec<crate::params::AirEmitter> {
        if self.preset.emitters.is_empty() {
            self.sim.info().air_emitters.clone()
        } else {
            self.preset.emitters.clone()
        }
    }

    pub fn params(&self) -> crate::params::Params {
        self.preset.params(self.sim.dimension())
    }

    /// Computes the visual state up to the last frame of the range.
    pub fn visual_state(&self) -> anyhow::Result<VisualTimeline> {
        let mut timeline = VisualTimeline::new(self.sim.clone(), &self.params(), &self.emitters());
        let last = *self.indices.end();
        let bar = progress::bar(last + 1, "visual state");
        let never = AtomicBool::new(false);
        timeline.compute_until(last, &never, |done, _| bar.set_position(done as u64))?;
        bar.finish_and_clear();
        Ok(timeline)
    }
}
