//! The editor, headless: everything the desktop editor decides that is not
//! widget math. An [`Editor`] owns the simulation being opened (the
//! loader) and the one open (the [`Session`]), the [`Document`] being
//! edited, the presets, the opening policy, playback, the preview
//! scheduler and the framing, an export under way, the errors and the
//! notice. It is driven by [`Command`]s and polled: [`Editor::poll`] takes
//! what the background work finished and advances playback,
//! [`Editor::update`] asks for the render the viewport needs. Time is
//! always the caller's (seconds on any clock), so its tests drive it frame
//! by frame; the GUI (the `gui` layer) is widgets over it.

mod command;
mod compare;
mod config;
mod export;
mod keys;
mod opening;
mod playback;
mod presets;
mod preview;
mod reference;
mod source;
mod user_presets;
mod view;

use std::path::PathBuf;
use std::sync::mpsc::Receiver;

use glam::{Vec2, Vec3};

pub use command::Command;
pub use compare::Compare;
pub use config::{EditorConfig, Resume};
pub use keys::{KeyEdit, toggle_key};
pub use opening::{opening_preset, preset_argument};
pub use playback::{Playback, PlaybackCommand};
pub use preview::SETTLE_S;
pub use reference::{Reference, pick};
pub use source::{InputSource, LoadError, Loaded, Loader};
pub use user_presets::{presets_in, user_preset_dir, user_presets};
pub use view::{Orbit, PlaneView};

use super::{
    Detail, Document, ExportJob, Framing, GpuPreview, Overlay, PresetLoad, PresetRef,
    RenderRequest, RenderResult, Renderer, Session, Waker, Workers,
};
use crate::params::Params;
use crate::sequence::Dimension;
use preview::{Preview, RenderKey};
use view::Scene;

/// What [`Editor::poll`] found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Polled {
    /// A new simulation was opened (the last one's image is gone).
    pub opened: bool,
    /// A new image arrived ([`Editor::shown`]).
    pub rendered: bool,
    /// A new image of the comparison's B arrived ([`Compare::shown`]).
    pub compare_rendered: bool,
}

/// Seconds between updates while something moves on without input (a
/// load's or an export's progress, playback).
const TICK_S: f64 = 0.03;

pub struct Editor {
    waker: Waker,
    workers: Workers,
    cache_dir: PathBuf,
    loader: Option<Loader>,
    session: Option<Session>,
    /// The input open (or, until the first opens, the one asked for).
    source: InputSource,
    doc: Document,
    /// The preset the next simulation opens with (the last one, or the one asked for).
    wanted_preset: PresetRef,
    /// A preset file being read, and unsaved values to take after it.
    preset_load: Option<PresetLoad>,
    pending_values: Option<String>,
    /// The last run's unsaved values, for when its input opens again.
    remembered_values: Option<String>,
    /// The values are a just-opened simulation's defaults, its preset not
    /// yet taken: a preset that fails now leaves the defaults (and says so).
    fresh_doc: bool,
    /// Nothing remembered: the first simulation opened starts at its showcase frame.
    fresh_start: bool,
    user_presets: Vec<PathBuf>,
    user_presets_scan: Option<Receiver<Result<Vec<PathBuf>, String>>>,
    playback: Playback,
    last_time: Option<f64>,
    scene: Scene,
    pixels_per_point: f32,
    overlay: Overlay,
    preview: Preview,
    preview_scale: f32,
    renderer: Option<Renderer>,
    gpu: Option<GpuPreview>,
    gpu_adapter: Option<(String, bool)>,
    state_memory_mb: usize,
    errors: Vec<String>,
    /// The last word that is not an error (a cancelled load).
    notice: Option<String>,
    /// The export under way, and the last one's outcome.
    export: Option<ExportJob>,
    export_message: Option<String>,
    /// The reference picture beside the viewport, and one being read.
    reference: Option<reference::Reference>,
    reference_load: Option<Receiver<Result<reference::Reference, String>>>,
    /// A/B compare: the values the viewport compares with, and a preset
    /// being read for it.
    compare: Option<compare::Compare>,
    compare_load: Option<PresetLoad>,
}

