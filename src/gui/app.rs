//! The editor application: the widgets' state over the headless
//! [`Editor`] (which holds the policy), the commands the widgets queue for
//! it, and what only a window has (textures, dialogs, the viewport's rect).

use std::path::PathBuf;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::dialogs::Dialogs;
use super::export_ui::ExportDialog;
use crate::params::{AirEmitter, Params};
use crate::scenes;
use crate::session::editor::Resume;
use crate::session::{
    Command, Detail, Document, Editor, EditorConfig, GpuPreview, InputSource, Overlay, Playback,
    PresetRef, Renderer, Session,
};
use crate::util::RgbaImage;

/// What the editor remembers between runs (eframe persistence). The
/// editor's own part (input, preset, values, playback and the preview's
/// settings) is copied from the [`Editor`] when it is saved.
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
        let resume = Resume::default();
        Self {
            input: resume.input,
            preset: resume.preset,
            values: resume.values,
            playback: resume.playback,
            overlay: (false, false, false),
            preview_scale: 1.0,
            show_plot: true,
            export: ExportDialog::default(),
            renderer: None,
            state_memory_mb: crate::state::DEFAULT_STATE_BUDGET >> 20,
        }
    }
}

impl SavedState {
    /// The editor's part of it, to go on from.
    fn resume(&self) -> Resume {
        Resume {
            input: self.input.clone(),
            preset: self.preset.clone(),
            values: self.values.clone(),
            playback: self.playback.clone(),
        }
    }

