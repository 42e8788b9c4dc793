//! `kanagawa export`: a frame range as MP4, animated GIF, PNG or SVG sequence.

use std::path::PathBuf;

use clap::Args;

use super::render::{FramingArgs, job_framing, parse_size};
use super::stylize::StylizeArgs;
use super::{interrupt, progress};
use crate::export::{ExportFormat, ExportSettings, Mp4Encoder};
use crate::pipeline::{ExportRequest, ExportStage, export_sequence};

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub stylize: StylizeArgs,
    /// `FILE.mp4` (H.264), `FILE.gif` (animated), or a folder (PNG sequence `frame_<number>.png` with alpha, numbered by the simulation's frame numbers as `render` names them; with `--format svg`, `frame_<number>.svg`).
    #[arg(long, value_name = "FILE|DIR")]
    pub out: PathBuf,
    /// The format, when not the one `--out` implies: `mp4`, `gif`, `png` (a PNG sequence) or `svg` (an SVG sequence: the 2D layers as vector paths, without the streak; 2D only).
    #[arg(long, value_name = "mp4|gif|png|svg")]
    pub format: Option<ExportFormat>,
    #[command(flatten)]
    pub framing: FramingArgs,
    /// Playback rate of the video when it should differ from the simulation's frame rate (`--fps`), e.g. for slow motion.
    #[arg(long, value_name = "FPS")]
    pub video_fps: Option<f32>,
    /// MP4 encoder: `builtin` (OpenH264, needs nothing installed), `ffmpeg` (the ffmpeg program with libx264), `auto` (= builtin).
    #[arg(long, value_name = "auto|builtin|ffmpeg", default_value = "auto")]
    pub encoder: Mp4Encoder,
    /// Replace an existing file (or the frames of an existing PNG sequence).
    #[arg(long)]
    pub overwrite: bool,
    /// 2D: also write each layer as a PNG sequence with alpha — water, water line, bubbles, foam, streak — in folders beside the output (`OUT_water/`, `OUT_water_line/`, …), for a compositor.
    #[arg(long)]
    pub layers: bool,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    let (width, height) = parse_size(&args.framing.size)?;
    let mut settings = match args.format {
        Some(format) => ExportSettings::with_format(&args.out, format),
        None => ExportSettings::new(&args.out)?,
    };
    let mut job = args.stylize.open()?;
    settings.fps = args.video_fps.unwrap_or(job.sim.fps());
    settings.overwrite = args.overwrite;
    settings.encoder = args.encoder;
    let format = settings.format;
    let fps = settings.fps;
    let framing = job_framing(
        &mut job,
        width,
        height,
        args.framing.view.as_deref(),
        args.framing.camera.as_deref(),
    )?;
    let request = ExportRequest {
        settings,
        frames: job.frames.clone(),
        width,
        height,
        params: job.params(),
        emitters: job.emitters(),
        framing,
        state_file: job.state.clone(),
        layers: args.layers,
        state_budget: job.state_budget,
    };
    interrupt::install();
    // One bar per stage: the visual state from the sequence's first frame, then the frames.
    let mut bar: Option<(ExportStage, indicatif::ProgressBar)> = None;
    let report = export_sequence(
        &job.sim,
        &request,
        |p| {
            if bar.as_ref().is_none_or(|(stage, _)| *stage != p.stage) {
                if let Some((_, old)) = bar.take() {
                    old.finish_and_clear();
                }
                let label = match p.stage {
                    ExportStage::State => "visual state".to_string(),
                    ExportStage::Frames => format!("exporting {}", format.name()),
                };
                bar = Some((p.stage, progress::bar(p.total, label)));
            }
            if let Some((_, b)) = &bar {
                b.set_position(p.done as u64);
            }
        },
        &interrupt::CANCEL,
    );
    if let Some((_, b)) = bar {
        b.finish_and_clear();
    }
    let report = report?;
    let what = match format {
        ExportFormat::PngSequence => format!("{} PNG image(s)", report.frames),
        ExportFormat::SvgSequence => format!("{} SVG file(s) (no streak layer)", report.frames),
        _ => format!("{} frame(s) at {fps} fps", report.frames),
    };
    eprintln!(
        "wrote {what} to {} ({}x{}, {}, {})",
        report.path.display(),
        report.width,
        report.height,
        human_bytes(report.bytes),
        report.encoder
    );
    if report.removed_stale > 0 {
        eprintln!(
            "removed {} frame file(s) of the earlier, longer sequence",
            report.removed_stale
        );
    }
    if (report.width, report.height) != (width, height) {
        eprintln!(
            "note: H.264 needs an even size: padded {width}x{height} to {}x{}",
            report.width, report.height
        );
    }
    Ok(())
}

fn human_bytes(bytes: u64) -> String {
    match bytes {
        0..1_000 => format!("{bytes} B"),
        1_000..1_000_000 => format!("{:.0} KB", bytes as f64 / 1e3),
        _ => format!("{:.1} MB", bytes as f64 / 1e6),
    }
}
