//! Uniform-grid neighbour search: particles are counting-sorted by cell,
//! and each query visits the 3×3(×3) cells around it. A dense cell table is
//! used when the particles' bounding box is compact; a hashed table (with
//! collision-safe deduplication of cells) otherwise, so a single far-flung
//! spray particle never blows up memory.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::Dimension;
use crate::parallel::{Execution, map_indices};
use crate::util::rounding::floor_i32;

enum CellTable {
    Dense { dims: IVec3 },
    Hashed { mask: usize },
}

/// Particles binned into cubic cells, for queries within a fixed radius.
pub struct UniformGrid {
    inv_cell: f32,
    origin: Vec3,
    table: CellTable,
    /// Cells visited on each side of a query's own cell.
    reach: i32,
    /// Particle indices in cell order.
    order: Vec<u32>,
    /// `cell_start[s]..cell_start[s+1]` is the range of `order` in slot `s`.
    cell_start: Vec<u32>,
    dimension: Dimension,
}

impl UniformGrid {
    /// A grid for queries within `radius`. Where the particles' bounding box
    /// is compact the cell table is dense, with cells of half the radius (a
    /// query then scans 5³ small cells, about 40% fewer candidates than 3³
    /// cells of the full radius); otherwise cells of the full radius are
    /// hashed, so memory stays proportional to the particle count.
    pub fn for_radius(positions: &[Vec3], radius: f32, dimension: Dimension) -> Self {
        assert!(
            radius > 0.0 && radius.is_finite(),
            "search radius must be positive"
        );
        let n = positions.len();
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        if n == 0 {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        if dimension == Dimension::Two {
            lo.z = 0.0;
            hi.z = 0.0;
        }
        let budget = (8 * n + 4096) as f64;
        let dense_dims = |cell: f32| -> Option<IVec3> {
            let extent = ((hi - lo) / cell).floor();
            let cells = (extent.x as f64 + 1.0) * (extent.y as f64 + 1.0) * (extent.z as f64 + 1.0);
            (cells <= budget).then(|| {
                IVec3::new(
                    extent.x as i32 + 1,
                    extent.y as i32 + 1,
                    extent.z as i32 + 1,
                )
            })
        };
        let (cell, reach, table) = if let Some(dims) = dense_dims(radius / 2.0) {
            (radius / 2.0, 2, CellTable::Dense { dims })
        } else if let Some(dims) = dense_dims(radius) {
            (radius, 1, CellTable::Dense { dims })
        } else {
            (
                radius,
                1,
                CellTable::Hashed {
                    mask: (2 * n).next_power_of_two().max(1024) - 1,
                },
            )
        };
        let mut grid = Self {
            inv_cell: 1.0 / cell,
            origin: lo,
            table,
            reach,
            order: Vec::new(),
            cell_start: Vec::new(),
            dimension,
        };
        let slots = match grid.table {
            CellTable::Dense { dims } => (dims.x * dims.y * dims.z) as usize,
            CellTable::Hashed { mask } => mask + 1,
        };
        let slot_of: Vec<u32> = positions
            .iter()
            .map(|p| grid.slot(grid.cell_of(*p)).expect("own cell exists") as u32)
            .collect();
        // Counting sort by slot; stable, so equal slots keep index order.
        let mut start = vec![0u32; slots + 1];
        for &s in &slot_of {
            start[s as usize + 1] += 1;
        }
        for s in 0..slots {
            start[s + 1] += start[s];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; n];
        for (i, &s) in slot_of.iter().enumerate() {
            order[fill[s as usize] as usize] = i as u32;
            fill[s as usize] += 1;
        }
        grid.order = order;
        grid.cell_start = start;
        grid
    }

    /// Particle indices in cell order (neighbours in space are near in it).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    #[inline]
    fn cell_of(&self, p: Vec3) -> IVec3 {
        let c = (p - self.origin) * self.inv_cell;
        let z = if self.dimension == Dimension::Two {
            0
        } else {
            floor_i32(c.z)
        };
        IVec3::new(floor_i32(c.x), floor_i32(c.y), z)
    }

    #[inline]
    fn slot(&self, c: IVec3) -> Option<usize> {
        match self.table {
            CellTable::Dense { dims } => {
                let outside = c.x < 0
                    || c.y < 0
                    || c.z < 0
                    || c.x >= dims.x
                    || c.y >= dims.y
                    || c.z >= dims.z;
                (!outside).then(|| ((c.z * dims.y + c.y) * dims.x + c.x) as usize)
            }
            CellTable::Hashed { mask } => {
                let h = (c.x as i64 as u64).wrapping_mul(73_856_093)
                    ^ (c.y as i64 as u64).wrapping_mul(19_349_663)
                    ^ (c.z as i64 as u64).wrapping_mul(83_492_791);
                Some((h as usize) & mask)
            }
        }
    }

    /// Calls `f` with the rank (position in [`order`](Self::order)) of every
    /// particle in the cells that can hold neighbours of `p`.
    #[inline]
    fn for_each_candidate_rank(&self, p: Vec3, mut f: impl FnMut(u32)) {
        let c = self.cell_of(p);
        let reach = self.reach;
        match self.table {
            CellTable::Dense { dims } => {
                // The cells x−reach..x+reach of a row are adjacent slots, so
                // each row is one range of ranks.
                let x_lo = (c.x - reach).max(0);
                let x_hi = (c.x + reach).min(dims.x - 1);
                if x_lo > x_hi {
                    return;
                }
                let (z_lo, z_hi) = if self.dimension == Dimension::Two {
                    (0, 0)
                } else {
                    ((c.z - reach).max(0), (c.z + reach).min(dims.z - 1))
                };
                for z in z_lo..=z_hi {
                    for y in (c.y - reach).max(0)..=(c.y + reach).min(dims.y - 1) {
                        let row = (z * dims.y + y) * dims.x;
                        let lo = self.cell_start[(row + x_lo) as usize];
                        let hi = self.cell_start[(row + x_hi) as usize + 1];
                        for r in lo..hi {
                            f(r);
                        }
                    }
                }
            }
            CellTable::Hashed { .. } => {
                let mut slots = [0usize; 27];
                let mut count = 0;
                let z_range = if self.dimension == Dimension::Two {
                    0..=0
                } else {
                    -1..=1
                };
                for dz in z_range {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let s = self
                                .slot(c + IVec3::new(dx, dy, dz))
                                .expect("hashed slots exist");
                            // Distinct cells can share a slot: visit each once.
                            if !slots[..count].contains(&s) {
                                slots[count] = s;
                                count += 1;
                            }
                        }
                    }
                }
                for &s in &slots[..count] {
                    for r in self.cell_start[s]..self.cell_start[s + 1] {
                        f(r);
                    }
                }
            }
        }
    }

    /// Calls `f` with every particle index in the cells around `p`; this
    /// includes every particle within the grid's radius of `p`.
    #[inline]
    pub fn for_each_candidate(&self, p: Vec3, mut f: impl FnMut(u32)) {
        self.for_each_candidate_rank(p, |r| f(self.order[r as usize]));
    }
}

