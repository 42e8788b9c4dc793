//! Helpers shared by the integration tests.
#![allow(dead_code)]

#[cfg(feature = "gui")]
pub mod editor;
pub mod images;
pub mod scene3d;
pub mod scenes;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use kanagawa::parallel::Execution;
use kanagawa::render::{
    CpuRenderer, FrameRenderer, RenderFailure, RenderOutput, RenderRequest, RgbaImage,
};
use kanagawa::scenes::{SceneSpec, simulate_to_dir};
use kanagawa::sequence::{Simulation, SimulationOptions};

/// The fields of frame `index` of `sim` with `preset`'s look: its visual
/// state computed from the first frame on, as a render does.
pub fn preset_field_at(
    sim: &std::sync::Arc<Simulation>,
    preset: &kanagawa::params::Preset,
    index: usize,
) -> (kanagawa::params::Params, kanagawa::fields::FrameField) {
    let params = preset.params(sim.dimension());
    let mut timeline = kanagawa::state::VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    timeline
        .compute_until(index, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let visual = timeline.get(index).unwrap();
    let field = kanagawa::pipeline::frame_field(sim, index, &visual, &params, None).unwrap();
    (params, field)
}

/// `spec` simulated by the built-in solver into a temporary folder (alive
/// as long as the returned guard), opened as a simulation.
pub fn simulated(spec: &SceneSpec) -> (tempfile::TempDir, Simulation) {
    let dir = tempfile::tempdir().unwrap();
    simulate_to_dir(
        spec,
        dir.path(),
        Execution::Parallel,
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let sim = Simulation::open(dir.path(), SimulationOptions::default()).unwrap();
    (dir, sim)
}

/// Runs the kanagawa binary with `args`; fails the test with its stderr
/// when it does not succeed.
pub fn kanagawa_ok(args: &[&str]) {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_kanagawa"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// Whether the tests run on the CI machine (`CI=true` or `CI=1`): there the
/// real data, the GPU adapter (lavapipe), ffmpeg and the other tools the
/// tests use must be present, and a missing one fails instead of skipping.
pub fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// Whether golden images are to be written again (`KANAGAWA_BLESS=1`; any
/// other value compares them).
pub fn bless() -> bool {
    std::env::var("KANAGAWA_BLESS").is_ok_and(|v| v == "1")
}

/// The names of the files in `dir`, sorted.
pub fn file_names(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// `../shared/data` beside the project, where the real SPlisHSPlasH output
/// lives. In CI it must exist; elsewhere the tests that need it are ignored
/// (`#[cfg_attr(no_shared_data, ignore = ...)]`, set by build.rs, which
/// names them in one line).
pub fn shared_data() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if dir.is_dir() {
        return Some(dir);
    }
    if ci() {
        panic!("CI=true but the real data is missing at {}", dir.display());
    }
    eprintln!(
        "note: {} is missing; skipping a test on real data",
        dir.display()
    );
    None
}

/// Like [`shared_data`] but returns from the test when the data is absent.
#[macro_export]
macro_rules! require_data {
    () => {
        match common::shared_data() {
            Some(dir) => dir,
            None => return,
        }
    };
}

/// A deterministic pseudo-random generator for test inputs (the crate's xorshift).
#[allow(unused_imports)]
pub use kanagawa::util::XorShift as Rng;

use glam::Vec3;
use kanagawa::formats::{Attribute, Format, RawFrame};

/// A raw frame of particles with ids and velocities.
pub fn raw_frame(positions: &[Vec3], velocities: &[Vec3], ids: &[i64]) -> RawFrame {
    RawFrame {
        format: Format::Bgeo,
        positions: positions.to_vec(),
        attributes: vec![
            Attribute::int("id", 1, ids.to_vec()),
            Attribute::float(
                "velocity",
                3,
                velocities.iter().flat_map(|v| v.to_array()).collect(),
            ),
        ],
    }
}

/// Particles on a square (2D) or cubic (3D) lattice of spacing 2r, with
/// the lower corner at `origin`.
pub fn lattice(origin: Vec3, nx: usize, ny: usize, nz: usize, r: f32) -> Vec<Vec3> {
    let mut out = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                out.push(origin + Vec3::new(i as f32, j as f32, k as f32) * 2.0 * r);
            }
        }
    }
    out
}

