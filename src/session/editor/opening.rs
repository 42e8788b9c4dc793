//! The opening policy: a simulation opened in the background (one being
//! opened is cancelled by the next), and what a newly opened one starts
//! with: its preset, its values, its frame and its framing.

use super::Editor;
use super::source::{InputSource, LoadError, Loaded, Loader};
use super::view::Scene;
use crate::params::builtin_preset;
use crate::session::{Document, PresetRef, Session};

/// The preset a newly opened simulation takes: the one asked for, or,
/// when the defaults were asked for a new input, a built-in scene's
/// namesake preset (when one is shipped).
pub fn opening_preset(source: &InputSource, same_source: bool, wanted: &PresetRef) -> PresetRef {
    match source {
        InputSource::Scene { name, .. }
            if !same_source
                && matches!(wanted, PresetRef::Defaults)
                && builtin_preset(name).is_some() =>
        {
            PresetRef::Builtin(name.clone())
        }
        _ => wanted.clone(),
    }
}

/// A preset named on the command line: a file when one is there, else a
/// shipped preset's name.
pub fn preset_argument(text: &str) -> PresetRef {
    if std::path::Path::new(text).is_file() {
        PresetRef::File(text.into())
    } else {
        PresetRef::Builtin(text.into())
    }
}

impl Editor {
    /// Opens another simulation (in the background). One still being
    /// opened or simulated is cancelled; the open one stays until the new
    /// one is ready (and stays if it fails).
    pub(super) fn open(&mut self, source: InputSource) {
        if let Some(l) = self.loader.take() {
            l.cancel();
        }
        self.notice = None;
        self.loader = Some(Loader::start(
            source,
            self.waker.clone(),
            self.cache_dir.clone(),
            &self.workers,
        ));
    }

    /// Stops opening (or simulating) the simulation being loaded: the open
    /// one stays as it is, and the notice says so.
    pub(super) fn cancel_loading(&mut self) {
        if let Some(l) = self.loader.take() {
            l.cancel();
            self.notice = Some(format!("cancelled opening {}", l.describe()));
        }
    }

    /// Takes the loader's result, once there is one; true when a new
    /// simulation was opened.
    pub(super) fn poll_loader(&mut self) -> bool {
        let Some(loader) = &self.loader else {
            return false;
        };
        let Some(result) = loader.poll() else {
            return false;
        };
        let loader_source = loader.describe().to_string();
        self.loader = None;
        match result {
            Ok(loaded) => {
                self.take_loaded(loaded);
                return true;
            }
            Err(e) if e.is_cancelled() => self.notice = Some(e.to_string()),
            // A reader's error names the file (and frame, and byte or line).
            Err(e @ LoadError::Read(_)) => self.errors.push(format!("could not open {e}")),
            Err(e) => self
                .errors
                .push(format!("could not open {loader_source}: {e}")),
        }
        false
    }

    /// A simulation was opened: a new document with its preset (and, for
    /// the input of the last run, that run's unsaved values), its opening
    /// frame, its framing, and a session on it.
    fn take_loaded(&mut self, loaded: Loaded) {
        self.errors
            .extend(loaded.notes.iter().map(|n| format!("note: {n}")));
        let same_source = loaded.source == self.source;
        let dimension = loaded.sim.dimension();
        self.doc = Document::new(dimension, loaded.scene_emitters.clone());
        let reference = opening_preset(&loaded.source, same_source, &self.wanted_preset);
        // Unsaved values of the last run come back with the same input.
        self.pending_values = if same_source {
            self.remembered_values.take()
        } else {
            None
        };
        let frames = loaded.sim.len();
        // A new input, or the first one of a fresh start, opens at its
        // showcase frame; the last run's input where it was left.
        if !same_source || std::mem::take(&mut self.fresh_start) {
            self.playback.frame = loaded.source.opening_frame(loaded.sim.fps(), frames);
        }
        self.playback.frame = self.playback.frame.min(frames.saturating_sub(1));
        self.scene = Scene::opened(loaded.bounds, dimension, self.scene.viewport);
        self.source = loaded.source;
        let session = Session::with_workers(
            loaded.sim,
            &self.doc.params,
            &self.doc.emitters,
            self.gpu.clone(),
            self.state_memory_mb.max(1) << 20,
            &self.workers,
        );
        let wake = self.waker.clone();
        session.set_waker(move || wake());
        // The last simulation's workers stop off the caller's thread.
        if let Some(old) = self.session.replace(session)
            && let Err(e) = self.workers.spawn("kanagawa-close", move || drop(old))
        {
            self.errors
                .push(format!("could not close the last simulation: {e}"));
        }
        // B of a comparison follows the new simulation.
        self.reopen_compare();
        // Pushes the preset's values to the session (a file's once read).
        self.fresh_doc = true;
        self.apply_preset(reference);
        self.doc.clear_history();
        self.preview.forget();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_built_in_scene_asked_with_the_defaults_takes_its_namesake_preset() {
        let scene = |name: &str| InputSource::Scene {
            name: name.into(),
            particles: 100,
            seed: 1,
        };
        let wave = PresetRef::Builtin("wave-2d".into());
        assert_eq!(
            opening_preset(&scene("fountain-2d"), false, &PresetRef::Defaults),
            PresetRef::Builtin("fountain-2d".into())
        );
        // Asked for a preset, or the same input again: that preset.
        assert_eq!(opening_preset(&scene("fountain-2d"), false, &wave), wave);
        assert_eq!(
            opening_preset(&scene("fountain-2d"), true, &PresetRef::Defaults),
            PresetRef::Defaults
        );
        // A scene without a namesake, and a folder, keep the defaults.
        assert_eq!(
            opening_preset(&scene("no such scene"), false, &PresetRef::Defaults),
            PresetRef::Defaults
        );
        let folder = InputSource::Path("frames".into());
        assert_eq!(
            opening_preset(&folder, false, &PresetRef::Defaults),
            PresetRef::Defaults
        );
    }

    #[test]
    fn the_default_scene_opens_at_its_showcase_moment_and_a_folder_at_its_first_frame() {
        let fps = 25.0;
        let at = (crate::scenes::DEFAULT_OPENING_SECONDS * fps).round() as usize;
        assert!(at > 0);
        assert_eq!(InputSource::Default.opening_frame(fps, 10_000), at);
        assert_eq!(InputSource::Default.opening_frame(fps, 3), 2, "clamped");
        let folder = InputSource::Path("frames".into());
        assert_eq!(folder.opening_frame(fps, 100), 0);
    }
}
