//! Liquid emitters: a continuous jet (a nozzle) or drops released at a
//! rate, both seeded and deterministic.
//!
//! A jet emits one row of particles (2D: a line across the nozzle of
//! `width`; 3D: the lattice points of a disc of diameter `width`) each time
//! the previous row has moved one spacing 2R away, i.e. `speed / 2R` rows
//! per second, as SPlisHSPlasH's box emitter does; each row starts where
//! it would be had it left the nozzle exactly on time. `jitter` perturbs
//! each row's velocity (relative magnitude, and direction by the same
//! fraction of a radian) so the jet breaks up as a real fountain does.
//!
//! Drops release a disc (2D) or ball (3D) of diameter `width` about `rate`
//! times per second (intervals uniformly 0.5–1.5 × 1/rate), centred at a
//! random offset of up to ±spread/2 across the direction.
//!
//! A slot already occupied by liquid (closer than 1.5R to a particle) is
//! skipped, so falling liquid can land on a nozzle without exploding.
//! Emission stops at the solver's particle budget.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::SolverError;
use crate::sequence::Dimension;
use crate::util::XorShift;

/// What an emitter releases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum EmitterKind {
    /// A continuous jet; its rate is `speed / 2R` rows per second.
    Jet,
    /// Drops: `rate` per second, centred up to `spread / 2` across.
    Drops { rate: f32, spread: f32 },
}

/// A source of liquid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Emitter {
    /// Centre of the nozzle (or of the drop release line / square).
    pub position: Vec3,
    /// Direction of the emitted velocity (normalised on use).
    pub direction: Vec3,
    /// Emitted speed (m/s).
    pub speed: f32,
    /// Nozzle width (2D) or diameter (3D); drop diameter for drops.
    pub width: f32,
    pub kind: EmitterKind,
    /// Relative random perturbation of each row's velocity.
    pub jitter: f32,
    /// Emission starts at this time (s).
    pub start: f32,
    /// Emission ends at this time (s).
    pub end: f32,
}

impl Emitter {
    /// Liquid volume (area in 2D) this emitter releases over `seconds`
    /// (the expected value for drops).
    pub fn expected_volume(&self, seconds: f32, dimension: Dimension) -> f32 {
        let t = (seconds.min(self.end) - self.start).max(0.0);
        match (self.kind, dimension) {
            (EmitterKind::Jet, Dimension::Two) => self.width * self.speed * t,
            (EmitterKind::Jet, Dimension::Three) => {
                std::f32::consts::PI * 0.25 * self.width * self.width * self.speed * t
            }
            (EmitterKind::Drops { rate, .. }, Dimension::Two) => {
                std::f32::consts::PI * 0.25 * self.width * self.width * rate * t
            }
            (EmitterKind::Drops { rate, .. }, Dimension::Three) => {
                std::f32::consts::PI / 6.0 * self.width.powi(3) * rate * t
            }
        }
    }

    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.position.is_finite() && self.direction.is_finite())
            || self.direction.length() < 1e-6
        {
            return Err(SolverError::EmitterPlacement);
        }
        if !(self.speed > 0.0 && self.speed.is_finite()) {
            return Err(SolverError::EmitterSpeed { speed: self.speed });
        }
        if !(self.width > 0.0 && self.width.is_finite()) {
            return Err(SolverError::EmitterWidth { width: self.width });
        }
        if let EmitterKind::Drops { rate, spread } = self.kind
            && !(rate > 0.0 && rate.is_finite() && spread >= 0.0)
        {
            return Err(SolverError::DropRate { rate, spread });
        }
        if self.end.is_nan() || self.start.is_nan() || self.end < self.start {
            return Err(SolverError::EmitterStartAfterEnd);
        }
        Ok(())
    }
}

/// An emitter while the solver runs: when it fires next, its random state.
#[derive(Debug, Clone)]
pub(crate) struct EmitterState {
    pub spec: Emitter,
    next: f64,
    rng: XorShift,
    /// Out of budget: nothing more is emitted.
    pub done: bool,
}

/// Two unit vectors perpendicular to `d` (and to each other).
fn perpendiculars(d: Vec3, dimension: Dimension) -> (Vec3, Vec3) {
    match dimension {
        Dimension::Two => (Vec3::new(-d.y, d.x, 0.0), Vec3::ZERO),
        Dimension::Three => {
            let a = if d.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
            let u = d.cross(a).normalize();
            (u, d.cross(u))
        }
    }
}

/// Offsets of lattice points (spacing `s`) within a disc / ball of
/// diameter `width` spanned by the given axes.
fn lattice_offsets(axes: &[Vec3], width: f32, s: f32) -> Vec<Vec3> {
    let n = ((width / s).round() as i32).max(1);
    let half = (n - 1) as f32 * 0.5;
    let r2 = (n as f32 * 0.5 * s).powi(2) * 1.0001;
    let mut out = Vec::new();
    let range = |k: usize| if k < axes.len() { n } else { 1 };
    for c in 0..range(2) {
        for b in 0..range(1) {
            for a in 0..range(0) {
                let idx = [a, b, c];
                let mut o = Vec3::ZERO;
                for (k, axis) in axes.iter().enumerate() {
                    o += *axis * ((idx[k] as f32 - half) * s);
                }
                if axes.len() == 1 || o.length_squared() <= r2 {
                    out.push(o);
                }
            }
        }
    }
    out
}

