//! Cost against the particle count, as a user sees it: real SPlisHSPlasH
//! frames (../shared's cube3d15k, frames 1–3) tiled into sequences of about
//! 240K, 950K and 1.9M particles (ids offset per tile), each rendered by
//! `kanagawa render` at 1280×720 with wave-3d as one whole process, and,
//! where `pysplashsurf` is installed (beside `KANAGAWA_PYTHON` or on
//! PATH), meshed by splashsurf's command line with its usual settings
//! (`-r R -l 2.0 -c 0.5 -t 0.6`) as one whole process. Prints seconds a
//! frame and peak RSS (by `wait4`), per particle too, and the ratio to
//! splashsurf. The tiled frames are kept in `target/scale-bench/`.
//!
//! `cargo build --release && cargo bench --bench scale` (`-- --quick`: the
//! two smaller sizes only).
//!
//! `-- --farm`: the farm path at a million particles instead. Twelve frames
//! of cube3d15k tiled 4×4×4 (953K particles): the visual state once
//! (`kanagawa state`: time, peak RSS and the state file's bytes per frame
//! and per particle), then, where a Slurm cluster answers (`SLURM_CONF`, as
//! `farm/slurm/localhost.sh start` prints it), the frames rendered by a
//! Slurm job array in chunks of 4 (`farm/slurm/render.sh`) against one
//! whole `kanagawa render` of the same frames: equal byte for byte.

use std::path::{Path, PathBuf};

use glam::Vec3;
use kanagawa::formats::{self, AttributeData, RawFrame, bgeo};

#[path = "common/process.rs"]
mod process;
use process::{kanagawa, peak_rss};

/// The source frames and their tilings: (tiles along x, y, z).
const FRAMES: [u32; 3] = [1, 2, 3];
const TILINGS: [[u32; 3]; 3] = [[2, 2, 4], [4, 4, 4], [4, 4, 8]];

/// `frame` tiled `tiles` times along each axis, 10% apart, with ids
/// offset per tile.
fn tiled(frame: &RawFrame, tiles: [u32; 3]) -> RawFrame {
    let (lo, hi) = kanagawa::sequence::bounding_box(&frame.positions);
    let step = (hi - lo) * 1.1;
    let n = frame.len();
    let mut out = RawFrame {
        format: frame.format,
        positions: Vec::new(),
        attributes: frame
            .attributes
            .iter()
            .map(|a| formats::Attribute {
                name: a.name.clone(),
                components: a.components,
                data: match &a.data {
                    AttributeData::Float(_) => AttributeData::Float(Vec::new()),
                    AttributeData::Int(_) => AttributeData::Int(Vec::new()),
                },
            })
            .collect(),
    };
    let mut tile = 0i64;
    for i in 0..tiles[0] {
        for j in 0..tiles[1] {
            for k in 0..tiles[2] {
                let offset = step * Vec3::new(i as f32, j as f32, k as f32);
                out.positions
                    .extend(frame.positions.iter().map(|p| *p + offset));
                for (to, from) in out.attributes.iter_mut().zip(&frame.attributes) {
                    let id = from.name.eq_ignore_ascii_case("id");
                    match (&mut to.data, &from.data) {
                        (AttributeData::Float(to), AttributeData::Float(from)) => {
                            to.extend_from_slice(from)
                        }
                        (AttributeData::Int(to), AttributeData::Int(from)) if id => {
                            to.extend(from.iter().map(|k| k + tile * n as i64))
                        }
                        (AttributeData::Int(to), AttributeData::Int(from)) => {
                            to.extend_from_slice(from)
                        }
                        _ => unreachable!("the kinds were copied"),
                    }
                }
                tile += 1;
            }
        }
    }
    out
}

/// The tiled sequence of `tiles` in `root` (made once), with the source's
/// scene.json.
fn sequence(source: &Path, root: &Path, tiles: [u32; 3]) -> (PathBuf, usize) {
    tiled_sequence(source, root, tiles, &FRAMES, "")
}

