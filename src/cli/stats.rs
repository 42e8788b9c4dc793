//! `kanagawa stats`: per frame the count per state, the total air and the
//! water area (2D) or volume (3D), so behaviour can be checked without
//! looking; with `--artifacts`, the meters of the look on rendered frames;
//! with `--bubbles`, the motion of the bubbles along the sequence.

use clap::Args;
use serde::Serialize;

use super::progress;
use super::render::{FrameRenderer, parse_size};
use super::stylize::{Job, StylizeArgs};
use crate::measure::{
    BubbleTracker, flat_look_overrides, lambert_look_overrides, measure_artifacts,
    shading_roughness,
};
use crate::pipeline::frame_stats;
use crate::sequence::Dimension;

#[derive(Args, Debug)]
pub struct StatsArgs {
    #[command(flatten)]
    pub stylize: StylizeArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also measure the look on rendered frames: 2D pinholes and hair of the
    /// water layer (flat look), 3D shading roughness (Lambert look).
    #[arg(long)]
    pub artifacts: bool,
    /// Instead of the table: follow every drawn bubble from its birth to its
    /// end over every frame from the first chosen to the last, and print
    /// their numbers (bubbles, lifetime, stuck share, steps relative to the
    /// water, rise speed, how they ended; README "Bubble motion").
    #[arg(long, conflicts_with = "artifacts")]
    pub bubbles: bool,
    /// Size of the measured renders (default 1280x720 in 2D, 960x540 in 3D).
    #[arg(long, value_name = "WxH", requires = "artifacts")]
    pub size: Option<String>,
    /// 2D: the world rectangle of the measured renders, `x0,y0,x1,y1` (default: the particles' bounding box).
    #[arg(
        long,
        value_name = "x0,y0,x1,y1",
        allow_hyphen_values = true,
        requires = "artifacts"
    )]
    pub view: Option<String>,
}

/// The meters of one frame's look.
#[derive(Debug, Serialize, Default)]
pub struct LookStats {
    /// 2D: enclosed holes smaller than π(5R)² in a water body (look2d_v2's holes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holes: Option<usize>,
    /// 2D: background a closing by a disc of 2R fills, per px of body outline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub notch: Option<f64>,
    /// 2D: enclosed holes with 3 particles within 2R of their centre (look2d's pinholes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pinholes: Option<usize>,
    /// 2D: thin-strand pixels per pixel of body outline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hair: Option<f64>,
    /// 2D: pixels of water bodies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body_px: Option<usize>,
    /// 3D: mean |Laplacian| of the Lambert shading over the water.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f64>,
}

/// Renders frames with the look the meters read and measures them.
struct LookMeter {
    renderer: FrameRenderer,
    view: Option<crate::render::View2D>,
}

impl LookMeter {
    fn new(job: &Job, size: Option<&str>, view: Option<&str>) -> anyhow::Result<Self> {
        let three = job.sim.dimension() == Dimension::Three;
        let default_size = if three { "960x540" } else { "1280x720" };
        let (width, height) = parse_size(size.unwrap_or(default_size))?;
        let mut preset = job.preset.clone();
        let overrides = if three {
            lambert_look_overrides()
        } else {
            flat_look_overrides()
        };
        preset.values.extend(overrides);
        let flat = Job {
            sim: job.sim.clone(),
            preset,
            frames: job.frames.clone(),
            state: job.state.clone(),
            state_budget: job.state_budget,
        };
        let renderer = FrameRenderer::new(flat, width, height, view, None)?;
        let view = renderer.view_2d();
        Ok(Self { renderer, view })
    }

    fn measure(&self, index: usize) -> anyhow::Result<LookStats> {
        let image = self.renderer.render(index)?;
        Ok(match self.view {
            Some(view) => {
                let sim = &self.renderer.job.sim;
                let frame = sim.frame(index)?;
                let a = measure_artifacts(&image, &frame.positions, view, sim.radius());
                LookStats {
                    holes: Some(a.holes),
                    notch: Some(a.notch),
                    pinholes: Some(a.pinholes),
                    hair: Some(a.hair),
                    body_px: Some(a.body_px),
                    ..Default::default()
                }
            }
            None => LookStats {
                roughness: shading_roughness(&image),
                ..Default::default()
            },
        })
    }
}

/// A frame's row of the table (and object of the JSON).
#[derive(Debug, Serialize)]
pub struct StatsRow {
    pub frame: i64,
    pub droplet: usize,
    pub concave: usize,
    pub bubble: usize,
    pub foam: usize,
    pub air: f64,
    /// Area (2D) or volume (3D) of the water layer, in simulation units.
    pub water: f64,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub look: Option<LookStats>,
}

