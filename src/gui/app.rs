//! The editor application: panels, shortcuts, and the flow of requests
//! between the UI and the background session.

use std::path::{Path, PathBuf};

use glam::Vec2 as WVec2;
use serde::{Deserialize, Serialize};

use super::dialogs::{DialogPurpose, Dialogs};
use super::export_ui::{ExportAction, ExportDialog};
use super::inspect;
use super::params_ui;
use super::presets::{scan_user_presets, user_preset_dir};
use super::source::{InputSource, Loader};
use super::timeline::{Playback, PlaybackCommand, scrubber_ui};
use super::viewport::{PlaneView, orbit_ui, viewport_ui};
use crate::params::{AirEmitter, BUILTIN_PRESETS, ParamGroup, Params, Preset, builtin_preset};
use crate::render::RgbaImage;
use crate::scenes;
use crate::sequence::Dimension;
use crate::session::{
    Document, Framing, GpuPreview, Overlay, OverlayData, PresetLoad, PresetRef, RenderRequest,
    RenderResult, Renderer2D, Session,
};

/// What the editor remembers between runs (eframe persistence).
#[derive(Serialize, Deserialize)]
#[serde(default)]
struct SavedState {
    input: InputSource,
    preset: PresetRef,
    /// The current values as preset TOML, so unsaved tweaks survive a restart.
    values: Option<String>,
    playback: Playback,
    overlay: (bool, bool, bool),
    /// Preview resolution relative to the screen's.
    preview_scale: f32,
    show_plot: bool,
    export: ExportDialog,
    /// The 2D preview renderer the user picked; `None`: the GPU on a
    /// hardware adapter, the CPU on a software one (lavapipe).
    renderer: Option<Renderer2D>,
}

