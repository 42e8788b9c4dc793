//! The timeline (playback, scrubber, plot) and the status bar.

use super::timeline::{PlaybackCommand, scrubber_ui};

use super::app::EditorApp;

impl EditorApp {
    pub(super) fn timeline_ui(&mut self, ui: &mut egui::Ui, frames: usize, ready: usize) {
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

    pub(super) fn status_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let mut cancel = false;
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
                    cancel = true;
                }
            }
            if cancel {
                self.cancel_loading();
            } else if let Some(notice) = &self.notice {
                ui.label(egui::RichText::new(notice).weak());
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
                let memory = session.state_memory();
                let mb = |bytes: usize| bytes as f64 / (1 << 20) as f64;
                ui.label(
                    egui::RichText::new(format!(
                        "state {:.0}/{:.0} MB",
                        mb(memory.used),
                        mb(memory.budget)
                    ))
                    .weak(),
                )
                .on_hover_text(if memory.interval > 1 {
                    format!(
                        "The visual state keeps a checkpoint every {} frames ({} in all) \
                         and the recent frames; others are computed again when shown.",
                        memory.interval, memory.checkpoints
                    )
                } else {
                    "Every computed frame's visual state is kept.".to_string()
                });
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
                    ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
                }
            }
        });
    }

    /// The last error, whole (wrapped: a long one is never cut off at the
    /// window's edge), above the status bar while there is one.
    pub(super) fn errors_ui(&mut self, ui: &mut egui::Ui) {
        let Some(error) = self.errors.last() else {
            return;
        };
        let mut dismiss = false;
        ui.horizontal(|ui| {
            dismiss = ui.small_button("dismiss").clicked();
            if self.errors.len() > 1 {
                ui.label(
                    egui::RichText::new(format!("(and {} earlier)", self.errors.len() - 1)).weak(),
                );
            }
            ui.add(
                egui::Label::new(egui::RichText::new(error).color(egui::Color32::LIGHT_RED)).wrap(),
            );
        });
        if dismiss {
            self.errors.pop();
        }
    }
}
