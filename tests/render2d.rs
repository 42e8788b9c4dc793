//! The CPU 2D renderer: a resting particle is a disc of the right size, a
//! small fixed frame matches its reviewed golden image, and rendering is
//! deterministic and independent of threads.

mod common;

use std::path::PathBuf;

use glam::{Vec2, Vec3};
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::parallel::Execution;
use kanagawa::params::{Params, Rgba};
use kanagawa::render::{RenderRequest, RgbaImage, View2D};
use kanagawa::sequence::Dimension;
use kanagawa::state::ParticleState;

use common::scenes::{R, frame, small_scene, visual};

#[test]
fn a_resting_particle_renders_as_a_disc_of_the_expected_area() {
    let mut params = Params::defaults(Dimension::Two);
    params.contour_width = 0.0;
    params.background = Rgba::rgb(255, 255, 255);
    params.water_fill = Rgba::rgb(0, 0, 0);
    let now = frame(&[Vec3::ZERO], &[Vec3::ZERO], 0.0);
    let shapes = build_shapes(ShapeInput {
        frame: &now,
        visual: &visual(&[ParticleState::Droplet], &[0.0]),
        history: &[],
        params: &params,
        radius: R,
        dimension: Dimension::Two,
        view: None,
    });
    let field = FrameField::new(shapes, R, Dimension::Two);
    // 25 px per radius.
    let (w, h) = (200u32, 160u32);
    let half = Vec2::new(w as f32, h as f32) * 0.5 * R / 25.0;
    let view = View2D {
        min: -half,
        max: half,
    };
    let image = common::cpu_image(&RenderRequest::plane(&field, &params, (w, h), view));
    // Coverage from the grey level (linear light blends black over white).
    let covered: f64 = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let s = image.pixel(x, y)[0] as f64 / 255.0;
            let linear = if s <= 0.04045 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            };
            1.0 - linear
        })
        .sum();
    let expected = std::f64::consts::PI * 25.0 * 25.0;
    assert!(
        (covered / expected - 1.0).abs() < 0.03,
        "disc covers {covered:.1} px², expected {expected:.1}"
    );
}

fn render_small(execution: Execution) -> RgbaImage {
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
    let field = FrameField::new(shapes, R, Dimension::Two);
    let view = View2D::fit(
        Vec2::new(-0.22, -0.17),
        Vec2::new(0.22, 0.17),
        0.02,
        160,
        120,
    );
    common::cpu_image(&RenderRequest {
        execution,
        ..RenderRequest::plane(&field, &params, (160, 120), view)
    })
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/small_frame_2d.png")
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
    if let Err(message) = common::images::compare(&expected, &actual, 2, 0.002) {
        // Expected | difference | actual, for a person to look at.
        let out =
            common::images::write_strip(&expected, &actual, "kanagawa-golden", "small_frame_2d");
        panic!("{message}; see {}", out.display());
    }
}

#[test]
fn rendering_is_deterministic_and_independent_of_threads() {
    let c = render_small(Execution::Sequential);
    for threads in [2, 3] {
        let a = common::on_threads(threads, || render_small(Execution::Parallel));
        let b = common::on_threads(threads, || render_small(Execution::Parallel));
        assert_eq!(a, b, "{threads} threads: two runs differ");
        assert_eq!(a, c, "{threads} threads: parallel ≠ sequential");
    }
}

/// The preview's path through `render_frame_with` in 2D: a pan or zoom and
/// a colour keep the frame's fields (the same image as a fresh build); a
/// shape parameter or another visual state builds them again.
#[test]
fn a_2d_pan_or_a_colour_keeps_the_fields_and_draws_the_same_image() {
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;

    use kanagawa::pipeline::{
        FieldCache, FieldReuse, Framing, RenderOptions, RenderTarget, render_frame,
        render_frame_with,
    };
    use kanagawa::sequence::{Simulation, SimulationOptions};
    use kanagawa::state::VisualTimeline;

    let dir = tempfile::tempdir().unwrap();
    let r = 0.01;
    let positions = common::lattice(Vec3::new(r, r, 0.0), 30, 12, 1, r);
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    let velocities = vec![Vec3::ZERO; positions.len()];
    kanagawa::formats::bgeo::write(
        std::fs::File::create(dir.path().join("ParticleData_Fluid_1.bgeo")).unwrap(),
        &common::raw_frame(&positions, &velocities, &ids),
    )
    .unwrap();
    let options = SimulationOptions {
        radius: Some(r),
        dimension: Some(Dimension::Two),
        ..Default::default()
    };
    let sim = Arc::new(Simulation::open(dir.path(), options).unwrap());
    let params = kanagawa::params::builtin_preset("wave-2d")
        .unwrap()
        .params(Dimension::Two);
    let visual = VisualTimeline::new(sim.clone(), &params, &[])
        .compute_until(0, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let size = (96, 48);
    let view = |x0: f32| View2D {
        min: Vec2::new(x0, -0.05),
        max: Vec2::new(x0 + 0.7, 0.3),
    };
    let target = |v: View2D| RenderTarget::cpu(Framing::Plane(v));
    let mut cache = FieldCache::new();
    let mut render = |p: &Params, v: View2D, state: u64| {
        let options = RenderOptions {
            reuse: Some(FieldReuse {
                cache: &mut cache,
                state,
                any_eye: false,
            }),
            ..Default::default()
        };
        render_frame_with(&sim, 0, &visual, p, &target(v), size, options)
            .unwrap()
            .expect("not cancelled")
    };
    let fresh = |p: &Params, v: View2D| {
        render_frame(&sim, 0, &visual, p, &target(v), size)
            .unwrap()
            .image
    };
    let first = render(&params, view(-0.05), 0);
    assert_eq!(first.image, fresh(&params, view(-0.05)));
    // Panned, then recoloured: the same fields, the images of fresh builds.
    let panned = render(&params, view(0.05), 0);
    assert!(Arc::ptr_eq(&first.field, &panned.field));
    assert_eq!(panned.image, fresh(&params, view(0.05)));
    let mut recoloured = params.clone();
    recoloured.water_fill = Rgba::rgb(200, 40, 20);
    recoloured.contour_width = 4.0;
    let shaded = render(&recoloured, view(0.05), 0);
    assert!(Arc::ptr_eq(&first.field, &shaded.field));
    assert_eq!(shaded.image, fresh(&recoloured, view(0.05)));
    assert_ne!(shaded.image, panned.image);
    // A shape parameter or another visual state: built again.
    let mut reshaped = recoloured.clone();
    reshaped.droplet_size = 1.3;
    let built = render(&reshaped, view(0.05), 0);
    assert!(!Arc::ptr_eq(&first.field, &built.field));
    assert_eq!(built.image, fresh(&reshaped, view(0.05)));
    assert!(!Arc::ptr_eq(
        &built.field,
        &render(&reshaped, view(0.05), 1).field
    ));
}