/// Neighbour lists (compressed rows) of all particles within a radius,
/// stored in the grid's cell order for cache-friendly passes.
pub struct NeighbourLists {
    radius: f32,
    /// Original particle index of each rank.
    order: Vec<u32>,
    /// Rank of each original particle index.
    rank: Vec<u32>,
    /// `offsets[r]..offsets[r+1]` indexes `ranks` for the particle of rank r.
    offsets: Vec<u32>,
    /// Neighbour ranks (not including the particle itself).
    ranks: Vec<u32>,
    /// Distance of each neighbour pair, parallel to `ranks`.
    distances: Vec<f32>,
}

const CHUNK: usize = 2048;

impl NeighbourLists {
    /// All pairs closer than `radius` (strictly), excluding self-pairs.
    pub fn build(
        positions: &[Vec3],
        radius: f32,
        dimension: Dimension,
        execution: Execution,
    ) -> Self {
        let grid = UniformGrid::for_radius(positions, radius, dimension);
        let order = grid.order().to_vec();
        let n = positions.len();
        let mut rank = vec![0u32; n];
        for (r, &i) in order.iter().enumerate() {
            rank[i as usize] = r as u32;
        }
        let sorted: Vec<Vec3> = order.iter().map(|&i| positions[i as usize]).collect();
        let r2 = radius * radius;
        let chunks = n.div_ceil(CHUNK);
        let work = |c: usize| -> (Vec<u32>, Vec<u32>, Vec<f32>) {
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut list = Vec::with_capacity((hi - lo) * 32);
            let mut dist = Vec::with_capacity((hi - lo) * 32);
            for r in lo..hi {
                let p = sorted[r];
                let before = list.len();
                grid.for_each_candidate_rank(p, |s| {
                    let d2 = (sorted[s as usize] - p).length_squared();
                    if d2 < r2 && s as usize != r {
                        list.push(s);
                        dist.push(d2);
                    }
                });
                counts.push((list.len() - before) as u32);
            }
            dist.iter_mut().for_each(|d| *d = d.sqrt());
            (counts, list, dist)
        };
        let parts = map_indices(chunks, execution, work);
        let total: usize = parts.iter().map(|(_, l, _)| l.len()).sum();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut ranks = Vec::with_capacity(total);
        let mut distances = Vec::with_capacity(total);
        for (counts, list, dist) in parts {
            for c in counts {
                let last = *offsets.last().expect("offsets start with 0");
                offsets.push(last + c);
            }
            ranks.extend_from_slice(&list);
            distances.extend_from_slice(&dist);
        }
        Self {
            radius,
            order,
            rank,
            offsets,
            ranks,
            distances,
        }
    }

