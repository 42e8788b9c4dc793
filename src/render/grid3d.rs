//! The fields of a 3D frame sampled on a sparse grid, for marching rays
//! (DESIGN.md §7's fast path; the GPU preview's compute pass will fill the
//! same layout).
//!
//! The grid follows the cells of the frame's [`ShapeIndex`]: a cell that
//! lists no primitive of a drawn layer is empty (every drawn field is zero
//! in it, so a ray jumps over it); any other cell gets a brick of
//! (n+1)³ samples of the exact layers — water, foam, bubbles — at spacing
//! s = cell / n, built the first time a ray enters the cell (bricks behind
//! the first surface are never built). Samples sit on one global lattice,
//! so the faces shared by neighbouring bricks hold identical values and the
//! trilinear field is continuous.
//!
//! Spacing trade-off: a feature thinner than about s can fall between
//! samples and be missed by the trilinear field (hits are then refined on
//! the exact field, so what is found is exact). The default s = R/2 keeps
//! every resting particle (diameter 2R = 4s) and carved lips down to about
//! R/2 thick; droplet tails taper to nothing, so cells crossed by a tail are
//! not bricked at all: rays sample the exact field there, every s/2, which
//! keeps tails down to about R/4 across. Halving s costs about 8× in brick
//! building, which dominates large frames.
//!
//! Cells that list only body members (a body's inside and the halo its
//! members' kernels reach, s = 6 R beyond its outer row) hold the body surface
//! alone: their bricks are interpolated from the body lattice in one pass,
//! and where the lattice bounds the surface below the iso-value by more
//! than [`MARGIN`] the brick holds no samples at all (a ray skips the
//! cell). On dambreak3d the halo was about half the bricks rays built.

use std::sync::OnceLock;

use glam::{IVec3, Vec3};

use super::body_lattice::BodyLattice;
use super::camera::Ray;
use crate::fields::{FrameField, ISO, Kind, Layers, index};

/// Layer slots in a sample.
pub const WATER: usize = 0;
pub const FOAM: usize = 1;
pub const BUBBLES: usize = 2;
pub const LAYERS: usize = 3;

const EMPTY: u32 = u32::MAX;
const EXACT: u32 = u32::MAX - 1;

/// Which layers a render draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DrawnLayers {
    pub water: bool,
    pub foam: bool,
    pub bubbles: bool,
}

/// What a ray finds at a point of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellSample {
    /// No drawn layer changes side up to the ray parameter given (the exit
    /// of the cell): the cell is empty (every drawn field is zero), or every
    /// sample of its brick is on the side the ray is on by more than
    /// [`MARGIN`], so the trilinear field is too.
    Skip { exit: f32 },
    /// Trilinear field values, with the brick's bound on how fast each
    /// layer's trilinear field changes per unit of length (its Lipschitz
    /// constant) and the ray parameter where the ray leaves the cell: no
    /// layer can reach the iso-value before the ray has gone
    /// (|v − ISO|) / slope further, so a ray well on one side jumps ahead.
    Grid {
        values: [f32; LAYERS],
        slope: [f32; LAYERS],
        exit: f32,
    },
    /// Exact field values (outside the grid, and in cells crossed by tails).
    Exact([f32; LAYERS]),
}

/// How far from the iso-value a trilinear sample must be for the ray to
/// trust its side without asking the exact field. Trilinear interpolation
/// flattens the fields' peaks: a resting particle sampled every R/2 comes
/// out about 0.015 low at its contour, and without this check its projected
/// area was 9% small (grazing rays missed the silhouette); samples within
/// this margin are checked on the exact field (area then within 1%), and
/// bricks are skipped only when all their samples are beyond it.
pub const MARGIN: f32 = 0.1;

/// The body surface's lattice spacing, in grid spacings (at least a
/// third of the kernel radius:
/// [`super::body_lattice::SPACING_PER_SUPPORT`]). Its sums are
/// smooth at the kernel's scale (measured at 4 R), so a lattice of spacing R keeps
/// them: on dambreak3d the images differ from those of an R/2 lattice in
/// 0.15–0.3% of the pixels (by more than 5%: small holes in splashes move
/// a little), the flat-shading roughness is unchanged (dambreak3d 1.02,
/// cube3d15k 2.04 with wave-3d, frames 5–40), while the members are
/// scattered over 8× fewer points (the body surface's cost fell from about
/// 1.4× to 1.1–1.3× of the summed discs' render).
pub const BODY_LATTICE_SPACING: f32 = 2.0;

