//! Small 3D test scenes shared by the 3D render tests (CPU and GPU).

use std::sync::Arc;

use glam::Vec3;
use kanagawa::fields::{FrameField, ShapeInput, ViewRay, build_shapes};
use kanagawa::parallel::Execution;
use kanagawa::params::{Params, builtin_preset};
use kanagawa::render::{AirIndex, Camera, RenderRequest, RgbaImage};
use kanagawa::sequence::{Dimension, ParticleFrame};
use kanagawa::state::{ParticleState, VisualFrame};

/// The particle radius of the scenes.
pub const R: f32 = 0.01;

/// A 3D frame of particles with ids 0, 1, ...
pub fn frame(positions: &[Vec3], velocities: &[Vec3], time: f32) -> ParticleFrame {
    super::frame_in(Dimension::Three, positions, velocities, time)
}

/// A visual frame with these states and air, settled.
pub fn visual(states: &[ParticleState], air: &[f32]) -> VisualFrame {
    VisualFrame::settled(states.to_vec(), air.to_vec())
}

/// A scene: particles, their states and air, and earlier frames.
pub struct Scene {
    pub now: ParticleFrame,
    pub history: Vec<Arc<ParticleFrame>>,
    pub visual: VisualFrame,
}

impl Scene {
    pub fn still(positions: &[Vec3], states: &[ParticleState], air: &[f32]) -> Self {
        Self {
            now: frame(positions, &vec![Vec3::ZERO; positions.len()], 0.0),
            history: vec![],
            visual: visual(states, air),
        }
    }

    /// The frame's fields for `camera` (crests face its eye) and its air index.
    pub fn field(&self, params: &Params, camera: &Camera) -> (FrameField, AirIndex) {
        let shapes = build_shapes(ShapeInput {
            frame: &self.now,
            visual: &self.visual,
            history: &self.history,
            params,
            radius: R,
            dimension: Dimension::Three,
            view: Some(ViewRay::Eye(camera.eye())),
        });
        let field = FrameField::new(shapes, R, Dimension::Three);
        let air = AirIndex::new(&self.now, &self.visual, R, params);
        (field, air)
    }

    pub fn render(
        &self,
        params: &Params,
        camera: &Camera,
        size: (u32, u32),
        execution: Execution,
    ) -> RgbaImage {
        let (field, air) = self.field(params, camera);
        super::cpu_image(&RenderRequest {
            execution,
            ..RenderRequest::space(&field, params, size, camera, &air)
        })
    }
}

/// A block of nx × ny × nz particles 2R apart around the origin.
pub fn slab(nx: usize, ny: usize, nz: usize) -> Vec<Vec3> {
    let origin = -Vec3::new(nx as f32 - 1.0, ny as f32 - 1.0, nz as f32 - 1.0) * R;
    super::lattice(origin, nx, ny, nz, R)
}

/// A small frame with every effect: a water block with a concave crest,
/// a wall with bubble air behind it, a flying droplet with a tail, foam.
pub fn small_scene() -> Scene {
    let mut positions = slab(14, 5, 8);
    let n_block = positions.len();
    positions.push(Vec3::new(0.06, 0.12, 0.0)); // flying droplet
    positions.push(Vec3::new(-0.04, 0.07, 0.03)); // foam on the surface
    let mut velocities = vec![Vec3::ZERO; positions.len()];
    velocities[n_block] = Vec3::new(1.0, 1.2, 0.3);
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    let (top, x_max) = positions[..n_block]
        .iter()
        .fold((f32::MIN, f32::MIN), |(t, x), p| (t.max(p.y), x.max(p.x)));
    for i in 0..n_block {
        let p = positions[i];
        if p.y >= top - 1e-6 && p.x.abs() < 0.02 && p.z.abs() < 0.05 {
            states[i] = ParticleState::Concave;
            air[i] = 0.9;
            velocities[i] = Vec3::X;
        } else if (p.x - (x_max - 2.0 * R)).abs() < 1e-6 {
            states[i] = ParticleState::Bubble;
            air[i] = 0.8;
        }
    }
    states[n_block + 1] = ParticleState::Foam;
    air[n_block + 1] = 0.5;
    let now = frame(&positions, &velocities, 0.0);
    let history: Vec<Arc<ParticleFrame>> = (1..=6)
        .map(|k| {
            let mut p = positions.clone();
            p[n_block] -= velocities[n_block] * 0.02 * k as f32
                + Vec3::new(0.0, -0.002 * (k * k) as f32, 0.0);
            Arc::new(frame(&p, &velocities, -0.02 * k as f32))
        })
        .collect();
    Scene {
        now,
        history,
        visual: visual(&states, &air),
    }
}

pub fn small_params() -> Params {
    let mut p = builtin_preset("wave-3d").unwrap().params(Dimension::Three);
    p.droplet_tails = true;
    p.wall_bands = 12.0;
    p.wall_band_axis = [0.0, 1.0, 0.0];
    p
}

pub fn small_camera() -> Camera {
    Camera {
        target: Vec3::new(0.0, 0.03, 0.0),
        yaw_deg: 50.0,
        pitch_deg: 25.0,
        distance: 0.5,
        fov_y_deg: 40.0,
    }
}

/// A frame of ../shared's dambreak3d with the `wave-3d` preset: the
/// simulation, the frame's index, its visual state (computed from frame
/// 1) and the preset's values.
pub fn dambreak3d_frame(
    data: &std::path::Path,
    number: i64,
) -> (
    Arc<kanagawa::sequence::Simulation>,
    usize,
    Arc<VisualFrame>,
    Params,
) {
    use kanagawa::sequence::{Simulation, SimulationOptions};
    let sim = Arc::new(
        Simulation::open(
            &data.join("splishsplash/dambreak3d"),
            SimulationOptions::default(),
        )
        .unwrap(),
    );
    let preset = builtin_preset("wave-3d").unwrap();
    let params = preset.params(Dimension::Three);
    let mut timeline = kanagawa::state::VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    let index = sim
        .info()
        .frame_numbers
        .iter()
        .position(|&k| k == number)
        .unwrap();
    let visual = timeline
        .compute_until(index, &std::sync::atomic::AtomicBool::new(false), |_, _| {})
        .unwrap();
    (sim, index, visual, params)
}

/// Frame `index`'s field built for `camera`'s eye (Eq. 8 makes crests
/// view-dependent) and its air index: what a 3D render of it needs.
#[allow(dead_code)]
pub fn eye_field(
    sim: &Arc<kanagawa::sequence::Simulation>,
    index: usize,
    visual: &VisualFrame,
    params: &Params,
    camera: &Camera,
) -> (FrameField, AirIndex) {
    let field = kanagawa::pipeline::frame_field(
        sim,
        index,
        visual,
        params,
        Some(ViewRay::Eye(camera.eye())),
    )
    .unwrap();
    let air = AirIndex::new(&sim.frame(index).unwrap(), visual, sim.radius(), params);
    (field, air)
}
