//! A mesh as Wavefront OBJ: `v`, `vn` and `f a//a b//b c//c` (the vertex
//! normals share the vertices' numbers). OBJ has no per-vertex attributes:
//! crest, wall and air are left out (they are in the PLY and USD exports).

use std::io::{self, Write};

use super::extract::SurfaceMesh;

pub fn write_obj(out: &mut impl Write, mesh: &SurfaceMesh, comment: &str) -> io::Result<()> {
    for line in comment.lines() {
        writeln!(out, "# {line}")?;
    }
    writeln!(
        out,
        "# {} vertices, {} triangles; crest/wall/air attributes: see the PLY or USD export",
        mesh.positions.len(),
        mesh.triangles.len()
    )?;
    for p in &mesh.positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for n in &mesh.normals {
        writeln!(out, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
    }
    Ok(())
}
