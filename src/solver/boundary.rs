//! Solid boundaries: the simulation box (closed on every side) and finite
//! plane walls inside it (a beach slope), represented by static boundary
//! particles (Akinci et al. 2012) that act as frozen fluid.
//!
//! Sampling. The box is wrapped in two layers of particles on the fluid's
//! own lattice (spacing 2R; the first layer R outside each face, the second
//! 3R), so a fluid particle resting R from a wall sees exactly the
//! neighbourhood it would see inside the liquid and a block at rest starts
//! at rest density. A plane wall is sampled the same way in its own
//! coordinates, two layers behind its liquid side; wall particles closer
//! than 1.5R to an already placed one (where a wall meets the box) are
//! dropped. Each has the rest volume V = (2R)^d. (Akinci's correction
//! V_b = 1/Σ_k W_bk is meant for irregular one-layer samplings; on this
//! regular two-layer lattice it would over-weigh flat walls by ~45% in 2D.)
//!
//! What the solver takes from them ([`WallEffect`], per fluid particle):
//! the walls' share of the density Φ = Σ_b V W_ib, its gradient
//! ∇Φ = Σ_b V ∇W_ib (joins the DFSPH factor and the density change: the
//! walls are at rest), and a hydrostatic term. The walls mirror a
//! particle's pressure in the symmetric form (k_i + k_b) with k_b = k_i,
//! so a stiffness k_i moves the particle by −2 k_i ∇Φ — with k_i alone
//! (SPlisHSPlasH's choice for its one-layer Akinci walls) a particle at the
//! floor of a deep pool is pushed into it by its own pressure. The
//! hydrostatic part of the wall pressure, k_b − k_i = Δt g·(x_b − x_i), is
//! applied once per step: −Δt Σ_b V (g·(x_b − x_i)) ∇W_ib, so a particle
//! against a side wall is held up as an interior particle is.
//!
//! Safety net. After every position update, particle centres are clamped
//! to the box shrunk by R/2 and projected out of thin slabs behind walls
//! (with the velocity into the wall removed), so no particle can leave the
//! domain even under an extreme time step.

use std::collections::HashMap;

use glam::{IVec3, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::neighbours::CellGrid;
use crate::kinematics::kernel::CubicSpline;
use crate::parallel::Execution;
use crate::sequence::Dimension;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
}

/// A finite plane (a segment in 2D) with liquid on the side its normal
/// points to. In 3D it spans `half_extent.x` along `tangent` and
/// `half_extent.y` along `normal × tangent` from `point`; in 2D only
/// `half_extent.x` along the in-plane perpendicular of the normal counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub point: Vec3,
    pub normal: Vec3,
    pub tangent: Vec3,
    pub half_extent: Vec2,
    /// Everything behind the wall (within its extent) is solid: initial
    /// fluid is not placed there (e.g. the wedge under a beach).
    pub solid_behind: bool,
}

impl Wall {
    /// A 2D segment from `a` to `b`; the liquid is on the left of a → b.
    pub fn segment_2d(a: Vec3, b: Vec3) -> Self {
        let t = (b - a).normalize();
        Self {
            point: (a + b) * 0.5,
            normal: Vec3::new(-t.y, t.x, 0.0),
            tangent: t,
            half_extent: Vec2::new((b - a).length() * 0.5, 0.0),
            solid_behind: true,
        }
    }

    fn frame(&self, dimension: Dimension) -> (Vec3, Vec3, Vec3) {
        let n = self.normal.normalize();
        match dimension {
            Dimension::Two => (n, Vec3::new(-n.y, n.x, 0.0), Vec3::ZERO),
            Dimension::Three => {
                let t = (self.tangent - n * self.tangent.dot(n)).normalize();
                (n, t, n.cross(t))
            }
        }
    }

    /// Signed distance from the plane (positive on the liquid side) and
    /// whether `p` lies within the wall's extent grown by `margin`.
    fn locate(&self, p: Vec3, dimension: Dimension, margin: f32) -> (f32, bool) {
        let (n, t, s) = self.frame(dimension);
        let d = p - self.point;
        let inside = d.dot(t).abs() <= self.half_extent.x + margin
            && (dimension == Dimension::Two || d.dot(s).abs() <= self.half_extent.y + margin);
        (d.dot(n), inside)
    }
}

/// What the walls do to one particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WallEffect {
    /// Σ Φ: the walls' share of the normalised density.
    pub density: f32,
    /// Σ ∇Φ (points into the walls).
    pub gradient: Vec3,
    /// The hydrostatic wall term (the step applies −Δt of it).
    pub hydrostatic: Vec3,
}