impl Default for SavedState {
    fn default() -> Self {
        Self {
            input: InputSource::Default,
            preset: PresetRef::Builtin(scenes::DEFAULT_SCENE.into()),
            values: None,
            playback: Playback::default(),
            overlay: (false, false, false),
            preview_scale: 1.0,
            show_plot: true,
            export: ExportDialog::default(),
            renderer: None,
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
}

/// The key of a render: a new one is requested when it changes.
#[derive(Debug, Clone, PartialEq)]
struct RenderKey {
    frame: usize,
    params: Params,
    target: Framing,
    width: u32,
    height: u32,
    overlay: Overlay,
    renderer: Renderer2D,
}

pub struct EditorApp {
    saved: SavedState,
    loader: Option<Loader>,
    session: Option<Session>,
    source: InputSource,
    ctx: egui::Context,
    /// The values being edited, their preset, undo / redo (headless).
    doc: Document,
    /// The preset the next simulation opens with (the last one, or the one asked for).
    wanted_preset: PresetRef,
    /// A preset file being read, and unsaved values of the last run to take after it.
    preset_load: Option<PresetLoad>,
    pending_values: Option<String>,
    /// The user's preset files, listed in the background.
    user_presets: Vec<PathBuf>,
    user_presets_scan: Option<std::sync::mpsc::Receiver<Vec<PathBuf>>>,
    playback: Playback,
    view: Option<PlaneView>,
    scene_bounds: Option<(WVec2, WVec2)>,
    /// 3D: the box the camera frames (all frames' particles).
    space_bounds: Option<(glam::Vec3, glam::Vec3)>,
    overlay: Overlay,
    texture: Option<egui::TextureHandle>,
    shown: Option<RenderResult>,
    last_key: Option<RenderKey>,
    last_request: u64,
    last_ready_when_sent: usize,
    dialogs: Dialogs,
    errors: Vec<String>,
    filter: String,
    scene_choice: (String, usize),
    last_time: Option<f64>,
    viewport_size: egui::Vec2,
    /// The GPU 2D renderer on eframe's device, and that adapter's name and kind.
    gpu: Option<GpuPreview>,
    gpu_adapter: Option<(String, bool)>,
    /// The image on screen, for tools and tests.
    pub displayed: Option<RgbaImage>,
    /// Renders that reached the screen.
    pub displayed_count: u64,
    /// No saved state: the first simulation opened starts at its showcase frame.
    fresh_start: bool,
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
        let loader = Some(Loader::start(saved.input.clone(), &cc.egui_ctx));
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
            user_presets_scan: Some(scan_user_presets(&cc.egui_ctx)),
            playback: saved.playback.clone(),
            view: None,
            scene_bounds: None,
            space_bounds: None,
            overlay,
            texture: None,
            shown: None,
            last_key: None,
            last_request: 0,
            last_ready_when_sent: 0,
            dialogs: Dialogs::default(),
            errors: Vec::new(),
            filter: String::new(),
            scene_choice: (scenes::DEFAULT_SCENE.into(), scenes::DEFAULT_PARTICLES),
            last_time: None,
            viewport_size: egui::Vec2::new(800.0, 600.0),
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
    /// True when the image on screen answers the latest request and shows
    /// the frame asked for (nothing is being rendered or waited for).
    pub fn render_settled(&self) -> bool {
        self.shown.as_ref().is_some_and(|s| {
            s.request_id == self.last_request && s.shown_frame == s.requested_frame
        })
    }
    /// The renderer that drew the displayed image.
    pub fn displayed_renderer(&self) -> Option<Renderer2D> {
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
    /// True while an export runs; its last message otherwise.
    pub fn export_status(&self) -> (bool, Option<String>) {
        (
            self.saved.export.is_running(),
            self.saved.export.message.clone(),
        )
    }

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

    fn take_preset(&mut self, reference: PresetRef, preset: Option<&Preset>) {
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
    fn poll_preset(&mut self) {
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

    fn waker(&self) -> impl Fn() + Send + 'static {
        let ctx = self.ctx.clone();
        move || ctx.request_repaint()
    }

    fn push_params(&mut self) {
        if let Some(s) = &self.session {
            s.set_params(&self.doc.params, &self.doc.emitters);
        }
    }

    fn poll_loader(&mut self, ctx: &egui::Context) {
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
                // The first, middle and last frames bound the motion well enough to frame it.
                let n = loaded.sim.len();
                let bounds =
                    crate::pipeline::particle_bounds(&loaded.sim, [0, n / 2, n.saturating_sub(1)])
                        .ok();
                let r = loaded.sim.radius();
                self.scene_bounds = bounds.map(|(lo, hi)| {
                    (
                        lo.truncate() - WVec2::splat(4.0 * r),
                        hi.truncate() + WVec2::splat(4.0 * r),
                    )
                });
                self.space_bounds = if loaded.sim.dimension() == Dimension::Three {
                    // The first, middle and last frames bound the motion well enough to frame it.
                    let n = loaded.sim.len();
                    crate::pipeline::particle_bounds(&loaded.sim, [0, n / 2, n.saturating_sub(1)])
                        .ok()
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
                );
                let wake = ctx.clone();
                session.set_waker(move || wake.request_repaint());
                self.session = Some(session);
                // Pushes the preset's values to the session (a file's once read).
                self.apply_preset(reference);
                self.doc.clear_history();
                self.texture = None;
                self.shown = None;
                self.last_key = None;
            }
            Err(message) => self.errors.push(message),
        }
    }

    fn poll_dialogs(&mut self, ctx: &egui::Context) {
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

    /// Saves the current values as a preset file (Save As without the dialog).
    pub fn save_to(&mut self, path: PathBuf) {
        match self.doc.save_to(&path) {
            Ok(path) => {
                self.wanted_preset = PresetRef::File(path);
                self.user_presets_scan = Some(scan_user_presets(&self.ctx));
            }
            Err(e) => self.errors.push(format!("could not save the preset: {e}")),
        }
    }

    /// Save: into the preset's own file, or ask for one.
    pub fn save(&mut self, ctx: &egui::Context) {
        match self.doc.preset_path().map(Path::to_path_buf) {
            Some(path) => self.save_to(path),
            None => self
                .dialogs
                .open(DialogPurpose::SavePresetAs, Some(user_preset_dir()), ctx),
        }
    }

    fn undo(&mut self) {
        if self.doc.undo() {
            self.push_params();
        }
    }

    fn redo(&mut self) {
        if self.doc.redo() {
            self.push_params();
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context, frames: usize) {
        let typing = ctx.egui_wants_keyboard_input();
        let (undo, redo, save, play, left, right, home, end) = ctx.input_mut(|i| {
            let ctrl_shift = egui::Modifiers::COMMAND | egui::Modifiers::SHIFT;
            let redo = i.consume_key(ctrl_shift, egui::Key::Z)
                || i.consume_key(egui::Modifiers::COMMAND, egui::Key::Y);
            let undo = i.consume_key(egui::Modifiers::COMMAND, egui::Key::Z);
            let save = i.consume_key(egui::Modifiers::COMMAND, egui::Key::S);
            let free = !typing;
            (
                undo,
                redo,
                save,
                free && i.consume_key(egui::Modifiers::NONE, egui::Key::Space),
                free && i.consume_key(egui::Modifiers::NONE, egui::Key::ArrowLeft),
                free && i.consume_key(egui::Modifiers::NONE, egui::Key::ArrowRight),
                free && i.consume_key(egui::Modifiers::NONE, egui::Key::Home),
                free && i.consume_key(egui::Modifiers::NONE, egui::Key::End),
            )
        });
        if undo {
            self.undo();
        }
        if redo {
            self.redo();
        }
        if save {
            self.save(ctx);
        }
        for (pressed, command) in [
            (play, PlaybackCommand::TogglePlay),
            (left, PlaybackCommand::Step(-1)),
            (right, PlaybackCommand::Step(1)),
            (home, PlaybackCommand::Home),
            (end, PlaybackCommand::End),
        ] {
            if pressed {
                self.playback.apply(command, frames);
            }
        }
    }

    fn menu_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open a simulation file…").clicked() {
                    self.dialogs
                        .open(DialogPurpose::OpenSimulationFile, None, &ctx);
                    ui.close();
                }
                if ui.button("Open a folder of frames…").clicked() {
                    self.dialogs
                        .open(DialogPurpose::OpenSimulationFolder, None, &ctx);
                    ui.close();
                }
                ui.separator();
                ui.menu_button("Built-in scenes", |ui| {
                    for s in scenes::SCENES {
                        if ui
                            .radio(self.scene_choice.0 == s.name, s.name)
                            .on_hover_text(s.description)
                            .clicked()
                        {
                            self.scene_choice = (s.name.into(), s.default_particles);
                        }
                    }
                    ui.add(
                        egui::DragValue::new(&mut self.scene_choice.1)
                            .range(100..=400_000)
                            .speed(50)
                            .prefix("particles: "),
                    );
                    if ui.button("Simulate and open").clicked() {
                        let source = InputSource::Scene {
                            name: self.scene_choice.0.clone(),
                            particles: self.scene_choice.1,
                            seed: 1,
                        };
                        self.wanted_preset = PresetRef::Defaults;
                        self.open(source, &ctx);
                        ui.close();
                    }
                });
                if ui.button("Default scene").clicked() {
                    self.open(InputSource::Default, &ctx);
                    ui.close();
                }
                ui.separator();
                if ui
                    .add_enabled(self.session.is_some(), egui::Button::new("Export…"))
                    .clicked()
                {
                    if let Some(s) = &self.session {
                        let info = s.simulation().info();
                        self.saved.export.show_for(&info.frame_numbers, info.fps);
                    }
                    ui.close();
                }
            });
            ui.menu_button("Edit", |ui| {
                if ui
                    .add_enabled(
                        self.doc.can_undo(),
                        egui::Button::new("Undo").shortcut_text("Ctrl+Z"),
                    )
                    .clicked()
                {
                    self.undo();
                    ui.close();
                }
                if ui
                    .add_enabled(
                        self.doc.can_redo(),
                        egui::Button::new("Redo").shortcut_text("Ctrl+Shift+Z"),
                    )
                    .clicked()
                {
                    self.redo();
                    ui.close();
                }
            });
            ui.menu_button("View", |ui| {
                ui.add(
                    egui::Slider::new(&mut self.saved.preview_scale, 0.25..=1.0)
                        .text("preview resolution"),
                );
                self.renderer_ui(ui);
                ui.checkbox(&mut self.saved.show_plot, "timeline plot");
                if ui.button("Fit to the scene").clicked() {
                    self.view = None;
                    ui.close();
                }
            });
            ui.separator();
            ui.label(egui::RichText::new(self.source.describe()).weak());
        });
    }

    /// The 2D preview renderer in use: the user's pick, else the GPU on a
    /// hardware adapter; the CPU whenever there is no GPU preview.
    pub fn preview_renderer(&self) -> Renderer2D {
        let usable = self.gpu.as_ref().is_some_and(|g| g.failure().is_none());
        match self.saved.renderer {
            _ if !usable => Renderer2D::Cpu,
            Some(choice) => choice,
            None if self.gpu_adapter.as_ref().is_some_and(|(_, hw)| *hw) => Renderer2D::Gpu,
            None => Renderer2D::Cpu,
        }
    }

    /// Picks the 2D preview renderer (None: automatic).
    pub fn set_preview_renderer(&mut self, renderer: Option<Renderer2D>) {
        self.saved.renderer = renderer;
    }

    fn renderer_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("2D preview renderer");
        let current = self.preview_renderer();
        let failure = self.gpu.as_ref().and_then(|g| g.failure());
        let gpu_text = match (&self.gpu_adapter, &failure) {
            (_, Some(why)) => format!("GPU (unavailable: {why})"),
            (Some((name, true)), None) => format!("GPU ({name})"),
            (Some((name, false)), None) => format!("GPU ({name}, software: slow)"),
            (None, None) => "GPU (no wgpu device)".into(),
        };
        let gpu_ok = self.gpu.is_some() && failure.is_none();
        if ui
            .radio(
                current == Renderer2D::Cpu,
                "CPU (the reference; export uses it)",
            )
            .clicked()
        {
            self.saved.renderer = Some(Renderer2D::Cpu);
        }
        if ui
            .add_enabled(
                gpu_ok,
                egui::RadioButton::new(current == Renderer2D::Gpu, gpu_text),
            )
            .clicked()
        {
            self.saved.renderer = Some(Renderer2D::Gpu);
        }
        if ui
            .radio(self.saved.renderer.is_none(), "automatic")
            .clicked()
        {
            self.saved.renderer = None;
        }
        ui.separator();
    }

    fn presets_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let dirty = self.is_dirty();
        ui.horizontal(|ui| {
            ui.heading("Preset");
            let name = if dirty {
                format!("{} •", self.doc.preset_name())
            } else {
                self.doc.preset_name().to_string()
            };
            ui.label(egui::RichText::new(name).strong())
                .on_hover_text(if dirty { "unsaved changes" } else { "saved" });
        });
        let mut choice: Option<PresetRef> = None;
        ui.horizontal(|ui| {
            let label = ui.label("load");
            egui::ComboBox::from_id_salt("preset-list")
                .selected_text(self.doc.preset_name().to_string())
                .width(200.0)
                .show_ui(ui, |ui| {
                    ui.label(egui::RichText::new("shipped").weak());
                    for (name, _) in BUILTIN_PRESETS {
                        if ui
                            .selectable_label(
                                *self.doc.preset_ref() == PresetRef::Builtin((*name).into()),
                                *name,
                            )
                            .clicked()
                        {
                            choice = Some(PresetRef::Builtin((*name).into()));
                        }
                    }
                    if ui
                        .selectable_label(*self.doc.preset_ref() == PresetRef::Defaults, "defaults")
                        .clicked()
                    {
                        choice = Some(PresetRef::Defaults);
                    }
                    let mine = self.user_presets.clone();
                    if !mine.is_empty() {
                        ui.label(egui::RichText::new("yours").weak());
                    }
                    for path in mine {
                        let name = path
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        if ui
                            .selectable_label(
                                *self.doc.preset_ref() == PresetRef::File(path.clone()),
                                name,
                            )
                            .clicked()
                        {
                            choice = Some(PresetRef::File(path));
                        }
                    }
                })
                .response
                .labelled_by(label.id);
        });
        if let Some(reference) = choice {
            self.apply_preset(reference);
        }
        ui.horizontal(|ui| {
            if ui.button("Open…").clicked() {
                self.dialogs
                    .open(DialogPurpose::OpenPreset, Some(user_preset_dir()), &ctx);
            }
            if ui.button("Save").on_hover_text("Ctrl+S").clicked() {
                self.save(&ctx);
            }
            if ui.button("Save As…").clicked() {
                self.dialogs
                    .open(DialogPurpose::SavePresetAs, Some(user_preset_dir()), &ctx);
            }
            if ui.add_enabled(dirty, egui::Button::new("Revert")).clicked() {
                self.doc.revert();
                self.push_params();
            }
        });
    }

    fn parameters_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = ui.label("find");
            ui.text_edit_singleline(&mut self.filter)
                .labelled_by(label.id)
                .on_hover_text("Show only the parameters whose name or description has this");
        });
        let mut changed = false;
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| {
                for group in ParamGroup::ALL {
                    egui::CollapsingHeader::new(group.title())
                        .default_open(true)
                        .show(ui, |ui| {
                            changed |=
                                params_ui::group_ui(ui, group, &mut self.doc.params, &self.filter);
                            if group == ParamGroup::State && self.filter.is_empty() {
                                egui::CollapsingHeader::new("air emitters")
                                    .default_open(!self.doc.emitters.is_empty())
                                    .show(ui, |ui| {
                                        let hint = self.scene_bounds.map_or(
                                            glam::Vec3::ZERO,
                                            |(lo, hi)| {
                                                glam::Vec3::new(
                                                    0.5 * (lo.x + hi.x),
                                                    lo.y + 0.1 * (hi.y - lo.y),
                                                    0.0,
                                                )
                                            },
                                        );
                                        changed |= params_ui::emitters_ui(
                                            ui,
                                            &mut self.doc.emitters,
                                            hint,
                                        );
                                    });
                            }
                        });
                }
            });
        if changed {
            self.push_params();
        }
    }

    fn timeline_ui(&mut self, ui: &mut egui::Ui, frames: usize, ready: usize) {
        let numbers: Vec<i64> = self
            .session
            .as_ref()
            .map(|s| s.simulation().info().frame_numbers.clone())
            .unwrap_or_default();
        ui.horizontal(|ui| {
            let mut command = None;
            if ui
                .button("|<")
                .on_hover_text("first frame (Home)")
                .clicked()
            {
                command = Some(PlaybackCommand::Home);
            }
            if ui
                .button("<")
                .on_hover_text("previous frame (Left)")
                .clicked()
            {
                command = Some(PlaybackCommand::Step(-1));
            }
            let play = if self.playback.playing {
                "pause"
            } else {
                "play"
            };
            if ui
                .button(play)
                .on_hover_text("play / pause (space)")
                .clicked()
            {
                command = Some(PlaybackCommand::TogglePlay);
            }
            if ui.button(">").on_hover_text("next frame (Right)").clicked() {
                command = Some(PlaybackCommand::Step(1));
            }
            if ui.button(">|").on_hover_text("last frame (End)").clicked() {
                command = Some(PlaybackCommand::End);
            }
            ui.checkbox(&mut self.playback.looping, "loop");
            ui.add(
                egui::DragValue::new(&mut self.playback.fps)
                    .range(1.0..=120.0)
                    .speed(0.2)
                    .suffix(" fps"),
            );
            let number = numbers
                .get(self.playback.frame)
                .copied()
                .unwrap_or(self.playback.frame as i64);
            ui.label(format!(
                "frame {number}  ({}/{frames})",
                self.playback.frame + 1
            ));
            if let Some(c) = command {
                self.playback.apply(c, frames);
            }
        });
        if let Some(c) = scrubber_ui(ui, self.playback.frame, frames, ready, &numbers) {
            self.playback.apply(c, frames);
        }
    }

    fn status_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            if let Some(loader) = &self.loader {
                let (done, total) = loader.progress();
                let message = loader
                    .message
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .clone();
                let fraction = if total > 0 {
                    done as f32 / total as f32
                } else {
                    0.0
                };
                ui.add(
                    egui::ProgressBar::new(fraction)
                        .desired_width(420.0)
                        .text(if total > 0 {
                            format!("{message}: frame {done} of {total}")
                        } else {
                            message
                        })
                        .animate(true),
                );
                if ui.button("cancel").clicked() {
                    loader
                        .cancel
                        .store(true, std::sync::atomic::Ordering::Relaxed);
                }
            }
            if let Some(session) = &self.session {
                let (ready, total, measured) = (
                    session.ready_frames(),
                    session.simulation().len(),
                    session.measured_frames(),
                );
                if ready < total {
                    ui.add(
                        egui::ProgressBar::new(ready as f32 / total as f32)
                            .desired_width(220.0)
                            .text(format!("visual state {ready}/{total}")),
                    );
                } else if measured < total {
                    ui.add(
                        egui::ProgressBar::new(measured as f32 / total as f32)
                            .desired_width(220.0)
                            .text(format!("measuring water {measured}/{total}")),
                    );
                } else {
                    ui.label(format!("{total} frames ready"));
                }
                if let Some(shown) = &self.shown {
                    ui.label(
                        egui::RichText::new(format!(
                            "render {:.0} ms at {}×{} ({})",
                            shown.render_ms,
                            shown.image.width,
                            shown.image.height,
                            shown.renderer.label()
                        ))
                        .weak(),
                    );
                }
                if let Some(e) = session.error() {
                    ui.colored_label(egui::Color32::LIGHT_RED, e);
                }
            }
            let mut dismiss = false;
            if let Some(e) = self.errors.last() {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
                dismiss = ui.small_button("dismiss").clicked();
            }
            if dismiss {
                self.errors.pop();
            }
        });
    }

    /// The export target: the viewport's framing (2D, widened to the
    /// export's aspect) or the 3D camera.
    fn export_target(&self) -> Option<Framing> {
        match (self.doc.dimension(), &self.view, self.space_bounds) {
            (Dimension::Three, _, Some((min, max))) => Some(Framing::Space { min, max }),
            (Dimension::Two, Some(view), _) => {
                let seen = view.world_rect(self.viewport_size);
                let e = &self.saved.export;
                Some(Framing::Plane(crate::render::View2D::fit(
                    seen.min, seen.max, 0.0, e.width, e.height,
                )))
            }
            _ => None,
        }
    }

    fn export_ui(&mut self, ctx: &egui::Context) {
        let numbers = self
            .session
            .as_ref()
            .map(|s| s.simulation().info().frame_numbers.clone())
            .unwrap_or_default();
        if let Some(job) = &self.saved.export.job
            && let Some(result) = job.poll()
        {
            self.saved.export.job = None;
            self.saved.export.message = Some(match result {
                Ok(r) => format!(
                    "wrote {} frames to {} ({} kB)",
                    r.frames,
                    r.path.display(),
                    r.bytes / 1000
                ),
                Err(e) => e,
            });
        }
        match self.saved.export.ui(ctx, &numbers) {
            ExportAction::None => {}
            ExportAction::Browse => {
                let start = Some(PathBuf::from(self.saved.export.path.clone()));
                self.dialogs.open(DialogPurpose::ExportTarget, start, ctx);
            }
            ExportAction::Start { overwrite } => {
                let (Some(session), Some(target)) = (&self.session, self.export_target()) else {
                    return;
                };
                match self.saved.export.request(
                    &numbers,
                    overwrite,
                    &self.doc.params,
                    &self.doc.emitters,
                    target,
                ) {
                    Ok(request) => {
                        let wake = ctx.clone();
                        self.saved.export.job = Some(crate::session::ExportJob::start(
                            session.simulation().clone(),
                            request,
                            move || wake.request_repaint(),
                        ));
                    }
                    Err(e) => self.saved.export.message = Some(e),
                }
            }
        }
    }

    fn poll_render(&mut self, ctx: &egui::Context) {
        let Some(session) = &self.session else { return };
        let Some(result) = session.poll_render() else {
            return;
        };
        let image = egui::ColorImage::from_rgba_unmultiplied(
            [result.image.width as usize, result.image.height as usize],
            &result.image.pixels,
        );
        match &mut self.texture {
            Some(t) => t.set(image, egui::TextureOptions::LINEAR),
            None => {
                self.texture =
                    Some(ctx.load_texture("viewport", image, egui::TextureOptions::LINEAR))
            }
        }
        self.displayed = Some(result.image.clone());
        self.displayed_count += 1;
        self.shown = Some(result);
    }

    fn request_render(&mut self, rect: egui::Rect, pixels_per_point: f32) {
        if self.session.is_none() {
            return;
        }
        let target = match (self.doc.dimension(), &self.view, self.space_bounds) {
            (Dimension::Three, _, Some((min, max))) => Framing::Space { min, max },
            (Dimension::Two, Some(view), _) => Framing::Plane(view.world_rect(rect.size())),
            _ => return,
        };
        let scale = self.saved.preview_scale.clamp(0.1, 1.0) * pixels_per_point;
        let width = ((rect.width() * scale).round() as u32).clamp(16, 4096);
        let height = ((rect.height() * scale).round() as u32).clamp(16, 4096);
        let renderer = self.preview_renderer();
        let Some(session) = &mut self.session else {
            return;
        };
        let key = RenderKey {
            frame: self.playback.frame,
            params: self.doc.params.clone(),
            target,
            width,
            height,
            overlay: self.overlay,
            renderer,
        };
        let ready = session.ready_frames();
        // A frame shown in place of one still being computed is asked for
        // again once more of the state is ready.
        let stale = self.shown.as_ref().is_some_and(|s| {
            s.shown_frame != s.requested_frame || s.generation != session.generation()
        });
        let fresh_frames = ready != self.last_ready_when_sent;
        if self.last_key.as_ref() != Some(&key)
            || (stale && fresh_frames)
            || (self.shown.is_none() && fresh_frames)
        {
            self.last_request = session.request_render(RenderRequest {
                id: 0,
                frame: key.frame,
                params: key.params.clone(),
                target: key.target,
                width,
                height,
                overlay: key.overlay,
                renderer: key.renderer,
            });
            self.last_key = Some(key);
            self.last_ready_when_sent = ready;
        }
    }
}

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_loader(&ctx);
        self.poll_preset();
        if let Some(scan) = &self.user_presets_scan
            && let Ok(list) = scan.try_recv()
        {
            self.user_presets = list;
            self.user_presets_scan = None;
        }
        self.poll_dialogs(&ctx);
        self.poll_render(&ctx);
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if let Some(path) = dropped.into_iter().next() {
            self.open(InputSource::Path(path), &ctx);
        }
        let (frames, ready) = self
            .session
            .as_ref()
            .map_or((0, 0), |s| (s.simulation().len(), s.ready_frames()));
        self.shortcuts(&ctx, frames);
        let now = ctx.input(|i| i.time);
        let dt = self.last_time.map_or(0.0, |t| now - t);
        self.last_time = Some(now);
        self.playback.advance(dt, frames, ready);

        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        egui::Panel::bottom("timeline")
            .resizable(true)
            .show(ui, |ui| {
                self.timeline_ui(ui, frames, ready);
                if self.saved.show_plot
                    && let Some(session) = &self.session
                {
                    let stats = session.stats();
                    if let Some(k) =
                        inspect::plot_ui(ui, &stats, self.playback.frame, self.doc.dimension())
                    {
                        self.playback.apply(PlaybackCommand::Seek(k), frames);
                    }
                }
            });
        egui::Panel::left("parameters")
            .resizable(true)
            .default_size(360.0)
            .show(ui, |ui| {
                self.presets_ui(ui);
                ui.separator();
                ui.heading("Parameters");
                self.parameters_ui(ui);
            });
        egui::Panel::right("inspect")
            .resizable(true)
            .default_size(220.0)
            .show(ui, |ui| {
                ui.heading("Inspect");
                inspect::overlay_ui(ui, &mut self.overlay);
                if let Some(session) = &self.session {
                    let info = session.simulation().info();
                    ui.separator();
                    ui.label(format!(
                        "{} frames, {} fps",
                        session.simulation().len(),
                        info.fps
                    ));
                    ui.label(format!(
                        "{} · radius {}",
                        info.dimension.name(),
                        info.radius
                    ));
                    if let Some(stats) = session.stats().get(self.playback.frame) {
                        ui.separator();
                        for state in crate::state::ParticleState::ALL {
                            ui.colored_label(
                                inspect::state_colour(state),
                                format!("{}: {}", state.name(), stats.counts[state.index()]),
                            );
                        }
                        ui.label(format!("air: {:.2}", stats.air));
                        if let Some(w) = stats.water {
                            ui.label(format!("water: {w:.5}"));
                        }
                    }
                }
            });
        let background = {
            let c = self.doc.params.background.0;
            egui::Color32::from_rgb(c[0], c[1], c[2])
        };
        let mut viewport_rect = None;
        egui::CentralPanel::no_frame().show(ui, |ui| {
            if let (None, Some((lo, hi))) = (&self.view, self.scene_bounds) {
                self.view = Some(PlaneView::fit(lo, hi, ui.available_size()));
            }
            let empty = OverlayData::default();
            let overlay = self.shown.as_ref().map_or(&empty, |s| &s.overlay);
            let radius = self
                .session
                .as_ref()
                .map_or(0.01, |s| s.simulation().radius());
            if self.doc.dimension() == Dimension::Three && self.space_bounds.is_some() {
                let (rect, orbit, dolly, reset) = orbit_ui(ui, self.texture.as_ref(), background);
                if orbit != egui::Vec2::ZERO || dolly != 1.0 || reset {
                    let p = &mut self.doc.params;
                    if reset {
                        let d = Params::defaults(Dimension::Three);
                        (p.camera_yaw, p.camera_pitch, p.camera_distance) =
                            (d.camera_yaw, d.camera_pitch, d.camera_distance);
                    }
                    p.camera_yaw = (p.camera_yaw - orbit.x).rem_euclid(360.0);
                    if let Some(s) = crate::params::spec("camera_pitch")
                        && let crate::params::ParamKind::Float { min, max, .. } = s.kind
                    {
                        p.camera_pitch = (p.camera_pitch + orbit.y).clamp(min, max);
                    }
                    if let Some(s) = crate::params::spec("camera_distance")
                        && let crate::params::ParamKind::Float { min, max, .. } = s.kind
                    {
                        p.camera_distance = (p.camera_distance * dolly).clamp(min, max);
                    }
                }
                viewport_rect = Some(rect);
            } else if let Some(view) = &mut self.view {
                let out = viewport_ui(
                    ui,
                    view,
                    self.texture.as_ref(),
                    self.shown.as_ref().map(|s| s.target),
                    overlay,
                    radius,
                    background,
                );
                if out.refit {
                    self.view = None;
                }
                viewport_rect = Some(out.rect);
            } else {
                ui.centered_and_justified(|ui| {
                    ui.label(if self.loader.is_some() {
                        "opening the simulation…"
                    } else {
                        "open a simulation (File menu, or drop files here)"
                    });
                });
            }
        });
        if let Some(rect) = viewport_rect {
            self.request_render(rect, ctx.pixels_per_point());
            self.viewport_size = rect.size();
        }
        self.export_ui(&ctx);
        self.doc.feed(now);
        // The session's workers, the loader, dialogs and exports wake the UI
        // when they have a result; only playback needs a clock.
        let busy = self.loader.is_some() || self.saved.export.is_running() || self.playback.playing;
        // (a preset file being read wakes the UI itself)
        if busy {
            ctx.request_repaint_after(std::time::Duration::from_millis(30));
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.saved.preset = self.wanted_preset.clone();
        self.saved.playback = self.playback.clone();
        self.saved.overlay = (
            self.overlay.particles,
            self.overlay.skeletons,
            self.overlay.streak,
        );
        self.saved.values = Some(self.doc.to_preset(self.doc.preset_name()).to_toml());
        eframe::set_value(storage, eframe::APP_KEY, &self.saved);
    }
}
