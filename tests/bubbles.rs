//! Bubble motion (DESIGN.md §4, "Drawn bubbles"; `kanagawa stats
//! --bubbles`): the numbers of one bubble rising through a still pool,
//! with the gradual travel and with the paper's hops.

mod common;

use std::sync::Arc;

use glam::Vec3;
use kanagawa::fields::shapes::BubbleShape;
use kanagawa::measure::{BubbleMotion, BubbleTracker};
use kanagawa::params::{AirEmitter, BubblePop, Params};
use kanagawa::pipeline::frame_field;
use kanagawa::sequence::{Dimension, Simulation};
use kanagawa::state::bubbles::STEER;
use kanagawa::state::{ParticleState, VisualTimeline};

const R: f32 = 0.0125;
const FPS: f32 = 25.0;
const DT: f32 = 1.0 / FPS;

/// A still 2D pool of 40 × 24 particles (0.6 m deep), the same for every frame.
fn still_pool(frames: usize) -> Arc<Simulation> {
    common::still_pool(frames, R, FPS).0
}

/// An emitter that makes one bubble, on the particle at (0.5125, 0.1125),
/// in the frame at t = 0.04 s.
fn one_bubble() -> Vec<AirEmitter> {
    vec![AirEmitter {
        center: Vec3::new(0.5125, 0.1125, 0.0),
        radius: 0.01,
        rate: FPS,
        air: 0.8,
        start: 0.0,
        end: 0.06,
    }]
}

/// The bubble numbers of the pool over `frames` frames, and how many frames
/// a bubble particle was in.
fn measure(params: &Params, frames: usize) -> (BubbleMotion, usize) {
    let sim = still_pool(frames);
    let emitters = one_bubble();
    let mut timeline = VisualTimeline::new(sim.clone(), params, &emitters);
    let never = std::sync::atomic::AtomicBool::new(false);
    timeline
        .compute_until(frames - 1, &never, |_, _| {})
        .unwrap();
    let mut tracker = BubbleTracker::new(R, Vec3::from_array(params.gravity), true);
    let mut with_bubble = 0;
    for k in 0..frames {
        let visual = timeline.get(k).unwrap();
        let bubbles = visual.counts()[ParticleState::Bubble.index()];
        assert!(bubbles <= 1, "frame {k}: {bubbles} bubble particles");
        assert_eq!(
            visual.bubbles.len(),
            bubbles,
            "frame {k}: a drawn bubble a bubble"
        );
        with_bubble += bubbles;
        tracker.add(k, &sim.frame(k).unwrap(), &visual);
    }
    (tracker.finish(), with_bubble)
}

#[test]
fn one_bubble_in_a_still_pool_rises_steadily_to_the_surface() {
    let mut p = Params::defaults(Dimension::Two);
    p.concave_enabled = false;
    p.bubble_travel_speed = 0.25;
    let (m, frames_with_bubble) = measure(&p, 150);
    let travel = p.bubble_travel_speed * DT / R;
    assert_eq!(m.bubbles, 1, "{m:?}");
    assert_eq!(m.bubble_frames, frames_with_bubble - 1, "{m:?}");
    // It reached the surface (and became foam) within the sequence.
    assert_eq!(
        (
            m.ends.surface,
            m.ends.merged,
            m.ends.spray,
            m.ends.left,
            m.ends.alive
        ),
        (1, 0, 0, 0, 0),
        "{m:?}"
    );
    assert_eq!(m.ends.surface_popped, 1, "{m:?}");
    let lifetime = (frames_with_bubble - 1) as f64 * DT as f64;
    assert!(
        (m.mean_lifetime - lifetime).abs() < 1e-4,
        "{m:?} against {lifetime}"
    );
    // It never rests, never moves faster than the travel speed relative to
    // the (still) water, and turns its path in curves.
    assert_eq!(m.stuck_share, 0.0, "{m:?}");
    assert!(m.step_max <= travel as f64 + 1e-3, "{m:?}");
    assert!(m.step_p99 >= 0.9 * travel as f64, "{m:?}");
    assert!(m.jerk_max <= (2.0 * STEER * travel) as f64 + 1e-3, "{m:?}");
    // It rises at most at the travel speed and at least at half of it;
    // from 0.11 m to the top row at 0.59 m takes at least 0.48 / 0.25 s.
    let u = p.bubble_travel_speed as f64;
    assert!(
        m.mean_rise_speed <= u + 1e-3 && m.mean_rise_speed >= 0.5 * u,
        "{m:?}"
    );
    assert!(m.mean_lifetime >= 0.48 / u - 2.0 * DT as f64, "{m:?}");
}

