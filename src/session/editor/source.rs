//! Where the editor's simulation comes from — a file, a folder, a pattern
//! or a built-in scene — and the background job that opens (or first
//! simulates) it (DESIGN section 2, Input). Headless: the job tells the
//! caller it has news through a [`Waker`], not a UI context.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::params::AirEmitter;
use crate::scenes;
use crate::sequence::{Simulation, SimulationOptions};
use crate::session::{Waker, Workers};

/// A simulation the editor can open.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum InputSource {
    /// The embedded default scene.
    Default,
    /// A folder, pattern or file on disk.
    Path(PathBuf),
    /// A built-in scene, simulated (once; then cached) in the background.
    Scene {
        name: String,
        particles: usize,
        seed: u64,
    },
}

impl InputSource {
    pub fn describe(&self) -> String {
        match self {
            InputSource::Default => format!("default scene ({})", scenes::DEFAULT_SCENE),
            InputSource::Path(p) => p.display().to_string(),
            InputSource::Scene {
                name, particles, ..
            } => format!("{name} ({particles} particles)"),
        }
    }

    /// The frame index a newly opened source is shown at: a built-in scene's
    /// showcase moment (the default scene's jet in full flight), else the
    /// first frame.
    pub fn opening_frame(&self, fps: f32, frames: usize) -> usize {
        let name = match self {
            InputSource::Default => {
                let at = (scenes::DEFAULT_OPENING_SECONDS * fps).round() as usize;
                return at.min(frames.saturating_sub(1));
            }
            InputSource::Scene { name, .. } => name.as_str(),
            InputSource::Path(_) => return 0,
        };
        scenes::SCENES
            .iter()
            .find(|s| s.name == name)
            .map_or(0, |s| (s.showcase_seconds * fps).round() as usize)
            .min(frames.saturating_sub(1))
    }

    /// Parses a command-line argument: a built-in scene name, else a path.
    pub fn from_argument(text: &str) -> Self {
        match scenes::SCENES.iter().find(|s| s.name == text) {
            Some(s) => InputSource::Scene {
                name: s.name.into(),
                particles: s.default_particles,
                seed: 1,
            },
            None => InputSource::Path(PathBuf::from(text)),
        }
    }
}

/// An opened simulation, with the air emitters its scene defines.
pub struct Loaded {
    pub source: InputSource,
    pub sim: Arc<Simulation>,
    pub scene_emitters: Vec<AirEmitter>,
    /// The box around the particles of the first, middle and last frames
    /// (they bound the motion well enough to frame it), read here so the
    /// UI thread never reads a frame; `None` when one cannot be read.
    pub bounds: Option<(glam::Vec3, glam::Vec3)>,
    /// What the user should know of how it was opened (a cached run
    /// simulated again because its manifest could not be read).
    pub notes: Vec<String>,
}

