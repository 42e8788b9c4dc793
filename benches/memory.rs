//! Peak memory against the length of a sequence: `kanagawa stats`,
//! `kanagawa render` (of the last frame, so the visual state of every
//! frame is computed) and the editor's session (played to the end, then
//! scrubbed back to an early frame, whose image must equal a fresh run's)
//! on sequences of 100 and 1000 frames of a ≥ 200K-particle 2D frame.
//! Prints a table of peak RSS (each case in its own process, measured with
//! `wait4`). `stats` measures the water of every 10th frame of the longer
//! sequence (of 100 frames either way: the measure is slow at this size);
//! the visual state of every frame is computed in each case. `cargo bench --bench memory` (`-- --quick`: 30 and 300 frames;
//! `-- --particles N`; `-- --budget MB`, the visual state's budget, default
//! 256 so that both lengths outgrow it; `-- --frame-cache MB`, the
//! decoded frames' cache, default 1024 as in the tools).
//!
//! The frames: the built-in wave-2d simulated for one frame at the given
//! size, its second frame linked as every frame of the sequence (the state
//! machine still runs on each: velocities, air, timers change). Kept in
//! `target/memory-bench/` between runs.
//!
//! Before the budget (every frame's state kept) the peak grew by about
//! 60 bytes per particle and frame. Measured on the 2-core development
//! machine (200K particles, state budget 256 MB, peak RSS in MB and wall
//! time, other builds running):
//!
//! | case                        | 100 frames    | 1000 frames   |
//! |-----------------------------|---------------|---------------|
//! | stats (water of 100 frames) | 1400 (263 s)  | 1582 (436 s)  |
//! | render (the last frame)     | 1388 (34 s)   | 1555 (339 s)  |
//! | session (play, scrub back)  | 1461 (38 s)   | 1700 (265 s)  |
//!
//! That is the state budget (256) plus the frame cache (1024) plus about
//! 300 MB, whatever the length: `render` of 400 frames peaked at 1552 MB,
//! as at 1000 (at 100 frames the caches have not yet reached their steady
//! state). With `--frame-cache 128`, `render` peaked at 526 MB for 100
//! frames and 529 MB for 400.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use kanagawa::parallel::Execution;
use kanagawa::params::resolve_preset;
use kanagawa::render::View2D;
use kanagawa::scenes::{scene, simulate_to_dir};
use kanagawa::sequence::{Simulation, SimulationOptions};
use kanagawa::session::{Detail, Framing, RenderRequest, Renderer, Session};

#[path = "common/process.rs"]
mod process;
use process::{kanagawa, peak_rss};

struct Options {
    lengths: [usize; 2],
    particles: usize,
    budget_mb: usize,
    frame_cache_mb: usize,
}

fn options() -> Options {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
    };
    Options {
        lengths: if args.iter().any(|a| a == "--quick") {
            [30, 300]
        } else {
            [100, 1000]
        },
        particles: value("--particles").unwrap_or(200_000),
        budget_mb: value("--budget").unwrap_or(256),
        frame_cache_mb: value("--frame-cache").unwrap_or(1024),
    }
}

/// One simulated frame of `particles`, linked as `frames` frames.
fn sequence(root: &Path, particles: usize, frames: usize) -> PathBuf {
    let source = root.join(format!("wave-2d-{particles}"));
    if !source.join("kanagawa-simulation.json").exists() {
        eprintln!("simulating wave-2d at {particles} particles (once)");
        let spec = scene("wave-2d", Some(particles), 1)
            .expect("wave-2d")
            .with_seconds(0.04);
        simulate_to_dir(
            &spec,
            &source,
            Execution::Parallel,
            &mut |_| {},
            &AtomicBool::new(false),
        )
        .expect("simulate");
    }
    let out = root.join(format!("wave-2d-{particles}-x{frames}"));
    let partio = out.join("partio");
    if !partio
        .join(format!("ParticleData_Fluid_{frames}.bgeo"))
        .exists()
    {
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&partio).expect("create the sequence folder");
        std::fs::copy(source.join("scene.json"), out.join("scene.json")).expect("scene.json");
        let frame = std::fs::read_dir(source.join("partio"))
            .expect("frames")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .max()
            .expect("a frame");
        for k in 1..=frames {
            std::os::unix::fs::symlink(&frame, partio.join(format!("ParticleData_Fluid_{k}.bgeo")))
                .expect("link a frame");
        }
    }
    out
}

