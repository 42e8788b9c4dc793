//! Small test scenes shared by the render tests.

use std::sync::Arc;

use glam::Vec3;
use kanagawa::params::Params;
use kanagawa::sequence::{Dimension, ParticleFrame};
use kanagawa::state::{ParticleState, VisualFrame};

/// The particle radius of the scenes.
pub const R: f32 = 0.01;

/// A 2D frame of particles with ids 0, 1, ...
pub fn frame(positions: &[Vec3], velocities: &[Vec3], time: f32) -> ParticleFrame {
    super::frame_in(Dimension::Two, positions, velocities, time)
}

/// A visual frame with these states and air, settled (1 s in state).
pub fn visual(states: &[ParticleState], air: &[f32]) -> VisualFrame {
    VisualFrame::settled(states.to_vec(), air.to_vec())
}

/// A small frame with every effect: a water block with a concave crest, a
/// droplet with a tail, a bubble with its streak, foam.
pub fn small_scene() -> (ParticleFrame, Vec<Arc<ParticleFrame>>, VisualFrame, Params) {
    let mut positions = super::lattice(Vec3::new(-0.2, -0.15, 0.0), 21, 8, 1, R);
    let n_block = positions.len();
    positions.push(Vec3::new(0.05, 0.12, 0.0)); // flying droplet
    positions.push(Vec3::new(-0.08, -0.1, 0.0)); // bubble
    positions.push(Vec3::new(0.1, -0.01, 0.0)); // foam on the surface
    let mut velocities = vec![Vec3::ZERO; positions.len()];
    velocities[n_block] = Vec3::new(1.0, 1.2, 0.0);
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    let top = positions[..n_block]
        .iter()
        .map(|p| p.y)
        .fold(f32::MIN, f32::max);
    let crest = (0..n_block)
        .filter(|&i| positions[i].y >= top - 1e-6)
        .min_by(|&a, &b| positions[a].x.abs().total_cmp(&positions[b].x.abs()))
        .unwrap();
    states[crest] = ParticleState::Concave;
    air[crest] = 1.0;
    velocities[crest] = Vec3::X;
    states[n_block + 1] = ParticleState::Bubble;
    air[n_block + 1] = 1.0;
    states[n_block + 2] = ParticleState::Foam;
    air[n_block + 2] = 0.5;
    let now = frame(&positions, &velocities, 0.0);
    let history: Vec<Arc<ParticleFrame>> = (1..=6)
        .map(|k| {
            let mut p = positions.clone();
            p[n_block] -= velocities[n_block] * 0.02 * k as f32
                + Vec3::new(0.0, -0.002 * (k * k) as f32, 0.0);
            Arc::new(frame(&p, &velocities, -0.02 * k as f32))
        })
        .collect();
    (
        now,
        history,
        visual(&states, &air),
        Params::defaults(Dimension::Two),
    )
}
