//! The editor's document, headless: the parameter values and air emitters
//! being edited, the preset they came from (and whether they differ from
//! it), undo / redo, apply / revert / save. The GUI shows it and feeds it
//! edits; tests drive it without a window.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, channel};

use super::Workers;
use crate::params::{AirEmitter, Params, Preset, PresetError, PresetErrorKind, shipped_preset};
use crate::sequence::Dimension;
use crate::util::write_atomically;

/// A preset by where it lives.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PresetRef {
    Builtin(String),
    File(PathBuf),
    /// The table's defaults.
    Defaults,
}

impl PresetRef {
    /// The preset it names: a shipped one or the defaults at once, a file
    /// read and parsed (a disk read: call it off the UI thread, e.g. through
    /// [`PresetLoad`]). `Ok(None)`: the defaults.
    /// A shipped preset of an unknown name is an error (never the defaults
    /// in its place).
    pub fn load(&self) -> Result<Option<Preset>, PresetError> {
        match self {
            PresetRef::Builtin(name) => shipped_preset(name).map(Some),
            PresetRef::File(path) => Preset::load(path).map(Some),
            PresetRef::Defaults => Ok(None),
        }
    }

    /// The error of a read whose thread ended without an answer (a bug),
    /// naming the preset: never the defaults in its place.
    pub(crate) fn lost(&self) -> PresetError {
        let (path, name) = match self {
            PresetRef::File(path) => (Some(path.clone()), path.display().to_string()),
            PresetRef::Builtin(name) => (None, name.clone()),
            PresetRef::Defaults => (None, "defaults".into()),
        };
        PresetError {
            path,
            kind: PresetErrorKind::Read {
                error: std::io::Error::other(format!("reading the preset {name} stopped")),
            },
        }
    }

    /// True when naming it needs no disk read.
    pub fn is_at_hand(&self) -> bool {
        !matches!(self, PresetRef::File(_))
    }
}

/// A preset file read and parsed on a background thread.
pub struct PresetLoad {
    pub reference: PresetRef,
    result: Receiver<Result<Option<Preset>, PresetError>>,
}

impl PresetLoad {
    /// Starts reading `reference`; `wake` is called when the result is ready.
    pub fn start(reference: PresetRef, wake: impl Fn() + Send + 'static) -> Self {
        Self::start_in(reference, wake, &Workers::default())
    }

    /// As [`PresetLoad::start`], its thread (`kanagawa-preset`) spawned in `workers`.
    pub fn start_in(
        reference: PresetRef,
        wake: impl Fn() + Send + 'static,
        workers: &Workers,
    ) -> Self {
        let (tx, rx) = channel();
        let job = reference.clone();
        workers
            .spawn("kanagawa-preset", move || {
                let _ = tx.send(job.load());
                wake();
            })
            .expect("spawn the preset thread");
        Self {
            reference,
            result: rx,
        }
    }

    /// The preset, once read.
    pub fn poll(&self) -> Option<Result<Option<Preset>, PresetError>> {
        self.result.try_recv().ok()
    }

    /// Blocks until the preset is read (tools and tests).
    pub fn wait(self) -> Result<Option<Preset>, PresetError> {
        self.result
            .recv()
            .unwrap_or_else(|_| Err(self.reference.lost()))
    }
}

/// What an undo step restores.
#[derive(Debug, Clone, PartialEq)]
struct Edit {
    params: Params,
    emitters: Vec<AirEmitter>,
}

/// Undo / redo over states fed continuously (every frame of the UI): a
/// state becomes an undo step once it has held for [`History::SETTLE`]
/// seconds, so dragging a slider is one step, not one per pixel.
#[derive(Debug, Default)]
struct History {
    undos: VecDeque<Edit>,
    redos: Vec<Edit>,
    /// The latest state seen that is not yet a step, and when it appeared.
    pending: Option<(f64, Edit)>,
}

impl History {
    const SETTLE: f64 = 1.0;
    const MAX_STEPS: usize = 100;

