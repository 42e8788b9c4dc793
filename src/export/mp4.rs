//! MP4 (H.264, yuv420p): the built-in encoder (OpenH264 + muxide) or the
//! ffmpeg program (libx264) fed raw RGBA through a pipe.

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::thread::JoinHandle;

use muxide::api::{Muxer, MuxerBuilder, VideoCodec};
use openh264::OpenH264API;
use openh264::encoder::{
    Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, RateControlMode, UsageType,
    VuiConfig,
};
use openh264::formats::{RgbaSliceU8, YUVBuffer};

use super::target::TempFile;
use super::{ExportError, ExportSettings, Mp4Encoder, Sink, check_file_target, create_parent};
use crate::util::RgbaImage;

const BUILT_IN: &str = "openh264";
const FFMPEG: &str = "ffmpeg/libx264";

/// The size H.264 in yuv420p can hold: odd sides grow by one pixel.
pub(crate) fn even_size(width: u32, height: u32) -> (u32, u32) {
    (width + width % 2, height + height % 2)
}

/// The image padded to an even size by repeating its last column and row.
pub(crate) fn pad_even(image: &RgbaImage) -> Cow<'_, [u8]> {
    let (w, h) = (image.width as usize, image.height as usize);
    let (pw, ph) = even_size(image.width, image.height);
    let (pw, ph) = (pw as usize, ph as usize);
    if (pw, ph) == (w, h) {
        return Cow::Borrowed(&image.pixels);
    }
    let mut out = Vec::with_capacity(pw * ph * 4);
    for y in 0..ph {
        let row = &image.pixels[y.min(h - 1) * w * 4..][..w * 4];
        out.extend_from_slice(row);
        if pw > w {
            out.extend_from_slice(&row[(w - 1) * 4..]);
        }
    }
    Cow::Owned(out)
}

pub(crate) fn open(
    settings: &ExportSettings,
    width: u32,
    height: u32,
) -> Result<Box<dyn Sink>, ExportError> {
    check_file_target(settings)?;
    let (w, h) = even_size(width, height);
    if settings.encoder != Mp4Encoder::Ffmpeg && (w.max(h) > 3840 || w.min(h) > 2160) {
        return Err(ExportError::Invalid {
            path: settings.path.clone(),
            reason: format!(
                "the built-in H.264 encoder goes up to 3840x2160 (or 2160x3840), not {w}x{h}; choose the ffmpeg encoder for larger videos"
            ),
        });
    }
    create_parent(&settings.path)?;
    Ok(match settings.encoder {
        Mp4Encoder::Auto | Mp4Encoder::BuiltIn => Box::new(BuiltIn::open(settings, w, h)?),
        Mp4Encoder::Ffmpeg => Box::new(Ffmpeg::open(settings, w, h)?),
    })
}

struct BuiltIn {
    encoder: Encoder,
    muxer: Muxer<BufWriter<File>>,
    temp: TempFile,
    yuv: YUVBuffer,
    width: u32,
    height: u32,
    fps: f64,
    index: u64,
    overwrite: bool,
}

