//! The §5.3 surface pattern at a mesh's vertices, as numbers a shader can
//! use: crest weight, wall intensity and air. They are the quantities the
//! 3D renderer's `Pattern::albedo` mixes its colours with.

use rayon::prelude::*;

use super::extract::SurfaceMesh;
use crate::render::AirIndex;
use crate::render::pattern::{Pattern, Region};

/// Fills `mesh`'s crest, wall and air attributes from the particles' air
/// (`air`) and the pattern's settings: at each vertex, with its normal,
/// - crest: the crest colour's weight (fading with the distance to the
///   nearest air) where Eq. 15 makes the vertex a crest, else 0;
/// - wall: the band intensity I_air of Eq. 16 where it makes it a wall,
///   else 0;
/// - air: V_air,h.
pub fn fill_pattern(mesh: &mut SurfaceMesh, air: &AirIndex, pattern: &Pattern) {
    let values: Vec<(f32, f32, f32)> = mesh
        .positions
        .par_iter()
        .zip(mesh.normals.par_iter())
        .map(|(&p, &n)| {
            let sample = air.sample(p);
            let (crest, wall) = match pattern.classify(&sample, n) {
                Region::Crest => (pattern.crest_weight(sample.air_distance), 0.0),
                Region::Wall => (0.0, pattern.bands(&sample, p)),
                Region::Elsewhere => (0.0, 0.0),
            };
            (crest, wall, sample.v_air)
        })
        .collect();
    mesh.crest = values.iter().map(|v| v.0).collect();
    mesh.wall = values.iter().map(|v| v.1).collect();
    mesh.air = values.iter().map(|v| v.2).collect();
}
