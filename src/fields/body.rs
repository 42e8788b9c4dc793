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
//!
//! A thin sheet of water (3D: a splash thrown up a wall, one particle
//! thick) tears into strands a few R apart, and between a dense strand and
//! a sparse part of the sheet the mean x̄ lies 2–3 R along the sheet from
//! the query, beyond r: the sheet shows slits. Where the members reaching
//! the query are a sheet (their weighted covariance flat: smallest spread
//! at most 0.15–0.28 of the largest, middle at least 0.3–0.45, blended
//! smoothly; the covariance's least axis its normal n), the distance is
//! measured across the sheet: |q − x̄|² = (o·n)² + (1 − a)|o_t|² +
//! a max(0, |o_t| − b)², o = x̄ − q, o_t its part along the sheet, a the
//! sheetness and b the sheet bridge. The part along the sheet counts only
//! beyond b, so a sheet's slits up to about 2b wide close and its rim
//! moves out by at most b; a body's own face (a half ball under it, not
//! flat), a line of members and a lone member are measured as before.

use glam::{Mat3, Vec3, Vec4};

use crate::util::symmetric3::{self, Symmetric3};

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
    /// The sheet bridge b: along a sheet of members, the distance from
    /// their mean counts only beyond b (0: measured alike every way; 3D
    /// only).
    pub sheet_bridge: f32,
}

/// The sheet a query's members form, for measuring its distance from
/// their mean ([`BodyKernel::sheet_frame`]): the sheet's unit normal in
/// xyz and its sheetness a in w (0: not a sheet; then xyz is unused).
pub type SheetFrame = Vec4;

/// Spread ratios (square roots of the covariance's eigenvalue ratios) of
/// a sheet: the smallest spread at most `FLAT_FULL` of the largest is a
/// sheet, at least `FLAT_NONE` is not, smoothly between; the middle
/// spread below `SPREAD_NONE` is a line (not a sheet), above `SPREAD_FULL`
/// spread enough. The state's sheet rule (`state::body::is_sheet`) uses
/// 0.3 and 0.4 as sharp thresholds on the same ratios.
const FLAT_FULL: f32 = 0.15;
const FLAT_NONE: f32 = 0.28;
const SPREAD_NONE: f32 = 0.3;
const SPREAD_FULL: f32 = 0.45;

/// Sheetness below this counts as none (the rest is stretched to 0..1).
const MIN_SHEETNESS: f32 = 0.2;

/// The members' mean farther along the sheet than `RIM_FULL` of their
/// spread in that direction begins a rim (all members to one side), from
/// `RIM_NONE` on it is one: no bridge there.
const RIM_FULL: f32 = 1.8;
const RIM_NONE: f32 = 2.8;

fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The sheet frame of a covariance (normalised second moments about the
/// members' mean): its least axis and how much of a sheet it is.
pub fn sheet_frame_of(covariance: Mat3) -> SheetFrame {
    let e = symmetric3::eigenvalues(covariance);
    if e[2] <= 0.0 {
        return Vec4::ZERO;
    }
    let flat = (e[0].max(0.0) / e[2]).sqrt();
    let spread = (e[1].max(0.0) / e[2]).sqrt();
    let a = (1.0 - smoothstep(FLAT_FULL, FLAT_NONE, flat))
        * smoothstep(SPREAD_NONE, SPREAD_FULL, spread);
    if a <= 0.0 {
        return Vec4::ZERO;
    }
    symmetric3::eigenvector(covariance, e[0]).extend(a)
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
    /// Σ w (x − q)(x − q)ᵀ, the second moments about the query (3D, with
    /// a sheet bridge only).
    spread: Symmetric3,
}

impl Default for BodySums {
    fn default() -> Self {
        Self {
            weight: 0.0,
            moment: Vec3::ZERO,
            weight_gradient: Vec3::ZERO,
            moment_gradient: Mat3::ZERO,
            spread: Symmetric3::default(),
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
            if self.sheet_bridge > 0.0 {
                sums.spread.add_outer(offset, w);
            }
        }
    }

    /// [`gather`](Self::gather) for the value only: the gradient sums stay
    /// zero, and [`finish`](Self::finish)'s value is the same.
    #[inline]
    pub fn gather_value(&self, sums: &mut BodySums, p: &BodyPoint, q: Vec3) {
        let offset = q - p.center;
        let (k, _) = self.kernel(offset.length_squared());
        if k <= 0.0 {
            return;
        }
        let w = p.weight * k;
        sums.weight += w;
        sums.moment += p.center * w;
        if self.sheet_bridge > 0.0 {
            sums.spread.add_outer(offset, w);
        }
    }

    /// The sheet frame of members with weight Σw, offset o = x̄ − q of
    /// their mean from the query and second moments Σ w (x − q)(x − q)ᵀ
    /// about it (zero: not measured): the covariance is their mean minus
    /// o oᵀ; the sheetness fades out from r to 2 r across the sheet, and
    /// a faint one counts as none. No sheet without a sheet bridge.
    #[inline]
    pub fn sheet_frame(&self, weight: f32, offset: Vec3, spread: Symmetric3) -> SheetFrame {
        if self.sheet_bridge <= 0.0 || weight <= 0.0 || spread == Symmetric3::default() {
            return Vec4::ZERO;
        }
        let moments = spread.to_mat3() * (1.0 / weight);
        let covariance =
            moments - Mat3::from_cols(offset * offset.x, offset * offset.y, offset * offset.z);
        let sheet = sheet_frame_of(covariance);
        if sheet.w <= 0.0 {
            return Vec4::ZERO;
        }
        // Only near the sheet's plane does it bridge: a point farther than
        // r across it is outside whatever its distance along, and beyond
        // 2 r the members under a point above a body's face (a cap, the
        // flatter the farther out) are not taken for a sheet.
        let n = sheet.truncate();
        let across = offset.dot(n);
        let near = 1.0 - smoothstep(self.radius, 2.0 * self.radius, across.abs());
        // Nor beyond a rim: there the members all lie to one side, their
        // mean farther along than RIM_FULL of their spread that way (in a
        // slit, with members on both sides, at most about 1.6), and the
        // sheet's edge stays where it was instead of moving out by b.
        let along = offset - n * across;
        let length = along.length();
        let inside = if length > 1e-6 * self.radius {
            let u = along / length;
            let spread_along = u.dot(covariance * u).max(0.0).sqrt();
            1.0 - smoothstep(
                RIM_FULL,
                RIM_NONE,
                length / spread_along.max(1e-6 * self.radius),
            )
        } else {
            1.0
        };
        // A faint sheet (a point's members nearly flat, or it nearly that
        // far off) counts as none, continuously: most points that come
        // out so are over a body's face, where the offset lies across
        // anyway, and the render's lattice interpolates no frames there.
        let a = (sheet.w * near * inside - MIN_SHEETNESS) / (1.0 - MIN_SHEETNESS);
        if a <= 0.0 {
            return Vec4::ZERO;
        }
        sheet.truncate().extend(a)
    }

    /// The distance of a query from the members' mean, from the offset
    /// o = x̄ − q and the sheet they form (the module's doc), and its
    /// derivative with respect to o with the sheet's frame held (its unit
    /// direction where measured alike every way).
    #[inline]
    pub fn distance(&self, offset: Vec3, sheet: SheetFrame) -> (f32, Vec3) {
        let a = sheet.w;
        if a <= 0.0 || self.sheet_bridge <= 0.0 {
            let d = offset.length();
            return (d, if d > 1e-12 { offset / d } else { Vec3::ZERO });
        }
        let n = sheet.truncate();
        let across = offset.dot(n);
        let along = offset - n * across;
        let length = along.length();
        let beyond = (length - self.sheet_bridge).max(0.0);
        let d = (across * across + (1.0 - a) * length * length + a * beyond * beyond).sqrt();
        if d <= 1e-12 {
            return (d, Vec3::ZERO);
        }
        let along_factor = if length > 1e-12 {
            (1.0 - a) + a * beyond / length
        } else {
            1.0 - a
        };
        (d, (n * across + along * along_factor) / d)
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

    /// The field value from the weight Σw, the offset o = x̄ − q of the
    /// members' mean from the query and their sheet frame: what
    /// [`finish`](Self::finish) gives, for callers that interpolate the
    /// sums (the 3D render's lattice).
    #[inline]
    pub fn value_at(&self, weight: f32, offset: Vec3, sheet: SheetFrame) -> f32 {
        self.value_at_distance(weight, self.distance(offset, sheet).0)
    }

    /// The field value from the weight Σw and the distance of the query
    /// from the members' mean ([`distance`](Self::distance)).
    #[inline]
    pub fn value_at_distance(&self, weight: f32, distance: f32) -> f32 {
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
        let offset = mean - q;
        self.value_gradient_at(
            sums.weight,
            sums.weight_gradient,
            offset,
            mean_jacobian - Mat3::IDENTITY,
            self.sheet_frame(sums.weight, offset, sums.spread),
        )
    }

    /// The field value and gradient from the weight Σw and its gradient,
    /// and the offset o = x̄ − q of the members' mean from the query with
    /// its Jacobian ∂o/∂q (columns: derivatives along x, y, z), and the
    /// members' sheet frame (held: its own derivative is left out, the
    /// frame turning slowly at the kernel's scale): what
    /// [`finish`](Self::finish) gives from the gathered sums, for callers
    /// that interpolate them (the 3D render's lattice).
    #[inline]
    pub fn value_gradient_at(
        &self,
        weight: f32,
        weight_gradient: Vec3,
        offset: Vec3,
        offset_jacobian: Mat3,
        sheet: SheetFrame,
    ) -> (f32, Vec3) {
        if weight <= 0.0 {
            return (0.0, Vec3::ZERO);
        }
        let (d, d_offset) = self.distance(offset, sheet);
        let slope = self.slope();
        let base = 0.5 + (self.radius - d) * slope;
        if base <= 0.0 {
            return (0.0, Vec3::ZERO);
        }
        // ∇d = (∂o/∂q)ᵀ ∂d/∂o.
        let grad_d = offset_jacobian.transpose() * d_offset;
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
        sheet_bridge: 0.0,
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
            let v = KERNEL.value_at(w, moment / w - q, Vec4::ZERO);
            assert!((v - exact).abs() < 1e-6, "{q}: {v} vs {exact}");
        }
    }

    /// A vertical sheet (z = 0) torn into strands, as MLS-MPM tears a
    /// splash sheet: dense strands (three columns, members 2 apart) and
    /// sparse ones (two columns, members 5 apart), alternating with 6
    /// between them. Returns the members and the gaps' x ranges.
    fn torn_sheet() -> (Vec<BodyPoint>, Vec<(f32, f32)>) {
        let (mut points, mut gaps) = (Vec::new(), Vec::new());
        let mut x = 0.0;
        for k in 0..8 {
            let (columns, step) = if k % 2 == 0 { (3, 2.0) } else { (2, 5.0) };
            for c in 0..columns {
                let mut y = 0.0;
                while y <= 24.0 {
                    points.push(BodyPoint {
                        center: Vec3::new(x + step * c as f32, y, 0.0),
                        weight: 1.0,
                    });
                    y += step;
                }
            }
            x += step * (columns - 1) as f32;
            gaps.push((x, x + 6.0));
            x += 6.0;
        }
        gaps.pop();
        (points, gaps)
    }

    /// The 3D kernel (6 R, R = 1) with a sheet bridge.
    fn sheet_kernel(bridge: f32) -> BodyKernel {
        BodyKernel {
            support: 6.0,
            radius: 1.74,
            sheet_bridge: bridge,
        }
    }

    fn gathered(kernel: &BodyKernel, points: &[BodyPoint], q: Vec3) -> (f32, Vec3) {
        let mut sums = BodySums::default();
        for p in points {
            kernel.gather(&mut sums, p, q, false);
        }
        kernel.finish(&sums, q)
    }

    #[test]
    fn a_flat_spread_covariance_is_a_sheet_and_a_half_ball_or_a_line_is_not() {
        let diagonal = |x: f32, y: f32, z: f32| Mat3::from_diagonal(Vec3::new(x, y, z));
        // A sheet in the xz plane, spreads 0.1 : 1 : 0.8 (an MLS-MPM splash
        // sheet one particle thick: about 0.12).
        let sheet = sheet_frame_of(diagonal(1.0, 0.01, 0.64));
        assert!(
            (sheet.w - 1.0).abs() < 1e-6 && sheet.truncate().abs() == Vec3::Y,
            "{sheet}"
        );
        // The half ball under a body's face (0.55 : 1 : 1; 0.41 seen from
        // the surface r above it, 0.34 from 2.5 R, 0.26 from 3.5 R), a line of
        // members (0.05 : 0.1 : 1) and a ball are not sheets.
        for not_a_sheet in [
            diagonal(1.0, 1.0, 0.3),
            diagonal(0.0025, 0.01, 1.0),
            diagonal(1.0, 1.0, 1.0),
        ] {
            assert_eq!(sheet_frame_of(not_a_sheet), Vec4::ZERO);
        }
        // Between, the sheetness falls smoothly.
        let a = |flat: f32| sheet_frame_of(diagonal(1.0, flat * flat, 1.0)).w;
        assert!(
            a(0.2) < 1.0 && a(0.2) > a(0.25) && a(0.25) > 0.0,
            "{} {}",
            a(0.2),
            a(0.25)
        );
    }

    #[test]
    fn a_torn_sheet_is_bridged_and_not_thickened() {
        // In the gaps the plain surface's least value is 0.47, the bridged
        // one's 0.64.
        let (points, gaps) = torn_sheet();
        let bridged = sheet_kernel(1.5);
        let plain = sheet_kernel(0.0);
        // The least value across each inner gap, in the sheet's middle rows.
        let least = |kernel: &BodyKernel, (x0, x1): (f32, f32), y: f32| {
            (0..=20)
                .map(|i| {
                    let q = Vec3::new(x0 + (x1 - x0) * i as f32 / 20.0, y, 0.0);
                    gathered(kernel, &points, q).0
                })
                .fold(f32::INFINITY, f32::min)
        };
        let mut slits = 0;
        for &gap in &gaps[1..gaps.len() - 1] {
            for y in [8.0, 12.0, 14.0] {
                let v = least(&bridged, gap, y);
                assert!(v > 0.5, "{gap:?} at {y}: {v}");
                slits += usize::from(least(&plain, gap, y) < 0.5);
            }
        }
        // Measured alike every way, the gaps stay open: the members' mean
        // lies toward the dense strands, more than r from the gap.
        assert!(slits >= 6, "{slits}");
        // Across the sheet it is as thin as before: a point 2.5 off the
        // sheet is outside either way, 1 off it inside.
        for x in [2.0, 10.0, 23.0] {
            let off = Vec3::new(x, 12.0, 2.5);
            assert!(gathered(&bridged, &points, off).0 < 0.5, "{off}");
            let on = Vec3::new(x, 12.0, 1.0);
            assert!(gathered(&bridged, &points, on).0 > 0.5, "{on}");
        }
        // The rim moves out by at most the bridge: beyond the top row
        // (y = 24) by r + b, outside.
        let above = Vec3::new(2.0, 24.0 + 1.74 + 1.5 + 0.1, 0.0);
        assert!(gathered(&bridged, &points, above).0 < 0.5);
    }

    #[test]
    fn a_whole_sheets_rim_stays_where_it_was() {
        // A square sheet, members 2 apart: beyond its edge the members lie
        // to one side, and the edge moves out by 0.34 (top) and its corner
        // by 0.78 (diagonal), not by the bridge.
        let points: Vec<BodyPoint> = (0..13 * 13)
            .map(|i| BodyPoint {
                center: Vec3::new((i % 13) as f32 * 2.0, (i / 13) as f32 * 2.0, 0.0),
                weight: 1.0,
            })
            .collect();
        let edge = |kernel: &BodyKernel, from: Vec3, direction: Vec3| {
            let mut t = 0.0;
            while gathered(kernel, &points, from + direction * t).0 > 0.5 {
                t += 0.02;
            }
            t
        };
        let top = (Vec3::new(12.0, 24.0, 0.0), Vec3::Y);
        let corner = (
            Vec3::new(24.0, 24.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0).normalize(),
        );
        for (from, direction) in [top, corner] {
            let before = edge(&sheet_kernel(0.0), from, direction);
            let now = edge(&sheet_kernel(1.5), from, direction);
            assert!(now - before < 0.9, "{from}: {before} -> {now}");
        }
        let before = edge(&sheet_kernel(0.0), top.0, top.1);
        let now = edge(&sheet_kernel(1.5), top.0, top.1);
        assert!(now - before < 0.5, "top edge: {before} -> {now}");
    }

    #[test]
    fn with_the_sheet_frame_held_the_gradient_is_the_distances() {
        let kernel = sheet_kernel(2.5);
        let sheet = Vec3::new(0.3, 0.9, -0.2).normalize().extend(0.7);
        for offset in [
            Vec3::new(0.4, 0.2, 3.0),
            Vec3::new(-2.0, 0.5, 1.0),
            Vec3::new(0.1, -0.3, 0.2),
        ] {
            let (_, g) = kernel.distance(offset, sheet);
            let e = 1e-3;
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                let fd = (kernel.distance(offset + axis * e, sheet).0
                    - kernel.distance(offset - axis * e, sheet).0)
                    / (2.0 * e);
                assert!(
                    (fd - g.dot(axis)).abs() < 2e-3,
                    "{offset} {axis}: {fd} vs {g}"
                );
            }
        }
        // Without a sheet, or without a bridge, it is the offset's length.
        let o = Vec3::new(1.0, 2.0, 2.0);
        assert_eq!(kernel.distance(o, Vec4::ZERO).0, 3.0);
        assert_eq!(sheet_kernel(0.0).distance(o, sheet).0, 3.0);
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
