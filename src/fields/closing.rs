//! The closing of a water body (DESIGN.md §5, "Bodies and droplets": a
//! body is solid whatever the particles near it).
//!
//! Real particle sets are not lattices: SPH particles of a falling block
//! clump into groups with gaps of about 4R, MLS-MPM particles line up with
//! about 4R between the lines, FLIP particles are jittered and their density
//! drifts. The body surface ([`super::body`]) gathers its members within a
//! kernel of 3–4 R, so wherever the gaps are wider than about 2R it draws
//! them as holes, slits and lace.
//!
//! The body is closed first, as particle surfacing in OpenVDB does: the
//! union A of the members' discs (spheres) of radius R is dilated by the
//! closing radius D and eroded by D again. The closing C(A) holds every
//! gap that a disc of radius D cannot enter without touching A — gaps
//! narrower than 2D, holes too small for such a disc, bites of the outline
//! — and leaves open every region that such a disc fits in: an air pocket
//! of the simulation (farther than R + D from every particle) keeps its
//! shape, and so does a narrower enclosed region farther than 3 R from
//! every particle that is as large as the smallest pocket kept (the
//! reference meter's air pockets: [`pocket_guard`]). Where C(A) holds a
//! point that is far from every particle (a gap), a *filler* member is
//! added to the body at a point of a fixed world lattice, weighted
//! smoothly by how far it lies inside C(A) and from the particles, so that
//! the body surface draws the gap filled. Fillers only
//! add members: the surface of a tidy body, whose particles leave no gap,
//! is the same as before, and the CPU and GPU renderers, the SVG and mesh
//! exports all draw the closed body from the same member list.
//!
//! Computed on a grid of spacing [`grid_spacing`]: the distance to the
//! nearest particle of A where the fillers' weight needs it, and the
//! dilated set by the span each particle covers on a row, by splatting;
//! the distance to the outside of the dilated set by an exact distance
//! transform bounded at the depth the fillers need (a few nodes: a sweep
//! per row, then the minimum over the rows within the bound, on bytes);
//! the small openings by the runs of the closing's outside joined with a
//! union-find, and closed by transforming each one's neighbourhood alone.
//! All linear in the grid and parallel over rows: on a real 16K SPH frame
//! (a grid of a million nodes) the closing takes about 20 ms of CPU time
//! on one thread.

use glam::Vec3;
use rayon::prelude::*;

use super::body::BodyPoint;
use crate::sequence::Dimension;
use crate::spatial::components::{Run, RunComponents};
use crate::spatial::distance::bounded_squared_distance_transform;
use crate::util::rounding::{ceil_i64, floor_i64};

/// The most grid nodes a closing uses; larger bodies get a coarser grid.
const MAX_NODES: usize = 16 << 20;

/// Grid spacing of the closing in particle radii. 2D: R/2, the fillers
/// of each 2×2 block pooled into one. 0.75 R (2.2× fewer nodes, a closing
/// about half as costly) drew the embedded default fountain's jet with 3
/// holes a frame around its opening frame instead of at most 1 (MPM
/// dambreak2d15k 0.3–0.8 against 0.3–0.6); R missed the narrower gaps
/// (MPM 0.5–1.0 holes a frame, max 6).
pub fn grid_spacing(dimension: Dimension) -> f32 {
    match dimension {
        Dimension::Two => 0.5,
        Dimension::Three => 1.0,
    }
}

/// Where fillers go: the gap test and the depth inside the closing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosingShape {
    /// Particle radius R (world units).
    pub radius: f32,
    /// Closing radius D (world units).
    pub closing: f32,
    /// The smallest air pocket kept open, as the radius of the disc
    /// (sphere) of its area (volume), world units: enclosed openings of
    /// the closing smaller than that are filled too. 0: none.
    pub min_pocket: f32,
    pub dimension: Dimension,
}

impl ClosingShape {
    /// Distances from the nearest particle of A between which a filler's
    /// weight rises from 0 to 1 (in R): a lattice of spacing 2R leaves
    /// every point within √d R of a particle, so a tidy body gets none
    /// (3D) or light ones at its cells' centres (2D: 1.3 R, where 1.45 R
    /// left MLS-MPM dambreak2d15k with fountain-2d 2.5 holes a frame
    /// instead of 0.8), which its surface does not notice.
    fn gap_range(&self) -> (f32, f32) {
        match self.dimension {
            Dimension::Two => (1.3, 1.8),
            Dimension::Three => (1.75, 2.25),
        }
    }