impl Editor {
    /// Starts the editor: the input asked for (else the last run's, else
    /// the embedded scene) begins to open at once, with the preset asked
    /// for (else the last run's). A new input starts at its opening frame
    /// and without the last run's unsaved values.
    pub fn new(config: EditorConfig) -> Self {
        let fresh_start = config.resume.is_none();
        let mut resume = config.resume.unwrap_or_default();
        if let Some(input) = config.input {
            if input != resume.input {
                resume.values = None;
                resume.playback.frame = 0;
            }
            resume.input = input;
        }
        if let Some(p) = &config.preset {
            resume.preset = preset_argument(p);
            resume.values = None;
        }
        let workers = Workers::default();
        let loader = Loader::start(
            resume.input.clone(),
            config.waker.clone(),
            config.cache_dir.clone(),
            &workers,
        );
        let mut editor = Self {
            waker: config.waker,
            workers,
            cache_dir: config.cache_dir,
            loader: Some(loader),
            session: None,
            source: resume.input,
            doc: Document::new(Dimension::Two, Vec::new()),
            wanted_preset: resume.preset,
            preset_load: None,
            pending_values: None,
            remembered_values: resume.values,
            fresh_doc: false,
            fresh_start,
            user_presets: Vec::new(),
            user_presets_scan: None,
            playback: resume.playback,
            last_time: None,
            scene: Scene::default(),
            pixels_per_point: 1.0,
            overlay: config.overlay,
            preview: Preview::default(),
            preview_scale: config.preview_scale,
            renderer: config.renderer,
            gpu: config.gpu,
            gpu_adapter: config.gpu_adapter,
            state_memory_mb: config.state_memory_mb,
            errors: Vec::new(),
            notice: None,
            export: None,
            export_message: None,
            reference: None,
            reference_load: None,
            compare: None,
            compare_load: None,
        };
        editor.rescan_user_presets();
        editor
    }

    /// Takes what the background work finished (a simulation opened, a
    /// preset read, the user's presets listed, an export, an image
    /// rendered) and advances playback to `now` (seconds, on the caller's
    /// clock).
    pub fn poll(&mut self, now: f64) -> Polled {
        let opened = self.poll_loader();
        self.poll_preset();
        self.poll_user_presets();
        self.poll_reference();
        self.poll_export();
        self.poll_compare_preset();
        let rendered = match &self.session {
            Some(session) => self.preview.poll(session),
            None => false,
        };
        let compare_rendered = self.poll_compare();
        let dt = self.last_time.map_or(0.0, |t| now - t);
        self.last_time = Some(now);
        let (frames, ready) = (self.frames(), self.ready_frames());
        self.playback.advance(dt, frames, ready);
        Polled {
            opened,
            rendered,
            compare_rendered,
        }
    }

