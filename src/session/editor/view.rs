//! What the viewport frames, as policy rather than widget math: the 2D
//! camera ([`PlaneView`]) fitted to the scene the way `kanagawa render`
//! frames it, refitted while the user has not moved it, the 3D camera
//! orbited within the parameter table's ranges, and the export's framing.
//! Sizes are in the UI's points; nothing here knows of a window.

use glam::{Vec2, Vec3};

use crate::params::{ParamKind, Params};
use crate::render::View2D;
use crate::sequence::Dimension;
use crate::session::Framing;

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
    pub fn fit(min: Vec2, max: Vec2, size: Vec2) -> Self {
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
        let half = size * 0.5 * self.units_per_point;
        let c = Vec2::from_array(self.center);
        View2D {
            min: c - half,
            max: c + half,
        }
    }
}

/// The framing of the scene: its bounds, the 2D camera and how it was
/// fitted, the viewport's size.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Scene {
    /// The box of the particles (first, middle and last frames), if read.
    pub bounds: Option<(Vec3, Vec3)>,
    pub dimension: Dimension,
    pub view: Option<PlaneView>,
    /// The view as it was last fitted to the scene, and the viewport size
    /// it was fitted to: while the view is unchanged, a new size fits it
    /// again.
    pub fitted: Option<(PlaneView, Vec2)>,
    /// The viewport's size in points, once laid out.
    pub viewport: Option<Vec2>,
}

/// The viewport size an export frames before the viewport was laid out.
const UNLAID_VIEWPORT: Vec2 = Vec2::new(800.0, 600.0);

impl Default for Scene {
    fn default() -> Self {
        Self {
            bounds: None,
            dimension: Dimension::Two,
            view: None,
            fitted: None,
            viewport: None,
        }
    }
}

impl Scene {
    /// A newly opened simulation's scene: the view is fitted at the next
    /// viewport size.
    pub fn opened(
        bounds: Option<(Vec3, Vec3)>,
        dimension: Dimension,
        viewport: Option<Vec2>,
    ) -> Self {
        Self {
            bounds,
            dimension,
            view: None,
            fitted: None,
            viewport,
        }
    }

    /// The 2D bounds of the scene.
    pub fn plane_bounds(&self) -> Option<(Vec2, Vec2)> {
        self.bounds.map(|(lo, hi)| (lo.truncate(), hi.truncate()))
    }

    /// 3D: the box the camera frames (all frames' particles).
    pub fn space_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bounds.filter(|_| self.dimension == Dimension::Three)
    }

    /// The viewport is `size` points: the opening view fits the scene, and
    /// follows the size until the user pans or zooms it.
    pub fn resize(&mut self, size: Vec2) {
        self.viewport = Some(size);
        let Some((lo, hi)) = self.plane_bounds() else {
            return;
        };
        let automatic = match (&self.view, &self.fitted) {
            (None, _) => true,
            (Some(view), Some((fitted, at))) => view == fitted && *at != size,
            _ => false,
        };
        if automatic {
            let view = PlaneView::fit(lo, hi, size);
            self.view = Some(view);
            self.fitted = Some((view, size));
        }
    }

    /// What the preview frames: the 3D box, or the 2D view over the viewport.
    pub fn preview_framing(&self) -> Option<Framing> {
        match (self.dimension, &self.view, self.space_bounds()) {
            (Dimension::Three, _, Some((min, max))) => Some(Framing::Space { min, max }),
            (Dimension::Two, Some(view), _) => {
                Some(Framing::Plane(view.world_rect(self.viewport?)))
            }
            _ => None,
        }
    }

    /// The export's framing: the viewport's (2D, widened to the export's
    /// aspect) or the 3D camera's.
    pub fn export_framing(&self, width: u32, height: u32) -> Option<Framing> {
        match (self.dimension, &self.view, self.space_bounds()) {
            (Dimension::Three, _, Some((min, max))) => Some(Framing::Space { min, max }),
            (Dimension::Two, Some(view), _) => {
                let seen = view.world_rect(self.viewport.unwrap_or(UNLAID_VIEWPORT));
                Some(Framing::Plane(View2D::fit(
                    seen.min, seen.max, 0.0, width, height,
                )))
            }
            _ => None,
        }
    }

    /// Where a new air emitter starts: low in the middle of the scene.
    pub fn emitter_hint(&self) -> Vec3 {
        self.plane_bounds().map_or(Vec3::ZERO, |(lo, hi)| {
            Vec3::new(0.5 * (lo.x + hi.x), lo.y + 0.1 * (hi.y - lo.y), 0.0)
        })
    }
}