    /// Depth inside the closing (beyond D from its outside) over which a
    /// filler's weight rises from 0 to 1 (in R): fillers reach up to the
    /// closed outline, so that they fill the dips between the beads of a
    /// sparse surface row too; a filler weighs (h/2R)^d of a particle (a
    /// sixteenth in 2D, an eighth in 3D), so a few of them alone stay
    /// under the iso-value.
    fn depth_range(&self) -> (f32, f32) {
        (-0.5, 0.5)
    }
}

/// The lightest filler kept, as a share of its full weight: the lighter
/// ones sit at the centres of a tidy lattice's cells, each less than 0.3%
/// of a particle; on a real SPH frame (dambreak2d16k, frame 40) they are
/// a third of all fillers and change no hole (look2d_v2 on MPM and FLIP:
/// the same within 0.1 hole a frame).
const LIGHTEST: f32 = 0.05;

fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A regular grid of nodes over a box, aligned with a world lattice of
/// its spacing (so that fillers stay put as the box changes).
#[derive(Debug, Clone, Copy)]
struct Grid {
    origin: [i64; 3],
    dims: [usize; 3],
    spacing: f32,
    inv_spacing: f32,
}

impl Grid {
    fn new(lo: Vec3, hi: Vec3, spacing: f32, dimension: Dimension) -> Self {
        let axes = dimension.count();
        let mut origin = [0i64; 3];
        let mut dims = [1usize; 3];
        for a in 0..axes {
            let first = (lo[a] / spacing).floor() as i64;
            let last = (hi[a] / spacing).ceil() as i64;
            origin[a] = first;
            dims[a] = (last - first + 1).max(1) as usize;
        }
        Self {
            origin,
            dims,
            spacing,
            inv_spacing: 1.0 / spacing,
        }
    }

    fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// The slowest axis: rows of nodes are split along it for the workers.
    fn slab_axis(&self) -> usize {
        if self.dims[2] > 1 { 2 } else { 1 }
    }

    fn slab_len(&self) -> usize {
        match self.slab_axis() {
            2 => self.dims[0] * self.dims[1],
            _ => self.dims[0],
        }
    }

    /// The world coordinate of node `k` along `axis`.
    #[inline]
    fn coordinate(&self, axis: usize, k: usize) -> f32 {
        (self.origin[axis] + k as i64) as f32 * self.spacing
    }

    fn position(&self, i: [usize; 3]) -> Vec3 {
        Vec3::new(
            self.coordinate(0, i[0]),
            self.coordinate(1, i[1]),
            if self.dims[2] > 1 {
                self.coordinate(2, i[2])
            } else {
                0.0
            },
        )
    }

    /// The range of node indices along `axis` within `reach` of `x`
    /// (inlined arithmetic: it runs once per row a point crosses).
    #[inline]
    fn span(&self, axis: usize, x: f32, reach: f32) -> (usize, usize) {
        if self.dims[axis] == 1 {
            return (0, 1);
        }
        let lo = ceil_i64((x - reach) * self.inv_spacing) - self.origin[axis];
        let hi = floor_i64((x + reach) * self.inv_spacing) - self.origin[axis] + 1;
        (
            lo.clamp(0, self.dims[axis] as i64) as usize,
            hi.clamp(0, self.dims[axis] as i64) as usize,
        )
    }
}

