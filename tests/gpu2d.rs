//! The GPU 2D renderer against its reference, the CPU renderer: every
//! shader compiles with naga, the GPU structs have the shader's layout, and
//! the same frames render to the same images within a small tolerance
//! (per channel ≤ 2, at most 0.5% of the pixels beyond it).
//!
//! Without a GPU adapter the image tests print a note and pass — except
//! with CI=true, where they fail: CI runs them on lavapipe
//! (`mesa-vulkan-drivers`), it must not skip them.

mod common;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use glam::{Vec2, Vec3};
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::params::{BubbleBlend, Params, StreakPlacement, builtin_preset};
use kanagawa::render::gpu::{AdapterPreference, GpuError};
use kanagawa::render::gpu2d::GpuRenderer2D;
use kanagawa::render::{
    FrameRenderer, GpuFailure, RenderFailure, RenderRequest, RgbaImage, View2D, gpu_data,
};
use kanagawa::render::{gpu2d, gpu3d};
use kanagawa::sequence::{Dimension, ParticleFrame, Simulation, SimulationOptions, bounding_box};
use kanagawa::state::ParticleState;

use common::scenes::{R, frame, small_scene, visual};
use wgpu::naga;

/// Per-channel tolerance and the share of pixels allowed beyond it.
const TOLERANCE: u8 = 2;
const MAX_SHARE: f64 = 0.005;

/// One renderer for the whole test binary (opening lavapipe and compiling
/// the pipeline takes a while); `None`, with a note, when there is no
/// adapter — a failure under CI=true.
fn renderer() -> Option<MutexGuard<'static, GpuRenderer2D>> {
    static RENDERER: OnceLock<Option<Mutex<GpuRenderer2D>>> = OnceLock::new();
    let slot =
        RENDERER.get_or_init(
            || match GpuRenderer2D::with_preference(AdapterPreference::Cpu) {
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
/// tolerance, writing expected | diff | actual.
fn assert_gpu_matches_cpu(
    name: &str,
    field: &FrameField,
    params: &Params,
    width: u32,
    height: u32,
    view: View2D,
) {
    let Some(gpu) = renderer() else { return };
    let t = std::time::Instant::now();
    let request = RenderRequest::plane(field, params, (width, height), view);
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
    // The background alone would hide a blank GPU image: something is drawn.
    let background = expected.pixel(0, 0);
    assert!(
        expected.pixels.chunks_exact(4).any(|p| p != background),
        "{name}: the CPU image is empty"
    );
    if let Err(message) = common::images::compare(&expected, &actual, TOLERANCE, MAX_SHARE) {
        let out = common::images::write_strip(&expected, &actual, "kanagawa-gpu2d", name);
        panic!("{name}: {message}; see {}", out.display());
    }
}

fn small_field() -> (FrameField, Params) {
    let (now, history, visual, params) = small_scene();
    let shapes = build_shapes(ShapeInput {
        frame: &now,
        visual: &visual,
        history: &history,
        params: &params,
        radius: R,
        dimension: Dimension::Two,
        view: None,
    });
    (FrameField::new(shapes, R, Dimension::Two), params)
}

#[test]
fn every_shader_parses_and_validates_with_naga() {
    // Each renderer's module is the shared fields followed by its own file.
    let modules = [
        ("render2d (fields.wgsl + render2d.wgsl)", gpu2d::SHADER),
        ("render3d (fields.wgsl + render3d.wgsl)", gpu3d::SHADER),
    ];
    for (name, source) in modules {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(source, name)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string_with_path(source, name)));
    }
    // Every file in shaders/ is part of one of them.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "wgsl") {
            continue;
        }
        let source = std::fs::read_to_string(&path).unwrap();
        assert!(
            modules.iter().any(|(_, m)| m.contains(&source)),
            "{} is in no renderer's module",
            path.display()
        );
    }
}

/// The members of a WGSL struct, (name, offset), and its size.
fn wgsl_struct(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    module
        .types
        .iter()
        .find_map(|(_, ty)| match &ty.inner {
            naga::TypeInner::Struct { members, span } if ty.name.as_deref() == Some(name) => {
                Some((
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                        .collect(),
                    *span,
                ))
            }
            _ => None,
        })
        .unwrap_or_else(|| panic!("no struct {name} in the shader"))
}

