//! The effect state machine (DESIGN.md §4) on built cases: a still pool
//! with an air emitter, and the bookkeeping of air and lifetimes.

mod common;

use std::sync::Arc;

use glam::Vec3;
use kanagawa::params::{AirEmitter, Params};
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};
use kanagawa::state::{ALLOWED_EDGES, ParticleState, VisualTimeline};

const R: f32 = 0.0125;
const FPS: f32 = 25.0;

/// A still 2D pool of 40 × 24 particles, the same for every frame.
fn still_pool(frames: usize) -> (Arc<Simulation>, f32) {
    common::still_pool(frames, R, FPS)
}

fn bubble_params() -> (Params, Vec<AirEmitter>) {
    let mut p = Params::defaults(Dimension::Two);
    p.concave_enabled = false;
    p.transfer_jitter = 0.3;
    let emitter = AirEmitter {
        center: Vec3::new(0.5, 0.05, 0.0),
        radius: 0.04,
        rate: 5.0,
        air: 0.8,
        start: 0.0,
        end: 1.6,
    };
    (p, vec![emitter])
}

fn min_life(p: &Params, s: ParticleState) -> f32 {
    match s {
        ParticleState::Droplet => 0.0,
        ParticleState::Concave => p.min_life_concave,
        ParticleState::Bubble => p.min_life_bubble,
        ParticleState::Foam => p.min_life_foam,
    }
}

#[test]
fn a_still_pool_with_an_air_emitter_grows_a_rising_bubble_column_that_foams_and_bursts() {
    let frames = 260;
    let (sim, top) = still_pool(frames);
    let (params, emitters) = bubble_params();
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &emitters);
    let never = std::sync::atomic::AtomicBool::new(false);
    timeline
        .compute_until(frames - 1, &never, |_, _| {})
        .unwrap();
    let frame = sim.frame(0).unwrap();
    let dt = 1.0 / FPS;

    let mut emitted = 0.0f64;
    let mut released = 0.0f64;
    let mut first_burst = None;
    let mut first_foam = None;
    let mut mean_bubble_height = Vec::new();
    for k in 1..frames {
        let (prev, now) = (timeline.get(k - 1).unwrap(), timeline.get(k).unwrap());
        let ledger = now.ledger;
        // Air is created by the emitter only and leaves by bursts only.
        assert_eq!(ledger.absorbed, 0.0);
        assert_eq!(
            ledger.released_spray
                + ledger.released_out_of_water
                + ledger.released_dissolved
                + ledger.lost,
            0.0
        );
        emitted += ledger.emitted;
        released += ledger.released_burst;
        assert!(
            (ledger.total - ledger.expected_total(prev.ledger.total)).abs() < 1e-5,
            "frame {k}: ledger does not add up"
        );
        assert!(
            (now.total_air() - (emitted - released)).abs() < 1e-4,
            "frame {k}: air {} ≠ emitted {emitted} − released {released}",
            now.total_air()
        );
        if ledger.released_burst > 0.0 && first_burst.is_none() {
            first_burst = Some(k);
        }
        // Only the allowed edges, each after its state's minimum lifetime.
        for (from, row) in now.changes.edges.iter().enumerate() {
            for (to, &count) in row.iter().enumerate() {
                if count > 0 && from != to {
                    let edge = (ParticleState::ALL[from], ParticleState::ALL[to]);
                    assert!(ALLOWED_EDGES.contains(&edge), "frame {k}: edge {edge:?}");
                }
            }
        }
        for i in 0..frame.len() {
            let (s0, s1) = (prev.state[i], now.state[i]);
            if s0 == s1 {
                continue;
            }
            let allowed = ALLOWED_EDGES.contains(&(s0, s1))
                || (s0 == ParticleState::Droplet
                    && s1 == ParticleState::Bubble
                    && now.changes.bubble_moves + now.changes.emitted_bubbles > 0);
            assert!(allowed, "frame {k}: particle {i} went {s0:?} → {s1:?}");
            if s0 == ParticleState::Bubble && s1 == ParticleState::Droplet {
                // Its air moved on (nothing flies off or bursts here): the
                // bubble goes on on another particle, or merged into one.
                let b = prev.bubbles.iter().find(|b| b.carrier as usize == i);
                let b = b.expect("a bubble particle has a drawn bubble");
                let goes_on = now.bubbles.iter().any(|n| n.identity() == b.identity())
                    || now
                        .ended_bubbles
                        .iter()
                        .any(|e| (e.born_frame, e.born_id) == b.identity());
                assert!(goes_on, "frame {k}: bubble {:?} vanished", b.identity());
                continue;
            }
            if s0 != ParticleState::Droplet {
                assert!(
                    prev.time_in_state[i] + dt >= min_life(&params, s0) - 1e-5,
                    "frame {k}: {s0:?} left after {} s",
                    prev.time_in_state[i] + dt
                );
            }
            if s0 == ParticleState::Foam {
                assert!(
                    prev.time_in_state[i] + dt >= prev.foam_lifetime[i] - 1e-5,
                    "foam burst before its lifetime"
                );
            }
        }
        // Foam sits at the surface.
        for i in 0..frame.len() {
            if now.state[i] == ParticleState::Foam {
                first_foam.get_or_insert(k);
                assert!(
                    frame.positions[i].y >= top - 2.5 * R,
                    "frame {k}: foam at y = {} below the surface {top}",
                    frame.positions[i].y
                );
            }
        }
        let heights: Vec<f32> = (0..frame.len())
            .filter(|&i| now.state[i] == ParticleState::Bubble)
            .map(|i| frame.positions[i].y)
            .collect();
        if !heights.is_empty() {
            mean_bubble_height.push((k, heights.iter().sum::<f32>() / heights.len() as f32));
        }
    }
    println!(
        "emitted {emitted:.2} air, first foam at frame {first_foam:?}, first burst at frame {first_burst:?}, mean bubble height {:?}",
        mean_bubble_height
            .iter()
            .step_by(5)
            .map(|(k, h)| format!("{k}:{h:.3}"))
            .collect::<Vec<_>>()
    );
    assert!(emitted > 5.0, "emitter made {emitted} air");
    // The column rises: the drawn bubbles travel at the bubble travel
    // speed through the still water (their paths wind a little), and the
    // mean bubble height climbs while they do.
    let first_foam = first_foam.expect("bubbles reach the surface");
    let rise = (top - 0.05) / params.bubble_travel_speed / dt;
    assert!(
        first_foam as f32 >= 0.9 * rise && first_foam as f32 <= 1.6 * rise + 5.0,
        "first foam at frame {first_foam}, {rise} frames to the top at the travel speed"
    );
    let early: Vec<f32> = mean_bubble_height
        .iter()
        .filter(|(k, _)| *k < 8)
        .map(|(_, h)| *h)
        .collect();
    let later: Vec<f32> = mean_bubble_height
        .iter()
        .filter(|(k, _)| (12..20).contains(k))
        .map(|(_, h)| *h)
        .collect();
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    assert!(
        mean(&later) > mean(&early) + 4.0 * R,
        "bubbles do not rise: {} then {}",
        mean(&early),
        mean(&later)
    );
    // Foam bursts after its lifetime; once the emitter stops, all air goes.
    let first_burst = first_burst.expect("foam bursts");
    assert!(
        first_burst as f32 * dt >= params.foam_lifetime_min,
        "burst at {} s",
        first_burst as f32 * dt
    );
    let last = timeline.get(frames - 1).unwrap();
    assert_eq!(last.counts()[ParticleState::Bubble.index()], 0);
    assert_eq!(
        last.counts()[ParticleState::Foam.index()],
        0,
        "foam left at the end"
    );
    assert!(last.total_air().abs() < 1e-6);
}

