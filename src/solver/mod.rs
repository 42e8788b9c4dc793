//! The built-in particle liquid solver: DFSPH (Bender & Koschier) in 2D and
//! 3D, written for kanagawa rather than taken from a crate.
//!
//! Why our own: the Rust SPH crates we could use were tried and fell
//! short — salva2d/salva3d 0.11 leaked fluid through a particle floor in
//! standalone use, does no sub-stepping, and pulls nalgebra 0.35 and a
//! second glam; nothing else well kept implements DFSPH or PBF with
//! boundaries and emitters. The scenes we need (a few thousand to ~200K
//! particles, water at 25 fps) are exactly what SPlisHSPlasH's DFSPH
//! does well, and its method is small: this module follows it closely
//! (same kernel, radius convention, CFL rule, solver tolerances and output)
//! so that our sequences look like the SPlisHSPlasH ones in
//! `../shared/data`.
//!
//! Conventions (SPlisHSPlasH's defaults): particle radius R, rest spacing
//! 2R, mass ρ0 (2R)^d, support h = 4R, the cubic spline kernel
//! ([`CubicSpline`]), gravity −9.81 m/s² along y, f32 throughout (f64 only
//! for the clock and for reductions). One step ([`Solver::step`]) is:
//!
//! 1. re-order particles by cell, build the neighbour pairs (with W, ∇W)
//!    of fluid and boundary particles ([`neighbours`]);
//! 2. densities and DFSPH factors; the divergence solver ([`dfsph`]);
//! 3. gravity and viscosity ([`viscosity`]); the time step from the CFL
//!    condition Δt = 0.4 · cfl · 2R / max|v + aΔt| (SPlisHSPlasH's
//!    `cflMethod` 1), at most `max_time_step` (5 ms), the viscous limit
//!    ≈ 0.009 h²/ν (2D; 0.0056 in 3D) and the gravity limit
//!    √(0.001 · 2R / g) (see below), shortened to land exactly on the next
//!    export time;
//! 4. predicted velocities, the walls' hydrostatic term, the density
//!    solver, positions; clamping to the domain ([`boundary`]); emission
//!    ([`emitter`]).
//!
//! Stability notes (measured while building this, on a still 2D pool
//! 80 particles deep — `bubbles-2d` at 10K):
//! - the explicit viscosity needs Δt ≤ c h²/ν (see `viscous_limit`);
//! - the density solver aims at the rest lattice's own ρ̂ (1.00086 in 2D),
//!   else a resting block is "compressed" by 0.09% and gets a jolt;
//! - the walls mirror pressure as (k_i + k_i) and add the hydrostatic part,
//!   else the floor particles of a deep pool are pushed into it;
//! - the step is at most √(c · 2R / g) with c = 0.001
//!   ([`GRAVITY_COMPRESSION`]): gravity compresses a resting pool by
//!   g Δt² per step, and the density solver — Jacobi iterations, which
//!   carry pressure up about one neighbourhood per iteration and stop on
//!   the *average* error — cannot lift that off the floor of a deep pool
//!   within its 100 iterations when Δt is SPlisHSPlasH's 5 ms: at 10K the
//!   first steps ran out of iterations (average error 0.07–0.2%, all of
//!   it in the bottom rows), the floor rows sprang back and the pool
//!   erupted (median speed 0.8 m/s at 0.04 s, 3.5 m/s at 1 s). With
//!   ν = 0.01 this was hidden by the viscous limit (0.37 ms at 10K); at
//!   ν = 0.001 nothing else shortened the step. The limit is 1.1 ms for
//!   `bubbles-2d` at 10K, 1.0 ms for `splash-2d` at 15K, 0.94 ms for
//!   `wave-2d` at 26K; at the default ν = 0.01 the viscous limit is
//!   shorter at those sizes, so their runs are unchanged (coarser runs,
//!   R above 1 cm in 2D — the embedded 3000-particle fountain among them —
//!   take shorter steps than before). At ν = 0.001, full size, to the end
//!   (before → after): `bubbles-2d` 10K erupted (+11,900 J/kg) → median
//!   speed 2.5 cm/s at 6 s, no energy gained, average density error
//!   ≤ 0.053%; `splash-2d` 15K and `wave-2d` 26K ran before too and now
//!   keep the average error ≤ 0.054% and 0.050% (from 0.091% and 0.064%);
//!   no particle left the domain in any run. Tried and not
//!   kept: an iteration-driven step size (SPlisHSPlasH's `cflMethod` 2;
//!   a step that changes from step to step gained energy), a full warm
//!   start with a pressure that may also fall (diverged), the walls'
//!   terms off or halved (no help). With ν = 0.001 the 10K pool now
//!   settles to a median speed of 2–3 cm/s; a coarse pool (1500
//!   particles, 30 deep) keeps about 10 cm/s of jitter in its wall rows
//!   (6 cm/s at 5 ms steps), which viscosity 0.01 removes.
//!
//! Determinism: each per-particle update is a pure function of the state
//! before it (rayon maps writing disjoint elements, no atomics), and
//! reductions are summed in fixed chunks in a fixed order, so a run is
//! bit-identical on one thread and on any number of threads
//! ([`Execution::Sequential`] is the single-threaded reference).

