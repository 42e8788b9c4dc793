//! The iso-surface {φ = ISO} of one layer of a 3D frame as a closed
//! triangle mesh: marching tetrahedra on a sparse lattice.
//!
//! The lattice is the one the field grid samples (spacing about
//! `grid_spacing · R`, a whole number of intervals per index cell, one
//! global lattice so neighbouring cells share their faces' samples), over
//! the index cells that list a primitive of the layer, grown by one cell on
//! every side. Every layer is exactly zero in the cells that list none of
//! its primitives, so each sign change lies inside the grown set and the
//! surface is closed.
//!
//! Each lattice cube is cut into the six tetrahedra around its main
//! diagonal (the Kuhn subdivision; every cube is cut alike, so the faces
//! shared by neighbouring cubes are cut alike). In a tetrahedron the
//! linear interpolant's iso-surface is one triangle (one corner on the
//! other side from three) or one quad (two and two), with its vertices on
//! the edges that change side. Vertices are keyed by their global lattice
//! edge, so the triangles of neighbouring tetrahedra share them: every edge
//! of the mesh is shared by exactly two triangles. Triangles are wound so
//! that their normal points from the inside corners to the outside ones
//! (outward, where the field falls).

use std::collections::HashMap;

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use crate::fields::{FrameField, ISO, Kind};
use crate::render::body_lattice::BodyLattice;
use crate::render::grid3d::{BODY_LATTICE_SPACING, intervals_per_cell};

/// Which layer a mesh is the surface of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layer {
    Water,
    Foam,
}

impl Layer {
    pub fn name(self) -> &'static str {
        match self {
            Layer::Water => "water",
            Layer::Foam => "foam",
        }
    }

    /// The primitives whose cells may hold the layer's surface (concave
    /// fields alone stay below the iso-value).
    fn kinds(self) -> &'static [Kind] {
        match self {
            Layer::Water => &[Kind::Droplet, Kind::Disc, Kind::Body],
            Layer::Foam => &[Kind::Foam],
        }
    }
}

/// A triangle mesh with per-vertex normals and pattern attributes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    pub positions: Vec<Vec3>,
    /// Outward unit normals: −∇φ normalized, at the vertex.
    pub normals: Vec<Vec3>,
    /// Counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Crest weight (0 off crests): the crest colour's weight of §5.3.
    pub crest: Vec<f32>,
    /// Wall intensity I_air of Eq. 16 (0 off walls).
    pub wall: Vec<f32>,
    /// V_air,h, the kernel-weighted air around the vertex.
    pub air: Vec<f32>,
}

impl SurfaceMesh {
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The enclosed volume by the divergence theorem: Σ a·(b×c)/6.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// The box around the vertices (`None` when there are none).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))),
        )
    }
}

/// A lattice edge: its lower end and the offset (bits x, y, z) to its
/// upper end.
type EdgeKey = (IVec3, u8);

/// The six tetrahedra of a cube around its diagonal from corner 0 to
/// corner 7 (corner bits: x = 1, y = 2, z = 4): one per order in which
/// the path 0 → 7 takes the axes.
const TETRAHEDRA: [[u8; 4]; 6] = {
    let orders = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut out = [[0u8; 4]; 6];
    let mut t = 0;
    while t < 6 {
        let [a, b, _] = orders[t];
        out[t] = [0, 1 << a, (1 << a) | (1 << b), 7];
        t += 1;
    }
    out
};

fn corner_offset(code: u8) -> IVec3 {
    IVec3::new(
        (code & 1) as i32,
        ((code >> 1) & 1) as i32,
        ((code >> 2) & 1) as i32,
    )
}

/// One cell's piece of the mesh: its vertices (by lattice edge) and
/// triangles on them.
#[derive(Default)]
struct Piece {
    vertices: Vec<(EdgeKey, Vec3)>,
    triangles: Vec<[u32; 3]>,
}

/// The layer's values at lattice points, a function of the point alone (so
/// the cells sharing a point agree bit for bit).
struct Sampler<'a> {
    field: &'a FrameField,
    layer: Layer,
    body: Option<BodyLattice<'a>>,
    origin: Vec3,
    step: f32,
}

