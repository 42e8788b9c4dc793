//! The CPU 2D renderer: a resting particle is a disc of the right size, a
//! small fixed frame matches its reviewed golden image, and rendering is
//! deterministic and independent of threads.

mod common;

use std::path::PathBuf;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::kinematics::grid::Execution;
use kanagawa::params::{Params, Rgba};
use kanagawa::render::cpu2d::render_2d_with;
use kanagawa::render::{RgbaImage, View2D, render_2d};
use kanagawa::sequence::{Dimension, ParticleFrame};
use kanagawa::state::{ParticleState, VisualFrame};

const R: f32 = 0.01;

fn frame(positions: &[Vec3], velocities: &[Vec3], time: f32) -> ParticleFrame {
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    ParticleFrame::from_raw(
        &common::raw_frame(positions, velocities, &ids),
        0,
        time,
        Dimension::Two,
    )
    .unwrap()
}

fn visual(states: &[ParticleState], air: &[f32]) -> VisualFrame {
    let n = states.len();
    VisualFrame {
        state: states.to_vec(),
        air: air.to_vec(),
        time_in_state: vec![1.0; n],
        foam_lifetime: vec![3.0; n],
        mu: vec![1.0; n],
        emitter_carry: vec![],
        ledger: Default::default(),
        changes: Default::default(),
    }
}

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
    let image = render_2d(
        &field,
        &params,
        w,
        h,
        View2D {
            min: -half,
            max: half,
        },
    );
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

/// A small frame with every effect: a water block with a concave crest, a
/// droplet with a tail, a bubble with its streak, foam.
fn small_scene() -> (ParticleFrame, Vec<Arc<ParticleFrame>>, VisualFrame, Params) {
    let mut positions = common::lattice(Vec3::new(-0.2, -0.15, 0.0), 21, 8, 1, R);
    let n_block = positions.len();
    positions.push(Vec3::new(0.05, 0.12, 0.0)); // flying droplet
    positions.push(Vec3::new(-0.08, -0.1, 0.0)); // bubble
    positions.push(Vec3::new(0.1, -0.01, 0.0)); // foam on the surface
    let mut velocities = vec![Vec3::ZERO; positions.len()];
    velocities[n_block] = Vec3::new(1.0, 1.2, 0.0);
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    let top = positions[..n_block]
        .iter()
        .map(|p| p.y)
        .fold(f32::MIN, f32::max);
    let crest = (0..n_block)
        .filter(|&i| positions[i].y >= top - 1e-6)
        .min_by(|&a, &b| positions[a].x.abs().total_cmp(&positions[b].x.abs()))
        .unwrap();
    states[crest] = ParticleState::Concave;
    air[crest] = 1.0;
    velocities[crest] = Vec3::X;
    states[n_block + 1] = ParticleState::Bubble;
    air[n_block + 1] = 1.0;
    states[n_block + 2] = ParticleState::Foam;
    air[n_block + 2] = 0.5;
    let now = frame(&positions, &velocities, 0.0);
    let history: Vec<Arc<ParticleFrame>> = (1..=6)
        .map(|k| {
            let mut p = positions.clone();
            p[n_block] -= velocities[n_block] * 0.02 * k as f32
                + Vec3::new(0.0, -0.002 * (k * k) as f32, 0.0);
            Arc::new(frame(&p, &velocities, -0.02 * k as f32))
        })
        .collect();
    (
        now,
        history,
        visual(&states, &air),
        Params::defaults(Dimension::Two),
    )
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
    render_2d_with(&field, &params, 160, 120, view, execution)
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/small_frame_2d.png")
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
    if std::env::var("KANAGAWA_BLESS").is_ok() {
        actual.save_png(&path).unwrap();
        return;
    }
    let expected = RgbaImage::load_png(&path)
        .expect("golden image (make it with KANAGAWA_BLESS=1, then look at it)");
    if let Err(message) = compare(&expected, &actual, 2, 0.002) {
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
        let out = dir.join("small_frame_2d_expected_diff_actual.png");
        strip.save_png(&out).unwrap();
        panic!("{message}; see {}", out.display());
    }
}

#[test]
fn rendering_is_deterministic_and_independent_of_threads() {
    let a = render_small(Execution::Parallel);
    let b = render_small(Execution::Parallel);
    let c = render_small(Execution::Sequential);
    assert_eq!(a, b);
    assert_eq!(a, c);
}
