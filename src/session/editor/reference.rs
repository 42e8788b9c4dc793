//! A reference picture beside the viewport (README "A palette from a
//! picture"): opened in the background, its palette taken into the look at
//! once or a colour at a time (the eyedropper), undoably like any edit.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};

use super::Editor;
use crate::palette::{Palette, palette_of};
use crate::params::{ParamGroup, ParamValue, Rgba, spec};
use crate::session::{Waker, Workers};

/// The picture open beside the viewport.
#[derive(Debug, Clone)]
pub struct Reference {
    pub path: PathBuf,
    pub image: Arc<image::RgbaImage>,
    pub palette: Palette,
}

/// Decodes the picture in `path` and finds its palette, off the UI thread.
pub(super) fn load_reference(
    path: PathBuf,
    wake: Waker,
    workers: &Workers,
) -> Receiver<Result<Reference, String>> {
    let (tx, rx) = channel();
    workers
        .spawn("kanagawa-reference", move || {
            let _ = tx.send(read_reference(&path));
            wake();
        })
        .expect("spawn the reference picture thread");
    rx
}

fn read_reference(path: &Path) -> Result<Reference, String> {
    let image = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .map_err(|e| format!("{}: {e}", path.display()))?
        .decode()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_rgba8();
    let palette = palette_of(&image)
        .ok_or_else(|| format!("{}: the picture has no pixels", path.display()))?;
    Ok(Reference {
        path: path.to_path_buf(),
        image: Arc::new(image),
        palette,
    })
}

/// The mean colour of the 3 × 3 pixels around (x, y) of `image` (clipped
/// to it), opaque.
pub fn pick(image: &image::RgbaImage, x: u32, y: u32) -> Rgba {
    let (w, h) = image.dimensions();
    if w == 0 || h == 0 {
        return Rgba::rgb(0, 0, 0);
    }
    let (x, y) = (x.min(w.saturating_sub(1)), y.min(h.saturating_sub(1)));
    let mut sum = [0u32; 3];
    let mut n = 0;
    for j in y.saturating_sub(1)..=(y + 1).min(h - 1) {
        for i in x.saturating_sub(1)..=(x + 1).min(w - 1) {
            let p = image.get_pixel(i, j).0;
            for c in 0..3 {
                sum[c] += p[c] as u32;
            }
            n += 1;
        }
    }
    let m = |c: usize| ((sum[c] + n / 2) / n) as u8;
    Rgba::rgb(m(0), m(1), m(2))
}

impl Editor {
    /// The picture open beside the viewport.
    pub fn reference(&self) -> Option<&Reference> {
        self.reference.as_ref()
    }

    /// True while a reference picture is being read.
    pub fn is_loading_reference(&self) -> bool {
        self.reference_load.is_some()
    }

    pub(super) fn open_reference(&mut self, path: PathBuf) {
        self.reference_load = Some(load_reference(path, self.waker.clone(), &self.workers));
    }

    pub(super) fn poll_reference(&mut self) {
        let Some(load) = &self.reference_load else {
            return;
        };
        let Ok(read) = load.try_recv() else { return };
        match read {
            Ok(reference) => self.reference = Some(reference),
            Err(why) => self
                .errors
                .push(format!("could not open the picture: {why}")),
        }
        self.reference_load = None;
    }

    /// The reference picture's palette into the look.
    pub(super) fn apply_palette(&mut self) {
        let Some(reference) = &self.reference else {
            return;
        };
        let assignments = reference.palette.assignments();
        self.change_shown(|p| {
            for (key, colour) in assignments {
                p.set(key, ParamValue::Color(colour))
                    .expect("a palette sets colour parameters of the table");
            }
        });
        self.push_params();
    }

    /// The colour at (x, y) of the reference picture into the look colour `key`.
    pub(super) fn pick_colour(&mut self, key: &str, x: u32, y: u32) {
        let Some(reference) = &self.reference else {
            return;
        };
        let is_look_colour = spec(key).is_some_and(|s| {
            s.group == ParamGroup::Look && matches!(s.kind, crate::params::ParamKind::Color { .. })
        });
        if !is_look_colour {
            self.errors
                .push(format!("`{key}` is not a colour of the look"));
            return;
        }
        let colour = pick(&reference.image, x, y);
        self.change_shown(|p| {
            let _ = p.set(key, ParamValue::Color(colour));
        });
        self.push_params();
    }
}
