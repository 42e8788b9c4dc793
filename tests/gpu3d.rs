//! The GPU 3D renderer against its reference, the CPU ray caster: the same
//! frames render to the same images within a tolerance (per channel ≤ 4 on
//! at least 99% of the pixels) — a frame with every effect, a synthetic
//! breaking wave, bubbles seen from under water, foam on a pool, a real
//! dambreak3d frame with `wave-3d` — and the image left on the device is
//! the one read back, and buffers kept between frames draw as fresh ones.
//! (The naga validation and the struct layouts are in
//! `tests/gpu2d.rs`, beside the 2D shader's.)
//!
//! Without a GPU adapter the tests print a note and pass — except with
//! CI=true, where they fail: CI runs them on lavapipe
//! (`mesa-vulkan-drivers`), it must not skip them.

mod common;

use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use glam::Vec3;
use kanagawa::fields::FrameField;
use kanagawa::params::{Params, Rgba, builtin_preset};
use kanagawa::render::gpu::{self, AdapterPreference};
use kanagawa::render::{
    AirIndex, Camera, FrameRenderer, GpuRenderer3D, RenderOutput, RenderRequest, RgbaImage,
};
use kanagawa::sequence::Dimension;
use kanagawa::state::ParticleState;

use common::scene3d::{R, Scene, frame, slab, small_camera, small_params, small_scene, visual};

/// Per-channel tolerance and the share of pixels allowed beyond it.
const TOLERANCE: u8 = 4;
const MAX_SHARE: f64 = 0.01;

/// One renderer for the whole test binary; `None`, with a note, when there
/// is no adapter — a failure under CI=true.
fn renderer() -> Option<MutexGuard<'static, GpuRenderer3D>> {
    static RENDERER: OnceLock<Option<Mutex<GpuRenderer3D>>> = OnceLock::new();
    let slot =
        RENDERER.get_or_init(
            || match GpuRenderer3D::with_preference(AdapterPreference::Cpu) {
                Ok(r) => {
                    if let Some(info) = r.adapter_info() {
                        eprintln!(
                            "GPU adapter: {} ({:?}, {:?})",
                            info.name, info.device_type, info.backend
                        );
                    }
                    Some(Mutex::new(r))
                }
                Err(e) => {
                    assert!(
                        !common::ci(),
                        "CI=true but no GPU adapter: {e} (install mesa-vulkan-drivers for lavapipe)"
                    );
                    eprintln!("note: no GPU adapter ({e}); skipping a GPU test");
                    None
                }
            },
        );
    slot.as_ref()
        .map(|m| m.lock().unwrap_or_else(|e| e.into_inner()))
}

/// Renders on both paths, prints how they differ and fails beyond the
/// tolerance, writing expected | diff | actual. Returns the GPU image.
fn assert_gpu_matches_cpu(
    name: &str,
    field: &FrameField,
    air: &AirIndex,
    params: &Params,
    camera: &Camera,
    (width, height): (u32, u32),
) -> Option<RgbaImage> {
    let gpu = renderer()?;
    let t = std::time::Instant::now();
    let request = RenderRequest::space(field, params, (width, height), camera, air);
    let expected = common::cpu_image(&request);
    let cpu_time = t.elapsed();
    let t = std::time::Instant::now();
    let actual = common::pixels(gpu.render(&request));
    let gpu_time = t.elapsed();
    let d = common::images::difference(&expected, &actual, TOLERANCE);
    println!(
        "{name} {width}×{height}: max channel difference {}; {} of {} pixels differ at all, \
         {} by more than {TOLERANCE} (CPU {:.1} ms, GPU {:.1} ms)",
        d.max_channel,
        d.any,
        d.pixels,
        d.beyond,
        cpu_time.as_secs_f64() * 1e3,
        gpu_time.as_secs_f64() * 1e3,
    );
    let background = expected.pixel(0, 0);
    let drawn = expected
        .pixels
        .chunks_exact(4)
        .filter(|p| *p != background)
        .count();
    assert!(
        drawn > expected.pixels.len() / 4 / 20,
        "{name}: the CPU image shows almost nothing ({drawn} pixels)"
    );
    if std::env::var_os("KANAGAWA_TEST_IMAGES").is_some() {
        let out = common::images::write_strip(&expected, &actual, "kanagawa-gpu3d", name);
        println!("{name}: expected | diff | actual in {}", out.display());
    }
    if let Err(message) = common::images::compare(&expected, &actual, TOLERANCE, MAX_SHARE) {
        let out = common::images::write_strip(&expected, &actual, "kanagawa-gpu3d", name);
        panic!("{name}: {message}; see {}", out.display());
    }
    Some(actual)
}