impl BuiltIn {
    fn open(settings: &ExportSettings, width: u32, height: u32) -> Result<Self, ExportError> {
        let fail = |message: String| ExportError::Encoder {
            path: settings.path.clone(),
            encoder: BUILT_IN,
            message,
        };
        // Rate control off: a constant quantiser (OpenH264's default, 26),
        // so the quality does not hang on a guessed bit rate, and no frame
        // is ever skipped (a video of n frames has n frames). On the
        // renderer's flat colours this gives ~51 dB PSNR at 1280×720 with
        // about twice the bytes of libx264's default, at 5 ms a frame.
        let config = EncoderConfig::new()
            .usage_type(UsageType::CameraVideoRealTime)
            .rate_control_mode(RateControlMode::Off)
            .max_frame_rate(FrameRate::from_hz(settings.fps))
            .skip_frames(false)
            // A key frame every 2 seconds, for seeking.
            .intra_frame_period(IntraFramePeriod::from_num_frames(
                (2.0 * settings.fps).round().max(1.0) as u32,
            ))
            // OpenH264 converts with BT.601 limited-range coefficients.
            .vui(VuiConfig::bt601());
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
            .map_err(|e| fail(e.to_string()))?;
        let (temp, file) = TempFile::create(&settings.path)?;
        let muxer = MuxerBuilder::new(BufWriter::new(file))
            .video(VideoCodec::H264, width, height, settings.fps as f64)
            .with_fast_start(true)
            .build()
            .map_err(|e| fail(e.to_string()))?;
        Ok(Self {
            encoder,
            muxer,
            temp,
            yuv: YUVBuffer::new(width as usize, height as usize),
            width,
            height,
            fps: settings.fps as f64,
            index: 0,
            overwrite: settings.overwrite,
        })
    }

    fn fail(&self, message: impl std::fmt::Display) -> ExportError {
        ExportError::Encoder {
            path: self.temp.path().to_path_buf(),
            encoder: BUILT_IN,
            message: message.to_string(),
        }
    }
}

