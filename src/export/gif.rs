//! Animated GIF through the `image` crate's encoder.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::sync::{Arc, Mutex};

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame};

use super::target::TempFile;
use super::{ExportError, ExportSettings, Sink, check_file_target, create_parent};
use crate::util::RgbaImage;

/// NeuQuant sampling (1 best … 30 fastest); 10 is the gif crate's own
/// default and fine for the flat colours of the renderer.
const SPEED: i32 = 10;

/// The shortest delay written: browsers show 0–1 cs as 10 cs.
const MIN_DELAY_CS: u64 = 2;

/// When frame `k` starts, in whole centiseconds.
fn start_cs(k: u64, fps: f64) -> u64 {
    (k as f64 * 100.0 / fps).round() as u64
}

/// The delay of frame `k`: the centisecond grid keeps the average exact.
pub(crate) fn delay_cs(k: u64, fps: f64) -> u64 {
    (start_cs(k + 1, fps) - start_cs(k, fps)).max(MIN_DELAY_CS)
}

/// Remembers the first write error, which the encoder's drop would lose.
struct Recording {
    file: File,
    error: Arc<Mutex<Option<io::Error>>>,
}

impl Write for Recording {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf).inspect_err(|e| self.record(e))
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.flush().inspect_err(|e| self.record(e))
    }
}

impl Recording {
    fn record(&self, e: &io::Error) {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(io::Error::new(e.kind(), e.to_string()));
        }
    }
}

pub(crate) struct GifSink {
    encoder: Option<GifEncoder<BufWriter<Recording>>>,
    file: File,
    error: Arc<Mutex<Option<io::Error>>>,
    temp: TempFile,
    fps: f64,
    index: u64,
    overwrite: bool,
}

impl GifSink {
    pub fn open(settings: &ExportSettings, width: u32, height: u32) -> Result<Self, ExportError> {
        check_file_target(settings)?;
        if width > u16::MAX as u32 || height > u16::MAX as u32 {
            return Err(ExportError::Invalid {
                path: settings.path.clone(),
                reason: format!("a GIF is at most 65535x65535, not {width}x{height}"),
            });
        }
        create_parent(&settings.path)?;
        let (temp, file) = TempFile::create(&settings.path)?;
        let error = Arc::new(Mutex::new(None));
        let writer = Recording {
            file: file
                .try_clone()
                .map_err(|e| ExportError::io(temp.path(), e))?,
            error: error.clone(),
        };
        let mut encoder = GifEncoder::new_with_speed(BufWriter::new(writer), SPEED);
        encoder
            .set_repeat(Repeat::Infinite)
            .map_err(|e| encode_error(settings, e))?;
        Ok(Self {
            encoder: Some(encoder),
            file,
            error,
            temp,
            fps: settings.fps as f64,
            index: 0,
            overwrite: settings.overwrite,
        })
    }

    fn path(&self) -> &std::path::Path {
        self.temp.path()
    }

    fn take_error(&self) -> Option<io::Error> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

fn encode_error(settings: &ExportSettings, e: image::ImageError) -> ExportError {
    ExportError::Encoder {
        path: settings.path.clone(),
        encoder: "gif",
        message: e.to_string(),
    }
}

impl Sink for GifSink {
    fn push(&mut self, image: &RgbaImage) -> Result<(), ExportError> {
        let buffer = image::RgbaImage::from_raw(image.width, image.height, image.pixels.clone())
            .expect("the size was checked");
        let cs = delay_cs(self.index, self.fps);
        let frame = Frame::from_parts(buffer, 0, 0, Delay::from_numer_denom_ms(cs as u32 * 10, 1));
        let encoder = self.encoder.as_mut().expect("open until finished");
        if let Err(e) = encoder.encode_frame(frame) {
            if let Some(io) = self.take_error() {
                return Err(ExportError::io(self.path(), io));
            }
            return Err(ExportError::Encoder {
                path: self.path().to_path_buf(),
                encoder: "gif",
                message: e.to_string(),
            });
        }
        self.index += 1;
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError> {
        // Dropping the encoder writes the trailer and flushes the buffer.
        drop(self.encoder.take());
        if let Some(io) = self.take_error() {
            return Err(ExportError::io(self.path(), io));
        }
        self.file
            .sync_all()
            .map_err(|e| ExportError::io(self.temp.path(), e))?;
        let bytes = self
            .file
            .metadata()
            .map_err(|e| ExportError::io(self.temp.path(), e))?
            .len();
        let Self {
            temp, overwrite, ..
        } = *self;
        temp.commit(overwrite)?;
        Ok(("gif", bytes, 0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_follow_the_centisecond_grid() {
        let d: Vec<u64> = (0..6).map(|k| delay_cs(k, 30.0)).collect();
        assert_eq!(d, [3, 4, 3, 3, 4, 3]);
        assert_eq!((0..30).map(|k| delay_cs(k, 30.0)).sum::<u64>(), 100);
        assert!((0..10).all(|k| delay_cs(k, 25.0) == 4));
        assert!((0..10).all(|k| delay_cs(k, 24.0) >= 4));
        assert_eq!((0..24).map(|k| delay_cs(k, 24.0)).sum::<u64>(), 100);
        assert!((0..10).all(|k| delay_cs(k, 100.0) == 2));
    }
}
