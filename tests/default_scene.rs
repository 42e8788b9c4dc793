//! The first picture a user sees: `cargo run --release` simulates the
//! embedded default (fountain-2d, 3000 particles, 4 s) and opens it with
//! the default look at its opening moment. That frame must show the
//! method's effects — crests, bubbles, foam, droplets leaving the jet —
//! on solid water bodies (DESIGN.md §5).

mod common;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use kanagawa::measure::{flat_look_overrides, measure_artifacts};
use kanagawa::params::builtin_preset;
use kanagawa::pipeline::{frame_field, particle_bounds};
use kanagawa::render::{RenderRequest, View2D};
use kanagawa::scenes::{self, DEFAULT_OPENING_SECONDS, DEFAULT_PRESET};
use kanagawa::state::VisualTimeline;

#[test]
fn the_default_opens_on_every_effect_with_a_solid_jet() {
    let spec = scenes::default_scene();
    let (_dir, sim) = common::simulated(&spec);
    let sim = Arc::new(sim);
    let opening = (DEFAULT_OPENING_SECONDS * sim.fps()).round() as usize;
    assert!(opening < sim.len());
    let preset = builtin_preset(DEFAULT_PRESET).expect("the default look ships");
    let params = preset.params(sim.dimension());

    // The effects, as states of the visual particles around the opening.
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    let frames: Vec<usize> = (opening - 6..=opening + 6).step_by(3).collect();
    let last = *frames.last().unwrap();
    timeline
        .compute_until(last, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let [droplets, concave, bubbles, foam] = timeline.get(opening).unwrap().counts();
    println!(
        "opening frame {opening}: {droplets} droplets, {concave} crest, {bubbles} bubble, {foam} foam"
    );
    assert!(concave >= 3, "{concave} crest particles");
    assert!(bubbles >= 2, "{bubbles} bubbles");
    assert!(foam >= 1, "{foam} foam");

    // Solid bodies: the jet is one arch, the pool has no holes (the flat
    // look of the artifact meter, at 1280×720 around the whole scene).
    let mut flat = preset.clone();
    flat.values.extend(flat_look_overrides());
    let flat_params = flat.params(sim.dimension());
    let mut flat_timeline = VisualTimeline::new(sim.clone(), &flat_params, &flat.emitters);
    flat_timeline
        .compute_until(last, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let (lo, hi) = particle_bounds(&sim, 0..sim.len()).unwrap();
    let view = View2D::fit(lo.truncate(), hi.truncate(), 0.02, 1280, 720);
    let (mut holes, mut wrong_side) = (Vec::new(), Vec::new());
    for &i in &frames {
        let visual = flat_timeline.get(i).unwrap();
        let field = frame_field(&sim, i, &visual, &flat_params, None).unwrap();
        let request = RenderRequest::plane(&field, &flat_params, (1280, 720), view);
        let image = common::cpu_image(&request);
        let a = measure_artifacts(&image, &sim.frame(i).unwrap().positions, view, sim.radius());
        println!(
            "frame {i}: holes {}, notch {:.3}, hair {:.3}",
            a.holes, a.notch, a.hair
        );
        assert!(a.notch <= 0.1 && a.hair <= 0.1, "frame {i}: {a:?}");
        holes.push(a.holes);
        wrong_side.push(pixels_on_the_wrong_side(&field, view));
    }
    let mean = holes.iter().sum::<usize>() as f64 / holes.len() as f64;
    assert!(
        mean <= 1.5 && holes.iter().all(|&h| h <= 5),
        "holes per frame {holes:?}"
    );
    // The contour's distance never contradicts the field at a pixel (a
    // second Newton step that overshot into a flat notch drew single
    // pixels of background inside the fill).
    assert!(
        wrong_side.iter().all(|&n| n == 0),
        "pixels whose distance to the water's contour is of the other side, per frame: {wrong_side:?}"
    );
}

/// The pixels of a 1280×720 image of `field` through `view` whose signed
/// distance to the water's contour has the sign opposite to the field's
/// side there (pixels within 1e-4 of the iso-value aside).
fn pixels_on_the_wrong_side(field: &kanagawa::fields::FrameField, view: View2D) -> usize {
    use kanagawa::fields::ISO;
    use kanagawa::render::cpu2d::{LAYER_SAMPLES, iso_distance};
    use rayon::prelude::*;
    let (w, h) = (1280, 720);
    let pixel = view.pixel_size(w, h);
    let water = LAYER_SAMPLES[0];
    (0..h)
        .into_par_iter()
        .map(|y| {
            (0..w)
                .filter(|&x| {
                    let q = view.world(x, y, w, h);
                    if !field.reaches(q) {
                        return false;
                    }
                    let layers = field.evaluate(q);
                    let value = layers.water.value;
                    if (value - ISO).abs() < 1e-4 {
                        return false;
                    }
                    // Within the line's reach, as the renderer asks.
                    let d = iso_distance(field, q, water(&layers), water, pixel, 3.0);
                    d.is_some_and(|d| (d > 0.0) != (value > ISO))
                })
                .count()
        })
        .sum()
}
