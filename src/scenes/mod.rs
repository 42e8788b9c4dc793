//! Built-in scenes after the paper's (wave, fountain, bubbles, rain,
//! splash, droplets), simulated with [`crate::solver`] and written as
//! SPlisHSPlasH-style sequences.
//!
//! A scene is a function of a particle count and a seed ([`scene`]): its
//! geometry (domain box, walls, fluid blocks, emitters, air emitters) is
//! fixed in metres, and the particle radius is chosen so the count comes
//! out right — the initial blocks plus what the emitters release over the
//! scene's default duration make `particles`, and emitters stop there (so a
//! longer `--seconds` never exceeds it). The result is a [`SceneSpec`]: a
//! complete, serialisable description of a run, from which the solver is
//! built and whose hash keys the simulation cache ([`run`]).

mod builtin;
pub mod run;
pub mod splishsplash;

use glam::Vec3;
use serde::{Deserialize, Serialize};

pub use builtin::{
    DEFAULT_OPENING_SECONDS, DEFAULT_PARTICLES, DEFAULT_PRESET, DEFAULT_SCENE, DEFAULT_SECONDS,
    SCENES, SceneInfo,
};
pub use run::{
    Progress, RunOutcome, RunSummary, SimulateError, cache_key, default_cache_dir, simulate_cached,
    simulate_to_dir,
};

use crate::parallel::Execution;
use crate::params::AirEmitter;
use crate::sequence::{AirEmitterError, Dimension};
use crate::solver::{Aabb, Boundary, Emitter, Solver, SolverError, SolverParams, Wall};
use crate::util::XorShift;

/// A built-in scene that does not exist, or a scene the solver cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// `known` lists the built-in scenes.
    #[error("no built-in scene `{name}` (known: {known})")]
    UnknownScene { name: String, known: String },
    #[error("--particles must be 10 to 5000000 (got {particles})")]
    Particles { particles: usize },
    #[error("seconds must be 0 to 3600 (got {seconds})")]
    Seconds { seconds: f32 },
    #[error("the export frame rate must be positive")]
    Fps,
    /// An air emitter out of range (its message is shown after
    /// `air emitter: `, so it is not also reported as `source()`).
    #[error("air emitter: {error}")]
    AirEmitter { error: AirEmitterError },
    /// Solver settings, an emitter or the initial state.
    #[error(transparent)]
    Solver(#[from] SolverError),
}

/// Export frame rate of every built-in scene (SPlisHSPlasH's default).
pub const EXPORT_FPS: f32 = 25.0;

/// Initial liquid: a box or a ball of particles on the lattice, moving.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum FluidBlock {
    Box {
        min: Vec3,
        max: Vec3,
        velocity: Vec3,
    },
    Ball {
        center: Vec3,
        radius: f32,
        velocity: Vec3,
    },
}

impl FluidBlock {
    fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            FluidBlock::Box { min, max, .. } => (min, max),
            FluidBlock::Ball { center, radius, .. } => {
                (center - Vec3::splat(radius), center + Vec3::splat(radius))
            }
        }
    }
    fn contains(&self, p: Vec3, dimension: Dimension) -> bool {
        let eps = 1e-5;
        match *self {
            FluidBlock::Box { min, max, .. } => {
                let axes = if dimension == Dimension::Two { 2 } else { 3 };
                (0..axes).all(|a| p[a] >= min[a] - eps && p[a] <= max[a] + eps)
            }
            FluidBlock::Ball { center, radius, .. } => {
                let mut d = p - center;
                if dimension == Dimension::Two {
                    d.z = 0.0;
                }
                d.length() <= radius + eps
            }
        }
    }
    fn velocity(&self) -> Vec3 {
        match *self {
            FluidBlock::Box { velocity, .. } | FluidBlock::Ball { velocity, .. } => velocity,
        }
    }
}