/// Asserts that a Rust struct has the WGSL struct's size and, field by
/// field, its member names and offsets.
macro_rules! assert_layout {
    ($module:expr, $ty:ident, [$($field:ident),* $(,)?]) => {{
        let (members, span) = wgsl_struct($module, stringify!($ty));
        assert_eq!(
            span as usize,
            size_of::<gpu_data::$ty>(),
            "size of {}",
            stringify!($ty)
        );
        let rust: Vec<(String, u32)> = vec![$(
            (stringify!($field).to_string(), std::mem::offset_of!(gpu_data::$ty, $field) as u32)
        ),*];
        assert_eq!(rust, members, "fields and offsets of {}", stringify!($ty));
    }};
}

#[test]
fn gpu_structs_have_the_shader_layout() {
    let module = naga::front::wgsl::parse_str(kanagawa::render::gpu2d::SHADER).unwrap();
    assert_layout!(
        &module,
        FrameUniforms,
        [
            origin,
            inv_cell,
            dims,
            droplet_phi_max,
            view_min,
            view_max,
            width,
            height,
            pixel,
            half_width,
            disc_base,
            bubble_base,
            bubbles_solid,
            bubble_blend,
            streak_strength,
            streak_opacity,
            streak_over,
            body_base,
            body_support,
            body_radius,
            body_enabled,
            premultiply,
            background,
            water_fill,
            water_line,
            bubble_fill,
            bubble_line,
            foam_fill,
            foam_line,
            streak_color,
            srgb_thresholds,
        ]
    );
    assert_layout!(&module, Point, [center, reach]);
    assert_layout!(
        &module,
        Chunk,
        [
            min, droplet, max, first_node, node_count, _pad0, _pad1, _pad2
        ]
    );
    assert_layout!(
        &module,
        Ring,
        [
            center, r_e, along, r_o, up, phi_min, phi_max, offset, asymmetric, _pad
        ]
    );
    assert_layout!(
        &module,
        Blob,
        [center, radius, axis, k, phi_max, stretch, _pad0, _pad1]
    );
    assert_layout!(
        &module,
        StreakSource,
        [center, air, axis, inv_radius, stretch, _pad0, _pad1, _pad2]
    );
}

#[test]
fn gpu_3d_structs_have_the_shader_layout() {
    let module = naga::front::wgsl::parse_str(gpu3d::SHADER).unwrap();
    assert_layout!(
        &module,
        View3D,
        [
            eye,
            pixel_angle,
            right,
            tan_half,
            up,
            aspect,
            backward,
            inv_aa,
            width,
            height,
            samples_x,
            samples_y,
            aa,
            drawn,
            start_inside,
            under_water,
            grid_min,
            cell,
            grid_max,
            spacing,
            grid_inv_cell,
            cell_class_base,
            lattice_slot_base,
            lattice_cells_base,
            lattice_n,
            lattice_slots,
            lattice_bound_base,
            lattice_spacing,
            body_lattice,
            air_base,
            air_starts_base,
            air_state_base,
            air_count,
            lattice_sheet_bridge,
            _pad1,
            _pad2,
            air_origin,
            air_inv_cell,
            air_dims,
            air_reach,
            pattern_up,
            pattern_ce,
            pattern_e1,
            pattern_tolerance,
            pattern_e2,
            crest_falloff,
            band_axis,
            band_frequency,
            pattern_weights,
            hard_cutoff,
            pattern_water,
            pattern,
            crest_colour,
            ambient,
            wall_a,
            specular,
            wall_b,
            shininess,
            light,
            toon_bands,
            water,
            bubble_opacity,
            foam,
            half_width,
            bubble,
            depth_jump,
            background,
            water_line,
            foam_line,
            silhouettes,
            _pad3,
            _pad4,
            _pad5,
        ]
    );
    assert_layout!(&module, SampleOut, [colour, depth, surface]);
}

