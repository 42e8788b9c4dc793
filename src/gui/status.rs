//! The timeline (playback, scrubber, plot) and the status bar.

use super::timeline::scrubber_ui;
use crate::session::{Command, PlaybackCommand};

use super::app::EditorApp;

impl EditorApp {
    pub(super) fn timeline_ui(&mut self, ui: &mut egui::Ui) {
        let (frames, ready) = (self.editor.frames(), self.editor.ready_frames());
        let numbers: Vec<i64> = self
            .editor
            .session()
            .map(|s| s.simulation().info().frame_numbers.clone())
            .unwrap_or_default();
        let playback = self.editor.playback().clone();
        let mut commands = Vec::new();
        ui.horizontal(|ui| {
            for (text, hover, command) in [
                ("|<", "first frame (Home)", PlaybackCommand::Home),
                ("<", "previous frame (Left)", PlaybackCommand::Step(-1)),
                (
                    if playback.playing { "pause" } else { "play" },
                    "play / pause (space)",
                    PlaybackCommand::TogglePlay,
                ),
                (">", "next frame (Right)", PlaybackCommand::Step(1)),
                (">|", "last frame (End)", PlaybackCommand::End),
            ] {
                if ui.button(text).on_hover_text(hover).clicked() {
                    commands.push(command);
                }
            }
            let mut looping = playback.looping;
            if ui.checkbox(&mut looping, "loop").changed() {
                commands.push(PlaybackCommand::SetLooping(looping));
            }
            let mut fps = playback.fps;
            if ui
                .add(
                    egui::DragValue::new(&mut fps)
                        .range(1.0..=120.0)
                        .speed(0.2)
                        .suffix(" fps"),
                )
                .changed()
            {
                commands.push(PlaybackCommand::SetFps(fps));
            }
            let number = numbers
                .get(playback.frame)
                .copied()
                .unwrap_or(playback.frame as i64);
            ui.label(format!("frame {number}  ({}/{frames})", playback.frame + 1));
        });
        let keys = self.editor.params().keys.frames();
        commands.extend(scrubber_ui(
            ui,
            playback.frame,
            frames,
            ready,
            &numbers,
            &keys,
        ));
        for command in commands {
            self.command(Command::Playback(command));
        }
    }

    pub(super) fn status_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let mut cancel = false;
            if let Some(loader) = self.editor.loader() {
                let (done, total) = loader.progress();
                let message = loader.message();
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
                self.command(Command::CancelLoading);
            } else if let Some(notice) = self.editor.notice() {
                ui.label(egui::RichText::new(notice).weak());
            }
            if let Some(session) = self.editor.session() {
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
                if let Some(shown) = self.editor.shown() {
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
        let errors = self.editor.errors();
        let Some(error) = errors.last() else {
            return;
        };
        let mut dismiss = false;
        ui.horizontal(|ui| {
            dismiss = ui.small_button("dismiss").clicked();
            if errors.len() > 1 {
                ui.label(egui::RichText::new(format!("(and {} earlier)", errors.len() - 1)).weak());
            }
            ui.add(
                egui::Label::new(egui::RichText::new(error).color(egui::Color32::LIGHT_RED)).wrap(),
            );
        });
        if dismiss {
            self.command(Command::DismissError);
        }
    }
}
