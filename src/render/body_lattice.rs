//! The body surface of a 3D frame from a lattice of its sums (DESIGN.md §5
//! "Bodies and droplets", §7's fast path).
//!
//! The body surface gathers every member within its kernel radius s
//! (7 R in 3D: about 175 members, many more listed per index cell), so
//! asking it at every point a ray tests costs most of a 3D render. What it
//! gathers is smooth at the kernel's scale: the weight Σw and the offset
//! x̄ − q of the members' mean from the query (for a lone member the offset
//! is exactly linear in q). So the lattice stores both at the points of one
//! global lattice (spacing R, twice the field grid's), cell by cell
//! of the frame's index, built the first time a point of the cell is asked
//! for, and interpolates them trilinearly; the field follows from them as
//! from the gathered sums ([`BodyKernel::value_at`]). With a sheet bridge
//! (3D) a point also keeps the sheet frame of its members (normal and
//! sheetness, from their second moments there; [`BodyKernel::sheet_frame`]),
//! kept per block only where one of its points is a sheet, and blended
//! between points by [`interpolate_sheet`]. Each lattice point
//! has one owner, the cell whose lower corner range holds it, and is
//! computed once (a cell's block reads the points on its far faces from
//! its neighbours: 8 points computed per cell instead of 27), so faces
//! shared by two cells hold the same values and the interpolated field is
//! continuous.
//!
//! The 3D field grid asks the lattice for two more things per cell
//! ([`BodyLattice::cell_bound`], [`BodyLattice::cell_values`]): a bound
//! that lets it skip the cells of a body's halo (members reach them, the
//! surface does not) without sampling them, and the values at its brick's
//! points in one pass.
//!
//! The spacing is [`super::grid3d::BODY_LATTICE_SPACING`] grid spacings.
//! On a jittered block of members the interpolated surface lies within
//! 0.06 R of the gathered one at the 90th percentile, 0.11 R at the 99th
//! (the test below). Hits are shaded with the lattice's gradient too
//! ([`BodyLattice::value_gradient`]: central differences over one
//! spacing), the normal of the surface the rays found, low-passed over
//! the spacing: within 2–4° of the gathered normal at the 90th percentile,
//! and it does not shade the rows that MLS-MPM lines its particles up in
//! (the roughness of an MPM 3D dam break 2.21 → 1.39, cube3d15k 1.16 →
//! 1.03).

use std::sync::OnceLock;

use glam::{IVec3, Vec3, Vec4};

use super::grid3d::{FieldRef, intervals_per_cell};
use crate::fields::body::{BodyKernel, SheetFrame};
use crate::fields::{ShapeIndex, index};
use crate::util::rounding::{ceil_i64, floor_i64};
use crate::util::symmetric3::Symmetric3;

const NONE: u32 = u32::MAX;

/// A lattice point: the sums (offset x̄ − q, Σw) and the sheet frame of
/// the members reaching it ([`BodyKernel::sheet_frame`]; zero without a
/// sheet bridge).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LatticePoint {
    pub sums: Vec4,
    pub sheet: SheetFrame,
}

/// The (n+1)³ points of a cell's block: their sums, and their sheet
/// frames where any is a sheet (most blocks have none, and their
/// interpolation reads the sums alone).
struct Block {
    sums: Box<[Vec4]>,
    sheets: Option<Box<[SheetFrame]>>,
}

