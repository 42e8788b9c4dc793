//! `kanagawa mesh`: the stylized water and foam surfaces of a 3D
//! simulation's frames as triangle meshes (PLY or OBJ per frame, or one
//! USD stage), for Blender and other tools.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;

use super::stylize::StylizeArgs;
use super::{interrupt, progress};
use crate::export::mesh::{Layer, MeshFormat, UsdaStage, frame_file, write_mesh_file};
use crate::pipeline::frame_meshes_of;
use crate::sequence::Dimension;

#[derive(Args, Debug)]
pub struct MeshArgs {
    #[command(flatten)]
    pub stylize: StylizeArgs,
    /// PLY/OBJ: a folder for `frame_<number>.<ext>` (water) and `frame_<number>_foam.<ext>`; created if missing. USD: the `.usda` file, or a folder for `kanagawa.usda`.
    #[arg(long, value_name = "DIR|FILE.usda")]
    pub out: PathBuf,
    /// `ply` (binary, with crest/wall/air per vertex), `obj` (positions, normals, triangles) or `usd` (one time-sampled .usda stage with both surfaces and the attributes). Default: `usd` when `--out` ends in `.usda` or `.usd`, else `ply`.
    #[arg(long, value_name = "ply|obj|usd")]
    pub format: Option<MeshFormat>,
    /// Replace files that already exist.
    #[arg(long)]
    pub overwrite: bool,
}

/// The format of `--out`: the one given, else the one its extension names
/// (`.usda`/`.usd`: a USD stage), else PLY files in a folder. A per-frame
/// format asked for with a stage's file name is an error, not a folder
/// named like a file.
fn mesh_format(out: &std::path::Path, given: Option<MeshFormat>) -> anyhow::Result<MeshFormat> {
    let stage = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("usda") || e.eq_ignore_ascii_case("usd"));
    match given {
        Some(format) if stage && format != MeshFormat::Usd => bail!(
            "--out {} names a USD stage but --format is {}: drop --format, or give a folder for the {} files",
            out.display(),
            format.extension(),
            format.extension()
        ),
        Some(format) => Ok(format),
        None if stage => Ok(MeshFormat::Usd),
        None => Ok(MeshFormat::Ply),
    }
}

pub fn run(args: MeshArgs) -> anyhow::Result<()> {
    let format = mesh_format(&args.out, args.format)?;
    let job = args.stylize.open()?;
    if job.sim.dimension() != Dimension::Three {
        bail!(
            "{}: kanagawa mesh makes surfaces of 3D simulations; this one is 2D (render or export it as images instead, or pass --dimension 3d if it is a flat 3D scene)",
            args.stylize.input
        );
    }
    let numbers = job.sim.info().frame_numbers.clone();
    let indices = job.frames.indices();
    let usd_target = |out: &PathBuf| {
        if out.extension().is_some_and(|e| e == "usda" || e == "usd") {
            out.clone()
        } else {
            out.join("kanagawa.usda")
        }
    };
    // Refuse before any work when files would be replaced.
    let targets: Vec<PathBuf> = match format {
        MeshFormat::Usd => vec![usd_target(&args.out)],
        format => indices
            .iter()
            .flat_map(|&i| {
                [Layer::Water, Layer::Foam].map(|l| frame_file(&args.out, numbers[i], l, format))
            })
            .collect(),
    };
    if !args.overwrite {
        let existing: Vec<&PathBuf> = targets
            .iter()
            .filter(|p| p.symlink_metadata().is_ok())
            .collect();
        if let Some(first) = existing.first() {
            bail!(
                "{} already exists ({} file(s) would be replaced); pass --overwrite to replace them",
                first.display(),
                existing.len()
            );
        }
    }
    let folder = match format {
        MeshFormat::Usd => targets[0]
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf(),
        _ => args.out.clone(),
    };
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let params = job.params();
    let visual = job.visual_state()?;
    let mut stage = match format {
        MeshFormat::Usd => Some(UsdaStage::create(
            &targets[0],
            job.sim.fps(),
            args.overwrite,
        )?),
        _ => None,
    };
    let bar = progress::bar(indices.len(), "meshing");
    let (mut bytes, mut triangles) = (0u64, 0usize);
    interrupt::install();
    for (done, &i) in indices.iter().enumerate() {
        if interrupt::interrupted() {
            bar.finish_and_clear();
            // An unfinished stage removes its spool files when dropped;
            // per-frame files are each complete (written and renamed).
            drop(stage);
            match format {
                MeshFormat::Usd => bail!("cancelled: no stage written"),
                _ => bail!(
                    "cancelled after {done} of {} frame(s); the files written are complete",
                    indices.len()
                ),
            }
        }
        let state = visual.get(&job.sim, i)?;
        let meshes = frame_meshes_of(&job.sim, i, &state, &params)
            .with_context(|| format!("frame {}", numbers[i]))?;
        triangles += meshes.water.triangles.len() + meshes.foam.triangles.len();
        match &mut stage {
            Some(stage) => stage.add_frame(numbers[i] as f64, &meshes.water, &meshes.foam)?,
            None => {
                for (layer, mesh) in [(Layer::Water, &meshes.water), (Layer::Foam, &meshes.foam)] {
                    let path = frame_file(&args.out, numbers[i], layer, format);
                    let comment = format!(
                        "kanagawa {} surface of frame {} ({})",
                        layer.name(),
                        numbers[i],
                        job.preset.name
                    );
                    bytes += write_mesh_file(&path, mesh, format, &comment, args.overwrite)?;
                }
            }
        }
        bar.inc(1);
    }
    if let Some(stage) = stage {
        bytes = stage.finish()?;
    }
    bar.finish_and_clear();
    eprintln!(
        "wrote {} frame(s), {triangles} triangle(s), {:.1} MB to {}",
        indices.len(),
        bytes as f64 / 1e6,
        match format {
            MeshFormat::Usd => targets[0].display().to_string(),
            _ => args.out.display().to_string(),
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_format_follows_the_out_name_unless_given() {
        let usd = |p: &str, f| mesh_format(Path::new(p), f).unwrap();
        assert_eq!(usd("shot.usda", None), MeshFormat::Usd);
        assert_eq!(usd("shot.USD", None), MeshFormat::Usd);
        assert_eq!(usd("shot", None), MeshFormat::Ply);
        assert_eq!(usd("shot", Some(MeshFormat::Obj)), MeshFormat::Obj);
        assert_eq!(usd("meshes", Some(MeshFormat::Usd)), MeshFormat::Usd);
        let error = mesh_format(Path::new("shot.usda"), Some(MeshFormat::Ply)).unwrap_err();
        assert!(error.to_string().contains("shot.usda"), "{error}");
    }
}
