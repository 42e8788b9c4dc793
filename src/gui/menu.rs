//! The menu bar, the keyboard shortcuts and the preview renderer choice.

use super::dialogs::DialogPurpose;
use super::source::InputSource;
use super::timeline::PlaybackCommand;
use crate::scenes;
use crate::session::{PresetRef, Renderer};

use super::app::EditorApp;

impl EditorApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context, frames: usize) {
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

    pub(super) fn menu_ui(&mut self, ui: &mut egui::Ui) {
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
                ui.add(
                    egui::DragValue::new(&mut self.saved.state_memory_mb)
                        .range(64..=1 << 20)
                        .speed(16)
                        .suffix(" MB"),
                )
                .on_hover_text(
                    "Memory for the visual state of the frames: beyond it only \
                     checkpoints and the recent frames are kept, and the others are \
                     computed again when shown. Takes effect when a simulation is opened.",
                );
                ui.label("visual state memory");
                if ui.button("Fit to the scene").clicked() {
                    self.view = None;
                    ui.close();
                }
            });
            ui.separator();
            ui.label(egui::RichText::new(self.source.describe()).weak());
        });
    }

    /// The preview renderer in use (2D and 3D): the user's pick, else the
    /// GPU on a hardware adapter; the CPU whenever there is no GPU preview.
    pub fn preview_renderer(&self) -> Renderer {
        let usable = self.gpu.as_ref().is_some_and(|g| g.failure().is_none());
        match self.saved.renderer {
            _ if !usable => Renderer::Cpu,
            Some(choice) => choice,
            None if self.gpu_adapter.as_ref().is_some_and(|(_, hw)| *hw) => Renderer::Gpu,
            None => Renderer::Cpu,
        }
    }

    /// Picks the preview renderer (None: automatic).
    pub fn set_preview_renderer(&mut self, renderer: Option<Renderer>) {
        self.saved.renderer = renderer;
    }

    pub(super) fn renderer_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Preview renderer (2D and 3D)");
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
                current == Renderer::Cpu,
                "CPU (the reference; export uses it)",
            )
            .clicked()
        {
            self.saved.renderer = Some(Renderer::Cpu);
        }
        if ui
            .add_enabled(
                gpu_ok,
                egui::RadioButton::new(current == Renderer::Gpu, gpu_text),
            )
            .clicked()
        {
            self.saved.renderer = Some(Renderer::Gpu);
        }
        if ui
            .radio(self.saved.renderer.is_none(), "automatic")
            .clicked()
        {
            self.saved.renderer = None;
        }
        ui.separator();
    }
}
