//! Implicit fields of the visual particles (paper §4–5.1, DESIGN.md §5–6)
//! and their combination into the layers water, bubbles, foam and streak.

pub mod blend;
pub mod blob;
pub mod body;
pub mod closing;
pub mod droplet;
pub mod index;
pub mod profile;
pub mod ring;
pub mod shapes;
pub mod streak;

use glam::Vec3;
use rayon::prelude::*;

pub use blend::Sample;
pub use index::{Kind, ShapeIndex};
pub use profile::ISO;
pub use shapes::{FrameShapes, ShapeInput, ViewRay, build_shapes, build_shapes_with};

use crate::params::BubbleBlend;
use crate::sequence::Dimension;

/// Grid spacing of water area/volume measurements, in particle radii (the
/// `stats` command, the editor's plot).
pub fn measure_spacing(dimension: Dimension) -> f32 {
    match dimension {
        Dimension::Two => 0.25,
        Dimension::Three => 0.5,
    }
}

/// The layers at one point: water = max(Σ droplets, body surface) + max* concave (sum of the
/// two), bubbles = O() or max of bubbles, foam = max, streak = Σ.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Layers {
    pub water: Sample,
    pub bubbles: Sample,
    pub foam: Sample,
    pub streak: f32,
}

/// How an evaluation takes the body surface.
#[derive(Debug, Clone, Copy)]
enum BodyPart {
    /// Gathered from the members, with its exact gradient.
    Gradient,
    /// Gathered, value only (the water layer's gradient misses it).
    Value,
    /// Given by the caller (from an interpolated lattice of its sums).
    Given(Sample),
}

/// A frame's primitives with their index: everything needed to evaluate
/// the layers anywhere.
pub struct FrameField {
    pub shapes: FrameShapes,
    pub index: ShapeIndex,
    pub dimension: Dimension,
    /// The particle radius R the shapes were built with (the scale of renders).
    pub radius: f32,
}

impl FrameField {
    /// Indexes the shapes with cells of about twice the particle radius.
    pub fn new(shapes: FrameShapes, radius: f32, dimension: Dimension) -> Self {
        let index = ShapeIndex::build(&shapes, 2.0 * radius, dimension);
        Self {
            shapes,
            index,
            dimension,
            radius,
        }
    }

    /// False where no primitive can reach `q` (every layer is zero there).
    #[inline]
    pub fn reaches(&self, q: Vec3) -> bool {
        !self.index.at(q).is_empty()
    }

    /// The layers at `q`, folding each state's contributions in id order.
    #[inline]
    pub fn evaluate(&self, q: Vec3) -> Layers {
        self.evaluate_with(q, true, BodyPart::Gradient)
    }

    /// The water, bubble and foam layers at `q`, without the streak (which
    /// 3D renders do not draw): the same values as [`evaluate`](Self::evaluate).
    #[inline]
    pub fn evaluate_surfaces(&self, q: Vec3) -> Layers {
        self.evaluate_with(q, false, BodyPart::Gradient)
    }

    /// The values of the water, foam and bubble layers at `q`, as
    /// [`evaluate_surfaces`](Self::evaluate_surfaces) gives them, without
    /// the body surface's gradient (its costly part): what a 3D field grid
    /// samples.
    #[inline]
    pub fn surface_values(&self, q: Vec3) -> [f32; 3] {
        let l = self.evaluate_with(q, false, BodyPart::Value);
        [l.water.value, l.foam.value, l.bubbles.value]
    }

    /// [`surface_values`](Self::surface_values) with the body surface's
    /// value given (`body`, from an interpolated lattice of its sums):
    /// the members are not visited.
    #[inline]
    pub fn surface_values_with_body(&self, q: Vec3, body: f32) -> [f32; 3] {
        let l = self.evaluate_with(q, false, BodyPart::Given(Sample::new(body, Vec3::ZERO)));
        [l.water.value, l.foam.value, l.bubbles.value]
    }

    /// [`evaluate_surfaces`](Self::evaluate_surfaces) with the body
    /// surface's value and gradient given (`body`, from an interpolated
    /// lattice of its sums): what a 3D render shades a hit with, the
    /// members not visited.
    #[inline]
    pub fn evaluate_surfaces_with_body(&self, q: Vec3, body: (f32, Vec3)) -> Layers {
        self.evaluate_with(q, false, BodyPart::Given(Sample::new(body.0, body.1)))
    }

