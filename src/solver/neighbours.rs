//! The solver's own neighbourhood: a dense cell grid over the fixed
//! simulation box and compressed neighbour rows that carry the kernel value
//! and gradient of every pair.
//!
//! Why not [`crate::kinematics::NeighbourLists`]: that structure is built
//! for one frame at a time (any bounding box, a hashed fallback for
//! far-flung spray, distances only) and costs a fresh grid plus a rank
//! indirection per query. The solver rebuilds its neighbourhood every
//! sub-step (hundreds of times per exported frame), always inside a known
//! box, and its pressure iterations read every pair's ∇W ten to thirty
//! times per step. So here:
//! - the grid covers the domain (plus a margin for the boundary layers)
//!   once, with cells of h/2, so a query scans 5^d cells as 5^(d−1)
//!   contiguous runs;
//! - the fluid particles themselves are re-ordered by cell at each step
//!   (like SPlisHSPlasH's z-sort), so a cell's particles are one index
//!   range and neighbour data is close in memory;
//! - each pair stores W and ∇W once, so the solver's iterations never
//!   evaluate the kernel again.
//!
//! The benchmark (`cargo bench --bench solver`) prints both builds side by
//! side.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use crate::kinematics::kernel::CubicSpline;
use crate::parallel::Execution;
use crate::sequence::Dimension;

/// A dense grid of cubic cells over a fixed box.
#[derive(Debug, Clone)]
pub(crate) struct CellGrid {
    origin: Vec3,
    inv_cell: f32,
    dims: IVec3,
    two_d: bool,
}

/// Cells visited on each side of a query's own cell (cells are h/2).
const REACH: i32 = 2;

impl CellGrid {
    /// Cells of `cell` over `[lo, hi]`; positions outside are clamped to
    /// the border cells (they still find every neighbour within the box).
    pub(crate) fn new(lo: Vec3, hi: Vec3, cell: f32, dimension: Dimension) -> Self {
        let two_d = dimension == Dimension::Two;
        let extent = ((hi - lo) / cell).ceil().max(Vec3::ONE);
        let dims = IVec3::new(
            extent.x as i32 + 1,
            extent.y as i32 + 1,
            if two_d { 1 } else { extent.z as i32 + 1 },
        );
        Self {
            origin: lo,
            inv_cell: 1.0 / cell,
            dims,
            two_d,
        }
    }

    pub(crate) fn cell_count(&self) -> usize {
        (self.dims.x as usize) * (self.dims.y as usize) * (self.dims.z as usize)
    }

    #[inline]
    fn coords(&self, p: Vec3) -> IVec3 {
        let c = ((p - self.origin) * self.inv_cell).floor();
        let clamp = |v: f32, n: i32| (v.max(0.0) as i32).min(n - 1);
        IVec3::new(
            clamp(c.x, self.dims.x),
            clamp(c.y, self.dims.y),
            if self.two_d {
                0
            } else {
                clamp(c.z, self.dims.z)
            },
        )
    }

    #[inline]
    fn index(&self, c: IVec3) -> usize {
        ((c.z * self.dims.y + c.y) * self.dims.x + c.x) as usize
    }

    #[inline]
    pub(crate) fn cell_of(&self, p: Vec3) -> usize {
        self.index(self.coords(p))
    }

    /// Counting sort by cell (stable: equal cells keep index order).
    /// Returns the new order (new index → old index) and the cell starts:
    /// after re-ordering, cell `c` holds indices `start[c]..start[c+1]`.
    pub(crate) fn sort(&self, positions: &[Vec3], execution: Execution) -> (Vec<u32>, Vec<u32>) {
        let cells: Vec<u32> = match execution {
            Execution::Parallel => positions
                .par_iter()
                .with_min_len(4096)
                .map(|p| self.cell_of(*p) as u32)
                .collect(),
            Execution::Sequential => positions.iter().map(|p| self.cell_of(*p) as u32).collect(),
        };
        let mut start = vec![0u32; self.cell_count() + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for c in 0..self.cell_count() {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; positions.len()];
        for (i, &c) in cells.iter().enumerate() {
            let slot = &mut fill[c as usize];
            order[*slot as usize] = i as u32;
            *slot += 1;
        }
        (order, start)
    }

    /// Calls `f` with every index range of cell-sorted particles (cell
    /// starts `start`) that can hold neighbours of `p` within h.
    #[inline]
    pub(crate) fn for_each_run(&self, start: &[u32], p: Vec3, mut f: impl FnMut(usize, usize)) {
        let c = self.coords(p);
        let x_lo = (c.x - REACH).max(0);
        let x_hi = (c.x + REACH).min(self.dims.x - 1);
        let (z_lo, z_hi) = if self.two_d {
            (0, 0)
        } else {
            ((c.z - REACH).max(0), (c.z + REACH).min(self.dims.z - 1))
        };
        for z in z_lo..=z_hi {
            for y in (c.y - REACH).max(0)..=(c.y + REACH).min(self.dims.y - 1) {
                let row = self.index(IVec3::new(0, y, z));
                let lo = start[row + x_lo as usize] as usize;
                let hi = start[row + x_hi as usize + 1] as usize;
                if lo < hi {
                    f(lo, hi);
                }
            }
        }
    }
}

/// One neighbour of a particle: its index, W and ∇W (with respect to the
/// particle, for x_ij = x_i − x_j), both already multiplied by the
/// neighbour's volume for boundary pairs.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Pair {
    pub j: u32,
    pub w: f32,
    pub g: Vec3,
}

