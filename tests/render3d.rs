//! The CPU 3D renderer: a resting particle projects to the disc of its
//! sphere, a flat slab seen from above is evenly lit and its top is crest or
//! elsewhere, a wall with air gets bands, bubbles show only from under
//! water, rendering is deterministic and independent of threads, a small
//! fixed frame matches its reviewed golden image, and a real dam-break
//! frame renders.

mod common;

use common::scene3d::{R, Scene, slab, small_camera, small_params, small_scene};

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::Vec3;
use kanagawa::parallel::{Cancel, Execution};
use kanagawa::params::{Params, Rgba};
use kanagawa::pipeline::{
    FieldCache, FieldReuse, Framing, RenderOptions, RenderTarget, render_frame, render_frame_with,
};
use kanagawa::render::{
    Camera, CpuRenderer, FrameRenderer, KeptGrid, RenderFailure, RenderRequest, RgbaImage,
};
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};
use kanagawa::state::{ParticleState, VisualTimeline};

/// Saves an image for a person to look at when KANAGAWA_TEST_IMAGES names a folder.
fn keep(name: &str, image: &RgbaImage) {
    if let Ok(dir) = std::env::var("KANAGAWA_TEST_IMAGES") {
        std::fs::create_dir_all(&dir).unwrap();
        image
            .save_png(&std::path::Path::new(&dir).join(format!("{name}.png")))
            .unwrap();
    }
}

/// Flat colours: no light falloff, no highlight, no outlines, no pattern.
fn flat_params() -> Params {
    let mut p = Params::defaults(Dimension::Three);
    p.ambient = 1.0;
    p.specular = 0.0;
    p.silhouettes = false;
    p.surface_pattern = false;
    p.background = Rgba::rgb(255, 255, 255);
    p.water_fill = Rgba::rgb(0, 0, 0);
    p
}

