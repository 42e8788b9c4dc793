//! The editor application: panels, shortcuts, and the flow of requests
//! between the UI and the background session.

use std::path::PathBuf;

use glam::Vec2 as WVec2;
use serde::{Deserialize, Serialize};

use super::dialogs::Dialogs;
use super::export_ui::ExportDialog;
use super::presets::scan_user_presets;
use super::source::{InputSource, Loader};
use super::timeline::Playback;
use super::viewport::PlaneView;
use crate::params::{AirEmitter, Params};
use crate::scenes;
use crate::sequence::Dimension;
use crate::session::{
    Detail, Document, Framing, GpuPreview, Overlay, PresetLoad, PresetRef, RenderResult, Renderer,
    Session, Workers,
};
use crate::util::RgbaImage;

/// What the editor remembers between runs (eframe persistence).
#[derive(Serialize, Deserialize)]
#[serde(default)]
pub(super) struct SavedState {
    pub(super) input: InputSource,
    pub(super) preset: PresetRef,
    /// The current values as preset TOML, so unsaved tweaks survive a restart.
    pub(super) values: Option<String>,
    pub(super) playback: Playback,
    pub(super) overlay: (bool, bool, bool),
    /// Preview resolution relative to the screen's.
    pub(super) preview_scale: f32,
    pub(super) show_plot: bool,
    pub(super) export: ExportDialog,
    /// The preview renderer the user picked; `None`: the GPU on a
    /// hardware adapter, the CPU on a software one (lavapipe).
    pub(super) renderer: Option<Renderer>,
    /// The memory budget of the visual state, in MiB (taken when a
    /// simulation is opened, and by exports).
    pub(super) state_memory_mb: usize,
}

impl Default for SavedState {
    fn default() -> Self {
        Self {
            input: InputSource::Default,
            preset: PresetRef::Builtin(scenes::DEFAULT_PRESET.into()),
            values: None,
            playback: Playback::default(),
            overlay: (false, false, false),
            preview_scale: 1.0,
            show_plot: true,
            export: ExportDialog::default(),
            renderer: None,
            state_memory_mb: crate::state::DEFAULT_STATE_BUDGET >> 20,
        }
    }
}

/// How the editor starts.
#[derive(Debug, Clone, Default)]
pub struct EditorOptions {
    /// The simulation to open (default: the last one, else the embedded scene).
    pub input: Option<InputSource>,
    /// A preset name or file (default: the last one).
    pub preset: Option<String>,
    /// Start fresh, ignoring what was saved (tests).
    pub ignore_saved: bool,
    /// Where built-in scenes are simulated to (default:
    /// [`crate::scenes::run::default_cache_dir`]).
    pub simulation_cache: Option<PathBuf>,
}

/// The key of a render: a new one is requested when it changes (coarse
/// while the input is active, then full: see [`EditorApp::request_render`]).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RenderKey {
    pub(super) frame: usize,
    pub(super) params: Params,
    pub(super) target: Framing,
    pub(super) width: u32,
    pub(super) height: u32,
    pub(super) overlay: Overlay,
    pub(super) renderer: Renderer,
}

/// Seconds without input after which the full image is asked for.
pub(super) const SETTLE_S: f64 = 0.18;