impl Sampler<'_> {
    fn point(&self, l: IVec3) -> Vec3 {
        self.origin + l.as_vec3() * self.step
    }

    fn value(&self, l: IVec3) -> f32 {
        let p = self.point(l);
        match self.layer {
            Layer::Water => match &self.body {
                // The body surface from its lattice, as the renderer's grid takes it.
                Some(body) => self.field.surface_values_with_body(p, body.value(p))[0],
                None => self.field.surface_values(p)[0],
            },
            // Foam does not depend on the body surface: skip its members.
            Layer::Foam => self.field.surface_values_with_body(p, 0.0)[1],
        }
    }
}

/// The surface of `layer` (geometry and normals; the pattern attributes
/// are left empty, see [`super::attributes`]) on a lattice of about
/// `spacing` (clamped to 1–16 intervals per index cell).
pub fn extract(field: &FrameField, layer: Layer, spacing: f32) -> SurfaceMesh {
    let index = &field.index;
    let cell = index.cell_size();
    let n = intervals_per_cell(cell, spacing) as i32;
    let step = cell / n as f32;
    let dims = index.dims();
    // Occupied cells, in a grid grown by one cell on every side.
    let padded = dims + IVec3::splat(2);
    let flat = |c: IVec3| ((c.z * padded.y + c.y) * padded.x + c.x) as usize;
    let kinds = layer.kinds();
    let mut occupied = vec![false; (padded.x * padded.y * padded.z) as usize];
    for (c, list) in index.cell_lists().enumerate() {
        let c = c as i32;
        let at = IVec3::new(c % dims.x, (c / dims.x) % dims.y, c / (dims.x * dims.y));
        if list
            .iter()
            .any(|&e| kinds.contains(&crate::fields::index::unpack(e).0))
        {
            occupied[flat(at + IVec3::ONE)] = true;
        }
    }
    // Grown by one cell (the cells next to an occupied one).
    let mut cells = Vec::new();
    for z in 0..padded.z {
        for y in 0..padded.y {
            for x in 0..padded.x {
                let c = IVec3::new(x, y, z);
                let near = (-1..=1).any(|dz| {
                    (-1..=1).any(|dy| {
                        (-1..=1).any(|dx| {
                            let d = c + IVec3::new(dx, dy, dz);
                            d.cmpge(IVec3::ZERO).all() && d.cmplt(padded).all() && occupied[flat(d)]
                        })
                    })
                });
                if near {
                    // Index cell coordinates (−1 for the row before the grid).
                    cells.push(c - IVec3::ONE);
                }
            }
        }
    }
    let body = match layer {
        Layer::Water => BodyLattice::new(field, BODY_LATTICE_SPACING * step),
        Layer::Foam => None,
    };
    let sampler = Sampler {
        field,
        layer,
        body,
        origin: index.origin(),
        step,
    };
    let pieces: Vec<Piece> = cells
        .par_iter()
        .map(|&c| march_cell(&sampler, c, n))
        .collect();
    // One vertex per lattice edge, in cell order.
    let mut ids: HashMap<EdgeKey, u32> = HashMap::new();
    let mut mesh = SurfaceMesh::default();
    for piece in pieces {
        let map: Vec<u32> = piece
            .vertices
            .iter()
            .map(|&(key, p)| {
                *ids.entry(key).or_insert_with(|| {
                    mesh.positions.push(p);
                    (mesh.positions.len() - 1) as u32
                })
            })
            .collect();
        mesh.triangles
            .extend(piece.triangles.iter().map(|t| t.map(|i| map[i as usize])));
    }
    mesh.normals = vertex_normals(field, layer, &mesh);
    mesh
}

/// The triangles of the n³ lattice cubes of index cell `c`.
fn march_cell(sampler: &Sampler, c: IVec3, n: i32) -> Piece {
    let m = (n + 1) as usize;
    let base = c * n;
    let mut values = Vec::with_capacity(m * m * m);
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                values.push(sampler.value(base + IVec3::new(i, j, k)));
            }
        }
    }
    let mut piece = Piece::default();
    let inside_count = values.iter().filter(|&&v| v >= ISO).count();
    if inside_count == 0 || inside_count == values.len() {
        return piece;
    }
    let at = |l: IVec3| values[((l.z as usize * m) + l.y as usize) * m + l.x as usize];
    let mut local: HashMap<EdgeKey, u32> = HashMap::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let cube = IVec3::new(i, j, k);
                let corners: [f32; 8] = std::array::from_fn(|d| at(cube + corner_offset(d as u8)));
                let inside = corners.iter().filter(|&&v| v >= ISO).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                for tet in TETRAHEDRA {
                    march_tetrahedron(sampler, base + cube, &tet, &corners, &mut local, &mut piece);
                }
            }
        }
    }
    piece
}