pub mod boundary;
pub mod dfsph;
pub mod emitter;
mod neighbours;
pub mod viscosity;

use glam::Vec3;
use rayon::prelude::*;

pub use boundary::{Aabb, Boundary, Wall};
pub use dfsph::SolveStats;
pub use emitter::{Emitter, EmitterKind};

use crate::formats::{Attribute, Format, RawFrame};
use crate::kinematics::kernel::CubicSpline;
use crate::parallel::Execution;
use crate::sequence::Dimension;
use dfsph::{Hood, Scratch};
use emitter::EmitterState;
use neighbours::{CellGrid, PairLists};

/// Settings, emitters or an initial state the solver cannot start from.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SolverError {
    #[error("particle radius must be positive (got {radius})")]
    Radius { radius: f32 },
    #[error("rest density must be positive and gravity finite")]
    DensityOrGravity,
    #[error("viscosity must not be negative")]
    Viscosity,
    #[error("time step settings are inconsistent")]
    TimeStep,
    #[error("solver iteration limits are inconsistent")]
    Iterations,
    #[error("one velocity per particle is needed")]
    VelocityCount,
    #[error("the boundary was sampled for another radius or dimension")]
    BoundaryMismatch,
    #[error("initial positions and velocities must be finite")]
    NonFiniteState,
    #[error("emitter position and direction must be finite, direction non-zero")]
    EmitterPlacement,
    #[error("emitter speed must be positive (got {speed})")]
    EmitterSpeed { speed: f32 },
    #[error("emitter width must be positive (got {width})")]
    EmitterWidth { width: f32 },
    #[error("drop rate must be positive and spread non-negative (got {rate}, {spread})")]
    DropRate { rate: f32, spread: f32 },
    #[error("emitter start must not be after its end")]
    EmitterStartAfterEnd,
}

/// Below this many particles a step runs on one thread by default (see
/// [`SolverParams::parallel_min`]).
pub const PARALLEL_MIN: usize = 6000;

/// Bumped whenever a change of the solver changes its output; part of the
/// simulation cache key.
pub const SOLVER_VERSION: u32 = 2;

/// Physical and numerical settings of the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    pub dimension: Dimension,
    /// Particle radius R (rest spacing 2R).
    pub radius: f32,
    /// Rest density ρ0 (kg/m^d).
    pub rest_density: f32,
    pub gravity: Vec3,
    /// Kinematic viscosity ν of the standard viscosity (m²/s).
    pub viscosity: f32,
    /// Scales the CFL time step (SPlisHSPlasH's `cflFactor`).
    pub cfl_factor: f32,
    /// Largest time step (s).
    pub max_time_step: f32,
    /// Smallest time step (s).
    pub min_time_step: f32,
    /// Average density error the density solver accepts (fraction of ρ0).
    pub max_density_error: f32,
    /// Average divergence error accepted, as a fraction of ρ0 per time step.
    pub max_divergence_error: f32,
    pub min_iterations: usize,
    pub max_iterations: usize,
    pub divergence_solver: bool,
    pub execution: Execution,
    /// With [`Execution::Parallel`], steps of fewer particles than this
    /// run on one thread: their passes are too short to pay for waking the
    /// worker threads (measured: the 3000-particle default scene ran 3×
    /// slower in wall time on two threads than on one). Every pass gives
    /// bit-identical results either way, so this changes timing only (0:
    /// always parallel, as the tests run it).
    pub parallel_min: usize,
}

