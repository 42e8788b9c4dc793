//! Presets in the editor: applying one (a shipped one at once, a file read
//! in the background), what a preset that cannot be used leaves, saving,
//! and the user's own presets listed off the caller's thread.

use std::path::PathBuf;

use super::Editor;
use super::user_presets::scan_user_presets;
use crate::params::{Preset, PresetError};
use crate::session::{PresetLoad, PresetRef};

impl Editor {
    /// Applies a preset: a shipped one (or the defaults) at once, a file
    /// once it has been read in the background. A file that cannot be read
    /// or parsed leaves the values as they are and shows its error.
    pub(super) fn apply_preset(&mut self, reference: PresetRef) {
        if reference.is_at_hand() {
            match reference.load() {
                Ok(preset) => self.take_preset(reference, preset.as_ref()),
                Err(e) => self.preset_failed(&e),
            }
        } else {
            let wake = self.waker.clone();
            self.preset_load = Some(PresetLoad::start_in(
                reference,
                move || wake(),
                &self.workers,
            ));
        }
    }

    /// A preset that cannot be used: its error is shown, and the values
    /// stay as they were (or, for a simulation just opened, its defaults,
    /// which the message says).
    fn preset_failed(&mut self, error: &PresetError) {
        self.pending_values = None;
        let outcome = if std::mem::take(&mut self.fresh_doc) {
            "the simulation opened with the default values"
        } else {
            "the values were left as they were"
        };
        self.errors
            .push(format!("preset not applied, {outcome}: {error}"));
    }

    fn take_preset(&mut self, reference: PresetRef, preset: Option<&Preset>) {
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

    /// The values go to the session (a state change restarts its visual
    /// state; a shape change re-measures the water).
    pub(super) fn push_params(&mut self) {
        if let Some(s) = &self.session {
            s.set_params(&self.doc.params, &self.doc.emitters);
        }
    }

    /// Saves the values as a preset file, which becomes the preset; the
    /// user's presets are listed again.
    pub(super) fn save_preset(&mut self, path: PathBuf) {
        match self.doc.save_to(&path) {
            Ok(path) => {
                self.wanted_preset = PresetRef::File(path);
                self.rescan_user_presets();
            }
            Err(e) => self.errors.push(format!("could not save the preset: {e}")),
        }
    }

    /// Lists the user's presets again, in the background.
    pub(super) fn rescan_user_presets(&mut self) {
        self.user_presets_scan = Some(scan_user_presets(self.waker.clone(), &self.workers));
    }

    /// The user's presets, once listed.
    pub(super) fn poll_user_presets(&mut self) {
        let Some(scan) = &self.user_presets_scan else {
            return;
        };
        let Ok(listed) = scan.try_recv() else { return };
        match listed {
            Ok(list) => self.user_presets = list,
            Err(why) => self.errors.push(why),
        }
        self.user_presets_scan = None;
    }
}