fn srgb_to_linear(s: u8) -> f64 {
    let s = s as f64 / 255.0;
    if s <= 0.04045 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn a_resting_particle_projects_to_the_disc_of_its_sphere() {
    let params = flat_params();
    let scene = Scene::still(&[Vec3::ZERO], &[ParticleState::Droplet], &[0.0]);
    let (w, h) = (120u32, 120u32);
    let mut total_error = 0.0;
    for antialias in [1, 2] {
        let mut p = params.clone();
        p.antialias = antialias;
        let camera = Camera {
            target: Vec3::ZERO,
            yaw_deg: 20.0,
            pitch_deg: 30.0,
            distance: 0.25,
            fov_y_deg: 20.0,
        };
        let image = scene.render(&p, &camera, (w, h), Execution::Parallel);
        let covered: f64 = image
            .pixels
            .chunks_exact(4)
            .map(|px| 1.0 - srgb_to_linear(px[0]))
            .sum();
        // A sphere at distance D seen on the axis: a disc of angular radius
        // asin(R/D), i.e. tan(asin(R/D)) / tan(fov/2) half-heights.
        let half = (0.5 * camera.fov_y_deg.to_radians()).tan();
        let radius_px = (R / camera.distance).asin().tan() / half * (h as f32 / 2.0);
        let expected = std::f64::consts::PI * (radius_px as f64).powi(2);
        let error = covered / expected - 1.0;
        assert!(
            error.abs() < 0.03,
            "antialias {antialias}: disc covers {covered:.1} px², expected {expected:.1}"
        );
        eprintln!("disc error antialias {antialias}: {error:+.4}");
        total_error += error.abs();
    }
    assert!(total_error < 0.05);
}

/// A slab of `nx × ny × nz` resting particles on a lattice of spacing 2R.
#[test]
fn a_flat_slab_seen_from_above_is_evenly_lit_and_its_top_is_crest_or_elsewhere() {
    let positions = slab(24, 3, 24);
    let n = positions.len();
    let mut params = flat_params();
    params.ambient = 0.2;
    params.light_direction = [0.0, 1.0, 0.0];
    params.toon_bands = 0;
    params.water_fill = Rgba::rgb(255, 255, 255);
    params.background = Rgba::rgb(255, 0, 0);
    let camera = Camera {
        target: Vec3::new(0.0, 0.03, 0.0),
        yaw_deg: 0.0,
        pitch_deg: 90.0,
        distance: 0.4,
        fov_y_deg: 30.0,
    };
    let still = Scene::still(&positions, &vec![ParticleState::Droplet; n], &vec![0.0; n]);
    let image = still.render(&params, &camera, (80, 80), Execution::Parallel);
    keep("slab_lit", &image);
    // The middle of the top: lit by n·l with the light straight above.
    let levels: Vec<f64> = (20..60)
        .flat_map(|y| (20..60).map(move |x| (x, y)))
        .map(|(x, y)| srgb_to_linear(image.pixel(x, y)[1]))
        .collect();
    let (lo, hi) = levels
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(lo > 0.9 && hi - lo < 0.08, "light from {lo:.3} to {hi:.3}");

    // Air under the middle of the top: a bubble particle in the middle layer.
    // Around it the flat top has much air and faces up (crest, in the crest
    // colour), far from it no air (elsewhere, the water colour); it is never
    // wall, which needs a steep surface.
    let top = positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let nearest_to = |y: f32| {
        (0..n)
            .filter(|&i| (positions[i].y - y).abs() < 1e-6)
            .min_by(|&a, &b| {
                let d = |i: usize| positions[i].x.powi(2) + positions[i].z.powi(2);
                d(a).total_cmp(&d(b))
            })
            .unwrap()
    };
    let mut p = params.clone();
    p.ambient = 1.0;
    p.surface_pattern = true;
    p.pattern_radius = 5.0;
    p.water_fill = Rgba::rgb(0, 0, 255);
    p.crest_color = Rgba::rgb(255, 255, 0);
    p.crest_falloff = 6.0;
    p.wall_color_a = Rgba::rgb(0, 255, 0);
    p.wall_color_b = Rgba::rgb(0, 255, 0);
    // Classes by colour: wall (green), crest (mixed towards yellow), water.
    let classes = |image: &RgbaImage, skip_centre: f32| {
        let (mut crest, mut water, mut wall) = (0, 0, 0);
        for y in 10..70u32 {
            for x in 10..70u32 {
                let from_centre = ((x as f32 - 39.5).powi(2) + (y as f32 - 39.5).powi(2)).sqrt();
                let [r, g, b, _] = image.pixel(x, y);
                if r.abs_diff(g) > 8 {
                    if from_centre >= skip_centre {
                        wall += 1;
                    }
                } else if r > 40 {
                    crest += 1;
                } else if b > 200 {
                    water += 1;
                }
            }
        }
        (crest, water, wall)
    };
    let middle = nearest_to(top - 2.0 * R);
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    states[middle] = ParticleState::Bubble;
    // 3R under the surface: W(3/5) = 0.26, so V_air,h = 0.78 and V⁸ = 0.14.
    air[middle] = 3.0;
    let image =
        Scene::still(&positions, &states, &air).render(&p, &camera, (80, 80), Execution::Parallel);
    keep("slab_bubble", &image);
    let (crest, water, wall) = classes(&image, 0.0);
    assert_eq!(wall, 0, "no wall on a flat top");
    assert!(crest > 20 && water > 2000, "crest {crest}, water {water}");
    // The pixel showing the top surface above a particle.
    let above = |i: usize| {
        let (x, y, _) = camera
            .project(positions[i] + Vec3::Y * (top + R - positions[i].y), 80, 80)
            .unwrap();
        (x.round() as u32, y.round() as u32)
    };
    let (x, y) = above(middle);
    assert!(
        image.pixel(x, y)[0] > 100,
        "above the air {:?}",
        image.pixel(x, y)
    );
    let corner = image.pixel(12, 12);
    assert!(corner[0] < 10 && corner[2] > 240, "corner {corner:?}");

    // A concave particle in the top layer carves a dimple; its nearest-state
    // test makes the top around it crest whatever the normal. Wall can only
    // be on the dimple's steep sides (where a droplet is the nearest state),
    // within a few radii (1R is 3.7 px here).
    let centre = nearest_to(top);
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    states[centre] = ParticleState::Concave;
    air[centre] = 0.8;
    let image =
        Scene::still(&positions, &states, &air).render(&p, &camera, (80, 80), Execution::Parallel);
    keep("slab_concave", &image);
    let (crest, water, wall) = classes(&image, 3.0 * 3.7);
    assert_eq!(wall, 0, "wall only on the dimple");
    assert!(crest > 20 && water > 2000, "crest {crest}, water {water}");
    let (x, y) = above(centre);
    assert!(
        image.pixel(x, y)[0] > 200,
        "above the crest {:?}",
        image.pixel(x, y)
    );
}

#[test]
fn a_wall_with_air_gets_bands_along_the_band_axis() {
    // A slab standing up, its face towards +x, with air-carrying bubble
    // particles one layer behind the face.
    let positions = slab(3, 14, 30);
    let n = positions.len();
    let x_max = positions.iter().map(|p| p.x).fold(f32::MIN, f32::max);
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    for i in 0..n {
        if (positions[i].x - (x_max - 2.0 * R)).abs() < 1e-6 {
            states[i] = ParticleState::Bubble;
            // Enough that V_air,h ≥ 1 on the face: I_air is the cosine alone.
            air[i] = 2.0;
        }
    }
    let scene = Scene::still(&positions, &states, &air);
    let mut p = flat_params();
    p.background = Rgba::rgb(255, 0, 0);
    p.surface_pattern = true;
    p.wall_color_a = Rgba::rgb(0, 0, 0);
    p.wall_color_b = Rgba::rgb(255, 255, 255);
    p.water_fill = Rgba::rgb(0, 0, 255);
    p.wall_band_axis = [0.0, 0.0, 1.0];
    p.wall_bands = 8.0;
    // The bubbles are 3R behind the face: reach them.
    p.pattern_radius = 5.0;
    let camera = Camera {
        target: Vec3::new(x_max, 0.0, 0.0),
        yaw_deg: 90.0,
        pitch_deg: 0.0,
        distance: 0.6,
        fov_y_deg: 30.0,
    };
    let (w, h) = (160u32, 80u32);
    let image = scene.render(&p, &camera, (w, h), Execution::Parallel);
    keep("wall", &image);
    // Along the middle row: grey levels against cos(2π b z) of the face.
    let y = h / 2;
    let (mut levels, mut expected) = (Vec::new(), Vec::new());
    for x in 0..w {
        let [r, g, b, _] = image.pixel(x, y);
        if !(r == g && g == b) {
            continue; // not wall (background or water)
        }
        let ray = camera.ray(x as f32, y as f32, w, h);
        let t = (x_max + R - ray.origin.x) / ray.direction.x;
        let z = ray.at(t).z;
        levels.push(srgb_to_linear(r));
        expected.push(((std::f32::consts::TAU * p.wall_bands * z).cos() * 0.5 + 0.5) as f64);
    }
    assert!(
        levels.len() > 100,
        "wall pixels on the row: {}",
        levels.len()
    );
    let (lo, hi) = levels
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(lo < 0.05 && hi > 0.9, "bands from {lo:.2} to {hi:.2}");
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(&levels), mean(&expected));
    let cov: f64 = levels
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - ma) * (b - mb))
        .sum();
    let var = |v: &[f64], m: f64| v.iter().map(|a| (a - m).powi(2)).sum::<f64>();
    let correlation = cov / (var(&levels, ma) * var(&expected, mb)).sqrt();
    assert!(
        correlation > 0.95,
        "correlation with cos(2π b z): {correlation:.3}"
    );

    // With the pattern off the wall is plain water.
    p.surface_pattern = false;
    let plain = scene.render(&p, &camera, (w, h), Execution::Parallel);
    assert!(
        (0..w).all(|x| {
            let [r, g, b, _] = plain.pixel(x, y);
            (r, g, b) == (255, 0, 0) || (r, g, b) == (0, 0, 255)
        }),
        "pattern off: water or background only"
    );
}