    #[inline]
    fn evaluate_with(&self, q: Vec3, with_streak: bool, body_part: BodyPart) -> Layers {
        let shapes = &self.shapes;
        let phi_max = shapes.droplet_phi_max;
        let mut droplets = Sample::ZERO;
        // The droplet whose chunks are being visited, and its closest point so far.
        let mut current = u32::MAX;
        let mut best = (f32::INFINITY, Vec3::ZERO, 0.0f32);
        let finish = |best: (f32, Vec3, f32), droplets: &mut Sample| {
            if best.0 < 1.0 {
                let (v, g) = droplet::falloff_at(best.0, q, best.1, best.2, phi_max);
                *droplets = blend::sum(*droplets, Sample::new(v, g));
            }
        };
        let mut body = body::BodySums::default();
        let planar = self.dimension == Dimension::Two;
        let mut concave = Sample::ZERO;
        let mut bubbles: Option<Sample> = None;
        let mut foam = Sample::ZERO;
        let mut streak = 0.0;
        for &entry in self.index.at(q) {
            let (kind, i) = index::unpack(entry);
            match kind {
                Kind::Droplet => {
                    let c = &shapes.chunks[i];
                    if c.droplet != current {
                        finish(best, &mut droplets);
                        current = c.droplet;
                        best = (f32::INFINITY, Vec3::ZERO, 0.0);
                    }
                    if q.cmplt(c.min).any() || q.cmpgt(c.max).any() {
                        continue;
                    }
                    let candidate = droplet::nodes_h(shapes.chunk_nodes(c), q);
                    if candidate.0 < best.0 {
                        best = candidate;
                    }
                }
                Kind::Disc => {
                    let d = shapes.discs[i];
                    let offset = q - d.center;
                    let d2 = offset.length_squared();
                    let r2 = d.reach * d.reach;
                    if d2 < r2 {
                        let dist = d2.sqrt();
                        let (v, slope) = profile::falloff(dist / d.reach, phi_max);
                        let g = if dist > 0.0 {
                            offset * (slope / (dist * d.reach))
                        } else {
                            Vec3::ZERO
                        };
                        droplets = blend::sum(droplets, Sample::new(v, g));
                    }
                }
                Kind::Body => {
                    if let Some(kernel) = &shapes.body_kernel {
                        match body_part {
                            BodyPart::Gradient => {
                                kernel.gather(&mut body, &shapes.body[i], q, planar)
                            }
                            BodyPart::Value => kernel.gather_value(&mut body, &shapes.body[i], q),
                            // Members end the list: nothing else follows.
                            BodyPart::Given(_) => break,
                        }
                    }
                }
                Kind::Concave => {
                    let (v, g) = shapes.concave[i].1.evaluate(q);
                    if v != 0.0 {
                        concave = blend::max_star(concave, Sample::new(v, g));
                    }
                }
                Kind::Bubble => {
                    let (v, g) = shapes.bubbles[i].1.evaluate(q);
                    if v != 0.0 {
                        let s = Sample::new(v, g);
                        bubbles = Some(match bubbles {
                            None => s,
                            Some(acc) => match shapes.bubble_blend {
                                BubbleBlend::Opposing => blend::opposing(acc, s),
                                BubbleBlend::Max => blend::max(acc, s),
                            },
                        });
                    }
                }
                Kind::Foam => {
                    let (v, g) = shapes.foam[i].1.evaluate(q);
                    if v != 0.0 {
                        foam = blend::max(foam, Sample::new(v, g));
                    }
                }
                Kind::Streak => {
                    if with_streak {
                        streak += shapes.streak[i].1.evaluate(q)
                    }
                }
            }
        }
        finish(best, &mut droplets);
        if let Some(kernel) = &shapes.body_kernel {
            let sample = match body_part {
                BodyPart::Given(sample) => sample,
                _ => {
                    let (v, g) = kernel.finish(&body, q);
                    Sample::new(v, g)
                }
            };
            droplets = blend::max(droplets, sample);
        }
        Layers {
            water: blend::sum(droplets, concave),
            bubbles: bubbles.unwrap_or(Sample::ZERO),
            foam,
            streak,
        }
    }

    /// Area (2D) or volume (3D) of {water ≥ 0.5}, by the midpoint rule on a
    /// grid of the given spacing over the cells that hold water primitives.
    pub fn water_measure(&self, spacing: f32) -> f64 {
        let cells =
            self.index
                .occupied_cells(&[Kind::Droplet, Kind::Disc, Kind::Body, Kind::Concave]);
        let size = self.index.cell_size();
        let n = (size / spacing).ceil().max(1.0) as usize;
        let step = size / n as f32;
        let planar = self.dimension == Dimension::Two;
        let nz = if planar { 1 } else { n };
        let per_point = if planar {
            (step as f64).powi(2)
        } else {
            (step as f64).powi(3)
        };
        cells
            .par_iter()
            .map(|&corner| {
                let mut inside = 0usize;
                for k in 0..nz {
                    for j in 0..n {
                        for i in 0..n {
                            let z = if planar { 0.0 } else { (k as f32 + 0.5) * step };
                            let q = corner
                                + Vec3::new((i as f32 + 0.5) * step, (j as f32 + 0.5) * step, z);
                            if self.evaluate(q).water.value >= ISO {
                                inside += 1;
                            }
                        }
                    }
                }
                inside as f64 * per_point
            })
            .sum()
    }
}
