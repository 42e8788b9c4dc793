//! Air-carrying particles (paper §4.2–4.3, Eq. 5–9): concave particles
//! carve crests, bubbles are rings of water around air. Both use the same
//! two-piece Hermite profile: from φ_min at the centre to φ_max at
//! r_m = (r_e + r_o)/2, then down to 0 at r_o.

use glam::Vec3;

use super::profile::{falloff, hermite};
use crate::sequence::Dimension;

/// Radii of an air-carrying particle of rest radius `r` and air `v_air`
/// (a fraction of its rest volume): air radius r_e = r V^(1/d) and outer
/// radius r_o = (r^d + r_e^d)^(1/d), so the water it carries stays r^d.
pub fn air_radii(r: f32, v_air: f32, dimension: Dimension) -> (f32, f32) {
    let v = v_air.max(0.0);
    match dimension {
        Dimension::Two => {
            let r_e = r * v.sqrt();
            (r_e, (r * r + r_e * r_e).sqrt())
        }
        Dimension::Three => {
            let r_e = r * v.cbrt();
            (r_e, (r * r * r + r_e * r_e * r_e).cbrt())
        }
    }
}

/// The radial profile of Eq. 6 with its derivative in d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingProfile {
    pub r_e: f32,
    pub r_o: f32,
    pub phi_min: f32,
}

impl RingProfile {
    pub fn r_m(&self) -> f32 {
        0.5 * (self.r_e + self.r_o)
    }

    /// φ(d) for a peak value `phi_max`, and dφ/dd. Without air (r_e = 0) it
    /// is a positive bump of height φ_max that carves nothing. The outer fall
    /// ends with the slope (r_e / r_o)^½ of Eq. 6, read as a fall of that
    /// many φ_max per segment length: steeper edges the more air it carries.
    #[inline]
    pub fn value(&self, d: f32, phi_max: f32) -> (f32, f32) {
        if d >= self.r_o {
            return (0.0, 0.0);
        }
        if self.r_e <= 0.0 {
            let (v, s) = falloff(d / self.r_o, phi_max);
            return (v, s / self.r_o);
        }
        let r_m = self.r_m();
        if d <= r_m {
            hermite(d / r_m, r_m, self.phi_min, 0.0, phi_max, 0.0)
        } else {
            let len = self.r_o - r_m;
            let end_slope = -(self.r_e / self.r_o).sqrt() * phi_max / len;
            hermite((d - r_m) / len, len, phi_max, 0.0, 0.0, end_slope)
        }
    }

    /// φ_max's factor in the value: the profile is linear in φ_max, so
    /// φ(d) = base(d) + φ_max · per_max(d). Returns (base, per_max) and their d-derivatives.
    #[inline]
    fn split(&self, d: f32) -> ((f32, f32), (f32, f32)) {
        let zero = self.value(d, 0.0);
        let one = self.value(d, 1.0);
        (zero, (one.0 - zero.0, one.1 - zero.1))
    }
}

/// The crest asymmetry of Eq. 7: a concave particle keeps its positive lip
/// behind and above its motion. `along` is v̂ (or its projection on the
/// image plane in 3D, Eq. 8), `up` the perpendicular on the upper side;
/// both may be zero (no motion: no asymmetry along it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Asymmetry {
    pub along: Vec3,
    pub up: Vec3,
    pub offset: f32,
}

impl Asymmetry {
    /// The factor Ψ_v^(1/8) Ψ_⊥^4 at unit direction `x_hat` from the
    /// particle, and its gradient with respect to the query point at distance `d`.
    #[inline]
    fn factor(&self, x_hat: Vec3, d: f32) -> (f32, Vec3) {
        let raw_v = -self.along.dot(x_hat) + self.offset;
        let psi_v = raw_v.clamp(0.0, 1.0);
        let psi_p = self.up.dot(x_hat).max(0.0);
        if psi_v <= 0.0 || psi_p <= 0.0 {
            return (0.0, Vec3::ZERO);
        }
        let a_v = psi_v.sqrt().sqrt().sqrt(); // Ψ_v^(1/8)
        let a_p = psi_p * psi_p * psi_p * psi_p;
        let value = a_v * a_p;
        // ∇x̂ = (I − x̂x̂ᵀ)/d.
        let project = |w: Vec3| (w - x_hat * x_hat.dot(w)) / d;
        let grad_psi_v = if raw_v > 0.0 && raw_v < 1.0 {
            -project(self.along)
        } else {
            Vec3::ZERO
        };
        let grad_psi_p = project(self.up);
        let gradient = value * (0.125 * grad_psi_v / psi_v + 4.0 * grad_psi_p / psi_p);
        (value, gradient)
    }
}