#[test]
fn the_small_all_effects_frame_matches_the_cpu_renderer() {
    let (field, params) = small_field();
    let view = View2D::fit(
        Vec2::new(-0.22, -0.17),
        Vec2::new(0.22, 0.17),
        0.02,
        160,
        120,
    );
    assert_gpu_matches_cpu("small_frame", &field, &params, 160, 120, view);
    // And at a finer resolution, where the contours are many pixels long.
    let view = View2D::fit(
        Vec2::new(-0.22, -0.17),
        Vec2::new(0.22, 0.17),
        0.02,
        640,
        480,
    );
    assert_gpu_matches_cpu("small_frame_640", &field, &params, 640, 480, view);
}

/// A fountain-like frame: a resting pool and a jet of fast droplets on
/// ballistic arcs, with the long curved tails of the fountain-2d preset.
fn fountain_field() -> (FrameField, Params) {
    let params = builtin_preset("fountain-2d")
        .unwrap()
        .params(Dimension::Two);
    let mut rng = common::Rng::new(5);
    let pool = common::lattice(Vec3::new(-0.6, -0.3, 0.0), 60, 12, 1, R);
    let g = Vec3::new(0.0, -9.81, 0.0);
    let jet: Vec<(Vec3, Vec3, f32)> = (0..600)
        .map(|_| {
            let speed = rng.range(2.5, 4.0);
            let angle = rng.range(1.1, 1.4);
            let launch = Vec3::new(rng.range(-0.03, 0.03), -0.05, 0.0);
            let age = rng.range(0.05, 0.6);
            (
                launch,
                Vec3::new(angle.cos(), angle.sin(), 0.0) * speed,
                age,
            )
        })
        .collect();
    let frame_at = |k: usize| {
        let t = -0.02 * k as f32;
        let mut positions = pool.clone();
        let mut velocities = vec![Vec3::ZERO; positions.len()];
        for (p0, v0, age) in &jet {
            let s = (age + t).max(0.0);
            positions.push(*p0 + *v0 * s + 0.5 * g * s * s);
            velocities.push(*v0 + g * s);
        }
        frame(&positions, &velocities, t)
    };
    let now = frame_at(0);
    let history: Vec<Arc<ParticleFrame>> = (1..=params.history_frames as usize)
        .map(|k| Arc::new(frame_at(k)))
        .collect();
    let n = now.len();
    let mut visual = visual(&vec![ParticleState::Droplet; n], &vec![0.0; n]);
    // The jet is spray (few neighbours), the pool a water body.
    for mu in &mut visual.mu[pool.len()..] {
        *mu = 0.3;
    }
    let shapes = build_shapes(ShapeInput {
        frame: &now,
        visual: &visual,
        history: &history,
        params: &params,
        radius: R,
        dimension: Dimension::Two,
        view: None,
    });
    assert!(
        shapes.chunks.len() > 1000,
        "the jet's droplets have tails ({} chunks)",
        shapes.chunks.len()
    );
    (FrameField::new(shapes, R, Dimension::Two), params)
}

fn view_around(positions: &[Vec3], width: u32, height: u32) -> View2D {
    view_around_radius(positions, R, width, height)
}

/// The view of `positions` grown by 2 `r`, with a 3% margin.
fn view_around_radius(positions: &[Vec3], r: f32, width: u32, height: u32) -> View2D {
    let (lo, hi) = bounding_box(positions);
    View2D::fit(
        lo.truncate() - Vec2::splat(2.0 * r),
        hi.truncate() + Vec2::splat(2.0 * r),
        0.03,
        width,
        height,
    )
}

#[test]
fn a_fountain_frame_with_long_tails_matches_the_cpu_renderer() {
    let (field, params) = fountain_field();
    let (w, h) = (640, 360);
    let centres: Vec<Vec3> = field.shapes.nodes.iter().map(|n| n.center).collect();
    assert_gpu_matches_cpu(
        "fountain",
        &field,
        &params,
        w,
        h,
        view_around(&centres, w, h),
    );
}

