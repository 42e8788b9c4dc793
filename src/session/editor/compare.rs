//! A/B compare: the viewport split between the current values (A, left of
//! the divider) and a second set (B, right of it) — a snapshot of the
//! values as they were, or a preset — on the same frame, view and camera,
//! both live while scrubbing. B has a session of its own on the same
//! simulation (its own visual state, so its state parameters may differ)
//! and its own preview scheduler; it is drawn by the CPU renderer.

use super::Editor;
use super::preview::{Preview, RenderKey};
use crate::params::{AirEmitter, Params};
use crate::session::{PresetLoad, PresetRef, RenderResult, Renderer, Session};

/// The parameters B takes from A: the 3D camera (the same view of both).
const SHARED_WITH_A: [&str; 5] = [
    "camera_yaw",
    "camera_pitch",
    "camera_distance",
    "camera_fov",
    "camera_target",
];

/// What the viewport compares the current values with.
pub struct Compare {
    label: String,
    params: Params,
    emitters: Vec<AirEmitter>,
    session: Option<Session>,
    preview: Preview,
    /// Where the divider is, as a share of the viewport's width from its
    /// left edge: A left of it, B right of it.
    split: f32,
}

impl Compare {
    /// What B is ("snapshot", or the preset's name).
    pub fn label(&self) -> &str {
        &self.label
    }
    /// B's values.
    pub fn params(&self) -> &Params {
        &self.params
    }
    pub fn split(&self) -> f32 {
        self.split
    }
    /// B's newest image.
    pub fn shown(&self) -> Option<&RenderResult> {
        self.preview.shown.as_ref()
    }
    /// B's session (its visual state), once a simulation is open.
    pub fn session(&self) -> Option<&Session> {
        self.session.as_ref()
    }
    /// True when B's image answers its latest request in full.
    pub fn settled(&self) -> bool {
        self.preview.settled()
    }
}

impl Editor {
    /// The comparison under way, if any.
    pub fn compare(&self) -> Option<&Compare> {
        self.compare.as_ref()
    }

    /// Compares with a snapshot of the values as they are now.
    pub(super) fn compare_with_snapshot(&mut self) {
        let (params, emitters) = (self.doc.params.clone(), self.doc.emitters.clone());
        self.start_compare("snapshot".into(), params, emitters);
    }

    /// Compares with a preset (a file is read in the background).
    pub(super) fn compare_with_preset(&mut self, reference: PresetRef) {
        if reference.is_at_hand() {
            match reference.load() {
                Ok(preset) => self.take_compare_preset(&reference, preset),
                Err(e) => self.errors.push(format!("could not compare: {e}")),
            }
        } else {
            let wake = self.waker.clone();
            self.compare_load = Some(PresetLoad::start_in(
                reference,
                move || wake(),
                &self.workers,
            ));
        }
    }

    /// A preset read for B has arrived.
    pub(super) fn poll_compare_preset(&mut self) {
        let Some(load) = &self.compare_load else {
            return;
        };
        let Some(result) = load.poll() else { return };
        let reference = load.reference.clone();
        self.compare_load = None;
        match result {
            Ok(preset) => self.take_compare_preset(&reference, preset),
            Err(e) => self.errors.push(format!("could not compare: {e}")),
        }
    }

    fn take_compare_preset(
        &mut self,
        reference: &PresetRef,
        preset: Option<crate::params::Preset>,
    ) {
        let label = match (&preset, reference) {
            (Some(p), _) if !p.name.is_empty() => p.name.clone(),
            (_, PresetRef::Defaults) | (None, _) => "defaults".into(),
            (Some(_), PresetRef::Builtin(name)) => name.clone(),
            (Some(_), PresetRef::File(path)) => path.display().to_string(),
        };
        let (params, emitters) = self.doc.values_of(preset.as_ref());
        self.start_compare(label, params, emitters);
    }

    fn start_compare(&mut self, label: String, params: Params, emitters: Vec<AirEmitter>) {
        let split = self.compare.as_ref().map_or(0.5, |c| c.split);
        let session = self.compare_session(&params, &emitters);
        self.compare = Some(Compare {
            label,
            params,
            emitters,
            session,
            preview: Preview::default(),
            split,
        });
    }

    /// B's session on the open simulation (none while nothing is open).
    fn compare_session(&self, params: &Params, emitters: &[AirEmitter]) -> Option<Session> {
        let sim = self.session.as_ref()?.simulation().clone();
        let session = Session::with_workers(
            sim,
            params,
            emitters,
            None,
            self.state_memory_mb.max(1) << 20,
            &self.workers,
        );
        let wake = self.waker.clone();
        session.set_waker(move || wake());
        Some(session)
    }

    /// A new simulation opened: B follows it (its values on the new one).
    pub(super) fn reopen_compare(&mut self) {
        let Some(c) = self.compare.take() else { return };
        let session = self.compare_session(&c.params, &c.emitters);
        self.compare = Some(Compare {
            session,
            preview: Preview::default(),
            ..c
        });
    }

    pub(super) fn stop_compare(&mut self) {
        if let Some(c) = self.compare.take()
            && let Some(session) = c.session
        {
            // Its workers stop off the caller's thread.
            let _ = self.workers.spawn("kanagawa-close", move || drop(session));
        }
        self.compare_load = None;
    }

    /// Swaps A and B: the document takes B's values (undoable), B the
    /// values A had.
    pub(super) fn swap_compare(&mut self) {
        let Some(c) = &mut self.compare else { return };
        self.doc.checkpoint();
        std::mem::swap(&mut self.doc.params, &mut c.params);
        std::mem::swap(&mut self.doc.emitters, &mut c.emitters);
        if let Some(s) = &c.session {
            s.set_params(&c.params, &c.emitters);
        }
        self.doc.checkpoint();
        self.push_params();
    }

    pub(super) fn set_compare_split(&mut self, split: f32) {
        if let Some(c) = &mut self.compare {
            c.split = split.clamp(0.0, 1.0);
        }
    }

    /// Takes B's newest image; true when one arrived.
    pub(super) fn poll_compare(&mut self) -> bool {
        match &mut self.compare {
            Some(Compare {
                session: Some(session),
                preview,
                ..
            }) => preview.poll(session),
            _ => false,
        }
    }

    /// Asks B's session for the image of A's render key with B's values
    /// (and A's camera); the seconds after which it wants to be called
    /// again, as [`Preview::schedule`].
    pub(super) fn schedule_compare(&mut self, now: f64, key: &RenderKey) -> Option<f64> {
        let dragging = self.preview.dragging;
        let playing = self.playback.playing;
        let number = self.current_frame_number();
        let a = key.params.at_frame(number);
        let c = self.compare.as_mut()?;
        let session = c.session.as_mut()?;
        // B's values with their keys (resolved at the frame the worker
        // shows), the camera A's at this frame.
        let mut params = c.params.clone();
        for k in SHARED_WITH_A {
            params.keys.clear_track(k);
            if let Some(v) = a.get(k) {
                let _ = params.set(k, v);
            }
        }
        let key = RenderKey {
            params,
            renderer: Renderer::Cpu,
            ..key.clone()
        };
        c.preview.dragging = dragging;
        c.preview.schedule(now, key, session, playing)
    }
}
