//! Air emitters: scene input that creates bubbles where the water does not
//! move by itself (DESIGN.md §4), e.g. a bubble column in a still pool.

use glam::Vec3;

/// A region that turns droplets into bubbles at a rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirEmitter {
    /// Centre of the spherical (circular in 2D) region, in simulation units.
    pub center: Vec3,
    /// Radius of the region.
    pub radius: f32,
    /// Bubbles emitted per second, for particles of the reference radius
    /// (`reference_radius`): a simulation with radius R gets
    /// (R_ref/R)² (2D) or (R_ref/R)³ (3D) times as many, each carrying the
    /// air of one of its particles, so the air emitted per second is the
    /// same at every resolution.
    pub rate: f32,
    /// Air of each new bubble, as a fraction of a particle's rest volume.
    pub air: f32,
    /// Emission starts at this time (s).
    pub start: f32,
    /// Emission ends at this time (s).
    pub end: f32,
}

impl Default for AirEmitter {
    fn default() -> Self {
        Self {
            center: Vec3::ZERO,
            radius: 0.05,
            rate: 5.0,
            air: 0.8,
            start: 0.0,
            end: f32::MAX,
        }
    }
}

impl AirEmitter {
    pub fn contains(&self, p: Vec3) -> bool {
        (p - self.center).length_squared() <= self.radius * self.radius
    }
    pub fn active_at(&self, time: f32) -> bool {
        time >= self.start && time < self.end
    }
    /// Checks the emitter's values; the message names the bad field.
    pub fn validate(&self) -> Result<(), String> {
        if !self.center.is_finite() {
            return Err("`center` must be three finite numbers".into());
        }
        if !(self.radius > 0.0 && self.radius.is_finite()) {
            return Err(format!("`radius` must be positive (got {})", self.radius));
        }
        if !(self.rate >= 0.0 && self.rate <= 10_000.0) {
            return Err(format!(
                "`rate` must be 0 to 10000 bubbles per second (got {})",
                self.rate
            ));
        }
        if !(self.air > 0.0 && self.air <= 4.0) {
            return Err(format!(
                "`air` must be above 0 and at most 4 (got {})",
                self.air
            ));
        }
        if self.start.is_nan() || self.end.is_nan() || self.end < self.start {
            return Err(format!(
                "`start` ({}) must not be after `end` ({})",
                self.start, self.end
            ));
        }
        Ok(())
    }
}
