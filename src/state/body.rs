//! Body membership (DESIGN.md §5, "Bodies and droplets"): how much a
//! particle belongs to a water body rather than flying free, from its
//! neighbour count within the support radius, smoothed over its recent
//! frames. The fields draw members of a body as one smooth surface and give
//! tails only to particles that are leaving or have left a body.
//!
//! Counting neighbours within h = 4R makes this independent of the
//! resolution: a resting 2D body has about 12 neighbours inside, 5 on its
//! top row; a 3D one about 30 inside, 15 on its faces and 8 on its edges. A particle with
//! at most [`free_count`] neighbours is free (0), one with at least
//! [`body_count`] a member (1), smoothly between. The counts are low on
//! purpose: three or four particles flying together are a small blob of
//! water, and side-by-side tails of theirs would be a striped ribbon with
//! pinholes (measured on the spray of dambreak2d16k).
//!
//! In 3D a thin sheet is counted as the 2D body it is ([`with_sheets`]):
//! a splash sheet thrown up a wall is one or two particles thick, so per
//! volume its particles have too few neighbours to be members (an MLS-MPM
//! sheet lines them up in rows about 6 R apart, 3–5 neighbours each) and
//! were drawn as rows of beads. Where a particle's neighbours within twice
//! the support radius lie in a plane, its membership follows the sheet's
//! number density per area instead.

use glam::{Mat3, Vec3};

use crate::parallel::{Execution, map_indices};
use crate::sequence::Dimension;
use crate::spatial::{NeighbourLists, UniformGrid};
use crate::util::symmetric3;

/// Share of the new measurement taken each frame when a particle leaves a
/// body (the rest is its previous value): a droplet leaving a body grows
/// its tail over a few frames instead of popping.
pub const LEAVING_RATE: f32 = 0.5;
/// The same when it joins one: a droplet falling into a pool merges within
/// about three frames.
pub const JOINING_RATE: f32 = 0.7;
/// Within this of 0 or 1 the membership settles there, so members draw no
/// droplet at all and free droplets no body surface.
const SETTLE: f32 = 0.03;

/// The neighbour count at or below which a particle is free.
pub fn free_count(dimension: Dimension, support_factor: f32) -> f32 {
    match dimension {
        Dimension::Two => 1.0 * (support_factor / 4.0).powi(2),
        Dimension::Three => 2.0 * (support_factor / 4.0).powi(3),
    }
}

/// The neighbour count at or above which a particle is a body member (a
/// top-row particle of a resting body has about this many).
pub fn body_count(dimension: Dimension, support_factor: f32) -> f32 {
    match dimension {
        Dimension::Two => 4.0 * (support_factor / 4.0).powi(2),
        Dimension::Three => 6.0 * (support_factor / 4.0).powi(3),
    }
}

/// Body membership in [0, 1] of a particle with `neighbours` neighbours.
pub fn membership(neighbours: usize, dimension: Dimension, support_factor: f32) -> f32 {
    membership_of_count(neighbours as f32, dimension, support_factor)
}

