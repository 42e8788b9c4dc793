//! `kanagawa state`: the visual state of every frame, computed once into a
//! file that `render --state` and `export --state` render any chunk from.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::progress;
use super::stylize::StylizeArgs;
use crate::sequence::FrameRange;
use crate::state::{StateFileWriter, inputs_checksum};

#[derive(Args, Debug)]
pub struct StateArgs {
    #[command(flatten)]
    pub stylize: StylizeArgs,
    /// The state file to write.
    #[arg(long, value_name = "STATE")]
    pub out: PathBuf,
    /// Replace the file if it exists.
    #[arg(long)]
    pub overwrite: bool,
}

pub fn run(args: StateArgs) -> anyhow::Result<()> {
    if args.out.exists() && !args.overwrite {
        anyhow::bail!(
            "{} already exists; pass --overwrite to replace it",
            args.out.display()
        );
    }
    if args.stylize.state.is_some() {
        anyhow::bail!("`kanagawa state` computes the state: --state does not apply");
    }
    let mut job = args.stylize.open()?;
    // The state of every frame, whatever --frames says.
    job.frames = FrameRange::all(job.sim.len());
    let checksum = inputs_checksum(&job.sim, &job.params(), &job.emitters())
        .with_context(|| format!("reading {}", job.sim.info().source))?;
    let source = job.visual_state()?;
    // Frame by frame into the file: only the frames the state keeps within
    // its budget are in memory.
    let frames = job.sim.len();
    let mut writer = StateFileWriter::create(&args.out, checksum, frames)?;
    let bar = progress::bar(frames, "visual state");
    for i in 0..frames {
        let frame = source.get(&job.sim, i)?;
        writer.push(&frame)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let bytes = writer.finish()?;
    eprintln!(
        "wrote the visual state of {frames} frames to {} ({} kB, {} kB a frame)",
        args.out.display(),
        bytes / 1000,
        bytes / 1000 / frames.max(1) as u64
    );
    Ok(())
}