/// The fillers that close the body of `points` (the members and the
/// particles in water: A), in a fixed order. Empty when nothing needs
/// filling.
pub fn body_fillers(points: &[Vec3], shape: ClosingShape) -> Vec<BodyPoint> {
    let ClosingShape {
        radius: r,
        closing: d,
        min_pocket,
        dimension,
    } = shape;
    if points.is_empty() || !(r > 0.0 && d > 0.0) {
        return Vec::new();
    }
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let mut spacing = grid_spacing(dimension) * r;
    let dilated = r + d;
    let margin = dilated + 2.0 * spacing;
    let mut grid = Grid::new(lo - margin, hi + margin, spacing, dimension);
    while grid.len() > MAX_NODES {
        spacing *= 1.5;
        let margin = dilated + 2.0 * spacing;
        grid = Grid::new(lo - margin, hi + margin, spacing, dimension);
    }
    let (gap_lo, gap_hi) = shape.gap_range();
    let (depth_lo, depth_hi) = shape.depth_range();
    // The distance to the nearest particle where a filler's gap weight
    // rises, and the dilated set: 1 within R + D of a particle.
    let clear = if min_pocket > 0.0 {
        POCKET_CLEARANCE * r
    } else {
        0.0
    };
    let (nearest, within, beyond) = splat(points, &grid, gap_hi * r, dilated, clear);
    let far = |k: usize| within[k] == 0;
    // The outside of the dilated set (0), then the squared distance to it
    // in node units, up to where a filler's depth weight is full (beyond
    // it the distance is not needed: the transform is bounded there).
    // (At most 15 nodes: body_closing's largest value needs 13.)
    let bound = (((d + depth_hi * r) / spacing).ceil() as usize).min(15);
    let mut outside = within.clone();
    bounded_squared_distance_transform(&mut outside, grid.dims, bound);
    // Openings of the closing too small to be an air pocket are closed.
    let axes = dimension.count() as i32;
    if min_pocket > 0.0 {
        let ball = match dimension {
            Dimension::Two => std::f32::consts::PI * min_pocket * min_pocket,
            Dimension::Three => 4.0 / 3.0 * std::f32::consts::PI * min_pocket.powi(3),
        };
        let most = (ball / spacing.powi(axes)).ceil() as usize;
        let inner = (d / spacing).powi(2);
        let open: Vec<bool> = outside.par_iter().map(|&e| (e as f32) < inner).collect();
        let small = SmallOpenings::of(&open, &grid, most);
        if !small.boxes.is_empty() {
            small.close(far, &mut outside, &grid, bound);
        }
    }
    // The simulation's own air pockets stay open (fillers keep clear of them).
    let guard = (min_pocket > 0.0)
        .then(|| pocket_guard(&beyond, &grid, r, min_pocket, dimension))
        .flatten();
    // Fillers stand in for particles of volume (2R)^d: a gap filled by
    // nodes of spacing h weighs what the same gap of particles would.
    let share = (spacing / (2.0 * r)).powi(axes).min(1.0);
    let xs: Vec<f32> = (0..grid.dims[0]).map(|x| grid.coordinate(0, x)).collect();
    let (gap_lo2, gap_hi2, nx) = ((gap_lo * r).powi(2), (gap_hi * r).powi(2), grid.dims[0]);
    let zero_is_out = -d / r <= depth_lo;
    let fillers: Vec<BodyPoint> = (0..grid.len() / nx)
        .into_par_iter()
        .flat_map_iter(|row| {
            let (y, z) = (row % grid.dims[1], row / grid.dims[1]);
            let yz = grid.position([0, y, z]);
            let at = row * nx;
            let (nearest, within, outside, xs) = (
                &nearest[at..at + nx],
                &within[at..at + nx],
                &outside[at..at + nx],
                &xs,
            );
            let guard = guard.as_ref().map(|g| &g[at..at + nx]);
            (0..nx).filter_map(move |x| {
                if guard.is_some_and(|g| g[x]) {
                    return None;
                }
                // (An outside node is no filler when its depth, -D, is none.)
                if outside[x] == 0 && zero_is_out {
                    return None;
                }
                if nearest[x] <= gap_lo2 || within[x] == 0 {
                    return None;
                }
                let depth = ((outside[x] as f32).sqrt() * spacing - d) / r;
                if depth <= depth_lo {
                    return None;
                }
                // (Beyond the splat of the distance, the gap weight is full.)
                let gap = nearest[x].min(gap_hi2).sqrt() / r;
                let weight =
                    smoothstep(gap_lo, gap_hi, gap) * smoothstep(depth_lo, depth_hi, depth);
                (weight > LIGHTEST).then(|| BodyPoint {
                    center: Vec3::new(xs[x], yz.y, yz.z),
                    weight: weight * share,
                })
            })
        })
        .collect();
    match dimension {
        Dimension::Two => pooled(fillers, spacing),
        Dimension::Three => fillers,
    }
}

/// How far from every particle (in R) a point of an air pocket of the
/// simulation lies: the reference meter's definition (look2d_v2's
/// "pockets": regions farther than 3 R from every particle, of at least the
/// area of a disc of 5 R).
const POCKET_CLEARANCE: f32 = 3.0;

/// How far (in R) fillers keep from a pocket of the simulation.
const POCKET_GUARD: f32 = 1.0;

