//! One frame of the editor, in named parts: take what the background work
//! finished, lay out the panels (their widgets queue [`Command`]s), lay
//! out the viewport, apply the commands, and let the editor ask for the
//! render it needs; then persistence.

use std::path::PathBuf;

use super::dialogs::DialogPurpose;
use super::inspect;
use super::viewport::{orbit_ui, screen_of, viewport_ui};
use crate::sequence::Dimension;
use crate::session::editor::Orbit;
use crate::session::{Command, InputSource, OverlayData, PlaybackCommand, PresetRef};

use super::app::EditorApp;

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let now = ctx.input(|i| i.time);
        self.begin_frame(&ctx, now);
        self.log_activity(&ctx, now);
        self.panels_ui(ui);
        self.apply_commands();
        self.central_ui(ui);
        self.apply_commands();
        self.export_ui(&ctx);
        self.end_frame(&ctx, now);
    }

    /// Closing the window stops every background job first: a load or a
    /// simulation is cancelled, an export is cancelled and cleans up its
    /// output (no partial file), the session's workers end.
    fn on_exit(&mut self) {
        self.shutdown(std::time::Duration::from_secs(5));
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.saved.take_from(&self.editor);
        eframe::set_value(storage, eframe::APP_KEY, &self.saved);
    }
}

impl EditorApp {
    /// What arrived since the last frame (a simulation opened, an image, a
    /// dialog's answer, files dropped on the window) and the shortcuts.
    fn begin_frame(&mut self, ctx: &egui::Context, now: f64) {
        let polled = self.editor.poll(now);
        if polled.opened {
            self.texture = None;
            self.release_native_texture();
        }
        if polled.rendered {
            self.show_render(ctx);
        }
        if polled.compare_rendered {
            self.show_compare_render(ctx);
        }
        self.poll_dialogs();
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if let Some(path) = dropped.into_iter().next() {
            self.command(Command::Open(InputSource::Path(path)));
        }
        self.shortcuts(ctx);
        self.apply_commands();
    }

    /// A file dialog's answer, as a command.
    fn poll_dialogs(&mut self) {
        let Some((purpose, picked)) = self.dialogs.poll() else {
            return;
        };
        let Some(path) = picked else { return };
        match purpose {
            DialogPurpose::OpenSimulationFile | DialogPurpose::OpenSimulationFolder => {
                self.command(Command::Open(InputSource::Path(path)))
            }
            DialogPurpose::OpenPreset => self.command(Command::ApplyPreset(PresetRef::File(path))),
            DialogPurpose::SavePresetAs => self.command(Command::SavePreset(path)),
            DialogPurpose::ExportTarget => self.saved.export.path = path.display().to_string(),
            DialogPurpose::OpenReference => self.command(Command::OpenReference(path)),
        }
    }

    /// The menu, the status bar, the last error, the timeline, the preset
    /// and parameter panel, the inspector.
    fn panels_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        if !self.editor.errors().is_empty() {
            egui::Panel::bottom("errors").show(ui, |ui| self.errors_ui(ui));
        }
        egui::Panel::bottom("timeline")
            .resizable(true)
            .show(ui, |ui| {
                self.timeline_ui(ui);
                if self.saved.show_plot
                    && let Some(session) = self.editor.session()
                {
                    let stats = session.stats();
                    let dimension = self.editor.document().dimension();
                    if let Some(k) =
                        inspect::plot_ui(ui, &stats, self.editor.current_frame(), dimension)
                    {
                        self.command(Command::Playback(PlaybackCommand::Seek(k)));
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
            .show(ui, |ui| self.inspect_ui(ui));
        if self.editor.reference().is_some() || self.editor.is_loading_reference() {
            egui::Panel::right("reference")
                .resizable(true)
                .default_size(260.0)
                .show(ui, |ui| self.reference_ui(ui));
        }
    }

    /// The viewport: the 3D orbit view, the 2D view with pan and zoom, or
    /// a word on what to open. The editor hears its size first (the
    /// opening view fits the scene and follows the size until the user
    /// pans or zooms it), then what the user did in it.
    fn central_ui(&mut self, ui: &mut egui::Ui) {
        let background = {
            let c = self.editor.params().background.0;
            egui::Color32::from_rgb(c[0], c[1], c[2])
        };
        let mut viewport_rect = None;
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let size = ui.available_size();
            self.command(Command::Viewport {
                size: glam::Vec2::new(size.x, size.y),
                pixels_per_point: ui.ctx().pixels_per_point(),
            });
            self.apply_commands();
            let texture = self.viewport_texture();
            let three_d = self.editor.document().dimension() == Dimension::Three
                && self.editor.space_bounds().is_some();
            if three_d {
                let (rect, orbit, dolly, reset) = orbit_ui(ui, texture, background);
                let orbit = Orbit {
                    yaw_degrees: orbit.x,
                    pitch_degrees: orbit.y,
                    dolly,
                    reset,
                };
                if !orbit.is_still() {
                    self.command(Command::Orbit(orbit));
                }
                self.compare_overlay_ui(ui, rect, rect);
                viewport_rect = Some(rect);
            } else if let Some(before) = self.editor.view() {
                let mut view = before;
                let empty = OverlayData::default();
                let shown = self.editor.shown();
                let radius = self
                    .editor
                    .session()
                    .map_or(0.01, |s| s.simulation().radius());
                let out = viewport_ui(
                    ui,
                    &mut view,
                    texture,
                    shown.map(|s| s.target),
                    shown.map_or(&empty, |s| &s.overlay),
                    radius,
                    background,
                );
                if out.refit {
                    self.command(Command::FitView);
                } else if view != before {
                    self.command(Command::SetView(view));
                }
                // B where its image's world rectangle is now.
                let b_rect = self
                    .editor
                    .compare()
                    .and_then(|c| c.shown())
                    .and_then(|s| match s.target {
                        crate::session::Framing::Plane(world) => Some(egui::Rect::from_two_pos(
                            screen_of(&view, out.rect, glam::Vec2::new(world.min.x, world.max.y)),
                            screen_of(&view, out.rect, glam::Vec2::new(world.max.x, world.min.y)),
                        )),
                        _ => None,
                    })
                    .unwrap_or(out.rect);
                self.compare_overlay_ui(ui, out.rect, b_rect);
                viewport_rect = Some(out.rect);
            } else {
                ui.centered_and_justified(|ui| ui.label(self.empty_viewport_text()));
            }
        });
        if let Some(rect) = viewport_rect {
            let ctx = ui.ctx();
            let dragging = ctx.dragged_id().is_some() || ctx.input(|i| i.pointer.any_down());
            if dragging != self.dragging {
                self.dragging = dragging;
                self.command(if dragging {
                    Command::BeginDrag
                } else {
                    Command::EndDrag
                });
            }
            self.viewport_rect = Some(rect);
        }
    }

    /// What the viewport says while it has nothing to show.
    fn empty_viewport_text(&self) -> &'static str {
        if self.editor.is_loading() {
            "opening the simulation…"
        } else if self.editor.session().is_none() && !self.editor.errors().is_empty() {
            "nothing could be opened (see the error below): open a simulation \
             from the File menu, or drop files here"
        } else {
            "open a simulation (File menu, or drop files here)"
        }
    }

    /// The editor asks for the render it needs; the window wakes when the
    /// editor needs it (a coarse image to refine, a load's or an export's
    /// progress, playback). The session's workers, the loader, dialogs and
    /// a preset read wake the UI themselves when they have a result.
    fn end_frame(&mut self, ctx: &egui::Context, now: f64) {
        if let Some(seconds) = self.editor.update(now) {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(seconds));
        }
    }
}