impl Sink for BuiltIn {
    fn push(&mut self, image: &RgbaImage) -> Result<(), ExportError> {
        let rgba = pad_even(image);
        let dims = (self.width as usize, self.height as usize);
        self.yuv.read_rgb8(RgbaSliceU8::new(&rgba, dims));
        let timestamp =
            openh264::Timestamp::from_millis((self.index as f64 * 1e3 / self.fps) as u64);
        let stream =
            self.encoder
                .encode_at(&self.yuv, timestamp)
                .map_err(|e| ExportError::Encoder {
                    path: self.temp.path().to_path_buf(),
                    encoder: BUILT_IN,
                    message: e.to_string(),
                })?;
        let key = matches!(stream.frame_type(), FrameType::IDR | FrameType::I);
        let data = stream.to_vec();
        if data.is_empty() {
            return Err(self.fail(format!("frame {} came out empty", self.index)));
        }
        let pts = self.index as f64 / self.fps;
        self.muxer
            .write_video(pts, &data, key)
            .map_err(|e| self.fail(e))?;
        self.index += 1;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError> {
        let mut muxer = self.muxer;
        muxer.finish_in_place().map_err(|e| ExportError::Encoder {
            path: self.temp.path().to_path_buf(),
            encoder: BUILT_IN,
            message: e.to_string(),
        })?;
        let file = muxer
            .into_writer()
            .into_inner()
            .map_err(|e| ExportError::io(self.temp.path(), e.into_error()))?;
        file.sync_all()
            .map_err(|e| ExportError::io(self.temp.path(), e))?;
        let bytes = file
            .metadata()
            .map_err(|e| ExportError::io(self.temp.path(), e))?
            .len();
        drop(file);
        self.temp.commit(self.overwrite)?;
        Ok((BUILT_IN, bytes, 0))
    }
}

/// ffmpeg reading raw RGBA from its stdin.
struct Ffmpeg {
    child: Child,
    stdin: Option<ChildStdin>,
    stderr: Option<JoinHandle<String>>,
    temp: Option<TempFile>,
    program: PathBuf,
    overwrite: bool,
}

impl Ffmpeg {
    fn open(settings: &ExportSettings, width: u32, height: u32) -> Result<Self, ExportError> {
        let (temp, file) = TempFile::create(&settings.path)?;
        drop(file);
        let mut command = Command::new(&settings.ffmpeg);
        command
            .args(["-hide_banner", "-loglevel", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgba"])
            .arg("-s")
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(settings.fps.to_string())
            .args(["-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
            // swscale converts with BT.601 limited range; say so, as the
            // built-in encoder does (untagged HD would be read as BT.709).
            .args(["-colorspace", "smpte170m", "-color_primaries", "smpte170m"])
            .args(["-color_trc", "smpte170m", "-color_range", "tv"])
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(temp.path())
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        // Its own process group: Ctrl-C reaches this program, which then
        // cancels and stops ffmpeg, rather than ffmpeg dying mid-frame.
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut command, 0);
        let mut child = match command.spawn() {
            Ok(child) => child,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(ExportError::FfmpegMissing {
                    path: settings.path.clone(),
                    program: settings.ffmpeg.clone(),
                });
            }
            Err(e) => {
                return Err(ExportError::Encoder {
                    path: settings.path.clone(),
                    encoder: FFMPEG,
                    message: format!("cannot start {}: {e}", settings.ffmpeg.display()),
                });
            }
        };
        let stdin = child.stdin.take();
        // Read stderr on a thread so that a talkative ffmpeg never blocks.
        let stderr = child.stderr.take().map(|mut pipe| {
            std::thread::spawn(move || {
                let mut text = String::new();
                let _ = pipe.read_to_string(&mut text);
                text
            })
        });
        Ok(Self {
            child,
            stdin,
            stderr,
            temp: Some(temp),
            program: settings.ffmpeg.clone(),
            overwrite: settings.overwrite,
        })
    }

    fn temp_path(&self) -> PathBuf {
        self.temp
            .as_ref()
            .map(|t| t.path().to_path_buf())
            .unwrap_or_default()
    }

    /// Closes stdin, waits for ffmpeg, and turns a failure into an error
    /// carrying what ffmpeg printed.
    fn wait(&mut self) -> Result<(), ExportError> {
        drop(self.stdin.take());
        let status = self
            .child
            .wait()
            .map_err(|e| ExportError::io(&self.program, e))?;
        let stderr = self
            .stderr
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default();
        if status.success() {
            return Ok(());
        }
        let text = stderr.trim();
        Err(ExportError::Encoder {
            path: self.temp_path(),
            encoder: FFMPEG,
            message: if text.is_empty() {
                format!("ffmpeg exited with {status}")
            } else {
                format!("ffmpeg exited with {status}: {text}")
            },
        })
    }
}

impl Sink for Ffmpeg {
    fn push(&mut self, image: &RgbaImage) -> Result<(), ExportError> {
        let rgba = pad_even(image);
        let stdin = self.stdin.as_mut().expect("open until finished");
        if let Err(e) = stdin.write_all(&rgba) {
            // ffmpeg stopped reading: it has failed; say why.
            self.wait()?;
            return Err(ExportError::io(&self.temp_path(), e));
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError> {
        self.wait()?;
        let temp = self.temp.take().expect("open until finished");
        let bytes = std::fs::metadata(temp.path())
            .map_err(|e| ExportError::io(temp.path(), e))?
            .len();
        temp.commit(self.overwrite)?;
        Ok((FFMPEG, bytes, 0))
    }
}

impl Drop for Ffmpeg {
    fn drop(&mut self) {
        if self.stdin.is_some() {
            // Unfinished: stop ffmpeg before its output is removed.
            drop(self.stdin.take());
            let _ = self.child.kill();
            let _ = self.child.wait();
            if let Some(t) = self.stderr.take() {
                let _ = t.join();
            }
        }
        drop(self.temp.take());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odd_sizes_are_padded_by_repeating_the_edge() {
        let mut image = RgbaImage::new(3, 1);
        image.pixels = vec![1, 1, 1, 255, 2, 2, 2, 255, 3, 3, 3, 255];
        let padded = pad_even(&image);
        assert_eq!(even_size(3, 1), (4, 2));
        let row = [1, 1, 1, 255, 2, 2, 2, 255, 3, 3, 3, 255, 3, 3, 3, 255];
        assert_eq!(&padded[..16], &row);
        assert_eq!(&padded[16..], &row);
        let even = RgbaImage::new(4, 2);
        assert!(matches!(pad_even(&even), Cow::Borrowed(_)));
    }
}
