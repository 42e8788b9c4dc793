//! Uniform-grid neighbour search: particles are counting-sorted by cell,
//! and each query visits the 3×3(×3) cells around it. A dense cell table is
//! used when the particles' bounding box is compact; a hashed table (with
//! collision-safe deduplication of cells) otherwise, so a single far-flung
//! spray particle never blows up memory.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use crate::sequence::Dimension;

/// How per-particle work is run: on all cores, or on one (the reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Execution {
    #[default]
    Parallel,
    Sequential,
}

/// Maps a chunked per-particle computation in either execution mode; the
/// result is identical in both since each element is computed the same way.
pub(crate) fn map_indices<T: Send>(
    n: usize,
    execution: Execution,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
    match execution {
        Execution::Parallel => (0..n).into_par_iter().map(f).collect(),
        Execution::Sequential => (0..n).map(f).collect(),
    }
}

enum CellTable {
    Dense { dims: IVec3 },
    Hashed { mask: usize },
}

/// Particles binned into cubic cells of a given size.
pub struct UniformGrid {
    cell_size: f32,
    inv_cell: f32,
    origin: Vec3,
    table: CellTable,
    /// Particle indices in cell order.
    order: Vec<u32>,
    /// `cell_start[s]..cell_start[s+1]` is the range of `order` in slot `s`.
    cell_start: Vec<u32>,
    dimension: Dimension,
}

impl UniformGrid {
    pub fn build(positions: &[Vec3], cell_size: f32, dimension: Dimension) -> Self {
        assert!(
            cell_size > 0.0 && cell_size.is_finite(),
            "cell size must be positive"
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
        let inv_cell = 1.0 / cell_size;
        let extent = ((hi - lo) * inv_cell).floor();
        let cells = (extent.x as f64 + 1.0) * (extent.y as f64 + 1.0) * (extent.z as f64 + 1.0);
        let table = if cells <= (8 * n + 4096) as f64 {
            CellTable::Dense {
                dims: IVec3::new(
                    extent.x as i32 + 1,
                    extent.y as i32 + 1,
                    extent.z as i32 + 1,
                ),
            }
        } else {
            CellTable::Hashed {
                mask: (2 * n).next_power_of_two().max(1024) - 1,
            }
        };
        let mut grid = Self {
            cell_size,
            inv_cell,
            origin: lo,
            table,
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

    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// Particle indices in cell order (neighbours in space are near in it).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    #[inline]
    fn cell_of(&self, p: Vec3) -> IVec3 {
        let c = ((p - self.origin) * self.inv_cell).floor();
        let z = if self.dimension == Dimension::Two {
            0
        } else {
            c.z as i32
        };
        IVec3::new(c.x as i32, c.y as i32, z)
    }

    #[inline]
    fn slot(&self, c: IVec3) -> Option<usize> {
        match self.table {
            CellTable::Dense { dims } => {
                if c.x < 0 || c.y < 0 || c.z < 0 || c.x >= dims.x || c.y >= dims.y || c.z >= dims.z
                {
                    None
                } else {
                    Some(((c.z * dims.y + c.y) * dims.x + c.x) as usize)
                }
            }
            CellTable::Hashed { mask } => {
                let h = (c.x as i64 as u64).wrapping_mul(73_856_093)
                    ^ (c.y as i64 as u64).wrapping_mul(19_349_663)
                    ^ (c.z as i64 as u64).wrapping_mul(83_492_791);
                Some((h as usize) & mask)
            }
        }
    }

    /// The slots of the cells around `p` (each once).
    #[inline]
    fn neighbour_slots(&self, p: Vec3, out: &mut [usize; 27]) -> usize {
        let c = self.cell_of(p);
        let z_range = if self.dimension == Dimension::Two {
            0..=0
        } else {
            -1..=1
        };
        let mut count = 0;
        for dz in z_range {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(s) = self.slot(c + IVec3::new(dx, dy, dz)) {
                        if matches!(self.table, CellTable::Hashed { .. })
                            && out[..count].contains(&s)
                        {
                            continue;
                        }
                        out[count] = s;
                        count += 1;
                    }
                }
            }
        }
        count
    }

    /// Calls `f` with every particle index in the cells around `p`; with a
    /// cell size ≥ the search radius this includes all neighbours of `p`.
    #[inline]
    pub fn for_each_candidate(&self, p: Vec3, mut f: impl FnMut(u32)) {
        let mut slots = [0usize; 27];
        let count = self.neighbour_slots(p, &mut slots);
        for &s in &slots[..count] {
            for &j in &self.order[self.cell_start[s] as usize..self.cell_start[s + 1] as usize] {
                f(j);
            }
        }
    }

    /// Like [`for_each_candidate`](Self::for_each_candidate) but yields
    /// ranks, i.e. positions in [`order`](Self::order).
    #[inline]
    fn for_each_candidate_rank(&self, p: Vec3, mut f: impl FnMut(u32)) {
        let mut slots = [0usize; 27];
        let count = self.neighbour_slots(p, &mut slots);
        for &s in &slots[..count] {
            for r in self.cell_start[s]..self.cell_start[s + 1] {
                f(r);
            }
        }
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
        let grid = UniformGrid::build(positions, radius, dimension);
        let order = grid.order().to_vec();
        let n = positions.len();
        let mut rank = vec![0u32; n];
        for (r, &i) in order.iter().enumerate() {
            rank[i as usize] = r as u32;
        }
        let sorted: Vec<Vec3> = order.iter().map(|&i| positions[i as usize]).collect();
        let r2 = radius * radius;
        let chunks = n.div_ceil(CHUNK);
        let work = |c: usize| -> (Vec<u32>, Vec<u32>) {
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut list = Vec::with_capacity((hi - lo) * 32);
            for r in lo..hi {
                let p = sorted[r];
                let before = list.len();
                grid.for_each_candidate_rank(p, |s| {
                    if s as usize != r && (sorted[s as usize] - p).length_squared() < r2 {
                        list.push(s);
                    }
                });
                counts.push((list.len() - before) as u32);
            }
            (counts, list)
        };
        let parts = map_indices(chunks, execution, work);
        let total: usize = parts.iter().map(|(_, l)| l.len()).sum();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut ranks = Vec::with_capacity(total);
        for (counts, list) in parts {
            for c in counts {
                let last = *offsets.last().expect("offsets start with 0");
                offsets.push(last + c);
            }
            ranks.extend_from_slice(&list);
        }
        Self {
            radius,
            order,
            rank,
            offsets,
            ranks,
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
    pub(crate) fn neighbour_ranks(&self, r: usize) -> &[u32] {
        &self.ranks[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }
}

/// Distance from every particle to its nearest other particle (`None` for
/// a particle alone within `max_radius`).
pub fn nearest_neighbour_distances(
    positions: &[Vec3],
    max_radius: f32,
    dimension: Dimension,
) -> Vec<Option<f32>> {
    let grid = UniformGrid::build(positions, max_radius, dimension);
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