/// The nodes within [`POCKET_GUARD`] of an air pocket of the simulation:
/// an enclosed region farther than [`POCKET_CLEARANCE`] from every point
/// (where `beyond`, splatted with that radius, is 0), of at least the area
/// (volume) of a disc (sphere) of radius `min_pocket`.
/// The closing alone keeps open only what lies farther than R + D from
/// every particle; a long pocket narrower than 2 (R + D) — the gap between
/// a plunging jet and the water it falls on, 8–9 R wide — would be filled.
/// `None` when there is none.
fn pocket_guard(
    beyond: &[u8],
    grid: &Grid,
    r: f32,
    min_pocket: f32,
    dimension: Dimension,
) -> Option<Vec<bool>> {
    let open: Vec<bool> = beyond.par_iter().map(|&m| m == 0).collect();
    let components = RunComponents::of(&open, grid.dims);
    let border = components.touching_border(grid.dims);
    let axes = dimension.count() as i32;
    let ball = match dimension {
        Dimension::Two => std::f32::consts::PI * min_pocket * min_pocket,
        Dimension::Three => 4.0 / 3.0 * std::f32::consts::PI * min_pocket.powi(3),
    };
    let least = (ball / grid.spacing.powi(axes)).ceil() as usize;
    let pocket: Vec<bool> = std::iter::once(false)
        .chain(
            components
                .sizes
                .iter()
                .zip(&border[1..])
                .map(|(&n, &b)| !b && n >= least),
        )
        .collect();
    if !pocket.iter().any(|&p| p) {
        return None;
    }
    // 0 at the pockets' nodes, then the distance to them.
    let mut distance = vec![1u8; grid.len()];
    let nx = grid.dims[0];
    for (run, &l) in components.runs.iter().zip(&components.labels) {
        if pocket[l as usize] {
            let row = run.line as usize * nx;
            distance[row + run.start as usize..row + run.end as usize].fill(0);
        }
    }
    let reach = POCKET_GUARD * r / grid.spacing;
    let bound = (reach.ceil() as usize + 1).min(15);
    bounded_squared_distance_transform(&mut distance, grid.dims, bound);
    let reach2 = reach * reach;
    Some(distance.par_iter().map(|&d| (d as f32) <= reach2).collect())
}

/// The fillers of each 2×2 block of a world lattice of `spacing` merged
/// into one at their weighted centre with their summed weight: a quarter
/// as many members for the body surface to gather (its kernel, 3 R and
/// more, does not see the difference of R/2), in the blocks' order.
fn pooled(mut fillers: Vec<BodyPoint>, spacing: f32) -> Vec<BodyPoint> {
    let block = |f: &BodyPoint| {
        let k = (f.center.truncate() / spacing).round().as_ivec2();
        (k.y.div_euclid(2), k.x.div_euclid(2))
    };
    fillers.sort_by_key(block);
    let mut out: Vec<BodyPoint> = Vec::with_capacity(fillers.len() / 3);
    let mut last = None;
    for f in fillers {
        let key = block(&f);
        match out.last_mut() {
            Some(merged) if last == Some(key) => {
                let weight = merged.weight + f.weight;
                merged.center = (merged.center * merged.weight + f.center * f.weight) / weight;
                merged.weight = weight;
            }
            _ => out.push(f),
        }
        last = Some(key);
    }
    out
}

/// The enclosed openings of the closing too small to be air pockets: the
/// components of its outside (face-connected) that do not touch the
/// grid's border and have at most a given number of nodes.
struct SmallOpenings {
    /// Their runs along x.
    runs: Vec<Run>,
    /// The box of each, as the first and last node along each axis.
    boxes: Vec<([usize; 3], [usize; 3])>,
}

impl SmallOpenings {
    fn of(open: &[bool], grid: &Grid, most: usize) -> Self {
        let components = RunComponents::of(open, grid.dims);
        let border = components.touching_border(grid.dims);
        // Per label, its box's index (or none).
        let mut index = vec![usize::MAX; components.sizes.len() + 1];
        let mut boxes = Vec::new();
        for (k, (&n, &b)) in components.sizes.iter().zip(&border[1..]).enumerate() {
            if !b && n <= most {
                index[k + 1] = boxes.len();
                boxes.push(([usize::MAX; 3], [0; 3]));
            }
        }
        let mut runs = Vec::new();
        let ny = grid.dims[1];
        for (run, &l) in components.runs.iter().zip(&components.labels) {
            let b = index[l as usize];
            if b == usize::MAX {
                continue;
            }
            runs.push(*run);
            let (y, z) = (run.line as usize % ny, run.line as usize / ny);
            let (lo, hi) = &mut boxes[b];
            for (a, (first, last)) in [(run.start as usize, run.end as usize - 1), (y, y), (z, z)]
                .into_iter()
                .enumerate()
            {
                lo[a] = lo[a].min(first);
                hi[a] = hi[a].max(last);
            }
        }
        Self { runs, boxes }
    }

