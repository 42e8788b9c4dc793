//! Round (or stretched) blobs: foam (Eq. 12) and the solid white bubbles of
//! 3D scenes (Eq. 11), with the droplet falloff of Eq. 4.

use glam::Vec3;

use super::profile::falloff;

/// A blob of visible radius `radius`, optionally stretched along `axis`
/// (an ellipsoid whose half-length along the axis is `radius · stretch`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    pub center: Vec3,
    /// Radius of the 0.5 contour (across the axis).
    pub radius: f32,
    /// k = 1 / h_iso: the field reaches zero at k·radius.
    pub k: f32,
    pub phi_max: f32,
    /// Unit stretch axis (zero for a round blob).
    pub axis: Vec3,
    /// Stretch factor along the axis (≥ 1).
    pub stretch: f32,
}

impl Blob {
    pub fn reach(&self) -> f32 {
        self.k * self.radius * self.stretch.max(1.0)
    }

    #[inline]
    pub fn evaluate(&self, q: Vec3) -> (f32, Vec3) {
        let offset = q - self.center;
        let inv = 1.0 / (self.k * self.radius);
        // Metric: shrink the component along the axis by the stretch.
        let along = self.axis.dot(offset);
        let squeeze = 1.0 / self.stretch.max(1.0);
        let metric = offset + self.axis * (along * (squeeze - 1.0));
        let h = metric.length() * inv;
        if h >= 1.0 {
            return (0.0, Vec3::ZERO);
        }
        let (value, slope) = falloff(h, self.phi_max);
        if h <= 0.0 {
            return (value, Vec3::ZERO);
        }
        // ∇h = Mᵀ M (q − c) / (|M (q − c)| k r); M is symmetric.
        let mm = metric + self.axis * (self.axis.dot(metric) * (squeeze - 1.0));
        (value, mm * (slope * inv * inv / h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contour_lies_at_the_radius_and_stretches_along_the_axis() {
        let blob = Blob {
            center: Vec3::ZERO,
            radius: 1.0,
            k: 2.0,
            phi_max: 1.0,
            axis: Vec3::X,
            stretch: 2.0,
        };
        assert!((blob.evaluate(Vec3::new(0.0, 1.0, 0.0)).0 - 0.5).abs() < 1e-5);
        assert!((blob.evaluate(Vec3::new(2.0, 0.0, 0.0)).0 - 0.5).abs() < 1e-5);
        let q = Vec3::new(0.7, 0.4, 0.2);
        let (_, g) = blob.evaluate(q);
        let e = 1e-3;
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            let fd = (blob.evaluate(q + axis * e).0 - blob.evaluate(q - axis * e).0) / (2.0 * e);
            assert!(
                (g.dot(axis) - fd).abs() < 1e-2,
                "{axis}: {} vs {fd}",
                g.dot(axis)
            );
        }
    }
}
