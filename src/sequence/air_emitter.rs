//! Air emitters: scene input that creates bubbles where the water does not
//! move by itself (DESIGN.md §4), e.g. a bubble column in a still pool.

use glam::Vec3;
use serde::{Deserialize, Deserializer, Serialize};

/// A region that turns droplets into bubbles at a rate.
///
/// One serde form for presets (`[[emitters]]` in TOML), scene.json
/// (`kanagawa.air_emitters`) and the built-in scenes' specs: `center`
/// ([x, y, z], or [x, y] in 2D, required), `radius`, `rate`, `air`,
/// `start` and an optional `end`; another missing key takes its default,
/// an unknown one is an error. Readers call [`validate`](Self::validate)
/// after parsing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AirEmitter {
    /// Centre of the spherical (circular in 2D) region, in simulation units.
    #[serde(deserialize_with = "xyz")]
    pub center: Vec3,
    /// Radius of the region.
    #[serde(default = "default_radius")]
    pub radius: f32,
    /// Bubbles emitted per second, for particles of the reference radius
    /// (`reference_radius`): a simulation with radius R gets
    /// (R_ref/R)² (2D) or (R_ref/R)³ (3D) times as many, each carrying the
    /// air of one of its particles, so the air emitted per second is the
    /// same at every resolution.
    #[serde(default = "default_rate")]
    pub rate: f32,
    /// Air of each new bubble, as a fraction of a particle's rest volume.
    #[serde(default = "default_air")]
    pub air: f32,
    /// Emission starts at this time (s).
    #[serde(default)]
    pub start: f32,
    /// Emission ends at this time (s); `f32::MAX` (the key left out): never.
    #[serde(default = "default_end", skip_serializing_if = "endless")]
    pub end: f32,
}

fn default_radius() -> f32 {
    AirEmitter::default().radius
}
fn default_rate() -> f32 {
    AirEmitter::default().rate
}
fn default_air() -> f32 {
    AirEmitter::default().air
}
fn default_end() -> f32 {
    AirEmitter::default().end
}

fn endless(end: &f32) -> bool {
    *end >= f32::MAX
}

/// [x, y, z], or [x, y] with z = 0.
fn xyz<'de, D: Deserializer<'de>>(d: D) -> Result<Vec3, D::Error> {
    let v = Vec::<f32>::deserialize(d)?;
    match v[..] {
        [x, y] => Ok(Vec3::new(x, y, 0.0)),
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(serde::de::Error::custom(format!(
            "`center` must be [x, y, z] (got {} numbers)",
            v.len()
        ))),
    }
}

/// An air emitter value out of range, naming the field (the readers add
/// the file and the emitter's number).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AirEmitterError {
    #[error("`center` must be three finite numbers")]
    Center,
    #[error("`radius` must be positive (got {radius})")]
    Radius { radius: f32 },
    #[error("`rate` must be 0 to 10000 bubbles per second (got {rate})")]
    Rate { rate: f32 },
    #[error("`air` must be above 0 and at most 4 (got {air})")]
    Air { air: f32 },
    #[error("`start` ({start}) must not be after `end` ({end})")]
    StartAfterEnd { start: f32, end: f32 },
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
    /// Checks the emitter's values; the error names the bad field.
    pub fn validate(&self) -> Result<(), AirEmitterError> {
        if !self.center.is_finite() {
            return Err(AirEmitterError::Center);
        }
        if !(self.radius > 0.0 && self.radius.is_finite()) {
            return Err(AirEmitterError::Radius {
                radius: self.radius,
            });
        }
        if !(self.rate >= 0.0 && self.rate <= 10_000.0) {
            return Err(AirEmitterError::Rate { rate: self.rate });
        }
        if !(self.air > 0.0 && self.air <= 4.0) {
            return Err(AirEmitterError::Air { air: self.air });
        }
        if self.start.is_nan() || self.end.is_nan() || self.end < self.start {
            return Err(AirEmitterError::StartAfterEnd {
                start: self.start,
                end: self.end,
            });
        }
        Ok(())
    }
}

/// The air emitters a run uses: the preset's, or the scene's (its
/// scene.json, or a built-in scene's) when the preset has none. The CLI,
/// the editor's document and the editor's loader all take them so.
pub fn emitters_in_use(preset: &[AirEmitter], scene: &[AirEmitter]) -> Vec<AirEmitter> {
    if preset.is_empty() {
        scene.to_vec()
    } else {
        preset.to_vec()
    }
}

#[cfg(test)]
mod in_use_tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_presets_emitters_win_over_the_scenes() {
        let at = |x: f32| AirEmitter {
            center: Vec3::new(x, 0.0, 0.0),
            ..AirEmitter::default()
        };
        assert_eq!(emitters_in_use(&[at(1.0)], &[at(2.0)]), vec![at(1.0)]);
        assert_eq!(emitters_in_use(&[], &[at(2.0)]), vec![at(2.0)]);
        assert!(emitters_in_use(&[], &[]).is_empty());
    }
}