/// The box and the walls, sampled by static boundary particles.
#[derive(Debug, Clone)]
pub struct Boundary {
    pub domain: Aabb,
    pub walls: Vec<Wall>,
    pub dimension: Dimension,
    pub radius: f32,
    /// Boundary particles, sorted by cell of `grid`.
    positions: Vec<Vec3>,
    grid: CellGrid,
    start: Vec<u32>,
    kernel: CubicSpline,
}

impl Boundary {
    /// Samples the closed `domain` box and the `walls` for particles of
    /// radius `radius` (see the module docs).
    pub fn new(domain: Aabb, walls: Vec<Wall>, radius: f32, dimension: Dimension) -> Self {
        let s = 2.0 * radius;
        let axes = if dimension == Dimension::Two { 2 } else { 3 };
        // Per axis: two layers below, the interior lattice, two layers above.
        let coords: Vec<Vec<(f32, bool)>> = (0..axes)
            .map(|a| {
                let (lo, hi) = (domain.min[a], domain.max[a]);
                let mut c = vec![(lo - 3.0 * radius, false), (lo - radius, false)];
                let mut x = lo + radius;
                while x < hi - 0.5 * radius {
                    c.push((x, true));
                    x += s;
                }
                c.push((hi + radius, false));
                c.push((hi + 3.0 * radius, false));
                c
            })
            .collect();
        let mut positions = Vec::new();
        let one = [(0.0f32, true)];
        let zs: &[(f32, bool)] = if axes == 3 { &coords[2] } else { &one };
        for &(z, zin) in zs {
            for &(y, yin) in &coords[1] {
                for &(x, xin) in &coords[0] {
                    if !(xin && yin && zin) {
                        positions.push(Vec3::new(x, y, z));
                    }
                }
            }
        }
        // Walls, without particles closer than 1.5R to earlier ones.
        let cell = 1.5 * radius;
        let key = |p: Vec3| {
            let c = (p / cell).floor();
            IVec3::new(c.x as i32, c.y as i32, c.z as i32)
        };
        let mut table: HashMap<IVec3, Vec<u32>> = HashMap::new();
        for (i, p) in positions.iter().enumerate() {
            table.entry(key(*p)).or_default().push(i as u32);
        }
        let grown = Aabb::new(
            domain.min - Vec3::splat(radius),
            domain.max + Vec3::splat(radius),
        );
        for wall in &walls {
            let (n, t, b) = wall.frame(dimension);
            let na = (wall.half_extent.x / s).round() as i32;
            let nb = if dimension == Dimension::Two {
                0
            } else {
                (wall.half_extent.y / s).round() as i32
            };
            for layer in 0..2 {
                for ib in -nb..=nb {
                    for ia in -na..=na {
                        let mut p = wall.point + t * (ia as f32 * s) + b * (ib as f32 * s)
                            - n * (radius + s * layer as f32);
                        if dimension == Dimension::Two {
                            p.z = 0.0;
                        }
                        if !grown.contains(p) {
                            continue;
                        }
                        let k = key(p);
                        let close = (-1..=1).any(|dz| {
                            (-1..=1).any(|dy| {
                                (-1..=1).any(|dx| {
                                    table.get(&(k + IVec3::new(dx, dy, dz))).is_some_and(|l| {
                                        l.iter().any(|&q| {
                                            (positions[q as usize] - p).length() < 1.5 * radius
                                        })
                                    })
                                })
                            })
                        });
                        if !close {
                            table.entry(k).or_default().push(positions.len() as u32);
                            positions.push(p);
                        }
                    }
                }
            }
        }
        let h = 4.0 * radius;
        let margin = Vec3::splat(h);
        let (mut lo, mut hi) = (domain.min - margin, domain.max + margin);
        if dimension == Dimension::Two {
            lo.z = 0.0;
            hi.z = 0.0;
        }
        let grid = CellGrid::new(lo, hi, h / 2.0, dimension);
        let (order, start) = grid.sort(&positions, Execution::Sequential);
        let positions = order.iter().map(|&i| positions[i as usize]).collect();
        Self {
            domain,
            walls,
            dimension,
            radius,
            positions,
            grid,
            start,
            kernel: CubicSpline::new(h, dimension),
        }
    }

    /// Number of boundary particles.
    pub fn particle_count(&self) -> usize {
        self.positions.len()
    }

