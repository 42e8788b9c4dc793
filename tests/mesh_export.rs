//! 3D meshes of the stylized surfaces (`kanagawa mesh`): closed, with the
//! renderer's water volume, outward normals, and files that independent
//! readers (Python meshio, usd-core) read back.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use common::scene3d::{R, Scene, slab};
use glam::Vec3;
use kanagawa::export::mesh::{
    FrameMeshes, Layer, MeshFormat, SurfaceMesh, UsdaStage, extract, frame_file, frame_meshes,
    write_mesh_file,
};
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::params::{Params, builtin_preset};
use kanagawa::pipeline::{VisualSource, frame_meshes_of};
use kanagawa::render::AirIndex;
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};
use kanagawa::state::ParticleState;

fn wave3d() -> Params {
    builtin_preset("wave-3d").unwrap().params(Dimension::Three)
}

/// A water block, a droplet flying beside it, foam on top, air at one end.
fn block_scene() -> Scene {
    let mut positions = slab(10, 6, 8);
    let n = positions.len();
    positions.push(Vec3::new(0.0, 0.12, 0.0));
    positions.push(Vec3::new(-0.03, 0.055, 0.02));
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    for i in 0..n {
        if positions[i].x > 0.07 {
            states[i] = ParticleState::Bubble;
            air[i] = 0.8;
        }
    }
    states[n + 1] = ParticleState::Foam;
    air[n + 1] = 0.5;
    Scene::still(&positions, &states, &air)
}

fn block_field(scene: &Scene, params: &Params) -> (FrameField, AirIndex) {
    let shapes = build_shapes(ShapeInput {
        frame: &scene.now,
        visual: &scene.visual,
        history: &scene.history,
        params,
        radius: R,
        dimension: Dimension::Three,
        view: None,
    });
    let field = FrameField::new(shapes, R, Dimension::Three);
    let air = AirIndex::new(&scene.now, &scene.visual, R, params);
    (field, air)
}

/// Every edge is shared by exactly two triangles, which run along it in
/// opposite directions (closed and consistently wound); no triangle
/// repeats a vertex.
fn assert_closed(mesh: &SurfaceMesh, what: &str) {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &mesh.triangles {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{what}: {t:?}"
        );
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &directed {
        assert_eq!(count, 1, "{what}: edge {a}→{b} is used {count} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "{what}: edge {a}–{b} has one triangle (open) or a flipped neighbour"
        );
    }
}

/// The share of vertices whose normal agrees with the area-weighted
/// normal of their triangles.
fn normals_agreeing(mesh: &SurfaceMesh) -> f64 {
    let mut faces = vec![Vec3::ZERO; mesh.positions.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            faces[i as usize] += n;
        }
    }
    let agree = mesh
        .normals
        .iter()
        .zip(&faces)
        .filter(|(n, f)| n.dot(**f) > 0.0)
        .count();
    agree as f64 / mesh.normals.len().max(1) as f64
}

fn check_frame(meshes: &FrameMeshes, field: &FrameField, what: &str) {
    let water = &meshes.water;
    assert!(!water.is_empty(), "{what}: no water surface");
    assert_closed(water, &format!("{what} water"));
    assert_closed(&meshes.foam, &format!("{what} foam"));
    for m in [water, &meshes.foam] {
        let n = m.positions.len();
        assert_eq!(
            (m.normals.len(), m.crest.len(), m.wall.len(), m.air.len()),
            (n, n, n, n)
        );
        assert!(m.normals.iter().all(|v| (v.length() - 1.0).abs() < 1e-3));
        assert!(
            m.crest
                .iter()
                .chain(&m.wall)
                .all(|v| (0.0..=1.0).contains(v))
        );
    }
    let agree = normals_agreeing(water);
    assert!(
        agree > 0.97,
        "{what}: {agree:.3} of the normals point outward"
    );
    let volume = water.volume();
    let reference = field.water_measure(0.2 * field.radius);
    let error = (volume / reference - 1.0).abs();
    eprintln!(
        "{what}: {} vertices, {} triangles, volume {volume:.4e} vs {reference:.4e} ({:.2}%), {:.1}% normals outward",
        water.positions.len(),
        water.triangles.len(),
        100.0 * error,
        100.0 * agree
    );
    assert!(error < 0.03, "{what}: volume off by {:.2}%", 100.0 * error);
}

#[test]
fn a_block_gives_closed_meshes_with_the_water_volume_and_outward_normals() {
    let params = wave3d();
    let scene = block_scene();
    let (field, air) = block_field(&scene, &params);
    let meshes = frame_meshes(&field, &air, &params);
    check_frame(&meshes, &field, "block");
    assert!(!meshes.foam.is_empty(), "the foam particle makes a surface");
    // The droplet apart from the block: more than one closed part, and
    // the mesh lies within the particles' reach.
    let (lo, hi) = meshes.water.bounds().unwrap();
    assert!(hi.y > 0.12 && hi.y < 0.12 + 2.0 * R, "top {hi}");
    assert!(lo.x > -0.09 - 2.0 * R && hi.x < 0.09 + 2.0 * R, "{lo} {hi}");
    // Bubble air on the right: wall bands or crests there, none at the far left.
    let marked = |m: &SurfaceMesh, right: bool| {
        m.positions
            .iter()
            .zip(m.crest.iter().zip(&m.wall))
            .filter(|(p, (c, w))| (p.x > 0.05) == right && (**c > 0.0 || **w > 0.0))
            .count()
    };
    assert!(marked(&meshes.water, true) > 0);
    assert_eq!(marked(&meshes.water, false), 0);
    assert!(meshes.water.air.iter().any(|&a| a > 0.1));
}

