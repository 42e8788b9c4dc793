//! A uniform bin grid over a frame's primitives: every primitive is listed
//! in each cell its bounding box touches (droplet tails included), so a
//! query visits only the primitives that can reach it.

use glam::{IVec3, Vec3};

use super::shapes::FrameShapes;
use crate::sequence::Dimension;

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
        let mut boxes: Vec<(u32, Vec3, Vec3)> =
            Vec::with_capacity(shapes.droplets.len() + shapes.concave.len());
        let pack = |kind: Kind, i: usize| ((kind as u32) << KIND_SHIFT) | i as u32;
        // Droplets are listed by chunk, a droplet's chunks one after another.
        for (i, c) in shapes.chunks.iter().enumerate() {
            boxes.push((pack(Kind::Droplet, i), c.min, c.max));
        }
        let ball = |c: Vec3, r: f32| (c - Vec3::splat(r), c + Vec3::splat(r));
        for (i, d) in shapes.discs.iter().enumerate() {
            let (a, b) = ball(d.center, d.reach);
            boxes.push((pack(Kind::Disc, i), a, b));
        }
        for (i, (_, s)) in shapes.concave.iter().enumerate() {
            let (a, b) = ball(s.center, s.reach());
            boxes.push((pack(Kind::Concave, i), a, b));
        }
        for (i, (_, s)) in shapes.bubbles.iter().enumerate() {
            let (a, b) = ball(s.center(), s.reach());
            boxes.push((pack(Kind::Bubble, i), a, b));
        }
        for (i, (_, s)) in shapes.foam.iter().enumerate() {
            let (a, b) = ball(s.center, s.reach());
            boxes.push((pack(Kind::Foam, i), a, b));
        }
        for (i, (_, s)) in shapes.streak.iter().enumerate() {
            let (a, b) = ball(s.center, s.reach());
            boxes.push((pack(Kind::Streak, i), a, b));
        }
        // Body members last: a cell's members are the tail of its list
        // ([`body_entries`](Self::body_entries)).
        if let Some(kernel) = &shapes.body_kernel {
            for (i, p) in shapes.body.iter().enumerate() {
                let (a, b) = ball(p.center, kernel.reach());
                boxes.push((pack(Kind::Body, i), a, b));
            }
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for (_, a, b) in &boxes {
            lo = lo.min(*a);
            hi = hi.max(*b);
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
            cell *= 1.5;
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
        let ranges: Vec<(IVec3, IVec3)> =
            boxes.iter().map(|(_, a, b)| cell_range(*a, *b)).collect();
        let mut counts = vec![0u32; cell_count + 1];
        for (c0, c1) in &ranges {
            for z in c0.z..=c1.z {
                for y in c0.y..=c1.y {
                    let row = flat(IVec3::new(c0.x, y, z));
                    for c in &mut counts[row + 1..=row + 1 + (c1.x - c0.x) as usize] {
                        *c += 1;
                    }
                }
            }
        }
        for c in 0..cell_count {
            counts[c + 1] += counts[c];
        }
        let starts = counts.clone();
        let mut fill = counts;
        let mut entries = vec![0u32; starts[cell_count] as usize];
        // Boxes are grouped by kind (members last) and, within a kind, in id
        // order: so is every cell.
        for ((entry, _, _), (c0, c1)) in boxes.iter().zip(&ranges) {
            for z in c0.z..=c1.z {
                for y in c0.y..=c1.y {
                    let row = flat(IVec3::new(c0.x, y, z));
                    for c in row..=row + (c1.x - c0.x) as usize {
                        entries[fill[c] as usize] = *entry;
                        fill[c] += 1;
                    }
                }
            }
        }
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
