//! Exporting rendered frames: MP4 (H.264), animated GIF, a PNG sequence
//! with alpha, or an SVG sequence of the 2D layers as vector paths. Headless — no GUI types — so that the command line and the
//! editor (from a background thread: [`Exporter`] is `Send`) share it.
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use kanagawa::export::{ExportSettings, export_frames};
//! use kanagawa::render::RgbaImage;
//!
//! let mut settings = ExportSettings::new("out/wave.mp4").unwrap();
//! settings.fps = 30.0;
//! let cancel = AtomicBool::new(false);
//! let report = export_frames(
//!     settings,
//!     (320, 240),
//!     10,
//!     |_i| Ok::<_, std::io::Error>(RgbaImage::new(320, 240)),
//!     |done, total| eprintln!("{done}/{total}"),
//!     &cancel,
//! )
//! .unwrap();
//! assert_eq!(report.frames, 10);
//! ```
//!
//! Guarantees, for every format:
//! - **Never overwrite without asking.** When the target exists and
//!   [`ExportSettings::overwrite`] is false, [`Exporter::new`] fails with
//!   [`ExportError::Exists`] before a single frame is rendered. A target
//!   that appears while the export runs is not replaced either.
//! - **No partial files.** A video or GIF is written to a hidden temporary
//!   file in the target's folder (`.<name>.<pid>-<n>.tmp`) and moved into
//!   place by [`Exporter::finish`]. On cancel or error — or when an
//!   [`Exporter`] is dropped unfinished — the temporary file is removed
//!   (and ffmpeg stopped), and an existing target is left untouched.
//! - **PNG sequences** go into a folder (created if missing) as
//!   `frame_0001.png`, `frame_0002.png`, … (numbered by
//!   [`ExportSettings::numbers`], the simulation's frame numbers, else from
//!   1 in export order; five digits and more past 9999), each written atomically with
//!   its alpha channel exactly as rendered. Without `overwrite` the export
//!   refuses to start when the folder holds any `frame_<digits>.png`, so
//!   that two sequences never mix. On cancel or error the frames completed
//!   so far stay (whole files only; [`ExportError::Cancelled`] says how
//!   many). With `overwrite`, frames are replaced one by one and a
//!   successful finish removes the other `frame_<digits>.png` left by an
//!   earlier export, so the folder then holds exactly the new sequence; a cancelled one leaves the new frames followed by
//!   the old rest.
//! - **SVG sequences** follow the same rules with `frame_0001.svg`, …:
//!   each frame's water, bubble and foam layers as closed vector paths
//!   traced from their fields ([`render_svg`], [`vector`]), pushed with
//!   [`Exporter::push_svg`] (2D views only; the streak is left out).
//!
//! Per format:
//! - **MP4**: H.264 in yuv420p, which needs an even width and height: an
//!   odd size is padded by one pixel on the right and/or bottom, repeating
//!   the last column/row (nothing is cut off; [`ExportReport::width`] and
//!   `height` give the size written). Alpha is dropped. Two encoders
//!   ([`Mp4Encoder`]): the built-in one (Cisco's OpenH264 compiled into the
//!   program, muxed by muxide; no external program, BT.601 limited range,
//!   a key frame every 2 s) — the default — or the `ffmpeg` program with
//!   libx264 when it is installed.
//! - **GIF**: animated, looping forever, each frame quantised to its own
//!   256-colour palette (NeuQuant, `image`'s encoder), alpha 0 transparent.
//!   GIF delays are whole centiseconds: frame k is shown from
//!   round(100·k/fps) cs, so the delays alternate (30 fps → 3, 3, 4 cs) and
//!   the average rate is exact. Delays under 2 cs are raised to 2 cs
//!   (browsers slow shorter ones down to 10 cs), so a GIF plays at most
//!   50 fps.
//!
//! Why the built-in MP4 encoder is the default (measured on this project's
//! 2-core build machine, `cargo bench --bench export`, dam-break frames):
//! it needs no program installed, so an export works the same on every
//! machine and the editor never has to explain a missing tool; it encodes
//! 1280×720 in about 4–6 ms a frame against libx264's 25–45 ms (plus
//! ~0.1 s to start ffmpeg), so encoding never slows an export that renders
//! at 10–50 ms a frame; and the constant-quantiser output is clean on flat
//! colours (~51 dB PSNR at 1280×720). Its costs: files about twice as large
//! as libx264's default (3.5 against 1.8 KB a frame at 1280×720), about
//! 1.5 minutes more for a clean build on two cores (OpenH264's C and
//! assembly through cc and nasm), 1.1 MB more binary, BSD-licensed C code
//! in the program (Cisco's; the patent licence Cisco pays covers only its
//! own prebuilt binaries, not this build). ffmpeg stays an option for
//! smaller files and for sizes beyond OpenH264's 3840×2160.