    /// Recomputes `outside` (the squared distance to the nodes where `far`
    /// holds, bounded at `bound` nodes) with these openings' nodes no
    /// longer far. Only nodes within `bound` of an opening can change, and
    /// far nodes more than `bound` beyond those cannot be their nearest:
    /// so each opening's box grown by twice the bound is transformed alone.
    fn close(&self, far: impl Fn(usize) -> bool, outside: &mut [u8], grid: &Grid, bound: usize) {
        let dims = grid.dims;
        let mut closed = vec![false; outside.len()];
        for run in &self.runs {
            let row = run.line as usize * dims[0];
            closed[row + run.start as usize..row + run.end as usize].fill(true);
        }
        let axes = if dims[2] > 1 { 3 } else { 2 };
        for &(lo, hi) in &self.boxes {
            let (mut from, mut to, mut core_from, mut core_to) = ([0; 3], [1; 3], [0; 3], [1; 3]);
            for a in 0..axes {
                from[a] = lo[a].saturating_sub(2 * bound + 1);
                to[a] = (hi[a] + 2 * bound + 2).min(dims[a]);
                core_from[a] = lo[a].saturating_sub(bound + 1);
                core_to[a] = (hi[a] + bound + 2).min(dims[a]);
            }
            let size = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
            let flat = |x: usize, y: usize, z: usize| (z * dims[1] + y) * dims[0] + x;
            let mut window = Vec::with_capacity(size.iter().product());
            for z in from[2]..to[2] {
                for y in from[1]..to[1] {
                    for x in from[0]..to[0] {
                        let k = flat(x, y, z);
                        window.push(u8::from(!far(k) || closed[k]));
                    }
                }
            }
            bounded_squared_distance_transform(&mut window, size, bound);
            for z in core_from[2]..core_to[2] {
                for y in core_from[1]..core_to[1] {
                    for x in core_from[0]..core_to[0] {
                        let w = ((z - from[2]) * size[1] + (y - from[1])) * size[0] + (x - from[0]);
                        outside[flat(x, y, z)] = window[w];
                    }
                }
            }
        }
    }
}

/// What the closing needs to know of the particles at each node, splatted
/// slab by slab in parallel: the squared distance to the nearest of
/// `points` out to `near` (infinite beyond), whether any lies within
/// `dilated` (1) or none (0: the outside of the dilated set A ⊕ D), and
/// the same for `clear` (where the simulation's air pockets lie; empty
/// when `clear` is 0).
/// The distance is wanted only where a filler's gap weight still rises
/// (out to 1.8 R); the dilated set reaches 4.5 R and more, so it is
/// marked by the span of nodes each point covers on a row, as a +1 at its
/// first node and a −1 after its last, summed along the row at the end:
/// two writes a row instead of a distance at every node (a real 16K SPH
/// frame on one thread: 11–15 ms → 10–12 ms; what is left is mostly the
/// visits of a point's rows, a square root and the span's bounds each).
fn splat(
    points: &[Vec3],
    grid: &Grid,
    near: f32,
    dilated: f32,
    clear: f32,
) -> (Vec<f32>, Vec<u8>, Vec<u8>) {
    let axis = grid.slab_axis();
    let slab = grid.slab_len();
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_unstable_by(|&a, &b| points[a as usize][axis].total_cmp(&points[b as usize][axis]));
    let sorted: Vec<f32> = order.iter().map(|&i| points[i as usize][axis]).collect();
    let coordinates: [Vec<f32>; 3] =
        std::array::from_fn(|a| (0..grid.dims[a]).map(|k| grid.coordinate(a, k)).collect());
    let [xs, ys, zs] = &coordinates;
    let nx = grid.dims[0];
    let mut nearest = vec![f32::INFINITY; grid.len()];
    let mut within = vec![0u8; grid.len()];
    let with_clear = clear > 0.0;
    let mut beyond = vec![0u8; if with_clear { grid.len() } else { 0 }];
    const SLABS: usize = 4;
    let (near2, dilated2, clear2) = (near * near, dilated * dilated, clear * clear);
    let reach = near.max(dilated).max(clear);
    // A chunk of `beyond` beside each of the others (none when it is empty).
    let mut beyond_chunks: Vec<Option<&mut [u8]>> =
        beyond.chunks_mut(slab * SLABS).map(Some).collect();
    beyond_chunks.resize_with(grid.len().div_ceil(slab * SLABS), || None);
    nearest
        .par_chunks_mut(slab * SLABS)
        .zip(within.par_chunks_mut(slab * SLABS))
        .zip(beyond_chunks.into_par_iter())
        .enumerate()
        .for_each(|(chunk, ((out, mask), clear_mask))| {
            let first = chunk * SLABS;
            let count = out.len() / slab;
            let rows = out.len() / nx;
            // Per row: +1 where a point's span starts, −1 after it ends.
            let mut starts = vec![0i32; rows * (nx + 1)];
            let mut clear_starts = vec![0i32; if with_clear { rows * (nx + 1) } else { 0 }];
            let (from, to) = (
                grid.coordinate(axis, first) - reach,
                grid.coordinate(axis, first + count - 1) + reach,
            );
            let start = sorted.partition_point(|&c| c < from);
            let end = sorted.partition_point(|&c| c <= to);
            for &i in &order[start..end] {
                let p = points[i as usize];
                let (y0, y1) = grid.span(1, p.y, reach);
                let (z0, z1) = grid.span(2, p.z, reach);
                let (s0, s1) = if axis == 2 { (z0, z1) } else { (y0, y1) };
                for s in s0.max(first)..s1.min(first + count) {
                    let (ys_range, z) = if axis == 2 {
                        (y0..y1, s)
                    } else {
                        (s..s + 1, 0)
                    };
                    let dz2 = if grid.dims[2] > 1 {
                        (zs[z] - p.z).powi(2)
                    } else {
                        0.0
                    };
                    for y in ys_range {
                        let dyz2 = (ys[y] - p.y).powi(2) + dz2;
                        let line = if axis == 2 {
                            (s - first) * grid.dims[1] + y
                        } else {
                            s - first
                        };
                        if dyz2 <= dilated2 {
                            let (x0, x1) = grid.span(0, p.x, (dilated2 - dyz2).sqrt());
                            if x0 < x1 {
                                starts[line * (nx + 1) + x0] += 1;
                                starts[line * (nx + 1) + x1] -= 1;
                            }
                        }
                        if with_clear && dyz2 <= clear2 {
                            let (x0, x1) = grid.span(0, p.x, (clear2 - dyz2).sqrt());
                            if x0 < x1 {
                                clear_starts[line * (nx + 1) + x0] += 1;
                                clear_starts[line * (nx + 1) + x1] -= 1;
                            }
                        }
                        if dyz2 > near2 {
                            continue;
                        }
                        // The row's nodes within the disc of `near` around p.
                        let (x0, x1) = grid.span(0, p.x, (near2 - dyz2).sqrt());
                        let row = line * nx;
                        for (cell, &x) in out[row + x0..row + x1].iter_mut().zip(&xs[x0..x1]) {
                            let d2 = (x - p.x) * (x - p.x) + dyz2;
                            *cell = cell.min(d2);
                        }
                    }
                }
            }
            sum_spans(mask, &starts, nx);
            if let Some(clear_mask) = clear_mask {
                sum_spans(clear_mask, &clear_starts, nx);
            }
        });
    (nearest, within, beyond)
}