/// A cloud of bubbles in a pool with foam on top and streaks, drawn with
/// the other choices: bubbles by max, the streak under.
#[test]
fn bubbles_foam_and_streak_under_match_the_cpu_renderer() {
    let mut params = Params::defaults(Dimension::Two);
    params.bubble_blend = BubbleBlend::Max;
    params.streak_placement = StreakPlacement::Under;
    params.streak_from_foam = true;
    let mut rng = common::Rng::new(9);
    let positions = common::lattice(Vec3::new(-0.3, -0.2, 0.0), 30, 20, 1, R);
    let n = positions.len();
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    for i in 0..n {
        let top = i / 30 >= 18;
        let u = rng.unit();
        if top && u < 0.4 {
            states[i] = ParticleState::Foam;
            air[i] = rng.range(0.0, 1.0);
        } else if !top && u < 0.08 {
            states[i] = ParticleState::Bubble;
            air[i] = rng.range(0.2, 1.5);
        }
    }
    let velocities: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.range(-0.5, 0.5), rng.range(-0.2, 0.8), 0.0))
        .collect();
    let now = frame(&positions, &velocities, 0.0);
    let shapes = build_shapes(ShapeInput {
        frame: &now,
        visual: &visual(&states, &air),
        history: &[],
        params: &params,
        radius: R,
        dimension: Dimension::Two,
        view: None,
    });
    assert!(!shapes.bubbles.is_empty() && !shapes.foam.is_empty() && !shapes.streak.is_empty());
    let field = FrameField::new(shapes, R, Dimension::Two);
    let (w, h) = (480, 320);
    assert_gpu_matches_cpu(
        "bubbles_foam",
        &field,
        &params,
        w,
        h,
        view_around(&positions, w, h),
    );
}

/// A 3D field drawn by the 2D renderer (its z = 0 slice): a 3D grid of
/// cells and solid, stretched bubbles, which 2D frames never have.
#[test]
fn a_slice_of_a_3d_field_with_solid_bubbles_matches_the_cpu_renderer() {
    let params = Params::defaults(Dimension::Three);
    let positions = common::lattice(Vec3::new(-0.2, -0.1, -0.03), 20, 10, 4, R);
    let n = positions.len();
    let mut rng = common::Rng::new(3);
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    for i in 0..n {
        if rng.unit() < 0.1 {
            states[i] = ParticleState::Bubble;
            air[i] = rng.range(0.3, 1.2);
        }
    }
    let velocities: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.range(-2.0, 2.0), rng.range(-1.0, 1.0), 0.0))
        .collect();
    let ids: Vec<i64> = (0..n as i64).collect();
    let now = ParticleFrame::from_raw(
        &common::raw_frame(&positions, &velocities, &ids),
        0,
        0.0,
        Dimension::Three,
    )
    .unwrap();
    let shapes = build_shapes(ShapeInput {
        frame: &now,
        visual: &visual(&states, &air),
        history: &[],
        params: &params,
        radius: R,
        dimension: Dimension::Three,
        view: None,
    });
    assert!(!shapes.bubbles.is_empty());
    let field = FrameField::new(shapes, R, Dimension::Three);
    assert!(field.index.dims().z > 1);
    let (w, h) = (320, 200);
    assert_gpu_matches_cpu(
        "slice_3d",
        &field,
        &params,
        w,
        h,
        view_around(&positions, w, h),
    );
}

