//! The stylized surface pattern of 3D water (paper §5.3, DESIGN.md §7):
//! every surface point is a crest, a wall or elsewhere, from the local air
//! V_air,h gathered from concave and bubble particles, the normal against
//! the up axis w, and the state of the nearest particle under an
//! anisotropic distance; crests take the air colour fading with distance,
//! walls take bands I_air = V_air,h (cos(2π b h_z)/2 + 1/2) between two
//! colours, elsewhere keeps the water colour.
//!
//! Choices where the paper is terse (written down here and in the README):
//! - V_air,h = Σ V_air,i W(|h − x_i| / r_k) over concave and bubble
//!   particles, with the compact kernel W(s) = (1 − s²)³ (W(0) = 1, zero
//!   from s = 1) and r_k = `pattern_radius` · R: a particle sitting at the
//!   hit point contributes its own air.
//! - The nearest state N_s minimizes (w_x Δx)² + (w_v Δv)² + (w_z Δz)² over
//!   the particles within r_k, Δ = x_i − h, v the up axis (−gravity) and x,
//!   z the horizontal axes; w_v is the vertical weight (1/4) where the
//!   particle is above the hit point and 1 (unweighted) where it is below,
//!   so particles above win, as the paper asks.
//! - The crest colour fades with the distance from the hit point to the
//!   nearest concave or air-carrying bubble particle: full at 0, water
//!   colour from `crest_falloff` · R on (smoothstep; or a hard cut there).

use glam::Vec3;

use crate::params::Params;
use crate::sequence::{Dimension, ParticleFrame};
use crate::spatial::grid::UniformGrid;
use crate::state::{ParticleState, VisualFrame};

/// What the pattern needs to know around a surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirSample {
    /// V_air,h: the kernel-weighted air of concave and bubble particles.
    pub v_air: f32,
    /// N_s: the state of the nearest particle (anisotropic distance), if any is within reach.
    pub nearest_state: Option<ParticleState>,
    /// Distance to the nearest concave particle or bubble with air (∞ when none is within reach).
    pub air_distance: f32,
}

impl AirSample {
    pub const NONE: AirSample = AirSample {
        v_air: 0.0,
        nearest_state: None,
        air_distance: f32::INFINITY,
    };
}

/// The class of a surface point (Eq. 15).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// h_s^c: the top of a wave (air colour, fading).
    Crest,
    /// h_s^w: the steep face of a wave (bands).
    Wall,
    /// h_s^s: everything else (water colour).
    Elsewhere,
}

/// The particles' states and air, indexed for gathering around a point.
pub struct AirIndex {
    positions: Vec<Vec3>,
    state: Vec<ParticleState>,
    air: Vec<f32>,
    grid: Option<UniformGrid>,
    /// Kernel support r_k.
    reach: f32,
    up: Vec3,
    weights: [f32; 3],
}

/// The up axis w: against gravity, +y without gravity.
pub fn up_axis(p: &Params) -> Vec3 {
    let g = Vec3::from_array(p.gravity);
    if g.length_squared() > 0.0 {
        -g.normalize()
    } else {
        Vec3::Y
    }
}

/// The horizontal axes (x, z) of the nearest-state distance for the up
/// axis `up`: x is the world's x made perpendicular to `up`.
pub fn horizontal_axes(up: Vec3) -> (Vec3, Vec3) {
    let x = Vec3::X - up * up.x;
    let e1 = if x.length_squared() > 1e-6 {
        x.normalize()
    } else {
        Vec3::Z
    };
    (e1, up.cross(e1))
}

impl AirIndex {
    /// Indexes a frame's particles with their visual state.
    pub fn new(frame: &ParticleFrame, visual: &VisualFrame, radius: f32, params: &Params) -> Self {
        Self::from_particles(&frame.positions, &visual.state, &visual.air, radius, params)
    }

    /// Indexes particles given as parallel slices.
    pub fn from_particles(
        positions: &[Vec3],
        state: &[ParticleState],
        air: &[f32],
        radius: f32,
        params: &Params,
    ) -> Self {
        assert!(positions.len() == state.len() && state.len() == air.len());
        let reach = (params.pattern_radius * radius).max(1e-9);
        let grid = (!positions.is_empty())
            .then(|| UniformGrid::for_radius(positions, reach, Dimension::Three));
        Self {
            positions: positions.to_vec(),
            state: state.to_vec(),
            air: air.to_vec(),
            grid,
            reach,
            up: up_axis(params),
            weights: params.pattern_weights,
        }
    }