/// How rays treat an index cell, from what its list holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellKind {
    /// No primitive of a drawn layer: every drawn field is zero in it.
    Empty,
    /// Crossed by a droplet's tail: sampled on the exact field.
    Exact,
    /// Sampled on a brick; `body_only` when the list holds only body
    /// members (the cell holds the body surface alone).
    Bricked { body_only: bool },
}

/// The largest distance [`empty_distances`] tells apart.
pub const EMPTY_REACH_CAP: u8 = 15;

/// Per cell of a `dims` grid, the Chebyshev distance in cells (up to
/// [`EMPTY_REACH_CAP`]) to the nearest cell that is not `empty`; cells
/// outside the grid count as empty. A ray in a cell at distance d can go
/// (d − 1) cell sizes at once and stay in empty cells: from any point of
/// the cell that moves it at most d − 1 cells along each axis. Separable:
/// one 1D pass per axis of f(i) = min_j max(|i − j|, f(j)).
pub fn empty_distances(cells: &[u32], dims: IVec3, empty: impl Fn(u32) -> bool) -> Vec<u8> {
    let cap = EMPTY_REACH_CAP as i32;
    let mut d: Vec<u8> = cells
        .iter()
        .map(|&c| if empty(c) { EMPTY_REACH_CAP } else { 0 })
        .collect();
    let (nx, ny, nz) = (dims.x as usize, dims.y as usize, dims.z as usize);
    let strides = [1, nx, nx * ny];
    let lens = [nx, ny, nz];
    let mut line = Vec::new();
    for axis in 0..3 {
        let (stride, len) = (strides[axis], lens[axis]);
        // The lines along this axis: every cell whose coordinate on it is 0.
        for start in 0..d.len() {
            if (start / stride) % len != 0 {
                continue;
            }
            line.clear();
            line.extend((0..len).map(|i| d[start + i * stride]));
            for i in 0..len {
                let mut best = line[i] as i32;
                let lo = (i as i32 - cap).max(0) as usize;
                let hi = (i + cap as usize).min(len - 1);
                for (j, &v) in line.iter().enumerate().take(hi + 1).skip(lo) {
                    best = best.min((i as i32 - j as i32).abs().max(v as i32));
                }
                d[start + i * stride] = best as u8;
            }
        }
    }
    d
}

/// The kind of the index cell listing `list`, for the layers drawn.
pub fn cell_kind(list: &[u32], layers: DrawnLayers) -> CellKind {
    let (mut drawn, mut tail, mut only_members) = (false, false, true);
    for &entry in list {
        let kind = index::unpack(entry).0;
        only_members &= kind == Kind::Body;
        match kind {
            // Concave fields alone stay below the iso-value.
            Kind::Disc | Kind::Body => drawn |= layers.water,
            Kind::Droplet => {
                drawn |= layers.water;
                tail |= layers.water;
            }
            Kind::Foam => drawn |= layers.foam,
            Kind::Bubble => drawn |= layers.bubbles,
            Kind::Concave | Kind::Streak => {}
        }
    }
    if !drawn {
        CellKind::Empty
    } else if tail {
        CellKind::Exact
    } else {
        CellKind::Bricked {
            body_only: only_members,
        }
    }
}

/// The samples of one cell with their range per layer.
struct Brick {
    values: Box<[[f32; LAYERS]]>,
    min: [f32; LAYERS],
    max: [f32; LAYERS],
    /// Per layer, a bound on the trilinear field's gradient in the cell:
    /// √3 × the largest difference of neighbouring samples / spacing.
    slope: [f32; LAYERS],
}

/// The fields a grid reads: borrowed for one render, or shared so that the
/// grid and the bricks it built can be kept between renders
/// ([`crate::render::cpu3d::KeptGrid`]).
#[derive(Clone)]
pub enum FieldRef<'a> {
    Borrowed(&'a FrameField),
    Shared(std::sync::Arc<FrameField>),
}

impl std::ops::Deref for FieldRef<'_> {
    type Target = FrameField;
    fn deref(&self) -> &FrameField {
        match self {
            FieldRef::Borrowed(f) => f,
            FieldRef::Shared(f) => f,
        }
    }
}

