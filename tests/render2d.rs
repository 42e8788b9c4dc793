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
