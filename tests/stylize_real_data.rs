//! The method on real SPlisHSPlasH output: crests on dambreak2d, and the
//! water layer keeping its area.

mod common;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use kanagawa::kinematics::{Kinematics, KinematicsInput};
use kanagawa::params::{ParamGroup, builtin_preset};
use kanagawa::pipeline::frame_field;
use kanagawa::sequence::{Simulation, SimulationOptions};
use kanagawa::state::{ParticleState, VisualTimeline};

fn dambreak2d(data: &std::path::Path) -> Arc<Simulation> {
    Arc::new(
        Simulation::open(
            &data.join("splishsplash/dambreak2d/partio"),
            SimulationOptions::default(),
        )
        .unwrap(),
    )
}

/// Concave particles appear where the wave runs up and breaks, at its
/// surface, and not while the column is still collapsing.
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn concave_particles_appear_at_the_crest_while_the_wave_breaks() {
    let data = require_data!();
    let sim = dambreak2d(&data);
    let preset = builtin_preset("wave-2d").unwrap();
    let params = preset.params(sim.dimension());
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    timeline
        .compute_until(sim.len() - 1, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let mut counts = Vec::new();
    for k in 0..sim.len() {
        let visual = timeline.get(k).unwrap();
        let c = visual.counts()[ParticleState::Concave.index()];
        counts.push(c);
        // Each new concave particle became one at the surface.
        if c > 0 {
            let frame = sim.frame(k).unwrap();
            let kin = Kinematics::compute(
                KinematicsInput {
                    positions: &frame.positions,
                    velocities: &frame.velocities,
                    dimension: sim.dimension(),
                    radius: sim.radius(),
                    rest_density: 1000.0,
                    masses: None,
                },
                &params.kinematics(),
            );
            let previous = if k > 0 {
                Some(timeline.get(k - 1).unwrap())
            } else {
                None
            };
            let previous_frame = if k > 0 {
                Some(sim.frame(k - 1).unwrap())
            } else {
                None
            };
            for i in 0..frame.len() {
                let was = match (&previous, &previous_frame) {
                    (Some(v), Some(f)) => f.index_of(frame.ids[i]).map(|j| v.state[j]),
                    _ => None,
                };
                if visual.state[i] == ParticleState::Concave && was == Some(ParticleState::Droplet)
                {
                    assert!(
                        kin.surface[i],
                        "frame {k}: particle {i} turned concave inside the water"
                    );
                    assert!(kin.curvature[i] > params.kappa_star);
                }
            }
        }
    }
    println!("concave particles per frame: {counts:?}");
    // Before the wave only the corner of the collapsing column is a crest.
    let early = counts[..10].iter().sum::<usize>() as f32 / 10.0;
    let breaking = counts[30..60].iter().sum::<usize>() as f32 / 30.0;
    assert!(
        counts[..10].iter().all(|&c| c <= 4),
        "concave particles before the wave: {:?}",
        &counts[..10]
    );
    // 5.4 per frame measured (6.8 before crests had to be out of
    // compressed water, μ < crest_max_density).
    assert!(
        breaking >= 5.0 && breaking > 5.0 * early,
        "{breaking} concave particles per frame while the wave breaks, {early} before"
    );
}

/// The water layer keeps its area within ±10% of the first frame over the
/// whole sequence (the particles' own area, N·(2R)², is the scale).
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn the_water_layer_keeps_its_area_on_dambreak2d() {
    let data = require_data!();
    let sim = dambreak2d(&data);
    let preset = builtin_preset("wave-2d").unwrap();
    let params = preset.params(sim.dimension());
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    timeline
        .compute_until(sim.len() - 1, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    let spacing = 0.25 * sim.radius();
    let areas: Vec<f64> = (0..sim.len())
        .map(|k| {
            frame_field(&sim, k, &timeline.get(k).unwrap(), &params, None)
                .unwrap()
                .water_measure(spacing)
        })
        .collect();
    let first = areas[0];
    let curve: Vec<String> = areas
        .iter()
        .enumerate()
        .map(|(k, a)| format!("{}:{:+.1}%", k + 1, 100.0 * (a / first - 1.0)))
        .collect();
    println!(
        "water area, first frame {first:.4} m²; change per frame: {}",
        curve.join(" ")
    );
    for (k, a) in areas.iter().enumerate() {
        assert!(
            (a / first - 1.0).abs() <= 0.10,
            "frame {}: area {a:.4} vs {first:.4}",
            k + 1
        );
    }
    // Shape changes do not touch the state: the group of the parameter says so.
    assert_eq!(
        kanagawa::params::spec("tail_mid_tangent").unwrap().group,
        ParamGroup::Shape
    );
}
