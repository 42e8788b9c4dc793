//! Running a scene to disk in SPlisHSPlasH's layout, and the simulation
//! cache.
//!
//! Output folder:
//! - `partio/ParticleData_Fluid_<k>.bgeo`, k = 1.., frame k at
//!   t = (k−1)/fps: gzip partio BGEO with position, `id` (int), `velocity`
//!   (vector), `density` (float), byte for byte the layout SPlisHSPlasH
//!   writes. Each frame is written to a hidden temporary file
//!   (`.<name>.<pid>.tmp`, [`crate::util::write_atomically`]) and renamed,
//!   so an interrupted run leaves only complete frames.
//! - `scene.json`: a SPlisHSPlasH-style scene (`Configuration`:
//!   `dataExportFPS`, `particleRadius`, `sim2D`, …; `Materials[0].density0`)
//!   so [`crate::sequence::Simulation::open`] picks up radius, frame rate
//!   and dimension, plus a `kanagawa` section with the scene name, its
//!   parameters, the full [`SceneSpec`] and the air emitters.
//! - `kanagawa-simulation.json`: the manifest — scene, particles, seconds,
//!   seed, solver version, the cache key (a hash of the spec and the solver
//!   version), frame count and whether the run completed. A folder whose
//!   manifest matches and says complete (with every frame present) is not
//!   simulated again.
//!
//! The cache for built-in scenes is `$XDG_CACHE_HOME/kanagawa/simulations`
//! (else `~/.cache/kanagawa/simulations`), one folder per key.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::SceneSpec;
use crate::formats::bgeo;
use crate::parallel::Execution;
use crate::solver::SOLVER_VERSION;

pub const MANIFEST: &str = "kanagawa-simulation.json";
pub const FRAMES_DIR: &str = "partio";

/// Why a simulation did not finish.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The scene cannot be simulated (its settings, emitters or solver).
    #[error(transparent)]
    Scene(#[from] super::SceneError),
    #[error(
        "{0} already holds particle frames that `kanagawa simulate` did not write (no {MANIFEST}); choose another folder"
    )]
    NotOurs(PathBuf),
    #[error("cancelled after {frames} complete frame(s)")]
    Cancelled { frames: usize },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SimulateError + '_ {
    move |source| SimulateError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Where a run stands, reported after each written frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Frames written so far.
    pub frame: usize,
    pub frames: usize,
    /// Simulated time (s).
    pub time: f64,
    /// Solver steps so far.
    pub steps: u64,
    pub particles: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunOutcome {
    Simulated,
    /// A complete matching run was already there.
    Cached,
}

/// What a call did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub dir: PathBuf,
    pub outcome: RunOutcome,
    pub frames: usize,
    /// Particles in the last frame (when simulated).
    pub particles: usize,
    pub steps: u64,
    /// Wall-clock seconds spent.
    pub wall_seconds: f64,
    /// Why a run already in the folder was not used though it may have
    /// been this one (its manifest could not be read), for the caller to
    /// show.
    pub replaced: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    scene: String,
    particles: usize,
    seconds: f32,
    seed: u64,
    solver_version: u32,
    key: String,
    frames: usize,
    complete: bool,
}

/// FNV-1a, 64 bits: a stable hash (std's hasher may change between
/// releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The cache key of a run: scene name, particles, seed and a hash of the
/// whole spec and the solver version, e.g. `fountain-2d-n3000-s1-4f…`.
pub fn cache_key(spec: &SceneSpec) -> String {
    let json = serde_json::to_string(spec).expect("a scene spec serialises");
    let hash = fnv1a(format!("{json}|solver {SOLVER_VERSION}").as_bytes());
    let name: String = spec
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{name}-n{}-s{}-{hash:016x}", spec.particles, spec.seed)
}

/// `$XDG_CACHE_HOME/kanagawa/simulations`, else
/// `~/.cache/kanagawa/simulations`, else a folder in the temp dir.
pub fn default_cache_dir() -> PathBuf {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .filter(|v| !v.is_empty())
                .map(|h| PathBuf::from(h).join(".cache"))
        })
        .unwrap_or_else(std::env::temp_dir);
    base.join("kanagawa").join("simulations")
}

