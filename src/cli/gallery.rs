//! `kanagawa gallery`: a contact sheet per shipped preset — the preset on
//! its own built-in scene (simulated once, then cached) and on every real
//! simulation of its dimension found in a data folder — so anyone can see
//! what every preset does to every input with one command.
//!
//! A sheet has one row per sequence and one column per sampled frame (a
//! quarter, half, three quarters and the end of the sequence); the README's
//! gallery section says which row is which.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use clap::Args;

use super::render::{FrameRenderer, parse_size};
use super::stylize::{Job, StylizeArgs};
use super::{InputOptions, progress};
use crate::params::BUILTIN_PRESETS;
use crate::scenes::{self, SCENES, default_cache_dir};
use crate::sequence::{Dimension, Simulation, SimulationOptions};
use crate::util::RgbaImage;
use crate::util::write_atomically;

#[derive(Args, Debug)]
pub struct GalleryArgs {
    /// Folder for the contact sheets (`<preset>.png`).
    #[arg(long, value_name = "DIR", default_value = "assets/gallery")]
    pub out: PathBuf,
    /// Folder of real simulations (`splishsplash/<name>/partio`); skipped when missing.
    #[arg(long, value_name = "DIR", default_value = "../shared/data")]
    pub data: PathBuf,
    /// Size of one tile.
    #[arg(long, value_name = "WxH", default_value = "480x270")]
    pub tile: String,
    /// Particles of the built-in 2D scenes (3D scenes: a quarter of the paper's count, 1000 to 10000).
    #[arg(long, value_name = "N", default_value_t = 3000)]
    pub particles_2d: usize,
    /// Only these presets (default: every shipped one).
    #[arg(long = "preset", value_name = "PRESET")]
    pub presets: Vec<String>,
}

/// The sampled frames of a sequence of `n` frames.
fn sample_frames(n: usize) -> Vec<usize> {
    let mut out: Vec<usize> = [0.25, 0.5, 0.75, 1.0]
        .iter()
        .map(|f| ((n as f32 * f).round() as usize).clamp(1, n) - 1)
        .collect();
    out.dedup();
    out
}

/// A real sequence of the data folder and the frame rate it was written at.
struct RealSequence {
    path: PathBuf,
    fps: Option<f32>,
}

/// Real sequences of this dimension under `data`: SPlisHSPlasH's
/// (`splishsplash/<name>/partio`, settings from their scene.json), then
/// the MLS-MPM and FLIP runs of `../shared/tools` (`mpm/<name>`,
/// `flip/<name>`: written at 50 fps, the radius estimated), each in
/// alphabetical order.
fn real_sequences(data: &Path, dimension: Dimension) -> Vec<RealSequence> {
    // Folders of `kind` (holding `inner`, where given).
    let folders = |kind: &str, inner: Option<&str>| -> Vec<PathBuf> {
        let Ok(entries) = std::fs::read_dir(data.join(kind)) else {
            return Vec::new();
        };
        let mut out: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| inner.map_or(p.clone(), |i| p.join(i)).is_dir())
            .collect();
        out.sort();
        out
    };
    let splish = folders("splishsplash", Some("partio"))
        .into_iter()
        .map(|path| RealSequence { path, fps: None });
    let others = ["mpm", "flip"].into_iter().flat_map(|kind| {
        folders(kind, None).into_iter().map(|path| RealSequence {
            path,
            fps: Some(50.0),
        })
    });
    splish
        .chain(others)
        .filter(|s| {
            // The dimension as every command sees it (scene.json, else the positions).
            let options = SimulationOptions {
                fps: s.fps,
                ..SimulationOptions::default()
            };
            Simulation::open(&s.path, options).is_ok_and(|sim| sim.dimension() == dimension)
        })
        .collect()
}

/// Pastes `tile` at (x, y) of `sheet`.
fn paste(sheet: &mut RgbaImage, tile: &RgbaImage, x: u32, y: u32) {
    for row in 0..tile.height {
        let src = (row * tile.width * 4) as usize;
        let dst = (((y + row) * sheet.width + x) * 4) as usize;
        let len = (tile.width * 4) as usize;
        sheet.pixels[dst..dst + len].copy_from_slice(&tile.pixels[src..src + len]);
    }
}