/// Why a simulation could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The built-in scene asked for does not exist or its settings are wrong.
    #[error(transparent)]
    Scene(#[from] scenes::SceneError),
    /// Simulating the scene failed or was cancelled.
    #[error(transparent)]
    Simulate(#[from] scenes::run::SimulateError),
    /// The files could not be read.
    #[error(transparent)]
    Read(#[from] crate::formats::ReadError),
    /// The user cancelled opening it.
    #[error("opening {0} was cancelled")]
    Cancelled(String),
}

impl LoadError {
    /// True when the user stopped it (not a failure to report).
    pub fn is_cancelled(&self) -> bool {
        matches!(
            self,
            LoadError::Cancelled(_)
                | LoadError::Simulate(scenes::run::SimulateError::Cancelled { .. })
        )
    }
}

/// A simulation being opened (or simulated) in the background.
pub struct Loader {
    describe: String,
    pub cancel: Arc<AtomicBool>,
    /// Frames simulated so far and in all (0 / 0 while only opening).
    pub done: Arc<AtomicUsize>,
    pub total: Arc<AtomicUsize>,
    pub message: Arc<Mutex<String>>,
    result: Receiver<Result<Loaded, LoadError>>,
}

impl Loader {
    /// Starts opening `source` on a `kanagawa-load` thread of `workers`; a
    /// built-in scene is simulated into `cache_dir` first (unless there).
    /// `wake` is called when the result is ready and at each simulated frame.
    pub fn start(source: InputSource, wake: Waker, cache_dir: PathBuf, workers: &Workers) -> Self {
        let describe = source.describe();
        let cancel = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let total = Arc::new(AtomicUsize::new(0));
        let message = Arc::new(Mutex::new(String::from("opening")));
        let (tx, rx) = channel();
        {
            let (source, cancel, done, total, message) = (
                source.clone(),
                cancel.clone(),
                done.clone(),
                total.clone(),
                message.clone(),
            );
            workers
                .spawn("kanagawa-load", move || {
                    let result = load(
                        &source, &cache_dir, &cancel, &done, &total, &message, &*wake,
                    );
                    let _ = tx.send(result);
                    wake();
                })
                .expect("spawn the loading thread");
        }
        Self {
            describe,
            cancel,
            done,
            total,
            message,
            result: rx,
        }
    }

    /// Stops the job: it ends at its next check (between solver steps,
    /// between reading frames) and its result is never opened.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// What is being opened, as the user reads it.
    pub fn describe(&self) -> &str {
        &self.describe
    }

    /// The result, once the job is over.
    pub fn poll(&self) -> Option<Result<Loaded, LoadError>> {
        self.result.try_recv().ok()
    }

    /// What the job is doing now ("simulating …", "opening …").
    pub fn message(&self) -> String {
        self.message
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

fn load(
    source: &InputSource,
    cache_dir: &std::path::Path,
    cancel: &AtomicBool,
    done: &AtomicUsize,
    total: &AtomicUsize,
    message: &Mutex<String>,
    wake: &(dyn Fn() + Send + Sync),
) -> Result<Loaded, LoadError> {
    let mut notes = Vec::new();
    let (path, scene_emitters) = match source {
        InputSource::Path(p) => (p.clone(), Vec::new()),
        InputSource::Default | InputSource::Scene { .. } => {
            let spec = match source {
                InputSource::Scene {
                    name,
                    particles,
                    seed,
                } => scenes::scene(name, Some(*particles), *seed)?,
                _ => scenes::default_scene(),
            };
            *message.lock().unwrap_or_else(|e| e.into_inner()) =
                format!("simulating {} ({} particles)", spec.name, spec.particles);
            total.store(spec.frames(), Ordering::Relaxed);
            let run = scenes::run::simulate_cached(
                &spec,
                cache_dir,
                |p| {
                    done.store(p.frame, Ordering::Relaxed);
                    wake();
                },
                cancel,
            )?;
            notes.extend(run.replaced);
            (run.dir, spec.air_emitters.clone())
        }
    };
    let cancelled = || {
        cancel
            .load(Ordering::Relaxed)
            .then(|| LoadError::Cancelled(source.describe()))
    };
    if let Some(c) = cancelled() {
        return Err(c);
    }
    total.store(0, Ordering::Relaxed);
    *message.lock().unwrap_or_else(|e| e.into_inner()) = format!("opening {}", path.display());
    let sim = Simulation::open(&path, SimulationOptions::default())?;
    if let Some(c) = cancelled() {
        return Err(c);
    }
    // A folder's scene.json may define air emitters: the same ones
    // `kanagawa render DIR` uses.
    let scene_emitters =
        crate::sequence::emitters_in_use(&scene_emitters, &sim.info().air_emitters);
    let n = sim.len();
    // A frame that cannot be read (its error shows once the visual state
    // reaches it) leaves the box of the others: the first one always reads.
    let bounds = [0, n / 2, n.saturating_sub(1)]
        .into_iter()
        .filter_map(|k| crate::pipeline::particle_bounds(&sim, [k]).ok())
        .reduce(|(lo, hi), (a, b)| (lo.min(a), hi.max(b)));
    if let Some(c) = cancelled() {
        return Err(c);
    }
    Ok(Loaded {
        source: source.clone(),
        sim: Arc::new(sim),
        scene_emitters,
        bounds,
        notes,
    })
}