/// Frames `frames` of `source` tiled `tiles` times in `root` (made once;
/// `suffix` ends the folder's name), with the source's scene.json.
fn tiled_sequence(
    source: &Path,
    root: &Path,
    tiles: [u32; 3],
    frames: &[u32],
    suffix: &str,
) -> (PathBuf, usize) {
    let dir = root.join(format!(
        "cube3d15k-{}x{}x{}{suffix}",
        tiles[0], tiles[1], tiles[2]
    ));
    let partio = dir.join("partio");
    let name = |k: u32| format!("ParticleData_Fluid_{k}.bgeo");
    let mut particles = 0;
    std::fs::create_dir_all(&partio).expect("the sequence folder");
    std::fs::copy(source.join("scene.json"), dir.join("scene.json")).expect("scene.json");
    for &k in frames {
        let path = partio.join(name(k));
        if path.exists() {
            particles = formats::read_file(&path).expect("tiled frame").len();
            continue;
        }
        let frame = formats::read_file(&source.join("partio").join(name(k))).expect("frame");
        let big = tiled(&frame, tiles);
        particles = big.len();
        let temp = path.with_extension("part");
        bgeo::write(std::fs::File::create(&temp).expect("create"), &big).expect("write");
        std::fs::rename(&temp, &path).expect("rename");
    }
    (partio, particles)
}

/// splashsurf's command: beside `KANAGAWA_PYTHON`, else on PATH.
fn splashsurf() -> Option<PathBuf> {
    let beside = std::env::var_os("KANAGAWA_PYTHON")
        .map(PathBuf::from)
        .and_then(|p| p.parent().map(|d| d.join("pysplashsurf")))
        .filter(|p| p.exists());
    beside.or_else(|| {
        std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|d| d.join("pysplashsurf"))
                .find(|p| p.exists())
        })
    })
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let source =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/splishsplash/cube3d15k");
    if !source.is_dir() {
        eprintln!("note: {} is missing: no rows", source.display());
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/scale-bench");
    let kanagawa = kanagawa();
    if std::env::args().any(|a| a == "--farm") {
        farm(&source, &root, &kanagawa);
        return;
    }
    let splashsurf = splashsurf();
    if splashsurf.is_none() {
        eprintln!("note: no pysplashsurf command: no splashsurf column");
    }
    let radius = 0.013; // cube3d15k's scene.json
    let frames = FRAMES.len() as f64;
    println!(
        "\n{:>10}  {:>14} {:>10} {:>10}  {:>16} {:>10}  {:>7}",
        "particles", "kanagawa s/fr", "peak MB", "KB/part", "splashsurf s/fr", "peak MB", "ratio"
    );
    println!("{}", "-".repeat(88));
    let tilings = if quick { &TILINGS[..2] } else { &TILINGS[..] };
    let mut peaks: Vec<(f64, f64, f64)> = Vec::new();
    for &tiles in tilings {
        let (dir, particles) = sequence(&source, &root, tiles);
        let out = root.join("frames");
        let mut render = std::process::Command::new(&kanagawa);
        render.arg("render").arg(&dir).args(["--preset", "wave-3d"]);
        render
            .args(["--size", "1280x720", "--overwrite", "--out"])
            .arg(&out)
            .stderr(std::process::Stdio::null());
        let Some((k_mb, k_time)) = peak_rss(render) else {
            continue;
        };
        let s = splashsurf.as_ref().and_then(|exe| {
            let mut mesh = std::process::Command::new(exe);
            mesh.arg("reconstruct")
                .arg(dir.join("ParticleData_Fluid_{}.bgeo"))
                .args(["-q", "-r", &radius.to_string(), "-l", "2.0", "-c", "0.5"])
                .args(["-t", "0.6", "--output-dir"])
                .arg(root.join("meshes"));
            mesh.stderr(std::process::Stdio::null());
            peak_rss(mesh)
        });
        let k_frame = k_time.as_secs_f64() / frames;
        peaks.push((particles as f64, k_mb, k_frame));
        let (s_frame, s_mb, ratio) = match s {
            Some((mb, t)) => {
                let per = t.as_secs_f64() / frames;
                (
                    format!("{per:.2}"),
                    format!("{mb:.0}"),
                    format!("{:.2}×", k_frame / per),
                )
            }
            None => ("-".into(), "-".into(), "-".into()),
        };
        println!(
            "{particles:>10}  {k_frame:>14.2} {k_mb:>10.0} {:>10.2}  {s_frame:>16} {s_mb:>10}  {ratio:>7}",
            k_mb * 1024.0 / particles as f64
        );
    }
    println!(
        "\n{} frames each, whole processes; 1280×720, wave-3d",
        FRAMES.len()
    );
    // Peak memory and time as a fixed part plus a part per particle (a
    // least-squares line through the rows): the cost should grow linearly.
    if peaks.len() >= 2 {
        let line = |f: fn(&(f64, f64, f64)) -> f64| {
            let m = peaks.len() as f64;
            let (sx, sy) = peaks
                .iter()
                .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + f(p)));
            let (mx, my) = (sx / m, sy / m);
            let (sxy, sxx) = peaks.iter().fold((0.0, 0.0), |(a, b), p| {
                (a + (p.0 - mx) * (f(p) - my), b + (p.0 - mx) * (p.0 - mx))
            });
            let slope = sxy / sxx;
            (my - slope * mx, slope)
        };
        let (fixed, per) = line(|p| p.1);
        println!(
            "peak RSS ≈ {fixed:.0} MB + {:.2} KB a particle",
            per * 1024.0
        );
        let (fixed, per) = line(|p| p.2);
        println!(
            "time a frame ≈ {fixed:.2} s + {:.2} s a million particles",
            per * 1e6
        );
    }
}

