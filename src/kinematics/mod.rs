//! Per-frame kinematics (DESIGN.md §3): neighbours within the support
//! radius h = 4R, SPH density, colour-field normals with a surface flag,
//! Ihmsen et al.'s curvature κ (convex neighbours only, crest moving
//! outward), the trapped-air velocity difference, and the local mean
//! velocity. Each pass runs in parallel (rayon) or sequentially; both give
//! bit-identical results.

pub mod kernel;

use glam::Vec3;

use crate::parallel::{Execution, map_indices};
pub use crate::spatial::grid::{NeighbourLists, UniformGrid};
use kernel::{CubicSpline, linear_weight};

use crate::spatial::Dimension;

/// Settings of the kinematics stage.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct KinematicsParams {
    /// Support radius in particle radii (SPlisHSPlasH uses 4).
    pub support_factor: f32,
    /// |n| above which a particle is on the surface.
    pub surface_threshold: f32,
    /// Curvature counts only where v̂·n̂ is at least this (crest moving out).
    pub crest_alignment: f32,
}

impl Default for KinematicsParams {
    fn default() -> Self {
        Self {
            support_factor: 4.0,
            surface_threshold: 0.35,
            crest_alignment: 0.6,
        }
    }
}

/// What the kinematics stage needs of a frame.
#[derive(Debug, Clone, Copy)]
pub struct KinematicsInput<'a> {
    pub positions: &'a [Vec3],
    pub velocities: &'a [Vec3],
    pub dimension: Dimension,
    /// Particle radius R (half the rest spacing).
    pub radius: f32,
    /// Rest density ρ0; particle mass is ρ0 (2R)^d.
    pub rest_density: f32,
    /// Each particle's mass in units of ρ0 (2R)^d (`None`: all 1): a
    /// coarse visual particle weighs its members over E^d.
    pub masses: Option<&'a [f32]>,
}

/// Kinematic quantities of every particle of one frame, in input order.
pub struct Kinematics {
    /// Support radius h.
    pub support: f32,
    pub neighbours: NeighbourLists,
    /// SPH density (fluid particles only).
    pub density: Vec<f32>,
    /// Colour-field normal n = −h Σ (m/ρ) ∇W, pointing out of the liquid;
    /// |n| ≈ 0 inside and ≈ 1 on the surface.
    pub normal: Vec<Vec3>,
    /// |n| above the surface threshold.
    pub surface: Vec<bool>,
    /// Curvature κ = Σ (1 − n̂_i·n̂_j) W̃ over surface neighbours j behind i
    /// ((x_j − x_i)·n̂_i < 0); 0 for non-surface particles and where the
    /// crest test v̂·n̂ ≥ `crest_alignment` fails.
    pub curvature: Vec<f32>,
    /// Ihmsen's velocity difference (trapped-air potential).
    pub velocity_difference: Vec<f32>,
    /// Local mean velocity Σ W̃ v / Σ W̃ (self included).
    pub mean_velocity: Vec<Vec3>,
}

impl Kinematics {
    /// Particle mass m = ρ0 (2R)^d.
    pub fn particle_mass(radius: f32, rest_density: f32, dimension: Dimension) -> f32 {
        let d = 2.0 * radius;
        match dimension {
            Dimension::Two => rest_density * d * d,
            Dimension::Three => rest_density * d * d * d,
        }
    }

    /// Computes every quantity on all cores.
    pub fn compute(input: KinematicsInput, params: &KinematicsParams) -> Self {
        Self::compute_with(input, params, Execution::Parallel)
    }

    /// The single-threaded twin of [`compute`](Self::compute).
    pub fn compute_sequential(input: KinematicsInput, params: &KinematicsParams) -> Self {
        Self::compute_with(input, params, Execution::Sequential)
    }