impl SolverParams {
    /// SPlisHSPlasH-like defaults for particles of radius `radius`.
    pub fn new(dimension: Dimension, radius: f32) -> Self {
        Self {
            dimension,
            radius,
            rest_density: 1000.0,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            viscosity: 0.01,
            cfl_factor: 1.0,
            max_time_step: 0.005,
            min_time_step: 1e-5,
            max_density_error: 5e-4,
            max_divergence_error: 1e-3,
            min_iterations: 2,
            max_iterations: 100,
            divergence_solver: true,
            execution: Execution::Parallel,
            parallel_min: PARALLEL_MIN,
        }
    }

    pub fn support(&self) -> f32 {
        4.0 * self.radius
    }

    /// Rest volume (2R)^d of a particle.
    pub fn particle_volume(&self) -> f32 {
        let s = 2.0 * self.radius;
        match self.dimension {
            Dimension::Two => s * s,
            Dimension::Three => s * s * s,
        }
    }

    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.radius > 0.0 && self.radius.is_finite()) {
            return Err(SolverError::Radius {
                radius: self.radius,
            });
        }
        if self.rest_density.is_nan() || self.rest_density <= 0.0 || !self.gravity.is_finite() {
            return Err(SolverError::DensityOrGravity);
        }
        if self.viscosity.is_nan() || self.viscosity < 0.0 {
            return Err(SolverError::Viscosity);
        }
        if !(self.cfl_factor > 0.0
            && self.max_time_step >= self.min_time_step
            && self.min_time_step > 0.0)
        {
            return Err(SolverError::TimeStep);
        }
        if self.max_iterations == 0 || self.min_iterations > self.max_iterations {
            return Err(SolverError::Iterations);
        }
        Ok(())
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// The time step taken (s).
    pub dt: f32,
    pub particles: usize,
    /// Fluid–fluid pairs (directed).
    pub pairs: usize,
    pub density: SolveStats,
    pub divergence: SolveStats,
    pub emitted: usize,
}

/// Neighbourhood and per-particle quantities of the current positions.
struct Current {
    fluid_start: Vec<u32>,
    fluid: PairLists,
    /// The walls' density gradient ∇Φ and hydrostatic term.
    wall_grad: Vec<Vec3>,
    wall_hydro: Vec<Vec3>,
    /// ρ̂ = ρ/ρ0.
    density: Vec<f32>,
    alpha: Vec<f32>,
    /// Enough neighbours for the divergence solver.
    full: Vec<bool>,
}

/// A running simulation.
pub struct Solver {
    params: SolverParams,
    kernel: CubicSpline,
    /// ρ̂ inside the rest lattice (see `Hood::rest`).
    rest: f32,
    grid: CellGrid,
    boundary: Boundary,
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    id: Vec<i64>,
    /// Warm-start stiffness of the density solver, per particle.
    stiffness: Vec<f32>,
    accel: Vec<Vec3>,
    current: Option<Current>,
    scratch: Scratch,
    emitters: Vec<EmitterState>,
    max_particles: usize,
    next_id: i64,
    time: f64,
    dt: f32,
    steps: u64,
}

/// The explicit standard viscosity is stable for Δt ≤ c h²/ν with
/// c = 1 / (2(d+2) Σ_j V |W'(r_j)| / r_j · h²) over a rest lattice:
/// 0.0184 in 2D, 0.0113 in 3D (computed for the cubic spline at h = 4R).
/// Half of that is used.
fn viscous_limit(dimension: Dimension) -> f32 {
    match dimension {
        Dimension::Two => 0.0092,
        Dimension::Three => 0.0056,
    }
}

/// The compression gravity adds in one step, g Δt² over a particle
/// diameter, that the density solver can take out (see `gravity_limit`).
pub const GRAVITY_COMPRESSION: f32 = 1e-3;

/// The longest step whose gravity compression g Δt² is at most
/// [`GRAVITY_COMPRESSION`] of a particle diameter: Δt = √(c · 2R / g).
fn gravity_limit(diameter: f32, g: f32) -> f32 {
    (GRAVITY_COMPRESSION * diameter / g).sqrt()
}

