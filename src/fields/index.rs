//! A uniform bin grid over a frame's primitives: every primitive is listed
//! in each cell its bounding box touches (droplet tails included), so a
//! query visits only the primitives that can reach it.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::shapes::FrameShapes;
use crate::sequence::Dimension;
use crate::util::rounding::floor_i32;

/// Kind of a listed primitive (top 3 bits of an entry).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Kind {
    Droplet = 0,
    Concave = 1,
    Bubble = 2,
    Foam = 3,
    Streak = 4,
    /// A droplet without a tail.
    Disc = 5,
    /// A member of a water body (its smooth surface).
    Body = 6,
}

/// An entry is `kind << KIND_SHIFT | index` (the GPU renderer unpacks it too).
pub const KIND_SHIFT: u32 = 29;
/// The index bits of an entry.
pub const INDEX_MASK: u32 = (1 << KIND_SHIFT) - 1;

#[inline]
pub fn unpack(entry: u32) -> (Kind, usize) {
    let kind = match entry >> KIND_SHIFT {
        0 => Kind::Droplet,
        1 => Kind::Concave,
        2 => Kind::Bubble,
        3 => Kind::Foam,
        4 => Kind::Streak,
        5 => Kind::Disc,
        _ => Kind::Body,
    };
    (kind, (entry & INDEX_MASK) as usize)
}

/// A primitive to list: its entry and box, and for a primitive whose
/// reach is a ball (every kind but a droplet's tail chunk), the ball.
struct Listed {
    entry: u32,
    min: Vec3,
    max: Vec3,
    ball: Option<(Vec3, f32)>,
}

impl Listed {
    fn boxed(entry: u32, min: Vec3, max: Vec3) -> Self {
        Self {
            entry,
            min,
            max,
            ball: None,
        }
    }

    fn ball(entry: u32, center: Vec3, reach: f32) -> Self {
        Self {
            entry,
            min: center - Vec3::splat(reach),
            max: center + Vec3::splat(reach),
            ball: Some((center, reach)),
        }
    }
}

/// `data` cut into the consecutive `ranges` (which cover it in order).
fn split_by<T>(
    mut data: &mut [T],
    ranges: impl Iterator<Item = std::ops::Range<usize>>,
) -> Vec<&mut [T]> {
    let mut at = 0;
    ranges
        .map(|r| {
            debug_assert_eq!(r.start, at);
            let (head, tail) = std::mem::take(&mut data).split_at_mut(r.end - at);
            data = tail;
            at = r.end;
            head
        })
        .collect()
}

/// Which cells of a row of the index a primitive is listed in.
struct RowSpans {
    origin: Vec3,
    cell: f32,
    inv_cell: f32,
    planar: bool,
}

impl RowSpans {
    /// A cell is grown by this share of its size on every side before it
    /// is tested against a ball, so that a query that rounds into a cell
    /// it lies just outside of still finds every primitive reaching it.
    const SLACK: f32 = 1e-3;

    /// The cells `x0..=x1` of row (y, z), within `x` (the primitive's box),
    /// that the primitive is listed in: the whole box for a tail chunk and
    /// in 2D; for a ball in 3D, only the cells that it reaches — a body
    /// member's kernel (6 R over cells of 2 R) touches about half of the
    /// 343 cells of its box, a query in any other cell would find it out
    /// of reach, and on a 953K-particle frame the lists took 1.3 GB. (In 2D
    /// a member's box has 16 cells, 4 of them out of reach: deciding it per
    /// row cost the index more, 2.5 → 5.4 ms on a 16K frame, than the
    /// 2 ms it saved the render.) `None`: none on this row.
    #[inline]
    fn span(&self, listed: &Listed, x: (i32, i32), y: i32, z: i32) -> Option<(i32, i32)> {
        let Some((center, reach)) = listed.ball.filter(|_| !self.planar) else {
            return Some(x);
        };
        let slack = Self::SLACK * self.cell;
        // Squared distance from the centre to the row's band along y and z.
        let gap = |axis: usize, k: i32| {
            let lo = self.origin[axis] + k as f32 * self.cell - slack;
            let hi = lo + self.cell + 2.0 * slack;
            let c = center[axis];
            let d = (lo - c).max(c - hi).max(0.0);
            d * d
        };
        let dyz2 = gap(1, y) + gap(2, z);
        let r2 = reach * reach;
        if dyz2 > r2 {
            return None;
        }
        let half = (r2 - dyz2).sqrt() + slack;
        let from = floor_i32((center.x - half - self.origin.x) * self.inv_cell);
        let to = floor_i32((center.x + half - self.origin.x) * self.inv_cell);
        let (x0, x1) = (from.max(x.0), to.min(x.1));
        (x0 <= x1).then_some((x0, x1))
    }
}