impl<'a> From<&'a FrameField> for FieldRef<'a> {
    fn from(field: &'a FrameField) -> Self {
        FieldRef::Borrowed(field)
    }
}

/// The sparse brick grid of one frame's fields.
pub struct FieldGrid<'a> {
    field: FieldRef<'a>,
    origin: Vec3,
    cell: f32,
    inv_cell: f32,
    dims: IVec3,
    /// Sample intervals per cell edge.
    n: usize,
    spacing: f32,
    /// Per cell: EMPTY, EXACT or the slot of its brick.
    cells: Vec<u32>,
    /// Per cell: the Chebyshev distance in cells to the nearest cell that
    /// is not empty ([`empty_distances`]).
    empty_reach: Vec<u8>,
    bricks: Vec<OnceLock<Brick>>,
    /// Per brick: its cell lists only body members, so its water is the
    /// body surface alone (sampled from the body lattice in one pass, and
    /// left empty where the lattice bounds it below the iso-value).
    body_only: Vec<bool>,
    drawn: [bool; LAYERS],
    /// The body surface's sums on the same lattice (`None`: no body).
    body: Option<BodyLattice<'a>>,
}

/// Sample intervals per index cell edge for about `spacing` between
/// samples: at least 1, at most 16.
pub fn intervals_per_cell(cell: f32, spacing: f32) -> usize {
    ((cell / spacing.max(1e-9)).round() as usize).clamp(1, 16)
}

impl<'a> FieldGrid<'a> {
    /// A grid over `field` with about `spacing` between samples (clamped to
    /// at least 1 and at most 16 intervals per index cell).
    pub fn new(field: impl Into<FieldRef<'a>>, spacing: f32, layers: DrawnLayers) -> Self {
        let field = field.into();
        let index = &field.index;
        let cell = index.cell_size();
        let n = intervals_per_cell(cell, spacing);
        let dims = index.dims();
        let mut slots = 0u32;
        let mut body_only_flags = Vec::new();
        let cells: Vec<u32> = index
            .cell_lists()
            .map(|list| match cell_kind(list, layers) {
                CellKind::Empty => EMPTY,
                CellKind::Exact => EXACT,
                CellKind::Bricked { body_only } => {
                    body_only_flags.push(body_only);
                    slots += 1;
                    slots - 1
                }
            })
            .collect();
        let body = BodyLattice::new(field.clone(), BODY_LATTICE_SPACING * cell / n as f32);
        let mut body_only = body_only_flags;
        if body.is_none() {
            body_only.iter_mut().for_each(|b| *b = false);
        }
        let origin = index.origin();
        Self {
            field,
            origin,
            cell,
            inv_cell: 1.0 / cell,
            dims,
            n,
            spacing: cell / n as f32,
            empty_reach: empty_distances(&cells, dims, |c| c == EMPTY),
            cells,
            bricks: (0..slots).map(|_| OnceLock::new()).collect(),
            body_only,
            drawn: [layers.water, layers.foam, layers.bubbles],
            body,
        }
    }

    /// Distance between samples.
    pub fn spacing(&self) -> f32 {
        self.spacing
    }

    /// Bricks built so far, and bricks the grid could build.
    pub fn bricks_built(&self) -> (usize, usize) {
        (
            self.bricks.iter().filter(|b| b.get().is_some()).count(),
            self.bricks.len(),
        )
    }

    /// The layer values at `p`: exact, but for the body surface, which is
    /// interpolated from its [`BodyLattice`] (within a few hundredths of R
    /// of the gathered one, at a fraction of its cost).
    #[inline]
    pub fn exact(&self, p: Vec3) -> [f32; LAYERS] {
        match &self.body {
            Some(body) => self.field.surface_values_with_body(p, body.value(p)),
            None => self.field.surface_values(p),
        }
    }

    /// The layers with their gradients at `p`, for shading a hit: exact,
    /// but for the body surface, whose value and gradient come from its
    /// [`BodyLattice`] ([`BodyLattice::value_gradient`]), so the members
    /// are not gathered again at every hit.
    #[inline]
    pub fn surfaces(&self, p: Vec3) -> Layers {
        match &self.body {
            Some(body) => self
                .field
                .evaluate_surfaces_with_body(p, body.value_gradient(p)),
            None => self.field.evaluate_surfaces(p),
        }
    }