/// Neighbour rows: `pairs[offsets[i]..offsets[i+1]]` are particle i's.
#[derive(Debug, Default)]
pub(crate) struct PairLists {
    offsets: Vec<u32>,
    pairs: Vec<Pair>,
}

/// Particles per parallel chunk of the build (fixed, so the result does not
/// depend on the thread count).
const CHUNK: usize = 1024;

impl PairLists {
    #[inline]
    pub(crate) fn of(&self, i: usize) -> &[Pair] {
        &self.pairs[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    pub(crate) fn count(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }

    pub(crate) fn pair_count(&self) -> usize {
        self.pairs.len()
    }

    /// Pairs of every query particle with the cell-sorted `targets` closer
    /// than the kernel's support. `same` says the queries are the targets
    /// (then a particle is not its own neighbour). `volumes` scales W and
    /// ∇W per target (boundary particles).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn build(
        grid: &CellGrid,
        target_start: &[u32],
        targets: &[Vec3],
        queries: &[Vec3],
        same: bool,
        volumes: Option<&[f32]>,
        kernel: &CubicSpline,
        execution: Execution,
    ) -> Self {
        let h = kernel.support();
        let h2 = h * h;
        let n = queries.len();
        let work = |c: usize| -> (Vec<u32>, Vec<Pair>) {
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut pairs = Vec::with_capacity((hi - lo) * 24);
            for (i, &xi) in queries.iter().enumerate().take(hi).skip(lo) {
                let before = pairs.len();
                grid.for_each_run(target_start, xi, |a, b| {
                    for (j, &xj) in targets[a..b].iter().enumerate() {
                        let j = a + j;
                        let d = xi - xj;
                        let r2 = d.length_squared();
                        if r2 < h2 && !(same && j == i) {
                            let r = r2.sqrt();
                            let mut w = kernel.value(r);
                            let mut g = kernel.gradient(d, r);
                            if let Some(v) = volumes {
                                w *= v[j];
                                g *= v[j];
                            }
                            pairs.push(Pair { j: j as u32, w, g });
                        }
                    }
                });
                counts.push((pairs.len() - before) as u32);
            }
            (counts, pairs)
        };
        let chunks = n.div_ceil(CHUNK);
        let parts: Vec<(Vec<u32>, Vec<Pair>)> = match execution {
            Execution::Parallel => (0..chunks).into_par_iter().map(work).collect(),
            Execution::Sequential => (0..chunks).map(work).collect(),
        };
        let total: usize = parts.iter().map(|p| p.1.len()).sum();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut pairs = Vec::with_capacity(total);
        let mut acc = 0u32;
        for (counts, part) in parts {
            for c in counts {
                acc += c;
                offsets.push(acc);
            }
            pairs.extend_from_slice(&part);
        }
        Self { offsets, pairs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid finds exactly the pairs a brute-force search finds.
    #[test]
    fn pairs_match_brute_force() {
        let mut rng = crate::util::XorShift::new(3);
        for dimension in [Dimension::Two, Dimension::Three] {
            let pts: Vec<Vec3> = (0..600)
                .map(|_| {
                    let z = if dimension == Dimension::Two {
                        0.0
                    } else {
                        rng.range(0.0, 0.5)
                    };
                    Vec3::new(rng.range(0.0, 1.0), rng.range(0.0, 0.5), z)
                })
                .collect();
            let h = 0.08;
            let kernel = CubicSpline::new(h, dimension);
            let grid = CellGrid::new(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.5), h / 2.0, dimension);
            let (order, start) = grid.sort(&pts, Execution::Sequential);
            let sorted: Vec<Vec3> = order.iter().map(|&i| pts[i as usize]).collect();
            let lists = PairLists::build(
                &grid,
                &start,
                &sorted,
                &sorted,
                true,
                None,
                &kernel,
                Execution::Parallel,
            );
            for i in 0..sorted.len() {
                let mut found: Vec<u32> = lists.of(i).iter().map(|p| p.j).collect();
                found.sort();
                let expect: Vec<u32> = (0..sorted.len() as u32)
                    .filter(|&j| j as usize != i && (sorted[j as usize] - sorted[i]).length() < h)
                    .collect();
                assert_eq!(found, expect, "{dimension:?} particle {i}");
            }
        }
    }
}