pub fn run(args: GalleryArgs) -> anyhow::Result<()> {
    let (tw, th) = parse_size(&args.tile)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let presets: Vec<&str> = if args.presets.is_empty() {
        BUILTIN_PRESETS.iter().map(|(n, _)| *n).collect()
    } else {
        args.presets.iter().map(String::as_str).collect()
    };
    let cancel = AtomicBool::new(false);
    for preset in presets {
        // A preset shows on the scene of its name; the embedded default's
        // look on the embedded default's scene.
        let scene_name = if preset == scenes::DEFAULT_PRESET {
            scenes::DEFAULT_SCENE
        } else {
            preset
        };
        let Some(scene) = SCENES.iter().find(|s| s.name == scene_name) else {
            anyhow::bail!("preset {preset} has no built-in scene of its name");
        };
        let particles = match scene.dimension {
            Dimension::Two => args.particles_2d,
            Dimension::Three => (scene.default_particles / 4)
                .max(scene.default_particles.min(1000))
                .min(10_000),
        };
        let spec = scenes::scene(scene.name, Some(particles), 1)?;
        let bar = progress::bar(spec.frames(), format!("simulating {}", scene.name));
        let own = scenes::simulate_cached(
            &spec,
            &default_cache_dir(),
            |p| bar.set_position(p.frame as u64),
            &cancel,
        )
        .with_context(|| format!("simulating {}", scene.name))?;
        bar.finish_and_clear();
        if let Some(why) = &own.replaced {
            eprintln!("note: {why}");
        }
        let own = own.dir;
        let mut inputs = vec![RealSequence {
            path: own,
            fps: None,
        }];
        inputs.extend(real_sequences(&args.data, scene.dimension));
        let mut rows: Vec<Vec<RgbaImage>> = Vec::new();
        for input in &inputs {
            let stylize = StylizeArgs {
                input: input.path.display().to_string(),
                preset: preset.to_string(),
                frames: None,
                overrides: Vec::new(),
                keys: Vec::new(),
                state: None,
                state_memory: crate::state::DEFAULT_STATE_BUDGET >> 20,
                input_options: InputOptions {
                    fps: input.fps,
                    ..Default::default()
                },
            };
            let job: Job = stylize.open()?;
            let frames = sample_frames(job.sim.len());
            let renderer = FrameRenderer::new(job, tw, th, None, None)?;
            let bar = progress::bar(frames.len(), format!("{preset}: {}", input.path.display()));
            let mut row = Vec::new();
            for &i in &frames {
                row.push(renderer.render(i)?);
                bar.inc(1);
            }
            bar.finish_and_clear();
            rows.push(row);
        }
        let gap = 4;
        let columns = rows.iter().map(Vec::len).max().unwrap_or(0) as u32;
        let width = columns * tw + (columns + 1) * gap;
        let height = rows.len() as u32 * th + (rows.len() as u32 + 1) * gap;
        let mut sheet = RgbaImage::new(width, height);
        for px in sheet.pixels.chunks_exact_mut(4) {
            px.copy_from_slice(&[40, 40, 40, 255]);
        }
        for (r, row) in rows.iter().enumerate() {
            for (c, tile) in row.iter().enumerate() {
                let x = gap + c as u32 * (tw + gap);
                let y = gap + r as u32 * (th + gap);
                paste(&mut sheet, tile, x, y);
            }
        }
        let path = args.out.join(format!("{preset}.png"));
        let png = sheet.to_png().context("encoding the contact sheet")?;
        write_atomically(&path, &png)
            .with_context(|| format!("cannot write {}", path.display()))?;
        let names: Vec<String> = inputs
            .iter()
            .map(|s| {
                let p = &s.path;
                p.file_name()
                    .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
            })
            .collect();
        eprintln!("{}: rows {}", path.display(), names.join(", "));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_spread_over_the_sequence() {
        assert_eq!(sample_frames(100), vec![24, 49, 74, 99]);
        assert_eq!(sample_frames(2), vec![0, 1]);
        assert_eq!(sample_frames(1), vec![0]);
    }
}
