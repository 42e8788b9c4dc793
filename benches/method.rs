//! Method benchmarks: the visual-state update per frame (20K particles in
//! 2D, 190K in 3D) and the CPU 2D render at 1280×720 of a 20K-particle
//! frame, and (feature `gpu`) the GPU 2D render of the same frames, upload
//! and read-back included, on the adapter `GpuRenderer2D::new` picks
//! (lavapipe where there is no GPU: slow, that is expected), and the CPU
//! 2D render of a real 16K SPlisHSPlasH frame when `../shared/data` is
//! there. Prints a table. `cargo bench --bench method` (`-- --quick` for fewer runs,
//! `-- --real-only` for the real-frame rows alone).

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::formats::{Attribute, RawFrame};
use kanagawa::kinematics::{Kinematics, KinematicsInput};
use kanagawa::parallel::Execution;
use kanagawa::params::Params;
use kanagawa::render::{
    CpuRenderer, FrameRenderer, RenderOutput, RenderRequest, RgbaImage, View2D,
};
use kanagawa::sequence::{Dimension, ParticleFrame, bounding_box};
use kanagawa::state::{ParticleState, StepInput, VisualFrame, step};
use kanagawa::synthetic::liquid_block;

/// The CPU renderer's image of a 2D frame of `size` seen through `view`.
fn cpu_2d(field: &FrameField, params: &Params, size: (u32, u32), view: View2D) -> RgbaImage {
    CpuRenderer
        .render(&RenderRequest::plane(field, params, size, view))
        .ok()
        .and_then(RenderOutput::into_pixels)
        .expect("the CPU draws every frame")
}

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

/// A fountain-like 2D frame sequence of 20K particles: a resting pool
/// (16K) and a jet (4K) of droplets on ballistic arcs at 3–5 m/s.
fn fountain_frames(n: usize) -> Vec<Arc<ParticleFrame>> {
    let radius = 0.01;
    let pool = kanagawa::synthetic::liquid_block(16_000, radius, Dimension::Two, 3);
    let g = Vec3::new(0.0, -9.81, 0.0);
    let mut rng = kanagawa::util::XorShift::new(11);
    let jet: Vec<(Vec3, Vec3)> = (0..4_000)
        .map(|_| {
            let speed = rng.range(3.0, 5.0);
            let angle = rng.range(1.0, 1.3);
            let launch = Vec3::new(rng.range(-0.05, 0.05) + 0.4, 1.2, 0.0);
            let age = rng.range(0.0, 0.8);
            (
                launch,
                Vec3::new(angle.cos(), angle.sin(), 0.0) * speed + Vec3::new(0.0, 0.0, 0.0) * age,
            )
        })
        .collect();
    let ages: Vec<f32> = (0..jet.len()).map(|_| rng.range(0.05, 0.8)).collect();
    (0..n)
        .map(|k| {
            let t = (k as f32 - (n - 1) as f32) * 0.04;
            let mut positions = pool.positions.clone();
            let mut velocities = vec![Vec3::ZERO; positions.len()];
            for ((p0, v0), age) in jet.iter().zip(&ages) {
                let s = (age + t).max(0.0);
                positions.push(*p0 + *v0 * s + 0.5 * g * s * s);
                velocities.push(*v0 + g * s);
            }
            let ids: Vec<i64> = (0..positions.len() as i64).collect();
            let raw = RawFrame {
                format: kanagawa::formats::Format::Bgeo,
                positions,
                attributes: vec![
                    Attribute::int("id", 1, ids),
                    Attribute::float(
                        "velocity",
                        3,
                        velocities.iter().flat_map(|v| v.to_array()).collect(),
                    ),
                ],
            };
            Arc::new(ParticleFrame::from_raw(&raw, k as i64, t, Dimension::Two).unwrap())
        })
        .collect()
}