#[test]
fn bubbles_show_only_from_under_water() {
    let positions = slab(12, 12, 12);
    let n = positions.len();
    let mut states = vec![ParticleState::Droplet; n];
    let mut air = vec![0.0; n];
    // The particle nearest the block's centre is a bubble.
    let bubble = (0..n)
        .min_by(|&a, &b| {
            (positions[a] - Vec3::splat(0.5 * R))
                .length()
                .total_cmp(&(positions[b] - Vec3::splat(0.5 * R)).length())
        })
        .unwrap();
    states[bubble] = ParticleState::Bubble;
    air[bubble] = 1.0;
    let scene = Scene::still(&positions, &states, &air);
    let mut p = flat_params();
    p.water_fill = Rgba::rgb(0, 0, 255);
    p.bubble_fill = Rgba::rgb(255, 0, 0);
    p.bubble_opacity = 0.6;
    let reddish = |image: &RgbaImage| {
        image
            .pixels
            .chunks_exact(4)
            .filter(|px| px[0] > 100 && px[1] < 60)
            .count()
    };
    // From under water, 5R from the bubble.
    let under = Camera {
        target: positions[bubble],
        yaw_deg: 15.0,
        pitch_deg: 10.0,
        distance: 5.0 * R,
        fov_y_deg: 60.0,
    };
    let image = scene.render(&p, &under, (64, 64), Execution::Parallel);
    assert!(reddish(&image) > 50, "bubble pixels: {}", reddish(&image));
    let [r, _, b, _] = image.pixel(32, 32);
    assert!(
        r > 100 && b > 20,
        "semi-transparent over the water: {:?}",
        image.pixel(32, 32)
    );
    // From above the water, looking at the same point: no bubble.
    let above = Camera {
        distance: 0.5,
        pitch_deg: 35.0,
        ..under
    };
    let image = scene.render(&p, &above, (64, 64), Execution::Parallel);
    assert_eq!(reddish(&image), 0);
    assert!(
        image
            .pixels
            .chunks_exact(4)
            .filter(|px| px[2] == 255 && px[0] == 0)
            .count()
            > 500
    );
}