    /// No particles: every point is "elsewhere".
    pub fn empty(params: &Params) -> Self {
        Self::from_particles(&[], &[], &[], 1.0, params)
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The particles' positions, states and air (parallel slices).
    pub fn particles(&self) -> (&[Vec3], &[ParticleState], &[f32]) {
        (&self.positions, &self.state, &self.air)
    }

    /// The kernel support r_k, the up axis w and the nearest-state weights.
    pub fn settings(&self) -> (f32, Vec3, [f32; 3]) {
        (self.reach, self.up, self.weights)
    }

    /// V_air,h, N_s and the distance to the nearest air at `h`.
    pub fn sample(&self, h: Vec3) -> AirSample {
        let Some(grid) = &self.grid else {
            return AirSample::NONE;
        };
        let up = self.up;
        let (e1, e2) = horizontal_axes(up);
        let r2 = self.reach * self.reach;
        let inv_r2 = 1.0 / r2;
        let [wx, wv, wz] = self.weights;
        let mut v_air = 0.0f32;
        let mut nearest = (f32::INFINITY, u32::MAX);
        let mut air_d2 = f32::INFINITY;
        grid.for_each_candidate(h, |i| {
            let d = self.positions[i as usize] - h;
            let d2 = d.length_squared();
            if d2 >= r2 {
                return;
            }
            let state = self.state[i as usize];
            let air = self.air[i as usize];
            let carries = match state {
                ParticleState::Concave => true,
                ParticleState::Bubble => air > 0.0,
                _ => false,
            };
            if carries {
                let s = 1.0 - d2 * inv_r2;
                v_air += air * s * s * s;
                air_d2 = air_d2.min(d2);
            }
            let vertical = d.dot(up);
            let w_v = if vertical > 0.0 { wv } else { 1.0 };
            let a = (wx * d.dot(e1)).powi(2) + (w_v * vertical).powi(2) + (wz * d.dot(e2)).powi(2);
            // Ties go to the lower index, so the result does not depend on the visiting order.
            if a < nearest.0 || (a == nearest.0 && i < nearest.1) {
                nearest = (a, i);
            }
        });
        AirSample {
            v_air,
            nearest_state: (nearest.1 != u32::MAX).then(|| self.state[nearest.1 as usize]),
            air_distance: air_d2.sqrt(),
        }
    }
}

/// The pattern's settings, read once per image.
#[derive(Debug, Clone, Copy)]
pub struct Pattern {
    pub up: Vec3,
    pub ce: f32,
    pub tolerance: f32,
    pub crest_falloff: f32,
    pub hard_cutoff: bool,
    pub band_axis: Vec3,
    /// 2π × bands per unit.
    pub band_frequency: f32,
    pub water: [f32; 3],
    pub crest: [f32; 3],
    pub wall_a: [f32; 3],
    pub wall_b: [f32; 3],
}

fn rgb(c: crate::params::Rgba) -> [f32; 3] {
    let l = c.to_linear();
    [l[0], l[1], l[2]]
}

fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

impl Pattern {
    pub fn new(p: &Params, radius: f32) -> Self {
        let axis = Vec3::from_array(p.wall_band_axis);
        Self {
            up: up_axis(p),
            ce: p.pattern_ce,
            tolerance: p.pattern_tolerance,
            crest_falloff: p.crest_falloff * radius,
            hard_cutoff: p.crest_hard_cutoff,
            band_axis: if axis.length_squared() > 0.0 {
                axis.normalize()
            } else {
                Vec3::Z
            },
            band_frequency: std::f32::consts::TAU * p.wall_bands,
            water: rgb(p.water_fill),
            crest: rgb(p.crest_color),
            wall_a: rgb(p.wall_color_a),
            wall_b: rgb(p.wall_color_b),
        }
    }