pub struct EditorApp {
    pub(super) saved: SavedState,
    pub(super) loader: Option<Loader>,
    pub(super) session: Option<Session>,
    pub(super) source: InputSource,
    pub(super) ctx: egui::Context,
    /// The values being edited, their preset, undo / redo (headless).
    pub(super) doc: Document,
    /// The preset the next simulation opens with (the last one, or the one asked for).
    pub(super) wanted_preset: PresetRef,
    /// A preset file being read, and unsaved values of the last run to take after it.
    pub(super) preset_load: Option<PresetLoad>,
    pub(super) pending_values: Option<String>,
    /// The user's preset files, listed in the background.
    pub(super) user_presets: Vec<PathBuf>,
    pub(super) user_presets_scan: Option<std::sync::mpsc::Receiver<Result<Vec<PathBuf>, String>>>,
    pub(super) playback: Playback,
    pub(super) view: Option<PlaneView>,
    pub(super) scene_bounds: Option<(WVec2, WVec2)>,
    /// The view as the editor last fitted it to the scene, and the
    /// viewport size it was fitted to: while the view is unchanged, a new
    /// size fits it again.
    pub(super) fitted_view: Option<(PlaneView, egui::Vec2)>,
    /// 3D: the box the camera frames (all frames' particles).
    pub(super) space_bounds: Option<(glam::Vec3, glam::Vec3)>,
    pub(super) overlay: Overlay,
    pub(super) texture: Option<egui::TextureHandle>,
    /// The GPU's last image, registered with egui's wgpu renderer as it is
    /// on the device (no read-back), and the texture it names.
    pub(super) native: Option<(egui::TextureId, crate::pipeline::DeviceImage)>,
    /// eframe's wgpu state (device, egui's renderer), for native textures.
    pub(super) wgpu_state: Option<eframe::egui_wgpu::RenderState>,
    pub(super) shown: Option<RenderResult>,
    /// `KANAGAWA_EDITOR_LOG`: a line of activity a second.
    pub(super) activity_log: Option<super::activity_log::ActivityLog>,
    pub(super) last_key: Option<RenderKey>,
    /// The detail [`EditorApp::last_key`] was last asked for at.
    pub(super) last_detail: Detail,
    /// When the input last changed the render (a drag, a new value): the
    /// full image is asked for once it has rested for [`SETTLE_S`].
    pub(super) input_at: Option<f64>,
    pub(super) last_request: u64,
    pub(super) last_ready_when_sent: usize,
    pub(super) dialogs: Dialogs,
    pub(super) errors: Vec<String>,
    /// The status bar's last word that is not an error (a cancelled load).
    pub(super) notice: Option<String>,
    /// The values are a just-opened simulation's defaults, its preset not
    /// yet taken: a preset that fails now leaves the defaults (and says so).
    pub(super) fresh_doc: bool,
    /// Every background thread the editor started, while it runs.
    pub(super) workers: Workers,
    /// Where built-in scenes are simulated to.
    pub(super) cache_dir: PathBuf,
    pub(super) filter: String,
    pub(super) scene_choice: (String, usize),
    pub(super) last_time: Option<f64>,
    pub(super) viewport_size: egui::Vec2,
    /// Where the viewport was laid out last (for tools and tests).
    pub(super) viewport_rect: Option<egui::Rect>,
    /// The GPU 2D renderer on eframe's device, and that adapter's name and kind.
    pub(super) gpu: Option<GpuPreview>,
    pub(super) gpu_adapter: Option<(String, bool)>,
    /// The image on screen, for tools and tests.
    pub displayed: Option<RgbaImage>,
    /// Renders that reached the screen.
    pub displayed_count: u64,
    /// No saved state: the first simulation opened starts at its showcase frame.
    pub(super) fresh_start: bool,
}

