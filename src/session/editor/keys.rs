//! Keyframes in the editor (params::keys): keying a parameter at the
//! current frame, removing, moving and retiming keys. Keys live in the
//! document's values, so undo and redo, presets and exports carry them.
//! A control of a keyed parameter shows its value at the current frame and
//! sets a key there ([`Params::set_at`]).

use super::Editor;
use crate::params::{Interpolation, ParamValue, Params};

/// A change to the keys.
#[derive(Debug, Clone, PartialEq)]
pub enum KeyEdit {
    /// Keys the parameter at the current frame with its value there, or
    /// removes its key there (the last key gone, the parameter keeps the
    /// value it had at that frame).
    Toggle(&'static str),
    /// Keys `value` at frame `frame` (a frame number).
    Set {
        key: &'static str,
        frame: i64,
        value: ParamValue,
    },
    /// Moves the key at frame `from` to frame `to` (kept within the
    /// sequence's frames; a key already there is replaced).
    Move {
        key: &'static str,
        from: i64,
        to: i64,
    },
    /// How the parameter's value goes from key to key.
    Interpolation {
        key: &'static str,
        interpolation: Interpolation,
    },
    /// Removes every key of the parameter; it keeps its value at the
    /// current frame.
    Clear(&'static str),
}

/// Toggles the key of `key` at frame `number` in `params` (see
/// [`KeyEdit::Toggle`]).
pub fn toggle_key(params: &mut Params, key: &str, number: i64) {
    let Some(value) = params.value_at(key, number) else {
        return;
    };
    if params.keys.has_key(key, number) {
        params.keys.remove(key, number);
        if !params.keys.is_keyed(key) {
            let _ = params.set(key, value);
        }
    } else {
        let _ = params.keys.set(key, number, value);
    }
}

impl Editor {
    /// The frame numbers of the open simulation (empty without one).
    pub fn frame_numbers(&self) -> &[i64] {
        self.session
            .as_ref()
            .map_or(&[], |s| &s.simulation().info().frame_numbers)
    }

    /// The number of the current frame (what keys go by).
    pub fn current_frame_number(&self) -> i64 {
        let frame = self.playback.frame;
        self.frame_numbers()
            .get(frame)
            .copied()
            .unwrap_or(frame as i64)
    }

    /// `number` kept within the sequence's frame numbers.
    fn within_frames(&self, number: i64) -> i64 {
        match (self.frame_numbers().first(), self.frame_numbers().last()) {
            (Some(&a), Some(&b)) => number.clamp(a, b),
            _ => number,
        }
    }

    pub(super) fn edit_key(&mut self, edit: KeyEdit) {
        let now = self.current_frame_number();
        // A key set, removed or retimed is an undo step of its own; a key
        // dragged along the frames is one step once it rests, as a slider.
        let discrete = !matches!(edit, KeyEdit::Move { .. });
        if discrete {
            self.doc.checkpoint();
        }
        match edit {
            KeyEdit::Toggle(key) => toggle_key(&mut self.doc.params, key, now),
            KeyEdit::Set { key, frame, value } => {
                if let Err(e) = self.doc.params.keys.set(key, frame, value) {
                    self.errors.push(e.to_string());
                    return;
                }
            }
            KeyEdit::Move { key, from, to } => {
                let to = self.within_frames(to);
                if from == to || !self.doc.params.keys.move_key(key, from, to) {
                    return;
                }
            }
            KeyEdit::Interpolation { key, interpolation } => {
                if !self.doc.params.keys.set_interpolation(key, interpolation) {
                    return;
                }
            }
            KeyEdit::Clear(key) => {
                let Some(value) = self.doc.params.value_at(key, now) else {
                    return;
                };
                if self.doc.params.keys.clear_track(key).is_none() {
                    return;
                }
                let _ = self.doc.params.set(key, value);
            }
        }
        if discrete {
            self.doc.checkpoint();
        }
        self.push_params();
    }

    /// Changes the values shown at the current frame with `change`: a
    /// keyed parameter it changes gets a key here, any other its value
    /// (what the orbit, the palette and the eyedropper change).
    pub(super) fn change_shown(&mut self, change: impl FnOnce(&mut Params)) {
        let now = self.current_frame_number();
        let shown = self.doc.params.at_frame(now);
        let mut changed = shown.clone();
        change(&mut changed);
        for spec in crate::params::PARAMS {
            let (before, after) = (shown.get(spec.key), changed.get(spec.key));
            if before != after
                && let Some(value) = after
            {
                let _ = self.doc.params.set_at(spec.key, now, value);
            }
        }
    }
}