    /// Eq. 15: crest where the nearest state is concave, or with much air
    /// (V_air,h⁸ above the tolerance) on a surface facing up (n·w ≥ c_e);
    /// wall with any air on a steeper surface; elsewhere otherwise.
    pub fn classify(&self, sample: &AirSample, normal: Vec3) -> Region {
        let facing_up = normal.dot(self.up) >= self.ce;
        let crest = sample.v_air.powi(8) > self.tolerance && facing_up;
        let wall = sample.v_air > self.tolerance && !facing_up;
        if sample.nearest_state == Some(ParticleState::Concave) || crest {
            Region::Crest
        } else if wall {
            Region::Wall
        } else {
            Region::Elsewhere
        }
    }

    /// The weight of the crest colour at a distance from the nearest air.
    pub fn crest_weight(&self, distance: f32) -> f32 {
        let s = distance / self.crest_falloff.max(1e-9);
        if self.hard_cutoff {
            if s < 1.0 { 1.0 } else { 0.0 }
        } else if s >= 1.0 {
            0.0
        } else {
            1.0 - s * s * (3.0 - 2.0 * s)
        }
    }

    /// Eq. 16: I_air = V_air,h (cos(2π b h_z)/2 + 1/2), V_air,h clamped to [0, 1].
    pub fn bands(&self, sample: &AirSample, point: Vec3) -> f32 {
        let h_z = point.dot(self.band_axis);
        sample.v_air.clamp(0.0, 1.0) * ((self.band_frequency * h_z).cos() * 0.5 + 0.5)
    }

    /// The linear-light albedo at a surface point with outward unit normal.
    pub fn albedo(&self, sample: &AirSample, point: Vec3, normal: Vec3) -> ([f32; 3], Region) {
        let region = self.classify(sample, normal);
        let colour = match region {
            Region::Crest => mix(
                self.water,
                self.crest,
                self.crest_weight(sample.air_distance),
            ),
            Region::Wall => mix(self.wall_a, self.wall_b, self.bands(sample, point)),
            Region::Elsewhere => self.water,
        };
        (colour, region)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classification_follows_eq_15() {
        let p = Params::defaults(Dimension::Three);
        let pattern = Pattern::new(&p, 0.01);
        let air = |v: f32, s: Option<ParticleState>| AirSample {
            v_air: v,
            nearest_state: s,
            air_distance: 0.0,
        };
        let up = Vec3::Y;
        let side = Vec3::X;
        let d = Some(ParticleState::Droplet);
        assert_eq!(pattern.classify(&air(0.0, d), up), Region::Elsewhere);
        assert_eq!(pattern.classify(&air(0.9, d), up), Region::Crest);
        // Little air on a flat top: V⁸ is below the tolerance.
        assert_eq!(pattern.classify(&air(0.2, d), up), Region::Elsewhere);
        assert_eq!(pattern.classify(&air(0.2, d), side), Region::Wall);
        assert_eq!(pattern.classify(&air(0.9, d), side), Region::Wall);
        // A concave nearest particle makes a crest whatever the normal.
        let c = Some(ParticleState::Concave);
        assert_eq!(pattern.classify(&air(0.9, c), side), Region::Crest);
        assert_eq!(pattern.crest_weight(0.0), 1.0);
        assert_eq!(pattern.crest_weight(1.0), 0.0);
        assert!((pattern.crest_weight(0.015) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn the_nearest_state_prefers_particles_above() {
        let p = Params::defaults(Dimension::Three);
        let r = 0.01;
        // One particle 1.2R below the point, one 2R above it.
        let positions = [Vec3::new(0.0, -0.012, 0.0), Vec3::new(0.0, 0.02, 0.0)];
        let states = [ParticleState::Droplet, ParticleState::Concave];
        let index = AirIndex::from_particles(&positions, &states, &[0.0, 0.5], r, &p);
        let s = index.sample(Vec3::ZERO);
        assert_eq!(s.nearest_state, Some(ParticleState::Concave));
        assert!((s.air_distance - 0.02).abs() < 1e-6);
        let w = 1.0 - (0.02f32 / 0.03).powi(2);
        assert!((s.v_air - 0.5 * w * w * w).abs() < 1e-6);
        // Out of reach: nothing.
        assert_eq!(index.sample(Vec3::new(1.0, 0.0, 0.0)), AirSample::NONE);
    }
}
