//! The preset and parameter panels: choose, open, save, revert, undo /
//! redo, and every parameter's slider.

use std::path::Path;

use super::dialogs::DialogPurpose;
use super::params_ui;
use crate::params::{BUILTIN_PRESETS, ParamGroup};
use crate::session::editor::user_preset_dir;
use crate::session::{Command, PresetRef};

use super::app::EditorApp;

impl EditorApp {
    /// Save: into the preset's own file, or ask for one.
    pub fn save(&mut self, ctx: &egui::Context) {
        match self.editor.document().preset_path().map(Path::to_path_buf) {
            Some(path) => self.save_to(path),
            None => self
                .dialogs
                .open(DialogPurpose::SavePresetAs, Some(user_preset_dir()), ctx),
        }
    }

    pub(super) fn presets_ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let dirty = self.is_dirty();
        ui.horizontal(|ui| {
            ui.heading("Preset");
            let name = if dirty {
                format!("{} •", self.preset_name())
            } else {
                self.preset_name().to_string()
            };
            ui.label(egui::RichText::new(name).strong())
                .on_hover_text(if dirty { "unsaved changes" } else { "saved" });
        });
        let mut choice: Option<PresetRef> = None;
        let current = self.editor.document().preset_ref().clone();
        ui.horizontal(|ui| {
            let label = ui.label("load");
            egui::ComboBox::from_id_salt("preset-list")
                .selected_text(self.preset_name().to_string())
                .width(200.0)
                .show_ui(ui, |ui| {
                    ui.label(egui::RichText::new("shipped").weak());
                    for (name, _) in BUILTIN_PRESETS {
                        if ui
                            .selectable_label(current == PresetRef::Builtin((*name).into()), *name)
                            .clicked()
                        {
                            choice = Some(PresetRef::Builtin((*name).into()));
                        }
                    }
                    if ui
                        .selectable_label(current == PresetRef::Defaults, "defaults")
                        .clicked()
                    {
                        choice = Some(PresetRef::Defaults);
                    }
                    let mine = self.editor.user_presets().to_vec();
                    if !mine.is_empty() {
                        ui.label(egui::RichText::new("yours").weak());
                    }
                    for path in mine {
                        let name = path
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        if ui
                            .selectable_label(current == PresetRef::File(path.clone()), name)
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
            self.command(Command::ApplyPreset(reference));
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
                self.command(Command::Revert);
            }
        });
    }

    pub(super) fn parameters_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = ui.label("find");
            ui.text_edit_singleline(&mut self.filter)
                .labelled_by(label.id)
                .on_hover_text("Show only the parameters whose name or description has this");
        });
        // The widgets edit a copy; a change is one command.
        let (mut params, mut emitters) = {
            let doc = self.editor.document();
            (doc.params.clone(), doc.emitters.clone())
        };
        let hint = self.editor.emitter_hint();
        let numbers = self.editor.frame_numbers().to_vec();
        let frames = params_ui::KeyFrames {
            current: self.editor.current_frame_number(),
            numbers: &numbers,
        };
        let mut changed = false;
        let mut key_edits = Vec::new();
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| {
                for group in ParamGroup::ALL {
                    egui::CollapsingHeader::new(group.title())
                        .default_open(true)
                        .show(ui, |ui| {
                            let eyedropper = self
                                .editor
                                .reference()
                                .is_some()
                                .then_some(&mut self.eyedropper);
                            let edits = params_ui::group_ui(
                                ui,
                                group,
                                &mut params,
                                &self.filter,
                                frames,
                                eyedropper,
                            );
                            changed |= edits.changed;
                            key_edits.extend(edits.keys);
                            if group == ParamGroup::State && self.filter.is_empty() {
                                egui::CollapsingHeader::new("air emitters")
                                    .default_open(!emitters.is_empty())
                                    .show(ui, |ui| {
                                        changed |= params_ui::emitters_ui(ui, &mut emitters, hint);
                                    });
                            }
                        });
                }
            });
        if changed {
            self.command(Command::SetValues {
                params: Box::new(params),
                emitters,
            });
        }
        for edit in key_edits {
            self.command(Command::Key(edit));
        }
    }
}