/// The sheet frame between eight lattice points (x fastest) at fractions
/// `t`: their normals, each weighted by its trilinear weight and its
/// sheetness and turned to the side of the most sheet-like corner's (a
/// normal's sign is arbitrary), summed; the sum's direction is the normal
/// and its length the sheetness, so corners whose normals disagree make
/// less of a sheet.
#[inline]
pub fn interpolate_sheet(corners: [SheetFrame; 8], t: Vec3) -> SheetFrame {
    let reference = corners
        .iter()
        .copied()
        .fold(Vec4::ZERO, |best, c| if c.w > best.w { c } else { best });
    if reference.w <= 0.0 {
        return Vec4::ZERO;
    }
    let reference = reference.truncate();
    let mut sum = Vec3::ZERO;
    for (k, c) in corners.iter().enumerate() {
        if c.w <= 0.0 {
            continue;
        }
        let wx = if k & 1 == 0 { 1.0 - t.x } else { t.x };
        let wy = if k & 2 == 0 { 1.0 - t.y } else { t.y };
        let wz = if k & 4 == 0 { 1.0 - t.z } else { t.z };
        let n = c.truncate();
        let side = if n.dot(reference) < 0.0 { -1.0 } else { 1.0 };
        sum += n * (side * wx * wy * wz * c.w);
    }
    let a = sum.length();
    if a <= 1e-6 {
        return Vec4::ZERO;
    }
    (sum / a).extend(a.min(1.0))
}

/// The lattice's spacing is at least this share of the kernel radius: the
/// sums are smooth at the kernel's scale, so a wider kernel (a smoother
/// surface) keeps about as many points per kernel ball, and its cost per
/// member, instead of the cube of its radius. The spacing divides the
/// index cell (2 R) into whole intervals: 2 R at 6 R (the surface within
/// 0.11 R of the gathered one at the 90th percentile, 0.17 R at the 99th,
/// the test below) and at the 3D default of 7 R, R at 4 R (0.06 R,
/// 0.12 R).
pub const SPACING_PER_SUPPORT: f32 = 1.0 / 3.0;

/// The lattice's intervals per index cell of size `cell` for about
/// `spacing` between points and `kernel`'s radius (the CPU lattice and
/// its GPU twin use the same).
pub fn lattice_intervals(cell: f32, spacing: f32, kernel: &BodyKernel) -> usize {
    intervals_per_cell(cell, spacing.max(kernel.support * SPACING_PER_SUPPORT))
}

/// The lattice of one frame's body sums.
pub struct BodyLattice<'a> {
    field: FieldRef<'a>,
    kernel: BodyKernel,
    origin: Vec3,
    inv_cell: f32,
    dims: IVec3,
    /// Lattice intervals per cell edge.
    n: usize,
    spacing: f32,
    /// Per index cell: NONE (no member reaches it) or its block's slot.
    cells: Vec<u32>,
    /// Per cell with members, the n³ lattice points it owns.
    owned: Vec<OnceLock<Box<[LatticePoint]>>>,
    /// Per cell with members, the (n+1)³ points its interpolation reads
    /// (its own and its upper neighbours' on its far faces).
    blocks: Vec<OnceLock<Block>>,
}

impl<'a> BodyLattice<'a> {
    /// The lattice of `field`'s body surface with about `spacing` between
    /// points; `None` when the frame draws no body surface.
    pub fn new(field: impl Into<FieldRef<'a>>, spacing: f32) -> Option<Self> {
        let field = field.into();
        let kernel = field.shapes.body_kernel?;
        if field.shapes.body.is_empty() {
            return None;
        }
        let index = &field.index;
        let cell = index.cell_size();
        let n = lattice_intervals(cell, spacing, &kernel);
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
        let origin = index.origin();
        Some(Self {
            field,
            kernel,
            origin,
            inv_cell: 1.0 / cell,
            dims,
            n,
            spacing: cell / n as f32,
            cells,
            owned: (0..slots).map(|_| OnceLock::new()).collect(),
            blocks: (0..slots).map(|_| OnceLock::new()).collect(),
        })
    }

    /// The body surface's value at `p` (0 outside every member's reach).
    #[inline]
    pub fn value(&self, p: Vec3) -> f32 {
        self.sums(p).map_or(0.0, |(s, sheet)| {
            self.kernel.value_at(s.w, s.truncate(), sheet)
        })
    }

