//! The body surface of a 3D frame from a lattice of its sums (DESIGN.md §5
//! "Bodies and droplets", §7's fast path).
//!
//! The body surface gathers every member within its kernel radius s
//! (4 R in 3D: about 30 members, out of some 125 listed per index cell), so
//! asking it at every point a ray tests costs most of a 3D render. What it
//! gathers is smooth at the kernel's scale: the weight Σw and the offset
//! x̄ − q of the members' mean from the query (for a lone member the offset
//! is exactly linear in q). So the lattice stores both at the points of one
//! global lattice (spacing about R/2, as the field grid), cell by cell
//! of the frame's index, built the first time a point of the cell is asked
//! for, and interpolates them trilinearly; the field follows from them as
//! from the gathered sums ([`BodyKernel::value_at`]). Faces shared by two
//! cells hold the same points, so the interpolated field is continuous.
//!
//! On a jittered block of members the interpolated surface lies within
//! 0.05 R of the gathered one (the test below); hits are shaded with the
//! exact gradient ([`FrameField::evaluate_surfaces`]). The shading
//! roughness of `kanagawa stats --artifacts` is unchanged by it (dambreak3d
//! wave-3d 1.04, cube3d15k wave-3d 1.62, frames 5–40), and dambreak3d
//! frames 15–19 at 1280×720 went through `kanagawa render` in 6.2 s
//! instead of 8.4 s.

use std::sync::OnceLock;

use glam::{IVec3, Vec3, Vec4};

use super::grid3d::intervals_per_cell;
use crate::fields::body::{BodyKernel, BodySums};
use crate::fields::{FrameField, ShapeIndex, index};

const NONE: u32 = u32::MAX;

/// The lattice of one frame's body sums.
pub struct BodyLattice<'a> {
    field: &'a FrameField,
    kernel: BodyKernel,
    origin: Vec3,
    inv_cell: f32,
    dims: IVec3,
    /// Lattice intervals per cell edge.
    n: usize,
    spacing: f32,
    /// Per index cell: NONE (no member reaches it) or its block's slot.
    cells: Vec<u32>,
    /// Per block, (n+1)³ points of (offset x̄ − q, Σw).
    blocks: Vec<OnceLock<Box<[Vec4]>>>,
}

impl<'a> BodyLattice<'a> {
    /// The lattice of `field`'s body surface with about `spacing` between
    /// points; `None` when the frame draws no body surface.
    pub fn new(field: &'a FrameField, spacing: f32) -> Option<Self> {
        let kernel = field.shapes.body_kernel?;
        if field.shapes.body.is_empty() {
            return None;
        }
        let index = &field.index;
        let cell = index.cell_size();
        let n = intervals_per_cell(cell, spacing);
        let dims = index.dims();
        let mut slots = 0u32;
        let cells = index
            .cell_lists()
            .map(|list| {
                if ShapeIndex::body_entries(list).is_empty() {
                    NONE
                } else {
                    slots += 1;
                    slots - 1
                }
            })
            .collect();
        Some(Self {
            field,
            kernel,
            origin: index.origin(),
            inv_cell: 1.0 / cell,
            dims,
            n,
            spacing: cell / n as f32,
            cells,
            blocks: (0..slots).map(|_| OnceLock::new()).collect(),
        })
    }

    /// The body surface's value at `p` (0 outside every member's reach).
    #[inline]
    pub fn value(&self, p: Vec3) -> f32 {
        let f = (p - self.origin) * self.inv_cell;
        if f.cmplt(Vec3::ZERO).any() {
            return 0.0;
        }
        // Truncation is floor for non-negative values.
        let c = f.as_ivec3();
        if c.cmpge(self.dims).any() {
            return 0.0;
        }
        let flat = ((c.z * self.dims.y + c.y) * self.dims.x + c.x) as usize;
        let slot = self.cells[flat];
        if slot == NONE {
            return 0.0;
        }
        let block = self.block(slot as usize, c);
        let n = self.n;
        let m = n + 1;
        let local = ((f - c.as_vec3()) * n as f32).clamp(Vec3::ZERO, Vec3::splat(n as f32));
        let i = local.as_uvec3().min(glam::UVec3::splat(n as u32 - 1));
        let t = local - i.as_vec3();
        let at = |di: usize, dj: usize, dk: usize| {
            block[((i.z as usize + dk) * m + i.y as usize + dj) * m + i.x as usize + di]
        };
        let x00 = at(0, 0, 0).lerp(at(1, 0, 0), t.x);
        let x10 = at(0, 1, 0).lerp(at(1, 1, 0), t.x);
        let x01 = at(0, 0, 1).lerp(at(1, 0, 1), t.x);
        let x11 = at(0, 1, 1).lerp(at(1, 1, 1), t.x);
        let s = x00.lerp(x10, t.y).lerp(x01.lerp(x11, t.y), t.z);
        self.kernel.value_at(s.w, s.truncate().length())
    }

