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
    let mut holes = Vec::new();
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
    }
    let mean = holes.iter().sum::<usize>() as f64 / holes.len() as f64;
    assert!(
        mean <= 1.5 && holes.iter().all(|&h| h <= 5),
        "holes per frame {holes:?}"
    );
}
