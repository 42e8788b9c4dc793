//! The built-in solver and scenes: conservation, containment, density,
//! determinism, and SPlisHSPlasH-compatible output.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};

use glam::Vec3;
use kanagawa::formats::{self, AttributeData, bgeo};
use kanagawa::parallel::Execution;
use kanagawa::scenes::{self, RunOutcome, SCENES, SceneSpec, simulate_to_dir};
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};
use kanagawa::solver::Solver;

fn small(name: &str, particles: usize, seconds: f32) -> SceneSpec {
    scenes::scene(name, Some(particles), 7)
        .unwrap()
        .with_seconds(seconds)
}

fn run_frames(spec: &SceneSpec, execution: Execution) -> Vec<kanagawa::formats::RawFrame> {
    frames_of(spec.solver(execution).unwrap(), spec)
}

fn frames_of(mut solver: Solver, spec: &SceneSpec) -> Vec<kanagawa::formats::RawFrame> {
    let mut frames = vec![solver.frame()];
    for k in 2..=spec.frames() {
        solver.advance_to(spec.frame_time(k), |_| {});
        frames.push(solver.frame());
    }
    frames
}

fn inside(spec: &SceneSpec, p: Vec3) -> bool {
    let (lo, hi) = (spec.domain.min, spec.domain.max);
    let axes = if spec.dimension == Dimension::Two {
        2
    } else {
        3
    };
    (0..axes).all(|a| p[a] >= lo[a] && p[a] <= hi[a])
        && (spec.dimension == Dimension::Three || p.z == 0.0)
}

#[test]
fn every_scene_builds_near_its_particle_count() {
    for info in SCENES {
        let n = if info.dimension == Dimension::Two {
            2000
        } else {
            3000
        };
        let spec = scenes::scene(info.name, Some(n), 1).unwrap();
        assert_eq!(spec.fps, 25.0);
        let (x, _) = spec.initial_state();
        assert_eq!(x.len(), spec.initial_particles);
        // A lattice count moves in steps: whole rows (2D) or layers (3D).
        let tolerance = if info.dimension == Dimension::Two {
            0.05
        } else {
            0.12
        };
        let err = (spec.particles as f32 - n as f32).abs() / n as f32;
        assert!(
            err < tolerance,
            "{}: {} particles for {n}",
            info.name,
            spec.particles
        );
        assert!(x.iter().all(|p| inside(&spec, *p)), "{}", info.name);
        spec.validate().unwrap();
    }
    assert!(
        scenes::scene("nope", None, 1)
            .unwrap_err()
            .to_string()
            .contains("wave-2d")
    );
}

#[test]
fn bubble_scenes_carry_their_air_emitter_at_the_pool_bottom() {
    for name in ["bubbles-2d", "bubbles-3d"] {
        let spec = scenes::scene(name, Some(1500), 1).unwrap();
        assert!(spec.emitters.is_empty(), "{name}: a still pool");
        assert_eq!(spec.air_emitters.len(), 1);
        let e = spec.air_emitters[0];
        assert_eq!(e.center, Vec3::new(0.0, 0.08, 0.0));
        assert_eq!(e.radius, 0.08);
        assert_eq!(spec.domain.min.y, 0.0);
        assert_eq!(
            spec.domain.min.x, -spec.domain.max.x,
            "{name}: centred on x = 0"
        );
    }
}

#[test]
fn particle_count_is_constant_without_emitters_and_nothing_leaves_the_domain() {
    let spec = small("splash-2d", 1200, 0.6);
    let frames = run_frames(&spec, Execution::Parallel);
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(f.len(), spec.initial_particles, "frame {}", k + 1);
        assert!(
            f.positions.iter().all(|p| inside(&spec, *p)),
            "frame {}",
            k + 1
        );
    }
    // The block fell: something moved.
    let max_v = frames.last().unwrap().attribute(&["velocity"]).unwrap();
    let AttributeData::Float(v) = &max_v.data else {
        panic!("velocity is float")
    };
    assert!(v.iter().any(|x| x.abs() > 0.5));
}

#[test]
fn emitters_add_particles_up_to_the_budget_inside_the_domain() {
    let spec = small("fountain-2d", 1500, 1.0);
    let frames = run_frames(&spec, Execution::Parallel);
    let counts: Vec<usize> = frames.iter().map(|f| f.len()).collect();
    assert!(counts.windows(2).all(|w| w[1] >= w[0]));
    assert!(*counts.last().unwrap() > spec.initial_particles);
    assert!(*counts.last().unwrap() <= spec.particles);
    for f in &frames {
        assert!(f.positions.iter().all(|p| inside(&spec, *p)));
    }
    // Ids are unique in every frame.
    let ids = frames.last().unwrap().attribute(&["id"]).unwrap();
    let AttributeData::Int(ids) = &ids.data else {
        panic!("ids are int")
    };
    let mut sorted = ids.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), ids.len());
}