mod gif;
pub mod mesh;
mod mp4;
mod png;
mod svg;
pub(crate) mod target;
pub mod vector;

pub use svg::render_svg;

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::util::RgbaImage;

/// What to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// An H.264 video in an MP4 file.
    Mp4,
    /// An animated, looping GIF.
    Gif,
    /// A folder of `frame_<number>.png` with alpha.
    PngSequence,
    /// A folder of `frame_0001.svg`, …: the 2D layers as vector paths.
    SvgSequence,
}

impl ExportFormat {
    /// Picks the format by the path: `.mp4` → MP4, `.gif` → GIF (either
    /// case), an existing folder or a name without extension → PNG
    /// sequence. Any other extension is an error.
    pub fn from_path(path: &Path) -> Result<Self, ExportError> {
        if path.is_dir() {
            return Ok(Self::PngSequence);
        }
        match path.extension() {
            None => Ok(Self::PngSequence),
            Some(ext) => match ext.to_string_lossy().to_ascii_lowercase().as_str() {
                "mp4" => Ok(Self::Mp4),
                "gif" => Ok(Self::Gif),
                other => Err(ExportError::UnknownFormat {
                    path: path.to_path_buf(),
                    extension: other.to_string(),
                }),
            },
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Mp4 => "MP4",
            Self::Gif => "GIF",
            Self::PngSequence => "PNG sequence",
            Self::SvgSequence => "SVG sequence",
        }
    }

    /// Whether frames are vector documents ([`Exporter::push_svg`]), not images.
    pub fn is_vector(self) -> bool {
        self == Self::SvgSequence
    }
}

/// Text that names no export format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown format `{text}` (expected mp4, gif, png or svg)")]
pub struct ParseFormatError {
    /// The text as given.
    pub text: String,
}

impl FromStr for ExportFormat {
    type Err = ParseFormatError;
    /// `mp4`, `gif`, `png` (a PNG sequence) or `svg` (an SVG sequence).
    fn from_str(s: &str) -> Result<Self, ParseFormatError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mp4" => Ok(Self::Mp4),
            "gif" => Ok(Self::Gif),
            "png" => Ok(Self::PngSequence),
            "svg" => Ok(Self::SvgSequence),
            _ => Err(ParseFormatError {
                text: s.to_string(),
            }),
        }
    }
}

/// How to encode an MP4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mp4Encoder {
    /// The built-in encoder (needs nothing installed).
    #[default]
    Auto,
    /// OpenH264, compiled into the program, and the muxide MP4 muxer.
    BuiltIn,
    /// The `ffmpeg` program with libx264 (better compression; must be installed).
    Ffmpeg,
}

impl Mp4Encoder {
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::BuiltIn => "builtin",
            Self::Ffmpeg => "ffmpeg",
        }
    }
}

/// Text that names no MP4 encoder.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown encoder `{text}` (expected auto, builtin or ffmpeg)")]
pub struct ParseEncoderError {
    /// The text as given.
    pub text: String,
}

impl FromStr for Mp4Encoder {
    type Err = ParseEncoderError;
    fn from_str(s: &str) -> Result<Self, ParseEncoderError> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "builtin" | "built-in" | "openh264" => Ok(Self::BuiltIn),
            "ffmpeg" => Ok(Self::Ffmpeg),
            _ => Err(ParseEncoderError {
                text: s.to_string(),
            }),
        }
    }
}