/// Everything that defines a simulation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneSpec {
    pub name: String,
    pub description: String,
    pub dimension: Dimension,
    /// Requested particle count: the initial blocks plus the emitters'
    /// budget.
    pub particles: usize,
    /// Particles in the initial blocks.
    pub initial_particles: usize,
    /// Simulated duration (s); frames at t = (k−1)/fps, k = 1..
    pub seconds: f32,
    pub seed: u64,
    /// Particle radius R (rest spacing 2R).
    pub radius: f32,
    pub rest_density: f32,
    pub fps: f32,
    pub gravity: Vec3,
    /// Kinematic viscosity (m²/s) of the standard viscosity.
    pub viscosity: f32,
    /// Seeded random offset of initial particles, as a fraction of 2R.
    pub jitter: f32,
    pub domain: Aabb,
    pub walls: Vec<Wall>,
    pub blocks: Vec<FluidBlock>,
    pub emitters: Vec<Emitter>,
    /// Air emitters for the visual state (bubble columns in still water);
    /// the solver ignores them, `scene.json` carries them.
    pub air_emitters: Vec<AirEmitter>,
}

/// The rest lattice: a square (cubic) grid of spacing 2R aligned with the
/// domain, the same grid the walls' boundary particles continue, so a
/// block at rest against a wall starts exactly at rest density.
struct Lattice {
    origin: Vec3,
    dimension: Dimension,
    s: f32,
}

impl Lattice {
    fn new(domain: &Aabb, radius: f32, dimension: Dimension) -> Self {
        Self {
            origin: domain.min + Vec3::splat(radius),
            dimension,
            s: 2.0 * radius,
        }
    }

    /// Lattice points in `[lo, hi]`.
    fn points(&self, lo: Vec3, hi: Vec3, mut f: impl FnMut(Vec3)) {
        let a = ((lo - self.origin) / self.s).floor();
        let b = ((hi - self.origin) / self.s).ceil();
        let (z0, z1) = if self.dimension == Dimension::Two {
            (0, 0)
        } else {
            (a.z as i32, b.z as i32)
        };
        for k in z0..=z1 {
            for j in a.y as i32..=b.y as i32 {
                for i in a.x as i32..=b.x as i32 {
                    let mut p = self.origin + Vec3::new(i as f32, j as f32, k as f32) * self.s;
                    if self.dimension == Dimension::Two {
                        p.z = 0.0;
                    }
                    f(p);
                }
            }
        }
    }
}

/// Lattice points (see [`Lattice`]; aligned so a block touching the
/// domain's lower walls starts R from them) of the blocks, in block order,
/// without duplicates where blocks overlap and outside solids.
fn lattice_fill(
    blocks: &[FluidBlock],
    domain: &Aabb,
    boundary: &Boundary,
    radius: f32,
    dimension: Dimension,
) -> Vec<(Vec3, Vec3)> {
    let lattice = Lattice::new(domain, radius, dimension);
    let mut out = Vec::new();
    for (index, block) in blocks.iter().enumerate() {
        let (lo, hi) = block.bounds();
        // A point of the shared lattice is computed the same way for every
        // block, so an earlier block that contains it has already placed it
        // (or found it solid). A few containment tests per point: a hash set
        // of every key took seconds and 100 MB for a 3.5M-particle scene.
        let earlier = &blocks[..index];
        lattice.points(lo, hi, |p| {
            if block.contains(p, dimension)
                && !earlier.iter().any(|e| e.contains(p, dimension))
                && !boundary.is_solid(p)
            {
                out.push((p, block.velocity()));
            }
        });
    }
    out
}

impl SceneSpec {
    /// Number of exported frames: t = 0, 1/fps, … up to `seconds`.
    pub fn frames(&self) -> usize {
        (self.seconds * self.fps + 1e-3).floor() as usize + 1
    }

    /// Time of frame k (1-based).
    pub fn frame_time(&self, k: usize) -> f64 {
        (k as f64 - 1.0) / self.fps as f64
    }

    /// Total liquid volume (area in 2D) the emitters release over `seconds`.
    fn emitted_volume(&self, seconds: f32) -> f32 {
        self.emitters
            .iter()
            .map(|e| e.expected_volume(seconds, self.dimension))
            .sum()
    }

    fn solid_test(&self, radius: f32) -> Boundary {
        Boundary::new(self.domain, self.walls.clone(), radius, self.dimension)
    }