    /// Computes every quantity (DESIGN.md §3) in named passes over the
    /// particles in the neighbour lists' rank order: the neighbours, the
    /// SPH density with the flow measures (pass 1), the colour-field
    /// normals (pass 2), the curvature (pass 3), then back to input order.
    pub fn compute_with(
        input: KinematicsInput,
        params: &KinematicsParams,
        execution: Execution,
    ) -> Self {
        assert_eq!(
            input.positions.len(),
            input.velocities.len(),
            "one velocity per particle"
        );
        let h = params.support_factor * input.radius;
        let neighbours = NeighbourLists::build(input.positions, h, input.dimension, execution);
        let ranked = Ranked::new(&input, &neighbours, h);
        let flow = ranked.density_and_flow(execution);
        let density_r: Vec<f32> = flow.iter().map(|p| p.density).collect();
        let normal_r = ranked.normals(&density_r, execution);
        let unit_r: Vec<Vec3> = normal_r.iter().map(|n| n.normalize_or_zero()).collect();
        let surface_r: Vec<bool> = normal_r
            .iter()
            .map(|n| n.length() > params.surface_threshold)
            .collect();
        let curvature_r = ranked.curvature(&unit_r, &surface_r, params.crest_alignment, execution);
        let ranks = RankedKinematics {
            flow: &flow,
            normal: &normal_r,
            surface: &surface_r,
            curvature: &curvature_r,
        };
        ranks.in_input_order(h, neighbours)
    }

    pub fn len(&self) -> usize {
        self.density.len()
    }
    pub fn is_empty(&self) -> bool {
        self.density.is_empty()
    }
    /// Unit normal of particle `i` (zero where the normal vanishes).
    pub fn unit_normal(&self, i: usize) -> Vec3 {
        self.normal[i].normalize_or_zero()
    }
}

/// The particles in the neighbour lists' rank order (copies, for
/// locality), flattened to z = 0 in 2D, with the kernel and the mass the
/// passes share.
struct Ranked<'a> {
    neighbours: &'a NeighbourLists,
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    kernel: CubicSpline,
    h: f32,
    mass: f32,
    /// Each rank's mass in units of `mass` (empty: all 1).
    relative: Vec<f32>,
}

/// Pass 1's result for one particle.
struct Flow {
    density: f32,
    velocity_difference: f32,
    mean_velocity: Vec3,
}

impl<'a> Ranked<'a> {
    fn new(input: &KinematicsInput, neighbours: &'a NeighbourLists, h: f32) -> Self {
        let dimension = input.dimension;
        let flatten = |p: Vec3| {
            if dimension == Dimension::Two {
                Vec3::new(p.x, p.y, 0.0)
            } else {
                p
            }
        };
        let order = neighbours.order();
        let x: Vec<Vec3> = order
            .iter()
            .map(|&i| flatten(input.positions[i as usize]))
            .collect();
        let v: Vec<Vec3> = order
            .iter()
            .map(|&i| flatten(input.velocities[i as usize]))
            .collect();
        let relative = input
            .masses
            .map_or_else(Vec::new, |m| order.iter().map(|&i| m[i as usize]).collect());
        Self {
            neighbours,
            x,
            v,
            kernel: CubicSpline::new(h, dimension),
            h,
            mass: Kinematics::particle_mass(input.radius, input.rest_density, dimension),
            relative,
        }
    }

    /// Pass 1: the SPH density, Ihmsen's velocity difference and the local
    /// mean velocity, per rank (a copy of the loop for equal masses, which
    /// reads no mass per neighbour).
    fn density_and_flow(&self, execution: Execution) -> Vec<Flow> {
        if self.relative.is_empty() {
            self.density_and_flow_with(|_| self.mass, execution)
        } else {
            self.density_and_flow_with(|r| self.mass * self.relative[r], execution)
        }
    }

    fn density_and_flow_with(
        &self,
        mass_of: impl Fn(usize) -> f32 + Sync,
        execution: Execution,
    ) -> Vec<Flow> {
        let (x, v, h, kernel) = (&self.x, &self.v, self.h, &self.kernel);
        let w0 = kernel.value(0.0);
        map_indices(x.len(), execution, |r| {
            let (xi, vi) = (x[r], v[r]);
            let mut rho = mass_of(r) * w0;
            let mut v_diff = 0.0f32;
            let mut weight_sum = 1.0f32; // self, W̃(0) = 1
            let mut v_sum = vi;
            let (ranks, distances) = self.neighbours.neighbour_ranks_and_distances(r);
            for (&s, &dist) in ranks.iter().zip(distances) {
                let s = s as usize;
                let x_ij = xi - x[s];
                rho += mass_of(s) * kernel.value(dist);
                let wt = linear_weight(dist, h);
                weight_sum += wt;
                v_sum += wt * v[s];
                // |v_ij| (1 − v̂_ij·x̂_ij) = |v_ij| − v_ij·x_ij / |x_ij|
                if dist > 1e-12 {
                    let v_ij = vi - v[s];
                    v_diff += (v_ij.length() - v_ij.dot(x_ij) / dist) * wt;
                }
            }
            Flow {
                density: rho,
                velocity_difference: v_diff,
                mean_velocity: v_sum / weight_sum,
            }
        })
    }

