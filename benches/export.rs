//! Export benchmarks: time per frame and bytes per frame of each format and
//! MP4 encoder at 1280×720 and 320×240, on frames rendered beforehand (so
//! only encoding and writing is timed). Uses the dam break of
//! `../shared/data` with the wave-2d preset when it is there, a synthetic
//! moving picture otherwise. Prints a table. `cargo bench --bench export`.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use glam::Vec2;
use kanagawa::export::{ExportSettings, Mp4Encoder, export_frames};
use kanagawa::params::resolve_preset;
use kanagawa::pipeline::frame_field;
use kanagawa::render::{
    CpuRenderer, FrameRenderer, RenderOutput, RenderRequest, RgbaImage, View2D,
};
use kanagawa::sequence::{Simulation, SimulationOptions, bounding_box};
use kanagawa::state::VisualTimeline;

const FRAMES: usize = 40;
const RUNS: usize = 3;

/// The dam break, frames 1..=FRAMES, at each size.
fn real_frames(sizes: &[(u32, u32)]) -> Option<Vec<Vec<RgbaImage>>> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/splishsplash/dambreak2d");
    if !dir.is_dir() {
        return None;
    }
    let sim = Arc::new(Simulation::open(&dir, SimulationOptions::default()).ok()?);
    let preset = resolve_preset("wave-2d").ok()?;
    let params = preset.params(sim.dimension());
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    let never = AtomicBool::new(false);
    let count = FRAMES.min(sim.len());
    timeline.compute_until(count - 1, &never, |_, _| {}).ok()?;
    let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for i in 0..sim.len() {
        let (a, b) = bounding_box(&sim.frame(i).ok()?.positions);
        lo = lo.min(a.truncate());
        hi = hi.max(b.truncate());
    }
    let r = Vec2::splat(2.0 * sim.radius());
    let fields: Vec<_> = (0..count)
        .map(|i| frame_field(&sim, i, &timeline.get(i).unwrap(), &params, None).unwrap())
        .collect();
    Some(
        sizes
            .iter()
            .map(|&(w, h)| {
                let view = View2D::fit(lo - r, hi + r, 0.03, w, h);
                fields
                    .iter()
                    .map(|f| {
                        CpuRenderer
                            .render(&RenderRequest::plane(f, &params, (w, h), view))
                            .ok()
                            .and_then(RenderOutput::into_pixels)
                            .expect("the CPU draws every frame")
                    })
                    .collect()
            })
            .collect(),
    )
}

/// Flat colours and soft edges, moving: a wave-like band and a disc.
fn synthetic_frames(w: u32, h: u32) -> Vec<RgbaImage> {
    (0..FRAMES)
        .map(|k| {
            let mut image = RgbaImage::new(w, h);
            let t = k as f32 / FRAMES as f32;
            for y in 0..h {
                for x in 0..w {
                    let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
                    let surface = 0.55 + 0.1 * (6.0 * u + 6.0 * t).sin();
                    let water = ((v - surface) * h as f32).clamp(0.0, 1.0);
                    let d = ((u - t).powi(2) + (v - 0.3).powi(2)).sqrt() * h as f32;
                    let disc = (0.1 * h as f32 - d).clamp(0.0, 1.0);
                    let mix = |a: f32, b: f32, s: f32| a + (b - a) * s;
                    let i = ((y * w + x) * 4) as usize;
                    let c = [
                        mix(mix(235.0, 30.0, water), 250.0, disc),
                        mix(mix(225.0, 60.0, water), 250.0, disc),
                        mix(mix(200.0, 130.0, water), 250.0, disc),
                    ];
                    image.pixels[i..i + 4]
                        .copy_from_slice(&[c[0] as u8, c[1] as u8, c[2] as u8, 255]);
                }
            }
            image
        })
        .collect()
}

fn main() {
    let sizes = [(1280, 720), (320, 240)];
    let (source, frames) = match real_frames(&sizes) {
        Some(f) => ("dambreak2d, wave-2d", f),
        None => (
            "synthetic",
            sizes.iter().map(|&(w, h)| synthetic_frames(w, h)).collect(),
        ),
    };
    let ffmpeg = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok();
    let cases: Vec<(&str, &str, Mp4Encoder)> = [
        ("MP4 built-in (OpenH264)", "a.mp4", Mp4Encoder::BuiltIn),
        ("MP4 ffmpeg (libx264)", "b.mp4", Mp4Encoder::Ffmpeg),
        ("GIF", "c.gif", Mp4Encoder::Auto),
        ("PNG sequence", "frames", Mp4Encoder::Auto),
    ]
    .into_iter()
    .filter(|c| ffmpeg || c.2 != Mp4Encoder::Ffmpeg)
    .collect();
    println!(
        "\n{:<26} {:>10} {:>16} {:>14} {:>10}",
        "case", "size", "median ms/frame", "min ms/frame", "KB/frame"
    );
    println!("{}", "-".repeat(80));
    for (frames, &(w, h)) in frames.iter().zip(&sizes) {
        for &(name, file, encoder) in &cases {
            let mut samples: Vec<Duration> = Vec::new();
            let mut bytes = 0;
            for _ in 0..RUNS {
                let dir = tempfile::tempdir().unwrap();
                let mut settings = ExportSettings::new(dir.path().join(file)).unwrap();
                settings.encoder = encoder;
                let never = AtomicBool::new(false);
                let t = Instant::now();
                let report = export_frames(
                    settings,
                    (w, h),
                    frames.len(),
                    |i| Ok::<_, std::io::Error>(frames[i].clone()),
                    |_, _| {},
                    &never,
                )
                .unwrap();
                samples.push(t.elapsed());
                bytes = report.bytes;
            }
            samples.sort();
            let per = |d: Duration| d.as_secs_f64() * 1e3 / frames.len() as f64;
            println!(
                "{:<26} {:>10} {:>16.2} {:>14.2} {:>10.1}",
                name,
                format!("{w}x{h}"),
                per(samples[RUNS / 2]),
                per(samples[0]),
                bytes as f64 / 1e3 / frames.len() as f64
            );
        }
    }
    if ffmpeg {
        // ffmpeg's fixed cost: starting it and finishing one small file.
        let mut samples: Vec<Duration> = (0..RUNS)
            .map(|_| {
                let dir = tempfile::tempdir().unwrap();
                let mut settings = ExportSettings::new(dir.path().join("one.mp4")).unwrap();
                settings.encoder = Mp4Encoder::Ffmpeg;
                let never = AtomicBool::new(false);
                let t = Instant::now();
                export_frames(
                    settings,
                    (320, 240),
                    1,
                    |i| Ok::<_, std::io::Error>(frames[1][i].clone()),
                    |_, _| {},
                    &never,
                )
                .unwrap();
                t.elapsed()
            })
            .collect();
        samples.sort();
        println!(
            "{:<26} {:>10} {:>16.2} {:>14.2}",
            "ffmpeg start + 1 frame",
            "320x240",
            samples[RUNS / 2].as_secs_f64() * 1e3,
            samples[0].as_secs_f64() * 1e3
        );
    }
    println!(
        "\n{} frames of {source}, {RUNS} runs{}",
        frames[0].len(),
        if ffmpeg { "" } else { "; ffmpeg not installed" }
    );
}