/// ρ̂ = V Σ W over the square (cubic) rest lattice of spacing 2R, self
/// included: 1.00086 in 2D, 0.99997 in 3D for the cubic spline at h = 4R.
fn lattice_density(kernel: &CubicSpline, radius: f32, dimension: Dimension) -> f32 {
    let s = 2.0 * radius;
    let z = if dimension == Dimension::Two { 0 } else { 2 };
    let mut sum = 0.0f64;
    for k in -z..=z {
        for j in -2i32..=2 {
            for i in -2i32..=2 {
                let r = s * ((i * i + j * j + k * k) as f32).sqrt();
                sum += kernel.value(r) as f64;
            }
        }
    }
    let volume = match dimension {
        Dimension::Two => s * s,
        Dimension::Three => s * s * s,
    };
    (sum * volume as f64) as f32
}

/// Writes `f(i)` into every element, in parallel or in order.
pub(crate) fn fill<T: Send>(
    execution: Execution,
    out: &mut [T],
    f: impl Fn(usize) -> T + Sync + Send,
) {
    match execution {
        Execution::Parallel => out
            .par_iter_mut()
            .with_min_len(512)
            .enumerate()
            .for_each(|(i, o)| *o = f(i)),
        Execution::Sequential => out.iter_mut().enumerate().for_each(|(i, o)| *o = f(i)),
    }
}

/// Updates every element in place with `f(i, &mut element)`.
pub(crate) fn update<T: Send>(
    execution: Execution,
    out: &mut [T],
    f: impl Fn(usize, &mut T) + Sync + Send,
) {
    match execution {
        Execution::Parallel => out
            .par_iter_mut()
            .with_min_len(512)
            .enumerate()
            .for_each(|(i, o)| f(i, o)),
        Execution::Sequential => out.iter_mut().enumerate().for_each(|(i, o)| f(i, o)),
    }
}

/// Sum in fixed chunks, chunks added in order: the same on any thread count.
pub(crate) fn fixed_sum(values: &[f32], execution: Execution) -> f64 {
    const CHUNK: usize = 4096;
    let part = |c: &[f32]| c.iter().map(|&x| x as f64).sum::<f64>();
    let parts: Vec<f64> = match execution {
        Execution::Parallel => values.par_chunks(CHUNK).map(part).collect(),
        Execution::Sequential => values.chunks(CHUNK).map(part).collect(),
    };
    parts.iter().sum()
}

fn permute<T: Copy + Send + Sync>(values: &mut Vec<T>, order: &[u32], execution: Execution) {
    let old = std::mem::take(values);
    *values = match execution {
        Execution::Parallel => order.par_iter().map(|&i| old[i as usize]).collect(),
        Execution::Sequential => order.iter().map(|&i| old[i as usize]).collect(),
    };
}

impl Solver {
    /// A solver for fluid particles at `positions` with `velocities`
    /// (ids 0, 1, …), inside `boundary`, with emitters adding particles up
    /// to `max_particles` in all. `seed` drives the emitters' randomness.
    pub fn new(
        params: SolverParams,
        boundary: Boundary,
        positions: Vec<Vec3>,
        velocities: Vec<Vec3>,
        emitters: Vec<Emitter>,
        max_particles: usize,
        seed: u64,
    ) -> Result<Self, SolverError> {
        params.validate()?;
        if positions.len() != velocities.len() {
            return Err(SolverError::VelocityCount);
        }
        if (boundary.radius - params.radius).abs() > 1e-6 * params.radius
            || boundary.dimension != params.dimension
        {
            return Err(SolverError::BoundaryMismatch);
        }
        for e in &emitters {
            e.validate()?;
        }
        let h = params.support();
        let margin = Vec3::splat(h);
        let mut lo = boundary.domain.min - margin;
        let mut hi = boundary.domain.max + margin;
        if params.dimension == Dimension::Two {
            lo.z = 0.0;
            hi.z = 0.0;
        }
        let grid = CellGrid::new(lo, hi, h / 2.0, params.dimension);
        let n = positions.len();
        let mut x = positions;
        let mut v = velocities;
        if params.dimension == Dimension::Two {
            x.iter_mut().for_each(|p| p.z = 0.0);
            v.iter_mut().for_each(|p| p.z = 0.0);
        }
        for (p, u) in x.iter_mut().zip(v.iter_mut()) {
            if !p.is_finite() || !u.is_finite() {
                return Err(SolverError::NonFiniteState);
            }
            boundary.clamp(p, u);
        }
        let kernel = CubicSpline::new(h, params.dimension);
        Ok(Self {
            rest: lattice_density(&kernel, params.radius, params.dimension),
            kernel,
            grid,
            boundary,
            x,
            v,
            id: (0..n as i64).collect(),
            stiffness: vec![0.0; n],
            accel: Vec::new(),
            current: None,
            scratch: Scratch::default(),
            emitters: emitters
                .into_iter()
                .enumerate()
                .map(|(k, e)| EmitterState::new(e, seed, k))
                .collect(),
            max_particles: max_particles.max(n),
            next_id: n as i64,
            time: 0.0,
            dt: params.max_time_step.min(0.001).max(params.min_time_step),
            steps: 0,
            params,
        })
    }

