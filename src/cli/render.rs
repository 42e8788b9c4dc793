//! `kanagawa render`: one stylized PNG per frame.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;
use glam::Vec2;

use super::progress;
use super::stylize::{Job, StylizeArgs};
use crate::params::{ParamValue, Params, spec};
use crate::pipeline::{
    Framing, RenderTarget, VisualSource, default_plane_view, particle_bounds, render_frame,
};
use crate::render::{RgbaImage, View2D};
use crate::sequence::Dimension;

/// How the images of `render` and `export` are framed: size, 2D view, 3D camera.
#[derive(Args, Debug, Clone)]
pub struct FramingArgs {
    /// Image size in pixels (an odd MP4 size is padded by one pixel to even).
    #[arg(long, value_name = "WxH", default_value = "1280x720")]
    pub size: String,
    /// 2D: the world rectangle to show, `x0,y0,x1,y1` (default: the particles' bounding box with a margin).
    #[arg(long, value_name = "x0,y0,x1,y1", allow_hyphen_values = true)]
    pub view: Option<String>,
    /// 3D: camera yaw and pitch in degrees and distance as a multiple of the framing distance,
    /// `yaw,pitch[,distance]` (overrides camera_yaw, camera_pitch, camera_distance).
    #[arg(long, value_name = "yaw,pitch[,distance]", allow_hyphen_values = true)]
    pub camera: Option<String>,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub stylize: StylizeArgs,
    #[command(flatten)]
    pub framing: FramingArgs,
    /// Folder for the images (`frame_<number>.png`); created if missing.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace images that already exist in the folder.
    #[arg(long)]
    pub overwrite: bool,
}

pub fn parse_size(text: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .with_context(|| format!("--size {text}: expected WxH, e.g. 1280x720"))?;
    let w: u32 = w
        .trim()
        .parse()
        .with_context(|| format!("--size {text}: bad width"))?;
    let h: u32 = h
        .trim()
        .parse()
        .with_context(|| format!("--size {text}: bad height"))?;
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        bail!("--size {text}: width and height must be 1 to 16384");
    }
    Ok((w, h))
}

pub fn parse_view(text: &str) -> anyhow::Result<View2D> {
    let v: Vec<f32> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f32>()
                .with_context(|| format!("--view {text}: `{s}` is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) || v[2] <= v[0] || v[3] <= v[1] {
        bail!("--view {text}: expected x0,y0,x1,y1 with x1 > x0 and y1 > y0");
    }
    Ok(View2D {
        min: Vec2::new(v[0], v[1]),
        max: Vec2::new(v[2], v[3]),
    })
}

/// Parses `--camera yaw,pitch[,distance]` into parameter values, checked
/// against the parameter table's ranges.
pub fn parse_camera(text: &str) -> anyhow::Result<Vec<(&'static str, ParamValue)>> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if !(2..=3).contains(&parts.len()) {
        bail!("--camera {text}: expected yaw,pitch or yaw,pitch,distance");
    }
    let mut out = Vec::new();
    for (part, key) in parts
        .iter()
        .zip(["camera_yaw", "camera_pitch", "camera_distance"])
    {
        let v: f32 = part
            .parse()
            .with_context(|| format!("--camera {text}: `{part}` is not a number"))?;
        let spec = spec(key).expect("camera keys are in the table");
        let value = spec
            .kind
            .check(ParamValue::Float(v))
            .map_err(|e| anyhow::anyhow!("--camera {text}: {key} {e}"))?;
        out.push((spec.key, value));
    }
    Ok(out)
}

/// The framing of a job's frames: the 2D view (`--view`, or one fitting
/// every frame's particles) or the box the 3D camera frames (every frame's
/// particles). `--camera` is checked and written into the job's preset.
pub(super) fn job_framing(
    job: &mut Job,
    width: u32,
    height: u32,
    view: Option<&str>,
    camera: Option<&str>,
) -> anyhow::Result<Framing> {
    let three = job.sim.dimension() == Dimension::Three;
    if three && view.is_some() {
        bail!(
            "--view is for 2D simulations; place the 3D camera with --camera yaw,pitch[,distance] or --set camera_*"
        );
    }
    if !three && camera.is_some() {
        bail!("--camera is for 3D simulations; frame a 2D one with --view x0,y0,x1,y1");
    }
    if let Some(text) = camera {
        for (key, value) in parse_camera(text)? {
            job.preset.values.insert(key, value);
            job.preset.keys.clear_track(key);
        }
    }
    // The frames the default framing fits: those rendered, or with a state
    // file (chunks of one job on a farm) all of them, so every chunk frames
    // the scene alike.
    let framed = if job.state.is_some() {
        (0..job.sim.len()).collect()
    } else {
        job.frames.indices()
    };
    Ok(if three {
        let (min, max) = particle_bounds(&job.sim, framed)?;
        Framing::Space { min, max }
    } else {
        Framing::Plane(match view {
            Some(text) => parse_view(text)?,
            None => default_plane_view(&job.sim, framed, width, height)?,
        })
    })
}

/// What rendering the frames of a job needs, computed once: the visual
/// state up to the last frame (with a progress bar) and one framing for
/// the whole range.
pub(super) struct FrameRenderer {
    pub job: Job,
    params: Params,
    timeline: VisualSource,
    framing: Framing,
    width: u32,
    height: u32,
}

impl FrameRenderer {
    /// `view` (2D) and `camera` (3D) are the `--view` and `--camera` texts.
    pub fn new(
        mut job: Job,
        width: u32,
        height: u32,
        view: Option<&str>,
        camera: Option<&str>,
    ) -> anyhow::Result<Self> {
        let framing = job_framing(&mut job, width, height, view, camera)?;
        let params = job.params();
        let timeline = job.visual_state()?;
        Ok(Self {
            job,
            params,
            timeline,
            framing,
            width,
            height,
        })
    }

    /// The 2D view rectangle (`None` for a 3D camera).
    pub fn view_2d(&self) -> Option<View2D> {
        match self.framing {
            Framing::Plane(view) => Some(view),
            Framing::Space { .. } => None,
        }
    }

    /// Renders frame `index` of the simulation on the CPU.
    pub fn render(&self, index: usize) -> anyhow::Result<RgbaImage> {
        let visual = self.timeline.get(&self.job.sim, index)?;
        let frame = render_frame(
            &self.job.sim,
            index,
            &visual,
            &self.params,
            &RenderTarget::cpu(self.framing),
            (self.width, self.height),
        )?;
        Ok(frame.image)
    }
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    let (width, height) = parse_size(&args.framing.size)?;
    let job = args.stylize.open()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let numbers = job.sim.info().frame_numbers.clone();
    let name = |i: usize| args.out.join(format!("frame_{:04}.png", numbers[i]));
    if !args.overwrite {
        let existing: Vec<PathBuf> = job
            .frames
            .indices()
            .into_iter()
            .map(name)
            .filter(|p| p.exists())
            .collect();
        if let Some(first) = existing.first() {
            bail!(
                "{} already exists ({} of the images would be replaced); pass --overwrite to replace them",
                first.display(),
                existing.len()
            );
        }
    }
    let renderer = FrameRenderer::new(
        job,
        width,
        height,
        args.framing.view.as_deref(),
        args.framing.camera.as_deref(),
    )?;
    let indices = renderer.job.frames.indices();
    let bar = progress::bar(indices.len(), "rendering");
    for &i in &indices {
        let image = renderer.render(i)?;
        let path = name(i);
        image
            .save_png(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    eprintln!("wrote {} image(s) to {}", indices.len(), args.out.display());
    Ok(())
}
