//! The visual state within a memory budget: a long sequence keeps its
//! checkpoints and recent frames within the budget, and a frame let go is
//! computed again to the same state as in one whole run, through the
//! timeline, the command line's visual source and the editor's session.

mod common;

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use glam::Vec2;
use kanagawa::params::{Preset, resolve_preset};
use kanagawa::pipeline::VisualSource;
use kanagawa::render::View2D;
use kanagawa::scenes::scene;
use kanagawa::sequence::Simulation;
use kanagawa::session::{Detail, Framing, RenderRequest, Renderer, Session};
use kanagawa::state::{VisualFrame, VisualTimeline};

/// The built-in splash, small and long (3 s, 75 frames): waves, crests,
/// bubbles and foam, so the state changes from frame to frame.
fn splash() -> &'static (tempfile::TempDir, Arc<Simulation>, Preset) {
    static SCENE: OnceLock<(tempfile::TempDir, Arc<Simulation>, Preset)> = OnceLock::new();
    SCENE.get_or_init(|| {
        let spec = scene("splash-2d", Some(1500), 1).unwrap().with_seconds(3.0);
        let (dir, sim) = common::simulated(&spec);
        (dir, Arc::new(sim), resolve_preset("splash-2d").unwrap())
    })
}

/// The state of every frame, every frame kept (the reference).
fn whole_run(sim: &Arc<Simulation>, preset: &Preset) -> Vec<Arc<VisualFrame>> {
    let params = preset.params(sim.dimension());
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    (0..sim.len()).map(|k| timeline.get(k).unwrap()).collect()
}

fn frame_bytes(frame: &VisualFrame) -> usize {
    std::mem::size_of::<VisualFrame>() + frame.heap_bytes()
}

#[test]
fn a_small_budget_keeps_checkpoints_and_recomputes_the_same_state() {
    let (_dir, sim, preset) = splash();
    let reference = whole_run(sim, preset);
    let one = frame_bytes(&reference[0]);
    // Room for about 12 frames of the 75.
    let budget = 12 * one;
    let params = preset.params(sim.dimension());
    let mut timeline =
        VisualTimeline::new(sim.clone(), &params, &preset.emitters).with_budget(budget);
    for (k, expected) in reference.iter().enumerate() {
        let frame = timeline.get(k).unwrap();
        assert_eq!(*frame, **expected, "frame {k} played forward");
        let memory = timeline.memory();
        assert!(
            memory.used <= memory.budget,
            "frame {k}: {} bytes kept of {}",
            memory.used,
            memory.budget
        );
    }
    let memory = timeline.memory();
    assert!(memory.interval >= 8, "{memory:?}");
    assert_eq!(
        timeline.recomputed(),
        0,
        "playing forward computes each frame once"
    );
    // Scrubbing back, to early frames and across the sequence, gives the
    // state of the whole run.
    for k in [1, 5, 0, 37, 36, 70, 2, 74, 9] {
        assert_eq!(
            *timeline.get(k).unwrap(),
            *reference[k],
            "frame {k} scrubbed to"
        );
        assert!(timeline.memory().used <= budget);
    }
    // Each frame let go was computed from a checkpoint less than an
    // interval before it.
    assert!(timeline.recomputed() > 0);
    assert!(timeline.recomputed() < 9 * memory.interval as u64);
}

#[test]
fn the_command_lines_visual_source_renders_any_frame_within_the_budget() {
    let (_dir, sim, preset) = splash();
    let reference = whole_run(sim, preset);
    let params = preset.params(sim.dimension());
    let budget = 6 * frame_bytes(&reference[0]);
    let source = VisualSource::prepare(
        sim,
        &params,
        &preset.emitters,
        None,
        10,
        budget,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .unwrap();
    for k in (10..sim.len()).chain([3, 60, 11]) {
        assert_eq!(*source.get(sim, k).unwrap(), *reference[k], "frame {k}");
    }
}

fn render_of(session: &mut Session, frame: usize) -> Vec<u8> {
    let first = session.simulation().frame(0).unwrap();
    let (lo, hi) = first.positions.iter().fold(
        (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(p.truncate()), hi.max(p.truncate())),
    );
    let view = View2D::fit(lo, hi, 0.1, 96, 64);
    session.request_render(RenderRequest {
        id: 0,
        frame,
        width: 96,
        height: 64,
        params: session_params(),
        target: Framing::Plane(view),
        renderer: Renderer::Cpu,
        detail: Detail::Full,
        overlay: Default::default(),
    });
    let result = session
        .wait_render(Duration::from_secs(60))
        .expect("a render");
    assert_eq!(result.shown_frame, frame);
    result.image.pixels
}

fn session_params() -> kanagawa::params::Params {
    let (_, sim, preset) = splash();
    preset.params(sim.dimension())
}

fn wait_ready(session: &Session) {
    let start = Instant::now();
    while session.ready_frames() < session.simulation().len()
        || session.measured_frames() < session.simulation().len()
    {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the state never finished"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_editors_session_scrubs_back_to_the_image_of_a_fresh_run() {
    let (_dir, sim, preset) = splash();
    let params = preset.params(sim.dimension());
    let one = frame_bytes(&whole_run(sim, preset)[0]);
    // A fresh session with room for every frame: the reference image of
    // an early frame.
    let mut fresh = Session::new(sim.clone(), &params, &preset.emitters);
    wait_ready(&fresh);
    let expected = render_of(&mut fresh, 4);
    assert_eq!(fresh.state_memory().interval, 1);
    drop(fresh);
    // A session with room for 10 frames, played to the end, then scrubbed
    // back.
    let mut small = Session::with_gpu(sim.clone(), &params, &preset.emitters, None, 10 * one);
    wait_ready(&small);
    let last = render_of(&mut small, sim.len() - 1);
    assert!(!last.is_empty());
    let memory = small.state_memory();
    assert!(
        memory.used <= memory.budget && memory.interval > 1,
        "{memory:?}"
    );
    assert_eq!(render_of(&mut small, 4), expected);
    // The statistics of every frame were measured, frames let go included.
    assert!(small.stats().iter().all(|s| s.water.is_some()));
}
