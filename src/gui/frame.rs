//! One frame of the editor: polling the workers, laying out the panels and
//! the viewport, persistence.

use std::path::PathBuf;

use super::inspect;
use super::source::InputSource;
use super::timeline::PlaybackCommand;
use super::viewport::{PlaneView, orbit_ui, viewport_ui};
use crate::params::Params;
use crate::sequence::Dimension;
use crate::session::OverlayData;

use super::app::EditorApp;

impl eframe::App for EditorApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.poll_loader(&ctx);
        self.poll_preset();
        if let Some(scan) = &self.user_presets_scan
            && let Ok(listed) = scan.try_recv()
        {
            match listed {
                Ok(list) => self.user_presets = list,
                Err(why) => self.errors.push(why),
            }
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
        self.log_activity(&ctx, now);

        egui::Panel::top("menu").show(ui, |ui| self.menu_ui(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_ui(ui));
        if !self.errors.is_empty() {
            egui::Panel::bottom("errors").show(ui, |ui| self.errors_ui(ui));
        }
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
                    // What the reader set aside or guessed (a scene.json it
                    // could not use, frames without ids, the folder it used).
                    for note in &info.warnings {
                        ui.label(egui::RichText::new(format!("note: {note}")).weak());
                    }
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
            // The opening view fits the scene; it follows the viewport's
            // size until the user pans or zooms it.
            if let Some((lo, hi)) = self.scene_bounds {
                let size = ui.available_size();
                let automatic = match (&self.view, &self.fitted_view) {
                    (None, _) => true,
                    (Some(view), Some((fitted, at))) => view == fitted && *at != size,
                    _ => false,
                };
                if automatic {
                    let view = PlaneView::fit(lo, hi, size);
                    self.view = Some(view);
                    self.fitted_view = Some((view, size));
                }
            }
            let empty = OverlayData::default();
            let overlay = self.shown.as_ref().map_or(&empty, |s| &s.overlay);
            let radius = self
                .session
                .as_ref()
                .map_or(0.01, |s| s.simulation().radius());
            let texture = self.viewport_texture();
            if self.doc.dimension() == Dimension::Three && self.space_bounds.is_some() {
                let (rect, orbit, dolly, reset) = orbit_ui(ui, texture, background);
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
                    texture,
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
                    } else if self.session.is_none() && !self.errors.is_empty() {
                        "nothing could be opened (see the error below): open a simulation \
                         from the File menu, or drop files here"
                    } else {
                        "open a simulation (File menu, or drop files here)"
                    });
                });
            }
        });
        if let Some(rect) = viewport_rect {
            let dragging = ctx.dragged_id().is_some() || ctx.input(|i| i.pointer.any_down());
            self.request_render(&ctx, rect, now, dragging);
            self.viewport_size = rect.size();
            self.viewport_rect = Some(rect);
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

    /// Closing the window stops every background job first: a load or a
    /// simulation is cancelled, an export is cancelled and cleans up its
    /// output (no partial file), the session's workers end.
    fn on_exit(&mut self) {
        self.shutdown(std::time::Duration::from_secs(5));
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
