//! Divergence-free SPH (Bender & Koschier 2015, 2017), as SPlisHSPlasH's
//! `TimeStepDFSPH` does it: a divergence solver that makes the velocity
//! field divergence-free at the start of a step, and a constant-density
//! solver that corrects the predicted velocities so the density after the
//! step is ρ0.
//!
//! Everything is in normalised density ρ̂ = ρ/ρ0 and volumes V = m/ρ0 =
//! (2R)^d. With the DFSPH factor
//! α_i = 1 / (|Σ_j V ∇W_ij + ∇Φ_i|² + Σ_j |V ∇W_ij|²)
//! (∇Φ_i: the walls, [`super::boundary`]), a stiffness k_i moves velocities
//! by Δv_i = −V Σ_j (k_i + k_j) ∇W_ij − 2 k_i ∇Φ_i (the walls mirror the
//! particle's pressure). The divergence solver uses k_i = α_i max(Dρ̂_i/Dt,
//! 0) (only where the particle has a full neighbourhood); the density
//! solver uses k_i = α_i (ρ̂*_i − ρ̂_rest) / Δt with ρ̂*_i = max(ρ̂_i + Δt
//! Dρ̂_i/Dt, ρ̂_rest) the predicted density (under-dense surface particles
//! are not pulled in), ρ̂_rest the rest lattice's value ([`Hood::rest`]).
//!
//! Both solvers are Jacobi iterations: each pass computes every k_i from
//! the previous pass, then every velocity from the k's, then every new
//! error, each a pure per-particle function. The average error is summed in
//! fixed chunks in a fixed order, so the result is the same on any number
//! of threads. The density solver runs at least `min_iterations` (2) and
//! stops when the average density error is below `max_density_error` (0.05%
//! by default, SPlisHSPlasH's `maxError`); the divergence solver stops
//! below `max_divergence_error / Δt` (0.1%, `maxErrorV`).

use glam::Vec3;

use super::neighbours::PairLists;
use super::{SolverParams, fill, fixed_sum, update};
use crate::parallel::Execution;

/// The pairs of one step and the fluid particle volume.
pub(crate) struct Hood<'a> {
    pub fluid: &'a PairLists,
    /// Σ ∇Φ of the walls per particle (see [`super::boundary`]).
    pub wall_grad: &'a [Vec3],
    pub volume: f32,
    /// ρ̂ of a particle inside the rest lattice (spacing 2R): 1.00086 in
    /// 2D, 0.99999 in 3D for the cubic spline at h = 4R. The density
    /// solver aims at it rather than at exactly 1, or it would spend its
    /// first step expanding a resting block by 0.09% — at 1 m depth and a
    /// 1 ms step, a 1 m/s jolt.
    pub rest: f32,
    pub execution: Execution,
}

/// Scratch buffers reused from step to step.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    pub error: Vec<f32>,
    pub k: Vec<f32>,
}

impl Scratch {
    fn resize(&mut self, n: usize) {
        self.error.resize(n, 0.0);
        self.k.resize(n, 0.0);
    }
}

/// ρ̂_i = V (W(0) + Σ_j W_ij) + Φ_i (the walls' share).
pub(crate) fn densities(hood: &Hood, w0: f32, wall_density: &[f32], out: &mut [f32]) {
    fill(hood.execution, out, |i| {
        let fluid: f32 = hood.fluid.of(i).iter().map(|p| p.w).sum();
        hood.volume * (w0 + fluid) + wall_density[i]
    });
}

/// The DFSPH factor α_i (0 for a particle without neighbours).
pub(crate) fn factors(hood: &Hood, out: &mut [f32]) {
    let v = hood.volume;
    fill(hood.execution, out, |i| {
        let mut grad = Vec3::ZERO;
        let mut squares = 0.0f32;
        for p in hood.fluid.of(i) {
            let g = p.g * v;
            grad += g;
            squares += g.length_squared();
        }
        grad += hood.wall_grad[i];
        let sum = squares + grad.length_squared();
        if sum > 1e-6 { 1.0 / sum } else { 0.0 }
    })
}

/// Dρ̂_i/Dt = Σ_j V (v_i − v_j)·∇W_ij + v_i·∇Φ_i (walls at rest).
#[inline]
fn density_change(hood: &Hood, v: &[Vec3], i: usize) -> f32 {
    let vi = v[i];
    let mut fluid = 0.0f32;
    for p in hood.fluid.of(i) {
        fluid += (vi - v[p.j as usize]).dot(p.g);
    }
    hood.volume * fluid + vi.dot(hood.wall_grad[i])
}

