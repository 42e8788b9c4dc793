//! The readers against the real SPlisHSPlasH output in ../shared/data.

mod common;

use std::collections::HashMap;

use kanagawa::formats::{self, AttributeData, Format, RawFrame};
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};

fn attribute_names(frame: &RawFrame) -> Vec<(String, usize)> {
    frame
        .attributes
        .iter()
        .map(|a| (a.name.clone(), a.components))
        .collect()
}

/// The .bgeo and the .vtk of the same frame hold the same values, in the
/// same particle order.
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn bgeo_and_vtk_of_the_same_frame_agree_value_for_value() {
    let data = require_data!();
    let cases = [
        ("dambreak2d", 1),
        ("dambreak2d", 30),
        ("dambreak2d", 61),
        ("fountain2d", 1),
        ("fountain2d", 51),
        ("dambreak3d", 1),
        ("dambreak3d", 33),
    ];
    for (scene, k) in cases {
        let dir = data.join("splishsplash").join(scene);
        let bgeo =
            formats::read_file(&dir.join(format!("partio/ParticleData_Fluid_{k}.bgeo"))).unwrap();
        let vtk = formats::read_file(&dir.join(format!("vtk/ParticleData_Fluid_{k}.vtk"))).unwrap();
        assert_eq!(bgeo.format, Format::Bgeo);
        assert_eq!(vtk.format, Format::VtkLegacy);
        assert_eq!(
            bgeo.positions, vtk.positions,
            "{scene} frame {k}: positions"
        );
        for name in ["id", "velocity", "density"] {
            let a = bgeo
                .attribute(&[name])
                .unwrap_or_else(|| panic!("{scene} {k}: bgeo lacks {name}"));
            let b = vtk
                .attribute(&[name])
                .unwrap_or_else(|| panic!("{scene} {k}: vtk lacks {name}"));
            assert_eq!(a.components, b.components, "{scene} {k}: {name} components");
            match (&a.data, &b.data) {
                (AttributeData::Float(x), AttributeData::Float(y)) => {
                    assert_eq!(x, y, "{scene} {k}: {name}")
                }
                (AttributeData::Int(x), AttributeData::Int(y)) => {
                    assert_eq!(x, y, "{scene} {k}: {name}")
                }
                _ => panic!("{scene} {k}: {name} has different types"),
            }
        }
    }
}

/// Particle counts, frame counts and attributes as the data README gives them.
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn counts_and_attributes_match_the_data_readme() {
    let data = require_data!();
    let expected = [
        ("dambreak2d", Dimension::Two, 0.0125, 3713, 3713, 61),
        ("fountain2d", Dimension::Two, 0.0125, 1437, 3231, 51),
        ("dambreak3d", Dimension::Three, 0.025, 10032, 10032, 33),
    ];
    for (scene, dimension, radius, min, max, frames) in expected {
        let sim = Simulation::open(
            &data.join("splishsplash").join(scene).join("partio"),
            SimulationOptions::default(),
        )
        .unwrap();
        assert_eq!(sim.len(), frames, "{scene}: frames");
        assert_eq!(sim.dimension(), dimension, "{scene}: dimension");
        assert!(
            (sim.radius() - radius).abs() < 1e-6,
            "{scene}: radius {}",
            sim.radius()
        );
        let names: Vec<&str> = sim
            .info()
            .attributes
            .iter()
            .map(|a| a.name.as_str())
            .collect();
        assert_eq!(names, ["position", "id", "velocity", "density"], "{scene}");
        let counts: Vec<usize> = (0..sim.len())
            .map(|i| sim.raw_frame(i).unwrap().len())
            .collect();
        assert_eq!(
            *counts.iter().min().unwrap(),
            min,
            "{scene}: fewest particles"
        );
        assert_eq!(
            *counts.iter().max().unwrap(),
            max,
            "{scene}: most particles"
        );
        // 2D output has |z| < 1e-8.
        if dimension == Dimension::Two {
            let raw = sim.raw_frame(sim.len() - 1).unwrap();
            assert!(raw.positions.iter().all(|p| p.z.abs() < 1e-8));
        }
    }
    // The splashsurf files.
    let dir = data.join("splashsurf");
    let files: [(&str, usize, &[&str]); 6] = [
        ("double_dam_break_frame_01_4732_particles.vtk", 4732, &[]),
        ("double_dam_break_frame_26_4732_particles.vtk", 4732, &[]),
        ("ParticleData_Fluid_5.vtk", 0, &["id", "velocity"]),
        ("ParticleData_Fluid_50.bgeo", 0, &["id", "velocity"]),
        (
            "dam_break_frame_9_6859_particles.bgeo",
            6859,
            &["id", "density", "velocity"],
        ),
        ("dam_break_frame_23_24389_particles.bgeo", 24389, &[]),
    ];
    for (name, count, attributes) in files {
        let frame = formats::read_file(&dir.join(name)).unwrap();
        if count > 0 {
            assert_eq!(frame.len(), count, "{name}");
        }
        for a in attributes {
            assert!(
                frame.attribute(&[a]).is_some(),
                "{name} lacks {a}: {:?}",
                attribute_names(&frame)
            );
        }
        assert!(frame.positions.iter().all(|p| p.is_finite()), "{name}");
    }
}