#[test]
fn switching_foam_off_makes_bubbles_burst_at_the_surface() {
    let (sim, _) = still_pool(90);
    let (mut params, emitters) = bubble_params();
    params.foam_enabled = false;
    let mut timeline = VisualTimeline::new(sim, &params, &emitters);
    let never = std::sync::atomic::AtomicBool::new(false);
    timeline.compute_until(89, &never, |_, _| {}).unwrap();
    let mut bursts = 0.0;
    for k in 0..90 {
        let f = timeline.get(k).unwrap();
        assert_eq!(f.counts()[ParticleState::Foam.index()], 0);
        bursts += f.ledger.released_burst;
    }
    assert!(bursts > 0.0);
}

#[test]
fn the_visual_state_is_deterministic_and_independent_of_threads() {
    let (sim, _) = still_pool(80);
    let (params, emitters) = bubble_params();
    let never = std::sync::atomic::AtomicBool::new(false);
    let mut a = VisualTimeline::new(sim.clone(), &params, &emitters);
    let mut b = VisualTimeline::new(sim.clone(), &params, &emitters).sequential();
    let mut c = VisualTimeline::new(sim, &params, &emitters);
    common::on_threads(2, || a.compute_until(79, &never, |_, _| {}).unwrap());
    b.compute_until(79, &never, |_, _| {}).unwrap();
    common::on_threads(3, || c.compute_until(79, &never, |_, _| {}).unwrap());
    for k in 0..80 {
        assert_eq!(
            *a.get(k).unwrap(),
            *b.get(k).unwrap(),
            "frame {k}: parallel ≠ sequential"
        );
        assert_eq!(
            *a.get(k).unwrap(),
            *c.get(k).unwrap(),
            "frame {k}: 2 threads ≠ 3 threads"
        );
    }
}