#[test]
fn a_settled_pool_is_at_rest_density() {
    let spec = small("bubbles-2d", 800, 1.0);
    let frames = run_frames(&spec, Execution::Parallel);
    let last = frames.last().unwrap();
    let density = last.attribute(&["density"]).unwrap();
    let top = last.positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    // Below the surface layers (3 particle diameters).
    let (mut sum, mut n) = (0.0f64, 0);
    for (i, p) in last.positions.iter().enumerate() {
        if p.y < top - 6.0 * spec.radius {
            sum += density.data.get_f32(i) as f64;
            n += 1;
        }
    }
    let mean = sum / n as f64;
    assert!((mean - 1000.0).abs() < 30.0, "mean density {mean}");
    let all: f64 = (0..last.len())
        .map(|i| density.data.get_f32(i) as f64)
        .sum::<f64>()
        / last.len() as f64;
    assert!((all - 1000.0).abs() < 60.0, "mean density of all {all}");
}

#[test]
fn a_seed_gives_the_same_frames_on_every_run_and_thread_count() {
    let spec = small("fountain-2d", 700, 0.4);
    let a = run_frames(&spec, Execution::Sequential);
    let b = run_frames(&spec, Execution::Sequential);
    assert_eq!(a, b, "one thread: bit-identical");
    // The parallel passes, even on a scene this small (by default it would
    // run on one thread: see SolverParams::parallel_min).
    let parallel = |threads: usize| {
        let mut params = spec.solver_params(Execution::Parallel);
        params.parallel_min = 0;
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| frames_of(spec.solver_with(params).unwrap(), &spec))
    };
    for threads in [2, 3] {
        let c = parallel(threads);
        // Bit-identical: the same bytes, not merely close.
        assert_eq!(a, c, "{threads} threads");
    }
    // Another seed gives another run.
    let other = run_frames(
        &scenes::scene("fountain-2d", Some(700), 8)
            .unwrap()
            .with_seconds(0.4),
        Execution::Sequential,
    );
    assert_ne!(a.last(), other.last());
}

#[test]
fn the_solver_is_deterministic_in_3d_too() {
    let spec = small("droplets-3d", 1500, 0.12);
    let a = run_frames(&spec, Execution::Sequential);
    let b = run_frames(&spec, Execution::Parallel);
    assert_eq!(a, b);
}

