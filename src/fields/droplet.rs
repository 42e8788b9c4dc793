//! Elongated droplets (paper §4.1, DESIGN.md §5): a skeleton along the
//! particle's recent trajectory, a head radius r_t calibrated so that the
//! visible area (2D) or volume (3D) stays that of the resting particle, and
//! a cubic tail radius profile with mid tangent m.
//!
//! The field is φ = φ_max (2h³ − 3h² + 1) with h(q) = min over skeleton
//! points s(u) of |q − s(u)| / (k r_s(u)): the union of scaled discs along
//! the skeleton, never "the nearest skeleton point scaled by its radius"
//! (which would cut the head in half as soon as a tail appears).

use glam::Vec3;

use super::profile::{falloff, hermite_basis, iso_h};
use crate::sequence::Dimension;

/// Tail radius r_s(u) / r_t for u ∈ [0, 1] (0 at the head): a cubic spline
/// through 1 at u = 0, ½ at u = ½ with slope −m, 0 at u = 1, flat at both ends.
pub fn tail_radius(u: f32, m: f32) -> f32 {
    // Hermite on each half with tangents scaled by the half's length (½).
    let r = if u <= 0.5 {
        let (h00, _, h01, h11) = hermite_basis(u / 0.5);
        h00 + 0.5 * h01 - 0.5 * m * h11
    } else if u < 1.0 {
        let (h00, h10, _, _) = hermite_basis((u - 0.5) / 0.5);
        0.5 * h00 - 0.5 * m * h10
    } else {
        0.0
    };
    r.max(0.0)
}

/// Builds the skeleton: from the current position back through the
/// history (newest first), a joint whenever the trajectory is at least
/// `joint_spacing` from the last joint, clamped to `max_length`.
pub fn skeleton(history: &[Vec3], joint_spacing: f32, max_length: f32) -> Vec<Vec3> {
    let mut joints = Vec::with_capacity(history.len());
    let Some(&head) = history.first() else {
        return joints;
    };
    joints.push(head);
    let mut length = 0.0;
    for &p in &history[1..] {
        let last = *joints.last().expect("head is a joint");
        let step = (p - last).length();
        if step < joint_spacing {
            continue;
        }
        if length + step >= max_length {
            let rest = max_length - length;
            if rest > 1e-6 * max_length.max(1e-12) {
                joints.push(last + (p - last) * (rest / step));
            }
            break;
        }
        length += step;
        joints.push(p);
    }
    joints
}

fn polyline_length(joints: &[Vec3]) -> f32 {
    joints.windows(2).map(|w| (w[1] - w[0]).length()).sum()
}

/// Area (2D) or volume (3D) of the union of discs (balls) of radius
/// r_s(u) = tail_radius(u, m) along a straight skeleton of length λ, for a
/// head radius of 1.
fn unit_measure(lambda: f32, m: f32, dimension: Dimension) -> f64 {
    const NU: usize = 192;
    const NX: usize = 384;
    let radii: Vec<f64> = (0..=NU)
        .map(|k| tail_radius(k as f32 / NU as f32, m) as f64)
        .collect();
    let lambda = lambda as f64;
    let (x0, x1) = (-1.0, lambda + 1.0);
    let dx = (x1 - x0) / NX as f64;
    let mut total = 0.0;
    for ix in 0..NX {
        let x = x0 + (ix as f64 + 0.5) * dx;
        let mut w2: f64 = 0.0;
        // Only discs whose centre is within 1 of x can reach it.
        let (lo, hi) = if lambda > 0.0 {
            (
                ((x - 1.0) / lambda * NU as f64).floor().max(0.0) as usize,
                ((x + 1.0) / lambda * NU as f64).ceil().min(NU as f64) as usize,
            )
        } else {
            (0, 0)
        };
        for (k, r) in radii.iter().enumerate().take(hi + 1).skip(lo) {
            let c = if NU > 0 {
                lambda * k as f64 / NU as f64
            } else {
                0.0
            };
            w2 = w2.max(r * r - (x - c) * (x - c));
        }
        if w2 > 0.0 {
            total += match dimension {
                Dimension::Two => 2.0 * w2.sqrt(),
                Dimension::Three => std::f64::consts::PI * w2,
            } * dx;
        }
    }
    total
}

/// Head radius r_t / R as a function of tail length L / R, such that the
/// droplet's visible area (volume) equals that of a resting particle.
/// Computed once per (m, dimension) — a shape parameter change rebuilds it.
#[derive(Debug, Clone)]
pub struct HeadRadiusTable {
    pub m: f32,
    pub dimension: Dimension,
    step: f32,
    values: Vec<f32>,
}

impl HeadRadiusTable {
    /// Largest tail length (in R) the table covers.
    pub const MAX_LENGTH: f32 = 64.0;

