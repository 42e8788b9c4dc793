//! The preset and parameter panels: choose, open, save, revert, undo /
//! redo, and every parameter's slider.

use std::path::{Path, PathBuf};

use super::dialogs::DialogPurpose;
use super::params_ui;
use super::presets::{scan_user_presets, user_preset_dir};
use crate::params::{BUILTIN_PRESETS, ParamGroup};
use crate::session::PresetRef;

use super::app::EditorApp;

impl EditorApp {
    /// Saves the current values as a preset file (Save As without the dialog).
    pub fn save_to(&mut self, path: PathBuf) {
        match self.doc.save_to(&path) {
            Ok(path) => {
                self.wanted_preset = PresetRef::File(path);
                self.user_presets_scan = Some(scan_user_presets(&self.ctx, &self.workers));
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

    pub(super) fn undo(&mut self) {
        if self.doc.undo() {
            self.push_params();
        }
    }

    pub(super) fn redo(&mut self) {
        if self.doc.redo() {
            self.push_params();
        }
    }

    pub(super) fn presets_ui(&mut self, ui: &mut egui::Ui) {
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

    pub(super) fn parameters_ui(&mut self, ui: &mut egui::Ui) {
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
}