    /// The body surface's value and gradient at `p`, for shading a hit:
    /// the value as [`value`](Self::value) gives it, the gradient from the
    /// interpolated sums and their derivatives by central differences over
    /// one lattice spacing (the weight's gradient and the offset's
    /// Jacobian, through [`BodyKernel::value_gradient_at`] as the gathered
    /// sums are). Differences over a spacing make the normal continuous
    /// across the lattice's cells, where the trilinear sums' own
    /// derivatives jump; one-sided where a neighbour point has no members.
    pub fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let Some((at, sheet)) = self.sums(p) else {
            return (0.0, Vec3::ZERO);
        };
        let h = self.spacing;
        let mut weight_gradient = Vec3::ZERO;
        let mut offset_jacobian = glam::Mat3::ZERO;
        for axis in 0..3 {
            let step = Vec3::AXES[axis] * h;
            let (ahead, behind) = (self.sums_only(p + step), self.sums_only(p - step));
            let derivative = match (ahead, behind) {
                (Some(a), Some(b)) => (a - b) / (2.0 * h),
                (Some(a), None) => (a - at) / h,
                (None, Some(b)) => (at - b) / h,
                (None, None) => Vec4::ZERO,
            };
            weight_gradient[axis] = derivative.w;
            *offset_jacobian.col_mut(axis) = derivative.truncate();
        }
        self.kernel
            .value_gradient_at(at.w, weight_gradient, at.truncate(), offset_jacobian, sheet)
    }

    /// The interpolated sums (offset x̄ − q, Σw) and sheet frame at `p`
    /// (`None` outside every member's reach).
    #[inline]
    fn sums(&self, p: Vec3) -> Option<(Vec4, SheetFrame)> {
        let (block, base, m, t) = self.locate(p)?;
        Some((
            Self::interpolate_sums(block, base, m, t),
            Self::interpolate_sheet_frame(block, base, m, t),
        ))
    }

    /// The interpolated sums alone at `p` (the gradient's neighbours: the
    /// sheet frame is held there).
    #[inline]
    fn sums_only(&self, p: Vec3) -> Option<Vec4> {
        let (block, base, m, t) = self.locate(p)?;
        Some(Self::interpolate_sums(block, base, m, t))
    }

    /// The block holding `p`, the index of the lattice point below it, the
    /// block's edge and the fractions between the points.
    #[inline]
    fn locate(&self, p: Vec3) -> Option<(&Block, usize, usize, Vec3)> {
        let f = (p - self.origin) * self.inv_cell;
        if f.cmplt(Vec3::ZERO).any() {
            return None;
        }
        // Truncation is floor for non-negative values.
        let c = f.as_ivec3();
        let block = self.cell_block(c)?;
        let n = self.n;
        let m = n + 1;
        let local = ((f - c.as_vec3()) * n as f32).clamp(Vec3::ZERO, Vec3::splat(n as f32));
        let i = local.as_uvec3().min(glam::UVec3::splat(n as u32 - 1));
        let t = local - i.as_vec3();
        let base = (i.z as usize * m + i.y as usize) * m + i.x as usize;
        Some((block, base, m, t))
    }

    /// The sums interpolated between the eight points of `block` (edge
    /// `m`) from `base` at fractions `t`.
    #[inline]
    fn interpolate_sums(block: &Block, base: usize, m: usize, t: Vec3) -> Vec4 {
        let at = |di: usize, dj: usize, dk: usize| block.sums[base + (dk * m + dj) * m + di];
        let x00 = at(0, 0, 0).lerp(at(1, 0, 0), t.x);
        let x10 = at(0, 1, 0).lerp(at(1, 1, 0), t.x);
        let x01 = at(0, 0, 1).lerp(at(1, 0, 1), t.x);
        let x11 = at(0, 1, 1).lerp(at(1, 1, 1), t.x);
        x00.lerp(x10, t.y).lerp(x01.lerp(x11, t.y), t.z)
    }

    /// The sheet frame interpolated between the same eight points
    /// ([`interpolate_sheet`]; none where the block holds no sheet).
    #[inline]
    fn interpolate_sheet_frame(block: &Block, base: usize, m: usize, t: Vec3) -> SheetFrame {
        match &block.sheets {
            Some(sheets) => interpolate_sheet(
                [0, 1, 2, 3, 4, 5, 6, 7]
                    .map(|k| sheets[base + ((k >> 2) * m + ((k >> 1) & 1)) * m + (k & 1)]),
                t,
            ),
            None => Vec4::ZERO,
        }
    }

    /// An upper bound of [`value`](Self::value) over index cell `c`: the
    /// interpolated sums are convex combinations of the cell's points, so
    /// their weight is at most the largest point's and their offset at
    /// least as long as the distance from zero to the box around the
    /// points' offsets; the value grows with the weight and falls with the
    /// distance, which is the offset's length, or where the points' members
    /// are a sheet at least that length less the sheet bridge times their
    /// largest sheetness.
    pub fn cell_bound(&self, c: IVec3) -> f32 {
        let Some(block) = self.cell_block(c) else {
            return 0.0;
        };
        let (mut lo, mut hi) = (Vec4::splat(f32::INFINITY), Vec4::splat(f32::NEG_INFINITY));
        for p in &block.sums {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let sheetness = block
            .sheets
            .as_ref()
            .map_or(0.0, |sheets| sheets.iter().fold(0.0f32, |a, s| a.max(s.w)));
        // The distance across a sheet of sheetness a is at least |o| − a b
        // (BodyKernel::distance), and the interpolated sheetness at most
        // the points' largest.
        let nearest = Vec3::ZERO.clamp(lo.truncate(), hi.truncate()).length();
        let distance = (nearest - sheetness * self.kernel.sheet_bridge).max(0.0);
        self.kernel.value_at_distance(hi.w, distance)
    }

    /// The values at the (k+1)³ points of index cell `c` divided into
    /// k = `intervals` per edge (x fastest), as [`value`](Self::value)
    /// interpolates them, in one pass over the cell's block.
    pub fn cell_values(&self, c: IVec3, intervals: usize) -> Vec<f32> {
        let m = intervals + 1;
        let Some(block) = self.cell_block(c) else {
            return vec![0.0; m * m * m];
        };
        let n = self.n;
        let nm = n + 1;
        let scale = n as f32 / intervals as f32;
        // Per output index: the block interval and the fraction in it.
        let split: Vec<(usize, f32)> = (0..m)
            .map(|i| {
                let local = i as f32 * scale;
                let cell = (local as usize).min(n - 1);
                (cell, local - cell as f32)
            })
            .collect();
        let mut out = Vec::with_capacity(m * m * m);
        for &(k, tz) in &split {
            for &(j, ty) in &split {
                for &(i, tx) in &split {
                    let (base, t) = ((k * nm + j) * nm + i, Vec3::new(tx, ty, tz));
                    let s = Self::interpolate_sums(block, base, nm, t);
                    let sheet = Self::interpolate_sheet_frame(block, base, nm, t);
                    out.push(self.kernel.value_at(s.w, s.truncate(), sheet));
                }
            }
        }
        out
    }

    /// The slot of index cell `c` (`None`: outside the lattice, or no
    /// member reaches the cell).
    #[inline]
    fn slot(&self, c: IVec3) -> Option<usize> {
        if c.cmplt(IVec3::ZERO).any() || c.cmpge(self.dims).any() {
            return None;
        }
        let flat = ((c.z * self.dims.y + c.y) * self.dims.x + c.x) as usize;
        let slot = self.cells[flat];
        (slot != NONE).then_some(slot as usize)
    }

    /// The block of index cell `c` (`None`: no member reaches it).
    fn cell_block(&self, c: IVec3) -> Option<&Block> {
        self.slot(c).map(|slot| self.block(slot, c))
    }

    /// The (n+1)³ points of cell `c`'s block, assembled from the points
    /// it owns and those its neighbours own on its far faces.
    fn block(&self, slot: usize, c: IVec3) -> &Block {
        self.blocks[slot].get_or_init(|| {
            let n = self.n;
            let m = n + 1;
            let mut sums = Vec::with_capacity(m * m * m);
            let mut sheets = Vec::with_capacity(m * m * m);
            // Per index along an axis: the owning cell's step and its local index.
            let split = |i: usize| ((i / n) as i32, i % n);
            for k in 0..m {
                let (dk, lk) = split(k);
                for j in 0..m {
                    let (dj, lj) = split(j);
                    for i in 0..m {
                        let (di, li) = split(i);
                        let owner = c + IVec3::new(di, dj, dk);
                        let point = match self.owned_points_of(owner) {
                            Some(points) => points[(lk * n + lj) * n + li],
                            // No member reaches the owner: none reaches its points.
                            None => LatticePoint::default(),
                        };
                        sums.push(point.sums);
                        sheets.push(point.sheet);
                    }
                }
            }
            let any_sheet = sheets.iter().any(|s| s.w > 0.0);
            Block {
                sums: sums.into_boxed_slice(),
                sheets: any_sheet.then(|| sheets.into_boxed_slice()),
            }
        })
    }

    /// The points cell `c` owns (`None`: outside the lattice, or no member
    /// reaches the cell).
    fn owned_points_of(&self, c: IVec3) -> Option<&[LatticePoint]> {
        self.slot(c).map(|slot| self.owned_points(slot, c))
    }

    /// The n³ points a cell owns (its lower corner and the points up to,
    /// not on, its far faces: each lattice point has one owner), by
    /// scattering each member listed in the cell over the owned points its
    /// kernel reaches; every point sums its members in list order, as a
    /// gather would. The sums are (Σ w (x − corner), Σ w): the moment
    /// relative to the cell's corner keeps f32 precision far from the
    /// origin; each point then stores (offset x̄ − q, Σw), which does not
    /// depend on where it is measured from. With a sheet bridge each point
    /// also sums Σ w (x − q)(x − q)ᵀ and stores the members' sheet frame.
    fn owned_points(&self, slot: usize, c: IVec3) -> &[LatticePoint] {
        self.owned[slot].get_or_init(|| {
            let members = &self.field.shapes.body;
            let n = self.n;
            let h = self.spacing;
            let corner = self.origin + (c * n as i32).as_vec3() * h;
            let mut sums = vec![Vec4::ZERO; n * n * n];
            let sheets = self.kernel.sheet_bridge > 0.0;
            let mut spreads = vec![Symmetric3::default(); if sheets { n * n * n } else { 0 }];
            let reach = self.kernel.reach();
            let reach2 = reach * reach;
            let last = (n - 1) as i64;
            // Owned points within `r` of `x` along one axis (local coordinates).
            let span = |x: f32, r: f32| {
                let lo = ceil_i64((x - r) / h).max(0);
                let hi = floor_i64((x + r) / h).min(last);
                (hi >= lo).then_some((lo as usize, hi as usize))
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
                        let row = &mut sums[(k * n + j) * n..][..n];
                        if sheets {
                            let spread_row = &mut spreads[(k * n + j) * n..][..n];
                            for i in i0..=i1 {
                                let dx = x.x - i as f32 * h;
                                let w = b.weight * self.kernel.weight_at(d2_yz + dx * dx);
                                row[i] += x.extend(1.0) * w;
                                spread_row[i].add_outer(Vec3::new(dx, dy, dz), w);
                            }
                        } else {
                            for (i, sum) in row.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                                let dx = x.x - i as f32 * h;
                                let w = b.weight * self.kernel.weight_at(d2_yz + dx * dx);
                                *sum += x.extend(1.0) * w;
                            }
                        }
                    }
                }
            }
            let mut points = Vec::with_capacity(n * n * n);
            for k in 0..n {
                for j in 0..n {
                    for i in 0..n {
                        let at = (k * n + j) * n + i;
                        let sum = sums[at];
                        let q = Vec3::new(i as f32, j as f32, k as f32) * h;
                        points.push(if sum.w > 0.0 {
                            let offset = sum.truncate() / sum.w - q;
                            let sheet = if sheets {
                                self.kernel.sheet_frame(sum.w, offset, spreads[at])
                            } else {
                                Vec4::ZERO
                            };
                            LatticePoint {
                                sums: offset.extend(sum.w),
                                sheet,
                            }
                        } else {
                            LatticePoint::default()
                        });
                    }
                }
            }
            points.into_boxed_slice()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::body::BodyPoint;
    use crate::fields::{FrameField, FrameShapes, ISO};
    use crate::sequence::Dimension;

    /// The former 3D kernel (4 R) and the 3D default (6 R), R = 1.
    const KERNELS: [BodyKernel; 2] = [
        BodyKernel {
            support: 4.0,
            radius: 1.28,
            sheet_bridge: 0.0,
        },
        BodyKernel {
            support: 6.0,
            radius: 1.74,
            sheet_bridge: 1.5,
        },
    ];

    /// A jittered block of members, R = 1.
    fn block_field() -> FrameField {
        block_field_with(KERNELS[0])
    }

    fn block_field_with(kernel: BodyKernel) -> FrameField {
        let mut shapes = FrameShapes::default();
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

    /// `n` seeded random points of the box around [`block_field`]'s block.
    fn points_around_the_block(seed: u64, n: usize) -> impl Iterator<Item = Vec3> {
        let mut rng = crate::util::XorShift::new(seed);
        (0..n).map(move |_| {
            Vec3::new(
                rng.range(-6.0, 20.0),
                rng.range(-6.0, 14.0),
                rng.range(-6.0, 16.0),
            )
        })
    }

    /// The value at `share` (0 to 1) of the way through `sorted`.
    fn percentile(sorted: &[f32], share: f32) -> f32 {
        sorted[((sorted.len() - 1) as f32 * share) as usize]
    }

    #[test]
    fn the_lattice_surface_follows_the_gathered_one() {
        for kernel in KERNELS {
            let field = block_field_with(kernel);
            // The render's lattice: twice the grid's R/2 spacing, at least
            // a third of the kernel radius.
            let lattice = BodyLattice::new(&field, 1.0).expect("a body");
            assert_eq!(lattice.spacing, field.index.cell_size() / lattice.n as f32);
            let mut moved = Vec::new();
            let mut worst = 0.0f32;
            for q in points_around_the_block(3, 20_000) {
                let exact = field.surface_values(q)[0];
                let interpolated = lattice.value(q);
                // Near the surface, compare positions: value error over slope.
                if (exact - ISO).abs() < 0.1 {
                    let g = field.evaluate_surfaces(q).water.gradient;
                    moved.push((interpolated - exact).abs() / g.length().max(1e-6));
                }
                // Where either is near the iso-value (within 0.25): 0.066
                // measured at 4 R. Far out in a 6 R kernel's halo, where
                // few members reach, the weight interpolates less well
                // (0.14 at a value of 0.004), far from any surface.
                if (exact - ISO).abs().min((interpolated - ISO).abs()) < 0.25 {
                    worst = worst.max((interpolated - exact).abs());
                }
            }
            assert!(moved.len() > 500, "{}", moved.len());
            moved.sort_by(f32::total_cmp);
            // At 4 R (lattice spacing R) the iso-surface moves by 0.06 R at
            // the 90th percentile, 0.12 R at the 99th; at most 0.24 R, where
            // the block's half-weight face makes the field shallow (its
            // slope a third of a full face's). At 6 R (spacing 2 R):
            // 0.11 R, 0.17 R, at most 0.24–0.26 R (by the sample).
            let at = |share: f32| percentile(&moved, share);
            println!(
                "kernel {} R, spacing {}: value error near the iso-value {worst:.3}, surface moved {:.3} / {:.3} / {:.3} R (90th / 99th / max)",
                kernel.support,
                lattice.spacing,
                at(0.9),
                at(0.99),
                at(1.0)
            );
            // 4 R: 0.065 measured, 6 R: 0.089.
            assert!(worst < 0.1, "{worst}");
            assert!(at(0.9) < 0.13, "{}", at(0.9));
            assert!(at(0.99) < 0.2, "{}", at(0.99));
            assert!(at(1.0) < 0.3, "{}", at(1.0));
        }
    }

    #[test]
    fn the_lattice_normal_follows_the_gathered_one() {
        for kernel in KERNELS {
            let field = block_field_with(kernel);
            let lattice = BodyLattice::new(&field, 1.0).expect("a body");
            let mut angles = Vec::new();
            for q in points_around_the_block(5, 40_000) {
                let (value, gradient) = lattice.value_gradient(q);
                if (value - ISO).abs() > 0.05 {
                    continue;
                }
                assert_eq!(value, lattice.value(q));
                let exact = field.evaluate_surfaces(q).water.gradient;
                let cos = gradient.normalize().dot(exact.normalize()).clamp(-1.0, 1.0);
                angles.push(cos.acos().to_degrees());
            }
            assert!(angles.len() > 500, "{}", angles.len());
            angles.sort_by(f32::total_cmp);
            let at = |share: f32| percentile(&angles, share);
            println!(
                "kernel {} R: normal off the gathered one by {:.1}° / {:.1}° / {:.1}° (median / 90th / 99th)",
                kernel.support,
                at(0.5),
                at(0.9),
                at(0.99)
            );
            // 4 R (spacing R): 1.6° / 3.8° / 9.6° measured; 6 R (spacing
            // 2 R): 0.9° / 1.8° / 2.9°. The lattice's normal is the
            // gathered one low-passed over a lattice spacing: it follows
            // the block's faces, edges and corners, not the members' rows.
            assert!(at(0.5) < 2.5, "median {}", at(0.5));
            assert!(at(0.9) < 5.0, "90th percentile {}", at(0.9));
            assert!(at(0.99) < 12.0, "99th percentile {}", at(0.99));
        }
    }

    #[test]
    fn a_cell_is_bounded_and_sampled_as_its_points_are() {
        let field = block_field();
        let lattice = BodyLattice::new(&field, 1.0).expect("a body");
        let cell = field.index.cell_size();
        let dims = field.index.dims();
        let (mut bounded_out, mut checked) = (0, 0);
        for z in 0..dims.z {
            for y in 0..dims.y {
                for x in 0..dims.x {
                    let c = IVec3::new(x, y, z);
                    let corner = field.index.origin() + c.as_vec3() * cell;
                    let bound = lattice.cell_bound(c);
                    let k = 4;
                    let values = lattice.cell_values(c, k);
                    let mut highest = 0.0f32;
                    for (n, v) in values.iter().enumerate() {
                        let (i, j, l) = (n % (k + 1), n / (k + 1) % (k + 1), n / (k + 1) / (k + 1));
                        let p = corner + Vec3::new(i as f32, j as f32, l as f32) * cell / k as f32;
                        // Points on the far faces belong to the next cell.
                        let p = p.min(corner + Vec3::splat(cell * 0.99999));
                        assert!((lattice.value(p) - v).abs() < 1e-4, "{c} {n}");
                        highest = highest.max(*v);
                        checked += 1;
                    }
                    assert!(highest <= bound + 1e-6, "{c}: {highest} > {bound}");
                    bounded_out += usize::from(bound < ISO - 0.1);
                }
            }
        }
        assert!(checked > 1000);
        // The bound is useful: some cells the members reach are ruled out.
        assert!(bounded_out > 10, "{bounded_out}");
    }

    /// A vertical sheet torn into strands (R = 1): dense strands (three
    /// columns, members 2 apart) and sparse ones (two columns, members 5
    /// apart), 6 between them, jittered; the 3D kernel with a sheet bridge.
    fn torn_sheet_field() -> FrameField {
        let mut shapes = FrameShapes::default();
        let mut rng = crate::util::XorShift::new(17);
        let mut x = 0.0;
        for k in 0..6 {
            let (columns, step) = if k % 2 == 0 { (3, 2.0) } else { (2, 5.0) };
            for c in 0..columns {
                let mut y = 0.0;
                while y <= 24.0 {
                    let jitter = Vec3::new(
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                    );
                    shapes.body.push(BodyPoint {
                        center: Vec3::new(x + step * c as f32, y, 0.0) + jitter,
                        weight: 1.0,
                    });
                    y += step;
                }
            }
            x += step * (columns - 1) as f32 + 6.0;
        }
        shapes.body_kernel = Some(KERNELS[1]);
        FrameField::new(shapes, 1.0, Dimension::Three)
    }

    #[test]
    fn the_lattice_bridges_a_torn_sheet_as_the_gathered_surface_does() {
        let field = torn_sheet_field();
        let lattice = BodyLattice::new(&field, 1.0).expect("a body");
        let mut rng = crate::util::XorShift::new(4);
        let (mut moved, mut bridged, mut agree, mut inside) = (Vec::new(), 0, 0, 0);
        for _ in 0..20_000 {
            let q = Vec3::new(
                rng.range(-4.0, 54.0),
                rng.range(-4.0, 28.0),
                rng.range(-4.0, 4.0),
            );
            let exact = field.surface_values(q)[0];
            let interpolated = lattice.value(q);
            if (exact - ISO).abs() < 0.1 {
                let g = field.evaluate_surfaces(q).water.gradient;
                moved.push((interpolated - exact).abs() / g.length().max(1e-6));
            }
            // In the sheet's plane, inside its strands' span: the lattice
            // and the gathered surface agree on which side a point is.
            if q.z.abs() < 0.5 && (2.0..22.0).contains(&q.y) && (0.0..50.0).contains(&q.x) {
                inside += 1;
                agree += usize::from((exact >= ISO) == (interpolated >= ISO));
                bridged += usize::from(interpolated >= ISO);
            }
        }
        moved.sort_by(f32::total_cmp);
        let at = |share: f32| percentile(&moved, share);
        println!(
            "torn sheet: surface moved {:.3} / {:.3} / {:.3} R (90th / 99th / max); in its plane \
             {bridged} of {inside} points water, the lattice agreeing on {agree}",
            at(0.9),
            at(0.99),
            at(1.0)
        );
        assert!(moved.len() > 500, "{}", moved.len());
        // 0.17 R / 0.69 R measured: the frames interpolated between points
        // 2 R apart blend the sheetness, which the gathered surface takes
        // at the query, where it changes fastest: at the sheet's torn rims
        // (up to 2.2 R apart there). In the sheet's plane they agree.
        assert!(at(0.9) < 0.25 && at(0.99) < 1.0, "{} {}", at(0.9), at(0.99));
        assert!(
            bridged as f64 > 0.97 * inside as f64,
            "{bridged} of {inside}"
        );
        assert!(agree as f64 > 0.98 * inside as f64, "{agree} of {inside}");
        // The cells' bounds hold over the sheet's cells too.
        let cell = field.index.cell_size();
        let dims = field.index.dims();
        for z in 0..dims.z {
            for y in 0..dims.y {
                for x in 0..dims.x {
                    let c = IVec3::new(x, y, z);
                    let bound = lattice.cell_bound(c);
                    let highest = lattice.cell_values(c, 3).into_iter().fold(0.0f32, f32::max);
                    assert!(highest <= bound + 1e-6, "{c}: {highest} > {bound}");
                    let centre = field.index.origin() + (c.as_vec3() + 0.5) * cell;
                    assert!(lattice.value(centre) <= bound + 1e-6);
                }
            }
        }
    }

    #[test]
    fn no_body_no_lattice() {
        let field = FrameField::new(FrameShapes::default(), 1.0, Dimension::Three);
        assert!(BodyLattice::new(&field, 0.5).is_none());
    }
}