/// A moving block: frame k is the block advanced by its velocity for k frames.
fn frames(count: usize, dimension: Dimension, n: usize) -> Vec<Arc<ParticleFrame>> {
    let radius = 0.01;
    let base = liquid_block(count, radius, dimension, 7);
    let velocity: Vec<Vec3> = match &base.attributes[1].data {
        kanagawa::formats::AttributeData::Float(v) => v
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect(),
        _ => unreachable!(),
    };
    (0..n)
        .map(|k| {
            let t = k as f32 * 0.04;
            let positions: Vec<Vec3> = base
                .positions
                .iter()
                .zip(&velocity)
                .map(|(p, v)| *p + *v * t * 0.2)
                .collect();
            let raw = RawFrame {
                positions,
                attributes: vec![
                    base.attributes[0].clone(),
                    Attribute::float(
                        "velocity",
                        3,
                        velocity.iter().flat_map(|v| v.to_array()).collect(),
                    ),
                ],
                ..base.clone()
            };
            Arc::new(ParticleFrame::from_raw(&raw, k as i64, t, dimension).unwrap())
        })
        .collect()
}

struct Row {
    case: String,
    particles: usize,
    median: Duration,
    min: Duration,
    target_ms: Option<f64>,
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = |n: usize| if quick { n.div_ceil(3).max(2) } else { n };
    let radius = 0.01;
    let mut rows = Vec::new();

    let profiling = std::env::args().any(|a| a == "--profile-render");
    // Only the real-frame rows (for profiling the body closing).
    let real_only = std::env::args().any(|a| a == "--real-only");
    if real_only {
        real_frame_rows(&mut rows, runs(10));
        print_rows(&rows);
        return;
    }
    #[cfg(feature = "gpu")]
    let gpu = if profiling {
        None
    } else {
        match kanagawa::render::GpuRenderer2D::new() {
            Ok(g) => Some(g),
            Err(e) => {
                eprintln!("note: no GPU rows ({e})");
                None
            }
        }
    };
    #[cfg(feature = "gpu")]
    let mut gpu_notes: Vec<String> = Vec::new();
    for (label, count, dimension, target) in [
        ("20K 2D", 20_000, Dimension::Two, 20.0),
        ("190K 3D", 190_000, Dimension::Three, 300.0),
    ] {
        if profiling {
            break;
        }
        let frames = frames(count, dimension, 2);
        let params = Params::defaults(dimension);
        let kin: Vec<Kinematics> = frames
            .iter()
            .map(|f| {
                Kinematics::compute(
                    KinematicsInput {
                        positions: &f.positions,
                        velocities: &f.velocities,
                        dimension,
                        radius,
                        rest_density: 1000.0,
                        masses: None,
                    },
                    &params.kinematics(),
                )
            })
            .collect();
        // A previous state with every effect present.
        let n = frames[0].len();
        let states = [
            ParticleState::Droplet,
            ParticleState::Droplet,
            ParticleState::Concave,
            ParticleState::Bubble,
            ParticleState::Foam,
        ];
        let previous = VisualFrame::settled(
            (0..n).map(|i| states[i % states.len()]).collect(),
            (0..n).map(|i| if i % 5 >= 2 { 0.5 } else { 0.0 }).collect(),
        );
        let input = || StepInput {
            frame_index: 1,
            frame: &frames[1],
            kinematics: &kin[1],
            previous: Some((&frames[0], &previous)),
            dt: 0.04,
            radius,
            rest_density: 1000.0,
            dimension,
            params: &params,
            emitters: &[],
            execution: Execution::Parallel,
        };
        let (median, min) = time(runs(10), || {
            std::hint::black_box(step(input()));
        });
        rows.push(Row {
            case: format!("state update {label}"),
            particles: n,
            median,
            min,
            target_ms: Some(target),
        });
        let (median, min) = time(runs(5), || {
            let f = &frames[1];
            let k = Kinematics::compute(
                KinematicsInput {
                    positions: &f.positions,
                    velocities: &f.velocities,
                    dimension,
                    radius,
                    rest_density: 1000.0,
                    masses: None,
                },
                &params.kinematics(),
            );
            std::hint::black_box(step(StepInput {
                kinematics: &k,
                ..input()
            }));
        });
        rows.push(Row {
            case: format!("  with its kinematics {label}"),
            particles: n,
            median,
            min,
            target_ms: None,
        });
    }