/// A move of the 3D camera: orbit (degrees of yaw and pitch), dolly (a
/// factor of the distance), or back to the defaults first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub yaw_degrees: f32,
    pub pitch_degrees: f32,
    pub dolly: f32,
    pub reset: bool,
}

impl Orbit {
    /// True when it changes nothing.
    pub fn is_still(&self) -> bool {
        self.yaw_degrees == 0.0 && self.pitch_degrees == 0.0 && self.dolly == 1.0 && !self.reset
    }

    /// Moves the camera of `params`: yaw wraps, pitch and distance stay
    /// within the parameter table's ranges.
    pub fn apply_to(&self, p: &mut Params) {
        if self.reset {
            let d = Params::defaults(Dimension::Three);
            (p.camera_yaw, p.camera_pitch, p.camera_distance) =
                (d.camera_yaw, d.camera_pitch, d.camera_distance);
        }
        p.camera_yaw = (p.camera_yaw - self.yaw_degrees).rem_euclid(360.0);
        if let Some((min, max)) = float_range("camera_pitch") {
            p.camera_pitch = (p.camera_pitch + self.pitch_degrees).clamp(min, max);
        }
        if let Some((min, max)) = float_range("camera_distance") {
            p.camera_distance = (p.camera_distance * self.dolly).clamp(min, max);
        }
    }
}

fn float_range(key: &str) -> Option<(f32, f32)> {
    match crate::params::spec(key)?.kind {
        ParamKind::Float { min, max, .. } => Some((min, max)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_opening_view_shows_what_render_frames_at_the_same_size() {
        // A wide tank and a tall column, in viewports of either shape.
        for (lo, hi) in [
            (Vec2::new(-1.6, -0.06), Vec2::new(1.6, 1.7)),
            (Vec2::new(0.0, 0.0), Vec2::new(0.4, 1.3)),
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

    #[test]
    fn the_view_follows_the_viewport_until_the_user_moves_it() {
        let bounds = (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.0));
        let mut scene = Scene::opened(Some(bounds), Dimension::Two, None);
        assert_eq!(scene.view, None, "fitted at the first layout");
        scene.resize(Vec2::new(400.0, 300.0));
        let small = scene.view.unwrap();
        scene.resize(Vec2::new(800.0, 600.0));
        let large = scene.view.unwrap();
        assert!(large.units_per_point < small.units_per_point, "refitted");
        // Panned: a new size keeps the user's view.
        let panned = PlaneView {
            center: [5.0, 5.0],
            ..large
        };
        scene.view = Some(panned);
        scene.resize(Vec2::new(640.0, 480.0));
        assert_eq!(scene.view, Some(panned));
    }

    #[test]
    fn orbiting_wraps_the_yaw_and_keeps_pitch_and_distance_in_range() {
        let mut p = Params::defaults(Dimension::Three);
        Orbit {
            yaw_degrees: p.camera_yaw + 370.0,
            pitch_degrees: 500.0,
            dolly: 1e6,
            reset: false,
        }
        .apply_to(&mut p);
        assert!((0.0..360.0).contains(&p.camera_yaw));
        assert_eq!((p.camera_pitch, p.camera_distance), (90.0, 20.0));
        Orbit {
            yaw_degrees: 0.0,
            pitch_degrees: 0.0,
            dolly: 1.0,
            reset: true,
        }
        .apply_to(&mut p);
        let d = Params::defaults(Dimension::Three);
        assert_eq!(p.camera_pitch, d.camera_pitch);
        assert_eq!(p.camera_distance, d.camera_distance);
    }
}
