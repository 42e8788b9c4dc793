//! `kanagawa state`: the visual state of every frame, computed once into a
//! file that `render --state` and `export --state` render any chunk from.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::stylize::StylizeArgs;
use crate::sequence::FrameRange;
use crate::state::{inputs_checksum, write_state_file};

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
    let frames = (0..job.sim.len())
        .map(|i| source.get(&job.sim, i))
        .collect::<Result<Vec<_>, _>>()?;
    let bytes = write_state_file(&args.out, checksum, &frames)?;
    eprintln!(
        "wrote the visual state of {} frames to {} ({} kB, {} kB a frame)",
        frames.len(),
        args.out.display(),
        bytes / 1000,
        bytes / 1000 / frames.len().max(1) as u64
    );
    Ok(())
}