/// A concave or bubble particle's field primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ring {
    pub center: Vec3,
    pub profile: RingProfile,
    pub phi_max: f32,
    pub asymmetry: Option<Asymmetry>,
}

impl Ring {
    pub fn reach(&self) -> f32 {
        self.profile.r_o
    }

    /// Value and gradient at `q`.
    #[inline]
    pub fn evaluate(&self, q: Vec3) -> (f32, Vec3) {
        let offset = q - self.center;
        let d = offset.length();
        if d >= self.profile.r_o {
            return (0.0, Vec3::ZERO);
        }
        let x_hat = if d > 0.0 { offset / d } else { Vec3::ZERO };
        match self.asymmetry {
            None => {
                let (v, s) = self.profile.value(d, self.phi_max);
                (v, x_hat * s)
            }
            Some(asym) if d > 0.0 => {
                let (a, grad_a) = asym.factor(x_hat, d);
                let ((b, db), (p, dp)) = self.profile.split(d);
                let peak = self.phi_max * a;
                let value = b + peak * p;
                let gradient = x_hat * (db + peak * dp) + grad_a * (self.phi_max * p);
                (value, gradient)
            }
            Some(_) => (self.profile.value(0.0, 0.0).0, Vec3::ZERO),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn water_volume_is_kept_when_air_is_taken_in() {
        for dimension in [Dimension::Two, Dimension::Three] {
            let d = dimension.count() as i32;
            for v in [0.0, 0.3, 1.0, 2.5] {
                let (r_e, r_o) = air_radii(1.0, v, dimension);
                assert!((r_o.powi(d) - r_e.powi(d) - 1.0).abs() < 1e-5);
                assert!((r_e.powi(d) - v).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let ring = Ring {
            center: Vec3::new(0.1, -0.2, 0.0),
            profile: RingProfile {
                r_e: 0.6,
                r_o: 1.2,
                phi_min: -1.0,
            },
            phi_max: 0.4,
            asymmetry: Some(Asymmetry {
                along: Vec3::X,
                up: Vec3::Y,
                offset: 0.3,
            }),
        };
        let e = 1e-3;
        for &(x, y) in &[(0.5, 0.7), (-0.4, 0.6), (0.2, 0.9), (0.8, 0.1), (-0.3, 0.2)] {
            let q = Vec3::new(x, y, 0.0);
            let (_, g) = ring.evaluate(q);
            let fx =
                (ring.evaluate(q + Vec3::X * e).0 - ring.evaluate(q - Vec3::X * e).0) / (2.0 * e);
            let fy =
                (ring.evaluate(q + Vec3::Y * e).0 - ring.evaluate(q - Vec3::Y * e).0) / (2.0 * e);
            assert!(
                (g.x - fx).abs() < 2e-2 && (g.y - fy).abs() < 2e-2,
                "at {q}: {g} vs ({fx}, {fy})"
            );
        }
    }

    #[test]
    fn profile_carves_the_centre_and_peaks_at_r_m() {
        let p = RingProfile {
            r_e: 0.5,
            r_o: 1.1,
            phi_min: -1.0,
        };
        assert!((p.value(0.0, 0.4).0 + 1.0).abs() < 1e-6);
        assert!((p.value(p.r_m(), 0.4).0 - 0.4).abs() < 1e-6);
        assert_eq!(p.value(1.1, 0.4).0, 0.0);
        let no_air = RingProfile {
            r_e: 0.0,
            r_o: 1.0,
            phi_min: -1.0,
        };
        assert!((no_air.value(0.0, 0.4).0 - 0.4).abs() < 1e-6);
        assert!(no_air.value(0.5, 0.4).0 > 0.0);
    }
}
