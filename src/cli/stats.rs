//! `kanagawa stats`: per frame the count per state, the total air and the
//! water area (2D) or volume (3D), so behaviour can be checked without looking.

use clap::Args;
use serde::Serialize;

use super::progress;
use super::stylize::StylizeArgs;
use crate::fields::measure_spacing;
use crate::pipeline::frame_field;
use crate::sequence::Dimension;

#[derive(Args, Debug)]
pub struct StatsArgs {
    #[command(flatten)]
    pub stylize: StylizeArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
pub struct FrameStats {
    pub frame: i64,
    pub droplet: usize,
    pub concave: usize,
    pub bubble: usize,
    pub foam: usize,
    pub air: f64,
    /// Area (2D) or volume (3D) of the water layer, in simulation units.
    pub water: f64,
}

pub fn run(args: StatsArgs) -> anyhow::Result<()> {
    let job = args.stylize.open()?;
    let params = job.params();
    let timeline = job.visual_state()?;
    let spacing = measure_spacing(job.sim.dimension()) * job.sim.radius();
    let bar = progress::bar(job.indices.clone().count(), "measuring");
    let mut frames = Vec::new();
    for i in job.indices.clone() {
        let visual = timeline
            .get(i)
            .expect("state computed up to the last frame");
        let field = frame_field(&job.sim, i, &visual, &params, None)?;
        let [droplet, concave, bubble, foam] = visual.counts();
        frames.push(FrameStats {
            frame: job.sim.info().frame_numbers[i],
            droplet,
            concave,
            bubble,
            foam,
            air: visual.total_air(),
            water: field.water_measure(spacing),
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
    println!(
        "{:>6} {:>9} {:>8} {:>7} {:>6} {:>10} {:>12}",
        "frame",
        "droplet",
        "concave",
        "bubble",
        "foam",
        "air",
        format!("water {unit}")
    );
    for f in &frames {
        println!(
            "{:>6} {:>9} {:>8} {:>7} {:>6} {:>10.3} {:>12.6}",
            f.frame, f.droplet, f.concave, f.bubble, f.foam, f.air, f.water
        );
    }
    Ok(())
}