pub fn run(args: StatsArgs) -> anyhow::Result<()> {
    let job = args.stylize.open()?;
    let params = job.params();
    let timeline = job.visual_state()?;
    if args.bubbles {
        let (first, last) = (job.frames.first, job.frames.last);
        let bar = progress::bar(last - first + 1, "following bubbles");
        let gravity = glam::Vec3::from_array(params.gravity);
        let pops_drawn =
            params.bubble_pop != crate::params::BubblePop::None && params.pop_duration > 0.0;
        let mut tracker: Option<BubbleTracker> = None;
        for i in first..=last {
            let visual = timeline.get(&job.sim, i)?;
            let (particles, radius) = crate::pipeline::visual_particles(&job.sim, i, &visual)?;
            tracker
                .get_or_insert_with(|| BubbleTracker::new(radius, gravity, pops_drawn))
                .add(i, &particles, &visual);
            bar.inc(1);
        }
        bar.finish_and_clear();
        let motion = tracker.map(BubbleTracker::finish).unwrap_or_default();
        if args.json {
            println!(
                "{}",
                serde_json::to_string(&serde_json::json!({ "bubbles": motion }))?
            );
        } else {
            for line in motion.lines() {
                println!("{line}");
            }
        }
        return Ok(());
    }
    let meter = if args.artifacts {
        Some(LookMeter::new(
            &job,
            args.size.as_deref(),
            args.view.as_deref(),
        )?)
    } else {
        None
    };
    let bar = progress::bar(job.frames.len(), "measuring");
    let mut frames = Vec::new();
    for i in job.frames.indices() {
        let visual = timeline.get(&job.sim, i)?;
        let stats = frame_stats(&job.sim, i, &visual, &params)?;
        let [droplet, concave, bubble, foam] = stats.counts;
        frames.push(StatsRow {
            frame: job.sim.info().frame_numbers[i],
            droplet,
            concave,
            bubble,
            foam,
            air: stats.air,
            water: stats.water.unwrap_or_default(),
            look: meter.as_ref().map(|m| m.measure(i)).transpose()?,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&serde_json::json!({ "frames": frames }))?
        );
        return Ok(());
    }
    let unit = if job.sim.dimension() == Dimension::Two {
        "area"
    } else {
        "volume"
    };
    let look_header = match (&meter, job.sim.dimension()) {
        (None, _) => String::new(),
        (Some(_), Dimension::Two) => format!(" {:>6} {:>6} {:>6}", "holes", "notch", "hair"),
        (Some(_), Dimension::Three) => format!(" {:>10}", "roughness"),
    };
    println!(
        "{:>6} {:>9} {:>8} {:>7} {:>6} {:>10} {:>12}{look_header}",
        "frame",
        "droplet",
        "concave",
        "bubble",
        "foam",
        "air",
        format!("water {unit}")
    );
    for f in &frames {
        let look = match &f.look {
            None => String::new(),
            Some(l) => match (l.holes, l.notch, l.hair, l.roughness) {
                (Some(p), Some(n), Some(h), _) => format!(" {p:>6} {n:>6.3} {h:>6.3}"),
                (_, _, _, Some(r)) => format!(" {r:>10.3}"),
                _ => format!(" {:>10}", "-"),
            },
        };
        println!(
            "{:>6} {:>9} {:>8} {:>7} {:>6} {:>10.3} {:>12.6}{look}",
            f.frame, f.droplet, f.concave, f.bubble, f.foam, f.air, f.water
        );
    }
    if let Some(summary) = look_summary(&frames) {
        println!("{summary}");
    }
    Ok(())
}

/// One line over all frames: holes mean / max, notch mean / max and hair
/// mean / max (2D, as look2d_v2 prints them), or the mean roughness (3D).
fn look_summary(frames: &[StatsRow]) -> Option<String> {
    let looks: Vec<&LookStats> = frames.iter().filter_map(|f| f.look.as_ref()).collect();
    if looks.is_empty() {
        return None;
    }
    let n = looks.len() as f64;
    let holes: Vec<usize> = looks.iter().filter_map(|l| l.holes).collect();
    if !holes.is_empty() {
        let values = |f: fn(&LookStats) -> Option<f64>| -> (f64, f64) {
            let v: Vec<f64> = looks.iter().filter_map(|l| f(l)).collect();
            (
                v.iter().sum::<f64>() / n,
                v.iter().cloned().fold(0.0, f64::max),
            )
        };
        let (notch, notch_max) = values(|l| l.notch);
        let (hair, hair_max) = values(|l| l.hair);
        return Some(format!(
            "frames {}  holes/frame mean {:.1} max {}  notch px per outline px mean {:.2} max {:.2}  hair mean {:.2} max {:.2}",
            looks.len(),
            holes.iter().sum::<usize>() as f64 / n,
            holes.iter().max().unwrap_or(&0),
            notch,
            notch_max,
            hair,
            hair_max
        ));
    }
    let rough: Vec<f64> = looks.iter().filter_map(|l| l.roughness).collect();
    (!rough.is_empty()).then(|| {
        format!(
            "frames {}  roughness mean {:.2} max {:.2}",
            rough.len(),
            rough.iter().sum::<f64>() / rough.len() as f64,
            rough.iter().cloned().fold(0.0, f64::max)
        )
    })
}