/// The piece of surface in one tetrahedron of the cube at lattice point
/// `cube` (its corner codes `tet`, the cube's corner values `corners`).
fn march_tetrahedron(
    sampler: &Sampler,
    cube: IVec3,
    tet: &[u8; 4],
    corners: &[f32; 8],
    local: &mut HashMap<EdgeKey, u32>,
    piece: &mut Piece,
) {
    let (mut ins, mut outs) = ([0u8; 4], [0u8; 4]);
    let (mut ni, mut no) = (0, 0);
    for &code in tet {
        if corners[code as usize] >= ISO {
            ins[ni] = code;
            ni += 1;
        } else {
            outs[no] = code;
            no += 1;
        }
    }
    if ni == 0 || no == 0 {
        return;
    }
    // From the inside corners to the outside ones: the outward side (in
    // whole lattice units, scaled by ni · no, so the test is exact).
    let sum = |codes: &[u8]| codes.iter().map(|&c| corner_offset(c)).sum::<IVec3>();
    let outward = sum(&outs[..no]) * ni as i32 - sum(&ins[..ni]) * no as i32;
    let mut vertex = |a: u8, b: u8| -> u32 {
        // The corners of a Kuhn tetrahedron are nested bit sets: the lower
        // end of an edge is the one with fewer bits.
        let (lo, hi) = if a & b == a { (a, b) } else { (b, a) };
        let key = (cube + corner_offset(lo), hi & !lo);
        *local.entry(key).or_insert_with(|| {
            let (va, vb) = (corners[lo as usize], corners[hi as usize]);
            let t = ((ISO - va) / (vb - va)).clamp(0.0, 1.0);
            let pa = sampler.point(key.0);
            let pb = sampler.point(cube + corner_offset(hi));
            piece.vertices.push((key, pa + (pb - pa) * t));
            (piece.vertices.len() - 1) as u32
        })
    };
    // The winding is decided on the piece through the edges' midpoints
    // (twice the offsets, exact integers): the same cyclic order faces
    // outward for any crossing points, and it never degenerates, whereas
    // the interpolated triangle can (a corner exactly at the iso-value).
    let midpoint = |(a, b): (u8, u8)| corner_offset(a) + corner_offset(b);
    let outward_first = |edges: [(u8, u8); 3]| {
        let [a, b, c] = edges.map(midpoint);
        (b - a).cross(c - a).dot(outward) > 0
    };
    match ni {
        1 | 3 => {
            // One corner alone on its side.
            let (lone, others) = if ni == 1 {
                (ins[0], &outs[..3])
            } else {
                (outs[0], &ins[..3])
            };
            let mut edges = [(lone, others[0]), (lone, others[1]), (lone, others[2])];
            if !outward_first(edges) {
                edges.swap(1, 2);
            }
            let t = edges.map(|(a, b)| vertex(a, b));
            piece.triangles.push(t);
        }
        _ => {
            // Two and two: the quad around the four crossing edges.
            let (i0, i1, o0, o1) = (ins[0], ins[1], outs[0], outs[1]);
            let mut edges = [(i0, o0), (i0, o1), (i1, o1), (i1, o0)];
            if !outward_first([edges[0], edges[1], edges[2]]) {
                edges.reverse();
            }
            let q = edges.map(|(a, b)| vertex(a, b));
            piece.triangles.push([q[0], q[1], q[2]]);
            piece.triangles.push([q[0], q[2], q[3]]);
        }
    }
}

/// −∇φ normalized at every vertex, from the exact gradient; where it
/// vanishes, the area-weighted normal of the vertex's triangles.
fn vertex_normals(field: &FrameField, layer: Layer, mesh: &SurfaceMesh) -> Vec<Vec3> {
    let mut normals: Vec<Vec3> = mesh
        .positions
        .par_iter()
        .map(|&p| {
            let layers = field.evaluate_surfaces(p);
            let g = match layer {
                Layer::Water => layers.water.gradient,
                Layer::Foam => layers.foam.gradient,
            };
            (-g).try_normalize().unwrap_or(Vec3::ZERO)
        })
        .collect();
    if normals.contains(&Vec3::ZERO) {
        let mut faces = vec![Vec3::ZERO; normals.len()];
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            for &i in t {
                faces[i as usize] += n;
            }
        }
        for (n, f) in normals.iter_mut().zip(faces) {
            if *n == Vec3::ZERO {
                *n = f.try_normalize().unwrap_or(Vec3::Y);
            }
        }
    }
    normals
}
