//! A/B compare in the viewport: B's image over the right of A's, cut at a
//! divider that drags along the width, each side named.

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, Vec2};

use super::app::EditorApp;
use super::preview::upload;
use crate::session::Command;

/// B drawn over the viewport `rect` right of the divider at `split` (a
/// share of the width): its texture at `image_rect` (on screen), the
/// divider with its handle, and the two sides' names. Returns the new
/// split while the divider is dragged.
pub fn compare_ui(
    ui: &mut egui::Ui,
    rect: Rect,
    texture: Option<egui::TextureId>,
    image_rect: Rect,
    split: f32,
    label: &str,
    background: Color32,
) -> Option<f32> {
    let x = rect.left() + split * rect.width();
    let right = Rect::from_min_max(Pos2::new(x, rect.top()), rect.max);
    let painter = ui.painter_at(right);
    painter.rect_filled(right, 0.0, background);
    if let Some(texture) = texture {
        painter.image(
            texture,
            image_rect,
            Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
            Color32::WHITE,
        );
    }
    // The divider: a line with a handle that drags (over the viewport's
    // own pan or orbit).
    let handle = Rect::from_center_size(
        Pos2::new(x, rect.center().y),
        Vec2::new(14.0, rect.height()),
    );
    let response = ui
        .interact(
            handle,
            ui.make_persistent_id("compare-divider"),
            Sense::drag(),
        )
        .on_hover_cursor(egui::CursorIcon::ResizeHorizontal)
        .on_hover_text("Drag to move the divider: A (the current values) left, B right");
    response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::accesskit::Role::Splitter, true, "compare divider")
    });
    let painter = ui.painter_at(rect);
    let active = response.hovered() || response.dragged();
    painter.line_segment(
        [Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())],
        Stroke::new(if active { 3.0 } else { 2.0 }, Color32::WHITE),
    );
    painter.circle(
        Pos2::new(x, rect.center().y),
        7.0,
        Color32::from_black_alpha(160),
        Stroke::new(2.0, Color32::WHITE),
    );
    let tag = |pos: Pos2, align: Align2, text: &str| {
        let galley =
            painter.layout_no_wrap(text.to_string(), FontId::proportional(13.0), Color32::WHITE);
        let at = align.anchor_size(pos, galley.size());
        painter.rect_filled(at.expand(4.0), 3.0, Color32::from_black_alpha(140));
        painter.galley(at.min, galley, Color32::WHITE);
    };
    tag(
        rect.left_top() + Vec2::new(8.0, 8.0),
        Align2::LEFT_TOP,
        "A · current",
    );
    tag(
        rect.right_top() + Vec2::new(-8.0, 8.0),
        Align2::RIGHT_TOP,
        &format!("B · {label}"),
    );
    if response.dragged()
        && let Some(p) = response.interact_pointer_pos()
    {
        return Some(((p.x - rect.left()) / rect.width()).clamp(0.0, 1.0));
    }
    None
}

impl EditorApp {
    /// B's newest image uploaded as the compare texture.
    pub(super) fn show_compare_render(&mut self, ctx: &egui::Context) {
        let Some(result) = self.editor.compare().and_then(|c| c.shown()) else {
            return;
        };
        upload(ctx, &mut self.compare_texture, "compare", &result.image);
    }

    /// B over the viewport at `rect`, B's image at `image_rect`.
    pub(super) fn compare_overlay_ui(&mut self, ui: &mut egui::Ui, rect: Rect, image_rect: Rect) {
        let Some(compare) = self.editor.compare() else {
            return;
        };
        let background = {
            let c = compare.params().background.0;
            Color32::from_rgb(c[0], c[1], c[2])
        };
        let texture = compare
            .shown()
            .and(self.compare_texture.as_ref())
            .map(|t| t.id());
        let (split, label) = (compare.split(), compare.label().to_string());
        if let Some(split) = compare_ui(ui, rect, texture, image_rect, split, &label, background) {
            self.command(Command::SetCompareSplit(split));
        }
    }
}