    /// The part [t0, t1] of the ray inside the grid's box, if any (t0 ≥ 0).
    pub fn clip(&self, ray: &Ray) -> Option<(f32, f32)> {
        let lo = self.origin;
        let hi = self.origin + self.dims.as_vec3() * self.cell;
        let inv = ray.direction.recip();
        let a = (lo - ray.origin) * inv;
        let b = (hi - ray.origin) * inv;
        let near = a.min(b);
        let far = a.max(b);
        let t0 = near.max_element().max(0.0);
        let t1 = far.min_element();
        (t0 < t1 && t0.is_finite() && t1.is_finite()).then_some((t0, t1))
    }

    /// What the ray sees at parameter `t` (`inv` is 1 / direction), on
    /// `inside` of each layer's iso-value.
    #[inline]
    pub fn sample(&self, ray: &Ray, inv: Vec3, t: f32, inside: [bool; LAYERS]) -> CellSample {
        let p = ray.at(t);
        let f = (p - self.origin) * self.inv_cell;
        if f.cmplt(Vec3::ZERO).any() {
            return CellSample::Exact([0.0; LAYERS]);
        }
        // Truncation is floor for non-negative values.
        let c = f.as_ivec3();
        if c.cmpge(self.dims).any() {
            return CellSample::Exact([0.0; LAYERS]);
        }
        let flat = ((c.z * self.dims.y + c.y) * self.dims.x + c.x) as usize;
        let exit = || {
            let corner = self.origin + c.as_vec3() * self.cell;
            let far = corner
                + Vec3::select(
                    ray.direction.cmpgt(Vec3::ZERO),
                    Vec3::splat(self.cell),
                    Vec3::ZERO,
                );
            let along = Vec3::select(
                ray.direction.cmpeq(Vec3::ZERO),
                Vec3::splat(f32::INFINITY),
                (far - ray.origin) * inv,
            );
            CellSample::Skip {
                exit: along.min_element().max(t),
            }
        };
        match self.cells[flat] {
            EMPTY => {
                // Every cell within (reach − 1) cells of this one is empty
                // too: the ray may go that far at once.
                let reach = self.empty_reach[flat];
                let CellSample::Skip { exit } = exit() else {
                    unreachable!()
                };
                CellSample::Skip {
                    exit: exit.max(t + (reach.saturating_sub(1)) as f32 * self.cell),
                }
            }
            EXACT => CellSample::Exact(self.exact(p)),
            slot => {
                let brick = self.brick(slot as usize, c);
                let settled = (0..LAYERS).all(|l| {
                    !self.drawn[l]
                        || if inside[l] {
                            brick.min[l] >= ISO + MARGIN
                        } else {
                            brick.max[l] < ISO - MARGIN
                        }
                });
                if settled {
                    exit()
                } else if brick.values.is_empty() {
                    // Bounded below the iso-value without samples, yet the
                    // ray is inside (it came in within rounding of the
                    // surface): the field decides.
                    CellSample::Exact(self.exact(p))
                } else {
                    let CellSample::Skip { exit } = exit() else {
                        unreachable!()
                    };
                    CellSample::Grid {
                        values: self.trilinear(brick, c, p),
                        slope: brick.slope,
                        exit,
                    }
                }
            }
        }
    }