    fn last(&self) -> Option<&Edit> {
        self.undos.back()
    }

    fn commit(&mut self, state: Edit) {
        self.undos.push_back(state);
        if self.undos.len() > Self::MAX_STEPS {
            self.undos.pop_front();
        }
        self.redos.clear();
        self.pending = None;
    }

    fn feed(&mut self, now: f64, current: &Edit) {
        if self.last() == Some(current) {
            self.pending = None;
            return;
        }
        if self.last().is_none() {
            self.commit(current.clone());
            return;
        }
        match &self.pending {
            Some((since, state)) if state == current => {
                if now - since >= Self::SETTLE {
                    self.commit(current.clone());
                }
            }
            _ => self.pending = Some((now, current.clone())),
        }
    }

    fn can_undo(&self, current: &Edit) -> bool {
        self.undos.len() > 1 || self.last().is_some_and(|last| last != current)
    }

    fn can_redo(&self, current: &Edit) -> bool {
        !self.redos.is_empty() && self.last() == Some(current)
    }

    /// The state to go back to: the last step when `current` is an edit not
    /// yet a step, else the step before it.
    fn undo(&mut self, current: &Edit) -> Option<Edit> {
        self.pending = None;
        let last = self.last()?.clone();
        if &last != current {
            self.redos.push(current.clone());
            return Some(last);
        }
        if self.undos.len() < 2 {
            return None;
        }
        self.redos.extend(self.undos.pop_back());
        self.last().cloned()
    }

    fn redo(&mut self, current: &Edit) -> Option<Edit> {
        if !self.can_redo(current) {
            return None;
        }
        let next = self.redos.pop()?;
        self.undos.push_back(next.clone());
        Some(next)
    }
}

/// The values being edited and the preset they came from.
#[derive(Debug)]
pub struct Document {
    dimension: Dimension,
    /// The simulation's own air emitters (its scene.json), used when a
    /// preset has none.
    scene_emitters: Vec<AirEmitter>,
    /// The live values: the editor's sliders write here.
    pub params: Params,
    pub emitters: Vec<AirEmitter>,
    preset_name: String,
    preset_ref: PresetRef,
    saved_params: Params,
    saved_emitters: Vec<AirEmitter>,
    history: History,
}

impl Document {
    /// The defaults of `dimension`, with a simulation's air emitters.
    pub fn new(dimension: Dimension, scene_emitters: Vec<AirEmitter>) -> Self {
        let params = Params::defaults(dimension);
        Self {
            dimension,
            emitters: scene_emitters.clone(),
            saved_emitters: scene_emitters.clone(),
            scene_emitters,
            saved_params: params.clone(),
            params,
            preset_name: "defaults".into(),
            preset_ref: PresetRef::Defaults,
            history: History::default(),
        }
    }

    fn edit(&self) -> Edit {
        Edit {
            params: self.params.clone(),
            emitters: self.emitters.clone(),
        }
    }

    /// Takes a loaded preset (`None`: the defaults) as the one being
    /// edited: its values, its emitters (the scene's when it has none), and
    /// the baseline that "unsaved" compares with. Undoable.
    pub fn apply(&mut self, reference: PresetRef, preset: Option<&Preset>) {
        let (name, params, emitters) = match preset {
            Some(p) => (p.name.clone(), p.params(self.dimension), p.emitters.clone()),
            None => (
                "defaults".to_string(),
                Params::defaults(self.dimension),
                Vec::new(),
            ),
        };
        self.emitters = crate::sequence::emitters_in_use(&emitters, &self.scene_emitters);
        self.params = params;
        self.preset_name = name;
        self.preset_ref = reference;
        self.saved_params = self.params.clone();
        self.saved_emitters = self.emitters.clone();
    }

