//! A frame sequence of meshes as one USD stage in the text format (.usda),
//! time-sampled, which Blender's USD importer reads as an animated mesh
//! (a Mesh Sequence Cache modifier on each mesh) without add-ons.
//!
//! The stage holds `/kanagawa/water` and `/kanagawa/foam`, two `Mesh`
//! prims. Their topology changes every frame, so every attribute is
//! time-sampled, `faceVertexCounts` and `faceVertexIndices` included:
//! `points`, `normals` (vertex interpolation), `extent`, and the primvars
//! `crest`, `wall`, `air` (float, vertex interpolation). The time code of a
//! frame is its number in the sequence's file names, and
//! `timeCodesPerSecond` is the sequence's frame rate; the stage is Y up in
//! metres (`upAxis`, `metersPerUnit`).
//!
//! USD writes an attribute's time samples together, so the frames' arrays
//! are spooled per attribute into hidden temporary files beside the target
//! while frames are added, and joined into the stage at the end (memory
//! stays at one frame's meshes).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::extract::{Layer, SurfaceMesh};
use crate::export::ExportError;
use crate::export::target::TempFile;

/// The time-sampled attributes of a mesh prim, in the order written.
const ATTRIBUTES: [(&str, &str, bool); 8] = [
    // (type, name, vertex-interpolated)
    ("float3[]", "extent", false),
    ("int[]", "faceVertexCounts", false),
    ("int[]", "faceVertexIndices", false),
    ("normal3f[]", "normals", true),
    ("point3f[]", "points", false),
    ("float[]", "primvars:air", true),
    ("float[]", "primvars:crest", true),
    ("float[]", "primvars:wall", true),
];

const LAYERS: [Layer; 2] = [Layer::Water, Layer::Foam];

struct Spool {
    temp: TempFile,
    out: BufWriter<File>,
}

/// A USD stage being written, frame after frame.
pub struct UsdaStage {
    target: PathBuf,
    overwrite: bool,
    fps: f32,
    /// Per layer and attribute (layer-major, [`ATTRIBUTES`] order).
    spools: Vec<Spool>,
    times: Vec<f64>,
}

impl UsdaStage {
    /// Starts a stage at `target` (not replaced unless `overwrite`).
    pub fn create(target: &Path, fps: f32, overwrite: bool) -> Result<Self, ExportError> {
        if !overwrite && target.symlink_metadata().is_ok() {
            return Err(ExportError::Exists {
                path: target.to_path_buf(),
                count: 1,
            });
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(ExportError::Invalid {
                path: target.to_path_buf(),
                reason: format!("the frame rate must be positive (got {fps})"),
            });
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "stage.usda".into());
        let mut spools = Vec::new();
        for layer in LAYERS {
            for (_, attr, _) in ATTRIBUTES {
                let spool_name = format!("{name}.{}.{}", layer.name(), attr.replace(':', "-"));
                let (temp, file) = TempFile::create(&target.with_file_name(spool_name))?;
                spools.push(Spool {
                    temp,
                    out: BufWriter::new(file),
                });
            }
        }
        Ok(Self {
            target: target.to_path_buf(),
            overwrite,
            fps,
            spools,
            times: Vec::new(),
        })
    }

    /// Adds the frame at time code `time` (increasing from frame to frame).
    pub fn add_frame(
        &mut self,
        time: f64,
        water: &SurfaceMesh,
        foam: &SurfaceMesh,
    ) -> Result<(), ExportError> {
        if self.times.last().is_some_and(|&t| t >= time) {
            return Err(ExportError::Invalid {
                path: self.target.clone(),
                reason: format!("time code {time} does not follow the previous frame's"),
            });
        }
        for (l, mesh) in [water, foam].into_iter().enumerate() {
            for (a, (_, attr, _)) in ATTRIBUTES.iter().enumerate() {
                let spool = &mut self.spools[l * ATTRIBUTES.len() + a];
                write_sample(&mut spool.out, time, attr, mesh)
                    .map_err(|e| ExportError::io(spool.temp.path(), e))?;
            }
        }
        self.times.push(time);
        Ok(())
    }