    pub fn params(&self) -> &SolverParams {
        &self.params
    }
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    pub fn positions(&self) -> &[Vec3] {
        &self.x
    }
    pub fn velocities(&self) -> &[Vec3] {
        &self.v
    }
    pub fn ids(&self) -> &[i64] {
        &self.id
    }

    /// How this step runs (see [`SolverParams::parallel_min`]).
    fn execution(&self) -> Execution {
        if self.x.len() < self.params.parallel_min {
            Execution::Sequential
        } else {
            self.params.execution
        }
    }

    /// Sorts particles by cell and computes neighbours, densities and
    /// factors of the current positions (once per position state).
    fn prepare(&mut self) {
        if self.current.is_some() {
            return;
        }
        let exec = self.execution();
        let (order, fluid_start) = self.grid.sort(&self.x, exec);
        permute(&mut self.x, &order, exec);
        permute(&mut self.v, &order, exec);
        permute(&mut self.id, &order, exec);
        permute(&mut self.stiffness, &order, exec);
        let fluid = PairLists::build(
            &self.grid,
            &fluid_start,
            &self.x,
            &self.x,
            true,
            None,
            &self.kernel,
            exec,
        );
        let n = self.x.len();
        let mut effects = vec![boundary::WallEffect::default(); n];
        let (walls, g, x) = (&self.boundary, self.params.gravity, &self.x);
        fill(exec, &mut effects, |i| walls.effect(x[i], g));
        let wall_density: Vec<f32> = effects.iter().map(|e| e.density).collect();
        let wall_grad: Vec<Vec3> = effects.iter().map(|e| e.gradient).collect();
        let wall_hydro: Vec<Vec3> = effects.iter().map(|e| e.hydrostatic).collect();
        let mut density = vec![0.0; n];
        let mut alpha = vec![0.0; n];
        let hood = Hood {
            fluid: &fluid,
            wall_grad: &wall_grad,
            volume: self.params.particle_volume(),
            rest: self.rest,
            execution: exec,
        };
        dfsph::densities(&hood, self.kernel.value(0.0), &wall_density, &mut density);
        dfsph::factors(&hood, &mut alpha);
        // SPlisHSPlasH skips the divergence solve for particles with a
        // deficient neighbourhood (20 of 26 lattice neighbours in 3D; 6
        // of 8 in 2D).
        let min_neighbours = match self.params.dimension {
            Dimension::Two => 6,
            Dimension::Three => 20,
        };
        // A wall stands in for the neighbours it hides (Φ of ρ̂).
        let mut full = vec![false; n];
        fill(exec, &mut full, |i| {
            fluid.count(i) as f32 >= min_neighbours as f32 * (1.0 - wall_density[i]).max(0.0)
        });
        self.current = Some(Current {
            fluid_start,
            fluid,
            wall_grad,
            wall_hydro,
            density,
            alpha,
            full,
        });
    }

    /// One step of at most the CFL time step.
    pub fn step(&mut self) -> StepStats {
        self.step_limited(None)
    }

    /// Steps until the clock reads exactly `time` (the last steps are
    /// shortened or split so none is tiny). Returns the steps taken.
    pub fn advance_to(&mut self, time: f64, mut on_step: impl FnMut(&StepStats)) -> u64 {
        let mut steps = 0;
        while self.time < time {
            let stats = self.step_limited(Some(time));
            on_step(&stats);
            steps += 1;
        }
        steps
    }

