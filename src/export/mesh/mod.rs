//! The stylized water and foam surfaces of 3D frames as triangle meshes
//! for other tools (Blender): extraction ([`extract`], marching
//! tetrahedra on the field grid's lattice, closed, with outward normals),
//! the §5.3 pattern at the vertices ([`attributes`]), and the writers:
//! binary PLY and OBJ per frame, one time-sampled USD stage (.usda) for a
//! sequence.

pub mod attributes;
pub mod extract;
pub mod obj;
pub mod ply;
pub mod usda;

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub use attributes::fill_pattern;
pub use extract::{Layer, SurfaceMesh, extract};
pub use obj::write_obj;
pub use ply::write_ply;
pub use usda::UsdaStage;

use super::ExportError;
use super::target::TempFile;
use crate::fields::FrameField;
use crate::params::Params;
use crate::render::AirIndex;
use crate::render::pattern::Pattern;

/// A frame's two surfaces.
#[derive(Debug, Clone, Default)]
pub struct FrameMeshes {
    pub water: SurfaceMesh,
    pub foam: SurfaceMesh,
}

/// The water and foam surfaces of a 3D frame's fields on a lattice of
/// spacing `grid_spacing · R` (what the renderer samples), with the
/// pattern's attributes from the particles' air (`air`).
pub fn frame_meshes(field: &FrameField, air: &AirIndex, params: &Params) -> FrameMeshes {
    let spacing = params.grid_spacing * field.radius;
    let pattern = Pattern::new(params, field.radius);
    let mut water = extract(field, Layer::Water, spacing);
    let mut foam = extract(field, Layer::Foam, spacing);
    fill_pattern(&mut water, air, &pattern);
    fill_pattern(&mut foam, air, &pattern);
    FrameMeshes { water, foam }
}

/// How meshes are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MeshFormat {
    /// Binary little-endian PLY per frame, with the pattern's attributes.
    Ply,
    /// Wavefront OBJ per frame (positions, normals, triangles).
    Obj,
    /// One USD stage (.usda) with a time sample per frame.
    Usd,
}

impl MeshFormat {
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Ply => "ply",
            MeshFormat::Obj => "obj",
            MeshFormat::Usd => "usda",
        }
    }
}

/// The file of one frame's layer in a PLY/OBJ sequence:
/// `frame_0001.ply` (water), `frame_0001_foam.ply`.
pub fn frame_file(dir: &Path, number: i64, layer: Layer, format: MeshFormat) -> PathBuf {
    let suffix = match layer {
        Layer::Water => "",
        Layer::Foam => "_foam",
    };
    dir.join(format!("frame_{number:04}{suffix}.{}", format.extension()))
}

/// Writes one mesh to `path` through a temporary file (never replacing
/// an existing file unless `overwrite`); gives the size in bytes.
pub fn write_mesh_file(
    path: &Path,
    mesh: &SurfaceMesh,
    format: MeshFormat,
    comment: &str,
    overwrite: bool,
) -> Result<u64, ExportError> {
    let (temp, file) = TempFile::create(path)?;
    let mut out = BufWriter::new(file);
    let written = match format {
        MeshFormat::Ply => write_ply(&mut out, mesh, comment),
        MeshFormat::Obj => write_obj(&mut out, mesh, comment),
        MeshFormat::Usd => {
            return Err(ExportError::Invalid {
                path: path.to_path_buf(),
                reason: "a USD stage holds a whole sequence: use UsdaStage".into(),
            });
        }
    };
    let file = written
        .and_then(|()| out.flush())
        .and_then(|()| out.into_inner().map_err(|e| e.into_error()))
        .map_err(|e| ExportError::io(temp.path(), e))?;
    let bytes = file
        .metadata()
        .map_err(|e| ExportError::io(temp.path(), e))?
        .len();
    drop(file);
    temp.commit(overwrite)?;
    Ok(bytes)
}