/// Everything an export needs besides the frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSettings {
    pub format: ExportFormat,
    /// The MP4 or GIF file, or the folder of a PNG sequence.
    pub path: PathBuf,
    /// Playback rate, frames per second (MP4 and GIF).
    pub fps: f32,
    /// Replace an existing target (see the module documentation).
    pub overwrite: bool,
    /// Which MP4 encoder (ignored for the other formats).
    pub encoder: Mp4Encoder,
    /// The ffmpeg program for [`Mp4Encoder::Ffmpeg`]: `ffmpeg` (looked up
    /// on `PATH`) unless set.
    pub ffmpeg: PathBuf,
    /// The numbers of a PNG or SVG sequence's files, in the order the
    /// frames are pushed: the simulation's frame numbers, so that an
    /// export of frames 20..30 writes `frame_0020.png` … `frame_0030.png`
    /// as `kanagawa render` does (compositors and farms match sequences by
    /// frame number). Empty: 1, 2, 3, …
    pub numbers: Vec<u64>,
}

impl ExportSettings {
    /// Settings for `path` with the format chosen by [`ExportFormat::from_path`],
    /// 25 fps, no overwriting, the default encoder.
    pub fn new(path: impl Into<PathBuf>) -> Result<Self, ExportError> {
        let path = path.into();
        let format = ExportFormat::from_path(&path)?;
        Ok(Self::with_format(path, format))
    }

    /// Settings for `path` in the given format (whatever its extension).
    pub fn with_format(path: impl Into<PathBuf>, format: ExportFormat) -> Self {
        Self {
            format,
            path: path.into(),
            fps: 25.0,
            overwrite: false,
            encoder: Mp4Encoder::Auto,
            ffmpeg: PathBuf::from("ffmpeg"),
            numbers: Vec::new(),
        }
    }
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportReport {
    pub format: ExportFormat,
    pub path: PathBuf,
    pub frames: usize,
    /// The size written (an MP4 of an odd size is padded to even).
    pub width: u32,
    pub height: u32,
    /// The encoder used: `openh264`, `ffmpeg/libx264`, `gif`, `png` or `svg`.
    pub encoder: &'static str,
    /// Bytes written (all files of a PNG or SVG sequence together).
    pub bytes: u64,
    /// PNG or SVG sequence with overwrite: `frame_*.png` (`.svg`) of an earlier, longer
    /// sequence that were removed.
    pub removed_stale: usize,
}

/// What can go wrong. Every error names the file or folder.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error(
        "{}: unknown export format `.{extension}` (use .mp4, .gif, or a folder / a name without extension for a PNG sequence)",
        path.display()
    )]
    UnknownFormat { path: PathBuf, extension: String },
    #[error("{}: {reason}", path.display())]
    Invalid { path: PathBuf, reason: String },
    #[error(
        "{} already exists{}; allow overwriting (--overwrite) to replace it",
        path.display(),
        if *count > 1 { format!(" ({count} frame files would be replaced)") } else { String::new() }
    )]
    Exists { path: PathBuf, count: usize },
    #[error(
        "cannot write {}: ffmpeg is not installed (`{}` was not found); install it (Debian/Ubuntu: `sudo apt-get install ffmpeg`, Fedora: `sudo dnf install ffmpeg`, macOS: `brew install ffmpeg`, Windows: https://ffmpeg.org/download.html) or choose the built-in encoder (--encoder builtin)",
        path.display(),
        program.display()
    )]
    FfmpegMissing { path: PathBuf, program: PathBuf },
    #[error("cannot write {}: {encoder} failed: {message}", path.display())]
    Encoder {
        path: PathBuf,
        encoder: &'static str,
        message: String,
    },
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error(
        "{}: frame {index} is {got_width}x{got_height} but the export is {width}x{height}",
        path.display()
    )]
    FrameSize {
        path: PathBuf,
        index: usize,
        width: u32,
        height: u32,
        got_width: u32,
        got_height: u32,
    },
    #[error("{}: rendering frame {index} failed: {error}", path.display())]
    Render {
        path: PathBuf,
        index: usize,
        error: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error("{}: nothing to export (no frames)", path.display())]
    NoFrames { path: PathBuf },
    #[error(
        "export to {} cancelled{}",
        path.display(),
        if *frames_kept > 0 { format!(" ({frames_kept} complete frame files kept)") } else { String::new() }
    )]
    Cancelled { path: PathBuf, frames_kept: usize },
}

