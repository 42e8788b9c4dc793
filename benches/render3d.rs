//! 3D render benchmarks, CPU and GPU: the dam break of ../shared/data (10K
//! particles, wave-3d preset, frames 15 and 30), a synthetic 190K-particle
//! block (the paper's largest Wave 3D) and the built-in wave-3d scene at
//! 190K particles (0.12 s simulated once into the scene cache, its last
//! frame), each at 640×360 and 1280×720. For the wave also the whole frame
//! on the CPU (fields, air index, ray cast) and, beside it, splashsurf
//! (`pysplashsurf`, run through `python3` or `KANAGAWA_PYTHON`; skipped with
//! a note when it is missing) reconstructing a mesh of the same particles
//! at the CPU renderer's sample spacing. Prints a table.
//! `cargo bench --bench render3d` (`-- --quick` for fewer runs, `-- --no-gpu`
//! for no GPU rows, `-- --set KEY=VALUE` to change a parameter of the
//! preset, e.g. `--set body_smoothing=4` for the former 3D body kernel). GPU rows include the upload and the read-back; on a
//! software adapter (lavapipe) they are a correctness path, not a speed
//! claim.
//!
//! "fields" is building the primitives and their index for the camera
//! (Eq. 8 makes them view-dependent) plus the air index of the pattern;
//! "render" is ray casting, shading and outlines (the brick grid is built
//! lazily inside it). The paper's Table 2 (RTX 4070 GPU): ~82K 1.72 s,
//! ~190K 3.53 s per frame.
//!
//! Measured on the 2-core development machine of 2026-12-17 (median ms;
//! CPU rows from a full `--no-gpu` run, GPU rows lavapipe from a `--quick`
//! run; "086ffe8": the renderer before empty-space skipping, its bench run
//! in the same session):
//!
//! | case              | particles | CPU 640×360 | CPU 1280×720 | 086ffe8     | lavapipe 640×360 / 1280×720 |
//! |-------------------|-----------|-------------|--------------|-------------|-----------------------------|
//! | dambreak3d f15    | 10032     | 106         | 286          | 103 / 304   | 3678 / 12214                |
//! | dambreak3d f30    | 10032     | 145         | 389          | 159 / 446   | 3576 / 12391                |
//! | synthetic block   | 190000    | 260         | 578          | 245 / 576   | 4305 / 16329                |
//! | wave-3d built-in  | 190512    | 315         | 633          | —           | 6345 / 13545                |
//!
//! (These rows: the former 4 R body kernel. The 6 R default of 2026-12-20
//! costs 1.3–1.6× on the real rows, the 7 R one of 2026-12-25 1.05–1.19×
//! of 6 R: README, "3D bodies".)
//!
//! Fields + air index: 4 ms (dam break), 57 ms (block). Timings vary by
//! ±30% between runs on that machine: compare rows of one run.
//!
//! The whole frame (fields for the eye, air index, ray cast at 1280×720)
//! of the dam break's frames, cube3d15k's frame 20 and the wave, each
//! beside splashsurf's command line meshing the same particles as one
//! process with its usual settings (`benches/scripts/splashsurf_frame.py`),
//! 2026-12-22, `-- --no-gpu --quick`: dambreak3d f15 407 ms against
//! 304 ms, f30 507 against 318, cube3d15k f20 620 against 363, the 190K
//! wave 1502 against 1278 (965,660 triangles). Before, the row called
//! pysplashsurf's Python function, which made 14× the triangles of the
//! command line with the same settings (43M for the wave, 19.7 s).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use glam::Vec3;
use kanagawa::fields::{FrameField, ShapeInput, ViewRay, build_shapes};
use kanagawa::params::builtin_preset;
use kanagawa::pipeline::{frame_field, particle_bounds};
use kanagawa::render::{
    AirIndex, Camera, CpuRenderer, FrameRenderer, GpuRenderer3D, RenderOutput, RenderRequest,
};
use kanagawa::sequence::{Dimension, ParticleFrame, Simulation, SimulationOptions};
use kanagawa::state::{ParticleState, VisualFrame, VisualTimeline};
use kanagawa::synthetic::liquid_block;