impl EditorApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: EditorOptions) -> Self {
        let stored: Option<SavedState> = if options.ignore_saved {
            None
        } else {
            cc.storage
                .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
        };
        // Nothing remembered: the first simulation opens at its showcase frame.
        let fresh_start = stored.is_none();
        let saved = stored.unwrap_or_default();
        let mut saved = saved;
        if let Some(input) = options.input.clone() {
            if input != saved.input {
                saved.values = None;
                saved.playback.frame = 0;
            }
            saved.input = input;
        }
        if let Some(p) = &options.preset {
            saved.preset = if std::path::Path::new(p).is_file() {
                PresetRef::File(p.into())
            } else {
                PresetRef::Builtin(p.clone())
            };
            saved.values = None;
        }
        let workers = Workers::default();
        let cache_dir = options
            .simulation_cache
            .clone()
            .unwrap_or_else(scenes::run::default_cache_dir);
        let loader = Some(Loader::start(
            saved.input.clone(),
            &cc.egui_ctx,
            cache_dir.clone(),
            &workers,
        ));
        let (gpu, gpu_adapter) = match &cc.wgpu_render_state {
            Some(rs) => {
                let info = rs.adapter.get_info();
                (
                    Some(GpuPreview::new(rs.device.clone(), rs.queue.clone())),
                    Some((info.name, info.device_type != eframe::wgpu::DeviceType::Cpu)),
                )
            }
            None => (None, None),
        };
        let overlay = Overlay {
            particles: saved.overlay.0,
            skeletons: saved.overlay.1,
            streak: saved.overlay.2,
        };
        Self {
            source: saved.input.clone(),
            ctx: cc.egui_ctx.clone(),
            loader,
            session: None,
            doc: Document::new(Dimension::Two, Vec::new()),
            wanted_preset: saved.preset.clone(),
            preset_load: None,
            pending_values: None,
            user_presets: Vec::new(),
            user_presets_scan: Some(scan_user_presets(&cc.egui_ctx, &workers)),
            playback: saved.playback.clone(),
            view: None,
            scene_bounds: None,
            fitted_view: None,
            space_bounds: None,
            overlay,
            texture: None,
            native: None,
            wgpu_state: cc.wgpu_render_state.clone(),
            shown: None,
            activity_log: super::activity_log::ActivityLog::from_env(),
            last_key: None,
            last_detail: Detail::Full,
            input_at: None,
            last_request: 0,
            last_ready_when_sent: 0,
            dialogs: Dialogs::default(),
            errors: Vec::new(),
            notice: None,
            fresh_doc: false,
            workers,
            cache_dir,
            filter: String::new(),
            scene_choice: (scenes::DEFAULT_SCENE.into(), scenes::DEFAULT_PARTICLES),
            last_time: None,
            viewport_size: egui::Vec2::new(800.0, 600.0),
            viewport_rect: None,
            gpu,
            gpu_adapter,
            displayed: None,
            displayed_count: 0,
            fresh_start,
            saved,
        }
    }

    /// The session, once a simulation is open.
    pub fn session(&self) -> Option<&Session> {
        self.session.as_ref()
    }
    pub fn params(&self) -> &Params {
        &self.doc.params
    }
    pub fn params_mut(&mut self) -> &mut Params {
        &mut self.doc.params
    }
    /// The document: values, preset, undo / redo.
    pub fn document(&self) -> &Document {
        &self.doc
    }
    /// True while a preset file is being read.
    pub fn is_loading_preset(&self) -> bool {
        self.preset_load.is_some()
    }
    pub fn current_frame(&self) -> usize {
        self.playback.frame
    }
    /// True when the image on screen answers the latest request in full
    /// detail and shows the frame asked for (nothing is being rendered or
    /// waited for).
    pub fn render_settled(&self) -> bool {
        self.shown.as_ref().is_some_and(|s| {
            s.request_id == self.last_request
                && s.shown_frame == s.requested_frame
                && s.detail == Detail::Full
        })
    }
    /// The viewport's rectangle on screen, once laid out.
    pub fn viewport_rect(&self) -> Option<egui::Rect> {
        self.viewport_rect
    }
    /// The detail of the displayed image: coarse while the input is active.
    pub fn displayed_detail(&self) -> Option<Detail> {
        self.shown.as_ref().map(|s| s.detail)
    }
    /// Whether the viewport draws the GPU's image where it was rendered,
    /// on the device (a native texture, nothing read back).
    pub fn shows_device_image(&self) -> bool {
        self.native.is_some() && self.shown.as_ref().is_some_and(|s| s.on_device.is_some())
    }
    /// The image on screen, for tools and tests: the uploaded pixels, or
    /// the GPU's image read back from the device (the only read-back of a
    /// device image; the viewport never needs one). Colours of a
    /// device image are premultiplied by alpha.
    pub fn displayed_image(&self) -> Option<RgbaImage> {
        #[cfg(feature = "gpu")]
        if let (true, Some((_, image)), Some(state)) =
            (self.shows_device_image(), &self.native, &self.wgpu_state)
        {
            return crate::render::gpu::read_texture(&state.device, &state.queue, &image.texture)
                .ok();
        }
        self.displayed.clone()
    }
    /// The renderer that drew the displayed image.
    pub fn displayed_renderer(&self) -> Option<Renderer> {
        self.shown.as_ref().map(|s| s.renderer)
    }
    /// The frame the displayed image shows.
    pub fn displayed_frame(&self) -> Option<usize> {
        self.shown.as_ref().map(|s| s.shown_frame)
    }
    pub fn is_loading(&self) -> bool {
        self.loader.is_some()
    }
    pub fn errors(&self) -> &[String] {
        &self.errors
    }
    /// The status bar's last message that is not an error (e.g. a cancelled load).
    pub fn notice(&self) -> Option<&str> {
        self.notice.as_deref()
    }
    /// The names of the editor's background threads still running: the
    /// open simulation's `kanagawa-state` and `kanagawa-render`, and any
    /// load (`kanagawa-load`), export, preset read or closing session.
    pub fn live_workers(&self) -> Vec<&'static str> {
        self.workers.live()
    }
    /// A built-in scene being simulated: frames done and in all (0 / 0
    /// while files are read); `None` when nothing is being opened.
    pub fn loading_progress(&self) -> Option<(usize, usize)> {
        self.loader.as_ref().map(|l| l.progress())
    }
    /// The source being opened, while a load runs.
    pub fn loading(&self) -> Option<&str> {
        self.loader.as_ref().map(|l| l.describe())
    }
    pub fn is_dirty(&self) -> bool {
        self.doc.is_dirty()
    }
    pub fn preset_name(&self) -> &str {
        self.doc.preset_name()
    }
    pub fn emitters(&self) -> &[AirEmitter] {
        &self.doc.emitters
    }
    /// Opens the export dialog with a target, range and size (as the user would fill it in).
    pub fn open_export(&mut self, path: &std::path::Path, frames: (i64, i64), size: (u32, u32)) {
        if let Some(s) = &self.session {
            let info = s.simulation().info();
            self.saved.export.show_for(&info.frame_numbers, info.fps);
        }
        self.saved.export.path = path.display().to_string();
        (self.saved.export.first, self.saved.export.last) = frames;
        (self.saved.export.width, self.saved.export.height) = size;
    }
    /// The running export's progress (0 to 1; the visual state, then each frame).
    pub fn export_progress(&self) -> Option<f32> {
        self.saved.export.job.as_ref().map(|j| j.progress())
    }
    /// True while an export runs; its last message otherwise.
    pub fn export_status(&self) -> (bool, Option<String>) {
        (
            self.saved.export.is_running(),
            self.saved.export.message.clone(),
        )
    }
}

/// Dropping the editor (a test's harness, a closed window) cancels its
/// load and export; their threads end on their own at their next check.
impl Drop for EditorApp {
    fn drop(&mut self) {
        self.cancel_jobs();
    }
}