#[test]
fn the_small_all_effects_frame_matches_the_cpu_renderer() {
    let scene = small_scene();
    let (params, camera) = (small_params(), small_camera());
    let (field, air) = scene.field(&params, &camera);
    assert!(!field.shapes.concave.is_empty() && !field.shapes.foam.is_empty());
    assert_gpu_matches_cpu("small", &field, &air, &params, &camera, (200, 150));
}

/// A pool with a breaking wave: a ridge of water leaning forward, its lip
/// concave and carrying air, air under its face (bubbles), foam on top,
/// with velocities so the droplets stretch and the crests are asymmetric.
fn wave_scene() -> Scene {
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    let (nx, nz) = (36, 10);
    for i in 0..nx {
        let x = (i as f32 - nx as f32 / 2.0) * 2.0 * R;
        // Height of the ridge, leaning to +x.
        let s = x / (0.12);
        let height = 3 + (9.0 * (-(s - 0.3) * (s - 0.3) * 4.0).exp()) as usize;
        for k in 0..nz {
            let z = (k as f32 - nz as f32 / 2.0) * 2.0 * R;
            for j in 0..height {
                let lean = 0.004 * (j as f32).powi(2) * R / R;
                positions.push(Vec3::new(x + lean, j as f32 * 2.0 * R, z));
                velocities.push(Vec3::new(0.8 + 0.1 * j as f32, 0.0, 0.0));
            }
        }
    }
    let n = positions.len();
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    let top = positions.iter().fold(f32::MIN, |t, p| t.max(p.y));
    for i in 0..n {
        let p = positions[i];
        if p.y >= top - 2.5 * R {
            states[i] = ParticleState::Concave;
            air[i] = 0.9;
        } else if p.y > 6.0 * R && p.y < 9.0 * R && p.x > 0.02 {
            states[i] = ParticleState::Bubble;
            air[i] = 0.6;
        }
    }
    // Foam floating on the low water behind the wave.
    for k in 0..4 {
        positions.push(Vec3::new(-0.2 + 0.03 * k as f32, 5.5 * R, 0.01 * k as f32));
        velocities.push(Vec3::X * 0.2);
        states.push(ParticleState::Foam);
        air.push(0.7);
    }
    let now = frame(&positions, &velocities, 0.0);
    let history = (1..=4)
        .map(|k| {
            let p: Vec<Vec3> = positions
                .iter()
                .zip(&velocities)
                .map(|(p, v)| *p - *v * 0.01 * k as f32)
                .collect();
            Arc::new(frame(&p, &velocities, -0.01 * k as f32))
        })
        .collect();
    Scene {
        now,
        history,
        visual: visual(&states, &air),
    }
}

/// The camera on [`wave_scene`]: from the front, a little above.
fn wave_camera() -> Camera {
    Camera {
        target: Vec3::new(0.0, 0.08, 0.0),
        yaw_deg: 35.0,
        pitch_deg: 20.0,
        distance: 1.1,
        fov_y_deg: 40.0,
    }
}

#[test]
fn a_synthetic_breaking_wave_matches_the_cpu_renderer() {
    let scene = wave_scene();
    let params = builtin_preset("wave-3d").unwrap().params(Dimension::Three);
    let camera = wave_camera();
    let (field, air) = scene.field(&params, &camera);
    assert!(!field.shapes.concave.is_empty());
    assert_gpu_matches_cpu("wave", &field, &air, &params, &camera, (240, 160));
}

#[test]
fn bubbles_seen_from_under_water_match_the_cpu_renderer() {
    let positions = slab(12, 12, 12);
    let n = positions.len();
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    let mut rng = common::Rng::new(11);
    for i in 0..n {
        if rng.unit() < 0.04 {
            states[i] = ParticleState::Bubble;
            air[i] = rng.range(0.4, 1.0);
        }
    }
    let scene = Scene::still(&positions, &states, &air);
    let mut params = builtin_preset("wave-3d").unwrap().params(Dimension::Three);
    params.bubble_fill = Rgba::rgb(255, 80, 40);
    params.bubble_opacity = 0.5;
    let camera = Camera {
        target: Vec3::new(0.0, 0.0, 0.0),
        yaw_deg: 20.0,
        pitch_deg: 15.0,
        distance: 4.0 * R,
        fov_y_deg: 70.0,
    };
    let (field, air) = scene.field(&params, &camera);
    assert!(
        field.evaluate(camera.eye()).water.value >= 0.5,
        "the eye is under water"
    );
    let image = assert_gpu_matches_cpu("under_water", &field, &air, &params, &camera, (160, 120));
    if let Some(image) = image {
        let bubbly = image
            .pixels
            .chunks_exact(4)
            .filter(|p| p[0] > 120 && p[0] > p[2] + 40)
            .count();
        assert!(bubbly > 100, "bubble pixels: {bubbly}");
    }
}