#[test]
fn with_the_papers_hops_the_same_bubble_rests_and_jumps() {
    let mut p = Params::defaults(Dimension::Two);
    p.concave_enabled = false;
    p.bubble_travel_speed = 0.0;
    let (m, frames_with_bubble) = measure(&p, 80);
    assert_eq!(m.bubbles, 1, "{m:?}");
    assert_eq!(m.ends.surface, 1, "{m:?}");
    assert_eq!(m.bubble_frames, frames_with_bubble - 1, "{m:?}");
    // It waits out its minimum life where it was born (0.08 s: the frame
    // after its birth it has not moved), then its air hops a neighbour a
    // frame: the drawn bubble jumps by a support radius.
    let stuck = m.stuck_share * m.bubble_frames as f64;
    assert!(stuck >= 0.5, "{m:?}");
    assert!(m.step_max > 2.0 && m.jerk_max > 2.0, "{m:?}");
    assert!(m.mean_rise_speed > 0.5, "{m:?}");
}

#[test]
fn a_bubble_at_the_surface_pops_with_a_widening_ring_or_a_puff_of_foam() {
    let frames = 150;
    let sim = still_pool(frames);
    let mut p = Params::defaults(Dimension::Two);
    p.concave_enabled = false;
    p.bubble_travel_speed = 0.25;
    let emitters = one_bubble();
    let mut timeline = VisualTimeline::new(sim.clone(), &p, &emitters);
    let never = std::sync::atomic::AtomicBool::new(false);
    timeline
        .compute_until(frames - 1, &never, |_, _| {})
        .unwrap();
    let end = (0..frames)
        .find(|&k| !timeline.get(k).unwrap().ended_bubbles.is_empty())
        .expect("the bubble reaches the surface");
    let pop_frames = (p.pop_duration / DT).round() as usize;
    let mut extra = |p: &Params, k: usize| {
        let visual = timeline.get(k).unwrap();
        let field = frame_field(&sim, k, &visual, p, None).unwrap();
        let [_, _, bubbles, foam] = visual.counts();
        let rings: Vec<(f32, f32)> = field.shapes.bubbles[bubbles..]
            .iter()
            .map(|(_, b)| match b {
                BubbleShape::Ring(r) => (r.profile.r_o, r.phi_max),
                BubbleShape::Solid(_) => panic!("2D pops are rings"),
            })
            .collect();
        (rings, field.shapes.foam.len() - foam)
    };
    // A ring: from the bubble's own size and φ_max, wider and fainter each
    // frame, gone after the pop duration.
    let rings: Vec<Vec<(f32, f32)>> = (end..end + pop_frames + 2)
        .map(|k| extra(&p, k).0)
        .collect();
    for (k, r) in rings[..pop_frames].iter().enumerate() {
        assert_eq!(r.len(), 1, "frame {}: {r:?}", end + k);
    }
    assert!(
        rings[pop_frames].is_empty() && rings[pop_frames + 1].is_empty(),
        "{rings:?}"
    );
    for w in rings[..pop_frames].windows(2) {
        assert!(w[1][0].0 > w[0][0].0 && w[1][0].1 < w[0][0].1, "{rings:?}");
    }
    assert!((rings[0][0].1 - p.bubble_phi_max).abs() < 1e-6, "{rings:?}");
    // A puff of foam instead, and nothing with the paper's.
    let mut foam = p.clone();
    foam.bubble_pop = BubblePop::Foam;
    let (rings, puffs) = extra(&foam, end + 1);
    assert!(rings.is_empty() && puffs == 1, "{rings:?} {puffs}");
    let mut none = p.clone();
    none.bubble_pop = BubblePop::None;
    assert_eq!(extra(&none, end + 1), (Vec::new(), 0));
}
