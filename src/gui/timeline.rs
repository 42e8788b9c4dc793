//! Playback state and the timeline: a scrubber with frame numbers and a
//! mark of which frames are computed, play / pause / loop, playback fps,
//! step ±1, Home / End, space to play.

use egui::{Color32, Pos2, Rect, Sense, Stroke, StrokeKind, Vec2};

/// Playback is plain data, changed through [`Playback::apply`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Playback {
    /// Index of the frame to show (0-based).
    pub frame: usize,
    pub playing: bool,
    pub looping: bool,
    pub fps: f32,
    #[serde(skip)]
    pub accumulated_secs: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            frame: 0,
            playing: false,
            looping: true,
            fps: 25.0,
            accumulated_secs: 0.0,
        }
    }
}

/// What the user asked of the timeline this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaybackCommand {
    TogglePlay,
    Step(i64),
    Home,
    End,
    Seek(usize),
}

impl Playback {
    pub fn apply(&mut self, command: PlaybackCommand, frames: usize) {
        let last = frames.saturating_sub(1);
        match command {
            PlaybackCommand::TogglePlay => {
                self.playing = !self.playing;
                if self.playing && self.frame >= last && !self.looping {
                    self.frame = 0;
                }
                self.accumulated_secs = 0.0;
            }
            PlaybackCommand::Step(d) => {
                self.playing = false;
                self.frame = (self.frame as i64 + d).clamp(0, last as i64) as usize;
            }
            PlaybackCommand::Home => self.frame = 0,
            PlaybackCommand::End => self.frame = last,
            PlaybackCommand::Seek(k) => self.frame = k.min(last),
        }
    }

    /// Advances by the elapsed time while playing; playback waits at the
    /// last ready frame while the state is still being computed.
    pub fn advance(&mut self, dt_secs: f64, frames: usize, ready: usize) {
        if !self.playing || frames == 0 {
            return;
        }
        self.accumulated_secs += dt_secs;
        let step = 1.0 / self.fps.max(0.1) as f64;
        while self.accumulated_secs >= step {
            self.accumulated_secs -= step;
            if self.frame + 1 >= frames {
                if self.looping && ready >= frames {
                    self.frame = 0;
                } else {
                    self.playing = self.looping;
                    self.accumulated_secs = 0.0;
                    break;
                }
            } else if self.frame + 1 < ready.max(1) {
                self.frame += 1;
            } else {
                self.accumulated_secs = 0.0; // wait for the state to catch up
                break;
            }
        }
    }
}

/// The scrubber: frame numbers, computed frames, the current frame.
/// Returns a seek command when clicked or dragged.
pub fn scrubber_ui(
    ui: &mut egui::Ui,
    current: usize,
    frames: usize,
    ready: usize,
    numbers: &[i64],
) -> Option<PlaybackCommand> {
    let height = 34.0;
    let (rect, response) = ui.allocate_exact_size(
        Vec2::new(ui.available_width(), height),
        Sense::click_and_drag(),
    );
    let response = response.on_hover_text("Drag to scrub; the bar shows which frames are computed");
    let painter = ui.painter_at(rect);
    let visuals = ui.visuals();
    painter.rect_filled(rect, 3.0, visuals.extreme_bg_color);
    if frames == 0 {
        return None;
    }
    let x_of = |k: f32| {
        rect.left()
            + 6.0
            + (rect.width() - 12.0)
                * if frames > 1 {
                    k / (frames - 1) as f32
                } else {
                    0.0
                }
    };
    // Computed frames.
    let track = Rect::from_min_max(
        Pos2::new(rect.left() + 6.0, rect.bottom() - 9.0),
        Pos2::new(rect.right() - 6.0, rect.bottom() - 5.0),
    );
    painter.rect_filled(track, 1.0, visuals.faint_bg_color);
    if ready > 0 {
        let done = Rect::from_min_max(
            track.min,
            Pos2::new(
                x_of((ready - 1) as f32).max(track.left() + 2.0),
                track.max.y,
            ),
        );
        painter.rect_filled(done, 1.0, Color32::from_rgb(70, 150, 90));
    }
    // Ticks with frame numbers.
    let spacing = (frames as f32 * 48.0 / rect.width()).ceil().max(1.0) as usize;
    let nice = [
        1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000, 10000,
    ]
    .into_iter()
    .find(|&s| s >= spacing)
    .unwrap_or(spacing);
    let text_color = visuals.weak_text_color();
    for k in (0..frames).step_by(nice) {
        let x = x_of(k as f32);
        painter.line_segment(
            [
                Pos2::new(x, rect.top() + 14.0),
                Pos2::new(x, rect.top() + 19.0),
            ],
            Stroke::new(1.0, text_color),
        );
        let label = numbers.get(k).copied().unwrap_or(k as i64).to_string();
        painter.text(
            Pos2::new(x, rect.top() + 2.0),
            egui::Align2::CENTER_TOP,
            label,
            egui::FontId::proportional(10.0),
            text_color,
        );
    }
    // The current frame.
    let x = x_of(current as f32);
    painter.rect_stroke(
        Rect::from_center_size(Pos2::new(x, rect.center().y + 4.0), Vec2::new(6.0, 22.0)),
        2.0,
        Stroke::new(2.0, visuals.selection.stroke.color),
        StrokeKind::Middle,
    );
    if (response.clicked() || response.dragged())
        && let Some(pos) = response.interact_pointer_pos()
    {
        let t = ((pos.x - rect.left() - 6.0) / (rect.width() - 12.0)).clamp(0.0, 1.0);
        let k = (t * (frames - 1) as f32).round() as usize;
        return Some(PlaybackCommand::Seek(k));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn playback_steps_loops_and_waits_for_the_state() {
        let mut p = Playback {
            fps: 10.0,
            ..Default::default()
        };
        p.apply(PlaybackCommand::TogglePlay, 5);
        p.advance(0.35, 5, 5);
        assert_eq!(p.frame, 3);
        p.advance(0.2, 5, 5);
        assert_eq!(p.frame, 0, "loops back");
        p.advance(0.5, 5, 2);
        assert_eq!(p.frame, 1, "waits at the last ready frame");
        p.apply(PlaybackCommand::Step(-3), 5);
        assert_eq!(p.frame, 0);
        assert!(!p.playing);
        p.apply(PlaybackCommand::End, 5);
        assert_eq!(p.frame, 4);
        p.looping = false;
        p.apply(PlaybackCommand::TogglePlay, 5);
        assert_eq!(p.frame, 0, "playing from the end restarts");
    }
}
