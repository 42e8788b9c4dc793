//! PNG sequences: `frame_0001.png`, … in a folder, each written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::target::TempFile;
use super::{ExportError, ExportSettings, Sink};
use crate::render::RgbaImage;

pub(crate) struct PngSequence {
    dir: PathBuf,
    overwrite: bool,
    written: usize,
    bytes: u64,
}

/// The file of frame `k` (from 1).
pub fn frame_name(k: usize) -> String {
    format!("frame_{k:04}.png")
}

/// The number of a `frame_<digits>.png` name.
fn frame_number(name: &str) -> Option<u64> {
    let digits = name.strip_prefix("frame_")?.strip_suffix(".png")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// The `frame_<digits>.png` files of a folder, sorted by number.
fn existing_frames(dir: &Path) -> Result<Vec<(u64, PathBuf)>, ExportError> {
    let mut out = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(ExportError::io(dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| ExportError::io(dir, e))?;
        if let Some(n) = frame_number(&entry.file_name().to_string_lossy()) {
            out.push((n, entry.path()));
        }
    }
    out.sort();
    Ok(out)
}

impl PngSequence {
    pub fn open(settings: &ExportSettings) -> Result<Self, ExportError> {
        let dir = settings.path.clone();
        if dir.exists() && !dir.is_dir() {
            return Err(ExportError::Invalid {
                path: dir,
                reason: "is a file; a PNG sequence needs a folder".into(),
            });
        }
        if !settings.overwrite {
            let existing = existing_frames(&dir)?;
            if let Some((_, first)) = existing.first() {
                return Err(ExportError::Exists {
                    path: first.clone(),
                    count: existing.len(),
                });
            }
        }
        std::fs::create_dir_all(&dir).map_err(|e| ExportError::io(&dir, e))?;
        Ok(Self {
            dir,
            overwrite: settings.overwrite,
            written: 0,
            bytes: 0,
        })
    }
}

impl Sink for PngSequence {
    fn push(&mut self, image: &RgbaImage) -> Result<(), ExportError> {
        let path = self.dir.join(frame_name(self.written + 1));
        let bytes = image.to_png().map_err(|e| ExportError::Encoder {
            path: path.clone(),
            encoder: "png",
            message: e.to_string(),
        })?;
        let (temp, mut file) = TempFile::create(&path)?;
        file.write_all(&bytes)
            .map_err(|e| ExportError::io(temp.path(), e))?;
        drop(file);
        temp.commit(self.overwrite)?;
        self.written += 1;
        self.bytes += bytes.len() as u64;
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError> {
        let mut removed = 0;
        if self.overwrite {
            for (n, path) in existing_frames(&self.dir)? {
                if n > self.written as u64 {
                    std::fs::remove_file(&path).map_err(|e| ExportError::io(&path, e))?;
                    removed += 1;
                }
            }
        }
        Ok(("png", self.bytes, removed))
    }

    fn kept(&self) -> usize {
        self.written
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_round_trip() {
        assert_eq!(frame_name(1), "frame_0001.png");
        assert_eq!(frame_name(12345), "frame_12345.png");
        assert_eq!(frame_number("frame_0042.png"), Some(42));
        assert_eq!(frame_number("frame_.png"), None);
        assert_eq!(frame_number("frame_12a.png"), None);
        assert_eq!(frame_number("frame_0001.png.tmp"), None);
    }
}