/// A vertical sheet (z = 0) torn into strands, as MLS-MPM tears a splash
/// sheet thrown up a wall: dense strands (three columns, members 2 R
/// apart) and sparse ones (two columns, members 5 R apart), 7 R between
/// them, jittered.
fn torn_sheet() -> Vec<Vec3> {
    let mut rng = common::Rng::new(21);
    let mut positions = Vec::new();
    let mut x = -24.0;
    for k in 0..5 {
        let (columns, step) = if k % 2 == 0 { (3, 2.0) } else { (2, 5.0) };
        for c in 0..columns {
            let mut y = -12.0;
            while y <= 12.0 {
                let jitter = Vec3::new(
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                );
                positions.push((Vec3::new(x + step * c as f32, y, 0.0) + jitter) * R);
                y += step;
            }
        }
        x += step * (columns - 1) as f32 + 7.0;
    }
    positions
}

/// The share of the sheet's inner rectangle (3 R in from its strands' ends)
/// that shows the background (within 40 a channel: antialiased slits).
fn torn_sheet_gaps(image: &RgbaImage, camera: &Camera) -> f64 {
    let background = image.pixel(0, 0);
    let (w, h) = (image.width as f32, image.height as f32);
    let project = |p: Vec3| {
        let (right, up, backward) = camera.axes();
        let v = p - camera.eye();
        let depth = -v.dot(backward);
        let tan = (0.5 * camera.fov_y_deg.to_radians()).tan();
        let x = v.dot(right) / (depth * tan * w / h);
        let y = v.dot(up) / (depth * tan);
        (((x + 1.0) * 0.5 * w) as u32, ((1.0 - y) * 0.5 * h) as u32)
    };
    let (x0, y0) = project(Vec3::new(-21.0, 9.0, 0.0) * R);
    let (x1, y1) = project(Vec3::new(21.0, -9.0, 0.0) * R);
    let (mut open, mut all) = (0usize, 0usize);
    for y in y0..y1 {
        for x in x0..x1 {
            all += 1;
            let p = image.pixel(x, y);
            let near = (0..3).all(|c| p[c].abs_diff(background[c]) <= 40);
            open += usize::from(near);
        }
    }
    open as f64 / all as f64
}

#[test]
fn a_torn_sheet_bridged_on_the_cpu_is_bridged_on_the_gpu() {
    let positions = torn_sheet();
    let n = positions.len();
    let mut scene = Scene::still(&positions, &vec![ParticleState::Droplet; n], &vec![0.0; n]);
    scene.visual.body = vec![1.0; n];
    let mut params = builtin_preset("wave-3d").unwrap().params(Dimension::Three);
    let camera = Camera {
        target: Vec3::ZERO,
        yaw_deg: 0.0,
        pitch_deg: 0.0,
        distance: 0.9,
        fov_y_deg: 40.0,
    };
    let size = (200, 150);
    assert!(params.sheet_bridge > 0.0);
    // At the former 6 R kernel, where these slits show without the bridge
    // (a wider kernel closes most of them by itself: at 8 R 1.2% open).
    params.body_smoothing = 6.0;
    let (field, air) = scene.field(&params, &camera);
    let Some(image) = assert_gpu_matches_cpu("torn_sheet", &field, &air, &params, &camera, size)
    else {
        return;
    };
    // The case is the sheet's: measured alike every way the slits show.
    params.sheet_bridge = 0.0;
    let torn = scene.render(
        &params,
        &camera,
        size,
        kanagawa::parallel::Execution::Parallel,
    );
    let (bridged, open) = (
        torn_sheet_gaps(&image, &camera),
        torn_sheet_gaps(&torn, &camera),
    );
    println!(
        "torn sheet: background {:.1}% of its middle bridged, {:.1}% not",
        100.0 * bridged,
        100.0 * open
    );
    assert!(bridged < 0.01 && open > 0.05, "{bridged} {open}");
}

