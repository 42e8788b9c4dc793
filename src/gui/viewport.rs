//! The viewport: the stylized frame (a wgpu texture drawn by egui's wgpu
//! renderer) with zoom and pan in 2D, and the inspection overlays. Its
//! preview resolution is independent of the export resolution.

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};
use glam::Vec2 as WVec2;

use super::inspect::state_colour;
use crate::render::View2D;
use crate::session::{Framing, OverlayData};

/// The 2D camera: a centre in world units and a zoom.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlaneView {
    pub center: [f32; 2],
    /// World units per screen point.
    pub units_per_point: f32,
}

impl PlaneView {
    /// Frames a box of particles (grown by 2R, as
    /// [`crate::pipeline::particle_bounds`] gives it) in a screen rectangle
    /// of `size` points as `kanagawa render` frames it in an image of that
    /// size ([`crate::pipeline::plane_view_of`]).
    pub fn fit(min: WVec2, max: WVec2, size: Vec2) -> Self {
        let (w, h) = (size.x.max(1.0), size.y.max(1.0));
        let view = crate::pipeline::plane_view_of(min, max, w.round() as u32, h.round() as u32);
        Self::showing(view, w)
    }

    /// The camera that shows `view` across a width of `width` points.
    pub fn showing(view: View2D, width: f32) -> Self {
        let c = 0.5 * (view.min + view.max);
        Self {
            center: [c.x, c.y],
            units_per_point: (view.max.x - view.min.x) / width.max(1.0),
        }
    }

    /// The world rectangle seen in a screen rectangle of `size` points.
    pub fn world_rect(&self, size: Vec2) -> View2D {
        let half = WVec2::new(size.x, size.y) * 0.5 * self.units_per_point;
        let c = WVec2::from_array(self.center);
        View2D {
            min: c - half,
            max: c + half,
        }
    }

    fn screen_of(self, rect: Rect, p: WVec2) -> Pos2 {
        let c = WVec2::from_array(self.center);
        let d = (p - c) / self.units_per_point;
        Pos2::new(rect.center().x + d.x, rect.center().y - d.y)
    }

    fn world_of(self, rect: Rect, p: Pos2) -> WVec2 {
        let c = WVec2::from_array(self.center);
        c + WVec2::new(p.x - rect.center().x, rect.center().y - p.y) * self.units_per_point
    }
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
                let before = view.world_of(rect, pointer);
                view.units_per_point = (view.units_per_point * factor).clamp(1e-7, 1e4);
                let after = view.world_of(rect, pointer);
                view.center[0] += before.x - after.x;
                view.center[1] += before.y - after.y;
            }
        }
    }
    let refit = response.double_clicked();

    // The image where its world rectangle is now (it follows pan and zoom
    // until the next render arrives).
    if let (Some(texture), Some(Framing::Plane(world))) = (texture, shown) {
        let a = view.screen_of(rect, WVec2::new(world.min.x, world.max.y));
        let b = view.screen_of(rect, WVec2::new(world.max.x, world.min.y));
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
            view.screen_of(rect, p.truncate()),
            dot,
            state_colour(*state),
        );
    }
    for skeleton in &overlay.skeletons {
        let points: Vec<Pos2> = skeleton
            .iter()
            .map(|p| view.screen_of(rect, p.truncate()))
            .collect();
        painter.add(egui::Shape::line(
            points,
            Stroke::new(1.5, Color32::from_rgb(255, 140, 0)),
        ));
    }
    ViewportOutput { rect, refit }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_opening_view_shows_what_render_frames_at_the_same_size() {
        // A wide tank and a tall column, in viewports of either shape.
        for (lo, hi) in [
            (WVec2::new(-1.6, -0.06), WVec2::new(1.6, 1.7)),
            (WVec2::new(0.0, 0.0), WVec2::new(0.4, 1.3)),
        ] {
            for size in [Vec2::new(904.0, 655.0), Vec2::new(1280.0, 720.0)] {
                let seen = PlaneView::fit(lo, hi, size).world_rect(size);
                let rendered = crate::pipeline::plane_view_of(lo, hi, size.x as u32, size.y as u32);
                assert!(
                    (seen.min - rendered.min).abs().max_element() < 1e-5
                        && (seen.max - rendered.max).abs().max_element() < 1e-5,
                    "{seen:?} vs {rendered:?}"
                );
                assert!(seen.min.cmple(lo).all() && seen.max.cmpge(hi).all());
            }
        }
    }
}