    /// Joins the spooled samples into the stage and moves it into place;
    /// gives its size in bytes.
    pub fn finish(self) -> Result<u64, ExportError> {
        let (start, end) = match (self.times.first(), self.times.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => {
                return Err(ExportError::Invalid {
                    path: self.target.clone(),
                    reason: "no frames to write".into(),
                });
            }
        };
        let (temp, file) = TempFile::create(&self.target)?;
        let io_err = |e: io::Error| ExportError::io(temp.path(), e);
        let mut out = BufWriter::new(file);
        let fps = self.fps;
        write!(
            out,
            "#usda 1.0\n(\n    defaultPrim = \"kanagawa\"\n    doc = \"Stylized water and foam surfaces written by kanagawa {}\"\n    endTimeCode = {end}\n    framesPerSecond = {fps}\n    metersPerUnit = 1\n    startTimeCode = {start}\n    timeCodesPerSecond = {fps}\n    upAxis = \"Y\"\n)\n\ndef Xform \"kanagawa\"\n{{\n",
            env!("CARGO_PKG_VERSION")
        )
        .map_err(io_err)?;
        let mut spools = self.spools.into_iter();
        for layer in LAYERS {
            write!(
                out,
                "    def Mesh \"{}\"\n    {{\n        uniform bool doubleSided = 0\n        uniform token orientation = \"rightHanded\"\n        uniform token subdivisionScheme = \"none\"\n",
                layer.name()
            )
            .map_err(io_err)?;
            for (ty, attr, vertex) in ATTRIBUTES {
                let mut spool = spools.next().expect("one spool per layer and attribute");
                spool
                    .out
                    .flush()
                    .map_err(|e| ExportError::io(spool.temp.path(), e))?;
                drop(spool.out);
                if vertex {
                    write!(
                        out,
                        "        {ty} {attr} (\n            interpolation = \"vertex\"\n        )\n"
                    )
                    .map_err(io_err)?;
                }
                writeln!(out, "        {ty} {attr}.timeSamples = {{").map_err(io_err)?;
                let mut samples = File::open(spool.temp.path())
                    .map_err(|e| ExportError::io(spool.temp.path(), e))?;
                io::copy(&mut samples, &mut out).map_err(io_err)?;
                writeln!(out, "        }}").map_err(io_err)?;
            }
            writeln!(out, "    }}").map_err(io_err)?;
        }
        writeln!(out, "}}").map_err(io_err)?;
        let file = out.into_inner().map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)?;
        let bytes = file.metadata().map_err(io_err)?.len();
        drop(file);
        temp.commit(self.overwrite)?;
        Ok(bytes)
    }
}

/// One time sample `time: [...]` of attribute `attr` of `mesh`.
fn write_sample(out: &mut impl Write, time: f64, attr: &str, mesh: &SurfaceMesh) -> io::Result<()> {
    write!(out, "            {time}: [")?;
    let mut first = true;
    let mut sep = |out: &mut dyn Write| -> io::Result<()> {
        if !first {
            out.write_all(b", ")?;
        }
        first = false;
        Ok(())
    };
    let triple = |out: &mut dyn Write, v: glam::Vec3| write!(out, "({}, {}, {})", v.x, v.y, v.z);
    match attr {
        "extent" => {
            let (lo, hi) = mesh.bounds().unwrap_or_default();
            sep(out)?;
            triple(out, lo)?;
            sep(out)?;
            triple(out, hi)?;
        }
        "faceVertexCounts" => {
            for _ in &mesh.triangles {
                sep(out)?;
                out.write_all(b"3")?;
            }
        }
        "faceVertexIndices" => {
            for &i in mesh.triangles.iter().flatten() {
                sep(out)?;
                write!(out, "{i}")?;
            }
        }
        "normals" | "points" => {
            let values = if attr == "points" {
                &mesh.positions
            } else {
                &mesh.normals
            };
            for &v in values {
                sep(out)?;
                triple(out, v)?;
            }
        }
        _ => {
            let values = match attr {
                "primvars:air" => &mesh.air,
                "primvars:crest" => &mesh.crest,
                _ => &mesh.wall,
            };
            for i in 0..mesh.positions.len() {
                sep(out)?;
                write!(out, "{}", values.get(i).copied().unwrap_or(0.0))?;
            }
        }
    }
    out.write_all(b"],\n")
}
