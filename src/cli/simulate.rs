//! `kanagawa simulate [SCENE]`: run a built-in scene with the built-in
//! solver and write it as a SPlisHSPlasH-style sequence.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, bail};
use clap::Args;

use super::progress;
use crate::parallel::Execution;
use crate::scenes::{
    self, DEFAULT_PARTICLES, DEFAULT_SCENE, DEFAULT_SECONDS, RunOutcome, SCENES, cache_key,
    default_cache_dir,
};

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// A built-in scene (see --list). Without one: the embedded default, fountain-2d with 3000 particles for 4 s.
    #[arg(value_name = "SCENE")]
    pub scene: Option<String>,
    /// About this many particles (default: the scene's, as in the paper).
    #[arg(long, value_name = "N")]
    pub particles: Option<usize>,
    /// Simulated seconds (default: the scene's).
    #[arg(long, value_name = "S")]
    pub seconds: Option<f32>,
    /// Kinematic viscosity ν in m²/s (default: the scene's, 0.01 for the built-in scenes; the built-in solver is stable down to 0.001 and below).
    #[arg(long, value_name = "NU")]
    pub viscosity: Option<f32>,
    /// Seed of the scene's randomness (initial jitter, jets, rain).
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub seed: u64,
    /// Output folder (default: the simulation cache, ~/.cache/kanagawa/simulations/<key>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// List the built-in scenes and exit.
    #[arg(long)]
    pub list: bool,
    /// A SPlisHSPlasH scene file (scene.json) to simulate instead of a built-in scene: its container box, fluid blocks and box emitters (what the built-in solver cannot do is a clear error; settings it ignores are named).
    #[arg(long, visible_alias = "scene", value_name = "FILE.json", conflicts_with_all = ["scene", "particles"])]
    pub scene_file: Option<PathBuf>,
}

fn list() {
    println!(
        "built-in scenes (kanagawa simulate SCENE [--particles N] [--seconds S] [--viscosity NU] [--seed K] --out DIR):"
    );
    for s in SCENES {
        let sizes: Vec<String> = s.sizes.iter().map(|n| n.to_string()).collect();
        println!(
            "  {:<12} {} · {} particles (paper: {}) · {} s\n               {}",
            s.name,
            s.dimension.name(),
            s.default_particles,
            sizes.join(", "),
            s.seconds,
            s.description
        );
    }
    println!(
        "without SCENE: {DEFAULT_SCENE} with {DEFAULT_PARTICLES} particles for {DEFAULT_SECONDS} s"
    );
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    if args.list {
        list();
        return Ok(());
    }
    let (name, particles, seconds) = match &args.scene {
        Some(name) => (name.as_str(), args.particles, args.seconds),
        None if args.scene_file.is_some() => ("", None, args.seconds),
        None => (
            DEFAULT_SCENE,
            Some(args.particles.unwrap_or(DEFAULT_PARTICLES)),
            Some(args.seconds.unwrap_or(DEFAULT_SECONDS)),
        ),
    };
    let mut spec = match &args.scene_file {
        Some(file) => {
            let scene = scenes::splishsplash::read_splishsplash_scene(file)?;
            for w in &scene.warnings {
                eprintln!("note: {w}");
            }
            scene.spec
        }
        None => scenes::scene(name, particles, args.seed)?,
    };
    if let Some(s) = seconds {
        if !(s > 0.0 && s <= 3600.0) {
            bail!("--seconds must be above 0 and at most 3600 (got {s})");
        }
        spec = spec.with_seconds(s);
    }
    if let Some(nu) = args.viscosity {
        if !(nu.is_finite() && (0.0..=10.0).contains(&nu)) {
            bail!("--viscosity must be between 0 and 10 m²/s (got {nu})");
        }
        spec = spec.with_viscosity(nu);
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_cache_dir().join(cache_key(&spec)));
    eprintln!(
        "{}: {} particles (R = {} m, {} initially), ν = {} m²/s, {} s, {} frames at {} fps, seed {}",
        spec.name,
        spec.particles,
        spec.radius,
        spec.initial_particles,
        spec.viscosity,
        spec.seconds,
        spec.frames(),
        spec.fps,
        spec.seed
    );
    let bar = progress::bar(spec.frames(), "simulating");
    let cancel = AtomicBool::new(false);
    let mut on_progress = |p: &scenes::Progress| {
        bar.set_position(p.frame as u64);
        bar.set_message(format!("t={:.2}s {}p", p.time, p.particles));
    };
    let mut run =
        || scenes::simulate_to_dir(&spec, &dir, Execution::Parallel, &mut on_progress, &cancel);
    let summary = match args.threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t.max(1))
            .build()
            .context("cannot start the worker threads")?
            .install(&mut run),
        None => run(),
    };
    bar.finish_and_clear();
    let summary =
        summary.with_context(|| format!("simulating {} into {}", spec.name, dir.display()))?;
    if let Some(why) = &summary.replaced {
        eprintln!("note: {why}");
    }
    match summary.outcome {
        RunOutcome::Cached => eprintln!(
            "already simulated: {} ({} frames) — nothing to do",
            summary.dir.display(),
            summary.frames
        ),
        RunOutcome::Simulated => eprintln!(
            "simulated {} frames ({} particles at the end, {} solver steps) in {:.1} s",
            summary.frames, summary.particles, summary.steps, summary.wall_seconds
        ),
    }
    println!("{}", summary.dir.display());
    Ok(())
}