    /// One step of at most the CFL time step that does not pass `time`
    /// (it lands exactly on it when it is within reach).
    pub fn step_until(&mut self, time: f64) -> StepStats {
        self.step_limited(Some(time))
    }

    /// One step (steps 2 to 4 of the module's list), in phases: the
    /// divergence solver, the accelerations, the time step, the velocity
    /// update with the density solver, the move, then the clock and the
    /// emitters.
    fn step_limited(&mut self, until: Option<f64>) -> StepStats {
        self.prepare();
        let exec = self.execution();
        let cur = self.current.take().expect("prepared");
        let hood = Hood {
            fluid: &cur.fluid,
            wall_grad: &cur.wall_grad,
            volume: self.params.particle_volume(),
            rest: self.rest,
            execution: exec,
        };
        let divergence = self.divergence_step(&hood, &cur);
        self.accelerations(&hood, &cur);
        let (dt, land) = self.time_step(exec, until);
        let density = self.pressure_step(&hood, &cur, dt);
        self.move_particles(exec, dt);
        self.time = land.unwrap_or(self.time + dt as f64);
        self.dt = dt;
        self.steps += 1;
        let pairs = cur.fluid.pair_count();
        let emitted = self.emit(&cur.fluid_start);
        StepStats {
            dt,
            particles: self.x.len(),
            pairs,
            density,
            divergence,
            emitted,
        }
    }

    /// Step 2: the divergence solver (when on), with the last step's Δt.
    fn divergence_step(&mut self, hood: &Hood, cur: &Current) -> SolveStats {
        let params = self.params;
        if params.divergence_solver {
            dfsph::divergence_solve(
                hood,
                &cur.alpha,
                &cur.full,
                &mut self.v,
                self.dt,
                &params,
                &mut self.scratch,
            )
        } else {
            SolveStats::default()
        }
    }

    /// Step 3: gravity and viscosity into `accel`.
    fn accelerations(&mut self, hood: &Hood, cur: &Current) {
        let params = self.params;
        self.accel.resize(self.x.len(), Vec3::ZERO);
        viscosity::accelerations(
            hood,
            &self.x,
            &self.v,
            &cur.density,
            &params,
            self.kernel.support(),
            &mut self.accel,
        );
    }

    /// Step 3: the time step: CFL on v + aΔt (previous Δt), the viscous and
    /// gravity limits, the emitters' speeds, then landing on `until`.
    /// Returns Δt and the time the step lands on exactly, if it does.
    fn time_step(&self, exec: Execution, until: Option<f64>) -> (f32, Option<f64>) {
        let params = self.params;
        let n = self.x.len();
        let prev = self.dt;
        let (v, a) = (&self.v, &self.accel);
        let speed2 = match exec {
            Execution::Parallel => (0..n)
                .into_par_iter()
                .with_min_len(4096)
                .map(|i| (v[i] + a[i] * prev).length_squared())
                .reduce(|| 0.0f32, f32::max),
            Execution::Sequential => (0..n)
                .map(|i| (v[i] + a[i] * prev).length_squared())
                .fold(0.0f32, f32::max),
        };
        let mut speed = speed2.sqrt();
        for e in &self.emitters {
            if !e.done {
                speed = speed.max(e.spec.speed * (1.0 + e.spec.jitter));
            }
        }
        let diameter = 2.0 * params.radius;
        let mut dt = if speed > 1e-9 {
            params.cfl_factor * 0.4 * diameter / speed
        } else {
            params.max_time_step
        };
        let nu = params.viscosity;
        if nu > 0.0 {
            let h = self.kernel.support();
            dt = dt.min(viscous_limit(params.dimension) * h * h / nu);
        }
        let g = params.gravity.length();
        if g > 0.0 {
            dt = dt.min(gravity_limit(diameter, g));
        }
        dt = dt.clamp(params.min_time_step, params.max_time_step);
        let mut land = None;
        if let Some(t) = until {
            let remaining = (t - self.time) as f32;
            if remaining <= dt * 1.0001 {
                dt = remaining.max(1e-9);
                land = Some(t);
            } else if remaining < 2.0 * dt {
                dt = 0.5 * remaining;
            }
        }
        (dt, land)
    }

