//! Opening: simulations in the background, presets (files read off the UI
//! thread), the file dialogs' answers, and pushing values to the session.

use glam::Vec2 as WVec2;

use super::dialogs::DialogPurpose;
use super::source::{InputSource, Loader};
use crate::params::{Preset, builtin_preset};
use crate::sequence::Dimension;
use crate::session::{Document, PresetLoad, PresetRef, Session};

use super::app::EditorApp;

impl EditorApp {
    /// Opens another simulation (in the background).
    pub fn open(&mut self, source: InputSource, ctx: &egui::Context) {
        if let Some(l) = &self.loader {
            l.cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        self.loader = Some(Loader::start(source, ctx));
    }

    /// Applies a preset: a shipped one (or the defaults) at once, a file
    /// once it has been read in the background. A file that cannot be read
    /// or parsed leaves the values as they are and shows its error.
    pub fn apply_preset(&mut self, reference: PresetRef) {
        if reference.is_at_hand() {
            match reference.load() {
                Ok(preset) => self.take_preset(reference, preset.as_ref()),
                Err(e) => self.errors.push(e.to_string()),
            }
        } else {
            self.preset_load = Some(PresetLoad::start(reference, self.waker()));
        }
    }

    pub(super) fn take_preset(&mut self, reference: PresetRef, preset: Option<&Preset>) {
        self.doc.apply(reference.clone(), preset);
        self.wanted_preset = reference;
        // Unsaved values of the last run come back over their preset.
        if let Some(values) = self.pending_values.take()
            && let Ok(p) = Preset::parse(&values)
        {
            self.doc.restore_values(&p);
        }
        self.push_params();
    }

    /// A preset file read in the background has arrived.
    pub(super) fn poll_preset(&mut self) {
        let Some(load) = &self.preset_load else {
            return;
        };
        let Some(result) = load.poll() else { return };
        let reference = load.reference.clone();
        self.preset_load = None;
        match result {
            Ok(preset) => self.take_preset(reference, preset.as_ref()),
            Err(e) => {
                self.pending_values = None;
                self.errors.push(e.to_string());
            }
        }
    }

    pub(super) fn waker(&self) -> impl Fn() + Send + 'static {
        let ctx = self.ctx.clone();
        move || ctx.request_repaint()
    }

    pub(super) fn push_params(&mut self) {
        if let Some(s) = &self.session {
            s.set_params(&self.doc.params, &self.doc.emitters);
        }
    }

    pub(super) fn poll_loader(&mut self, ctx: &egui::Context) {
        let Some(loader) = &self.loader else { return };
        let Some(result) = loader.poll() else { return };
        self.loader = None;
        match result {
            Ok(loaded) => {
                let same_source = loaded.source == self.saved.input;
                self.doc = Document::new(loaded.sim.dimension(), loaded.scene_emitters.clone());
                // The preset: the one asked for, or the scene's namesake.
                let reference = if !same_source && matches!(self.wanted_preset, PresetRef::Defaults)
                {
                    match &loaded.source {
                        InputSource::Scene { name, .. } if builtin_preset(name).is_some() => {
                            PresetRef::Builtin(name.clone())
                        }
                        _ => PresetRef::Defaults,
                    }
                } else {
                    self.wanted_preset.clone()
                };
                // Unsaved values of the last run come back with the same input.
                self.pending_values = if same_source {
                    self.saved.values.take()
                } else {
                    None
                };
                let frames = loaded.sim.len();
                if !same_source || std::mem::take(&mut self.fresh_start) {
                    self.playback.frame = loaded.source.opening_frame(loaded.sim.fps(), frames);
                }
                self.playback.frame = self.playback.frame.min(frames.saturating_sub(1));
                let r = loaded.sim.radius();
                self.scene_bounds = loaded.bounds.map(|(lo, hi)| {
                    (
                        lo.truncate() - WVec2::splat(4.0 * r),
                        hi.truncate() + WVec2::splat(4.0 * r),
                    )
                });
                self.space_bounds = if loaded.sim.dimension() == Dimension::Three {
                    loaded.bounds
                } else {
                    None
                };
                self.view = None;
                self.source = loaded.source.clone();
                self.saved.input = loaded.source;
                let session = Session::with_gpu(
                    loaded.sim,
                    &self.doc.params,
                    &self.doc.emitters,
                    self.gpu.clone(),
                    self.saved.state_memory_mb.max(1) << 20,
                );
                let wake = ctx.clone();
                session.set_waker(move || wake.request_repaint());
                self.session = Some(session);
                // Pushes the preset's values to the session (a file's once read).
                self.apply_preset(reference);
                self.doc.clear_history();
                self.texture = None;
                self.release_native_texture();
                self.shown = None;
                self.last_key = None;
            }
            Err(e) => self.errors.push(e.to_string()),
        }
    }

    pub(super) fn poll_dialogs(&mut self, ctx: &egui::Context) {
        let Some((purpose, picked)) = self.dialogs.poll() else {
            return;
        };
        let Some(path) = picked else { return };
        match purpose {
            DialogPurpose::OpenSimulationFile | DialogPurpose::OpenSimulationFolder => {
                self.open(InputSource::Path(path), ctx)
            }
            DialogPurpose::OpenPreset => self.apply_preset(PresetRef::File(path)),
            DialogPurpose::SavePresetAs => self.save_to(path),
            DialogPurpose::ExportTarget => self.saved.export.path = path.display().to_string(),
        }
    }
}