fn render_small(execution: Execution) -> RgbaImage {
    small_scene().render(&small_params(), &small_camera(), (160, 120), execution)
}

#[test]
fn rendering_is_deterministic_and_independent_of_threads() {
    let c = render_small(Execution::Sequential);
    // Antialiased and outlined too.
    let mut p = small_params();
    p.antialias = 2;
    let scene = small_scene();
    let e = scene.render(&p, &small_camera(), (80, 60), Execution::Sequential);
    for threads in [2, 3] {
        let a = common::on_threads(threads, || render_small(Execution::Parallel));
        let b = common::on_threads(threads, || render_small(Execution::Parallel));
        assert_eq!(a, b, "{threads} threads: two runs differ");
        assert_eq!(a, c, "{threads} threads: parallel ≠ sequential");
        let d = common::on_threads(threads, || {
            scene.render(&p, &small_camera(), (80, 60), Execution::Parallel)
        });
        assert_eq!(d, e, "{threads} threads, antialiased");
    }
}

/// A cancelled render gives no image, whether cancelled before it starts
/// or while its rows are traced; uncancelled, the same bytes as a render
/// that cannot be cancelled.
#[test]
fn a_cancelled_render_gives_no_image_and_an_uncancelled_one_the_same_bytes() {
    let (scene, params, camera) = (small_scene(), small_params(), small_camera());
    let (field, air) = scene.field(&params, &camera);
    let (w, h) = (160, 120);
    for execution in [Execution::Sequential, Execution::Parallel] {
        let request = RenderRequest {
            execution,
            ..RenderRequest::space(&field, &params, (w, h), &camera, &air)
        };
        let reference = common::cpu_image(&request);
        let render = |cancel| CpuRenderer.render(&RenderRequest { cancel, ..request });
        let cancelled = |cancel| matches!(render(cancel), Err(RenderFailure::Cancelled));
        let unset = AtomicBool::new(false);
        let flag = || unset.load(std::sync::atomic::Ordering::Relaxed);
        assert_eq!(common::pixels(render(Cancel::when(&flag))), reference);
        assert!(cancelled(Cancel::when(&|| true)), "{execution:?}");
        // Set after 20 checks: part of the rows are traced, none is shown.
        let checks = std::sync::atomic::AtomicUsize::new(0);
        let midway = || checks.fetch_add(1, std::sync::atomic::Ordering::Relaxed) >= 20;
        assert!(cancelled(Cancel::when(&midway)), "{execution:?}");
        assert!(checks.into_inner() > 20);
    }
}

