//! The body surface of a 3D frame from a lattice of its sums (DESIGN.md §5
//! "Bodies and droplets", §7's fast path).
//!
//! The body surface gathers every member within its kernel radius s
//! (4 R in 3D: about 30 members, out of some 125 listed per index cell), so
//! asking it at every point a ray tests costs most of a 3D render. What it
//! gathers is smooth at the kernel's scale: the weight Σw and the offset
//! x̄ − q of the members' mean from the query (for a lone member the offset
//! is exactly linear in q). So the lattice stores both at the points of one
//! global lattice (spacing R, twice the field grid's), cell by cell
//! of the frame's index, built the first time a point of the cell is asked
//! for, and interpolates them trilinearly; the field follows from them as
//! from the gathered sums ([`BodyKernel::value_at`]). Faces shared by two
//! cells hold the same points, so the interpolated field is continuous.
//!
//! The spacing is [`super::grid3d::BODY_LATTICE_SPACING`] grid spacings.
//! On a jittered block of members the interpolated surface lies within
//! 0.06 R of the gathered one at the 90th percentile, 0.11 R at the 99th
//! (the test below); hits are shaded with the exact gradient
//! ([`FrameField::evaluate_surfaces`]).

use std::sync::OnceLock;

use glam::{IVec3, Vec3, Vec4};

use super::grid3d::intervals_per_cell;
use crate::fields::body::BodyKernel;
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
    /// order, as a gather would. The sums are (Σ w (x − corner), Σ w): the
    /// moment relative to the cell's corner keeps f32 precision far from
    /// the origin.
    fn block(&self, slot: usize, c: IVec3) -> &[Vec4] {
        self.blocks[slot].get_or_init(|| {
            let members = &self.field.shapes.body;
            let n = self.n;
            let m = n + 1;
            let h = self.spacing;
            let corner = self.origin + (c * n as i32).as_vec3() * h;
            let mut sums = vec![Vec4::ZERO; m * m * m];
            let reach = self.kernel.reach();
            let reach2 = reach * reach;
            // Lattice points within `r` of `x` along one axis (local coordinates).
            let span = |x: f32, r: f32| {
                let lo = ((x - r) / h).floor().max(0.0) as usize;
                let hi = ((x + r) / h).ceil().min(n as f32);
                (hi >= 0.0).then_some((lo, hi as usize))
            };
            for &entry in ShapeIndex::body_entries(self.field.index.cell(c)) {
                let b = &members[index::unpack(entry).1];
                let x = b.center - corner;
                let Some((k0, k1)) = span(x.z, reach) else {
                    continue;
                };
                for k in k0..=k1 {
                    let dz = x.z - k as f32 * h;
                    let rz = reach2 - dz * dz;
                    if rz <= 0.0 {
                        continue;
                    }
                    let Some((j0, j1)) = span(x.y, rz.sqrt()) else {
                        continue;
                    };
                    for j in j0..=j1 {
                        let dy = x.y - j as f32 * h;
                        let ry = rz - dy * dy;
                        if ry <= 0.0 {
                            continue;
                        }
                        let Some((i0, i1)) = span(x.x, ry.sqrt()) else {
                            continue;
                        };
                        let d2_yz = dz * dz + dy * dy;
                        let row = &mut sums[(k * m + j) * m..][..m];
                        for (i, sum) in row.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                            let dx = x.x - i as f32 * h;
                            let w = b.weight * self.kernel.weight_at(d2_yz + dx * dx);
                            *sum += x.extend(1.0) * w;
                        }
                    }
                }
            }
            // (offset x̄ − q, Σw) at every point.
            for k in 0..m {
                for j in 0..m {
                    for i in 0..m {
                        let sum = &mut sums[(k * m + j) * m + i];
                        let q = Vec3::new(i as f32, j as f32, k as f32) * h;
                        *sum = if sum.w > 0.0 {
                            (sum.truncate() / sum.w - q).extend(sum.w)
                        } else {
                            Vec4::ZERO
                        };
                    }
                }
            }
            sums.into_boxed_slice()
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
        // The render's lattice: twice the grid's R/2 spacing.
        let lattice = BodyLattice::new(&field, 1.0).expect("a body");
        let mut seed = 3u32;
        let mut unit = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        let mut moved = Vec::new();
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
                moved.push((interpolated - exact).abs() / g.length().max(1e-6));
            }
            // 0.066 measured.
            assert!(
                (interpolated - exact).abs() < 0.08,
                "{q}: {interpolated} vs {exact}"
            );
        }
        assert!(moved.len() > 500, "{}", moved.len());
        moved.sort_by(f32::total_cmp);
        // The iso-surface moves by 0.06 R at the 90th percentile, 0.11 R at
        // the 99th; at most 0.23 R, where the block's half-weight face
        // makes the field shallow (its slope a third of a full face's).
        let at = |share: f32| moved[((moved.len() - 1) as f32 * share) as usize];
        assert!(at(0.9) < 0.08, "{}", at(0.9));
        assert!(at(0.99) < 0.15, "{}", at(0.99));
        assert!(at(1.0) < 0.3, "{}", at(1.0));
    }

    #[test]
    fn no_body_no_lattice() {
        let field = FrameField::new(FrameShapes::default(), 1.0, Dimension::Three);
        assert!(BodyLattice::new(&field, 0.5).is_none());
    }
}
