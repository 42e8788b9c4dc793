//! The orbit camera of 3D scenes: a target, yaw and pitch around it, a
//! distance and a vertical field of view; perspective projection.
//!
//! View space is right-handed with the camera at its origin looking down
//! −z and +y up (as glam's `look_at_rh` and WGSL pipelines expect), so the
//! GPU preview can take `view_from_world` and `clip_from_view` as they are.

use glam::{Mat4, Vec3};

use crate::params::Params;

/// An orbit camera. Yaw turns around the world's up axis (+y): at yaw 0
/// the camera sits on the +z side of the target looking along −z (the view
/// of a 2D scene); positive yaw moves it towards +x. Pitch raises it above
/// the target (positive: looking down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    pub yaw_deg: f32,
    pub pitch_deg: f32,
    /// Distance from the target to the eye, in scene units.
    pub distance: f32,
    /// Vertical field of view.
    pub fov_y_deg: f32,
}

/// A ray from the eye through a pixel: origin and unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub direction: Vec3,
}

impl Ray {
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }
}

impl Camera {
    /// Unit vector from the target towards the eye.
    pub fn backward(&self) -> Vec3 {
        let (yaw, pitch) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        Vec3::new(
            yaw.sin() * pitch.cos(),
            pitch.sin(),
            yaw.cos() * pitch.cos(),
        )
    }

    pub fn eye(&self) -> Vec3 {
        self.target + self.backward() * self.distance
    }

    /// The camera's axes in world space: (right, up, backward). Right comes
    /// from the yaw alone, so the basis stays defined looking straight down.
    pub fn axes(&self) -> (Vec3, Vec3, Vec3) {
        let yaw = self.yaw_deg.to_radians();
        let right = Vec3::new(yaw.cos(), 0.0, -yaw.sin());
        let backward = self.backward();
        let up = backward.cross(right).normalize();
        (right, up, backward)
    }

    /// View space → world space (columns: right, up, backward, eye).
    pub fn world_from_view(&self) -> Mat4 {
        let (right, up, backward) = self.axes();
        Mat4::from_cols(
            right.extend(0.0),
            up.extend(0.0),
            backward.extend(0.0),
            self.eye().extend(1.0),
        )
    }

    /// World space → view space.
    pub fn view_from_world(&self) -> Mat4 {
        self.world_from_view().inverse()
    }

