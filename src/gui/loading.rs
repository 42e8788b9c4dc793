//! Opening: simulations in the background, presets (files read off the UI
//! thread), the file dialogs' answers, and pushing values to the session.

use super::dialogs::DialogPurpose;
use super::source::{InputSource, LoadError, Loader};
use crate::params::{Preset, builtin_preset};
use crate::sequence::Dimension;
use crate::session::{Document, PresetLoad, PresetRef, Session};

use super::app::EditorApp;

impl EditorApp {
    /// Opens another simulation (in the background). One still being
    /// opened or simulated is cancelled; the open one stays until the new
    /// one is ready (and stays if it fails).
    pub fn open(&mut self, source: InputSource, ctx: &egui::Context) {
        if let Some(l) = self.loader.take() {
            l.cancel();
        }
        self.notice = None;
        self.loader = Some(Loader::start(
            source,
            ctx,
            self.cache_dir.clone(),
            &self.workers,
        ));
    }

    /// Stops every background job (a load, an export) and closes the
    /// session, then waits up to `timeout` for their threads to end; true
    /// when none is left.
    pub fn shutdown(&mut self, timeout: std::time::Duration) -> bool {
        self.cancel_jobs();
        self.session = None;
        let start = std::time::Instant::now();
        while !self.workers.live().is_empty() {
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        true
    }

    /// Cancels the load and the export under way, if any (their threads
    /// end at their next check).
    pub(super) fn cancel_jobs(&mut self) {
        if let Some(l) = self.loader.take() {
            l.cancel();
        }
        if let Some(job) = &self.saved.export.job {
            job.cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// Stops opening (or simulating) the simulation being loaded, as the
    /// status bar's cancel button does: the open one stays as it is.
    pub fn cancel_loading(&mut self) {
        if let Some(l) = self.loader.take() {
            l.cancel();
            self.notice = Some(format!("cancelled opening {}", l.describe()));
        }
    }

    /// Applies a preset: a shipped one (or the defaults) at once, a file
    /// once it has been read in the background. A file that cannot be read
    /// or parsed leaves the values as they are and shows its error.
    pub fn apply_preset(&mut self, reference: PresetRef) {
        if reference.is_at_hand() {
            match reference.load() {
                Ok(preset) => self.take_preset(reference, preset.as_ref()),
                Err(e) => self.preset_failed(&e),
            }
        } else {
            self.preset_load = Some(PresetLoad::start_in(reference, self.waker(), &self.workers));
        }
    }

    /// A preset that cannot be used: its error is shown, and the values
    /// stay as they were (or, for a simulation just opened, its defaults,
    /// which the message says).
    fn preset_failed(&mut self, error: &crate::params::PresetError) {
        self.pending_values = None;
        let outcome = if std::mem::take(&mut self.fresh_doc) {
            "the simulation opened with the default values"
        } else {
            "the values were left as they were"
        };
        self.errors
            .push(format!("preset not applied, {outcome}: {error}"));
    }

    pub(super) fn take_preset(&mut self, reference: PresetRef, preset: Option<&Preset>) {
        self.fresh_doc = false;
        self.doc.apply(reference.clone(), preset);
        self.wanted_preset = reference;
        // Unsaved values of the last run come back over their preset (or,
        // when they no longer parse, the preset's, and the user hears why).
        if let Some(values) = self.pending_values.take() {
            match Preset::parse(&values) {
                Ok(p) => self.doc.restore_values(&p),
                Err(e) => self.errors.push(format!(
                    "the unsaved values of the last run could not be restored ({e}); showing the preset {}",
                    self.doc.preset_name()
                )),
            }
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
            Err(e) => self.preset_failed(&e),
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
        let loader_source = loader.describe().to_string();
        self.loader = None;
        match result {
            Ok(loaded) => {
                self.errors
                    .extend(loaded.notes.iter().map(|n| format!("note: {n}")));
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
                self.scene_bounds = loaded.bounds.map(|(lo, hi)| (lo.truncate(), hi.truncate()));
                self.space_bounds = if loaded.sim.dimension() == Dimension::Three {
                    loaded.bounds
                } else {
                    None
                };
                self.view = None;
                self.source = loaded.source.clone();
                self.saved.input = loaded.source;
                let session = Session::with_workers(
                    loaded.sim,
                    &self.doc.params,
                    &self.doc.emitters,
                    self.gpu.clone(),
                    self.saved.state_memory_mb.max(1) << 20,
                    &self.workers,
                );
                let wake = ctx.clone();
                session.set_waker(move || wake.request_repaint());
                // The last simulation's workers stop off the UI thread.
                if let Some(old) = self.session.replace(session)
                    && let Err(e) = self.workers.spawn("kanagawa-close", move || drop(old))
                {
                    self.errors
                        .push(format!("could not close the last simulation: {e}"));
                }
                // Pushes the preset's values to the session (a file's once read).
                self.fresh_doc = true;
                self.apply_preset(reference);
                self.doc.clear_history();
                self.texture = None;
                self.release_native_texture();
                self.shown = None;
                self.last_key = None;
            }
            Err(e) if e.is_cancelled() => self.notice = Some(e.to_string()),
            // A reader's error names the file (and frame, and byte or line).
            Err(e @ LoadError::Read(_)) => self.errors.push(format!("could not open {e}")),
            Err(e) => self
                .errors
                .push(format!("could not open {loader_source}: {e}")),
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
