//! A mesh as binary little-endian PLY: per vertex x y z, nx ny nz and the
//! pattern's crest, wall, air (floats); faces as `list uchar int`.

use std::io::{self, Write};

use super::extract::SurfaceMesh;

/// Writes `mesh` (whose attributes are filled, or all empty: then they are
/// written as zeros) as binary PLY.
pub fn write_ply(out: &mut impl Write, mesh: &SurfaceMesh, comment: &str) -> io::Result<()> {
    let n = mesh.positions.len();
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    for line in comment.lines() {
        header.push_str(&format!("comment {line}\n"));
    }
    header.push_str(&format!("element vertex {n}\n"));
    for p in ["x", "y", "z", "nx", "ny", "nz", "crest", "wall", "air"] {
        header.push_str(&format!("property float {p}\n"));
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.triangles.len()
    ));
    out.write_all(header.as_bytes())?;
    let attribute = |values: &[f32], i: usize| values.get(i).copied().unwrap_or(0.0);
    let mut buf = Vec::with_capacity(36 * n.min(1 << 16));
    for i in 0..n {
        let (p, nv) = (mesh.positions[i], mesh.normals[i]);
        for v in [
            p.x,
            p.y,
            p.z,
            nv.x,
            nv.y,
            nv.z,
            attribute(&mesh.crest, i),
            attribute(&mesh.wall, i),
            attribute(&mesh.air, i),
        ] {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        if buf.len() >= 1 << 20 {
            out.write_all(&buf)?;
            buf.clear();
        }
    }
    for t in &mesh.triangles {
        buf.push(3);
        for &i in t {
            buf.extend_from_slice(&(i as i32).to_le_bytes());
        }
        if buf.len() >= 1 << 20 {
            out.write_all(&buf)?;
            buf.clear();
        }
    }
    out.write_all(&buf)
}
