//! Bubble motion as numbers (`kanagawa stats --bubbles`): every drawn
//! bubble followed from its birth to its end by its identity (the air it
//! carries, [`crate::state::bubbles`]), over consecutive frames.
//!
//! Per pair of consecutive frames in which a bubble is drawn (a
//! *bubble-frame*), with c its drawn centre and x the position of the
//! particle that carried its air in the first of the two frames:
//! - its **step** is |Δc − Δx| in R: how far the drawn bubble moved
//!   relative to the water that carried it (a bubble carried along by a
//!   wave does not jump, however fast the wave; one whose air hops 3 R
//!   does);
//! - it is **stuck** where |Δc| < 0.1 R: the bubble did not move at all;
//! - its **rise** is the step's component against gravity over Δt (m/s);
//! - its **jerk** is how much the step (as a vector) changed from the
//!   bubble-frame before, in R: a bubble rising steadily, however fast, has
//!   none; one whose air hops and then rests has the hop.
//!
//! A bubble's lifetime runs from the first frame it is drawn in to the last;
//! how it ended is the state machine's record (reached the surface, merged
//! into a larger bubble, flew off as spray, left the simulation), or still
//! alive in the last frame measured, and of those that reached the surface
//! how many left a pop that is drawn. Every bubble is under the water: at
//! the surface the machine makes it foam or bursts it.

use std::collections::HashMap;

use glam::Vec3;
use serde::Serialize;

use crate::sequence::ParticleFrame;
use crate::state::VisualFrame;
use crate::state::bubbles::BubbleEndKind;

/// A drawn centre that moves less than this (in R) between frames did not move.
pub const STUCK_STEP: f32 = 0.1;

/// How the bubbles of a sequence ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct BubbleEnds {
    /// Reached the surface: their air became or joined foam, or burst.
    pub surface: usize,
    /// Of those, the ones whose pop is drawn (`bubble_pop`): a ring, a
    /// puff of foam, or both, where it reached the surface.
    pub surface_popped: usize,
    /// Their air joined a larger bubble.
    pub merged: usize,
    /// Flew off with their water as spray.
    pub spray: usize,
    /// Their particle left the simulation.
    pub left: usize,
    /// Still drawn in the last frame measured.
    pub alive: usize,
}

/// The numbers of a sequence's bubble motion.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BubbleMotion {
    /// Bubbles drawn in at least one frame.
    pub bubbles: usize,
    /// Pairs of consecutive frames with the same bubble drawn in both.
    pub bubble_frames: usize,
    /// Mean time from a bubble's first frame to its last (s).
    pub mean_lifetime: f64,
    /// Share of the bubble-frames whose drawn centre did not move.
    pub stuck_share: f64,
    /// The 99th percentile of the steps relative to the water (R).
    pub step_p99: f64,
    /// The largest step relative to the water (R).
    pub step_max: f64,
    /// The 99th percentile of the jerks (R).
    pub jerk_p99: f64,
    /// The largest jerk (R).
    pub jerk_max: f64,
    /// Mean rise against gravity relative to the water (m/s).
    pub mean_rise_speed: f64,
    pub ends: BubbleEnds,
}

/// Where a bubble was last drawn.
#[derive(Debug, Clone, Copy)]
struct Seen {
    first_time: f32,
    last_time: f32,
    centre: Vec3,
    /// The id and position of the particle carrying its air.
    carrier: (i64, Vec3),
    /// Its step into this frame (relative to the water), if it had one.
    step: Option<Vec3>,
    last_index: usize,
}

/// Follows the bubbles of consecutive frames; [`finish`](Self::finish) gives the numbers.
pub struct BubbleTracker {
    radius: f32,
    up: Vec3,
    seen: HashMap<(u32, i64), Seen>,
    /// Lifetimes of the bubbles that ended.
    lifetimes: Vec<f32>,
    steps: Vec<f32>,
    jerks: Vec<f32>,
    rises: Vec<f32>,
    stuck: usize,
    ends: BubbleEnds,
    last: Option<(usize, f32)>,
    /// Whether pops are drawn (`bubble_pop` other than none).
    pops_drawn: bool,
}

impl BubbleTracker {
    /// `radius`: the particle radius R the visual state is of; `gravity`
    /// sets "up"; `pops_drawn`: whether the look draws pops.
    pub fn new(radius: f32, gravity: Vec3, pops_drawn: bool) -> Self {
        Self {
            radius,
            up: -gravity.normalize_or_zero(),
            seen: HashMap::new(),
            lifetimes: Vec::new(),
            steps: Vec::new(),
            jerks: Vec::new(),
            rises: Vec::new(),
            stuck: 0,
            ends: BubbleEnds::default(),
            last: None,
            pops_drawn,
        }
    }