#[test]
fn written_frames_read_back_identically_with_splishsplash_layout() {
    let spec = small("wave-2d", 600, 0.08);
    let frames = run_frames(&spec, Execution::Parallel);
    let frame = frames.last().unwrap();
    let mut bytes = Vec::new();
    bgeo::write(&mut bytes, frame).unwrap();
    assert!(bgeo::is_gzip(&bytes));
    let back = bgeo::parse(&bytes).unwrap();
    assert_eq!(&back, frame);
    let names: Vec<(&str, usize, &str)> = back
        .attributes
        .iter()
        .map(|a| (a.name.as_str(), a.components, a.data.type_name()))
        .collect();
    assert_eq!(
        names,
        [
            ("id", 1, "int"),
            ("velocity", 3, "float"),
            ("density", 1, "float")
        ]
    );
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn the_writer_reproduces_splishsplash_bytes() {
    let data = require_data!();
    for scene in ["fountain2d", "dambreak2d", "dambreak3d"] {
        let path = data.join(format!(
            "splishsplash/{scene}/partio/ParticleData_Fluid_2.bgeo"
        ));
        let plain = bgeo::gunzip(&std::fs::read(&path).unwrap()).unwrap();
        let frame = bgeo::parse(&plain).unwrap();
        assert_eq!(bgeo::encode_plain(&frame), plain, "{scene}: byte for byte");
    }
    // Our frames have SPlisHSPlasH's header for the same particle count.
    let theirs = bgeo::gunzip(
        &std::fs::read(data.join("splishsplash/dambreak2d/partio/ParticleData_Fluid_1.bgeo"))
            .unwrap(),
    )
    .unwrap();
    let n = i32::from_be_bytes(theirs[9..13].try_into().unwrap()) as usize;
    let mut ours = small("wave-2d", 400, 0.0)
        .solver(Execution::Sequential)
        .unwrap()
        .frame();
    ours.positions.resize(n, Vec3::ZERO);
    for a in &mut ours.attributes {
        match &mut a.data {
            AttributeData::Float(v) => v.resize(n * a.components, 0.0),
            AttributeData::Int(v) => v.resize(n * a.components, 0),
        }
    }
    let header = 5 + 9 * 4 + (2 + 2 + 2 + 4 + 4) + (2 + 8 + 2 + 4 + 12) + (2 + 7 + 2 + 4 + 4);
    assert_eq!(&bgeo::encode_plain(&ours)[..header], &theirs[..header]);
}

#[test]
fn simulate_writes_a_splishsplash_sequence_caches_it_and_stops_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let spec = small("bubbles-2d", 500, 0.2);
    let cancel = AtomicBool::new(false);
    let mut seen = Vec::new();
    let summary = simulate_to_dir(
        &spec,
        &out,
        Execution::Parallel,
        &mut |p| seen.push(p.frame),
        &cancel,
    )
    .unwrap();
    assert_eq!(summary.outcome, RunOutcome::Simulated);
    assert_eq!(summary.frames, 6);
    assert_eq!(seen, vec![1, 2, 3, 4, 5, 6]);
    for k in 1..=6 {
        assert!(
            out.join(format!("partio/ParticleData_Fluid_{k}.bgeo"))
                .is_file()
        );
    }
    // Readers of SPlisHSPlasH output take radius, fps and dimension from
    // scene.json, and the air emitters from its kanagawa section.
    let sim = Simulation::open(&out, SimulationOptions::default()).unwrap();
    assert_eq!(sim.len(), 6);
    assert_eq!(sim.fps(), 25.0);
    assert_eq!(sim.radius(), spec.radius);
    assert_eq!(sim.dimension(), Dimension::Two);
    let settings =
        kanagawa::sequence::scene_json::read_scene_settings(&out.join("scene.json")).unwrap();
    assert_eq!(settings.air_emitters, spec.air_emitters);
    let raw = formats::read_file(&out.join("partio/ParticleData_Fluid_6.bgeo")).unwrap();
    assert_eq!(raw.len(), spec.initial_particles);

    // Nothing is simulated twice.
    let again = simulate_to_dir(&spec, &out, Execution::Parallel, &mut |_| {}, &cancel).unwrap();
    assert_eq!(again.outcome, RunOutcome::Cached);
    assert_eq!(again.replaced, None);
    // A manifest that cannot be read: simulated again, and the summary
    // says why, naming the file.
    let manifest = out.join(scenes::run::MANIFEST);
    std::fs::write(&manifest, b"{ not json").unwrap();
    assert!(matches!(
        scenes::run::cached_run(&spec, &out),
        scenes::run::CachedRun::Unreadable(_)
    ));
    let redone = simulate_to_dir(&spec, &out, Execution::Parallel, &mut |_| {}, &cancel).unwrap();
    assert_eq!(redone.outcome, RunOutcome::Simulated);
    let why = redone.replaced.expect("the reason");
    assert!(why.contains(scenes::run::MANIFEST), "{why}");
    assert_eq!(
        simulate_to_dir(&spec, &out, Execution::Parallel, &mut |_| {}, &cancel)
            .unwrap()
            .outcome,
        RunOutcome::Cached
    );
    // Another seed in the same folder replaces the run.
    let other = scenes::scene("bubbles-2d", Some(500), 9)
        .unwrap()
        .with_seconds(0.2);
    let replaced =
        simulate_to_dir(&other, &out, Execution::Parallel, &mut |_| {}, &cancel).unwrap();
    assert_eq!(replaced.outcome, RunOutcome::Simulated);

    // Cancelled after the third frame: only complete frames, not cached.
    let out2 = dir.path().join("cancelled");
    let stop = AtomicBool::new(false);
    let err = simulate_to_dir(
        &spec,
        &out2,
        Execution::Parallel,
        &mut |p| {
            if p.frame == 3 {
                stop.store(true, Ordering::Relaxed);
            }
        },
        &stop,
    )
    .unwrap_err();
    assert!(
        matches!(err, scenes::SimulateError::Cancelled { frames: 3 }),
        "{err}"
    );
    let names: Vec<String> = std::fs::read_dir(out2.join("partio"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
    for name in &names {
        assert!(formats::read_file(&out2.join("partio").join(name)).is_ok());
    }
    assert!(!scenes::run::is_complete(&spec, &out2));

    // A folder of someone else's frames is left alone.
    let foreign = dir.path().join("foreign");
    std::fs::create_dir_all(foreign.join("partio")).unwrap();
    std::fs::write(foreign.join("partio/ParticleData_Fluid_1.bgeo"), b"x").unwrap();
    let err =
        simulate_to_dir(&spec, &foreign, Execution::Parallel, &mut |_| {}, &cancel).unwrap_err();
    assert!(matches!(err, scenes::SimulateError::NotOurs(_)));
}

#[test]
fn the_cache_key_follows_the_parameters() {
    let a = scenes::cache_key(&small("rain-2d", 900, 1.0));
    assert_eq!(a, scenes::cache_key(&small("rain-2d", 900, 1.0)));
    assert_ne!(a, scenes::cache_key(&small("rain-2d", 900, 2.0)));
    assert_ne!(a, scenes::cache_key(&small("rain-2d", 901, 1.0)));
    assert!(a.starts_with("rain-2d-n"));
}

/// Mechanical energy per unit mass (J/kg): ½|v|² + g (y − floor).
fn energy(solver: &Solver, spec: &SceneSpec) -> f64 {
    let g = spec.gravity.length() as f64;
    let floor = spec.domain.min.y;
    let sum: f64 = solver
        .positions()
        .iter()
        .zip(solver.velocities())
        .map(|(x, v)| 0.5 * v.length_squared() as f64 + g * (x.y - floor) as f64)
        .sum();
    sum / solver.len() as f64
}

/// Runs `spec` to its end, checking every frame: nothing outside the
/// domain, no energy gained (there are no emitters), the density
/// solver's average error and the frames' average compression within 1%.
/// Returns the median speed at the end.
fn run_checked(spec: &SceneSpec) -> f32 {
    assert!(spec.emitters.is_empty());
    let mut solver = spec.solver(Execution::Parallel).unwrap();
    let e0 = energy(&solver, spec);
    let mut worst = 0.0f32;
    for k in 2..=spec.frames() {
        solver.advance_to(spec.frame_time(k), |s| worst = worst.max(s.density.error));
        let t = spec.frame_time(k);
        let name = &spec.name;
        assert!(
            solver.positions().iter().all(|p| inside(spec, *p)),
            "{name}: a particle left the domain by t = {t:.2} s"
        );
        let gain = energy(&solver, spec) - e0;
        assert!(
            gain < 0.02,
            "{name}: {gain:+.3} J/kg gained by t = {t:.2} s"
        );
        let rho0 = spec.rest_density;
        let density = solver.densities();
        let compression = density
            .iter()
            .map(|d| (d / rho0 - 1.0).max(0.0))
            .sum::<f32>()
            / density.len() as f32;
        assert!(
            compression <= 0.01,
            "{name}: compressed by {:.2}% at t = {t:.2} s",
            100.0 * compression
        );
    }
    assert!(
        worst <= 0.01,
        "{}: density error {:.2}%",
        spec.name,
        100.0 * worst
    );
    let mut speeds: Vec<f32> = solver.velocities().iter().map(|v| v.length()).collect();
    speeds.sort_by(f32::total_cmp);
    speeds[speeds.len() / 2]
}

/// Issue 13: at ν = 0.001 m²/s (a tenth of SPlisHSPlasH's demo value) the
/// built-in 2D scenes run to their end (small sizes; the full sizes are in
/// the solver's module docs).
fn runs_to_the_end_at_low_viscosity(name: &str) {
    let spec = scenes::scene(name, Some(1500), 7)
        .unwrap()
        .with_viscosity(0.001);
    assert!(spec.seconds >= 3.0, "{name}: its whole duration");
    run_checked(&spec);
}

#[test]
fn wave_2d_runs_to_the_end_at_low_viscosity() {
    runs_to_the_end_at_low_viscosity("wave-2d");
}

#[test]
fn splash_2d_runs_to_the_end_at_low_viscosity() {
    runs_to_the_end_at_low_viscosity("splash-2d");
}

#[test]
fn bubbles_2d_runs_to_the_end_at_low_viscosity() {
    runs_to_the_end_at_low_viscosity("bubbles-2d");
}

/// A still pool 64 particles deep at ν = 0.001 stays still. With steps at
/// SPlisHSPlasH's 5 ms limit it did not: the density solver could not lift
/// gravity's compression off the floor within its iterations, and the pool
/// erupted within 0.2 s (median speed 1.4 m/s, +13 J/kg).
#[test]
fn a_deep_still_pool_stays_still_at_low_viscosity() {
    let spec = small("bubbles-2d", 4000, 0.6).with_viscosity(0.001);
    let median = run_checked(&spec);
    assert!(median < 0.15, "median speed {median} m/s");
}