/// v_i −= V Σ_j (k_i + k_j) ∇W_ij + 2 k_i ∇Φ_i (the wall mirrors k_i).
fn apply(hood: &Hood, k: &[f32], v: &mut [Vec3]) {
    let vol = hood.volume;
    update(hood.execution, v, |i, vi| {
        let ki = k[i];
        let mut dv = Vec3::ZERO;
        for p in hood.fluid.of(i) {
            let sum = ki + k[p.j as usize];
            if sum != 0.0 {
                dv += p.g * sum;
            }
        }
        dv *= vol;
        dv += hood.wall_grad[i] * (2.0 * ki);
        *vi -= dv;
    });
}

/// Iteration count and final average error of a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveStats {
    pub iterations: usize,
    pub error: f32,
}

/// Makes the velocity field divergence-free (compressing part only).
/// `full[i]` says particle i has enough neighbours to be corrected.
pub(crate) fn divergence_solve(
    hood: &Hood,
    alpha: &[f32],
    full: &[bool],
    v: &mut [Vec3],
    dt: f32,
    params: &SolverParams,
    scratch: &mut Scratch,
) -> SolveStats {
    let n = v.len();
    if n == 0 {
        return SolveStats::default();
    }
    scratch.resize(n);
    let eta = params.max_divergence_error / dt;
    let compute_error = |v: &[Vec3], error: &mut [f32]| {
        fill(hood.execution, error, |i| {
            if full[i] {
                density_change(hood, v, i).max(0.0)
            } else {
                0.0
            }
        });
        (fixed_sum(error, hood.execution) / n as f64) as f32
    };
    let mut err = compute_error(v, &mut scratch.error);
    let mut iterations = 0;
    while (err > eta || iterations < 1) && iterations < params.max_iterations {
        let error = &scratch.error;
        fill(hood.execution, &mut scratch.k, |i| error[i] * alpha[i]);
        apply(hood, &scratch.k, v);
        err = compute_error(v, &mut scratch.error);
        iterations += 1;
    }
    SolveStats {
        iterations,
        error: err,
    }
}

/// Corrects predicted velocities so the density after the step is the
/// rest density.
///
/// Warm start (as SPlisHSPlasH does): `stiffness[i]` holds the previous
/// step's total κ_i = Σ k_i / Δt (a pressure over density, independent of
/// Δt: a resting pool needs k ∝ gΔt); half of it is applied first to
/// particles that are compressed, so a resting pool's hydrostatic pressure
/// need not be rebuilt from zero every step. On return it holds this
/// step's total.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pressure_solve(
    hood: &Hood,
    alpha: &[f32],
    density: &[f32],
    stiffness: &mut [f32],
    v: &mut [Vec3],
    dt: f32,
    params: &SolverParams,
    scratch: &mut Scratch,
) -> SolveStats {
    let n = v.len();
    let eta = params.max_density_error;
    let inv_dt = 1.0 / dt;
    let compute_error = |v: &[Vec3], error: &mut [f32]| {
        fill(hood.execution, error, |i| {
            (density[i] + dt * density_change(hood, v, i) - hood.rest).max(0.0)
        });
        (fixed_sum(error, hood.execution) / n as f64) as f32
    };
    compute_error(v, &mut scratch.error);
    {
        let error = &scratch.error;
        update(hood.execution, stiffness, |i, s| {
            *s = if error[i] > 0.0 && s.is_finite() {
                0.5 * *s
            } else {
                0.0
            };
        });
        let st: &[f32] = stiffness;
        fill(hood.execution, &mut scratch.k, |i| st[i] * dt);
        apply(hood, &scratch.k, v);
    }
    let mut err = compute_error(v, &mut scratch.error);
    let mut iterations = 0;
    while (err > eta || iterations < params.min_iterations) && iterations < params.max_iterations {
        let error = &scratch.error;
        fill(hood.execution, &mut scratch.k, |i| {
            error[i] * alpha[i] * inv_dt
        });
        apply(hood, &scratch.k, v);
        let k = &scratch.k;
        update(hood.execution, stiffness, |i, s| *s += k[i] * inv_dt);
        err = compute_error(v, &mut scratch.error);
        iterations += 1;
    }
    SolveStats {
        iterations,
        error: err,
    }
}