/// The session case, in its own process: a fresh session's image of
/// frame 3 (made when only the first frames are computed, so nothing was
/// let go yet), then a second session played to the end and scrubbed back
/// to frame 3: the same image.
fn session_case(dir: &Path, budget_mb: usize, frame_cache_mb: usize) {
    let options = SimulationOptions {
        cache_bytes: frame_cache_mb << 20,
        ..SimulationOptions::default()
    };
    let sim = Arc::new(Simulation::open(dir, options).expect("open"));
    let preset = resolve_preset("wave-2d").expect("preset");
    let params = preset.params(sim.dimension());
    let first = sim.frame(0).expect("frame");
    let (lo, hi) = first.positions.iter().fold(
        (glam::Vec2::splat(f32::MAX), glam::Vec2::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(p.truncate()), hi.max(p.truncate())),
    );
    let view = View2D::fit(lo, hi, 0.05, 320, 180);
    let request = |frame| RenderRequest {
        id: 0,
        frame,
        params: params.clone(),
        target: Framing::Plane(view),
        width: 320,
        height: 180,
        detail: Detail::Full,
        overlay: Default::default(),
        renderer: Renderer::Cpu,
    };
    let budget = budget_mb << 20;
    let wait = |session: &Session, frames: usize| {
        while session.ready_frames() < frames {
            if let Some(e) = session.error() {
                panic!("{e}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    };
    let scrub_to = 3;
    let expected = {
        let mut fresh = Session::with_gpu(sim.clone(), &params, &[], None, budget);
        wait(&fresh, scrub_to + 1);
        fresh.request_render(request(scrub_to));
        let image = fresh
            .wait_render(Duration::from_secs(600))
            .expect("image")
            .image;
        image.pixels
    };
    let mut session = Session::with_gpu(sim.clone(), &params, &[], None, budget);
    // Play: ask for each frame as it becomes ready, as the viewport does.
    let mut shown = 0;
    while shown + 1 < sim.len() {
        wait(&session, (shown + 2).min(sim.len()));
        shown = session.ready_frames() - 1;
        session.request_render(request(shown));
        session
            .wait_render(Duration::from_secs(600))
            .expect("image");
    }
    session.request_render(request(scrub_to));
    let image = session
        .wait_render(Duration::from_secs(600))
        .expect("image")
        .image;
    assert!(
        image.pixels == expected,
        "frame {scrub_to} after playing differs"
    );
    let memory = session.state_memory();
    eprintln!(
        "session: state {:.0} of {} MB, checkpoint every {} frames",
        memory.used as f64 / 1048576.0,
        budget_mb,
        memory.interval
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--session-case") {
        session_case(
            Path::new(&args[i + 1]),
            args[i + 2].parse().expect("budget"),
            args[i + 3].parse().expect("frame cache"),
        );
        return;
    }
    let options = options();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/memory-bench");
    std::fs::create_dir_all(&root).expect("target/memory-bench");
    let kanagawa = kanagawa();
    let budget = options.budget_mb.to_string();
    let frame_cache = options.frame_cache_mb.to_string();
    println!(
        "peak RSS (MB), {} particles, visual state budget {} MB, frame cache {} MB",
        options.particles, options.budget_mb, options.frame_cache_mb
    );
    println!(
        "| case    | {:>6} frames | {:>6} frames |",
        options.lengths[0], options.lengths[1]
    );
    println!("|---------|---------------|---------------|");
    let dirs = options
        .lengths
        .map(|n| sequence(&root, options.particles, n));
    for case in ["stats", "render", "session"] {
        let mut row = Vec::new();
        for (dir, &n) in dirs.iter().zip(&options.lengths) {
            let mut command;
            match case {
                "stats" => {
                    // The state of every frame; the water (16 field samples
                    // per particle area, ~2.5 s a frame at 200K on 2 cores)
                    // of 100 of them.
                    command = std::process::Command::new(&kanagawa);
                    command.arg("stats").arg(dir).args(["--preset", "wave-2d"]);
                    command.args(["--state-memory", &budget, "--frame-cache", &frame_cache]);
                    command.args(["--frames", &format!("1..{n}:{}", (n / 100).max(1))]);
                }
                "render" => {
                    command = std::process::Command::new(&kanagawa);
                    let out = root.join("render-out");
                    command.arg("render").arg(dir).args(["--preset", "wave-2d"]);
                    command.args(["--frames", &n.to_string(), "--size", "320x180"]);
                    command.args(["--state-memory", &budget, "--frame-cache", &frame_cache]);
                    command.args(["--overwrite", "--out"]);
                    command.arg(out);
                }
                _ => {
                    command = std::process::Command::new(std::env::current_exe().unwrap());
                    command.arg("--session-case").arg(dir).arg(&budget);
                    command.arg(&frame_cache);
                }
            }
            row.push(peak_rss(command).expect("the case ran"));
        }
        println!(
            "| {case:<7} | {:>6.0} ({:>4.0} s) | {:>6.0} ({:>4.0} s) |",
            row[0].0,
            row[0].1.as_secs_f64(),
            row[1].0,
            row[1].1.as_secs_f64()
        );
    }
}
