//! The editor's progressive 3D preview on the CPU: how soon the first image
//! after a camera move appears, for the built-in wave-3d at 190K particles
//! (its last frame of 0.12 s simulated) in a 904×655 viewport. Prints a
//! table. `cargo bench --bench preview` (`-- --quick` for fewer runs).
//!
//! Needs the simulation in the cache; make it once with
//! `kanagawa simulate wave-3d --particles 190000 --seconds 0.12`.
//!
//! Each case renders through `render_frame_with`, as the preview worker
//! does, from a field cache filled by the image of the camera before the
//! move (yaw −25°, its full image), for a camera moved by a drag (yaw −25°
//! + 8° per run):
//!
//! - "coarse, fields kept": the coarse image (226×164) of the moved camera
//!   from the fields built for the earlier eye, and the brick grid the full
//!   image before the move sampled: what the viewport shows first while the
//!   camera is dragged (and the next coarse image of the drag, 2° on);
//! - "coarse, fields rebuilt": the same with the fields and the air index
//!   built for the new eye (what a coarse image would cost without reuse);
//! - "full": the 904×655 image of the moved camera, fields rebuilt (what
//!   the viewport shows once the drag rests);
//! - "colours changed": the 904×655 image at the same camera after the
//!   water fill and background changed (a colour control, a palette from a
//!   picture), from the fields the image before built.
//!
//! Measured on the 2-core development machine (median ms of 5 runs per
//! bench run; "quiet": two runs with nothing else building, after the merge
//! of the GPU 3D renderer; "loaded": two runs while another engineer's
//! cargo build ran, before it):
//!
//! | case                                   | quiet     | loaded    |
//! |----------------------------------------|-----------|-----------|
//! | coarse 226×164, fields kept            | 40 / 40   | 78 / 77   |
//! |   next coarse of the drag (2° on)      | 31 / 29   | 61 / 57   |
//! | coarse 226×164, fields rebuilt         | 290 / 280 | 417 / 398 |
//! | full 904×655, fields rebuilt           | 607 / 579 | 1018/1018 |
//!
//! "colours changed" (2026-12-25, same machine, `-- --quick`): 1,016 ms
//! (915–1,025) while the field cache's key held every look parameter, so a
//! colour built the fields again; 297 ms (283–307) since it holds only the
//! air index's kernel of them. 2D (dambreak2d16k frame 41, where
//! ../shared/data is): a build 44.8 ms, a pan 26.9 ms, a colour 25.6 ms
//! from the kept fields (every 2D render built them before).
//!
//! (Before the progressive preview the first image after a move was the
//! full one. Without the kept brick grid, "fields kept" took 335 ms: the
//! bricks a render samples are mostly the same at any resolution.)

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use kanagawa::params::builtin_preset;
use kanagawa::pipeline::{
    FieldCache, FieldReuse, Framing, RenderOptions, RenderTarget, particle_bounds,
    render_frame_with,
};
use kanagawa::scenes::{cache_key, default_cache_dir, scene};
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};
use kanagawa::session::Detail;
use kanagawa::state::VisualTimeline;

const VIEWPORT: (u32, u32) = (904, 655);

/// One render through `render_frame_with` with `cache`, as the preview
/// worker does (visual state version 0); how long it took.
#[allow(clippy::too_many_arguments)]
fn timed_render(
    sim: &Simulation,
    index: usize,
    visual: &kanagawa::state::VisualFrame,
    params: &kanagawa::params::Params,
    target: &RenderTarget,
    size: (u32, u32),
    cache: &mut FieldCache,
    any_eye: bool,
) -> Duration {
    let t = Instant::now();
    let frame = render_frame_with(
        sim,
        index,
        visual,
        params,
        target,
        size,
        RenderOptions {
            reuse: Some(FieldReuse {
                cache,
                state: 0,
                any_eye,
            }),
            ..Default::default()
        },
    )
    .expect("render")
    .expect("not cancelled");
    std::hint::black_box(frame.image);
    t.elapsed()
}