    /// Copies the editor's part in, to be saved.
    pub(super) fn take_from(&mut self, editor: &Editor) {
        let resume = editor.resume_point();
        self.input = resume.input;
        self.preset = resume.preset;
        self.values = resume.values;
        self.playback = resume.playback;
        let o = editor.overlay();
        self.overlay = (o.particles, o.skeletons, o.streak);
        self.preview_scale = editor.preview_scale();
        self.renderer = editor.renderer_choice();
        self.state_memory_mb = editor.state_memory_mb();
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

pub struct EditorApp {
    /// The editor's policy and state, headless.
    pub(super) editor: Editor,
    /// What the widgets asked for this frame, applied after them.
    pub(super) commands: Vec<Command>,
    /// Persisted settings; the export dialog and the plot toggle live here.
    pub(super) saved: SavedState,
    pub(super) texture: Option<egui::TextureHandle>,
    /// A/B compare: B's newest image, uploaded.
    pub(super) compare_texture: Option<egui::TextureHandle>,
    /// The GPU's last image, registered with egui's wgpu renderer as it is
    /// on the device (no read-back), and the texture it names.
    pub(super) native: Option<(egui::TextureId, crate::render::DeviceImage)>,
    /// eframe's wgpu state (device, egui's renderer), for native textures.
    pub(super) wgpu_state: Option<eframe::egui_wgpu::RenderState>,
    /// `KANAGAWA_EDITOR_LOG`: a line of activity a second.
    pub(super) activity_log: Option<super::activity_log::ActivityLog>,
    pub(super) dialogs: Dialogs,
    /// The parameter panel's search text.
    pub(super) filter: String,
    /// The built-in scene and particle count the menu would simulate.
    pub(super) scene_choice: (String, usize),
    /// Where the viewport was laid out last (for tools and tests).
    pub(super) viewport_rect: Option<egui::Rect>,
    /// Whether a drag (or a pointer held down) was told to the editor.
    pub(super) dragging: bool,
    /// The reference picture's texture, by the picture's path.
    pub(super) reference_texture: Option<(std::path::PathBuf, egui::TextureHandle)>,
    /// The look colour a click on the reference picture sets (the eyedropper).
    pub(super) eyedropper: Option<&'static str>,
    /// The image on screen, for tools and tests.
    pub displayed: Option<RgbaImage>,
    /// Renders that reached the screen.
    pub displayed_count: u64,
}

impl EditorApp {
    pub fn new(cc: &eframe::CreationContext<'_>, options: EditorOptions) -> Self {
        let stored: Option<SavedState> = if options.ignore_saved {
            None
        } else {
            cc.storage
                .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
        };
        // Nothing remembered: a fresh start.
        let resume = stored.as_ref().map(SavedState::resume);
        let saved = stored.unwrap_or_default();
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
        let ctx = cc.egui_ctx.clone();
        let editor = Editor::new(EditorConfig {
            resume,
            input: options.input,
            preset: options.preset,
            cache_dir: options
                .simulation_cache
                .unwrap_or_else(scenes::run::default_cache_dir),
            waker: Arc::new(move || ctx.request_repaint()),
            gpu,
            gpu_adapter,
            overlay: Overlay {
                particles: saved.overlay.0,
                skeletons: saved.overlay.1,
                streak: saved.overlay.2,
            },
            preview_scale: saved.preview_scale,
            renderer: saved.renderer,
            state_memory_mb: saved.state_memory_mb,
        });
        Self {
            editor,
            commands: Vec::new(),
            saved,
            texture: None,
            compare_texture: None,
            native: None,
            wgpu_state: cc.wgpu_render_state.clone(),
            activity_log: super::activity_log::ActivityLog::from_env(),
            dialogs: Dialogs::default(),
            filter: String::new(),
            scene_choice: (scenes::DEFAULT_SCENE.into(), scenes::DEFAULT_PARTICLES),
            viewport_rect: None,
            dragging: false,
            reference_texture: None,
            eyedropper: None,
            displayed: None,
            displayed_count: 0,
        }
    }

    /// The headless editor under the widgets.
    pub fn editor(&self) -> &Editor {
        &self.editor
    }

    /// Queues a command for the editor, applied after this frame's widgets.
    pub(super) fn command(&mut self, command: Command) {
        self.commands.push(command);
    }

    /// Applies the queued commands, in order.
    pub(super) fn apply_commands(&mut self) {
        for command in std::mem::take(&mut self.commands) {
            self.editor.apply(command);
        }
    }

    /// The session, once a simulation is open.
    pub fn session(&self) -> Option<&Session> {
        self.editor.session()
    }
    pub fn params(&self) -> &Params {
        self.editor.params()
    }
    pub fn params_mut(&mut self) -> &mut Params {
        self.editor.params_mut()
    }
    /// The document: values, preset, undo / redo.
    pub fn document(&self) -> &Document {
        self.editor.document()
    }
    /// True while a preset file is being read.
    pub fn is_loading_preset(&self) -> bool {
        self.editor.is_loading_preset()
    }
    pub fn current_frame(&self) -> usize {
        self.editor.current_frame()
    }
    /// True when the image on screen answers the latest request in full
    /// detail and shows the frame asked for (nothing is being rendered or
    /// waited for).
    pub fn render_settled(&self) -> bool {
        self.editor.render_settled()
    }
    /// The viewport's rectangle on screen, once laid out.
    pub fn viewport_rect(&self) -> Option<egui::Rect> {
        self.viewport_rect
    }
    /// The detail of the displayed image: coarse while the input is active.
    pub fn displayed_detail(&self) -> Option<Detail> {
        self.editor.shown_detail()
    }
    /// Whether the viewport draws the GPU's image where it was rendered,
    /// on the device (a native texture, nothing read back).
    pub fn shows_device_image(&self) -> bool {
        self.native.is_some() && self.editor.shown().is_some_and(|s| s.on_device.is_some())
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
        self.editor.shown().map(|s| s.renderer)
    }
    /// The frame the displayed image shows.
    /// A/B compare: B's newest image and the frame it shows (tests).
    pub fn compare_image(&self) -> Option<(RgbaImage, usize)> {
        let shown = self.editor.compare()?.shown()?;
        Some((shown.image.clone(), shown.shown_frame))
    }
    /// A/B compare: the divider's place, a share of the viewport's width.
    pub fn compare_split(&self) -> Option<f32> {
        self.editor.compare().map(|c| c.split())
    }
    /// A/B compare: true when B's image answers its latest request in full.
    pub fn compare_settled(&self) -> bool {
        self.editor.compare().is_some_and(|c| c.settled())
    }
    pub fn displayed_frame(&self) -> Option<usize> {
        self.editor.shown().map(|s| s.shown_frame)
    }
    pub fn is_loading(&self) -> bool {
        self.editor.is_loading()
    }
    pub fn errors(&self) -> &[String] {
        self.editor.errors()
    }
    /// The status bar's last message that is not an error (e.g. a cancelled load).
    pub fn notice(&self) -> Option<&str> {
        self.editor.notice()
    }
    /// The names of the editor's background threads still running: the
    /// open simulation's `kanagawa-state` and `kanagawa-render`, and any
    /// load (`kanagawa-load`), export, preset read or closing session.
    pub fn live_workers(&self) -> Vec<&'static str> {
        self.editor.workers().live()
    }
    /// A built-in scene being simulated: frames done and in all (0 / 0
    /// while files are read); `None` when nothing is being opened.
    pub fn loading_progress(&self) -> Option<(usize, usize)> {
        self.editor.loader().map(|l| l.progress())
    }
    /// The source being opened, while a load runs.
    pub fn loading(&self) -> Option<&str> {
        self.editor.loader().map(|l| l.describe())
    }
    pub fn is_dirty(&self) -> bool {
        self.editor.document().is_dirty()
    }
    pub fn preset_name(&self) -> &str {
        self.editor.document().preset_name()
    }
    pub fn emitters(&self) -> &[AirEmitter] {
        &self.editor.document().emitters
    }
    /// Opens the export dialog with a target, range and size (as the user would fill it in).
    pub fn open_export(&mut self, path: &std::path::Path, frames: (i64, i64), size: (u32, u32)) {
        if let Some(s) = self.editor.session() {
            let info = s.simulation().info();
            self.saved.export.show_for(&info.frame_numbers, info.fps);
            self.editor.apply(Command::ForgetExportOutcome);
        }
        self.saved.export.path = path.display().to_string();
        (self.saved.export.first, self.saved.export.last) = frames;
        (self.saved.export.width, self.saved.export.height) = size;
    }
    /// The running export's progress (0 to 1; the visual state, then each frame).
    pub fn export_progress(&self) -> Option<f32> {
        self.editor.export_job().map(|j| j.progress())
    }
    /// True while an export runs; its last message otherwise (why the
    /// dialog's settings make none, or the last export's outcome).
    pub fn export_status(&self) -> (bool, Option<String>) {
        let outcome = self.editor.export_outcome().map(String::from);
        (
            self.editor.is_exporting(),
            self.saved.export.message.clone().or(outcome),
        )
    }

    /// Opens another simulation (in the background). One still being
    /// opened or simulated is cancelled; the open one stays until the new
    /// one is ready (and stays if it fails). The editor wakes the window
    /// it was created with.
    pub fn open(&mut self, source: InputSource) {
        self.editor.apply(Command::Open(source));
    }

    /// Stops opening (or simulating) the simulation being loaded, as the
    /// status bar's cancel button does: the open one stays as it is.
    pub fn cancel_loading(&mut self) {
        self.editor.apply(Command::CancelLoading);
    }

    /// Applies a preset: a shipped one (or the defaults) at once, a file
    /// once it has been read in the background. A file that cannot be read
    /// or parsed leaves the values as they are and shows its error.
    pub fn apply_preset(&mut self, reference: PresetRef) {
        self.editor.apply(Command::ApplyPreset(reference));
    }

    /// Saves the current values as a preset file (Save As without the dialog).
    /// Opens a reference picture beside the viewport, as File → Open a
    /// reference picture does once its dialog answers.
    pub fn open_reference(&mut self, path: PathBuf) {
        self.editor.apply(Command::OpenReference(path));
    }
    /// The reference picture open beside the viewport.
    pub fn reference(&self) -> Option<&crate::session::editor::Reference> {
        self.editor.reference()
    }
    /// The look colour the eyedropper is armed for.
    pub fn eyedropper(&self) -> Option<&'static str> {
        self.eyedropper
    }

    pub fn save_to(&mut self, path: PathBuf) {
        self.editor.apply(Command::SavePreset(path));
    }

    /// The preview renderer in use (2D and 3D): the user's pick, else the
    /// GPU on a hardware adapter; the CPU whenever there is no GPU preview.
    pub fn preview_renderer(&self) -> Renderer {
        self.editor.preview_renderer()
    }

    /// Picks the preview renderer (None: automatic).
    pub fn set_preview_renderer(&mut self, renderer: Option<Renderer>) {
        self.editor.apply(Command::SetRenderer(renderer));
    }

    /// Stops every background job (a load, an export) and closes the
    /// session, then waits up to `timeout` for their threads to end; true
    /// when none is left. (Dropping the editor cancels its load and
    /// export too; their threads end on their own at their next check.)
    pub fn shutdown(&mut self, timeout: std::time::Duration) -> bool {
        self.editor.shutdown(timeout)
    }
}