impl ExportError {
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// One frame for [`Exporter::run_frames`].
#[derive(Debug, Clone)]
pub enum ExportFrame {
    Image(RgbaImage),
    /// An SVG document ([`render_svg`]).
    Svg(String),
}

/// One output format's writer. Dropping it unfinished cleans up.
trait Sink: Send {
    fn push(&mut self, image: &RgbaImage) -> Result<(), ExportError>;
    /// A vector frame: only the vector formats take one
    /// ([`Exporter::push_svg`] checks before).
    fn push_svg(&mut self, _svg: &str) -> Result<(), ExportError> {
        Err(ExportError::Invalid {
            path: PathBuf::new(),
            reason: "an image format takes no SVG document".into(),
        })
    }
    /// Completes the output; returns (encoder name, bytes, stale files removed).
    fn finish(self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError>;
    /// Whole files that stay if the export stops now (PNG sequences).
    fn kept(&self) -> usize {
        0
    }
}

/// Writes frames pushed one by one; [`Exporter::finish`] completes the
/// output. Dropping an unfinished exporter cancels it (see the module
/// documentation for what stays).
pub struct Exporter {
    settings: ExportSettings,
    width: u32,
    height: u32,
    out_size: (u32, u32),
    frames: usize,
    sink: Box<dyn Sink>,
}

impl std::fmt::Debug for Exporter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Exporter")
            .field("settings", &self.settings)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl Exporter {
    /// Checks the settings and the target (fails with
    /// [`ExportError::Exists`] when it exists and overwriting is not
    /// allowed), then opens the output: the temporary file, the encoder,
    /// the ffmpeg process. Frames must then be `width`×`height`.
    pub fn new(settings: ExportSettings, width: u32, height: u32) -> Result<Self, ExportError> {
        let path = settings.path.clone();
        let invalid = |reason: String| ExportError::Invalid {
            path: path.clone(),
            reason,
        };
        if width == 0 || height == 0 {
            return Err(invalid(format!("the frame size {width}x{height} is empty")));
        }
        if !settings.fps.is_finite() || settings.fps <= 0.0 {
            return Err(invalid(format!(
                "the frame rate must be positive, not {}",
                settings.fps
            )));
        }
        let (sink, out_size): (Box<dyn Sink>, _) = match settings.format {
            ExportFormat::PngSequence => (
                Box::new(png::PngSequence::open(&settings)?),
                (width, height),
            ),
            ExportFormat::SvgSequence => (
                Box::new(svg::SvgSequence::open(&settings)?),
                (width, height),
            ),
            ExportFormat::Gif => (
                Box::new(gif::GifSink::open(&settings, width, height)?),
                (width, height),
            ),
            ExportFormat::Mp4 => {
                let size = mp4::even_size(width, height);
                (mp4::open(&settings, width, height)?, size)
            }
        };
        Ok(Self {
            settings,
            width,
            height,
            out_size,
            frames: 0,
            sink,
        })
    }

    pub fn settings(&self) -> &ExportSettings {
        &self.settings
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The size that is written (MP4: padded to even).
    pub fn output_size(&self) -> (u32, u32) {
        self.out_size
    }

    /// Encodes one frame. After an error the exporter should be dropped
    /// (which cleans up).
    pub fn push_frame(&mut self, image: &RgbaImage) -> Result<(), ExportError> {
        if (image.width, image.height) != (self.width, self.height)
            || image.pixels.len() != image.width as usize * image.height as usize * 4
        {
            return Err(ExportError::FrameSize {
                path: self.settings.path.clone(),
                index: self.frames,
                width: self.width,
                height: self.height,
                got_width: image.width,
                got_height: image.height,
            });
        }
        self.sink.push(image)?;
        self.frames += 1;
        Ok(())
    }

    /// Writes one vector frame (an SVG sequence; [`render_svg`] makes it
    /// at the export's size). After an error the exporter should be dropped.
    pub fn push_svg(&mut self, svg: &str) -> Result<(), ExportError> {
        if !self.settings.format.is_vector() {
            return Err(ExportError::Invalid {
                path: self.settings.path.clone(),
                reason: format!(
                    "{} takes images, not SVG documents",
                    self.settings.format.name()
                ),
            });
        }
        self.sink.push_svg(svg)?;
        self.frames += 1;
        Ok(())
    }

    /// Completes the output and moves it into place.
    pub fn finish(self) -> Result<ExportReport, ExportError> {
        if self.frames == 0 {
            return Err(ExportError::NoFrames {
                path: self.settings.path.clone(),
            });
        }
        let (encoder, bytes, removed_stale) = self.sink.finish()?;
        Ok(ExportReport {
            format: self.settings.format,
            path: self.settings.path,
            frames: self.frames,
            width: self.out_size.0,
            height: self.out_size.1,
            encoder,
            bytes,
            removed_stale,
        })
    }

    /// Stops the export, cleaning up; returns the error that says so.
    pub fn cancel(self) -> ExportError {
        ExportError::Cancelled {
            frames_kept: self.sink.kept(),
            path: self.settings.path.clone(),
        }
    }

    /// Renders and pushes frames `0..count`, calls `progress(done, count)`
    /// after each (and once with 0 before the first), checks `cancel`
    /// before and after each render, and finishes. On cancel or error the
    /// export is cleaned up and the error returned.
    pub fn run<E>(
        self,
        count: usize,
        mut render: impl FnMut(usize) -> Result<RgbaImage, E>,
        progress: impl FnMut(usize, usize),
        cancel: &AtomicBool,
    ) -> Result<ExportReport, ExportError>
    where
        E: Into<Box<dyn std::error::Error + Send + Sync>>,
    {
        self.run_frames(
            count,
            |i| render(i).map(ExportFrame::Image),
            progress,
            cancel,
        )
    }

    /// [`run`](Self::run) with frames that are images or SVG documents.
    pub fn run_frames<E>(
        mut self,
        count: usize,
        mut render: impl FnMut(usize) -> Result<ExportFrame, E>,
        mut progress: impl FnMut(usize, usize),
        cancel: &AtomicBool,
    ) -> Result<ExportReport, ExportError>
    where
        E: Into<Box<dyn std::error::Error + Send + Sync>>,
    {
        progress(0, count);
        for index in 0..count {
            if cancel.load(Ordering::Relaxed) {
                return Err(self.cancel());
            }
            let frame = render(index).map_err(|e| ExportError::Render {
                path: self.settings.path.clone(),
                index,
                error: e.into(),
            })?;
            if cancel.load(Ordering::Relaxed) {
                return Err(self.cancel());
            }
            let pushed = match &frame {
                ExportFrame::Image(image) => self.push_frame(image),
                ExportFrame::Svg(svg) => self.push_svg(svg),
            };
            if let Err(e) = pushed {
                // ffmpeg, say, stopped by the same Ctrl-C: still a cancel.
                if cancel.load(Ordering::Relaxed) {
                    return Err(self.cancel());
                }
                return Err(e);
            }
            progress(index + 1, count);
        }
        if cancel.load(Ordering::Relaxed) {
            return Err(self.cancel());
        }
        self.finish()
    }
}

/// [`Exporter::new`] then [`Exporter::run`]: exports `count` frames of
/// `size` (width, height), frame `i` made by `render(i)`.
pub fn export_frames<E>(
    settings: ExportSettings,
    size: (u32, u32),
    count: usize,
    render: impl FnMut(usize) -> Result<RgbaImage, E>,
    progress: impl FnMut(usize, usize),
    cancel: &AtomicBool,
) -> Result<ExportReport, ExportError>
where
    E: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    Exporter::new(settings, size.0, size.1)?.run(count, render, progress, cancel)
}

/// Creates the folder a file goes into, when it is missing.
fn create_parent(path: &Path) -> Result<(), ExportError> {
    let dir = target::parent(path);
    std::fs::create_dir_all(dir).map_err(|e| ExportError::io(dir, e))
}

/// Fails when a file target exists and may not be replaced, or is a folder.
fn check_file_target(settings: &ExportSettings) -> Result<(), ExportError> {
    let path = &settings.path;
    match path.symlink_metadata() {
        Ok(meta) if meta.is_dir() => Err(ExportError::Invalid {
            path: path.clone(),
            reason: "is a folder; a file name is needed".into(),
        }),
        Ok(_) if !settings.overwrite => Err(ExportError::Exists {
            path: path.clone(),
            count: 1,
        }),
        _ => Ok(()),
    }
}
