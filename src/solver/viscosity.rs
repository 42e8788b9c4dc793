//! Non-pressure accelerations: gravity and SPlisHSPlasH's "standard"
//! viscosity (its `Viscosity_Standard`, after Monaghan 2005):
//!
//! a_i = 2(d+2) ν Σ_j (V/ρ̂_j) (v_ij·x_ij) / (|x_ij|² + 0.01h²) ∇W_ij
//!
//! with ν the kinematic viscosity (m²/s); walls are free-slip. It conserves momentum, damps approaching pairs only
//! along their line, and its explicit time-step limit (≈ 0.1 h²/ν) is part
//! of the solver's CFL choice.

use glam::Vec3;

use super::dfsph::Hood;
use super::{SolverParams, fill};
use crate::sequence::Dimension;

/// Gravity plus viscosity for every particle into `out`.
pub(crate) fn accelerations(
    hood: &Hood,
    x: &[Vec3],
    v: &[Vec3],
    density: &[f32],
    params: &SolverParams,
    support: f32,
    out: &mut [Vec3],
) {
    let d = match params.dimension {
        Dimension::Two => 8.0,
        Dimension::Three => 10.0,
    };
    let nu = params.viscosity;
    let eps = 0.01 * support * support;
    let g = params.gravity;
    let vol = hood.volume;
    fill(hood.execution, out, |i| {
        let mut a = g;
        if nu > 0.0 {
            let (xi, vi) = (x[i], v[i]);
            let mut sum = Vec3::ZERO;
            for p in hood.fluid.of(i) {
                let j = p.j as usize;
                let xij = xi - x[j];
                let vij = vi - v[j];
                sum += p.g * (vij.dot(xij) / ((xij.length_squared() + eps) * density[j]));
            }
            a += sum * (d * nu * vol);
        }
        a
    });
}
