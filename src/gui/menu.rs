//! The menu bar, the keyboard shortcuts and the preview renderer choice;
//! each queues the editor's commands.

use super::dialogs::DialogPurpose;
use crate::params::BUILTIN_PRESETS;
use crate::scenes;
use crate::session::{Command, InputSource, PlaybackCommand, PresetRef, Renderer};

use super::app::EditorApp;

impl EditorApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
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
            self.command(Command::Undo);
        }
        if redo {
            self.command(Command::Redo);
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
                self.command(Command::Playback(command));
            }
        }
    }

    pub(super) fn menu_ui(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| self.file_menu_ui(ui));
            ui.menu_button("Edit", |ui| {
                let doc = self.editor.document();
                let (can_undo, can_redo) = (doc.can_undo(), doc.can_redo());
                let undo = egui::Button::new("Undo").shortcut_text("Ctrl+Z");
                if ui.add_enabled(can_undo, undo).clicked() {
                    self.command(Command::Undo);
                    ui.close();
                }
                let redo = egui::Button::new("Redo").shortcut_text("Ctrl+Shift+Z");
                if ui.add_enabled(can_redo, redo).clicked() {
                    self.command(Command::Redo);
                    ui.close();
                }
            });
            ui.menu_button("View", |ui| self.view_menu_ui(ui));
            ui.separator();
            ui.label(egui::RichText::new(self.editor.source().describe()).weak());
        });
    }

    fn file_menu_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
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
        if ui
            .button("Open a reference picture…")
            .on_hover_text("A PNG or JPEG beside the viewport: take the look's colours from it")
            .clicked()
        {
            self.dialogs.open(DialogPurpose::OpenReference, None, &ctx);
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
                self.command(Command::OpenWithItsPreset(source));
                ui.close();
            }
        });
        if ui.button("Default scene").clicked() {
            self.command(Command::Open(InputSource::Default));
            ui.close();
        }
        ui.separator();
        let session = self.editor.session();
        if ui
            .add_enabled(session.is_some(), egui::Button::new("Export…"))
            .clicked()
        {
            if let Some(s) = session {
                let info = s.simulation().info();
                self.saved.export.show_for(&info.frame_numbers, info.fps);
                self.command(Command::ForgetExportOutcome);
            }
            ui.close();
        }
    }

    fn view_menu_ui(&mut self, ui: &mut egui::Ui) {
        let mut scale = self.editor.preview_scale();
        if ui
            .add(egui::Slider::new(&mut scale, 0.25..=1.0).text("preview resolution"))
            .changed()
        {
            self.command(Command::SetPreviewScale(scale));
        }
        self.renderer_ui(ui);
        ui.checkbox(&mut self.saved.show_plot, "timeline plot");
        let mut memory = self.editor.state_memory_mb();
        if ui
            .add(
                egui::DragValue::new(&mut memory)
                    .range(64..=1 << 20)
                    .speed(16)
                    .suffix(" MB"),
            )
            .on_hover_text(
                "Memory for the visual state of the frames: beyond it only \
                 checkpoints and the recent frames are kept, and the others are \
                 computed again when shown. Takes effect when a simulation is opened.",
            )
            .changed()
        {
            self.command(Command::SetStateMemory(memory));
        }
        ui.label("visual state memory");
        if ui.button("Fit to the scene").clicked() {
            self.command(Command::FitView);
            ui.close();
        }
        ui.separator();
        self.compare_menu_ui(ui);
    }

    /// A/B compare: with a snapshot of the values or a preset; swap, stop.
    fn compare_menu_ui(&mut self, ui: &mut egui::Ui) {
        if ui
            .button("Compare with a snapshot of these values")
            .on_hover_text(
                "Split the viewport: the values you go on changing on the left (A), \
                 these as they are now on the right (B)",
            )
            .clicked()
        {
            self.command(Command::CompareWithSnapshot);
            ui.close();
        }
        ui.menu_button("Compare with a preset", |ui| {
            let mut choice = None;
            for (name, _) in BUILTIN_PRESETS {
                if ui.button(*name).clicked() {
                    choice = Some(PresetRef::Builtin((*name).into()));
                }
            }
            if ui.button("defaults").clicked() {
                choice = Some(PresetRef::Defaults);
            }
            for path in self.editor.user_presets().to_vec() {
                let name = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                if ui.button(name).clicked() {
                    choice = Some(PresetRef::File(path));
                }
            }
            if let Some(reference) = choice {
                self.command(Command::CompareWithPreset(reference));
                ui.close();
            }
        });
        let comparing = self.editor.compare().is_some();
        if ui
            .add_enabled(comparing, egui::Button::new("Swap A and B"))
            .clicked()
        {
            self.command(Command::SwapCompare);
            ui.close();
        }
        if ui
            .add_enabled(comparing, egui::Button::new("Stop comparing"))
            .clicked()
        {
            self.command(Command::StopCompare);
            ui.close();
        }
    }

    pub(super) fn renderer_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Preview renderer (2D and 3D)");
        let current = self.editor.preview_renderer();
        let failure = self.editor.gpu_failure();
        let gpu_text = match (self.editor.gpu_adapter(), &failure) {
            (_, Some(why)) => format!("GPU (unavailable: {why})"),
            (Some((name, true)), None) => format!("GPU ({name})"),
            (Some((name, false)), None) => format!("GPU ({name}, software: slow)"),
            (None, None) => "GPU (no wgpu device)".into(),
        };
        let gpu_ok = self.editor.has_gpu() && failure.is_none();
        let mut choice = None;
        if ui
            .radio(
                current == Renderer::Cpu,
                "CPU (the reference; export uses it)",
            )
            .clicked()
        {
            choice = Some(Some(Renderer::Cpu));
        }
        if ui
            .add_enabled(
                gpu_ok,
                egui::RadioButton::new(current == Renderer::Gpu, gpu_text),
            )
            .clicked()
        {
            choice = Some(Some(Renderer::Gpu));
        }
        if ui
            .radio(self.editor.renderer_choice().is_none(), "automatic")
            .clicked()
        {
            choice = Some(None);
        }
        if let Some(renderer) = choice {
            self.command(Command::SetRenderer(renderer));
        }
        ui.separator();
    }
}