#[test]
fn foam_on_a_pool_matches_the_cpu_renderer() {
    let mut positions = slab(24, 4, 24);
    let n = positions.len();
    let mut rng = common::Rng::new(5);
    for _ in 0..40 {
        positions.push(Vec3::new(
            rng.range(-0.2, 0.2),
            4.5 * R + rng.range(0.0, 2.0 * R),
            rng.range(-0.2, 0.2),
        ));
    }
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    for i in n..positions.len() {
        states[i] = ParticleState::Foam;
        air[i] = rng.range(0.3, 1.0);
    }
    let scene = Scene::still(&positions, &states, &air);
    let mut params = builtin_preset("wave-3d").unwrap().params(Dimension::Three);
    params.foam_fill = Rgba::rgb(250, 250, 250);
    let camera = Camera {
        target: Vec3::ZERO,
        yaw_deg: -30.0,
        pitch_deg: 40.0,
        distance: 0.9,
        fov_y_deg: 40.0,
    };
    let (field, air) = scene.field(&params, &camera);
    assert!(!field.shapes.foam.is_empty());
    assert_gpu_matches_cpu("foam", &field, &air, &params, &camera, (200, 150));
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn a_dambreak3d_frame_with_wave_3d_matches_the_cpu_renderer() {
    let data = require_data!();
    let (sim, index, visual, params) = common::scene3d::dambreak3d_frame(&data, 20);
    let (min, max) = kanagawa::pipeline::particle_bounds(&sim, [index]).unwrap();
    let size = (192, 108);
    let camera = Camera::from_params(&params, min, max, size.0, size.1);
    let (field, air) = common::scene3d::eye_field(&sim, index, &visual, &params, &camera);
    assert_gpu_matches_cpu("dambreak3d", &field, &air, &params, &camera, size);
}

#[test]
fn the_image_left_on_the_device_is_the_one_read_back_premultiplied() {
    let Some(gpu) = renderer() else { return };
    let scene = small_scene();
    let (mut params, camera) = (small_params(), small_camera());
    // A half-transparent background: the texture holds premultiplied colours.
    params.background = Rgba([200, 180, 120, 128]);
    let (field, air) = scene.field(&params, &camera);
    // An odd width: rows are copied one by one into the texture.
    let (w, h) = (101, 37);
    let request = RenderRequest::space(&field, &params, (w, h), &camera, &air);
    let image = common::pixels(gpu.render(&request));
    let on_device = RenderRequest {
        on_device: true,
        ..request
    };
    let Ok(RenderOutput::OnDevice(texture)) = gpu.render(&on_device) else {
        panic!("the image is left on the device");
    };
    assert_eq!((texture.width, texture.height), (w, h));
    let read = gpu::read_texture(gpu.device(), gpu.queue(), &texture.texture).unwrap();
    let expected: Vec<u8> = image
        .pixels
        .chunks_exact(4)
        .flat_map(|p| {
            let a = p[3] as u32;
            let m = |c: u8| ((c as u32 * a + 127) / 255) as u8;
            [m(p[0]), m(p[1]), m(p[2]), p[3]]
        })
        .collect();
    assert!(image.pixels.chunks_exact(4).any(|p| p[3] == 128));
    assert_eq!(read.pixels, expected);
}

#[test]
fn kept_buffers_give_the_images_of_fresh_ones() {
    let Some(gpu) = renderer() else { return };
    let small = small_scene();
    let (small_params, small_camera) = (small_params(), small_camera());
    let (small_field, small_air) = small.field(&small_params, &small_camera);
    let wave = wave_scene();
    let wave_params = builtin_preset("wave-3d").unwrap().params(Dimension::Three);
    let wave_camera = wave_camera();
    let (wave_field, wave_air) = wave.field(&wave_params, &wave_camera);
    let small_request = RenderRequest::space(
        &small_field,
        &small_params,
        (120, 90),
        &small_camera,
        &small_air,
    );
    let wave_request = RenderRequest::space(
        &wave_field,
        &wave_params,
        (240, 160),
        &wave_camera,
        &wave_air,
    );
    // Small (the buffers made), larger (grown), small again (kept larger,
    // holding the wave's data beyond the small frame's), the wave again.
    let a = common::pixels(gpu.render(&small_request));
    let b = common::pixels(gpu.render(&wave_request));
    let c = common::pixels(gpu.render(&small_request));
    let d = common::pixels(gpu.render(&wave_request));
    assert!(a == c, "a small frame after a larger one draws as before");
    assert!(
        b == d,
        "a frame drawn again in kept buffers draws as before"
    );
    let expected = common::cpu_image(&wave_request);
    common::images::compare(&expected, &b, TOLERANCE, MAX_SHARE).unwrap();
}
