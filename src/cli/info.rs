//! `kanagawa info PATH...`: what each input holds.

use std::path::Path;

use clap::Args;
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;

use super::{InputOptions, input_path, progress};
use crate::formats::ReadError;
use crate::sequence::{Provenance, Simulation, bounding_box};

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Folders, patterns (`ParticleData_Fluid_{}.bgeo`, `frame_####.vtk`) or files.
    #[arg(required = true, value_name = "PATH")]
    pub paths: Vec<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputOptions,
}

/// The summary of one input, as `--json` prints it.
#[derive(Debug, Serialize)]
pub struct InputSummary {
    pub path: String,
    pub format: String,
    pub frames: usize,
    pub particles_min: usize,
    pub particles_max: usize,
    pub attributes: Vec<String>,
    pub dimension: String,
    pub radius: f32,
    pub bbox_min: [f32; 3],
    pub bbox_max: [f32; 3],
    #[serde(skip)]
    pub details: Vec<String>,
}

/// Reads every frame of an input (in parallel, one at a time per core) and
/// summarises it.
pub fn summarise(
    path: &str,
    options: &InputOptions,
    show_progress: bool,
) -> Result<InputSummary, ReadError> {
    let sim = Simulation::open(&input_path(path), options.simulation_options())?;
    let info = sim.info();
    let bar = progress::bar(
        sim.len(),
        Path::new(path)
            .file_name()
            .map_or(path.into(), |n| n.to_string_lossy().into_owned()),
    );
    if !show_progress {
        bar.finish_and_clear();
    }
    let per_frame: Vec<(usize, Vec3, Vec3)> = (0..sim.len())
        .into_par_iter()
        .map(|i| {
            let raw = sim.raw_frame(i)?;
            bar.inc(1);
            let (lo, hi) = bounding_box(&raw.positions);
            Ok((raw.len(), lo, hi))
        })
        .collect::<Result<_, ReadError>>()?;
    bar.finish_and_clear();
    let particles_min = per_frame.iter().map(|f| f.0).min().unwrap_or(0);
    let particles_max = per_frame.iter().map(|f| f.0).max().unwrap_or(0);
    let nonempty = per_frame.iter().filter(|f| f.0 > 0);
    let (lo, hi) = nonempty.fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(a, b), f| (a.min(f.1), b.max(f.2)),
    );
    let (lo, hi) = if lo.is_finite() {
        (lo, hi)
    } else {
        (Vec3::ZERO, Vec3::ZERO)
    };
    let mut details = vec![
        format!(
            "frame numbers {}–{}",
            info.frame_numbers[0],
            info.frame_numbers[info.frame_numbers.len() - 1]
        ),
        format!(
            "{} fps ({:?}), radius {} ({:?}), rest density {} ({:?})",
            info.fps,
            info.fps_from,
            info.radius,
            info.radius_from,
            info.rest_density,
            info.rest_density_from
        ),
        format!("dimension from {:?}", info.dimension_from),
    ];
    if info.radius_from == Provenance::Estimated {
        details.push(
            "radius estimated from the number density in the bulk of the first frame \
             (R = V^(1/d)/2, V the volume per particle); give --radius to set it"
                .into(),
        );
    }
    if let Some(path) = &info.settings_file {
        details.push(format!("note: settings from {}", path.display()));
    }
    details.extend(info.warnings.iter().map(|w| format!("note: {w}")));
    Ok(InputSummary {
        path: path.to_string(),
        format: info.format.map_or("memory".into(), |f| f.name().into()),
        frames: sim.len(),
        particles_min,
        particles_max,
        attributes: info.attributes.iter().map(|a| a.name.clone()).collect(),
        dimension: info.dimension.name().into(),
        radius: info.radius,
        bbox_min: lo.to_array(),
        bbox_max: hi.to_array(),
        details: std::iter::once(format!(
            "attributes: {}",
            info.attributes
                .iter()
                .map(|a| a.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ))
        .chain(details)
        .collect(),
    })
}

pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let mut inputs = Vec::new();
    for path in &args.paths {
        inputs.push(summarise(path, &args.input, !args.json)?);
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "inputs": inputs }))?
        );
        return Ok(());
    }
    for s in &inputs {
        println!("{}", s.path);
        println!("  format      {}", s.format);
        println!("  frames      {}", s.frames);
        if s.particles_min == s.particles_max {
            println!("  particles   {}", s.particles_min);
        } else {
            println!("  particles   {} – {}", s.particles_min, s.particles_max);
        }
        println!("  dimension   {}", s.dimension);
        println!("  radius      {}", s.radius);
        println!(
            "  bbox        [{:.4}, {:.4}, {:.4}] – [{:.4}, {:.4}, {:.4}]",
            s.bbox_min[0],
            s.bbox_min[1],
            s.bbox_min[2],
            s.bbox_max[0],
            s.bbox_max[1],
            s.bbox_max[2]
        );
        for d in &s.details {
            println!("  {d}");
        }
    }
    Ok(())
}