fn membership_of_count(count: f32, dimension: Dimension, support_factor: f32) -> f32 {
    let (lo, hi) = (
        free_count(dimension, support_factor),
        body_count(dimension, support_factor),
    );
    let t = ((count - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A sheet's neighbourhood spreads in two directions: its middle spread
/// (standard deviation) is at least this share of the largest. A line of
/// particles (a ligament, a row of droplets) is not a sheet.
pub const SHEET_SPREAD: f32 = 0.4;

/// The fewest particles (itself included) within twice the support radius
/// that a particle's neighbourhood needs to be told a sheet: fewer always
/// lie near some plane.
pub const SHEET_MIN_POINTS: usize = 6;

/// Whether a neighbourhood whose covariance has the eigenvalues `variances`
/// (ascending) is a thin sheet: its smallest spread at most `flatness` of
/// its largest, its middle one at least [`SHEET_SPREAD`] of it. (The
/// half-ball under a flat face of a body has 0.55: a body's faces are not
/// sheets; a single or double layer of particles at twice the support
/// radius has 0.01–0.25.)
pub fn is_sheet(variances: [f32; 3], flatness: f32) -> bool {
    let [lo, mid, hi] = variances;
    hi > 0.0 && lo <= flatness * flatness * hi && mid >= SHEET_SPREAD * SHEET_SPREAD * hi
}

/// The membership of a particle of a sheet with `wide` other particles
/// within twice the support radius: that of a 2D body's particle with
/// `wide / 4` neighbours within the support (the disc of twice the radius
/// has four times the area). A sheet as dense as a resting layer (spacing
/// 2 R) is a member, one with about 4 R between particles a member still,
/// and one with about 8 R between them free.
pub fn sheet_membership(wide: usize, support_factor: f32) -> f32 {
    membership_of_count(wide as f32 / 4.0, Dimension::Two, support_factor)
}

/// The counted memberships of a 3D frame (`counted`, by volume) raised
/// where a particle belongs to a thin sheet ([`is_sheet`] of its
/// neighbourhood within twice the support radius `support`): to
/// [`sheet_membership`] of that neighbourhood. Only particles that are not
/// full members and have a neighbour within the support are looked at, so
/// isolated droplets stay droplets and the bulk costs nothing.
pub fn with_sheets(
    positions: &[Vec3],
    neighbours: &NeighbourLists,
    counted: Vec<f32>,
    support: f32,
    flatness: f32,
    support_factor: f32,
    execution: Execution,
) -> Vec<f32> {
    let candidate = |i: usize| counted[i] < 1.0 && neighbours.count(i) >= 1;
    if flatness <= 0.0 || !(0..counted.len()).any(candidate) {
        return counted;
    }
    let wide = 2.0 * support;
    let grid = UniformGrid::for_radius(positions, wide, Dimension::Three);
    map_indices(counted.len(), execution, |i| {
        if !candidate(i) {
            return counted[i];
        }
        let x = positions[i];
        let (mut m, mut sum, mut outer) = (0usize, Vec3::ZERO, Mat3::ZERO);
        grid.for_each_candidate(x, |j| {
            let d = positions[j as usize] - x;
            if d.length_squared() < wide * wide {
                m += 1;
                sum += d;
                outer += Mat3::from_cols(d * d.x, d * d.y, d * d.z);
            }
        });
        if m < SHEET_MIN_POINTS {
            return counted[i];
        }
        let mean = sum / m as f32;
        let covariance =
            outer * (1.0 / m as f32) - Mat3::from_cols(mean * mean.x, mean * mean.y, mean * mean.z);
        if !is_sheet(symmetric3::eigenvalues(covariance), flatness) {
            return counted[i];
        }
        counted[i].max(sheet_membership(m - 1, support_factor))
    })
}

/// A particle's membership from its own and the largest of its
/// neighbours' (within the support radius): a droplet flying beside a body
/// counts as half a member, so it draws no tail — side by side with the
/// body, a tail would be a strand glued to it (measured on the jet of
/// SPlisHSPlasH's fountain2d).
pub fn with_neighbours(own: f32, nearest_member: f32) -> f32 {
    own.max(0.5 * nearest_member)
}

/// This frame's smoothed membership from the previous one (`None` for a
/// particle new in this frame) and this frame's measurement.
pub fn smoothed(previous: Option<f32>, now: f32) -> f32 {
    let Some(p) = previous else { return now };
    let rate = if now > p { JOINING_RATE } else { LEAVING_RATE };
    let next = p + rate * (now - p);
    if next > 1.0 - SETTLE {
        1.0
    } else if next < SETTLE {
        0.0
    } else {
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_particles_are_zero_and_top_rows_are_members() {
        assert_eq!(membership(0, Dimension::Two, 4.0), 0.0);
        assert_eq!(membership(1, Dimension::Two, 4.0), 0.0);
        assert_eq!(membership(4, Dimension::Two, 4.0), 1.0);
        assert_eq!(membership(12, Dimension::Two, 4.0), 1.0);
        assert!((0.2..0.8).contains(&membership(2, Dimension::Two, 4.0)));
        assert_eq!(membership(2, Dimension::Three, 4.0), 0.0);
        // The edge of a resting 3D block (about 8 neighbours) is a member.
        assert_eq!(membership(8, Dimension::Three, 4.0), 1.0);
        assert_eq!(membership(15, Dimension::Three, 4.0), 1.0);
    }

    /// `n` particles of a single-layer sheet in the plane z = 0, on a
    /// jittered square lattice of spacing `spacing` (R = 1), centred on
    /// the origin.
    fn sheet(side: usize, spacing: f32, seed: u64) -> Vec<Vec3> {
        let mut rng = crate::util::XorShift::new(seed);
        let half = (side as f32 - 1.0) * spacing / 2.0;
        let mut out = Vec::new();
        for j in 0..side {
            for i in 0..side {
                let p = Vec3::new(i as f32 * spacing - half, j as f32 * spacing - half, 0.0);
                out.push(
                    p + Vec3::new(
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                        rng.range(-0.3, 0.3),
                    ),
                );
            }
        }
        out
    }

    /// The memberships of `positions` (R = 1, support 4 R) counted by
    /// volume and with sheets.
    fn memberships(positions: &[Vec3], flatness: f32) -> Vec<f32> {
        let lists = NeighbourLists::build(positions, 4.0, Dimension::Three, Execution::Sequential);
        let counted = (0..positions.len())
            .map(|i| membership(lists.count(i), Dimension::Three, 4.0))
            .collect();
        with_sheets(
            positions,
            &lists,
            counted,
            4.0,
            flatness,
            4.0,
            Execution::Sequential,
        )
    }

    #[test]
    fn sheets_are_flat_and_spread_and_a_body_face_is_not() {
        assert!(is_sheet([0.01, 3.0, 4.0], 0.3));
        assert!(!is_sheet([0.01, 0.1, 4.0], 0.3), "a line");
        assert!(!is_sheet([1.0, 3.0, 4.0], 0.3), "a ball");
        // The half-ball under a flat face: variances 0.0594 and 0.2 of a².
        assert!(!is_sheet([0.0594, 0.2, 0.2], 0.3));
        assert!(!is_sheet([0.0, 0.0, 0.0], 0.3));
        // A dense sheet is a member, a sparse one free.
        assert_eq!(sheet_membership(50, 4.0), 1.0);
        assert_eq!(sheet_membership(16, 4.0), 1.0);
        assert!((0.1..0.9).contains(&sheet_membership(9, 4.0)));
        assert_eq!(sheet_membership(4, 4.0), 0.0);
    }

    #[test]
    fn a_sparse_sheet_is_a_body_and_clusters_lines_and_droplets_are_not() {
        // A sheet at spacing 3 R: 4 neighbours each by volume (half a member).
        let s = sheet(12, 3.0, 7);
        let by_volume = memberships(&s, 0.0);
        let with = memberships(&s, 0.3);
        let interior: Vec<usize> = (0..s.len())
            .filter(|&i| s[i].x.abs() < 10.0 && s[i].y.abs() < 10.0)
            .collect();
        let mean = |g: &[f32]| interior.iter().map(|&i| g[i]).sum::<f32>() / interior.len() as f32;
        assert!(mean(&by_volume) < 0.7, "by volume {}", mean(&by_volume));
        assert!(interior.iter().all(|&i| with[i] == 1.0), "{:?}", with);
        // Never lower than by volume.
        assert!(with.iter().zip(&by_volume).all(|(a, b)| a >= b));

        // Far from the sheet: a compact cluster of five, a line of droplets
        // 2.5 R apart, a cloud of spray, and a lone droplet.
        let far = Vec3::new(200.0, 0.0, 0.0);
        let mut others: Vec<Vec3> = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            Vec3::new(1.0, 1.0, 0.0),
        ]
        .iter()
        .map(|&p| far + p * 1.5)
        .collect();
        others.extend((0..12).map(|k| far + Vec3::new(0.0, 60.0 + 2.5 * k as f32, 0.0)));
        let mut rng = crate::util::XorShift::new(11);
        others.extend((0..60).map(|_| {
            far + Vec3::new(0.0, -80.0, 0.0)
                + Vec3::new(
                    rng.range(-9.0, 9.0),
                    rng.range(-9.0, 9.0),
                    rng.range(-9.0, 9.0),
                )
        }));
        others.push(far + Vec3::new(0.0, 0.0, 90.0));
        let (with, by_volume) = (memberships(&others, 0.3), memberships(&others, 0.0));
        let cloud = 17..77;
        for i in (0..others.len()).filter(|i| !cloud.contains(i)) {
            assert_eq!(with[i], by_volume[i], "particle {i}");
        }
        // A random cloud may look flat here and there, by chance, at its edge.
        let raised: f32 = cloud.clone().map(|i| with[i] - by_volume[i]).sum::<f32>() / 60.0;
        assert!(
            raised < 0.02,
            "the spray cloud raised by {raised} on average"
        );
    }

    #[test]
    fn a_droplet_beside_a_body_is_half_a_member() {
        assert_eq!(with_neighbours(0.0, 1.0), 0.5);
        assert_eq!(with_neighbours(0.0, 0.0), 0.0);
        assert_eq!(with_neighbours(0.8, 1.0), 0.8);
    }

    #[test]
    fn leaving_a_body_takes_a_few_frames_and_settles() {
        let mut g = Some(1.0);
        let mut seen = Vec::new();
        for _ in 0..12 {
            let next = smoothed(g, 0.0);
            seen.push(next);
            g = Some(next);
        }
        assert_eq!(seen[0], 0.5);
        assert!(seen[1] > 0.0 && seen[1] < 0.5);
        assert_eq!(*seen.last().unwrap(), 0.0);
        assert_eq!(smoothed(Some(0.99), 1.0), 1.0);
        // Joining is quicker: three frames from free to member.
        let joined = smoothed(Some(smoothed(Some(smoothed(Some(0.0), 1.0)), 1.0)), 1.0);
        assert_eq!(joined, 1.0);
        assert_eq!(smoothed(None, 0.3), 0.3);
    }
}
