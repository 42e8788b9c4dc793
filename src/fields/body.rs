//! The smooth surface of a water body (DESIGN.md §5, "Bodies and
//! droplets"): summed round discs at the SPH spacing leave pinholes where
//! the particles are disordered and a bead per particle along the outline.
//! Members of a body are drawn instead through the kernel-weighted mean of
//! their positions (Zhu & Bridson 2005): with weights
//! w_j = g_j (1 − |q − x_j|²/s²)³ (g_j the body membership, s the kernel
//! radius) and x̄ = Σ w_j x_j / Σ w_j, the field is
//!
//!   φ_body(q) = c(q) · (½ + (r − |q − x̄|) / (2 (s − r)))
//!
//! clamped at 0, with the confidence c = min(1, Σ w_j / k(r)). A lone
//! member is a disc of radius r (as a resting droplet), a hole among
//! members is filled (x̄ lies in it), a row of members is one straight
//! edge, and where there are no members the field fades out.
//! The gradient is exact (the mean's Jacobian included), so contours are
//! drawn at their true width.

use glam::{Mat3, Vec3};

/// A body member: its position and membership weight in (0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPoint {
    pub center: Vec3,
    pub weight: f32,
}

/// The kernel and radii of a frame's body field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyKernel {
    /// Kernel radius s.
    pub support: f32,
    /// Radius r of the surface around a lone member.
    pub radius: f32,
}

/// The sums a query gathers over the members that reach it.
#[derive(Debug, Clone, Copy)]
pub struct BodySums {
    /// Σ w.
    weight: f32,
    /// Σ w x.
    moment: Vec3,
    /// Σ ∇w.
    weight_gradient: Vec3,
    /// Σ x ⊗ ∇w (columns: derivatives along x, y, z).
    moment_gradient: Mat3,
}

impl Default for BodySums {
    fn default() -> Self {
        Self {
            weight: 0.0,
            moment: Vec3::ZERO,
            weight_gradient: Vec3::ZERO,
            moment_gradient: Mat3::ZERO,
        }
    }
}

impl BodyKernel {
    /// The kernel (1 − t²)³ at t = d/s, and its derivative with respect to d.
    #[inline]
    fn kernel(&self, d2: f32) -> (f32, f32) {
        let s2 = self.support * self.support;
        // (Beyond the support: the same zero as u ≤ 0 below, since d2/s2
        // rounds to 1 or more there, without waiting for the division.)
        if d2 >= s2 {
            return (0.0, 0.0);
        }
        let u = 1.0 - d2 / s2;
        if u <= 0.0 {
            return (0.0, 0.0);
        }
        // d/dq of (1 − |q−x|²/s²)³ = −6 u² (q − x)/s²: returned as the factor of (q − x).
        (u * u * u, -6.0 * u * u / s2)
    }

    /// Adds member `p` to the sums of a query at `q`; `planar`: a 2D frame
    /// (every member and `q` at z = 0), whose sums have no z row or column.
    #[inline]
    pub fn gather(&self, sums: &mut BodySums, p: &BodyPoint, q: Vec3, planar: bool) {
        let offset = q - p.center;
        let (k, dk) = self.kernel(offset.length_squared());
        if k <= 0.0 {
            return;
        }
        let w = p.weight * k;
        let grad = offset * (p.weight * dk);
        sums.weight += w;
        sums.moment += p.center * w;
        sums.weight_gradient += grad;
        // x ⊗ ∇w: row a = x_a ∇w. (In the plane, x_z and ∇w_z are 0: the
        // four products of x and y are all there is, the same sums.)
        let m = &mut sums.moment_gradient;
        if planar {
            m.x_axis.x += p.center.x * grad.x;
            m.x_axis.y += p.center.y * grad.x;
            m.y_axis.x += p.center.x * grad.y;
            m.y_axis.y += p.center.y * grad.y;
        } else {
            *m += Mat3::from_cols(p.center * grad.x, p.center * grad.y, p.center * grad.z);
        }
    }

    /// [`gather`](Self::gather) for the value only: the gradient sums stay
    /// zero, and [`finish`](Self::finish)'s value is the same.
    #[inline]
    pub fn gather_value(&self, sums: &mut BodySums, p: &BodyPoint, q: Vec3) {
        let (k, _) = self.kernel((q - p.center).length_squared());
        if k <= 0.0 {
            return;
        }
        let w = p.weight * k;
        sums.weight += w;
        sums.moment += p.center * w;
    }