    fn brick(&self, slot: usize, c: IVec3) -> &Brick {
        self.bricks[slot].get_or_init(|| {
            let m = self.n + 1;
            let values: Vec<[f32; LAYERS]> = match &self.body {
                Some(body) if self.body_only[slot] => {
                    let bound = body.cell_bound(c);
                    if bound < ISO - MARGIN {
                        // Halo of a body (its members reach the cell, its
                        // surface does not): no samples needed.
                        return Brick {
                            values: Box::new([]),
                            min: [0.0; LAYERS],
                            max: [bound, 0.0, 0.0],
                            slope: [0.0; LAYERS],
                        };
                    }
                    body.cell_values(c, self.n)
                        .into_iter()
                        .map(|v| [v, 0.0, 0.0])
                        .collect()
                }
                _ => {
                    // The body surface's values in one pass over its lattice.
                    let body = self.body.as_ref().map(|b| b.cell_values(c, self.n));
                    let base = c * self.n as i32;
                    let mut values = Vec::with_capacity(m * m * m);
                    for k in 0..m {
                        for j in 0..m {
                            for i in 0..m {
                                let lattice = base + IVec3::new(i as i32, j as i32, k as i32);
                                let p = self.origin + lattice.as_vec3() * self.spacing;
                                values.push(match &body {
                                    Some(b) => {
                                        self.field.surface_values_with_body(p, b[values.len()])
                                    }
                                    None => self.field.surface_values(p),
                                });
                            }
                        }
                    }
                    values
                }
            };
            let (mut min, mut max) = ([f32::INFINITY; LAYERS], [f32::NEG_INFINITY; LAYERS]);
            for v in &values {
                for l in 0..LAYERS {
                    min[l] = min[l].min(v[l]);
                    max[l] = max[l].max(v[l]);
                }
            }
            // Along each axis, the largest step between neighbouring samples.
            let mut step = [0.0f32; LAYERS];
            let at = |i: usize, j: usize, k: usize| &values[(k * m + j) * m + i];
            for k in 0..m {
                for j in 0..m {
                    for i in 0..m {
                        let v = at(i, j, k);
                        for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                            if i + di < m && j + dj < m && k + dk < m {
                                let w = at(i + di, j + dj, k + dk);
                                for l in 0..LAYERS {
                                    step[l] = step[l].max((w[l] - v[l]).abs());
                                }
                            }
                        }
                    }
                }
            }
            let slope = step.map(|d| 3f32.sqrt() * d / self.spacing);
            Brick {
                values: values.into_boxed_slice(),
                min,
                max,
                slope,
            }
        })
    }

    #[inline]
    fn trilinear(&self, brick: &Brick, c: IVec3, p: Vec3) -> [f32; LAYERS] {
        let brick = &brick.values;
        let n = self.n;
        let m = n + 1;
        let corner = self.origin + c.as_vec3() * self.cell;
        let local = ((p - corner) / self.spacing).clamp(Vec3::ZERO, Vec3::splat(n as f32));
        let i = local.as_uvec3().min(glam::UVec3::splat(n as u32 - 1));
        let f = local - i.as_vec3();
        let at = |di: usize, dj: usize, dk: usize| {
            brick[((i.z as usize + dk) * m + i.y as usize + dj) * m + i.x as usize + di]
        };
        let mut out = [0.0; LAYERS];
        let (c000, c100, c010, c110) = (at(0, 0, 0), at(1, 0, 0), at(0, 1, 0), at(1, 1, 0));
        let (c001, c101, c011, c111) = (at(0, 0, 1), at(1, 0, 1), at(0, 1, 1), at(1, 1, 1));
        for l in 0..LAYERS {
            let x00 = c000[l] + (c100[l] - c000[l]) * f.x;
            let x10 = c010[l] + (c110[l] - c010[l]) * f.x;
            let x01 = c001[l] + (c101[l] - c001[l]) * f.x;
            let x11 = c011[l] + (c111[l] - c011[l]) * f.x;
            let y0 = x00 + (x10 - x00) * f.y;
            let y1 = x01 + (x11 - x01) * f.y;
            out[l] = y0 + (y1 - y0) * f.z;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_distances_are_the_chebyshev_distances_to_the_nearest_full_cell() {
        let dims = IVec3::new(23, 7, 11);
        let n = (dims.x * dims.y * dims.z) as usize;
        let mut seed = 3u32;
        let cells: Vec<u32> = (0..n)
            .map(|_| {
                seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                if (seed >> 24) < 2 { 0 } else { EMPTY }
            })
            .collect();
        let full: Vec<IVec3> = (0..n)
            .filter(|&i| cells[i] != EMPTY)
            .map(|i| {
                let i = i as i32;
                IVec3::new(i % dims.x, (i / dims.x) % dims.y, i / (dims.x * dims.y))
            })
            .collect();
        assert!(full.len() > 3 && full.len() < n / 20);
        let d = empty_distances(&cells, dims, |c| c == EMPTY);
        for (i, &got) in d.iter().enumerate() {
            let i = i as i32;
            let c = IVec3::new(i % dims.x, (i / dims.x) % dims.y, i / (dims.x * dims.y));
            let want = full
                .iter()
                .map(|q| (*q - c).abs().max_element())
                .min()
                .unwrap()
                .min(EMPTY_REACH_CAP as i32);
            assert_eq!(got as i32, want, "at {c}");
        }
    }
}