    /// Step 4: predicted velocities, the walls' hydrostatic term, the
    /// density solver.
    fn pressure_step(&mut self, hood: &Hood, cur: &Current, dt: f32) -> SolveStats {
        let params = self.params;
        let exec = hood.execution;
        let a = &self.accel;
        update(exec, &mut self.v, |i, vi| *vi += a[i] * dt);
        // The walls' hydrostatic pressure (see `boundary`), for particles
        // in the bulk (a droplet touching a wall is not held up by it).
        {
            let (hydro, density, rest) = (&cur.wall_hydro, &cur.density, self.rest);
            update(exec, &mut self.v, |i, vi| {
                let w = ((density[i] / rest - 0.85) / 0.1).clamp(0.0, 1.0);
                *vi -= hydro[i] * (dt * w);
            });
        }
        dfsph::pressure_solve(
            hood,
            &cur.alpha,
            &cur.density,
            &mut self.stiffness,
            &mut self.v,
            dt,
            &params,
            &mut self.scratch,
        )
    }

    /// Step 4: the positions, clamped to the domain.
    fn move_particles(&mut self, exec: Execution, dt: f32) {
        let boundary = &self.boundary;
        let v = &mut self.v;
        let x = &mut self.x;
        match exec {
            Execution::Parallel => x
                .par_iter_mut()
                .zip(v.par_iter_mut())
                .with_min_len(512)
                .for_each(|(p, u)| {
                    *p += *u * dt;
                    boundary.clamp(p, u);
                }),
            Execution::Sequential => x.iter_mut().zip(v.iter_mut()).for_each(|(p, u)| {
                *p += *u * dt;
                boundary.clamp(p, u);
            }),
        }
    }

    /// Runs the emitters at the current time. `fluid_start` are the cell
    /// starts of the positions before this step's move (particles moved
    /// under 0.8R since, well inside the 4R the grid search covers).
    fn emit(&mut self, fluid_start: &[u32]) -> usize {
        if self.emitters.is_empty() {
            return 0;
        }
        let r = self.params.radius;
        let dimension = self.params.dimension;
        let mut added = 0;
        for e in 0..self.emitters.len() {
            let budget = self.max_particles.saturating_sub(self.x.len());
            let (x, grid) = (&self.x, &self.grid);
            let occupied = |p: Vec3| {
                let mut hit = false;
                grid.for_each_run(fluid_start, p, |a, b| {
                    hit = hit
                        || x[a..b.min(x.len())]
                            .iter()
                            .any(|q| (*q - p).length() < 1.5 * r);
                });
                hit
            };
            let new = self.emitters[e].emit(self.time, r, dimension, budget, &occupied);
            for (mut p, mut u) in new {
                self.boundary.clamp(&mut p, &mut u);
                self.x.push(p);
                self.v.push(u);
                self.id.push(self.next_id);
                self.stiffness.push(0.0);
                self.next_id += 1;
                added += 1;
            }
        }
        added
    }

    /// Densities (kg/m^d, boundary included, as SPlisHSPlasH exports them)
    /// of the current positions.
    pub fn densities(&mut self) -> Vec<f32> {
        self.prepare();
        let rho0 = self.params.rest_density;
        let cur = self.current.as_ref().expect("prepared");
        cur.density.iter().map(|d| d * rho0).collect()
    }

    /// The current state as SPlisHSPlasH exports it: position, then `id`
    /// (int), `velocity` (vector), `density` (float).
    pub fn frame(&mut self) -> RawFrame {
        let density = self.densities();
        let ids = self.id.clone();
        let mut velocity = Vec::with_capacity(3 * self.v.len());
        for u in &self.v {
            velocity.extend_from_slice(&[u.x, u.y, u.z]);
        }
        RawFrame {
            format: Format::Bgeo,
            positions: self.x.clone(),
            attributes: vec![
                Attribute::int("id", 1, ids),
                Attribute::float("velocity", 3, velocity),
                Attribute::float("density", 1, density),
            ],
        }
    }
}

/// Re-sorts the particles and rebuilds the neighbourhood, densities and
/// factors of `solver` (what every step starts with); returns the
/// fluid–fluid pair count. For the benchmark.
#[doc(hidden)]
pub fn bench_neighbourhood(solver: &mut Solver) -> usize {
    solver.current = None;
    solver.prepare();
    solver.current.as_ref().map_or(0, |c| c.fluid.pair_count())
}