    /// The walls' effect on a particle at `p` (gravity `g`): with V = (2R)^d,
    /// Φ = Σ_b V W_ib, ∇Φ = Σ_b V ∇W_ib and the hydrostatic term
    /// Σ_b V (g·(x_b − x_i)) ∇W_ib.
    #[inline]
    pub fn effect(&self, p: Vec3, g: Vec3) -> WallEffect {
        let h2 = self.kernel.support() * self.kernel.support();
        let s = 2.0 * self.radius;
        let volume = match self.dimension {
            Dimension::Two => s * s,
            Dimension::Three => s * s * s,
        };
        let mut e = WallEffect::default();
        self.grid.for_each_run(&self.start, p, |a, b| {
            for &xb in &self.positions[a..b] {
                let d = p - xb;
                let r2 = d.length_squared();
                if r2 < h2 {
                    let r = r2.sqrt();
                    let grad = self.kernel.gradient(d, r);
                    e.density += self.kernel.value(r);
                    e.gradient += grad;
                    e.hydrostatic += grad * g.dot(xb - p);
                }
            }
        });
        e.density *= volume;
        e.gradient *= volume;
        e.hydrostatic *= volume;
        e
    }

    /// True where initial fluid must not be placed: closer than R to a box
    /// face (a particle's disc must fit), or within R in front of /
    /// anywhere behind a solid wall.
    pub fn is_solid(&self, p: Vec3) -> bool {
        let margin = 0.999 * self.radius;
        let axes = if self.dimension == Dimension::Two {
            2
        } else {
            3
        };
        if (0..axes)
            .any(|a| p[a] < self.domain.min[a] + margin || p[a] > self.domain.max[a] - margin)
        {
            return true;
        }
        self.walls.iter().any(|w| {
            let (d, inside) = w.locate(p, self.dimension, 0.0);
            inside && d < self.radius && (w.solid_behind || d > -4.0 * self.radius)
        })
    }

    /// Moves `p` back into the domain and out of thin slabs behind walls,
    /// removing the velocity component that carried it there.
    pub(crate) fn clamp(&self, p: &mut Vec3, v: &mut Vec3) {
        let margin = 0.5 * self.radius;
        let axes = if self.dimension == Dimension::Two {
            2
        } else {
            3
        };
        for a in 0..axes {
            let lo = self.domain.min[a] + margin;
            let hi = self.domain.max[a] - margin;
            if p[a] < lo {
                p[a] = lo;
                v[a] = v[a].max(0.0);
            } else if p[a] > hi {
                p[a] = hi;
                v[a] = v[a].min(0.0);
            }
        }
        for w in &self.walls {
            let (d, inside) = w.locate(*p, self.dimension, 0.0);
            if inside && d < margin && d > -4.0 * self.radius {
                let n = w.normal.normalize();
                *p += n * (margin - d);
                let vn = v.dot(n);
                if vn < 0.0 {
                    *v -= n * vn;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle resting R from the floor sees the missing half of its
    /// lattice in the wall, and the walls hold a lattice pool up.
    #[test]
    fn boundary_completes_the_lattice() {
        let r = 0.01;
        let b = Boundary::new(
            Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)),
            vec![],
            r,
            Dimension::Two,
        );
        let e = b.effect(Vec3::new(0.5 + r, r, 0.0), Vec3::new(0.0, -9.81, 0.0));
        // Rows at −R and −3R (only −R within reach): W(2R) + 2 W(√8 R).
        let k = CubicSpline::new(4.0 * r, Dimension::Two);
        let expect = 4.0 * r * r * (k.value(2.0 * r) + 2.0 * k.value(8f32.sqrt() * r));
        assert!((e.density - expect).abs() < 1e-4 * expect.max(1e-6) + 1e-6);
        assert!(e.gradient.y < 0.0 && e.gradient.x.abs() < 1e-3 * e.gradient.y.abs());
        assert!(e.hydrostatic.y < 0.0);
    }

    #[test]
    fn wall_is_solid_behind_and_clamps() {
        let r = 0.01;
        let wall = Wall::segment_2d(Vec3::new(0.5, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.0));
        let b = Boundary::new(
            Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)),
            vec![wall],
            r,
            Dimension::Two,
        );
        assert!(b.is_solid(Vec3::new(0.9, 0.1, 0.0)));
        assert!(!b.is_solid(Vec3::new(0.3, 0.3, 0.0)));
        let mut p = Vec3::new(0.75, 0.245, 0.0);
        let mut v = Vec3::new(0.0, -1.0, 0.0);
        b.clamp(&mut p, &mut v);
        let n = wall.normal;
        assert!((p - wall.point).dot(n) >= 0.5 * r - 1e-6);
        assert!(v.dot(n) >= -1e-6);
        // Near the floor the wall pushes back and holds up.
        let e = b.effect(Vec3::new(0.2, r, 0.0), Vec3::new(0.0, -9.81, 0.0));
        assert!(e.density > 0.1 && e.gradient.y < 0.0 && e.hydrostatic.y < 0.0);
    }
}