/// Each row of `mask` (rows of `nx` nodes) 1 where the spans marked in
/// `starts` (+1 at a span's first node, −1 after its last; `nx + 1` a row)
/// cover it, else 0.
fn sum_spans(mask: &mut [u8], starts: &[i32], nx: usize) {
    for (line, marks) in mask.chunks_mut(nx).enumerate() {
        let mut covered = 0i32;
        for (m, &s) in marks.iter_mut().zip(&starts[line * (nx + 1)..]) {
            covered += s;
            *m = u8::from(covered > 0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(dimension: Dimension) -> ClosingShape {
        ClosingShape {
            radius: 1.0,
            closing: 2.5,
            min_pocket: 5.0,
            dimension,
        }
    }

    fn lattice(nx: usize, ny: usize, spacing: f32) -> Vec<Vec3> {
        (0..nx)
            .flat_map(|i| {
                (0..ny).map(move |j| Vec3::new(i as f32 * spacing, j as f32 * spacing, 0.0))
            })
            .collect()
    }

    #[test]
    fn the_splat_is_the_nearest_distance_and_the_dilated_set() {
        // Random points in 2D and 3D against the brute force: the squared
        // distance to the nearest point out to `near`, and whether one
        // lies within `dilated` and within `clear` (none asked: empty).
        let mut rng = crate::util::XorShift::new(5);
        for dimension in [Dimension::Two, Dimension::Three] {
            let three = dimension == Dimension::Three;
            let points: Vec<Vec3> = (0..300)
                .map(|_| {
                    let z = if three { rng.range(0.0, 12.0) } else { 0.0 };
                    Vec3::new(rng.range(0.0, 30.0), rng.range(0.0, 20.0), z)
                })
                .collect();
            let (near, dilated, clear) = (1.8, 4.5, 3.0);
            let grid = Grid::new(
                Vec3::splat(-6.0),
                Vec3::new(36.0, 26.0, if three { 18.0 } else { 0.0 }),
                0.5,
                dimension,
            );
            let (nearest, within, beyond) = splat(&points, &grid, near, dilated, clear);
            assert_eq!(beyond.len(), grid.len());
            let (again, within_again, none) = splat(&points, &grid, near, dilated, 0.0);
            assert!(none.is_empty());
            assert!(again == nearest && within_again == within);
            let mut k = 0;
            for z in 0..grid.dims[2] {
                for y in 0..grid.dims[1] {
                    for x in 0..grid.dims[0] {
                        let q = grid.position([x, y, z]);
                        let d2 = points
                            .iter()
                            .map(|p| (*p - q).length_squared())
                            .fold(f32::INFINITY, f32::min);
                        // (Summed in another order: equal to a rounding;
                        // within a rounding of a boundary either is right.)
                        if (d2.sqrt() - near).abs() > 1e-4 {
                            let expected = if d2 <= near * near { d2 } else { f32::INFINITY };
                            let same = nearest[k] == expected
                                || (nearest[k] - expected).abs() <= 1e-5 * expected;
                            assert!(same, "{q}: {} against {expected}", nearest[k]);
                        }
                        if (d2.sqrt() - dilated).abs() > 1e-4 {
                            assert_eq!(within[k] == 1, d2 <= dilated * dilated, "{q}");
                        }
                        if (d2.sqrt() - clear).abs() > 1e-4 {
                            assert_eq!(beyond[k] == 1, d2 <= clear * clear, "{q}");
                        }
                        k += 1;
                    }
                }
            }
        }
    }

    #[test]
    fn a_tidy_block_needs_no_filler() {
        let share = (grid_spacing(Dimension::Two) / 2.0).powi(2);
        let fillers = body_fillers(&lattice(20, 10, 2.0), shape(Dimension::Two));
        assert!(fillers.iter().all(|f| f.weight < 0.15 * share));
        let block: Vec<Vec3> = lattice(8, 8, 2.0)
            .into_iter()
            .flat_map(|p| (0..8).map(move |k| p + Vec3::Z * (2.0 * k as f32)))
            .collect();
        assert!(body_fillers(&block, shape(Dimension::Three)).is_empty());
    }

    #[test]
    fn gaps_between_clumps_and_lines_are_filled() {
        // 2×2 clumps of spacing 2R with 4R between the clumps' particles.
        let clumps: Vec<Vec3> = lattice(6, 4, 6.0)
            .into_iter()
            .flat_map(|c| lattice(2, 2, 2.0).into_iter().map(move |p| c + p))
            .collect();
        let fillers = body_fillers(&clumps, shape(Dimension::Two));
        // The centre of every inner gap is filled: the pooled filler of its
        // lattice block lies within R/2 of it with the weight of the four
        // nodes of the block, each at (nearly) full weight.
        let full = (grid_spacing(Dimension::Two) / 2.0).powi(2);
        for (i, j) in [(1, 1), (2, 1), (3, 2)] {
            let gap = Vec3::new(6.0 * i as f32 - 2.0, 6.0 * j as f32 - 2.0, 0.0);
            let w = fillers
                .iter()
                .filter(|f| (f.center - gap).length() < 0.5)
                .map(|f| f.weight)
                .sum::<f32>();
            assert!(w > 3.5 * full && w <= 4.0 * full + 1e-6, "{gap}: {w}");
        }
        // Lines of particles 4R apart: the lines' midlines are filled.
        let lines = lattice(30, 6, 1.0)
            .into_iter()
            .map(|p| Vec3::new(p.x, p.y * 4.0, 0.0))
            .collect::<Vec<_>>();
        let fillers = body_fillers(&lines, shape(Dimension::Two));
        assert!(
            fillers
                .iter()
                .any(|f| (f.center - Vec3::new(15.0, 10.0, 0.0)).length() < 0.5)
        );
    }

    #[test]
    fn an_air_pocket_stays_open_and_separate_bodies_stay_apart() {
        // A 48R square block with a pocket of 20R between the particles
        // around it (its part farther than 3R from them: 14R square,
        // bigger than a disc of 5R) stays open.
        let pocket = |side: f32| -> Vec<Vec3> {
            let (lo, hi) = (24.0 - side / 2.0, 24.0 + side / 2.0);
            lattice(25, 25, 2.0)
                .into_iter()
                .filter(|p| !(p.x > lo && p.x < hi && p.y > lo && p.y < hi))
                .collect()
        };
        let centre = Vec3::new(24.0, 24.0, 0.0);
        let fillers = body_fillers(&pocket(20.0), shape(Dimension::Two));
        assert!(fillers.iter().all(|f| (f.center - centre).length() > 6.0));
        // One of 8R (drawn as a hole of about 5.6R square, smaller than the
        // disc) is filled, though a disc of the closing radius fits in it.
        let fillers = body_fillers(&pocket(8.0), shape(Dimension::Two));
        assert!(fillers.iter().any(|f| (f.center - centre).length() < 0.5));
        let off = ClosingShape {
            min_pocket: 0.0,
            ..shape(Dimension::Two)
        };
        let fillers = body_fillers(&pocket(8.0), off);
        assert!(fillers.iter().all(|f| (f.center - centre).length() > 1.5));
        // Two blocks 8R apart (a gap of 6R between their discs) get no bridge.
        let two: Vec<Vec3> = lattice(5, 5, 2.0)
            .into_iter()
            .chain(lattice(5, 5, 2.0).into_iter().map(|p| p + Vec3::X * 16.0))
            .collect();
        let fillers = body_fillers(&two, shape(Dimension::Two));
        assert!(
            fillers
                .iter()
                .all(|f| f.center.x < 10.0 || f.center.x > 14.0)
        );
    }

    #[test]
    fn a_long_slit_the_closing_would_bridge_stays_open() {
        // A block of 70R × 40R with a slit 44R long cut out of its middle,
        // the particles beside it W apart; D = 3.5R fills any gap narrower
        // than 2 (R + D) = 9R.
        // The rows y = 2k from `first` to `last` are cut: the particles
        // beside the slit lie 2 (last − first + 2) apart.
        let slit = |first: f32, last: f32| -> Vec<Vec3> {
            lattice(36, 21, 2.0)
                .into_iter()
                .filter(|p| !(p.x > 13.0 && p.x < 57.0 && p.y > first - 0.5 && p.y < last + 0.5))
                .collect()
        };
        let shape = ClosingShape {
            closing: 3.5,
            ..shape(Dimension::Two)
        };
        let on_axis = |fillers: &[BodyPoint], y: f32| {
            fillers
                .iter()
                .filter(|f| f.center.x > 20.0 && f.center.x < 50.0 && (f.center.y - y).abs() < 1.0)
                .count()
        };
        // 8R apart: its middle lies 4R from the particles (farther than
        // 3R, a pocket of the simulation over 2R × 40R, more than a disc of
        // 5R): no filler within 1R of it, though the closing holds it.
        let points = slit(18.0, 22.0);
        let fillers = body_fillers(&points, shape);
        assert_eq!(on_axis(&fillers, 20.0), 0);
        let nearest = |q: Vec3| {
            points
                .iter()
                .map(|p| (q - *p).length())
                .fold(f32::INFINITY, f32::min)
        };
        assert!(
            fillers
                .iter()
                .filter(|f| (13.0..57.0).contains(&f.center.x) && (f.center.y - 20.0).abs() < 4.0)
                .all(|f| nearest(f.center) < 2.5),
            "a filler lies in the pocket"
        );
        // Without the smallest pocket (no pockets kept but the closing's
        // own), the closing bridges it.
        let off = ClosingShape {
            min_pocket: 0.0,
            ..shape
        };
        assert!(on_axis(&body_fillers(&points, off), 20.0) > 10);
        // 6R apart its middle lies 3R from the particles: no pocket, filled.
        assert!(on_axis(&body_fillers(&slit(18.0, 20.0), shape), 19.0) > 10);
    }

    #[test]
    fn fillers_sit_on_a_world_lattice() {
        let a = lattice(6, 4, 6.0)
            .into_iter()
            .flat_map(|c| lattice(2, 2, 2.0).into_iter().map(move |p| c + p))
            .collect::<Vec<_>>();
        let mut b = a.clone();
        b.push(Vec3::new(-30.0, -30.0, 0.0));
        let fa = body_fillers(&a, shape(Dimension::Two));
        let fb = body_fillers(&b, shape(Dimension::Two));
        assert!(!fa.is_empty());
        assert_eq!(fa, fb);
    }

    #[test]
    fn pooling_keeps_the_weight_and_the_place_of_the_fillers() {
        // A full block of four nodes becomes one filler at its centre
        // weighing the four; blocks follow the world lattice.
        let at = |x: f32, y: f32, weight: f32| BodyPoint {
            center: Vec3::new(x, y, 0.0),
            weight,
        };
        let nodes = vec![
            at(0.0, 0.0, 1.0),
            at(0.5, 0.0, 1.0),
            at(0.0, 0.5, 1.0),
            at(0.5, 0.5, 1.0),
            at(1.0, 0.0, 0.5),
            at(-0.5, 0.0, 0.25),
        ];
        let pooled = pooled(nodes.clone(), 0.5);
        assert_eq!(pooled.len(), 3);
        let total: f32 = pooled.iter().map(|f| f.weight).sum();
        assert!((total - 4.75).abs() < 1e-6);
        let block = pooled.iter().find(|f| f.weight == 4.0).unwrap();
        assert!((block.center - Vec3::new(0.25, 0.25, 0.0)).length() < 1e-6);
        assert!(pooled.iter().any(|f| f.center == Vec3::new(-0.5, 0.0, 0.0)));
    }
}