    /// Pass 2: the colour-field normals n = −h Σ (m/ρ) ∇W, per rank.
    fn normals(&self, density_r: &[f32], execution: Execution) -> Vec<Vec3> {
        if self.relative.is_empty() {
            self.normals_with(|_| self.mass, density_r, execution)
        } else {
            self.normals_with(|r| self.mass * self.relative[r], density_r, execution)
        }
    }

    fn normals_with(
        &self,
        mass_of: impl Fn(usize) -> f32 + Sync,
        density_r: &[f32],
        execution: Execution,
    ) -> Vec<Vec3> {
        let (x, h, kernel) = (&self.x, self.h, &self.kernel);
        map_indices(x.len(), execution, |r| {
            let xi = x[r];
            let mut acc = Vec3::ZERO;
            let (ranks, distances) = self.neighbours.neighbour_ranks_and_distances(r);
            for (&s, &dist) in ranks.iter().zip(distances) {
                let s = s as usize;
                acc += (mass_of(s) / density_r[s]) * kernel.gradient(xi - x[s], dist);
            }
            -h * acc
        })
    }

    /// Pass 3: the curvature on convex surface particles moving outward
    /// (v̂·n̂ at least `crest_alignment`), per rank.
    fn curvature(
        &self,
        unit_r: &[Vec3],
        surface_r: &[bool],
        crest_alignment: f32,
        execution: Execution,
    ) -> Vec<f32> {
        let (x, v, h) = (&self.x, &self.v, self.h);
        map_indices(x.len(), execution, |r| {
            if !surface_r[r] {
                return 0.0;
            }
            let n_i = unit_r[r];
            let speed = v[r].length();
            if speed <= 1e-9 || (v[r] / speed).dot(n_i) < crest_alignment {
                return 0.0;
            }
            let xi = x[r];
            let mut kappa = 0.0;
            let (ranks, distances) = self.neighbours.neighbour_ranks_and_distances(r);
            for (&s, &dist) in ranks.iter().zip(distances) {
                let s = s as usize;
                // Only surface neighbours have a meaningful normal direction:
                // inside the liquid n ≈ 0 and its direction is noise.
                if surface_r[s] && (x[s] - xi).dot(n_i) < 0.0 {
                    kappa += (1.0 - n_i.dot(unit_r[s])) * linear_weight(dist, h);
                }
            }
            kappa
        })
    }
}

/// The passes' results, per rank.
struct RankedKinematics<'a> {
    flow: &'a [Flow],
    normal: &'a [Vec3],
    surface: &'a [bool],
    curvature: &'a [f32],
}

impl RankedKinematics<'_> {
    /// The last phase: every quantity back in input order.
    fn in_input_order(&self, support: f32, neighbours: NeighbourLists) -> Kinematics {
        let order = neighbours.order();
        let n = order.len();
        let mut density = vec![0.0; n];
        let mut normal = vec![Vec3::ZERO; n];
        let mut surface = vec![false; n];
        let mut curvature = vec![0.0; n];
        let mut velocity_difference = vec![0.0; n];
        let mut mean_velocity = vec![Vec3::ZERO; n];
        for (r, &i) in order.iter().enumerate() {
            let i = i as usize;
            density[i] = self.flow[r].density;
            velocity_difference[i] = self.flow[r].velocity_difference;
            mean_velocity[i] = self.flow[r].mean_velocity;
            normal[i] = self.normal[r];
            surface[i] = self.surface[r];
            curvature[i] = self.curvature[r];
        }
        Kinematics {
            support,
            neighbours,
            density,
            normal,
            surface,
            curvature,
            velocity_difference,
            mean_velocity,
        }
    }
}