    pub fn new(m: f32, dimension: Dimension) -> Self {
        // The measure scales as r_t^d · M(L / r_t): tabulate M over λ = L / r_t
        // (log-spaced) once, then solve for r_t at each L.
        let lambdas: Vec<f32> = std::iter::once(0.0)
            .chain((0..96).map(|i| 0.01 * (1.09f32).powi(i)))
            .collect();
        let measures: Vec<f64> = lambdas
            .iter()
            .map(|&l| unit_measure(l, m, dimension))
            .collect();
        let measure_at = |lambda: f32| -> f64 {
            let i = lambdas.partition_point(|&l| l <= lambda);
            if i == 0 {
                return measures[0];
            }
            if i >= lambdas.len() {
                // Beyond the table the tail term grows linearly in λ.
                let n = lambdas.len() - 1;
                let slope = (measures[n] - measures[n - 1]) / (lambdas[n] - lambdas[n - 1]) as f64;
                return measures[n] + slope * (lambda - lambdas[n]) as f64;
            }
            let (a, b) = (lambdas[i - 1], lambdas[i]);
            let t = ((lambda - a) / (b - a)) as f64;
            measures[i - 1] * (1.0 - t) + measures[i] * t
        };
        let rest = match dimension {
            Dimension::Two => std::f64::consts::PI,
            Dimension::Three => 4.0 / 3.0 * std::f64::consts::PI,
        };
        let d = dimension.count() as i32;
        let step = 1.0 / 16.0;
        let count = (Self::MAX_LENGTH / step) as usize + 1;
        let values = (0..count)
            .map(|i| {
                let length = i as f32 * step;
                let (mut lo, mut hi) = (1e-4f32, 1.0f32);
                for _ in 0..40 {
                    let r = 0.5 * (lo + hi);
                    let measure = (r as f64).powi(d) * measure_at(length / r);
                    if measure > rest { hi = r } else { lo = r }
                }
                0.5 * (lo + hi)
            })
            .collect();
        Self {
            m,
            dimension,
            step,
            values,
        }
    }

    /// r_t / R for a skeleton of length `length_over_r` = L / R.
    pub fn head_radius(&self, length_over_r: f32) -> f32 {
        let x = (length_over_r / self.step).clamp(0.0, (self.values.len() - 1) as f32);
        let i = (x.floor() as usize).min(self.values.len() - 2);
        let t = x - i as f32;
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }
}

/// A node of a droplet's skeleton: a point and the radius there, already
/// scaled by k (the field reaches zero at this distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkeletonNode {
    pub center: Vec3,
    pub reach: f32,
}

/// Nodes along a skeleton for the union of discs of radius r_t · r_s(u):
/// between two nodes the radius is taken as linear, and the union of discs
/// along such a tapered segment is evaluated exactly ([`nodes_h`]). Nodes
/// are spaced min(1.5 r, L/10), but at least r_t/10 and L/32 (measured:
/// under 1% area error for lengths 0.5R–16R and m in 0.2–1.2, at most 33
/// nodes); the tail ends in a point. Radii are scaled by `k` so that the 0.5
/// contour has radius r.
pub fn skeleton_nodes(
    joints: &[Vec3],
    head_radius: f32,
    m: f32,
    k: f32,
    out: &mut Vec<SkeletonNode>,
) {
    out.push(SkeletonNode {
        center: joints[0],
        reach: k * head_radius,
    });
    if joints.len() < 2 {
        return;
    }
    let length = polyline_length(joints);
    if length <= 0.0 {
        return;
    }
    let floor = (0.1 * head_radius).max(length / 32.0);
    // Walk the polyline once, segment by segment.
    let mut segment = 0usize;
    let mut segment_start = 0.0f32;
    let mut segment_len = (joints[1] - joints[0]).length();
    let mut s = 0.0f32;
    loop {
        let r = head_radius * tail_radius(s / length, m);
        s += (1.5 * r).min(length / 10.0).max(floor);
        if s >= length {
            out.push(SkeletonNode {
                center: joints[joints.len() - 1],
                reach: 0.0,
            });
            return;
        }
        while s > segment_start + segment_len && segment + 2 < joints.len() {
            segment_start += segment_len;
            segment += 1;
            segment_len = (joints[segment + 1] - joints[segment]).length();
        }
        let t = ((s - segment_start) / segment_len.max(1e-12)).clamp(0.0, 1.0);
        let center = joints[segment] + (joints[segment + 1] - joints[segment]) * t;
        out.push(SkeletonNode {
            center,
            reach: k * head_radius * tail_radius(s / length, m),
        });
    }
}