    /// View space → clip space (right-handed view, depth 0..1 and y up as
    /// WebGPU expects), for the GPU path.
    pub fn clip_from_view(&self, aspect: f32, near: f32, far: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y_deg.to_radians(), aspect, near, far)
    }

    /// The ray through the centre of pixel (x, y) of a `width`×`height`
    /// image (row 0 at the top); fractional pixel positions are allowed.
    #[inline]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> Ray {
        let (right, up, backward) = self.axes();
        let tan = (0.5 * self.fov_y_deg.to_radians()).tan();
        let aspect = width as f32 / height.max(1) as f32;
        let u = (2.0 * (x + 0.5) / width as f32 - 1.0) * tan * aspect;
        let v = (1.0 - 2.0 * (y + 0.5) / height as f32) * tan;
        Ray {
            origin: self.eye(),
            direction: (right * u + up * v - backward).normalize(),
        }
    }

    /// Projects a world point to pixel coordinates (x right, y down) and its
    /// depth along the view axis; `None` behind the eye.
    pub fn project(&self, p: Vec3, width: u32, height: u32) -> Option<(f32, f32, f32)> {
        let (right, up, backward) = self.axes();
        let d = p - self.eye();
        let depth = -d.dot(backward);
        if depth <= 0.0 {
            return None;
        }
        let tan = (0.5 * self.fov_y_deg.to_radians()).tan();
        let aspect = width as f32 / height.max(1) as f32;
        let u = d.dot(right) / (depth * tan * aspect);
        let v = d.dot(up) / (depth * tan);
        Some((
            0.5 * (u + 1.0) * width as f32 - 0.5,
            0.5 * (1.0 - v) * height as f32 - 0.5,
            depth,
        ))
    }

    /// This camera moved along its viewing direction to the smallest
    /// distance from which every corner of the box [min, max] is in view,
    /// times `distance_factor` (1: the box just fits; larger: further away).
    pub fn fit(self, min: Vec3, max: Vec3, distance_factor: f32, aspect: f32) -> Self {
        let mut camera = self;
        let (target, fov_y_deg) = (camera.target, camera.fov_y_deg);
        let (right, up, backward) = camera.axes();
        let tan_y = (0.5 * fov_y_deg.to_radians()).tan();
        let tan_x = tan_y * aspect;
        // A corner c (relative to the target) is in view from distance D when
        // |c·right| ≤ (D − c·backward) tan_x, and likewise vertically.
        let mut fit = 0.0f32;
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { min.x } else { max.x },
                if k & 2 == 0 { min.y } else { max.y },
                if k & 4 == 0 { min.z } else { max.z },
            ) - target;
            let need = (corner.dot(right).abs() / tan_x).max(corner.dot(up).abs() / tan_y)
                + corner.dot(backward);
            fit = fit.max(need);
        }
        let size = (max - min).length().max(1e-6);
        camera.distance = fit.max(0.05 * size) * distance_factor;
        camera
    }

    /// The camera the look parameters ask for, framing the box [min, max]:
    /// `camera_target` is a position inside the box (0 to 1 per axis),
    /// `camera_distance` a multiple of the distance at which the box fits.
    pub fn from_params(p: &Params, min: Vec3, max: Vec3, width: u32, height: u32) -> Self {
        let target = min + (max - min) * Vec3::from_array(p.camera_target);
        Camera {
            target,
            yaw_deg: p.camera_yaw,
            pitch_deg: p.camera_pitch,
            distance: 1.0,
            fov_y_deg: p.camera_fov,
        }
        .fit(
            min,
            max,
            p.camera_distance,
            width as f32 / height.max(1) as f32,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_and_projection_agree_and_the_box_fits() {
        let camera = Camera {
            target: Vec3::new(1.0, 0.5, -0.2),
            yaw_deg: 30.0,
            pitch_deg: 25.0,
            distance: 4.0,
            fov_y_deg: 40.0,
        };
        let (w, h) = (320, 180);
        let ray = camera.ray(40.0, 150.0, w, h);
        let p = ray.at(3.0);
        let (x, y, _) = camera.project(p, w, h).unwrap();
        assert!(
            (x - 40.0).abs() < 1e-3 && (y - 150.0).abs() < 1e-3,
            "{x} {y}"
        );
        // The centre pixel ray points at the target.
        let centre = camera.ray(w as f32 / 2.0 - 0.5, h as f32 / 2.0 - 0.5, w, h);
        let to_target = (camera.target - camera.eye()).normalize();
        assert!(centre.direction.dot(to_target) > 0.99999);
        // world_from_view maps the view origin to the eye and −z to forward.
        let m = camera.world_from_view();
        assert!((m.transform_point3(Vec3::ZERO) - camera.eye()).length() < 1e-5);
        assert!((m.transform_vector3(-Vec3::Z) - to_target).length() < 1e-5);
        assert!(
            (camera.view_from_world().transform_point3(camera.eye())).length() < 1e-4,
            "inverse"
        );
        // Looking straight down keeps a valid basis.
        let down = Camera {
            pitch_deg: 90.0,
            ..camera
        };
        let (r, u, b) = down.axes();
        assert!(r.is_finite() && u.is_finite() && (b - Vec3::Y).length() < 1e-5);

        let (lo, hi) = (Vec3::new(-1.0, 0.0, -0.5), Vec3::new(1.5, 1.0, 0.5));
        let fit = Camera {
            target: 0.5 * (lo + hi),
            yaw_deg: -35.0,
            pitch_deg: 20.0,
            distance: 1.0,
            fov_y_deg: 40.0,
        }
        .fit(lo, hi, 1.0, 16.0 / 9.0);
        let (mut x0, mut x1, mut y0, mut y1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
        for k in 0..8 {
            let c = Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            let (x, y, _) = fit.project(c, 1600, 900).unwrap();
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        assert!(x0 >= -0.6 && y0 >= -0.6 && x1 <= 1599.6 && y1 <= 899.6);
        // It fits tightly along one axis at least.
        assert!(x0 < 2.0 || y0 < 2.0 || x1 > 1597.0 || y1 > 897.0);
    }
}