fn dambreak2d(data: &Path) -> Arc<Simulation> {
    Arc::new(
        Simulation::open(
            &data.join("splishsplash/dambreak2d/partio"),
            SimulationOptions::default(),
        )
        .unwrap(),
    )
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn a_dambreak2d_frame_with_wave_2d_matches_the_cpu_renderer() {
    let data = require_data!();
    if renderer().is_none() {
        return;
    }
    let sim = dambreak2d(&data);
    let preset = builtin_preset("wave-2d").unwrap();
    // While the wave breaks: carved crests and their streak.
    let index = 45.min(sim.len() - 1);
    let (params, field) = common::preset_field_at(&sim, &preset, index);
    assert!(
        !field.shapes.concave.is_empty(),
        "frame {index} has concave crests"
    );
    let positions = sim.frame(index).unwrap().positions.clone();
    let (w, h) = (640, 360);
    let view = view_around_radius(&positions, sim.radius(), w, h);
    // The water body is drawn through the body surface, with free droplets beside it.
    assert!(field.shapes.body_kernel.is_some() && field.shapes.body.len() > 1000);
    assert!(!field.shapes.discs.is_empty());
    assert_gpu_matches_cpu("dambreak2d_wave", &field, &params, w, h, view);
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn coarse_visual_particles_match_the_cpu_renderer() {
    let data = require_data!();
    if renderer().is_none() {
        return;
    }
    let sim = dambreak2d(&data);
    let preset = builtin_preset("wave-2d").unwrap();
    let mut params = preset.params(sim.dimension());
    params.effect_radius = 2.0;
    let index = 45.min(sim.len() - 1);
    let mut timeline = kanagawa::state::VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    timeline
        .compute_until(index, &std::sync::atomic::AtomicBool::new(false), |_, _| {})
        .unwrap();
    let visual = timeline.get(index).unwrap();
    assert!(visual.coarse.is_some());
    let field = kanagawa::pipeline::frame_field(&sim, index, &visual, &params, None).unwrap();
    let positions = sim.frame(index).unwrap().positions.clone();
    let (w, h) = (640, 360);
    let view = view_around_radius(&positions, sim.radius(), w, h);
    assert!(field.shapes.body_kernel.is_some() && field.shapes.body.len() > 100);
    assert_gpu_matches_cpu("dambreak2d_coarse", &field, &params, w, h, view);
}

#[test]
fn buffers_are_reused_and_regrown_between_frames() {
    let Some(gpu) = renderer() else { return };
    let (small, params) = small_field();
    let (fountain, fountain_params) = fountain_field();
    let view = View2D::fit(Vec2::new(-0.22, -0.17), Vec2::new(0.22, 0.17), 0.02, 96, 64);
    // Small, then larger (buffers grow), then small again (kept, not stale).
    let small_request = RenderRequest::plane(&small, &params, (96, 64), view);
    let a = common::pixels(gpu.render(&small_request));
    let centres: Vec<Vec3> = fountain.shapes.nodes.iter().map(|n| n.center).collect();
    let big_view = view_around(&centres, 320, 180);
    let big_request = RenderRequest::plane(&fountain, &fountain_params, (320, 180), big_view);
    let b = common::pixels(gpu.render(&big_request));
    let c = common::pixels(gpu.render(&small_request));
    assert_eq!(a, c);
    let expected = common::cpu_image(&big_request);
    common::images::compare(&expected, &b, TOLERANCE, MAX_SHARE).unwrap();
    // An empty frame is the background.
    let empty = FrameField::new(Default::default(), R, Dimension::Two);
    let empty_request = RenderRequest::plane(&empty, &params, (8, 8), view);
    let image = common::pixels(gpu.render(&empty_request));
    assert_eq!(image, common::cpu_image(&empty_request));
    let no_width = RenderRequest::plane(&small, &params, (0, 5), view);
    assert_eq!(common::pixels(gpu.render(&no_width)).width, 0);
}

#[test]
fn a_frame_beyond_the_binding_limit_is_a_clear_error() {
    if renderer().is_none() {
        return;
    }
    // A device that binds at most 1 MiB per storage buffer.
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(
        &instance, None,
    ))
    .unwrap();
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: 1 << 20,
        ..adapter.limits()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("small limits"),
        required_limits: limits,
        ..Default::default()
    }))
    .unwrap();
    let gpu = GpuRenderer2D::from_device(device, queue).unwrap();
    let (field, params) = small_field();
    let view = View2D::fit(Vec2::splat(-0.2), Vec2::splat(0.2), 0.0, 1280, 720);
    let too_large = GpuError::BufferTooLarge {
        what: "output pixels",
        bytes: 1280 * 720 * 4,
        limit: 1 << 20,
    };
    match gpu.render(&RenderRequest::plane(&field, &params, (1280, 720), view)) {
        Err(RenderFailure::Gpu(GpuFailure::Gpu(message))) => {
            assert_eq!(message, too_large.to_string());
            assert!(message.contains("output pixels"), "{message}");
        }
        Err(other) => panic!("expected BufferTooLarge, got {other}"),
        Ok(_) => panic!("expected BufferTooLarge, got an image"),
    }
    // Within the limit the same renderer works.
    let small_view = View2D::fit(Vec2::splat(-0.2), Vec2::splat(0.2), 0.0, 160, 120);
    let small_request = RenderRequest::plane(&field, &params, (160, 120), small_view);
    let image: RgbaImage = common::pixels(gpu.render(&small_request));
    assert_eq!(image.width, 160);
}