    /// A cell's points, by scattering each listed member over the points
    /// its kernel reaches (a quarter of the cell's points for a member
    /// listed there, on average); every point sums its members in list
    /// order, as a gather would.
    fn block(&self, slot: usize, c: IVec3) -> &[Vec4] {
        self.blocks[slot].get_or_init(|| {
            let members = &self.field.shapes.body;
            let m = self.n + 1;
            let h = self.spacing;
            let base = c * self.n as i32;
            let corner = self.origin + base.as_vec3() * h;
            // The points of the global lattice, as the field grid places its samples.
            let point = |i: usize, j: usize, k: usize| {
                self.origin + (base + IVec3::new(i as i32, j as i32, k as i32)).as_vec3() * h
            };
            let mut sums = vec![BodySums::default(); m * m * m];
            let reach = self.kernel.reach();
            // Lattice points within `r` of `x` along one axis (local coordinates).
            let span = |x: f32, r: f32| {
                let lo = ((x - r) / h).floor().max(0.0) as usize;
                let hi = ((x + r) / h).ceil().min(self.n as f32);
                (lo, if hi < 0.0 { None } else { Some(hi as usize) })
            };
            for &entry in ShapeIndex::body_entries(self.field.index.cell(c)) {
                let b = &members[index::unpack(entry).1];
                let x = b.center - corner;
                let (k0, Some(k1)) = span(x.z, reach) else {
                    continue;
                };
                for k in k0..=k1 {
                    let dz = x.z - k as f32 * h;
                    let rz = reach * reach - dz * dz;
                    if rz <= 0.0 {
                        continue;
                    }
                    let (j0, Some(j1)) = span(x.y, rz.sqrt()) else {
                        continue;
                    };
                    for j in j0..=j1 {
                        let dy = x.y - j as f32 * h;
                        let ry = rz - dy * dy;
                        if ry <= 0.0 {
                            continue;
                        }
                        let (i0, Some(i1)) = span(x.x, ry.sqrt()) else {
                            continue;
                        };
                        let row = (k * m + j) * m;
                        for i in i0..=i1 {
                            self.kernel
                                .gather_value(&mut sums[row + i], b, point(i, j, k));
                        }
                    }
                }
            }
            let mut out = Vec::with_capacity(m * m * m);
            for k in 0..m {
                for j in 0..m {
                    for i in 0..m {
                        let q = point(i, j, k);
                        let (w, offset) =
                            self.kernel.weight_and_offset(&sums[(k * m + j) * m + i], q);
                        out.push(offset.extend(w));
                    }
                }
            }
            out.into_boxed_slice()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::body::BodyPoint;
    use crate::fields::{FrameShapes, ISO};
    use crate::sequence::Dimension;

    /// A jittered block of members, R = 1.
    fn block_field() -> FrameField {
        let mut shapes = FrameShapes::default();
        let kernel = BodyKernel {
            support: 4.0,
            radius: 1.28,
        };
        let mut seed = 7u32;
        let mut jitter = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        for z in 0..6 {
            for y in 0..5 {
                for x in 0..8 {
                    let p = Vec3::new(x as f32, y as f32, z as f32) * 2.0
                        + Vec3::new(jitter(), jitter(), jitter()) * 0.6;
                    shapes.body.push(BodyPoint {
                        center: p,
                        weight: if x == 0 { 0.5 } else { 1.0 },
                    });
                }
            }
        }
        shapes.body_kernel = Some(kernel);
        FrameField::new(shapes, 1.0, Dimension::Three)
    }

    #[test]
    fn the_lattice_surface_follows_the_gathered_one() {
        let field = block_field();
        let lattice = BodyLattice::new(&field, 0.5).expect("a body");
        let mut seed = 3u32;
        let mut unit = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        let (mut worst, mut checked) = (0.0f32, 0);
        for _ in 0..20_000 {
            let q = Vec3::new(
                unit() * 22.0 - 4.0,
                unit() * 16.0 - 4.0,
                unit() * 18.0 - 4.0,
            );
            let exact = field.surface_values(q)[0];
            let interpolated = lattice.value(q);
            // Near the surface, compare positions: value error over slope.
            if (exact - ISO).abs() < 0.1 {
                let g = field.evaluate_surfaces(q).water.gradient;
                worst = worst.max((interpolated - exact).abs() / g.length().max(1e-6));
                checked += 1;
            }
            assert!(
                (interpolated - exact).abs() < 0.02,
                "{q}: {interpolated} vs {exact}"
            );
        }
        assert!(checked > 500, "{checked}");
        // The iso-surface moves by less than 0.08 R (0.05 R measured).
        assert!(worst < 0.08, "{worst}");
    }

    #[test]
    fn no_body_no_lattice() {
        let field = FrameField::new(FrameShapes::default(), 1.0, Dimension::Three);
        assert!(BodyLattice::new(&field, 0.5).is_none());
    }
}