/// SPlisHSPlasH re-sorts particles between frames: following them by id must
/// give continuous trajectories, following them by index must not.
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn ids_are_followed_across_all_frames_of_dambreak2d() {
    let data = require_data!();
    let sim = Simulation::open(
        &data.join("splishsplash/dambreak2d/partio"),
        SimulationOptions::default(),
    )
    .unwrap();
    let first = sim.frame(0).unwrap();
    let mut reordered_frames = 0;
    let mut previous = first.clone();
    let mut velocity_errors = Vec::new();
    for k in 1..sim.len() {
        let frame = sim.frame(k).unwrap();
        assert_eq!(frame.len(), first.len());
        let mut index_moved = 0;
        for (i, &id) in previous.ids.iter().enumerate() {
            let j = frame
                .index_of(id)
                .unwrap_or_else(|| panic!("id {id} lost in frame {k}"));
            if j != i {
                index_moved += 1;
            }
            // A particle moves at most a few metres per second: 40 ms apart
            // it is within 0.5 m of where it was.
            let step = (frame.positions[j] - previous.positions[i]).length();
            assert!(step < 0.5, "id {id} jumps {step} m into frame {k}");
            // The file's velocity agrees with the displacement.
            let mid = 0.5 * (frame.velocities[j] + previous.velocities[i]);
            let dt = frame.time - previous.time;
            velocity_errors.push((frame.positions[j] - previous.positions[i] - mid * dt).length());
        }
        if index_moved > 0 {
            reordered_frames += 1;
        }
        previous = frame;
    }
    // Trapezoidal integration of the file's velocities matches the moves
    // (walls make a few particles bounce within a frame interval).
    velocity_errors.sort_by(f32::total_cmp);
    let median = velocity_errors[velocity_errors.len() / 2];
    let p99 = velocity_errors[velocity_errors.len() * 99 / 100];
    assert!(
        median < 2e-3 && p99 < 0.02,
        "median {median} m, 99th percentile {p99} m"
    );
    assert!(
        reordered_frames >= 1,
        "z-sorting should reorder particles (reordered in {reordered_frames} frames)"
    );
    let ids: HashMap<i64, ()> = first.ids.iter().map(|&i| (i, ())).collect();
    assert_eq!(ids.len(), first.len());
}

/// The emitter adds particles: new ids appear, none vanish.
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn fountain_emitter_adds_particles_by_id() {
    let data = require_data!();
    let sim = Simulation::open(
        &data.join("splishsplash/fountain2d/partio"),
        SimulationOptions::default(),
    )
    .unwrap();
    let mut previous = sim.frame(0).unwrap();
    let mut appeared = 0;
    for k in 1..sim.len() {
        let frame = sim.frame(k).unwrap();
        for &id in &previous.ids {
            assert!(
                frame.index_of(id).is_some(),
                "id {id} vanished in frame {k}"
            );
        }
        appeared += frame
            .ids
            .iter()
            .filter(|&&id| previous.index_of(id).is_none())
            .count();
        previous = frame;
    }
    assert_eq!(appeared, 3231 - 1437);
}

/// On the CI machine the real data must be there: its tests are ignored,
/// not passed, on a build without it, so a CI run without it fails here.
#[test]
fn the_real_data_is_there_on_the_ci_machine() {
    if common::ci() {
        assert!(common::shared_data().is_some());
    }
}