    /// A member's kernel weight (1 − d²/s²)³ at squared distance `d2`,
    /// before its membership weight (0 beyond the support).
    #[inline]
    pub fn weight_at(&self, d2: f32) -> f32 {
        self.kernel(d2).0
    }

    /// The slope of the surface's profile: the field falls by `slope` per
    /// unit of distance from the mean.
    #[inline]
    fn slope(&self) -> f32 {
        1.0 / (2.0 * (self.support - self.radius).max(1e-6 * self.support))
    }

    /// The field value from the weight Σw and the distance |q − x̄| of the
    /// query from the members' mean: what [`finish`](Self::finish) gives,
    /// for callers that interpolate the sums (the 3D render's lattice).
    #[inline]
    pub fn value_at(&self, weight: f32, distance: f32) -> f32 {
        if weight <= 0.0 {
            return 0.0;
        }
        let base = 0.5 + (self.radius - distance) * self.slope();
        if base <= 0.0 {
            return 0.0;
        }
        let full = self.kernel(self.radius * self.radius).0;
        base * (weight / full).min(1.0)
    }

    /// The field value and gradient from the gathered sums.
    #[inline]
    pub fn finish(&self, sums: &BodySums, q: Vec3) -> (f32, Vec3) {
        if sums.weight <= 0.0 {
            return (0.0, Vec3::ZERO);
        }
        let inv = 1.0 / sums.weight;
        let mean = sums.moment * inv;
        // ∂x̄/∂q = (Σ x ⊗ ∇w − x̄ ⊗ Σ ∇w) / Σ w.
        let outer = Mat3::from_cols(
            mean * sums.weight_gradient.x,
            mean * sums.weight_gradient.y,
            mean * sums.weight_gradient.z,
        );
        let mean_jacobian = (sums.moment_gradient - outer) * inv;
        self.value_gradient_at(
            sums.weight,
            sums.weight_gradient,
            mean - q,
            mean_jacobian - Mat3::IDENTITY,
        )
    }

    /// The field value and gradient from the weight Σw and its gradient,
    /// and the offset o = x̄ − q of the members' mean from the query with
    /// its Jacobian ∂o/∂q (columns: derivatives along x, y, z): what
    /// [`finish`](Self::finish) gives from the gathered sums, for callers
    /// that interpolate them (the 3D render's lattice).
    #[inline]
    pub fn value_gradient_at(
        &self,
        weight: f32,
        weight_gradient: Vec3,
        offset: Vec3,
        offset_jacobian: Mat3,
    ) -> (f32, Vec3) {
        if weight <= 0.0 {
            return (0.0, Vec3::ZERO);
        }
        let d = offset.length();
        let slope = self.slope();
        let base = 0.5 + (self.radius - d) * slope;
        if base <= 0.0 {
            return (0.0, Vec3::ZERO);
        }
        // ∇|o| = (∂o/∂q)ᵀ o / |o|.
        let grad_d = if d > 1e-12 {
            offset_jacobian.transpose() * (offset / d)
        } else {
            Vec3::ZERO
        };
        let grad_base = -slope * grad_d;
        let full = self.kernel(self.radius * self.radius).0;
        if weight >= full {
            (base, grad_base)
        } else {
            let c = weight / full;
            (c * base, c * grad_base + base * weight_gradient / full)
        }
    }