    // 2D renders at 1280×720: a fountain-like 20K frame (a resting pool and
    // a jet of fast droplets with tails, as in the paper's Fountain 2D) and
    // a stress case where every particle moves fast.
    for (label, frames) in [
        ("fountain-like", fountain_frames(8)),
        ("all moving (stress)", frames(20_000, Dimension::Two, 8)),
    ] {
        if profiling && label != "fountain-like" {
            continue;
        }
        let n = frames[0].len();
        let now = &frames[7];
        let history: Vec<Arc<ParticleFrame>> = (0..7).rev().map(|k| frames[k].clone()).collect();
        let kin = Kinematics::compute(
            KinematicsInput {
                positions: &now.positions,
                velocities: &now.velocities,
                dimension: Dimension::Two,
                radius,
                rest_density: 1000.0,
                masses: None,
            },
            &Params::defaults(Dimension::Two).kinematics(),
        );
        // A few of each state, as a breaking jet would have.
        let states = [
            ParticleState::Concave,
            ParticleState::Bubble,
            ParticleState::Foam,
        ];
        let visual = VisualFrame::settled(
            (0..n)
                .map(|i| {
                    if i % 40 == 0 && kin.surface[i] {
                        states[(i / 40) % 3]
                    } else {
                        ParticleState::Droplet
                    }
                })
                .collect(),
            (0..n)
                .map(|i| {
                    if i % 40 == 0 && kin.surface[i] {
                        0.6
                    } else {
                        0.0
                    }
                })
                .collect(),
        );
        let params = Params::defaults(Dimension::Two);
        let build = || {
            let shapes = build_shapes(ShapeInput {
                frame: now,
                visual: &visual,
                history: &history,
                params: &params,
                radius,
                dimension: Dimension::Two,
                view: None,
            });
            FrameField::new(shapes, radius, Dimension::Two)
        };
        let (median, min) = time(runs(10), || {
            std::hint::black_box(build());
        });
        rows.push(Row {
            case: format!("shapes + index 20K 2D {label}"),
            particles: n,
            median,
            min,
            target_ms: None,
        });
        let field = build();
        let (lo, hi) = bounding_box(&now.positions);
        let view = View2D::fit(
            lo.truncate(),
            hi.truncate() + Vec2::splat(0.02),
            0.05,
            1280,
            720,
        );
        if profiling {
            // One render only, for instruction-count profiling (callgrind).
            let (entries, cells, most) = field.index.occupancy();
            eprintln!(
                "{label}: index {entries} entries in {cells} cells (at most {most}); {} chunks, {} nodes",
                field.shapes.chunks.len(),
                field.shapes.nodes.len()
            );
            let image = cpu_2d(&field, &params, (1280, 720), view);
            if let Ok(dir) = std::env::var("KANAGAWA_BENCH_IMAGES") {
                image
                    .save_png(
                        &std::path::Path::new(&dir)
                            .join(format!("{}.png", label.replace(' ', "_"))),
                    )
                    .expect("write image");
            }
            continue;
        }
        let target = if label == "fountain-like" {
            Some(100.0)
        } else {
            None
        };
        let (median, min) = time(runs(10), || {
            std::hint::black_box(cpu_2d(&field, &params, (1280, 720), view));
        });
        rows.push(Row {
            case: format!("render 2D 1280×720 {label}"),
            particles: n,
            median,
            min,
            target_ms: target,
        });
        let (median, min) = time(runs(5), || {
            let f = build();
            std::hint::black_box(cpu_2d(&f, &params, (1280, 720), view));
        });
        rows.push(Row {
            case: format!("  shapes + render, {label}"),
            particles: n,
            median,
            min,
            target_ms: None,
        });
        // The same without the body closing (DESIGN §5), for its cost.
        let open = Params {
            body_closing: 0.0,
            ..params.clone()
        };
        let (median, min) = time(runs(5), || {
            let shapes = build_shapes(ShapeInput {
                frame: now,
                visual: &visual,
                history: &history,
                params: &open,
                radius,
                dimension: Dimension::Two,
                view: None,
            });
            let f = FrameField::new(shapes, radius, Dimension::Two);
            std::hint::black_box(cpu_2d(&f, &open, (1280, 720), view));
        });
        rows.push(Row {
            case: format!("  the same, closing off, {label}"),
            particles: n,
            median,
            min,
            target_ms: None,
        });
        #[cfg(feature = "gpu")]
        if let Some(gpu) = gpu.as_ref() {
            let request = RenderRequest::plane(&field, &params, (1280, 720), view);
            let (median, min) = time(runs(5), || {
                std::hint::black_box(gpu.render(&request).expect("GPU render"));
            });
            rows.push(Row {
                case: format!("GPU render 2D 1280×720 {label}"),
                particles: n,
                median,
                min,
                target_ms: None,
            });
            // How far the preview is from the reference, for the record.
            let cpu = cpu_2d(&field, &params, (1280, 720), view);
            let image = gpu
                .render(&request)
                .ok()
                .and_then(RenderOutput::into_pixels)
                .expect("GPU render");
            let (mut most, mut differing) = (0u8, 0usize);
            for (a, b) in cpu.pixels.chunks_exact(4).zip(image.pixels.chunks_exact(4)) {
                let d = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| x.abs_diff(*y))
                    .max()
                    .unwrap_or(0);
                most = most.max(d);
                differing += (d > 0) as usize;
            }
            gpu_notes.push(format!(
                "GPU vs CPU, {label}: max channel difference {most}, {:.3}% of pixels differ",
                100.0 * differing as f64 / (1280.0 * 720.0)
            ));
        }
    }
    if profiling {
        return;
    }
    real_frame_rows(&mut rows, runs(10));
    print_rows(&rows);
    #[cfg(feature = "gpu")]
    if let Some(info) = gpu.as_ref().and_then(|g| g.adapter_info()) {
        println!(
            "GPU: {} ({:?}, {:?})",
            info.name, info.device_type, info.backend
        );
        for note in &gpu_notes {
            println!("{note}");
        }
    }
}