    /// The values and air emitters `preset` gives on this document's
    /// simulation (the defaults for `None`; the scene's emitters where the
    /// preset has none), without taking them.
    pub fn values_of(&self, preset: Option<&Preset>) -> (Params, Vec<AirEmitter>) {
        match preset {
            Some(p) => (
                p.params(self.dimension),
                crate::sequence::emitters_in_use(&p.emitters, &self.scene_emitters),
            ),
            None => (
                Params::defaults(self.dimension),
                self.scene_emitters.clone(),
            ),
        }
    }

    /// Takes the values of `preset` without making it the document's preset
    /// (unsaved tweaks remembered from the last run).
    pub fn restore_values(&mut self, preset: &Preset) {
        self.params = preset.params(self.dimension);
        self.emitters = preset.emitters.clone();
    }

    /// Back to the preset's values.
    pub fn revert(&mut self) {
        self.params = self.saved_params.clone();
        self.emitters = self.saved_emitters.clone();
    }

    /// True when the values differ from the preset's.
    pub fn is_dirty(&self) -> bool {
        self.saved_params != self.params || self.saved_emitters != self.emitters
    }

    pub fn dimension(&self) -> Dimension {
        self.dimension
    }
    pub fn preset_name(&self) -> &str {
        &self.preset_name
    }
    /// The user's file, for Save; `None` for a shipped preset or the defaults.
    pub fn preset_path(&self) -> Option<&Path> {
        match &self.preset_ref {
            PresetRef::File(path) => Some(path),
            _ => None,
        }
    }
    pub fn preset_ref(&self) -> &PresetRef {
        &self.preset_ref
    }

    /// The values as a preset named after the document's.
    pub fn to_preset(&self, name: impl Into<String>) -> Preset {
        Preset::from_params(
            name,
            &self.params,
            Some(self.dimension),
            self.emitters.clone(),
        )
    }