/// A brick grid kept between renders gives the images of a fresh one, for
/// the camera whose render filled it and for another.
#[test]
fn a_kept_grid_gives_the_images_of_a_fresh_grid() {
    let (scene, params) = (small_scene(), small_params());
    let (field, air) = scene.field(&params, &small_camera());
    let field = Arc::new(field);
    let mut turned = small_camera();
    turned.yaw_deg += 40.0;
    turned.pitch_deg -= 15.0;
    let kept = KeptGrid::new(field.clone());
    for camera in [small_camera(), turned, small_camera()] {
        let request = RenderRequest::space(&field, &params, (96, 72), &camera, &air);
        let fresh = common::cpu_image(&request);
        let from_kept = common::cpu_image(&RenderRequest {
            kept_grid: Some(&kept),
            ..request
        });
        assert_eq!(from_kept, fresh);
    }
}

/// The preview's path through `render_frame_with`: a coarse image of a
/// moved camera may keep the fields of the last one; the full image builds
/// them for its eye and is `render_frame`'s; a colour change at the same
/// eye keeps them; a cancelled render is nothing.
#[test]
fn render_frame_with_keeps_fields_only_where_asked_and_cancels() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_scene();
    let ids: Vec<i64> = (0..scene.now.len() as i64).collect();
    let velocities = vec![Vec3::ZERO; scene.now.len()];
    kanagawa::formats::bgeo::write(
        std::fs::File::create(dir.path().join("ParticleData_Fluid_1.bgeo")).unwrap(),
        &common::raw_frame(&scene.now.positions, &velocities, &ids),
    )
    .unwrap();
    let sim = Arc::new(Simulation::open(dir.path(), SimulationOptions::default()).unwrap());
    let params = small_params();
    let visual = VisualTimeline::new(sim.clone(), &params, &[])
        .compute_until(0, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let (min, max) = kanagawa::pipeline::particle_bounds(&sim, [0]).unwrap();
    let target = RenderTarget::cpu(Framing::Space { min, max });
    let size = (64, 48);
    let reference = |p: &Params| render_frame(&sim, 0, &visual, p, &target, size).unwrap();
    let mut cache = FieldCache::new();
    let mut render = |p: &Params, any_eye: bool, state: u64| {
        let options = RenderOptions {
            reuse: Some(FieldReuse {
                cache: &mut cache,
                state,
                any_eye,
            }),
            ..Default::default()
        };
        render_frame_with(&sim, 0, &visual, p, &target, size, options)
            .unwrap()
            .expect("not cancelled")
    };
    let first = render(&params, false, 0);
    assert_eq!(first.image, reference(&params).image);
    let mut moved = params.clone();
    moved.camera_yaw += 30.0;
    let coarse = render(&moved, true, 0);
    assert!(Arc::ptr_eq(&first.field, &coarse.field), "fields kept");
    let full = render(&moved, false, 0);
    assert!(!Arc::ptr_eq(&first.field, &full.field), "fields rebuilt");
    assert_eq!(full.image, reference(&moved).image);
    // Another visual state, or another look: built again.
    let other = render(&moved, true, 1);
    assert!(!Arc::ptr_eq(&full.field, &other.field));
    let mut look = moved.clone();
    look.concave_size *= 1.5;
    let reshaped = render(&look, false, 1);
    assert!(!Arc::ptr_eq(&other.field, &reshaped.field));
    // A colour or the light changed at the same eye: the kept fields are
    // shaded again, and the image is the one a fresh build gives.
    let mut recoloured = look.clone();
    recoloured.water_fill = kanagawa::params::Rgba::rgb(200, 40, 20);
    recoloured.ambient = 0.6;
    recoloured.toon_bands = 4;
    let shaded = render(&recoloured, false, 1);
    assert!(Arc::ptr_eq(&reshaped.field, &shaded.field), "fields kept");
    assert_eq!(shaded.image, reference(&recoloured).image);
    assert_ne!(shaded.image, reshaped.image);
    // The air index's kernel is a look parameter the kept fields hold.
    let mut pattern = recoloured.clone();
    pattern.pattern_radius *= 2.0;
    let gathered = render(&pattern, false, 1);
    assert!(!Arc::ptr_eq(&shaded.field, &gathered.field));
    assert_eq!(gathered.image, reference(&pattern).image);
    let cancelled = RenderOptions {
        cancel: Cancel::when(&|| true),
        ..Default::default()
    };
    assert!(
        render_frame_with(&sim, 0, &visual, &params, &target, size, cancelled)
            .unwrap()
            .is_none()
    );
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/small_frame_3d.png")
}

