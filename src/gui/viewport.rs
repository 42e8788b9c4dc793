//! The viewport: the stylized frame (a wgpu texture drawn by egui's wgpu
//! renderer) with zoom and pan in 2D, and the inspection overlays. Its
//! preview resolution is independent of the export resolution.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::Vec2 as WVec2;

use super::inspect::state_colour;
use crate::session::editor::PlaneView;
use crate::session::{Framing, OverlayData};

/// Where a world point is on the screen, in a viewport at `rect`.
pub(super) fn screen_of(view: &PlaneView, rect: Rect, p: WVec2) -> Pos2 {
    let c = WVec2::from_array(view.center);
    let d = (p - c) / view.units_per_point;
    Pos2::new(rect.center().x + d.x, rect.center().y - d.y)
}

/// The world point under a screen point, in a viewport at `rect`.
fn world_of(view: &PlaneView, rect: Rect, p: Pos2) -> WVec2 {
    let c = WVec2::from_array(view.center);
    c + WVec2::new(p.x - rect.center().x, rect.center().y - p.y) * view.units_per_point
}

/// The 3D viewport: the latest image, orbit (drag) and dolly (scroll)
/// changing the camera parameters; double-click resets the camera.
/// Returns (rect, yaw and pitch change in degrees, distance factor, reset).
pub fn orbit_ui(
    ui: &mut egui::Ui,
    texture: Option<egui::TextureId>,
    background: Color32,
) -> (Rect, Vec2, f32, bool) {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, background);
    if let Some(texture) = texture {
        painter.image(
            texture,
            rect,
            Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
            Color32::WHITE,
        );
    }
    let orbit = if response.dragged() {
        response.drag_delta() * 0.4
    } else {
        Vec2::ZERO
    };
    let mut dolly = 1.0;
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y + i.zoom_delta().ln() * 200.0);
        if scroll != 0.0 {
            dolly = (-scroll * 0.002).exp();
        }
    }
    (rect, orbit, dolly, response.double_clicked())
}

/// What the viewport shows and how it reacts.
pub struct ViewportOutput {
    pub rect: Rect,
    /// Asked to be fitted again (double-click).
    pub refit: bool,
}

/// Draws the latest image and the overlays; handles pan (drag), zoom
/// (scroll, around the pointer) and fit (double-click).
pub fn viewport_ui(
    ui: &mut egui::Ui,
    view: &mut PlaneView,
    texture: Option<egui::TextureId>,
    shown: Option<Framing>,
    overlay: &OverlayData,
    radius: f32,
    background: Color32,
) -> ViewportOutput {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, background);
    if response.dragged() {
        let d = response.drag_delta();
        view.center[0] -= d.x * view.units_per_point;
        view.center[1] += d.y * view.units_per_point;
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y + i.zoom_delta().ln() * 200.0);
        if scroll != 0.0 {
            let factor = (-scroll * 0.0025).exp();
            if let Some(pointer) = response.hover_pos() {
                let before = world_of(view, rect, pointer);
                view.units_per_point = (view.units_per_point * factor).clamp(1e-7, 1e4);
                let after = world_of(view, rect, pointer);
                view.center[0] += before.x - after.x;
                view.center[1] += before.y - after.y;
            }
        }
    }
    let refit = response.double_clicked();

    // The image where its world rectangle is now (it follows pan and zoom
    // until the next render arrives).
    if let (Some(texture), Some(Framing::Plane(world))) = (texture, shown) {
        let a = screen_of(view, rect, WVec2::new(world.min.x, world.max.y));
        let b = screen_of(view, rect, WVec2::new(world.max.x, world.min.y));
        painter.image(
            texture,
            Rect::from_two_pos(a, b),
            Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
            Color32::WHITE,
        );
    }
    let dot = (radius / view.units_per_point).clamp(1.0, 6.0);
    for (p, state) in &overlay.particles {
        painter.circle_filled(
            screen_of(view, rect, p.truncate()),
            dot,
            state_colour(*state),
        );
    }
    for skeleton in &overlay.skeletons {
        let points: Vec<Pos2> = skeleton
            .iter()
            .map(|p| screen_of(view, rect, p.truncate()))
            .collect();
        painter.add(egui::Shape::line(
            points,
            Stroke::new(1.5, Color32::from_rgb(255, 140, 0)),
        ));
    }
    ViewportOutput { rect, refit }
}
