//! SPlisHSPlasH scene files into the built-in solver: the shared data's
//! scene.json files read (dambreak2d's and dambreak3d's blocks fill to
//! SPlisHSPlasH's own particle counts), what the solver cannot do is a
//! clear error, and dambreak2d's surge front follows SPlisHSPlasH's own
//! output within 10% of the distance travelled and its final water height
//! within 5%.

mod common;

use kanagawa::scenes::splishsplash::read_splishsplash_scene;
use kanagawa::sequence::{Simulation, SimulationOptions};

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn the_shared_scene_files_become_scenes_of_the_same_particles() {
    let data = require_data!();
    for (name, expected) in [
        ("dambreak2d", Some(3713)),
        ("dambreak3d", Some(10032)),
        ("dambreak2d16k", None),
        ("drop2d7k", None),
        ("fountain2d", None),
        ("cube3d15k", None),
    ] {
        let scene = read_splishsplash_scene(&data.join(format!("splishsplash/{name}/scene.json")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let spec = &scene.spec;
        let frame = Simulation::open(
            &data.join(format!("splishsplash/{name}")),
            SimulationOptions::default(),
        )
        .unwrap()
        .frame(0)
        .unwrap()
        .len();
        if let Some(n) = expected {
            assert_eq!(spec.initial_particles, n, "{name}");
            assert_eq!(frame, n, "{name}: the shared frame");
        }
        // Within 20% of SPlisHSPlasH's count everywhere (blocks off its
        // lattice are filled on the solver's global lattice).
        let ratio = spec.initial_particles as f64 / frame as f64;
        assert!(
            (0.8..1.2).contains(&ratio),
            "{name}: {} vs {frame}",
            spec.initial_particles
        );
    }
    let fountain =
        read_splishsplash_scene(&data.join("splishsplash/fountain2d/scene.json")).unwrap();
    assert_eq!(fountain.spec.emitters.len(), 1);
    assert!(
        fountain
            .warnings
            .iter()
            .any(|w| w.contains("simulationMethod"))
    );
}

#[test]
fn what_the_solver_cannot_do_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let container = r#""RigidBodies": [{"geometryFile": "../models/UnitBox.obj", "translation": [0, 1, 0], "scale": [2, 2, 1], "isWall": true, "mapInvert": true}]"#;
    let cases = [
        ("no_radius.json", format!(r#"{{"Configuration": {{"sim2D": true}}, {container}}}"#), "particleRadius"),
        ("rotated.json", r#"{"Configuration": {"particleRadius": 0.02, "sim2D": true}, "RigidBodies": [{"geometryFile": "UnitBox.obj", "scale": [2, 2, 1], "isWall": true, "mapInvert": true, "rotationAngle": 0.3}]}"#.to_string(), "RigidBodies[0]: a rotated body"),
        ("solid.json", r#"{"Configuration": {"particleRadius": 0.02, "sim2D": true}, "RigidBodies": [{"geometryFile": "UnitBox.obj", "isWall": false}]}"#.to_string(), "a solid box"),
        ("sphere.json", format!(r#"{{"Configuration": {{"particleRadius": 0.02, "sim2D": true}}, {container}, "Emitters": [{{"type": 1}}]}}"#), "Emitters[0]: a sphere emitter"),
        ("bad.json", "{ not json".to_string(), "not JSON"),
    ];
    for (name, text, expected) in cases {
        let path = write(name, &text);
        let e = read_splishsplash_scene(&path)
            .err()
            .unwrap_or_else(|| panic!("{name} was accepted"))
            .to_string();
        assert!(e.contains(name) && e.contains(expected), "{name}: {e}");
    }
}

/// The surge front (the 99.5th percentile of x of the particles low in the
/// tank) of a frame.
fn front(sim: &Simulation, index: usize) -> f32 {
    let frame = sim.frame(index).unwrap();
    let mut xs: Vec<f32> = frame
        .positions
        .iter()
        .filter(|p| p.y < 0.3)
        .map(|p| p.x)
        .collect();
    xs.sort_by(f32::total_cmp);
    xs[((xs.len() - 1) as f32 * 0.995) as usize]
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn dambreak2d_surges_as_in_splishsplash() {
    let data = require_data!();
    let scene = read_splishsplash_scene(&data.join("splishsplash/dambreak2d/scene.json")).unwrap();
    let spec = scene.spec;
    let (_dir, ours) = common::simulated(&spec);
    let theirs = Simulation::open(
        &data.join("splishsplash/dambreak2d"),
        SimulationOptions::default(),
    )
    .unwrap();
    let start = front(&theirs, 0);
    assert!((front(&ours, 0) - start).abs() < 0.02);
    // From t = 0.16 s on (the front 0.25 m out), frames 5..16.
    for index in 4..ours.len().min(16) {
        let (a, b) = (front(&theirs, index), front(&ours, index));
        let travel = a - start;
        let rel = (a - b).abs() / travel;
        println!(
            "t = {:.2} s: front {a:.3} (SPlisHSPlasH) vs {b:.3} m, {:.1}% of {travel:.2} m",
            index as f32 / 25.0,
            100.0 * rel
        );
        assert!(rel < 0.10, "frame {}: {a} vs {b}", index + 1);
    }
    // The water height at the end (the tank still sloshes: averaged over
    // its last 0.4 s), within 5%.
    assert_eq!(ours.len(), theirs.len());
    let last = |sim: &Simulation| {
        let frames = sim.len() - 11..sim.len();
        frames.clone().map(|k| height(sim, k)).sum::<f32>() / frames.len() as f32
    };
    let (a, b) = (last(&theirs), last(&ours));
    println!("water height over the last 0.4 s: {a:.3} (SPlisHSPlasH) vs {b:.3} m");
    assert!((a - b).abs() < 0.05 * a, "{a} vs {b}");
}

/// The water height of a frame: the median over 40 columns of the tank
/// (4 m wide) of the highest particle.
fn height(sim: &Simulation, index: usize) -> f32 {
    let mut tops = [f32::MIN; 40];
    for p in &sim.frame(index).unwrap().positions {
        let column = (((p.x + 2.0) / 0.1).max(0.0) as usize).min(39);
        tops[column] = tops[column].max(p.y);
    }
    let mut tops: Vec<f32> = tops.into_iter().filter(|&t| t > f32::MIN).collect();
    tops.sort_by(f32::total_cmp);
    tops[tops.len() / 2]
}