#[test]
fn finer_lattices_converge_to_the_same_volume() {
    let params = wave3d();
    let scene = block_scene();
    let (field, _) = block_field(&scene, &params);
    let coarse = extract(&field, Layer::Water, 0.5 * R);
    let fine = extract(&field, Layer::Water, 0.25 * R);
    assert_closed(&fine, "fine");
    assert!(fine.triangles.len() > 3 * coarse.triangles.len());
    let (a, b) = (coarse.volume(), fine.volume());
    assert!((a / b - 1.0).abs() < 0.02, "{a} vs {b}");
}

#[test]
fn an_empty_frame_gives_empty_meshes() {
    let params = wave3d();
    let scene = Scene::still(&[], &[], &[]);
    let (field, air) = block_field(&scene, &params);
    let meshes = frame_meshes(&field, &air, &params);
    assert!(meshes.water.is_empty() && meshes.foam.is_empty());
    assert_eq!(meshes.water.volume(), 0.0);
}

/// The interpreter for the reader script: `KANAGAWA_PYTHON`, else `python3`.
fn python() -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = std::env::var_os("KANAGAWA_PYTHON")
        .map(PathBuf::from)
        .into_iter()
        .chain([PathBuf::from("python3")])
        .collect();
    candidates.into_iter().find(|p| {
        Command::new(p)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

/// Runs the reader script on the files; `None` (after a note) without Python.
fn read_back(ply: &Path, obj: &Path, usda: &Path) -> Option<serde_json::Value> {
    let Some(python) = python() else {
        assert!(
            std::env::var_os("KANAGAWA_MESH_READERS").is_none(),
            "KANAGAWA_MESH_READERS is set but there is no Python"
        );
        eprintln!(
            "note: no Python (set KANAGAWA_PYTHON or install python3): skipping the independent readers"
        );
        return None;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mesh/read_meshes.py");
    let out = Command::new(&python)
        .arg(script)
        .args([ply, obj, usda])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{} failed: {}",
        python.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // .ci/run sets this once it has installed the readers: then every one
    // must be there and read the files.
    let required = std::env::var("KANAGAWA_MESH_READERS").is_ok_and(|v| v == "required");
    assert!(
        !required || value["missing"].as_array().unwrap().is_empty(),
        "KANAGAWA_MESH_READERS=required, but {} lacks {}",
        python.display(),
        value["missing"]
    );
    for missing in value["missing"].as_array().unwrap() {
        let module = missing.as_str().unwrap();
        let package = if module == "pxr" { "usd-core" } else { module };
        eprintln!(
            "note: {} has no `{module}` (pip install {package}){}: its files are not read back",
            python.display(),
            if common::ci() {
                "; the CI machine may have no pip access, so this is skipped there too"
            } else {
                ""
            }
        );
    }
    Some(value)
}

fn usda_stage(path: &Path, frames: &[(f64, &FrameMeshes)], fps: f32) {
    let mut stage = UsdaStage::create(path, fps, false).unwrap();
    for (t, m) in frames {
        stage.add_frame(*t, &m.water, &m.foam).unwrap();
    }
    stage.finish().unwrap();
}

#[test]
fn independent_readers_read_the_ply_obj_and_usd_files() {
    let params = wave3d();
    let scene = block_scene();
    let (field, air) = block_field(&scene, &params);
    let meshes = frame_meshes(&field, &air, &params);
    let dir = tempfile::tempdir().unwrap();
    let ply = frame_file(dir.path(), 1, Layer::Water, MeshFormat::Ply);
    let obj = frame_file(dir.path(), 1, Layer::Water, MeshFormat::Obj);
    let usda = dir.path().join("block.usda");
    write_mesh_file(&ply, &meshes.water, MeshFormat::Ply, "test", false).unwrap();
    write_mesh_file(&obj, &meshes.water, MeshFormat::Obj, "test", false).unwrap();
    // Never replaced without asking.
    let again = write_mesh_file(&ply, &meshes.water, MeshFormat::Ply, "test", false);
    assert!(again.unwrap_err().to_string().contains("already exists"));
    // A second frame with another topology (the block alone, no foam).
    let block_only = Scene::still(&slab(6, 4, 5), &[ParticleState::Droplet; 120], &[0.0; 120]);
    let (f2, a2) = block_field(&block_only, &params);
    let second = frame_meshes(&f2, &a2, &params);
    usda_stage(&usda, &[(1.0, &meshes), (2.0, &second)], 25.0);
    assert!(UsdaStage::create(&usda, 25.0, false).is_err());
    // No temporary files are left.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");

    let Some(found) = read_back(&ply, &obj, &usda) else {
        return;
    };
    let (nv, nt) = (meshes.water.positions.len(), meshes.water.triangles.len());
    for key in ["ply", "obj"] {
        if found.get(key).is_some() {
            assert_eq!(found[key]["points"], nv, "{key}: {found}");
            assert_eq!(found[key]["triangles"], nt, "{key}: {found}");
        }
    }
    if let Some(ply) = found.get("ply") {
        let data: Vec<&str> = ply["point_data"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        for name in ["air", "crest", "wall"] {
            assert!(data.contains(&name), "{data:?}");
        }
    }
    if let Some(usd) = found.get("usd") {
        assert_eq!(usd["start"], 1.0);
        assert_eq!(usd["end"], 2.0);
        assert_eq!(usd["fps"], 25.0);
        assert_eq!(usd["up"], "Y");
        assert_eq!(usd["meters"], 1.0);
        assert_eq!(usd["normals_interpolation"], "vertex");
        assert_eq!(usd["foam"], "Mesh");
        let frames = usd["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 2, "{usd}");
        for (f, m) in frames.iter().zip([&meshes, &second]) {
            let (v, t) = (m.water.positions.len(), m.water.triangles.len());
            assert_eq!(f["points"], v);
            assert_eq!(f["normals"], v);
            assert_eq!(f["crest"], v);
            assert_eq!(f["triangles"], t);
            assert_eq!(f["indices"], 3 * t);
            assert_eq!(f["max_index"], v - 1);
            assert_eq!(f["crest_interpolation"], "vertex");
        }
    }
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn dambreak3d_frame_meshes_are_closed_with_the_water_volume() {
    let data = require_data!();
    let input = data.join("splishsplash/dambreak3d");
    let sim = Arc::new(Simulation::open(&input, SimulationOptions::default()).unwrap());
    let params = wave3d();
    let index = sim
        .info()
        .frame_numbers
        .iter()
        .position(|&n| n == 20)
        .unwrap_or(sim.len() / 2);
    let never = AtomicBool::new(false);
    let visual = VisualSource::prepare(
        &sim,
        &params,
        &sim.info().air_emitters,
        None,
        index,
        kanagawa::state::DEFAULT_STATE_BUDGET,
        &never,
        |_, _| {},
    )
    .unwrap();
    let state = visual.get(&sim, index).unwrap();
    let start = Instant::now();
    let meshes = frame_meshes_of(&sim, index, &state, &params).unwrap();
    eprintln!(
        "dambreak3d frame {}: meshes in {:.2} s ({} + {} triangles)",
        sim.info().frame_numbers[index],
        start.elapsed().as_secs_f64(),
        meshes.water.triangles.len(),
        meshes.foam.triangles.len()
    );
    let field = kanagawa::pipeline::frame_field(&sim, index, &state, &params, None).unwrap();
    check_frame(&meshes, &field, "dambreak3d");
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn the_mesh_command_writes_a_usd_stage_and_refuses_2d_and_overwriting() {
    let data = require_data!();
    let exe = env!("CARGO_BIN_EXE_kanagawa");
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| Command::new(exe).arg("mesh").args(args).output().unwrap();
    let d3 = data.join("splishsplash/dambreak3d");
    let d3 = d3.to_str().unwrap();
    let out_dir = dir.path().join("plys");
    let out = out_dir.to_str().unwrap();
    let ok = run(&[d3, "--preset", "wave-3d", "--frames", "2..3", "--out", out]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let sim = Simulation::open(Path::new(d3), SimulationOptions::default()).unwrap();
    let numbers = &sim.info().frame_numbers;
    let first = numbers.iter().position(|&n| n == 2).unwrap();
    for layer in [Layer::Water, Layer::Foam] {
        assert!(frame_file(&out_dir, numbers[first], layer, MeshFormat::Ply).is_file());
    }
    let again = run(&[d3, "--preset", "wave-3d", "--frames", "2..3", "--out", out]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--overwrite"));
    let usda = dir.path().join("dam.usda");
    let usd = run(&[
        d3,
        "--preset",
        "wave-3d",
        "--frames",
        "2..3",
        "--format",
        "usd",
        "--out",
        usda.to_str().unwrap(),
    ]);
    assert!(
        usd.status.success(),
        "{}",
        String::from_utf8_lossy(&usd.stderr)
    );
    let text = std::fs::read_to_string(&usda).unwrap();
    assert!(text.starts_with("#usda 1.0"));
    assert!(text.contains("point3f[] points.timeSamples"));
    let d2 = data.join("splishsplash/dambreak2d");
    let flat = run(&[
        d2.to_str().unwrap(),
        "--preset",
        "wave-2d",
        "--out",
        dir.path().join("flat").to_str().unwrap(),
    ]);
    assert!(!flat.status.success());
    assert!(
        String::from_utf8_lossy(&flat.stderr).contains("3D simulations"),
        "{}",
        String::from_utf8_lossy(&flat.stderr)
    );
}
