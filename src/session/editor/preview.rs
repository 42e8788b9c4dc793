//! The preview scheduler: which render the viewport asks for, and when.
//! The preview is progressive (DESIGN section 1: a changed parameter
//! re-runs only the stages after it, and the viewport keeps showing the
//! last good frame meanwhile): coarse images (a quarter of the resolution)
//! while the input is active, the full image once it has rested for
//! [`SETTLE_S`]. Time is the caller's: nothing here reads a clock.

use crate::params::Params;
use crate::session::{Detail, Framing, Overlay, RenderRequest, RenderResult, Renderer, Session};

/// Seconds without input after which the full image is asked for.
pub const SETTLE_S: f64 = 0.18;

/// The key of a render: a new one is requested when it changes (coarse
/// while the input is active, then full: see [`Preview::schedule`]).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RenderKey {
    pub frame: usize,
    pub params: Params,
    pub target: Framing,
    pub width: u32,
    pub height: u32,
    pub overlay: Overlay,
    pub renderer: Renderer,
}

/// The scheduler's memory of what it asked for and what is shown.
#[derive(Debug, Default)]
pub(super) struct Preview {
    pub last_key: Option<RenderKey>,
    /// The detail [`Preview::last_key`] was last asked for at.
    pub last_detail: Detail,
    /// When the input last changed the render (a drag, a new value): the
    /// full image is asked for once it has rested for [`SETTLE_S`].
    pub input_at: Option<f64>,
    /// The id of the latest request, and the request itself.
    pub last_request: u64,
    pub requested: Option<RenderRequest>,
    pub last_ready_when_sent: usize,
    /// The newest image that arrived.
    pub shown: Option<RenderResult>,
    /// A drag (of a widget or the viewport) or a pointer held down.
    pub dragging: bool,
}

impl Preview {
    /// A new simulation: nothing of the last one is shown or asked for.
    pub fn forget(&mut self) {
        self.shown = None;
        self.last_key = None;
    }

    /// Takes the newest finished render; true when one arrived.
    pub fn poll(&mut self, session: &Session) -> bool {
        match session.poll_render() {
            Some(result) => {
                self.shown = Some(result);
                true
            }
            None => false,
        }
    }

    /// True when the image shown answers the latest request in full detail
    /// and shows the frame asked for.
    pub fn settled(&self) -> bool {
        self.shown.as_ref().is_some_and(|s| {
            s.request_id == self.last_request
                && s.shown_frame == s.requested_frame
                && s.detail == Detail::Full
        })
    }

    /// Asks `session` for the image of `key` when it changed: coarse while
    /// the input is active (a drag, or the render's values changed within
    /// [`SETTLE_S`]), then the full image of the same key once it rested.
    /// The full image already asked for is not asked for again; playback
    /// (`playing`) asks for the next frame once the last one is shown.
    /// Returns the seconds after which it wants to be called again
    /// without new input (to ask for the full image).
    pub fn schedule(
        &mut self,
        now: f64,
        key: RenderKey,
        session: &mut Session,
        playing: bool,
    ) -> Option<f64> {
        // Input: a drag, or a change of anything but the frame (playback
        // alone shows full images).
        let edited = self.last_key.as_ref().is_some_and(|k| {
            RenderKey {
                frame: key.frame,
                ..k.clone()
            } != key
        });
        if self.dragging || edited {
            self.input_at = Some(now);
        }
        let resting_for = self.input_at.map_or(f64::INFINITY, |t| now - t);
        let detail = if resting_for < SETTLE_S {
            Detail::Coarse
        } else {
            Detail::Full
        };
        let ready = session.ready_frames();
        // A frame shown in place of one still being computed is asked for
        // again once more of the state is ready.
        let stale = self.shown.as_ref().is_some_and(|s| {
            s.shown_frame != s.requested_frame || s.generation != session.generation()
        });
        let fresh_frames = ready != self.last_ready_when_sent;
        let refine = detail == Detail::Full && self.last_detail == Detail::Coarse;
        // Playback asks for its next frame once the last one is shown (a
        // newer request would stop a render that takes longer than a frame,
        // and none would ever be shown).
        // (A request the worker drops for want of ready frames is sent
        // again when more are ready.)
        let waiting = self
            .shown
            .as_ref()
            .is_some_and(|s| s.request_id != self.last_request);
        let paced = playing && !edited && !self.dragging && waiting && !fresh_frames;
        if paced {
            return None;
        }
        if self.last_key.as_ref() != Some(&key)
            || refine
            || (stale && fresh_frames)
            || (self.shown.is_none() && fresh_frames)
        {
            let request = RenderRequest {
                id: 0,
                frame: key.frame,
                params: key.params.clone(),
                target: key.target,
                width: key.width,
                height: key.height,
                detail,
                overlay: key.overlay,
                renderer: key.renderer,
            };
            self.last_request = session.request_render(request.clone());
            self.requested = Some(RenderRequest {
                id: self.last_request,
                ..request
            });
            self.last_key = Some(key);
            self.last_detail = detail;
            self.last_ready_when_sent = ready;
        }
        // Called again to ask for the full image once the input rests.
        (self.last_detail == Detail::Coarse).then(|| (SETTLE_S - resting_for).max(0.0) + 0.01)
    }
}