    /// After the commands of this moment: feeds the undo history and asks
    /// for the viewport's render when it changed (see
    /// [`SETTLE_S`]). Returns the seconds after which it wants to be
    /// updated again even without input (to ask for the full image, or
    /// while loading, exporting or playing).
    pub fn update(&mut self, now: f64) -> Option<f64> {
        self.doc.feed(now);
        let key = self.render_key();
        let compared = key.as_ref().and_then(|k| self.schedule_compare(now, k));
        let settle = match (key, &mut self.session) {
            (Some(key), Some(session)) => {
                self.preview
                    .schedule(now, key, session, self.playback.playing)
            }
            _ => None,
        };
        let settle = match (settle, compared) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let busy = (self.loader.is_some() || self.export.is_some() || self.playback.playing)
            .then_some(TICK_S);
        match (settle, busy) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// [`Editor::poll`] then [`Editor::update`], for tools and tests.
    pub fn step(&mut self, now: f64) -> (Polled, Option<f64>) {
        let polled = self.poll(now);
        (polled, self.update(now))
    }

    /// What the viewport's render is now: none before the viewport is laid
    /// out or while nothing frames it.
    fn render_key(&self) -> Option<RenderKey> {
        let size = self.scene.viewport?;
        let target = self.scene.preview_framing()?;
        let scale = self.preview_scale.clamp(0.1, 1.0) * self.pixels_per_point;
        let pixels = |points: f32| ((points * scale).round() as u32).clamp(16, 4096);
        Some(RenderKey {
            frame: self.playback.frame,
            params: self.doc.params.clone(),
            target,
            width: pixels(size.x),
            height: pixels(size.y),
            overlay: self.overlay,
            renderer: self.preview_renderer(),
        })
    }

    /// Stops every background job (a load, an export, which cleans up its
    /// output) and closes the session, then waits up to `timeout` for the
    /// threads of [`Editor::workers`] to end; true when none is left.
    pub fn shutdown(&mut self, timeout: std::time::Duration) -> bool {
        if let Some(l) = self.loader.take() {
            l.cancel();
        }
        self.cancel_export();
        self.compare = None;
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

    /// What to go on from at the next start.
    pub fn resume_point(&self) -> Resume {
        Resume {
            input: self.source.clone(),
            preset: self.wanted_preset.clone(),
            values: Some(self.doc.to_preset(self.doc.preset_name()).to_toml()),
            playback: self.playback.clone(),
        }
    }

    /// The session, once a simulation is open.
    pub fn session(&self) -> Option<&Session> {
        self.session.as_ref()
    }
    /// The document: values, preset, undo / redo.
    pub fn document(&self) -> &Document {
        &self.doc
    }
    pub fn params(&self) -> &Params {
        &self.doc.params
    }
    /// The live values, changed in place (tools and tests; they are not
    /// sent to the session: [`Command::SetValues`] does that).
    pub fn params_mut(&mut self) -> &mut Params {
        &mut self.doc.params
    }
    /// Frames in the open simulation (0 without one).
    pub fn frames(&self) -> usize {
        self.session.as_ref().map_or(0, |s| s.simulation().len())
    }
    /// Frames whose visual state is ready (0 without a simulation).
    pub fn ready_frames(&self) -> usize {
        self.session.as_ref().map_or(0, |s| s.ready_frames())
    }
    /// The input open (or, until one opens, the one asked for).
    pub fn source(&self) -> &InputSource {
        &self.source
    }
    /// The preset the next simulation opens with.
    pub fn wanted_preset(&self) -> &PresetRef {
        &self.wanted_preset
    }
    pub fn is_loading(&self) -> bool {
        self.loader.is_some()
    }
    /// The load under way, if any (what is opened, progress, its message).
    pub fn loader(&self) -> Option<&Loader> {
        self.loader.as_ref()
    }
    /// True while a preset file is being read.
    pub fn is_loading_preset(&self) -> bool {
        self.preset_load.is_some()
    }
    /// The user's preset files, by name.
    pub fn user_presets(&self) -> &[PathBuf] {
        &self.user_presets
    }
    pub fn playback(&self) -> &Playback {
        &self.playback
    }
    pub fn current_frame(&self) -> usize {
        self.playback.frame
    }
    /// The 2D view, once fitted.
    pub fn view(&self) -> Option<PlaneView> {
        self.scene.view
    }
    /// The 2D box of the scene's particles.
    pub fn scene_bounds(&self) -> Option<(Vec2, Vec2)> {
        self.scene.plane_bounds()
    }
    /// 3D: the box the camera frames.
    pub fn space_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.scene.space_bounds()
    }
    /// Where a new air emitter starts.
    pub fn emitter_hint(&self) -> Vec3 {
        self.scene.emitter_hint()
    }
    /// An export's framing at `width` × `height` pixels: the viewport's
    /// (2D, widened to the export's aspect) or the 3D camera's.
    pub fn export_framing(&self, width: u32, height: u32) -> Option<Framing> {
        self.scene.export_framing(width, height)
    }
    pub fn overlay(&self) -> Overlay {
        self.overlay
    }
    pub fn preview_scale(&self) -> f32 {
        self.preview_scale
    }
    /// The preview renderer picked (`None`: automatic).
    pub fn renderer_choice(&self) -> Option<Renderer> {
        self.renderer
    }
    /// The preview renderer in use (2D and 3D): the user's pick, else the
    /// GPU on a hardware adapter; the CPU whenever there is no GPU preview.
    pub fn preview_renderer(&self) -> Renderer {
        let usable = self.gpu.is_some() && self.gpu_failure().is_none();
        match self.renderer {
            _ if !usable => Renderer::Cpu,
            Some(choice) => choice,
            None if self.gpu_adapter.as_ref().is_some_and(|(_, hw)| *hw) => Renderer::Gpu,
            None => Renderer::Cpu,
        }
    }
    /// Whether a GPU preview was given, and why it cannot render.
    pub fn has_gpu(&self) -> bool {
        self.gpu.is_some()
    }
    pub fn gpu_failure(&self) -> Option<String> {
        self.gpu.as_ref().and_then(|g| g.failure())
    }
    /// The GPU's adapter name, and whether it is hardware.
    pub fn gpu_adapter(&self) -> Option<&(String, bool)> {
        self.gpu_adapter.as_ref()
    }
    pub fn state_memory_mb(&self) -> usize {
        self.state_memory_mb
    }
    /// The newest image that arrived.
    pub fn shown(&self) -> Option<&RenderResult> {
        self.preview.shown.as_ref()
    }
    /// The latest render asked for (with its id).
    pub fn requested(&self) -> Option<&RenderRequest> {
        self.preview.requested.as_ref()
    }
    /// True when the image shown answers the latest request in full
    /// detail and shows the frame asked for (nothing is being rendered or
    /// waited for).
    pub fn render_settled(&self) -> bool {
        self.preview.settled()
    }
    /// The detail of the image shown: coarse while the input is active.
    pub fn shown_detail(&self) -> Option<Detail> {
        self.shown().map(|s| s.detail)
    }
    pub fn errors(&self) -> &[String] {
        &self.errors
    }
    /// The last word that is not an error (e.g. a cancelled load).
    pub fn notice(&self) -> Option<&str> {
        self.notice.as_deref()
    }
    /// Every background thread the editor started, while it runs.
    pub fn workers(&self) -> &Workers {
        &self.workers
    }
    /// What wakes the caller.
    pub fn waker(&self) -> &Waker {
        &self.waker
    }
    /// The export under way (its progress), if any.
    pub fn export_job(&self) -> Option<&ExportJob> {
        self.export.as_ref()
    }
    pub fn is_exporting(&self) -> bool {
        self.export.is_some()
    }
    /// The last export's outcome: what it wrote, or why it stopped.
    pub fn export_outcome(&self) -> Option<&str> {
        self.export_message.as_deref()
    }
}

/// Dropping the editor cancels its load and export; their threads end on
/// their own at their next check.
impl Drop for Editor {
    fn drop(&mut self) {
        if let Some(l) = self.loader.take() {
            l.cancel();
        }
        self.cancel_export();
    }
}