/// 2D, where ../shared/data is: a real 16K SPlisHSPlasH frame
/// (dambreak2d16k frame 41, wave-2d) at 904×655, its fields built, then a
/// pan and a colour change from the fields kept (before the 2D field cache
/// every render built them).
fn plane_rows(runs: usize) -> Vec<(String, Vec<Duration>)> {
    let dir = std::path::Path::new("../shared/data/splishsplash/dambreak2d16k/partio");
    if !dir.is_dir() {
        eprintln!("note: {} is missing: no 2D rows", dir.display());
        return Vec::new();
    }
    let sim = Arc::new(Simulation::open(dir, SimulationOptions::default()).expect("dambreak2d16k"));
    let preset = builtin_preset("wave-2d").expect("shipped preset");
    let params = preset.params(Dimension::Two);
    let index = 40;
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    timeline
        .compute_until(index, &AtomicBool::new(false), |_, _| {})
        .expect("state");
    let visual = timeline.get(index).expect("state");
    let view = |dx: f32| kanagawa::render::View2D {
        min: glam::Vec2::new(-1.55 + dx, -0.05),
        max: glam::Vec2::new(1.55 + dx, 2.195),
    };
    let render = |cache: &mut FieldCache, p: &kanagawa::params::Params, dx: f32| {
        let target = RenderTarget {
            framing: Framing::Plane(view(dx)),
            device: Default::default(),
        };
        timed_render(&sim, index, &visual, p, &target, VIEWPORT, cache, false)
    };

    let (mut built, mut panned, mut recoloured) = (Vec::new(), Vec::new(), Vec::new());
    let (mut key_colour, mut key_shape) = (Vec::new(), Vec::new());
    // Keyed as an artist would drag a key of the frame's values: the water
    // colour (fields kept) and the droplet size (fields built again).
    let keyed = |k: usize| {
        use kanagawa::params::{ParamValue, Rgba};
        let mut p = params.clone();
        let n = sim.frame_number(index);
        let keys = &mut p.keys;
        keys.set("water_fill", 1, ParamValue::Color(Rgba::rgb(10, 40, 90)))
            .expect("a key");
        keys.set(
            "water_fill",
            n,
            ParamValue::Color(Rgba::rgb(20 * k as u8, 90, 160)),
        )
        .expect("a key");
        keys.set("droplet_size", 1, ParamValue::Float(1.0))
            .expect("a key");
        p
    };
    for k in 1..=runs {
        let mut cache = FieldCache::new();
        built.push(render(&mut cache, &params, 0.0));
        panned.push(render(&mut cache, &params, 0.01 * k as f32));
        let mut p = params.clone();
        p.water_fill = kanagawa::params::Rgba::rgb(20 * k as u8, 90, 160);
        recoloured.push(render(&mut cache, &p, 0.01 * k as f32));
        let mut p = keyed(k);
        key_colour.push(render(&mut cache, &p, 0.01 * k as f32));
        let n = sim.frame_number(index);
        p.keys
            .set(
                "droplet_size",
                n,
                kanagawa::params::ParamValue::Float(1.0 + 0.05 * k as f32),
            )
            .expect("a key");
        key_shape.push(render(&mut cache, &p, 0.01 * k as f32));
    }
    let (w, h) = VIEWPORT;
    vec![
        (format!("2D 16K {w}×{h}, fields built"), built),
        (format!("2D 16K {w}×{h}, panned (fields kept)"), panned),
        (format!("2D 16K {w}×{h}, colour changed"), recoloured),
        (format!("2D 16K {w}×{h}, colour key dragged"), key_colour),
        (
            format!("2D 16K {w}×{h}, droplet size key dragged"),
            key_shape,
        ),
    ]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 3 } else { 5 };
    let spec = scene("wave-3d", Some(190_000), 1)
        .expect("built-in scene")
        .with_seconds(0.12);
    let dir = default_cache_dir().join(cache_key(&spec));
    if !dir.is_dir() {
        eprintln!(
            "note: {} is missing; make it with `kanagawa simulate wave-3d --particles 190000 --seconds 0.12`",
            dir.display()
        );
        return;
    }
    let sim = Arc::new(Simulation::open(&dir, SimulationOptions::default()).expect("wave-3d"));
    let preset = builtin_preset("wave-3d").expect("shipped preset");
    let params = preset.params(Dimension::Three);
    let index = sim.len() - 1;
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    let never = AtomicBool::new(false);
    timeline
        .compute_until(index, &never, |_, _| {})
        .expect("state");
    let visual = timeline.get(index).expect("state");
    let (min, max) = particle_bounds(&sim, 0..sim.len()).expect("bounds");
    let target = RenderTarget {
        framing: Framing::Space { min, max },
        device: Default::default(),
    };
    let particles = sim.frame(index).expect("frame").len();
    let coarse = Detail::Coarse.size(VIEWPORT.0, VIEWPORT.1);

    // The image before the move fills the cache (and warms up).
    let mut cache = FieldCache::new();
    let render = |cache: &mut FieldCache, yaw: f32, size: (u32, u32), any_eye: bool| {
        let mut p = params.clone();
        p.camera_yaw = yaw;
        timed_render(&sim, index, &visual, &p, &target, size, cache, any_eye)
    };

    let before = params.camera_yaw;
    let first = render(&mut cache, before, VIEWPORT, false);
    let render_with = |cache: &mut FieldCache, p: &kanagawa::params::Params, size: (u32, u32)| {
        timed_render(&sim, index, &visual, p, &target, size, cache, false)
    };

    let mut rows: Vec<(String, Vec<Duration>)> = Vec::new();
    let mut kept = Vec::new();
    let mut dragged = Vec::new();
    let mut rebuilt = Vec::new();
    let mut full = Vec::new();
    for k in 1..=runs {
        let yaw = before + 8.0 * k as f32;
        // Coarse from the fields (and bricks) of the full image before the move.
        let mut moved = FieldCache::new();
        render(&mut moved, before, VIEWPORT, false);
        kept.push(render(&mut moved, yaw, coarse, true));
        dragged.push(render(&mut moved, yaw + 2.0, coarse, true));
        let mut empty = FieldCache::new();
        rebuilt.push(render(&mut empty, yaw, coarse, false));
        full.push(render(&mut moved, yaw, VIEWPORT, false));
    }
    rows.push((
        format!("coarse {}×{}, fields kept", coarse.0, coarse.1),
        kept,
    ));
    rows.push(("  next coarse of the drag (2° on)".into(), dragged));
    rows.push((
        format!("coarse {}×{}, fields rebuilt", coarse.0, coarse.1),
        rebuilt,
    ));
    rows.push((
        format!("full {}×{}, fields rebuilt", VIEWPORT.0, VIEWPORT.1),
        full,
    ));
    // A colour changed at the same camera (a colour control, a palette
    // taken from a picture): the full image from the kept fields.
    let mut recoloured = Vec::new();
    for k in 1..=runs {
        let mut kept = FieldCache::new();
        render_with(&mut kept, &params, VIEWPORT);
        let mut p = params.clone();
        p.water_fill = kanagawa::params::Rgba::rgb(20 * k as u8, 90, 160);
        p.background = kanagawa::params::Rgba::rgb(240, 230, 200 + k as u8);
        recoloured.push(render_with(&mut kept, &p, VIEWPORT));
    }
    rows.push((
        format!("full {}×{}, colours changed", VIEWPORT.0, VIEWPORT.1),
        recoloured,
    ));

    let plane = plane_rows(runs);
    println!(
        "\nwave-3d, {} particles (frame {} of {}), {} threads; first full image {:.0} ms",
        particles,
        index + 1,
        sim.len(),
        rayon::current_num_threads(),
        ms(first)
    );
    println!(
        "{:<40} {:>10} {:>10} {:>10}",
        "case", "median ms", "min ms", "max ms"
    );
    println!("{}", "-".repeat(74));
    for (case, mut samples) in rows.into_iter().chain(plane) {
        samples.sort();
        println!(
            "{:<40} {:>10.1} {:>10.1} {:>10.1}",
            case,
            ms(samples[samples.len() / 2]),
            ms(samples[0]),
            ms(samples[samples.len() - 1])
        );
    }
}