/// The table of rows, and the thread count they ran on.
fn print_rows(rows: &[Row]) {
    println!(
        "\n{:<38} {:>10} {:>12} {:>10} {:>10}  status",
        "case", "particles", "median ms", "min ms", "target"
    );
    println!("{}", "-".repeat(92));
    for r in rows {
        let (target, status) = match r.target_ms {
            Some(t) => (
                format!("≤ {t:.0}"),
                if ms(r.median) <= t { "ok" } else { "MISSED" },
            ),
            None => ("-".into(), ""),
        };
        println!(
            "{:<38} {:>10} {:>12.2} {:>10.2} {:>10}  {status}",
            r.case,
            r.particles,
            ms(r.median),
            ms(r.min),
            target
        );
    }
    println!("\n{} threads", rayon::current_num_threads());
}

/// The CPU 2D render of a real SPlisHSPlasH frame at the paper's resolution
/// (dambreak2d16k, 16,144 particles, frame 40 — the wave running up the far
/// wall — with the splash-2d preset), when `../shared/data` is there.
fn real_frame_rows(rows: &mut Vec<Row>, runs: usize) {
    use kanagawa::params::builtin_preset;
    use kanagawa::pipeline::frame_field;
    use kanagawa::sequence::{Simulation, SimulationOptions};
    use kanagawa::state::VisualTimeline;
    let dir = std::path::Path::new("../shared/data/splishsplash/dambreak2d16k/partio");
    if !dir.is_dir() {
        eprintln!("note: no real-frame rows ({} is missing)", dir.display());
        return;
    }
    let sim = Arc::new(Simulation::open(dir, SimulationOptions::default()).expect("dambreak2d16k"));
    let preset = builtin_preset("splash-2d").expect("shipped preset");
    let params = preset.params(sim.dimension());
    let index = 39;
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    let never = std::sync::atomic::AtomicBool::new(false);
    timeline
        .compute_until(index, &never, |_, _| {})
        .expect("visual state");
    let visual = timeline.get(index).expect("computed");
    let view = View2D {
        min: Vec2::new(-1.55, -0.05),
        max: Vec2::new(1.55, 1.694),
    };
    // With the body closing (DESIGN §5) and without, for its cost.
    let open = kanagawa::params::Params {
        body_closing: 0.0,
        ..params.clone()
    };
    for (closing, params) in [("", &params), (", closing off", &open)] {
        let particles = sim.frame(index).expect("frame").len();
        let (median, min) = time(runs, || {
            let field = frame_field(&sim, index, &visual, params, None).expect("field");
            std::hint::black_box(field);
        });
        rows.push(Row {
            case: format!("shapes + index dambreak2d16k f40{closing}"),
            particles,
            median,
            min,
            target_ms: None,
        });
        let field = frame_field(&sim, index, &visual, params, None).expect("field");
        let (median, min) = time(runs, || {
            std::hint::black_box(cpu_2d(&field, params, (1280, 720), view));
        });
        rows.push(Row {
            case: format!("render 2D 1280×720 dambreak2d16k f40{closing}"),
            particles,
            median,
            min,
            target_ms: None,
        });
    }
}