fn time(runs: usize, mut f: impl FnMut()) -> (Duration, Duration) {
    f();
    let mut samples: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    samples.sort();
    (samples[samples.len() / 2], samples[0])
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

struct Row {
    case: String,
    particles: usize,
    median: Duration,
    min: Duration,
}

/// The GPU renderer the GPU rows use (`None` with `--no-gpu`, or when no
/// adapter opens: a note says so).
fn gpu_renderer() -> Option<GpuRenderer3D> {
    if std::env::args().any(|a| a == "--no-gpu") {
        return None;
    }
    match GpuRenderer3D::new() {
        Ok(r) => {
            if let Some(info) = r.adapter_info() {
                eprintln!(
                    "GPU rows on {} ({:?}, {:?}){}",
                    info.name,
                    info.device_type,
                    info.backend,
                    if info.device_type == wgpu::DeviceType::Cpu {
                        ": a software adapter, a correctness path, not a speed claim"
                    } else {
                        ""
                    }
                );
            }
            Some(r)
        }
        Err(e) => {
            eprintln!("note: no GPU adapter ({e}); no GPU rows");
            None
        }
    }
}

/// splashsurf (`pysplashsurf`, through `python3` or `KANAGAWA_PYTHON`)
/// reconstructing a mesh of `positions` at the CPU renderer's sample
/// spacing, with its usual smoothing length 2 R; `None`, with a note, when
/// it is not installed.
fn splashsurf_row(
    positions: &[Vec3],
    radius: f32,
    params: &kanagawa::params::Params,
    runs: usize,
) -> Option<Row> {
    let python = std::env::var("KANAGAWA_PYTHON").unwrap_or_else(|_| "python3".into());
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/scripts/splashsurf_frame.py");
    let path = std::env::temp_dir().join(format!("kanagawa-bench-{}.f32", std::process::id()));
    let bytes: Vec<u8> = positions
        .iter()
        .flat_map(|p| p.to_array())
        .flat_map(f32::to_le_bytes)
        .collect();
    std::fs::write(&path, bytes).ok()?;
    let cube = params.grid_spacing * radius;
    let out = std::process::Command::new(&python)
        .arg(&script)
        .arg(&path)
        .arg(radius.to_string())
        .arg(cube.to_string())
        .arg(runs.to_string())
        .output();
    let _ = std::fs::remove_file(&path);
    let out = match out {
        Ok(out) if out.status.success() => out,
        Ok(out) => {
            eprintln!(
                "note: no splashsurf row ({python} {}): {}",
                script.display(),
                String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
            return None;
        }
        Err(e) => {
            eprintln!("note: no splashsurf row ({python}: {e})");
            return None;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<&str> = text.split_whitespace().collect();
    let seconds = |i: usize| fields.get(i)?.parse::<f64>().ok();
    let (median, min) = (seconds(0)?, seconds(1)?);
    Some(Row {
        case: format!(
            "  splashsurf command, cube {:.2} R ({} triangles)",
            params.grid_spacing,
            fields.get(3).unwrap_or(&"?")
        ),
        particles: positions.len(),
        median: Duration::from_secs_f64(median),
        min: Duration::from_secs_f64(min),
    })
}

/// The CPU row and, with a GPU, the GPU row (read-back included) of one
/// render case.
#[allow(clippy::too_many_arguments)]
fn render_rows(
    rows: &mut Vec<Row>,
    gpu: Option<&GpuRenderer3D>,
    case: &str,
    (field, air): (&FrameField, &AirIndex),
    params: &kanagawa::params::Params,
    camera: &Camera,
    (w, h): (u32, u32),
    runs: usize,
) {
    let request = RenderRequest::space(field, params, (w, h), camera, air);
    let (median, min) = time(runs, || {
        std::hint::black_box(CpuRenderer.render(&request).expect("CPU render"));
    });
    rows.push(Row {
        case: format!("{case} render {w}×{h} CPU"),
        particles: air.len(),
        median,
        min,
    });
    if let Some(gpu) = gpu {
        let (median, min) = time(runs, || {
            std::hint::black_box(gpu.render(&request).expect("GPU render"));
        });
        rows.push(Row {
            case: format!("{case} render {w}×{h} GPU"),
            particles: air.len(),
            median,
            min,
        });
    }
}

/// The whole frame on the CPU (fields for the eye, air index, ray cast at
/// the camera's size) and, beside it, splashsurf meshing the same
/// particles with its usual settings (when it is installed).
fn whole_frame_rows(
    rows: &mut Vec<Row>,
    case: &str,
    (frame, radius): (&ParticleFrame, f32),
    build: impl Fn() -> (FrameField, AirIndex),
    params: &kanagawa::params::Params,
    (camera, (w, h)): (&Camera, (u32, u32)),
    runs: usize,
) {
    let (median, min) = time(runs, || {
        let (field, air) = build();
        let request = RenderRequest::space(&field, params, (w, h), camera, &air);
        std::hint::black_box(CpuRenderer.render(&request).expect("CPU render"));
    });
    rows.push(Row {
        case: format!("{case} whole frame {w}×{h} CPU"),
        particles: frame.len(),
        median,
        min,
    });
    if let Some(row) = splashsurf_row(&frame.positions, radius, params, runs) {
        rows.push(row);
    }
}

const SIZES: [(u32, u32); 2] = [(640, 360), (1280, 720)];

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = |n: usize| if quick { n.div_ceil(3).max(2) } else { n };
    let mut rows = Vec::new();
    let mut preset = builtin_preset("wave-3d").expect("shipped preset");
    let args: Vec<String> = std::env::args().collect();
    for pair in args.windows(2).filter(|w| w[0] == "--set") {
        let (key, value) = kanagawa::params::parse_assignment(&pair[1])
            .unwrap_or_else(|e| panic!("--set {}: {e}", pair[1]));
        eprintln!("note: {key} = {value:?}");
        preset.values.insert(key, value);
    }
    let gpu = gpu_renderer();
    let gpu = gpu.as_ref();

    // The dam break of the shared data.
    let data =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/splishsplash/dambreak3d");
    if data.is_dir() {
        let sim =
            Arc::new(Simulation::open(&data, SimulationOptions::default()).expect("dambreak3d"));
        let params = preset.params(Dimension::Three);
        let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
        let never = AtomicBool::new(false);
        let numbers = sim.info().frame_numbers.clone();
        let index_of = |n: i64| numbers.iter().position(|&k| k == n).expect("frame");
        let last = index_of(30);
        timeline
            .compute_until(last, &never, |_, _| {})
            .expect("state");
        let (lo, hi) = particle_bounds(&sim, 0..sim.len()).expect("bounds");
        for number in [15, 30] {
            let i = index_of(number);
            let visual = timeline.get(i).expect("state");
            let frame = sim.frame(i).expect("frame");
            for (w, h) in SIZES {
                let camera = Camera::from_params(&params, lo, hi, w, h);
                let view = Some(ViewRay::Eye(camera.eye()));
                let build = || {
                    (
                        frame_field(&sim, i, &visual, &params, view).expect("field"),
                        AirIndex::new(&frame, &visual, sim.radius(), &params),
                    )
                };
                if (w, h) == SIZES[0] {
                    let (median, min) = time(runs(5), || {
                        std::hint::black_box(build());
                    });
                    rows.push(Row {
                        case: format!("dambreak3d f{number} fields + air index"),
                        particles: frame.len(),
                        median,
                        min,
                    });
                }
                let (field, air) = build();
                render_rows(
                    &mut rows,
                    gpu,
                    &format!("dambreak3d f{number}"),
                    (&field, &air),
                    &params,
                    &camera,
                    (w, h),
                    runs(5),
                );
                if (w, h) == SIZES[1] {
                    whole_frame_rows(
                        &mut rows,
                        &format!("dambreak3d f{number}"),
                        (&frame, sim.radius()),
                        build,
                        &params,
                        (&camera, (w, h)),
                        runs(3),
                    );
                    // The same frame drawn as the paper's summed discs (no
                    // body surface): what the body surface costs.
                    let mut discs = params.clone();
                    discs.body_smoothing = 0.0;
                    let field = frame_field(&sim, i, &visual, &discs, view).expect("field");
                    let (median, min) = time(runs(5), || {
                        let request = RenderRequest::space(&field, &discs, (w, h), &camera, &air);
                        std::hint::black_box(CpuRenderer.render(&request).expect("CPU render"));
                    });
                    rows.push(Row {
                        case: "  same, body surface off (summed discs)".into(),
                        particles: frame.len(),
                        median,
                        min,
                    });
                }
            }
        }
    } else {
        eprintln!(
            "note: {} is missing; skipping the dam break",
            data.display()
        );
    }

    // The SPlisHSPlasH cube of the shared data (15K particles dropped into
    // a basin), frame 20: the whole frame beside splashsurf.
    let cube =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/splishsplash/cube3d15k");
    if cube.is_dir() {
        let sim =
            Arc::new(Simulation::open(&cube, SimulationOptions::default()).expect("cube3d15k"));
        let params = preset.params(Dimension::Three);
        let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
        let never = AtomicBool::new(false);
        let i = sim
            .info()
            .frame_numbers
            .iter()
            .position(|&k| k == 20)
            .expect("frame 20");
        let visual = timeline.compute_until(i, &never, |_, _| {}).expect("state");
        let frame = sim.frame(i).expect("frame");
        let (lo, hi) = particle_bounds(&sim, 0..sim.len()).expect("bounds");
        let (w, h) = SIZES[1];
        let camera = Camera::from_params(&params, lo, hi, w, h);
        let view = Some(ViewRay::Eye(camera.eye()));
        whole_frame_rows(
            &mut rows,
            "cube3d15k f20",
            (&frame, sim.radius()),
            || {
                (
                    frame_field(&sim, i, &visual, &params, view).expect("field"),
                    AirIndex::new(&frame, &visual, sim.radius(), &params),
                )
            },
            &params,
            (&camera, (w, h)),
            runs(3),
        );
    }

    // A synthetic 190K-particle block, its top layer partly concave.
    let radius = 0.01;
    let raw = liquid_block(190_000, radius, Dimension::Three, 5);
    let frame = ParticleFrame::from_raw(&raw, 0, 0.0, Dimension::Three).expect("frame");
    let n = frame.len();
    let top = frame.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let mut state = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    for i in 0..n {
        if frame.positions[i].y > top - radius && i % 7 == 0 {
            state[i] = ParticleState::Concave;
            air[i] = 0.6;
        }
    }
    let visual = VisualFrame::settled(state, air);
    let params = preset.params(Dimension::Three);
    let (lo, hi) = kanagawa::sequence::bounding_box(&frame.positions);
    let (lo, hi) = (
        lo - Vec3::splat(2.0 * radius),
        hi + Vec3::splat(2.0 * radius),
    );
    for (w, h) in SIZES {
        let camera = Camera::from_params(&params, lo, hi, w, h);
        let build = || {
            let shapes = build_shapes(ShapeInput {
                frame: &frame,
                visual: &visual,
                history: &[],
                params: &params,
                radius,
                dimension: Dimension::Three,
                view: Some(ViewRay::Eye(camera.eye())),
            });
            (
                FrameField::new(shapes, radius, Dimension::Three),
                AirIndex::new(&frame, &visual, radius, &params),
            )
        };
        if (w, h) == SIZES[0] {
            let (median, min) = time(runs(3), || {
                std::hint::black_box(build());
            });
            rows.push(Row {
                case: "block 190K fields + air index".into(),
                particles: n,
                median,
                min,
            });
        }
        let (field, air) = build();
        render_rows(
            &mut rows,
            gpu,
            "block 190K",
            (&field, &air),
            &params,
            &camera,
            (w, h),
            runs(3),
        );
        if let Ok(dir) = std::env::var("KANAGAWA_BENCH_IMAGES") {
            CpuRenderer
                .render(&RenderRequest::space(
                    &field,
                    &params,
                    (w, h),
                    &camera,
                    &air,
                ))
                .ok()
                .and_then(RenderOutput::into_pixels)
                .expect("CPU render")
                .save_png(&std::path::Path::new(&dir).join(format!("block190k_{w}x{h}.png")))
                .expect("write image");
        }
    }

    // The built-in wave-3d scene at the paper's 190K particles, a few
    // frames simulated (cached under ~/.cache/kanagawa/simulations), its
    // last frame: the whole frame (fields, air index, ray cast) on the CPU,
    // the GPU render, and splashsurf reconstructing the same particles.
    let spec = kanagawa::scenes::scene("wave-3d", Some(190_000), 1)
        .expect("built-in scene")
        .with_seconds(0.12);
    let never = AtomicBool::new(false);
    match kanagawa::scenes::simulate_cached(
        &spec,
        &kanagawa::scenes::default_cache_dir(),
        |_| {},
        &never,
    ) {
        Ok(run) => {
            let sim =
                Arc::new(Simulation::open(&run.dir, SimulationOptions::default()).expect("wave"));
            let params = preset.params(Dimension::Three);
            let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
            let last = sim.len() - 1;
            let visual = timeline
                .compute_until(last, &never, |_, _| {})
                .expect("state");
            let frame = sim.frame(last).expect("frame");
            let (lo, hi) = particle_bounds(&sim, 0..sim.len()).expect("bounds");
            for (w, h) in SIZES {
                let camera = Camera::from_params(&params, lo, hi, w, h);
                let view = Some(ViewRay::Eye(camera.eye()));
                let build = || {
                    (
                        frame_field(&sim, last, &visual, &params, view).expect("field"),
                        AirIndex::new(&frame, &visual, sim.radius(), &params),
                    )
                };
                let (field, air) = build();
                render_rows(
                    &mut rows,
                    gpu,
                    "wave-3d 190K",
                    (&field, &air),
                    &params,
                    &camera,
                    (w, h),
                    runs(3),
                );
                if (w, h) == SIZES[1] {
                    let (median, min) = time(runs(3), || {
                        let (field, air) = build();
                        let request = RenderRequest::space(&field, &params, (w, h), &camera, &air);
                        std::hint::black_box(CpuRenderer.render(&request).expect("CPU render"));
                    });
                    rows.push(Row {
                        case: format!("wave-3d 190K whole frame {w}×{h} CPU"),
                        particles: frame.len(),
                        median,
                        min,
                    });
                    if let Some(row) =
                        splashsurf_row(&frame.positions, sim.radius(), &params, runs(3))
                    {
                        rows.push(row);
                    }
                }
            }
        }
        Err(e) => eprintln!("note: could not simulate wave-3d at 190K: {e}"),
    }

    println!(
        "\n{:<44} {:>10} {:>12} {:>10}",
        "case", "particles", "median ms", "min ms"
    );
    println!("{}", "-".repeat(80));
    for r in &rows {
        println!(
            "{:<44} {:>10} {:>12.1} {:>10.1}",
            r.case,
            r.particles,
            ms(r.median),
            ms(r.min)
        );
    }
    println!("\n{} threads", rayon::current_num_threads());
}