    /// Chooses the radius so that the initial blocks plus what the
    /// emitters release over the default duration make `particles`.
    pub(crate) fn fit(mut self, particles: usize) -> Self {
        let particles = particles.max(1);
        let volume_of = |r: f32| match self.dimension {
            Dimension::Two => (2.0 * r).powi(2),
            Dimension::Three => (2.0 * r).powi(3),
        };
        let emitted = self.emitted_volume(self.seconds);
        let count = |r: f32| {
            let fill = lattice_fill(
                &self.blocks,
                &self.domain,
                &self.solid_test(r),
                r,
                self.dimension,
            );
            fill.len() as f64 + (emitted / volume_of(r)) as f64
        };
        // Start from the blocks' box volumes, then bisect on log R.
        let block_volume: f32 = self
            .blocks
            .iter()
            .map(|b| {
                let (lo, hi) = b.bounds();
                let e = hi - lo;
                match self.dimension {
                    Dimension::Two => e.x * e.y,
                    Dimension::Three => e.x * e.y * e.z,
                }
            })
            .sum();
        let d = self.dimension.count() as f32;
        let guess = 0.5 * ((block_volume + emitted) / particles as f32).powf(1.0 / d);
        let (mut lo, mut hi) = (guess / 4.0, guess * 4.0);
        for _ in 0..40 {
            let mid = (lo * hi).sqrt();
            if count(mid) > particles as f64 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let best = [lo, hi]
            .into_iter()
            .min_by(|a, b| {
                let ea = (count(*a) - particles as f64).abs();
                let eb = (count(*b) - particles as f64).abs();
                ea.total_cmp(&eb)
            })
            .expect("two candidates");
        // Round to 6 significant digits so the spec (and its hash) is stable.
        let digits = 6 - best.log10().ceil() as i32;
        let scale = 10f32.powi(digits);
        self.radius = (best * scale).round() / scale;
        let initial = self.initial_state().0.len();
        self.initial_particles = initial;
        self.particles = if self.emitters.is_empty() {
            initial
        } else {
            particles.max(initial)
        };
        self
    }

    /// Initial positions and velocities (seeded jitter applied).
    pub fn initial_state(&self) -> (Vec<Vec3>, Vec<Vec3>) {
        let boundary = self.solid_test(self.radius);
        let fill = lattice_fill(
            &self.blocks,
            &self.domain,
            &boundary,
            self.radius,
            self.dimension,
        );
        let mut rng = XorShift::new(self.seed);
        let amp = self.jitter * 2.0 * self.radius;
        let mut x = Vec::with_capacity(fill.len());
        let mut v = Vec::with_capacity(fill.len());
        for (p, u) in fill {
            let mut j = Vec3::new(
                rng.range(-amp, amp),
                rng.range(-amp, amp),
                rng.range(-amp, amp),
            );
            if self.dimension == Dimension::Two {
                j.z = 0.0;
            }
            x.push(p + j);
            v.push(u);
        }
        (x, v)
    }

    pub fn solver_params(&self, execution: Execution) -> SolverParams {
        SolverParams {
            rest_density: self.rest_density,
            gravity: self.gravity,
            viscosity: self.viscosity,
            execution,
            ..SolverParams::new(self.dimension, self.radius)
        }
    }

    /// A solver at t = 0 for this scene.
    pub fn solver(&self, execution: Execution) -> Result<Solver, SceneError> {
        self.solver_with(self.solver_params(execution))
    }

    /// A solver at t = 0 for this scene with these settings (from
    /// [`solver_params`](Self::solver_params), changed).
    pub fn solver_with(&self, params: SolverParams) -> Result<Solver, SceneError> {
        let boundary = Boundary::new(self.domain, self.walls.clone(), self.radius, self.dimension);
        let (x, v) = self.initial_state();
        Ok(Solver::new(
            params,
            boundary,
            x,
            v,
            self.emitters.clone(),
            self.particles,
            self.seed,
        )?)
    }

    /// The same scene simulated for `seconds` instead.
    pub fn with_seconds(mut self, seconds: f32) -> Self {
        self.seconds = seconds;
        self
    }

    /// The same scene with kinematic viscosity `viscosity` (m²/s).
    pub fn with_viscosity(mut self, viscosity: f32) -> Self {
        self.viscosity = viscosity;
        self
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        if !(self.seconds >= 0.0 && self.seconds <= 3600.0) {
            return Err(SceneError::Seconds {
                seconds: self.seconds,
            });
        }
        if self.fps.is_nan() || self.fps <= 0.0 {
            return Err(SceneError::Fps);
        }
        for e in &self.emitters {
            e.validate()?;
        }
        for e in &self.air_emitters {
            e.validate()
                .map_err(|error| SceneError::AirEmitter { error })?;
        }
        Ok(self.solver_params(Execution::Sequential).validate()?)
    }
}

/// The built-in scene `name` with about `particles` particles (its default
/// when `None`) and `seed`.
pub fn scene(name: &str, particles: Option<usize>, seed: u64) -> Result<SceneSpec, SceneError> {
    let info = SCENES.iter().find(|s| s.name == name).ok_or_else(|| {
        let names: Vec<&str> = SCENES.iter().map(|s| s.name).collect();
        SceneError::UnknownScene {
            name: name.to_string(),
            known: names.join(", "),
        }
    })?;
    let particles = particles.unwrap_or(info.default_particles);
    if !(10..=5_000_000).contains(&particles) {
        return Err(SceneError::Particles { particles });
    }
    Ok(info.build(particles, seed))
}

/// The embedded default: a small fountain that simulates in seconds.
pub fn default_scene() -> SceneSpec {
    scene(DEFAULT_SCENE, Some(DEFAULT_PARTICLES), 1)
        .expect("the default scene exists")
        .with_seconds(DEFAULT_SECONDS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::IVec3;
    use std::collections::HashSet;

    /// The fill with duplicates removed by lattice key, as it was done
    /// before the earlier-block test: the same points in the same order.
    fn fill_by_key(
        blocks: &[FluidBlock],
        domain: &Aabb,
        boundary: &Boundary,
        radius: f32,
        dimension: Dimension,
    ) -> Vec<Vec3> {
        let s = 2.0 * radius;
        let origin = domain.min + Vec3::splat(radius);
        let mut seen = HashSet::new();
        let mut out = Vec::new();
        for block in blocks {
            let (lo, hi) = block.bounds();
            Lattice::new(domain, radius, dimension).points(lo, hi, |p| {
                let key = ((p - origin) / s).round().as_ivec3();
                let key = if dimension == Dimension::Two {
                    IVec3::new(key.x, key.y, 0)
                } else {
                    key
                };
                if block.contains(p, dimension) && !boundary.is_solid(p) && seen.insert(key) {
                    out.push(p);
                }
            });
        }
        out
    }

    #[test]
    fn overlapping_blocks_place_each_lattice_point_once() {
        let still = Vec3::ZERO;
        let blocks = [
            FluidBlock::Box {
                min: Vec3::new(0.0, 0.0, 0.0),
                max: Vec3::new(0.6, 0.5, 0.4),
                velocity: still,
            },
            FluidBlock::Box {
                min: Vec3::new(0.3, 0.2, 0.1),
                max: Vec3::new(1.2, 0.3, 0.5),
                velocity: Vec3::X,
            },
            FluidBlock::Ball {
                center: Vec3::new(0.6, 0.45, 0.3),
                radius: 0.25,
                velocity: Vec3::Y,
            },
            // Wholly inside the first block: adds nothing.
            FluidBlock::Box {
                min: Vec3::new(0.1, 0.1, 0.1),
                max: Vec3::new(0.2, 0.2, 0.2),
                velocity: still,
            },
        ];
        let domain = Aabb {
            min: Vec3::ZERO,
            max: Vec3::new(1.0, 1.0, 1.0),
        };
        for dimension in [Dimension::Two, Dimension::Three] {
            let radius = 0.02;
            let boundary = Boundary::new(domain, Vec::new(), radius, dimension);
            let fill = lattice_fill(&blocks, &domain, &boundary, radius, dimension);
            let points: Vec<Vec3> = fill.iter().map(|(p, _)| *p).collect();
            let expected = fill_by_key(&blocks, &domain, &boundary, radius, dimension);
            assert_eq!(points, expected, "{dimension:?}");
            // The second block's own points carry its velocity; points it
            // shares with the first keep the first's.
            let moving = fill.iter().filter(|(_, v)| *v == Vec3::X).count();
            assert!(moving > 0, "{dimension:?}");
            assert!(
                fill.iter()
                    .all(|(p, v)| *v != Vec3::X || !blocks[0].contains(*p, dimension))
            );
        }
    }
}