/// h(q) = min over the skeleton of |q − c| / r(c) for a run of nodes (one
/// node: a disc), with the closest point and its reach. Between two nodes
/// the reach is linear and the minimiser has a closed form: d/dt of
/// |u − t s|² / (r_a + t d)² = 0 gives t* = (B r_a + d A) / (C r_a + B d)
/// with A = |u|², B = u·s, C = |s|². Each node's disc is tested once, a
/// segment's interior only where q is within its bounding sphere and t* is
/// inside the segment.
#[inline]
pub fn nodes_h(nodes: &[SkeletonNode], q: Vec3) -> (f32, Vec3, f32) {
    let mut best = (f32::INFINITY, Vec3::ZERO, 1.0f32);
    let mut best_ratio = f32::INFINITY;
    for n in nodes {
        if n.reach > 0.0 {
            let ratio = (q - n.center).length_squared() / (n.reach * n.reach);
            if ratio < best_ratio {
                best_ratio = ratio;
                best = (0.0, n.center, n.reach);
            }
        }
    }
    for w in nodes.windows(2) {
        let (a, b) = (w[0], w[1]);
        let s = b.center - a.center;
        let mid = a.center + 0.5 * s;
        let bound = 0.5 * s.length() + a.reach.max(b.reach);
        if (q - mid).length_squared() >= bound * bound {
            continue;
        }
        let u = q - a.center;
        let (aa, bb, cc) = (u.length_squared(), u.dot(s), s.length_squared());
        let d = b.reach - a.reach;
        let denominator = cc * a.reach + bb * d;
        if denominator.abs() <= 1e-20 {
            continue;
        }
        let t = (bb * a.reach + d * aa) / denominator;
        if t <= 0.0 || t >= 1.0 {
            continue; // the minimum is at a node, already tested
        }
        let r = a.reach + t * d;
        if r <= 1e-12 {
            continue;
        }
        let ratio = (aa - 2.0 * t * bb + t * t * cc).max(0.0) / (r * r);
        if ratio < best_ratio {
            best_ratio = ratio;
            best = (0.0, a.center + s * t, r);
        }
    }
    best.0 = best_ratio.sqrt();
    best
}

/// The droplet falloff at h with its gradient, from the closest skeleton
/// point `c` and its reach (by the envelope theorem, ∇h = (q − c)/(|q − c| r)).
#[inline]
pub fn falloff_at(h: f32, q: Vec3, c: Vec3, reach: f32, phi_max: f32) -> (f32, Vec3) {
    if h >= 1.0 {
        return (0.0, Vec3::ZERO);
    }
    let (value, slope) = falloff(h, phi_max);
    let offset = q - c;
    let d = offset.length();
    let gradient = if d > 0.0 && reach > 0.0 {
        offset * (slope / (d * reach))
    } else {
        Vec3::ZERO
    };
    (value, gradient)
}

/// Value and gradient of a droplet's field from all its nodes.
#[inline]
pub fn evaluate(nodes: &[SkeletonNode], q: Vec3, phi_max: f32) -> (f32, Vec3) {
    let (h, c, reach) = nodes_h(nodes, q);
    falloff_at(h, q, c, reach, phi_max)
}

/// The scale k that makes a droplet's 0.5 contour lie at its radius.
pub fn contour_scale(phi_max: f32) -> f32 {
    1.0 / iso_h(phi_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tail_profile_meets_its_conditions() {
        for m in [0.2, 0.6, 1.2] {
            assert!((tail_radius(0.0, m) - 1.0).abs() < 1e-6);
            assert!((tail_radius(0.5, m) - 0.5).abs() < 1e-6);
            assert!(tail_radius(1.0, m).abs() < 1e-6);
            let e = 1e-3;
            let slope = (tail_radius(0.5 + e, m) - tail_radius(0.5 - e, m)) / (2.0 * e);
            assert!((slope + m).abs() < 1e-2, "m={m}: slope {slope}");
        }
    }

    #[test]
    fn head_radius_table_matches_the_design_figures() {
        // DESIGN.md §5: r_t/R ≈ 1.00, 0.997, 0.985, 0.874, 0.624, 0.366 at L/R = 0.25, 0.5, 1, 2, 4, 8.
        let table = HeadRadiusTable::new(0.6, Dimension::Two);
        for (l, expected) in [
            (0.25, 1.0),
            (0.5, 0.997),
            (1.0, 0.985),
            (2.0, 0.874),
            (4.0, 0.624),
            (8.0, 0.366),
        ] {
            let r = table.head_radius(l);
            assert!(
                (r - expected).abs() < 0.02,
                "L/R = {l}: r_t/R = {r}, design says {expected}"
            );
        }
        assert!((table.head_radius(0.0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn skeleton_follows_the_trajectory_and_is_clamped() {
        let history: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32 * 0.3, 0.0, 0.0))
            .collect();
        let joints = skeleton(&history, 0.5, 2.0);
        assert_eq!(joints[0], Vec3::ZERO);
        for w in joints.windows(2) {
            assert!((w[1] - w[0]).length() >= 0.5 - 1e-6 || w[1].x >= 1.999);
        }
        assert!((polyline_length(&joints) - 2.0).abs() < 1e-5);
        assert_eq!(skeleton(&[Vec3::ONE], 0.5, 2.0), vec![Vec3::ONE]);
    }
}