pub struct ShapeIndex {
    origin: Vec3,
    inv_cell: f32,
    dims: IVec3,
    /// `starts[c]..starts[c+1]` indexes `entries` for cell c.
    starts: Vec<u32>,
    entries: Vec<u32>,
    pub min: Vec3,
    pub max: Vec3,
}

/// Most cells an index may have (the cell size grows to stay under it).
const MAX_CELLS: usize = 1 << 22;

impl ShapeIndex {
    /// Indexes `shapes` with cells of about `cell_size`.
    pub fn build(shapes: &FrameShapes, cell_size: f32, dimension: Dimension) -> Self {
        let mut boxes: Vec<Listed> =
            Vec::with_capacity(shapes.droplets.len() + shapes.concave.len());
        let pack = |kind: Kind, i: usize| ((kind as u32) << KIND_SHIFT) | i as u32;
        // Droplets are listed by chunk, a droplet's chunks one after another.
        for (i, c) in shapes.chunks.iter().enumerate() {
            boxes.push(Listed::boxed(pack(Kind::Droplet, i), c.min, c.max));
        }
        for (i, d) in shapes.discs.iter().enumerate() {
            boxes.push(Listed::ball(pack(Kind::Disc, i), d.center, d.reach));
        }
        for (i, (_, s)) in shapes.concave.iter().enumerate() {
            boxes.push(Listed::ball(pack(Kind::Concave, i), s.center, s.reach()));
        }
        for (i, (_, s)) in shapes.bubbles.iter().enumerate() {
            boxes.push(Listed::ball(pack(Kind::Bubble, i), s.center(), s.reach()));
        }
        for (i, (_, s)) in shapes.foam.iter().enumerate() {
            boxes.push(Listed::ball(pack(Kind::Foam, i), s.center, s.reach()));
        }
        for (i, (_, s)) in shapes.streak.iter().enumerate() {
            boxes.push(Listed::ball(pack(Kind::Streak, i), s.center, s.reach()));
        }
        // Body members last: a cell's members are the tail of its list
        // ([`body_entries`](Self::body_entries)).
        if let Some(kernel) = &shapes.body_kernel {
            for (i, p) in shapes.body.iter().enumerate() {
                boxes.push(Listed::ball(pack(Kind::Body, i), p.center, kernel.reach()));
            }
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for b in &boxes {
            lo = lo.min(b.min);
            hi = hi.max(b.max);
        }
        if boxes.is_empty() {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        if dimension == Dimension::Two {
            lo.z = 0.0;
            hi.z = 0.0;
        }
        let mut cell = cell_size.max(1e-9);
        let dims = loop {
            let d = ((hi - lo) / cell).floor().as_ivec3() + IVec3::ONE;
            if (d.x as usize)
                .saturating_mul(d.y as usize)
                .saturating_mul(d.z as usize)
                <= MAX_CELLS
            {
                break d;
            }
            // Doubled, not grown by less: the 3D ray cast's grid and the
            // body lattice divide a cell into whole intervals at their
            // spacings (R/2, and 2 R for the 6 R kernel), and a cell of
            // 3 R put the lattice at 1.5 R: stray contour lines on
            // ../shared's dam break with 1.9% of its pixels changed, where
            // cells of 4 R change 0.02%.
            cell *= 2.0;
        };
        let inv_cell = 1.0 / cell;
        let cell_range = |a: Vec3, b: Vec3| -> (IVec3, IVec3) {
            let mut c0 = ((a - lo) * inv_cell).floor().as_ivec3().max(IVec3::ZERO);
            let mut c1 = ((b - lo) * inv_cell)
                .floor()
                .as_ivec3()
                .min(dims - IVec3::ONE);
            if dimension == Dimension::Two {
                c0.z = 0;
                c1.z = 0;
            }
            (c0, c1)
        };
        let cell_count = (dims.x * dims.y * dims.z) as usize;
        let flat = |c: IVec3| ((c.z * dims.y + c.y) * dims.x + c.x) as usize;
        let ranges: Vec<(IVec3, IVec3)> = boxes.iter().map(|b| cell_range(b.min, b.max)).collect();
        let rows = RowSpans {
            origin: lo,
            cell,
            inv_cell,
            planar: dimension == Dimension::Two,
        };
        // Built in slabs of whole layers along the slowest axis (z in 3D,
        // y in 2D), in parallel: a slab's cells are one run of the flat
        // order, so its counts and then its entries are a slice of their
        // own, and each slab visits the boxes in order (by kind, members
        // last, and by id within a kind: so is every cell).
        let layers = if dimension == Dimension::Two {
            dims.y
        } else {
            dims.z
        };
        let layer_len = cell_count / layers as usize;
        let slabs = (rayon::current_num_threads() * 4).clamp(1, layers as usize);
        let bounds: Vec<i32> = (0..=slabs)
            .map(|k| (k * layers as usize / slabs) as i32)
            .collect();
        // Per slab, the rows (y, z) of a box within it and their spans.
        let visit = |from: i32, to: i32, each: &mut dyn FnMut(usize, &Listed, i32, i32)| {
            for (b, (c0, c1)) in boxes.iter().zip(&ranges) {
                let (slow0, slow1) = if dimension == Dimension::Two {
                    (c0.y, c1.y)
                } else {
                    (c0.z, c1.z)
                };
                if slow1 < from || slow0 >= to {
                    continue;
                }
                for z in c0.z..=c1.z {
                    for y in c0.y..=c1.y {
                        let slow = if dimension == Dimension::Two { y } else { z };
                        if slow < from || slow >= to {
                            continue;
                        }
                        if let Some((x0, x1)) = rows.span(b, (c0.x, c1.x), y, z) {
                            each(flat(IVec3::new(0, y, z)), b, x0, x1);
                        }
                    }
                }
            }
        };
        let slab_cells =
            |k: usize| bounds[k] as usize * layer_len..bounds[k + 1] as usize * layer_len;
        let mut counts = vec![0u32; cell_count];
        split_by(&mut counts, (0..slabs).map(slab_cells))
            .into_par_iter()
            .enumerate()
            .for_each(|(k, local)| {
                let base = slab_cells(k).start;
                visit(bounds[k], bounds[k + 1], &mut |row, _, x0, x1| {
                    let at = row - base;
                    for c in &mut local[at + x0 as usize..=at + x1 as usize] {
                        *c += 1;
                    }
                });
            });
        let mut starts = Vec::with_capacity(cell_count + 1);
        let mut total = 0u32;
        starts.push(0);
        for c in counts {
            total += c;
            starts.push(total);
        }
        let mut entries = vec![0u32; total as usize];
        let entry_ranges = (0..slabs).map(|k| {
            let cells = slab_cells(k);
            starts[cells.start] as usize..starts[cells.end] as usize
        });
        split_by(&mut entries, entry_ranges)
            .into_par_iter()
            .enumerate()
            .for_each(|(k, local)| {
                let cells = slab_cells(k);
                let first = starts[cells.start] as usize;
                let mut fill: Vec<u32> = starts[cells.clone()]
                    .iter()
                    .map(|&s| s - first as u32)
                    .collect();
                visit(bounds[k], bounds[k + 1], &mut |row, b, x0, x1| {
                    let at = row - cells.start;
                    for f in &mut fill[at + x0 as usize..=at + x1 as usize] {
                        local[*f as usize] = b.entry;
                        *f += 1;
                    }
                });
            });
        Self {
            origin: lo,
            inv_cell,
            dims,
            starts,
            entries,
            min: lo,
            max: hi,
        }
    }

    /// The primitives that may reach `q`.
    #[inline]
    pub fn at(&self, q: Vec3) -> &[u32] {
        let c = (q - self.origin) * self.inv_cell;
        // Truncation is floor for the non-negative values inside the grid.
        if c.x < 0.0 || c.y < 0.0 || (self.dims.z > 1 && c.z < 0.0) {
            return &[];
        }
        let (x, y, z) = (
            c.x as i32,
            c.y as i32,
            if self.dims.z == 1 { 0 } else { c.z as i32 },
        );
        if x >= self.dims.x || y >= self.dims.y || z >= self.dims.z {
            return &[];
        }
        let cell = ((z * self.dims.y + y) * self.dims.x + x) as usize;
        &self.entries[self.starts[cell] as usize..self.starts[cell + 1] as usize]
    }

    /// Every cell's list of entries, in cell order
    /// c = (z · dims.y + y) · dims.x + x.
    pub fn cell_lists(&self) -> impl Iterator<Item = &[u32]> {
        self.starts
            .windows(2)
            .map(|w| &self.entries[w[0] as usize..w[1] as usize])
    }

    /// The body members listed in a cell's entries (they come last).
    #[inline]
    pub fn body_entries(entries: &[u32]) -> &[u32] {
        let first = entries.partition_point(|&e| unpack(e).0 != Kind::Body);
        &entries[first..]
    }

    /// Cells per axis.
    pub fn dims(&self) -> IVec3 {
        self.dims
    }

    /// Lower corner of cell (0, 0, 0).
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The primitives listed in cell `c` (which must be inside the grid).
    #[inline]
    pub fn cell(&self, c: IVec3) -> &[u32] {
        let cell = ((c.z * self.dims.y + c.y) * self.dims.x + c.x) as usize;
        &self.entries[self.starts[cell] as usize..self.starts[cell + 1] as usize]
    }

    /// 1 / cell size, exactly as [`at`](Self::at) uses it.
    pub fn inv_cell(&self) -> f32 {
        self.inv_cell
    }

    /// Cell starts: `starts()[c]..starts()[c + 1]` indexes
    /// [`entries`](Self::entries) for cell c = (z · dims.y + y) · dims.x + x
    /// (one more start than cells). For uploading the index to the GPU.
    pub fn starts(&self) -> &[u32] {
        &self.starts
    }

    /// Every cell's packed entries (see [`unpack`]), cell after cell.
    pub fn entries(&self) -> &[u32] {
        &self.entries
    }

    /// Cell size actually used.
    pub fn cell_size(&self) -> f32 {
        1.0 / self.inv_cell
    }

    /// Lower corners of every cell that lists a primitive of one of `kinds`.
    pub fn occupied_cells(&self, kinds: &[Kind]) -> Vec<Vec3> {
        let mut out = Vec::new();
        let size = self.cell_size();
        for z in 0..self.dims.z {
            for y in 0..self.dims.y {
                for x in 0..self.dims.x {
                    let cell = ((z * self.dims.y + y) * self.dims.x + x) as usize;
                    let list =
                        &self.entries[self.starts[cell] as usize..self.starts[cell + 1] as usize];
                    if list.iter().any(|&e| kinds.contains(&unpack(e).0)) {
                        out.push(self.origin + Vec3::new(x as f32, y as f32, z as f32) * size);
                    }
                }
            }
        }
        out
    }

    /// (entries, cells, most entries in one cell), for tuning.
    pub fn occupancy(&self) -> (usize, usize, usize) {
        let most = self
            .starts
            .windows(2)
            .map(|w| (w[1] - w[0]) as usize)
            .max()
            .unwrap_or(0);
        (self.entries.len(), self.starts.len() - 1, most)
    }

    pub fn is_planar(&self) -> bool {
        self.dims.z == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::body::{BodyKernel, BodyPoint};

    /// Body members scattered in a box, 3D, with the shipped kernel's
    /// support (6 R over cells of 2 R).
    fn members(count: usize) -> FrameShapes {
        let mut rng = crate::util::XorShift::new(9);
        FrameShapes {
            body: (0..count)
                .map(|_| BodyPoint {
                    center: Vec3::new(
                        rng.range(0.0, 20.0),
                        rng.range(0.0, 12.0),
                        rng.range(0.0, 9.0),
                    ),
                    weight: 1.0,
                })
                .collect(),
            body_kernel: Some(BodyKernel {
                support: 6.0,
                radius: 1.0,
                sheet_bridge: 0.0,
            }),
            ..FrameShapes::default()
        }
    }

    #[test]
    fn a_query_finds_every_member_that_reaches_it_in_list_order() {
        let shapes = members(300);
        let index = ShapeIndex::build(&shapes, 2.0, Dimension::Three);
        let mut rng = crate::util::XorShift::new(4);
        // Queries anywhere, and on cell faces, where a query rounds into
        // either cell.
        let queries = (0..3000).map(|k| {
            let q = Vec3::new(
                rng.range(-7.0, 27.0),
                rng.range(-7.0, 19.0),
                rng.range(-7.0, 16.0),
            );
            if k % 3 == 0 {
                index.origin() + ((q - index.origin()) / 2.0).round() * 2.0
            } else {
                q
            }
        });
        for q in queries {
            let listed: Vec<usize> = index.at(q).iter().map(|&e| unpack(e).1).collect();
            let reaching: Vec<usize> = (0..shapes.body.len())
                .filter(|&i| (shapes.body[i].center - q).length_squared() < 36.0)
                .collect();
            let found: Vec<usize> = listed
                .iter()
                .copied()
                .filter(|i| reaching.contains(i))
                .collect();
            assert_eq!(found, reaching, "{q}");
            assert!(listed.windows(2).all(|w| w[0] < w[1]), "{q}: id order");
        }
    }

    #[test]
    fn a_member_is_listed_only_in_the_cells_its_kernel_reaches() {
        // A member's box of ±6 over cells of 2 spans 7³ = 343 cells (8³
        // when it straddles a face); the ball reaches about half of them.
        let shapes = members(1);
        let index = ShapeIndex::build(&shapes, 2.0, Dimension::Three);
        let listed = index.cell_lists().filter(|l| !l.is_empty()).count();
        assert!((150..=260).contains(&listed), "{listed} cells");
    }
}