    /// Writes every value to `path` (through a temporary file; `.toml` is
    /// added when the name has no extension) and makes it the document's
    /// preset. Returns the path written.
    pub fn save_to(&mut self, path: &Path) -> Result<PathBuf, std::io::Error> {
        let path = if path.extension().is_none() {
            path.with_extension("toml")
        } else {
            path.to_path_buf()
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "preset".into());
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", dir.display())))?;
        }
        write_atomically(&path, self.to_preset(name.clone()).to_toml().as_bytes())
            .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        self.preset_name = name;
        self.preset_ref = PresetRef::File(path.clone());
        self.saved_params = self.params.clone();
        self.saved_emitters = self.emitters.clone();
        Ok(path)
    }

    /// Records the values at time `now` (seconds): called every UI frame, a
    /// change becomes an undo step once it has held for a second.
    pub fn feed(&mut self, now: f64) {
        let edit = self.edit();
        self.history.feed(now, &edit);
    }

    /// Makes the values as they are an undo step now (a discrete edit,
    /// such as a key set or removed, is a step of its own).
    pub fn checkpoint(&mut self) {
        let edit = self.edit();
        if self.history.last() != Some(&edit) {
            self.history.commit(edit);
        }
    }

    pub fn can_undo(&self) -> bool {
        self.history.can_undo(&self.edit())
    }
    pub fn can_redo(&self) -> bool {
        self.history.can_redo(&self.edit())
    }

    /// Goes back one step; false when there is none.
    pub fn undo(&mut self) -> bool {
        let edit = self.edit();
        let back = self.history.undo(&edit);
        self.restore(back)
    }

    /// Goes forward one undone step; false when there is none.
    pub fn redo(&mut self) -> bool {
        let edit = self.edit();
        let next = self.history.redo(&edit);
        self.restore(next)
    }

    fn restore(&mut self, edit: Option<Edit>) -> bool {
        match edit {
            Some(e) => {
                self.params = e.params;
                self.emitters = e.emitters;
                true
            }
            None => false,
        }
    }

    /// Forgets every undo step (a new simulation was opened).
    pub fn clear_history(&mut self) {
        self.history = History::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::builtin_preset;

    fn doc() -> Document {
        let mut d = Document::new(Dimension::Two, Vec::new());
        let preset = builtin_preset("fountain-2d").unwrap();
        d.apply(PresetRef::Builtin("fountain-2d".into()), Some(&preset));
        d
    }

    #[test]
    fn a_change_is_unsaved_until_saved_and_revert_brings_the_preset_back() {
        let mut d = doc();
        assert!(!d.is_dirty());
        let original = d.params.droplet_size;
        d.params.droplet_size = original + 0.5;
        assert!(d.is_dirty());
        d.revert();
        assert_eq!(d.params.droplet_size, original);
        assert!(!d.is_dirty());

        d.params.kappa_star = 2.25;
        let dir = tempfile::tempdir().unwrap();
        let path = d.save_to(&dir.path().join("mine")).unwrap();
        assert_eq!(path, dir.path().join("mine.toml"));
        assert!(!d.is_dirty());
        assert_eq!(d.preset_name(), "mine");
        assert_eq!(d.preset_ref(), &PresetRef::File(path.clone()));
        // The file holds every value.
        let loaded = PresetRef::File(path).load().unwrap().unwrap();
        let mut other = Document::new(Dimension::Two, Vec::new());
        other.apply(PresetRef::Defaults, Some(&loaded));
        assert_eq!(other.params, d.params);
    }

    #[test]
    fn a_slider_drag_is_one_undo_step() {
        let mut d = doc();
        let original = d.params.droplet_size;
        d.feed(0.0);
        assert!(!d.can_undo());
        // A drag through many values within a second, then a pause.
        for (k, t) in [0.1, 0.2, 0.3, 0.4].iter().enumerate() {
            d.params.droplet_size = original + 0.1 * (k + 1) as f32;
            d.feed(*t);
        }
        d.feed(1.0);
        d.feed(1.5);
        assert!(d.can_undo());
        assert!(d.undo());
        assert_eq!(d.params.droplet_size, original);
        assert!(!d.can_undo());
        assert!(d.can_redo());
        assert!(d.redo());
        assert!((d.params.droplet_size - (original + 0.4)).abs() < 1e-6);
        assert!(!d.can_redo());
    }

    #[test]
    fn undo_right_after_an_edit_goes_back_before_it() {
        let mut d = doc();
        d.feed(0.0);
        let original = d.params.droplet_size;
        d.params.droplet_size = original + 1.0;
        d.feed(0.1);
        // Not settled yet: undo still restores the state before the edit.
        assert!(d.undo());
        assert_eq!(d.params.droplet_size, original);
        assert!(d.redo());
        assert_eq!(d.params.droplet_size, original + 1.0);
    }

    #[test]
    fn a_preset_without_emitters_keeps_the_scenes() {
        let emitter: AirEmitter = serde_json::from_str(
            r#"{"center": [0.3, 0.1, 0], "radius": 0.05, "rate": 8, "air": 0.8, "start": 0}"#,
        )
        .unwrap();
        let mut d = Document::new(Dimension::Two, vec![emitter]);
        assert_eq!(d.emitters, vec![emitter]);
        let preset = builtin_preset("wave-2d").unwrap();
        assert!(preset.emitters.is_empty());
        d.apply(PresetRef::Builtin("wave-2d".into()), Some(&preset));
        assert_eq!(d.emitters, vec![emitter]);
        assert!(!d.is_dirty());
    }

    #[test]
    fn an_unknown_shipped_preset_is_an_error_not_the_defaults() {
        let error = PresetRef::Builtin("wave-2D".into())
            .load()
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("wave-2D") && error.contains("wave-2d"),
            "{error}"
        );
        assert!(PresetRef::Defaults.load().unwrap().is_none());
    }

    #[test]
    fn a_broken_preset_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("broken.toml");
        std::fs::write(&path, "[shape]\ndroplet_size = \"big\"\n").unwrap();
        let load = PresetLoad::start(PresetRef::File(path), || {});
        let error = load.wait().unwrap_err().to_string();
        assert!(error.contains("broken.toml"), "{error}");
    }
}