/// `--farm`: the state of a 953K-particle sequence, its size on disk, and
/// a Slurm job array's chunks against one whole run.
fn farm(source: &Path, root: &Path, kanagawa: &Path) {
    let frames: Vec<u32> = (1..=12).collect();
    let (dir, particles) = tiled_sequence(source, root, [4, 4, 4], &frames, "-12f");
    let state = root.join("farm.state");
    let mut command = std::process::Command::new(kanagawa);
    command
        .arg("state")
        .arg(&dir)
        .args(["--preset", "wave-3d", "--overwrite", "--out"])
        .arg(&state)
        .stderr(std::process::Stdio::null());
    let Some((mb, time)) = peak_rss(command) else {
        return;
    };
    let bytes = std::fs::metadata(&state).expect("the state file").len() as f64;
    let n = frames.len() as f64;
    println!(
        "\nkanagawa state, {} frames of {particles} particles: {:.2} s a frame, peak {mb:.0} MB",
        frames.len(),
        time.as_secs_f64() / n
    );
    println!(
        "state file: {:.1} MB, {:.0} KB a frame, {:.2} bytes a particle and frame",
        bytes / 1e6,
        bytes / n / 1024.0,
        bytes / n / particles as f64
    );
    let Ok(conf) = std::env::var("SLURM_CONF") else {
        println!("no SLURM_CONF: no Slurm run (eval \"$(farm/slurm/localhost.sh start)\")");
        return;
    };
    let chunks = root.join("farm-slurm");
    let whole = root.join("farm-whole");
    let _ = std::fs::remove_dir_all(&chunks);
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("farm/slurm/render.sh");
    let start = std::time::Instant::now();
    let run = std::process::Command::new(script)
        .env("SLURM_CONF", conf)
        .arg("--kanagawa")
        .arg(kanagawa)
        .arg("--input")
        .arg(&dir)
        .args([
            "--preset",
            "wave-3d",
            "--frames",
            "1..12",
            "--chunk-size",
            "4",
        ])
        .args(["--size", "1280x720", "--wait", "--out"])
        .arg(&chunks)
        .output()
        .expect("farm/slurm/render.sh");
    if !run.status.success() {
        println!(
            "the Slurm job failed: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        return;
    }
    let slurm_time = start.elapsed();
    let mut command = std::process::Command::new(kanagawa);
    command
        .arg("render")
        .arg(&dir)
        .args([
            "--preset", "wave-3d", "--frames", "1..12", "--size", "1280x720",
        ])
        .args(["--overwrite", "--out"])
        .arg(&whole)
        .stderr(std::process::Stdio::null());
    let Some((whole_mb, whole_time)) = peak_rss(command) else {
        return;
    };
    let same = frames.iter().all(|k| {
        let name = format!("frame_{k:04}.png");
        std::fs::read(chunks.join(&name)).ok() == std::fs::read(whole.join(&name)).ok()
    });
    println!(
        "Slurm: state job + 3 chunks of 4 frames in {:.1} s; one whole render {:.1} s (peak {whole_mb:.0} MB)",
        slurm_time.as_secs_f64(),
        whole_time.as_secs_f64()
    );
    println!(
        "the chunks' frames are {} the whole run's",
        if same {
            "byte for byte"
        } else {
            "NOT (they differ from)"
        }
    );
}
