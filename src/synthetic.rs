//! Synthetic particle sets for benchmarks and tests: jittered lattice
//! blocks that look like settled liquid, with a smooth swirling velocity.

use glam::Vec3;

use crate::formats::{Attribute, Format, RawFrame};
use crate::sequence::Dimension;
use crate::util::XorShift;

/// About `count` particles of radius `radius` on a lattice of spacing 2R in
/// a block twice as wide as high (and deep, in 3D), jittered by 5% of the
/// spacing, with velocities of a swirl around the block's centre.
pub fn liquid_block(count: usize, radius: f32, dimension: Dimension, seed: u64) -> RawFrame {
    let spacing = 2.0 * radius;
    let (nx, ny, nz) = match dimension {
        Dimension::Two => {
            let ny = ((count as f32 / 2.0).sqrt()).round().max(1.0) as usize;
            (count.div_ceil(ny), ny, 1)
        }
        Dimension::Three => {
            let ny = ((count as f32 / 4.0).cbrt()).round().max(1.0) as usize;
            let nx = 2 * ny;
            (nx, ny, count.div_ceil(nx * ny))
        }
    };
    let mut rng = XorShift::new(seed);
    let mut positions = Vec::with_capacity(count);
    let centre = Vec3::new(nx as f32, ny as f32, nz as f32) * 0.5 * spacing;
    'fill: for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if positions.len() == count {
                    break 'fill;
                }
                let jitter = Vec3::new(
                    rng.range(-0.05, 0.05),
                    rng.range(-0.05, 0.05),
                    rng.range(-0.05, 0.05),
                ) * spacing;
                let mut p = Vec3::new(i as f32, j as f32, k as f32) * spacing
                    + Vec3::splat(radius)
                    + jitter;
                if dimension == Dimension::Two {
                    p.z = 0.0;
                }
                positions.push(p);
            }
        }
    }
    let mut velocity = Vec::with_capacity(3 * positions.len());
    for p in &positions {
        let d = *p - centre;
        let v = Vec3::new(-d.y, d.x, 0.0) * 2.0 + Vec3::new(0.0, 0.3, 0.0);
        velocity.extend([
            v.x,
            v.y,
            if dimension == Dimension::Two {
                0.0
            } else {
                0.2 * d.x
            },
        ]);
    }
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    RawFrame {
        format: Format::Bgeo,
        positions,
        attributes: vec![
            Attribute::int("id", 1, ids),
            Attribute::float("velocity", 3, velocity),
        ],
    }
}