    /// Adds frame `index` (the particles its visual state is of and that
    /// state). Frames come in order; a gap ends no bubble but links none
    /// across it.
    pub fn add(&mut self, index: usize, particles: &ParticleFrame, visual: &VisualFrame) {
        let time = particles.time;
        let previous = self.last.filter(|&(k, _)| k + 1 == index);
        for e in &visual.ended_bubbles {
            if let Some(s) = self.seen.remove(&(e.born_frame, e.born_id)) {
                self.lifetimes.push(s.last_time - s.first_time);
                let popped = self.pops_drawn
                    && visual.pops.iter().any(|p| {
                        p.age == 0.0 && (p.born_frame, p.born_id) == (e.born_frame, e.born_id)
                    });
                self.ends.surface_popped += usize::from(e.kind == BubbleEndKind::Surface && popped);
                let count = match e.kind {
                    BubbleEndKind::Surface => &mut self.ends.surface,
                    BubbleEndKind::Merged => &mut self.ends.merged,
                    BubbleEndKind::Spray => &mut self.ends.spray,
                    BubbleEndKind::Lost => &mut self.ends.left,
                };
                *count += 1;
            }
        }
        for b in &visual.bubbles {
            let c = b.carrier as usize;
            let centre = particles.positions[c] + b.offset;
            let carrier = (particles.ids[c], particles.positions[c]);
            let entry = self.seen.entry(b.identity()).or_insert(Seen {
                first_time: time,
                last_time: time,
                centre,
                carrier,
                step: None,
                last_index: index,
            });
            let mut step = None;
            if let Some((k, t0)) = previous
                && entry.last_index == k
            {
                let dt = time - t0;
                let moved = centre - entry.centre;
                // The water that carried it: its carrier of the last frame.
                let (id, x0) = entry.carrier;
                let carried = particles
                    .index_of(id)
                    .map_or(Vec3::ZERO, |j| particles.positions[j] - x0);
                let relative = moved - carried;
                self.steps.push(relative.length() / self.radius);
                if let Some(before) = entry.step {
                    self.jerks.push((relative - before).length() / self.radius);
                }
                step = Some(relative);
                if moved.length() < STUCK_STEP * self.radius {
                    self.stuck += 1;
                }
                if dt > 0.0 {
                    self.rises.push(relative.dot(self.up) / dt);
                }
            }
            *entry = Seen {
                last_time: time,
                centre,
                carrier,
                step,
                last_index: index,
                ..*entry
            };
        }
        self.last = Some((index, time));
    }

    pub fn finish(mut self) -> BubbleMotion {
        let alive = self.seen.len();
        self.lifetimes
            .extend(self.seen.values().map(|s| s.last_time - s.first_time));
        self.ends.alive = alive;
        let bubbles = self.lifetimes.len();
        let mean = |v: &[f32]| {
            if v.is_empty() {
                0.0
            } else {
                v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64
            }
        };
        let (step_p99, step_max) = percentile_and_max(&self.steps);
        let (jerk_p99, jerk_max) = percentile_and_max(&self.jerks);
        BubbleMotion {
            bubbles,
            bubble_frames: self.steps.len(),
            mean_lifetime: mean(&self.lifetimes),
            stuck_share: if self.steps.is_empty() {
                0.0
            } else {
                self.stuck as f64 / self.steps.len() as f64
            },
            step_p99,
            step_max,
            jerk_p99,
            jerk_max,
            mean_rise_speed: mean(&self.rises),
            ends: self.ends,
        }
    }
}

/// The 99th percentile (the smallest value at least 99% of them do not
/// exceed) and the largest of `values`; 0 for none.
fn percentile_and_max(values: &[f32]) -> (f64, f64) {
    let mut v = values.to_vec();
    v.sort_unstable_by(f32::total_cmp);
    match v.last() {
        None => (0.0, 0.0),
        Some(&max) => {
            let k = ((v.len() as f64 * 0.99).ceil() as usize).clamp(1, v.len()) - 1;
            (v[k] as f64, max as f64)
        }
    }
}

impl BubbleMotion {
    /// The numbers as lines of text.
    pub fn lines(&self) -> Vec<String> {
        let e = &self.ends;
        vec![
            format!("bubbles                {}", self.bubbles),
            format!("bubble-frames          {}", self.bubble_frames),
            format!("mean lifetime          {:.2} s", self.mean_lifetime),
            format!(
                "stuck                  {:.1}% of bubble-frames",
                100.0 * self.stuck_share
            ),
            format!(
                "step (relative to the water)  p99 {:.2} R  max {:.2} R",
                self.step_p99, self.step_max
            ),
            format!(
                "jerk (change of the step)     p99 {:.2} R  max {:.2} R",
                self.jerk_p99, self.jerk_max
            ),
            format!(
                "mean rise speed        {:.3} m/s (relative to the water)",
                self.mean_rise_speed
            ),
            format!(
                "ended                  surface {} ({} with a pop)  merged {}  spray {}  left the simulation {}  alive at the end {}",
                e.surface, e.surface_popped, e.merged, e.spray, e.left, e.alive
            ),
        ]
    }
}
