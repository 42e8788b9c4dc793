//! The timeline's scrubber: frame numbers, a mark of which frames are
//! computed, the frames that hold keys, the current frame. Playback itself is the editor's
//! ([`crate::session::Playback`]).

use egui::{Color32, Pos2, Rect, Sense, Stroke, StrokeKind, Vec2};

use super::keys_ui::key_mark;
use crate::session::PlaybackCommand;

/// The scrubber: frame numbers, computed frames, the current frame.
/// Returns a seek command when clicked or dragged.
pub fn scrubber_ui(
    ui: &mut egui::Ui,
    current: usize,
    frames: usize,
    ready: usize,
    numbers: &[i64],
    keys: &[i64],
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
    // The frames that hold a key (params::keys), as small diamonds.
    for n in keys {
        let Some(k) = numbers.iter().position(|m| m == n) else {
            continue;
        };
        key_mark(
            &painter,
            Pos2::new(x_of(k as f32), rect.bottom() - 6.0),
            4.0,
            Some(visuals.selection.bg_fill),
            Stroke::new(1.0, visuals.strong_text_color()),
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