fn frame_name(k: usize) -> String {
    format!("ParticleData_Fluid_{k}.bgeo")
}

fn manifest_for(spec: &SceneSpec, complete: bool) -> Manifest {
    Manifest {
        scene: spec.name.clone(),
        particles: spec.particles,
        seconds: spec.seconds,
        seed: spec.seed,
        solver_version: SOLVER_VERSION,
        key: cache_key(spec),
        frames: spec.frames(),
        complete,
    }
}

/// The manifest in `dir`: `Ok(None)` when there is none, an error that
/// names the file when it is there but cannot be read or parsed.
fn read_manifest(dir: &Path) -> Result<Option<Manifest>, String> {
    let path = dir.join(MANIFEST);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// What `dir` holds of a run of `spec`.
#[derive(Debug, Clone, PartialEq)]
pub enum CachedRun {
    /// A complete run of exactly this spec.
    Complete,
    /// No run, an unfinished one, or one of another spec.
    Absent,
    /// A manifest that cannot be read (the reason names the file): the
    /// run is done again, and the caller says so.
    Unreadable(String),
}

/// What `dir` holds of a run of `spec`.
pub fn cached_run(spec: &SceneSpec, dir: &Path) -> CachedRun {
    match read_manifest(dir) {
        Err(why) => CachedRun::Unreadable(why),
        Ok(Some(m))
            if m.complete
                && m == manifest_for(spec, true)
                && (1..=m.frames).all(|k| dir.join(FRAMES_DIR).join(frame_name(k)).is_file()) =>
        {
            CachedRun::Complete
        }
        Ok(_) => CachedRun::Absent,
    }
}

/// True when `dir` holds a complete run of exactly this spec.
pub fn is_complete(spec: &SceneSpec, dir: &Path) -> bool {
    cached_run(spec, dir) == CachedRun::Complete
}

/// Writes `bytes` to `path` through a temporary name and a rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimulateError> {
    crate::util::write_atomically(path, bytes).map_err(io(path))
}

/// The SPlisHSPlasH-style `scene.json` of a spec.
pub fn scene_json(spec: &SceneSpec) -> serde_json::Value {
    let air = &spec.air_emitters;
    let params = spec.solver_params(Execution::Sequential);
    serde_json::json!({
        "Configuration": {
            "sim2D": spec.dimension == crate::sequence::Dimension::Two,
            "particleRadius": spec.radius,
            "dataExportFPS": spec.fps,
            "stopAt": spec.seconds,
            "gravitation": [spec.gravity.x, spec.gravity.y, spec.gravity.z],
            "simulationMethod": 4,
            "cflMethod": 1,
            "cflFactor": params.cfl_factor,
            "cflMaxTimeStepSize": params.max_time_step,
            "enablePartioExport": true,
            "particleAttributes": "velocity;density",
            "DFSPH": {
                "minIterations": params.min_iterations,
                "maxIterations": params.max_iterations,
                "maxError": params.max_density_error * 100.0,
                "maxErrorV": params.max_divergence_error * 100.0,
                "enableDivergenceSolver": params.divergence_solver,
            },
        },
        "Materials": [{
            "id": "Fluid",
            "density0": spec.rest_density,
            "viscosityMethod": 1,
            "Standard viscosity": { "viscosity": spec.viscosity },
        }],
        "kanagawa": {
            "scene": spec.name,
            "particles": spec.particles,
            "seconds": spec.seconds,
            "seed": spec.seed,
            "solver_version": SOLVER_VERSION,
            "air_emitters": air,
            "spec": spec,
        },
    })
}