/// Frame `k` (at 25 fps) of a small 2D scene of particles of radius `r`:
/// a resting pool of `pool.0` × `pool.1` particles in the corner and a
/// block of `block`² particles from `block_origin` falling into it.
pub fn falling_block(
    k: usize,
    r: f32,
    pool: (usize, usize),
    block: usize,
    block_origin: Vec3,
) -> RawFrame {
    let resting = lattice(Vec3::new(r, r, 0.0), pool.0, pool.1, 1, r);
    let drop = lattice(block_origin, block, block, 1, r);
    let t = k as f32 / 25.0;
    let mut positions = resting.clone();
    let mut velocities = vec![Vec3::ZERO; resting.len()];
    for p in &drop {
        positions.push(*p + Vec3::new(0.8 * t, -4.9 * t * t, 0.0));
        velocities.push(Vec3::new(0.8, -9.81 * t, 0.0));
    }
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    raw_frame(&positions, &velocities, &ids)
}

/// Frames, width and height of a video by ffprobe; `None` when ffprobe is
/// missing (then CI=true fails the test).
pub fn ffprobe_frames(path: &std::path::Path) -> Option<(usize, u32, u32)> {
    let out = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(path)
        .output();
    let out = match out {
        Ok(o) => o,
        Err(_) => {
            assert!(!ci(), "CI=true but ffprobe is missing");
            return None;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<&str> = text.trim().split(',').collect();
    assert_eq!(
        fields.len(),
        3,
        "ffprobe said {text:?} ({})",
        String::from_utf8_lossy(&out.stderr)
    );
    Some((
        fields[2].parse().unwrap(),
        fields[0].parse().unwrap(),
        fields[1].parse().unwrap(),
    ))
}

/// Runs `f` on a pool of `threads` worker threads (the parallel paths'
/// twins are tested on 2 and 3, against the sequential one).
#[allow(dead_code)]
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

/// A frame of particles with ids 0, 1, ... in `dimension`.
pub fn frame_in(
    dimension: kanagawa::sequence::Dimension,
    positions: &[glam::Vec3],
    velocities: &[glam::Vec3],
    time: f32,
) -> kanagawa::sequence::ParticleFrame {
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    kanagawa::sequence::ParticleFrame::from_raw(
        &raw_frame(positions, velocities, &ids),
        0,
        time,
        dimension,
    )
    .unwrap()
}

/// The CPU's image of `request` (which is never cancelled).
pub fn cpu_image(request: &RenderRequest) -> RgbaImage {
    pixels(CpuRenderer.render(request))
}

/// The pixels a renderer drew and read back.
pub fn pixels(drawn: Result<RenderOutput, RenderFailure>) -> RgbaImage {
    drawn
        .expect("the renderer draws the frame")
        .into_pixels()
        .expect("the pixels are read back")
}

/// Every image in `chunk` is the same file, byte for byte, as the one of
/// its name in `whole`; returns how many were compared.
pub fn same_images(chunk: &std::path::Path, whole: &std::path::Path) -> usize {
    let mut compared = 0;
    for entry in std::fs::read_dir(chunk).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(whole.join(name)).unwrap(),
            "{name:?}"
        );
        compared += 1;
    }
    compared
}

/// A still 2D pool of 40 × 24 particles of radius `r` on a lattice of
/// spacing 2r, the same for every one of `frames` frames at `fps`; and the
/// height of its top row.
pub fn still_pool(frames: usize, r: f32, fps: f32) -> (std::sync::Arc<Simulation>, f32) {
    let positions = lattice(Vec3::new(r, r, 0.0), 40, 24, 1, r);
    let top = positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let velocities = vec![Vec3::ZERO; positions.len()];
    let ids: Vec<i64> = (0..positions.len() as i64).map(|i| 1000 + 7 * i).collect();
    let raw = raw_frame(&positions, &velocities, &ids);
    let frames = (0..frames).map(|k| (k as i64, raw.clone())).collect();
    let options = SimulationOptions {
        fps: Some(fps),
        radius: Some(r),
        dimension: Some(kanagawa::sequence::Dimension::Two),
        ..Default::default()
    };
    (
        std::sync::Arc::new(Simulation::from_frames("still pool", frames, options).unwrap()),
        top,
    )
}