impl EmitterState {
    pub fn new(spec: Emitter, seed: u64, index: usize) -> Self {
        Self {
            spec,
            next: spec.start as f64,
            rng: XorShift::new(seed ^ (0xA5A5_0000 + index as u64 * 7919)),
            done: false,
        }
    }

    /// Particles (position, velocity) this emitter releases by time `t`,
    /// at most `budget` of them; `occupied` says whether a slot is taken.
    pub fn emit(
        &mut self,
        t: f64,
        radius: f32,
        dimension: Dimension,
        budget: usize,
        occupied: &dyn Fn(Vec3) -> bool,
    ) -> Vec<(Vec3, Vec3)> {
        let mut out = Vec::new();
        if self.done {
            return out;
        }
        let e = self.spec;
        let s = 2.0 * radius;
        let dir = e.direction.normalize();
        let (u, w) = perpendiculars(dir, dimension);
        while t >= self.next && self.next < e.end as f64 {
            let late = (t - self.next) as f32;
            let mut units: Vec<(Vec3, Vec3)> = Vec::new();
            match e.kind {
                EmitterKind::Jet => {
                    let mut d = dir;
                    let mut speed = e.speed;
                    if e.jitter > 0.0 {
                        speed *= 1.0 + e.jitter * self.rng.range(-1.0, 1.0);
                        d = (d
                            + (u * self.rng.range(-1.0, 1.0) + w * self.rng.range(-1.0, 1.0))
                                * e.jitter)
                            .normalize();
                    }
                    let axes: Vec<Vec3> = match dimension {
                        Dimension::Two => vec![u],
                        Dimension::Three => vec![u, w],
                    };
                    let vel = d * speed;
                    for o in lattice_offsets(&axes, e.width, s) {
                        units.push((e.position + o + vel * late, vel));
                    }
                    self.next += (s / e.speed) as f64;
                }
                EmitterKind::Drops { rate, spread } => {
                    let mut centre = e.position + u * (self.rng.range(-0.5, 0.5) * spread);
                    if dimension == Dimension::Three {
                        centre += w * (self.rng.range(-0.5, 0.5) * spread);
                    }
                    let axes: Vec<Vec3> = match dimension {
                        Dimension::Two => vec![Vec3::X, Vec3::Y],
                        Dimension::Three => vec![Vec3::X, Vec3::Y, Vec3::Z],
                    };
                    let vel = dir * e.speed;
                    for o in lattice_offsets(&axes, e.width, s) {
                        units.push((centre + o + vel * late, vel));
                    }
                    self.next += ((0.5 + self.rng.unit()) / rate) as f64;
                }
            }
            let free: Vec<(Vec3, Vec3)> =
                units.into_iter().filter(|(p, _)| !occupied(*p)).collect();
            if out.len() + free.len() > budget {
                self.done = true;
                break;
            }
            out.extend(free);
        }
        if dimension == Dimension::Two {
            for (p, v) in &mut out {
                p.z = 0.0;
                v.z = 0.0;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jet() -> Emitter {
        Emitter {
            position: Vec3::new(0.0, 0.5, 0.0),
            direction: Vec3::Y,
            speed: 2.0,
            width: 0.1,
            kind: EmitterKind::Jet,
            jitter: 0.0,
            start: 0.0,
            end: 10.0,
        }
    }

    /// A jet emits speed/2R rows per second, width/2R particles per row.
    #[test]
    fn jet_rate_matches_geometry() {
        let r = 0.01;
        let mut state = EmitterState::new(jet(), 1, 0);
        let out = state.emit(1.0, r, Dimension::Two, usize::MAX, &|_| false);
        let rows = (1.0 * 2.0 / (2.0 * r)) as usize + 1;
        assert_eq!(out.len(), rows * 5);
        let area = out.len() as f32 * (2.0 * r) * (2.0 * r);
        let expected = jet().expected_volume(1.0, Dimension::Two);
        assert!(
            (area - expected).abs() / expected < 0.05,
            "{area} vs {expected}"
        );
    }

    #[test]
    fn budget_and_occupancy_are_respected() {
        let r = 0.01;
        let mut state = EmitterState::new(jet(), 1, 0);
        let out = state.emit(1.0, r, Dimension::Three, 100, &|_| false);
        assert!(out.len() <= 100);
        assert!(state.done);
        let mut state = EmitterState::new(jet(), 1, 0);
        assert!(
            state
                .emit(1.0, r, Dimension::Two, 1000, &|_| true)
                .is_empty()
        );
    }
}