/// Prepares `dir` for a fresh run: creates it, refuses folders with
/// someone else's frames, removes the frames of an older run of ours.
fn prepare_dir(dir: &Path) -> Result<PathBuf, SimulateError> {
    let frames = dir.join(FRAMES_DIR);
    let ours = dir.join(MANIFEST).is_file();
    let is_frame = |name: &str| {
        (name.starts_with("ParticleData_Fluid_") && name.ends_with(".bgeo"))
            // Temporary files of an interrupted write (`.partial`: of
            // runs written before the shared writer).
            || (name.starts_with(".ParticleData_Fluid_")
                && (name.ends_with(".tmp") || name.ends_with(".partial")))
    };
    if frames.is_dir() {
        let entries = std::fs::read_dir(&frames).map_err(io(&frames))?;
        for entry in entries {
            let entry = entry.map_err(io(&frames))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            if !is_frame(&name) {
                continue;
            }
            if !ours {
                return Err(SimulateError::NotOurs(dir.to_path_buf()));
            }
            std::fs::remove_file(entry.path()).map_err(io(&entry.path()))?;
        }
    }
    std::fs::create_dir_all(&frames).map_err(io(&frames))?;
    Ok(frames)
}

/// Simulates `spec` into `dir` (see the module docs), unless `dir`
/// already holds a complete run of it. `progress` is called after every
/// frame; setting `cancel` stops the run between two solver steps, leaving
/// the frames written so far.
pub fn simulate_to_dir(
    spec: &SceneSpec,
    dir: &Path,
    execution: Execution,
    progress: &mut dyn FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<RunSummary, SimulateError> {
    let started = Instant::now();
    let frames = spec.frames();
    let replaced = match cached_run(spec, dir) {
        CachedRun::Complete => {
            return Ok(RunSummary {
                dir: dir.to_path_buf(),
                outcome: RunOutcome::Cached,
                frames,
                particles: 0,
                steps: 0,
                wall_seconds: started.elapsed().as_secs_f64(),
                replaced: None,
            });
        }
        CachedRun::Absent => None,
        CachedRun::Unreadable(why) => Some(format!(
            "the earlier run's manifest could not be read ({why}): simulated again"
        )),
    };
    spec.validate()?;
    let frames_dir = prepare_dir(dir)?;
    let manifest_path = dir.join(MANIFEST);
    let write_manifest = |complete: bool| {
        let text = serde_json::to_string_pretty(&manifest_for(spec, complete))
            .expect("a manifest serialises");
        write_atomic(&manifest_path, text.as_bytes())
    };
    write_manifest(false)?;
    let scene = serde_json::to_string_pretty(&scene_json(spec)).expect("scene.json serialises");
    write_atomic(&dir.join("scene.json"), scene.as_bytes())?;

    let mut solver = spec.solver(execution)?;
    let mut particles = 0;
    for k in 1..=frames {
        let t = spec.frame_time(k);
        let mut cancelled = false;
        while solver.time() < t {
            if cancel.load(Ordering::Relaxed) {
                cancelled = true;
                break;
            }
            solver.step_until(t);
        }
        if cancelled || cancel.load(Ordering::Relaxed) {
            return Err(SimulateError::Cancelled { frames: k - 1 });
        }
        let frame = solver.frame();
        particles = frame.len();
        let mut bytes = Vec::new();
        bgeo::write(&mut bytes, &frame).map_err(io(&frames_dir))?;
        write_atomic(&frames_dir.join(frame_name(k)), &bytes)?;
        progress(&Progress {
            frame: k,
            frames,
            time: t,
            steps: solver.steps(),
            particles,
        });
    }
    write_manifest(true)?;
    Ok(RunSummary {
        dir: dir.to_path_buf(),
        outcome: RunOutcome::Simulated,
        frames,
        particles,
        steps: solver.steps(),
        wall_seconds: started.elapsed().as_secs_f64(),
        replaced,
    })
}

/// Simulates `spec` into its folder under `cache_dir` (see
/// [`default_cache_dir`]) unless it is there already; the summary names
/// the folder. For the editor: call it on a worker thread, show
/// `progress`, set `cancel` to stop.
pub fn simulate_cached(
    spec: &SceneSpec,
    cache_dir: &Path,
    mut progress: impl FnMut(&Progress),
    cancel: &AtomicBool,
) -> Result<RunSummary, SimulateError> {
    let dir = cache_dir.join(cache_key(spec));
    simulate_to_dir(spec, &dir, Execution::Parallel, &mut progress, cancel)
}
