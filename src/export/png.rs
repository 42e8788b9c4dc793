//! PNG sequences: `frame_<number>.png` in a folder, each written atomically;
//! [`FileSequence`], the numbered files of a folder that PNG and SVG
//! sequences share.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::target::TempFile;
use super::{ExportError, ExportSettings, Sink};
use crate::util::RgbaImage;

/// `frame_<k>.<ext>`, four digits at least.
pub fn sequence_name(k: usize, ext: &str) -> String {
    format!("frame_{k:04}.{ext}")
}

/// The number of a `frame_<digits>.<ext>` name.
fn frame_number(name: &str, ext: &str) -> Option<u64> {
    let digits = name
        .strip_prefix("frame_")?
        .strip_suffix(ext)?
        .strip_suffix('.')?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// The `frame_<digits>.<ext>` files of a folder, sorted by number.
fn existing_frames(dir: &Path, ext: &str) -> Result<Vec<(u64, PathBuf)>, ExportError> {
    let mut out = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(ExportError::io(dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| ExportError::io(dir, e))?;
        if let Some(n) = frame_number(&entry.file_name().to_string_lossy(), ext) {
            out.push((n, entry.path()));
        }
    }
    out.sort();
    Ok(out)
}

/// Numbered files `frame_<number>.<ext>` in a folder (see the module
/// documentation of `export` for what stays on cancel and overwrite).
pub(crate) struct FileSequence {
    dir: PathBuf,
    ext: &'static str,
    overwrite: bool,
    /// The file numbers of the frames in order (empty: 1, 2, …).
    numbers: Vec<u64>,
    written: usize,
    bytes: u64,
}

impl FileSequence {
    /// Checks the folder (`what` names the sequence in errors) and creates it.
    pub fn open(
        settings: &ExportSettings,
        ext: &'static str,
        what: &str,
    ) -> Result<Self, ExportError> {
        let dir = settings.path.clone();
        if dir.exists() && !dir.is_dir() {
            return Err(ExportError::Invalid {
                path: dir,
                reason: format!("is a file; {what} needs a folder"),
            });
        }
        if !settings.overwrite {
            let existing = existing_frames(&dir, ext)?;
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
            ext,
            overwrite: settings.overwrite,
            numbers: settings.numbers.clone(),
            written: 0,
            bytes: 0,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn written(&self) -> usize {
        self.written
    }

    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The file number of the `k`-th frame (from 0).
    fn number(&self, k: usize) -> u64 {
        self.numbers.get(k).copied().unwrap_or(k as u64 + 1)
    }

    /// The path of the next frame.
    pub fn next_path(&self) -> PathBuf {
        self.dir
            .join(sequence_name(self.number(self.written) as usize, self.ext))
    }

    /// Writes the next frame through a temporary file.
    pub fn write(
        &mut self,
        fill: impl FnOnce(&mut File) -> std::io::Result<()>,
    ) -> Result<(), ExportError> {
        let path = self.next_path();
        let (temp, mut file) = TempFile::create(&path)?;
        fill(&mut file).map_err(|e| ExportError::io(temp.path(), e))?;
        let len = file
            .metadata()
            .map_err(|e| ExportError::io(temp.path(), e))?
            .len();
        drop(file);
        temp.commit(self.overwrite)?;
        self.written += 1;
        self.bytes += len;
        Ok(())
    }

    /// With overwrite, removes the frames of an earlier sequence that this
    /// one did not write; returns how many.
    pub fn finish(&self) -> Result<usize, ExportError> {
        let mut removed = 0;
        if self.overwrite {
            let written: std::collections::HashSet<u64> =
                (0..self.written).map(|k| self.number(k)).collect();
            for (n, path) in existing_frames(&self.dir, self.ext)? {
                if !written.contains(&n) {
                    std::fs::remove_file(&path).map_err(|e| ExportError::io(&path, e))?;
                    removed += 1;
                }
            }
        }
        Ok(removed)
    }
}

pub(crate) struct PngSequence {
    files: FileSequence,
}

impl PngSequence {
    pub fn open(settings: &ExportSettings) -> Result<Self, ExportError> {
        Ok(Self {
            files: FileSequence::open(settings, "png", "a PNG sequence")?,
        })
    }
}

impl Sink for PngSequence {
    fn push(&mut self, image: &RgbaImage) -> Result<(), ExportError> {
        let bytes = image.to_png().map_err(|e| ExportError::Encoder {
            path: self.files.next_path(),
            encoder: "png",
            message: e.to_string(),
        })?;
        self.files.write(|file| file.write_all(&bytes))
    }

    fn finish(self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError> {
        let removed = self.files.finish()?;
        Ok(("png", self.files.bytes(), removed))
    }

    fn kept(&self) -> usize {
        self.files.written()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_round_trip() {
        assert_eq!(sequence_name(1, "png"), "frame_0001.png");
        assert_eq!(sequence_name(12345, "png"), "frame_12345.png");
        assert_eq!(sequence_name(7, "svg"), "frame_0007.svg");
        assert_eq!(frame_number("frame_0042.png", "png"), Some(42));
        assert_eq!(frame_number("frame_0042.svg", "svg"), Some(42));
        assert_eq!(frame_number("frame_0042.svg", "png"), None);
        assert_eq!(frame_number("frame_0042png", "png"), None);
        assert_eq!(frame_number("frame_.png", "png"), None);
        assert_eq!(frame_number("frame_12a.png", "png"), None);
        assert_eq!(frame_number("frame_0001.png.tmp", "png"), None);
    }

    #[test]
    fn a_sequence_takes_the_frames_numbers_and_an_overwrite_leaves_only_its_own() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("shot");
        let names = || {
            let mut n: Vec<String> = std::fs::read_dir(&folder)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            n.sort();
            n
        };
        let write = |numbers: Vec<u64>, overwrite: bool| {
            let settings = ExportSettings {
                numbers: numbers.clone(),
                overwrite,
                ..ExportSettings::with_format(&folder, super::super::ExportFormat::PngSequence)
            };
            let mut files = FileSequence::open(&settings, "png", "a PNG sequence").unwrap();
            for _ in &numbers {
                files.write(|f| f.write_all(b"x")).unwrap();
            }
            files.finish().unwrap()
        };
        assert_eq!(write(vec![20, 21, 22], false), 0);
        assert_eq!(
            names(),
            ["frame_0020.png", "frame_0021.png", "frame_0022.png"]
        );
        // Another range over it: the old frames it did not write go.
        assert_eq!(write(vec![21, 30], true), 2);
        assert_eq!(names(), ["frame_0021.png", "frame_0030.png"]);
    }
}