    pub fn radius(&self) -> f32 {
        self.radius
    }
    pub fn len(&self) -> usize {
        self.order.len()
    }
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }
    /// Total number of (directed) neighbour pairs.
    pub fn pair_count(&self) -> usize {
        self.ranks.len()
    }
    /// Number of neighbours of particle `i`.
    pub fn count(&self, i: usize) -> usize {
        let r = self.rank[i] as usize;
        (self.offsets[r + 1] - self.offsets[r]) as usize
    }
    /// Neighbours of particle `i` (original indices), in a fixed order.
    pub fn of(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let r = self.rank[i] as usize;
        self.ranks[self.offsets[r] as usize..self.offsets[r + 1] as usize]
            .iter()
            .map(|&s| self.order[s as usize] as usize)
    }

    // Rank-space access for the kinematics passes.
    pub(crate) fn order(&self) -> &[u32] {
        &self.order
    }
    /// Neighbour ranks of rank `r` with their distances.
    pub(crate) fn neighbour_ranks_and_distances(&self, r: usize) -> (&[u32], &[f32]) {
        let range = self.offsets[r] as usize..self.offsets[r + 1] as usize;
        (&self.ranks[range.clone()], &self.distances[range])
    }
}

/// Distance from every particle to its nearest other particle (`None` for
/// a particle alone within `max_radius`).
pub fn nearest_neighbour_distances(
    positions: &[Vec3],
    max_radius: f32,
    dimension: Dimension,
) -> Vec<Option<f32>> {
    let grid = UniformGrid::for_radius(positions, max_radius, dimension);
    positions
        .par_iter()
        .enumerate()
        .map(|(i, &p)| {
            let mut best = f32::INFINITY;
            grid.for_each_candidate(p, |j| {
                if j as usize != i {
                    let d = (positions[j as usize] - p).length_squared();
                    if d < best {
                        best = d;
                    }
                }
            });
            (best <= max_radius * max_radius).then(|| best.sqrt())
        })
        .collect()
}