/// Per-channel tolerance and the share of pixels allowed beyond it.
fn compare(
    expected: &RgbaImage,
    actual: &RgbaImage,
    tolerance: u8,
    max_share: f64,
) -> Result<(), String> {
    if (expected.width, expected.height) != (actual.width, actual.height) {
        return Err(format!(
            "size {}×{} vs {}×{}",
            actual.width, actual.height, expected.width, expected.height
        ));
    }
    let differing = expected
        .pixels
        .chunks_exact(4)
        .zip(actual.pixels.chunks_exact(4))
        .filter(|(a, b)| {
            a.iter()
                .zip(b.iter())
                .any(|(x, y)| x.abs_diff(*y) > tolerance)
        })
        .count();
    let share = differing as f64 / (expected.width * expected.height) as f64;
    if share > max_share {
        Err(format!(
            "{differing} pixels ({:.2}%) differ by more than {tolerance}",
            100.0 * share
        ))
    } else {
        Ok(())
    }
}

#[test]
fn a_small_frame_matches_its_reviewed_golden_image() {
    let actual = render_small(Execution::Parallel);
    let path = golden_path();
    if common::bless() {
        actual.save_png(&path).unwrap();
        return;
    }
    let expected = RgbaImage::load_png(&path)
        .expect("golden image (make it with KANAGAWA_BLESS=1, then look at it)");
    if let Err(message) = compare(&expected, &actual, 3, 0.003) {
        // Expected | difference | actual, for a person to look at.
        let dir = std::env::temp_dir().join("kanagawa-golden");
        std::fs::create_dir_all(&dir).unwrap();
        let (w, h) = (expected.width, expected.height);
        let mut strip = RgbaImage::new(3 * w, h);
        for y in 0..h {
            for x in 0..w {
                let (e, a) = (expected.pixel(x, y), actual.pixel(x, y));
                let d: Vec<u8> = e
                    .iter()
                    .zip(a.iter())
                    .map(|(p, q)| p.abs_diff(*q).saturating_mul(8))
                    .collect();
                for (k, px) in [e, [d[0], d[1], d[2], 255], a].into_iter().enumerate() {
                    let i = ((y * 3 * w + k as u32 * w + x) * 4) as usize;
                    strip.pixels[i..i + 4].copy_from_slice(&px);
                }
            }
        }
        let out = dir.join("small_frame_3d_expected_diff_actual.png");
        strip.save_png(&out).unwrap();
        panic!("{message}; see {}", out.display());
    }
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn a_dambreak3d_frame_renders_with_crests() {
    let data = require_data!();
    let (sim, index, visual, mut params) = common::scene3d::dambreak3d_frame(&data, 20);
    assert!(visual.counts()[ParticleState::Concave.index()] > 0);
    let (min, max) = kanagawa::pipeline::particle_bounds(&sim, [index]).unwrap();
    let (w, h) = (160, 90);
    let camera = Camera::from_params(&params, min, max, w, h);
    let target =
        kanagawa::pipeline::RenderTarget::cpu(kanagawa::pipeline::Framing::Space { min, max });
    let image = kanagawa::pipeline::render_frame(&sim, index, &visual, &params, &target, (w, h))
        .unwrap()
        .image;
    let background = image.pixel(0, 0);
    let drawn = image
        .pixels
        .chunks_exact(4)
        .filter(|p| *p != background)
        .count();
    assert!(
        drawn > w as usize * h as usize / 10,
        "drawn pixels: {drawn}"
    );
    // In flat colours the crest colour shows where the wave carries air.
    params.ambient = 1.0;
    params.specular = 0.0;
    params.silhouettes = false;
    params.crest_color = Rgba::rgb(255, 0, 0);
    params.water_fill = Rgba::rgb(0, 0, 255);
    params.wall_color_a = Rgba::rgb(0, 255, 0);
    params.wall_color_b = Rgba::rgb(0, 255, 0);
    let (field, air) = common::scene3d::eye_field(&sim, index, &visual, &params, &camera);
    let flat = common::cpu_image(&RenderRequest::space(
        &field,
        &params,
        (w, h),
        &camera,
        &air,
    ));
    let crest = flat
        .pixels
        .chunks_exact(4)
        .filter(|p| p[0] > 128 && p[1] < 64)
        .count();
    let water = flat
        .pixels
        .chunks_exact(4)
        .filter(|p| p[2] > 128 && p[0] < 64 && p[1] < 64)
        .count();
    assert!(crest > 5 && water > 500, "crest {crest}, water {water}");
}

/// A sequence whose box outgrows the shape index's most cells gets coarser
/// cells: doubled, so that the ray cast's grid (R/2) and the body lattice
/// (2 R for the 6 R kernel) still divide a cell into whole intervals at
/// the spacings the look was tuned at. The dam break drawn with cells of
/// 4 R is the one drawn with cells of 2 R but for a few pixels; with cells
/// of 3 R (the lattice at 1.5 R) it drew stray contour lines (1.9% of the
/// pixels at 1280×720).
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn coarser_index_cells_draw_the_same_picture() {
    use kanagawa::fields::{FrameField, ShapeIndex};
    let data = require_data!();
    let (sim, index, visual, params) = common::scene3d::dambreak3d_frame(&data, 15);
    let (min, max) = kanagawa::pipeline::particle_bounds(&sim, [index]).unwrap();
    let (w, h) = (480, 270);
    let camera = Camera::from_params(&params, min, max, w, h);
    let (field, air) = common::scene3d::eye_field(&sim, index, &visual, &params, &camera);
    let draw = |field: &FrameField| {
        CpuRenderer
            .render(&RenderRequest::space(field, &params, (w, h), &camera, &air))
            .ok()
            .and_then(kanagawa::render::RenderOutput::into_pixels)
            .unwrap()
    };
    let with_cells = |cell: f32| FrameField {
        shapes: field.shapes.clone(),
        index: ShapeIndex::build(&field.shapes, cell * sim.radius(), Dimension::Three),
        dimension: Dimension::Three,
        radius: sim.radius(),
    };
    let changed = |a: &RgbaImage, b: &RgbaImage| {
        let moved = a
            .pixels
            .chunks_exact(4)
            .zip(b.pixels.chunks_exact(4))
            .filter(|(p, q)| p.iter().zip(q.iter()).any(|(x, y)| x.abs_diff(*y) > 4))
            .count();
        moved as f64 / (w * h) as f64
    };
    let fine = draw(&field);
    let doubled = changed(&fine, &draw(&with_cells(4.0)));
    println!(
        "cells of 4 R: {:.3}% of the pixels changed",
        100.0 * doubled
    );
    assert!(doubled < 0.002, "{doubled}");
}