#[test]
fn a_state_parameter_change_invalidates_the_state_and_a_shape_change_does_not() {
    let (sim, _) = still_pool(10);
    let (params, emitters) = bubble_params();
    let never = std::sync::atomic::AtomicBool::new(false);
    let mut timeline = VisualTimeline::new(sim, &params, &emitters);
    timeline.compute_until(9, &never, |_, _| {}).unwrap();
    let mut shape = params.clone();
    shape.tail_mid_tangent = 1.1;
    assert!(!timeline.set_params(&shape, &emitters));
    assert_eq!(timeline.ready(), 10);
    let mut state = shape.clone();
    state.buoyancy = 3.0;
    assert!(timeline.set_params(&state, &emitters));
    assert_eq!(timeline.ready(), 0);
    timeline.compute_until(3, &never, |_, _| {}).unwrap();
    assert!(timeline.set_params(&state, &[]));
    assert_eq!(timeline.ready(), 0);
}

/// A 2D block of 10 × 10 particles falling at a constant 2 m/s onto a still
/// pool of 60 × 10, its lower edge `gap` above the pool's top at frame 0.
fn falling_block(frames: usize, gap: f32) -> (Arc<Simulation>, usize, f32, f32) {
    let pool = common::lattice(Vec3::new(R, R, 0.0), 60, 10, 1, R);
    let top = pool.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    // Jittered like simulated particles (a perfect lattice has no curvature
    // above κ*).
    let mut rng = common::Rng::new(5);
    let block: Vec<Vec3> = common::lattice(Vec3::new(0.6, top + gap, 0.0), 10, 10, 1, R)
        .into_iter()
        .map(|p| p + Vec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), 0.0) * R)
        .collect();
    let n_pool = pool.len();
    let speed = 2.0;
    let ids: Vec<i64> = (0..(n_pool + block.len()) as i64).collect();
    let frames = (0..frames)
        .map(|k| {
            let fall = Vec3::new(0.0, -speed * k as f32 / FPS, 0.0);
            let mut positions = pool.clone();
            positions.extend(block.iter().map(|&p| p + fall));
            let mut velocities = vec![Vec3::ZERO; n_pool];
            velocities.extend(vec![Vec3::new(0.0, -speed, 0.0); block.len()]);
            (k as i64, common::raw_frame(&positions, &velocities, &ids))
        })
        .collect();
    let options = SimulationOptions {
        fps: Some(FPS),
        radius: Some(R),
        dimension: Some(Dimension::Two),
        ..Default::default()
    };
    let sim = Simulation::from_frames("falling block", frames, options).unwrap();
    (Arc::new(sim), n_pool, top, speed)
}

#[test]
fn a_block_falling_onto_a_pool_has_no_crest_before_it_touches_the_water() {
    use kanagawa::kinematics::{Kinematics, KinematicsInput};
    let frames = 10;
    let gap = 0.5;
    let (sim, n_pool, top, speed) = falling_block(frames, gap);
    let params = Params::defaults(Dimension::Two);
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &[]);
    let never = std::sync::atomic::AtomicBool::new(false);
    timeline
        .compute_until(frames - 1, &never, |_, _| {})
        .unwrap();
    let support = params.support_factor * R;
    let mut checked = 0;
    let mut curvature_crests = 0;
    for k in 0..frames {
        let bottom = top + gap - speed * k as f32 / FPS;
        if bottom - top <= support {
            break; // touching the pool
        }
        checked += 1;
        let visual = timeline.get(k).unwrap();
        assert_eq!(
            visual.counts()[ParticleState::Concave.index()],
            0,
            "frame {k}: concave particles on a block in free fall"
        );
        // Ihmsen's curvature test alone would have found crests on its
        // leading face.
        let frame = sim.frame(k).unwrap();
        let kin = Kinematics::compute(
            KinematicsInput {
                positions: &frame.positions,
                velocities: &frame.velocities,
                dimension: Dimension::Two,
                radius: R,
                rest_density: sim.info().rest_density,
                masses: None,
            },
            &params.kinematics(),
        );
        curvature_crests += (n_pool..frame.len())
            .filter(|&i| {
                kin.surface[i]
                    && kin.curvature[i] > params.kappa_star
                    && frame.velocities[i].length() > params.crest_min_speed
            })
            .count();
    }
    assert!(checked >= 4, "only {checked} frames before the impact");
    assert!(
        curvature_crests > 0,
        "the curvature test alone finds no crest: the test shows nothing"
    );
}