    /// How far a member's field reaches.
    pub fn reach(&self) -> f32 {
        self.support
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(kernel: &BodyKernel, points: &[BodyPoint], q: Vec3) -> (f32, Vec3) {
        let mut sums = BodySums::default();
        for p in points {
            kernel.gather(&mut sums, p, q, false);
        }
        kernel.finish(&sums, q)
    }

    const KERNEL: BodyKernel = BodyKernel {
        support: 3.0,
        radius: 1.0,
    };

    #[test]
    fn a_lone_member_is_a_disc_of_its_radius() {
        let p = [BodyPoint {
            center: Vec3::ZERO,
            weight: 1.0,
        }];
        for dir in [Vec3::X, Vec3::Y, Vec3::new(0.6, 0.8, 0.0)] {
            let (v, _) = field(&KERNEL, &p, dir * 1.0);
            assert!((v - 0.5).abs() < 1e-5, "{v}");
            assert!(field(&KERNEL, &p, dir * 0.9).0 > 0.5);
            assert!(field(&KERNEL, &p, dir * 1.1).0 < 0.5);
        }
        assert_eq!(field(&KERNEL, &p, Vec3::X * 3.5).0, 0.0);
    }

    #[test]
    fn a_hole_among_members_is_filled() {
        // Three members 1.9 apart around the origin: summed unit discs would
        // leave the centre empty.
        let p: Vec<BodyPoint> = (0..3)
            .map(|k| {
                let a = k as f32 * std::f32::consts::TAU / 3.0;
                BodyPoint {
                    center: Vec3::new(a.cos(), a.sin(), 0.0) * 1.9,
                    weight: 1.0,
                }
            })
            .collect();
        assert!(field(&KERNEL, &p, Vec3::ZERO).0 > 0.6);
    }

    #[test]
    fn planar_sums_are_the_general_ones_in_the_plane() {
        // Members and queries at z = 0, some beyond the support: the 2D
        // gather gives the same value and gradient to the bit.
        let mut rng = crate::util::XorShift::new(3);
        let p: Vec<BodyPoint> = (0..40)
            .map(|_| BodyPoint {
                center: Vec3::new(rng.range(-4.0, 4.0), rng.range(-4.0, 4.0), 0.0),
                weight: rng.range(0.1, 1.0),
            })
            .collect();
        for _ in 0..50 {
            let q = Vec3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), 0.0);
            let (mut planar, mut general) = (BodySums::default(), BodySums::default());
            for b in &p {
                KERNEL.gather(&mut planar, b, q, true);
                KERNEL.gather(&mut general, b, q, false);
            }
            assert_eq!(KERNEL.finish(&planar, q), KERNEL.finish(&general, q), "{q}");
        }
    }

    #[test]
    fn the_value_alone_and_from_weight_and_mean_is_the_same() {
        let p = [
            BodyPoint {
                center: Vec3::ZERO,
                weight: 1.0,
            },
            BodyPoint {
                center: Vec3::new(1.7, 0.3, 0.2),
                weight: 0.6,
            },
        ];
        for q in [
            Vec3::new(0.9, 1.2, 0.1),
            Vec3::new(2.9, 0.0, 0.0),
            Vec3::X * 3.5,
        ] {
            let mut sums = BodySums::default();
            for b in &p {
                KERNEL.gather_value(&mut sums, b, q);
            }
            let exact = field(&KERNEL, &p, q).0;
            assert_eq!(KERNEL.finish(&sums, q).0, exact);
            // The lattice's sums: Σw and Σw x from the bare kernel weights.
            let (w, moment) = p.iter().fold((0.0, Vec3::ZERO), |(w, m), b| {
                let wb = b.weight * KERNEL.weight_at((q - b.center).length_squared());
                (w + wb, m + b.center * wb)
            });
            let v = KERNEL.value_at(w, (moment / w - q).length());
            assert!((v - exact).abs() < 1e-6, "{q}: {v} vs {exact}");
        }
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let p = [
            BodyPoint {
                center: Vec3::new(0.0, 0.0, 0.0),
                weight: 1.0,
            },
            BodyPoint {
                center: Vec3::new(1.7, 0.3, 0.0),
                weight: 0.6,
            },
            BodyPoint {
                center: Vec3::new(0.8, -1.5, 0.4),
                weight: 0.3,
            },
        ];
        for q in [
            Vec3::new(0.9, 1.2, 0.1),
            Vec3::new(-0.7, 0.2, -0.3),
            Vec3::new(2.6, 0.1, 0.0),
        ] {
            let (_, g) = field(&KERNEL, &p, q);
            let e = 1e-3;
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                let fd = (field(&KERNEL, &p, q + axis * e).0 - field(&KERNEL, &p, q - axis * e).0)
                    / (2.0 * e);
                assert!(
                    (fd - g.dot(axis)).abs() < 2e-3,
                    "{q} {axis}: {fd} vs {}",
                    g.dot(axis)
                );
            }
        }
    }
}
