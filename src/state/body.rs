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

use crate::sequence::Dimension;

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
    let (lo, hi) = (
        free_count(dimension, support_factor),
        body_count(dimension, support_factor),
    );
    let t = ((neighbours as f32 - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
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
