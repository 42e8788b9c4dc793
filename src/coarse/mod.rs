//! Coarse visual particles (the paper's §6.7 future work: the effects made
//! at a coarser scale than the simulation; issue 23).
//!
//! The paper's look is tied to the simulation's resolution: at a small
//! particle radius R the droplets, carved crests, bubbles and foam shrink
//! to specks. With an effect radius E (`effect_radius`, in R) the state
//! machine and the shapes run on coarse visual particles of radius E·R
//! instead, each a cluster of about E^d simulation particles: droplets,
//! crests, bubbles, foam and the water body are made as a simulation E
//! times coarser would make them. (Drawing the body from every simulation
//! particle instead was tried: the members of coarse body particles in a
//! spray were then drawn as specks of body, and a wave simulated at 48K
//! particles showed 4× the isolated droplets of the same wave at 3K.)
//!
//! A cluster keeps its identity from frame to frame: its members are
//! followed by id, and it stands where their mean is. Each frame:
//! 1. every particle that was a member of a cluster in the frame before
//!    stays in it while it lies within [`KEEP`] E·R of the cluster's mean
//!    (its members' mean now); one farther away has torn off and leaves;
//! 2. a particle without a cluster (new, or torn off) joins the nearest
//!    cluster whose mean is within [`JOIN`] E·R;
//! 3. the rest seed new clusters, in file order, each at least
//!    [`seed_spacing`] E·R from every cluster and seed (a Poisson-disk
//!    sampling, which leaves about one seed per (2E·R)^d), and join the
//!    nearest seed or cluster;
//! 4. a cluster of less than half E^d members merges into the nearest
//!    cluster within [`JOIN`] E·R that is not smaller, where the two make at
//!    most [`MERGED_MOST`] full ones (fragments left by tearing do not pile
//!    up).
//!
//! A cluster is a coarse particle at its members' mean position and
//! velocity, with their count: its volume is theirs (a droplet of k
//! members is drawn with the area or volume of k simulation particles, and
//! the kinematics weigh it k/E^d of a full particle).
//! The state machine's history, air and state then follow the cluster's id,
//! so they do not flicker as members come and go; a cluster that loses
//! every member ends. Everything is sequential over the frames (as the
//! state is) and deterministic: the same frames give the same clusters.

use std::sync::Arc;

use glam::{IVec3, Vec3};

use crate::sequence::id_hash::IdMap;
use crate::sequence::{Dimension, ParticleFrame};

/// A member stays in its cluster while within this of the cluster's mean,
/// in E·R (a cluster of E^d particles packed at spacing 2R spans about
/// 1.1 E·R in 2D, 1.25 E·R in 3D from its mean to its corners).
pub const KEEP: f32 = 1.6;
/// A particle without a cluster joins the nearest one within this, in E·R.
pub const JOIN: f32 = 1.2;
/// New clusters' seeds lie at least this far from every cluster and seed,
/// in E·R: a random sequential sampling of the plane at this spacing
/// leaves about one seed per (2E·R)² (0.547 of the plane jammed by discs
/// of diameter 1.67 E·R), one per (2E·R)³ in space at 1.8 E·R.
pub fn seed_spacing(dimension: Dimension) -> f32 {
    match dimension {
        Dimension::Two => 1.67,
        Dimension::Three => 1.8,
    }
}

/// The coarse visual particles of one frame.
#[derive(Debug, Clone)]
pub struct CoarseFrame {
    /// The clusters as particles: ids (the clusters'), mean positions and
    /// velocities, the simulation frame's number and time.
    pub particles: Arc<ParticleFrame>,
    /// Members of each cluster.
    pub counts: Vec<u32>,
    /// The cluster of each simulation particle of the frame (an index into
    /// `particles`).
    pub of_fine: Vec<u32>,
    /// The coarse particles of the frames before, newest first (for the
    /// droplets' trails), at most [`HISTORY`].
    pub history: Vec<Arc<ParticleFrame>>,
    /// The coarse radius E·R.
    pub radius: f32,
    /// E^d: the members of a full cluster.
    pub full_count: f32,
    /// The id the next new cluster takes.
    next_id: i64,
}

/// The same particles: number, time, ids, positions and velocities.
fn same_particles(a: &ParticleFrame, b: &ParticleFrame) -> bool {
    a.number == b.number
        && a.time == b.time
        && a.ids == b.ids
        && a.positions == b.positions
        && a.velocities == b.velocities
}

impl PartialEq for CoarseFrame {
    fn eq(&self, other: &Self) -> bool {
        same_particles(&self.particles, &other.particles)
            && self.counts == other.counts
            && self.of_fine == other.of_fine
            && self.history.len() == other.history.len()
            && self
                .history
                .iter()
                .zip(&other.history)
                .all(|(a, b)| same_particles(a, b))
            && self.radius == other.radius
            && self.next_id == other.next_id
    }
}

/// Frames of history a coarse frame keeps for the droplets' trails (the most `history_frames` takes).
pub const HISTORY: usize = 32;

impl CoarseFrame {
    /// The share of a full cluster's volume that coarse particle `i` has:
    /// its members over E^d.
    pub fn volume_share(&self, i: usize) -> f32 {
        self.counts[i] as f32 / self.full_count
    }

    /// [`volume_share`](Self::volume_share) of every coarse particle: their
    /// masses for the kinematics, their droplets' areas for the shapes.
    pub fn volume_shares(&self) -> Vec<f32> {
        (0..self.counts.len())
            .map(|i| self.volume_share(i))
            .collect()
    }

    /// The id the next new cluster takes (state files keep it).
    pub fn next_id(&self) -> i64 {
        self.next_id
    }

    /// A coarse frame as a state file keeps it: everything but the history,
    /// which the file gives from the frames before (their `particles`,
    /// newest first, at most [`HISTORY`]).
    pub fn from_stored(
        particles: Arc<ParticleFrame>,
        counts: Vec<u32>,
        of_fine: Vec<u32>,
        history: Vec<Arc<ParticleFrame>>,
        (radius, full_count): (f32, f32),
        next_id: i64,
    ) -> Self {
        Self {
            particles,
            counts,
            of_fine,
            history,
            radius,
            full_count,
            next_id,
        }
    }

    /// Approximate heap size in bytes, for the state store's budget.
    pub fn heap_bytes(&self) -> usize {
        self.particles.heap_bytes() + self.counts.len() * 4 + self.of_fine.len() * 4
    }
}

/// What coarsening a frame needs.
pub struct CoarsenInput<'a> {
    /// The simulation frame (velocities filled in).
    pub frame: &'a ParticleFrame,
    /// The frame before with its coarse particles (`None` for the first).
    pub previous: Option<(&'a ParticleFrame, &'a CoarseFrame)>,
    /// The simulation's particle radius R.
    pub radius: f32,
    /// E, in R (more than 1).
    pub effect_radius: f32,
    pub dimension: Dimension,
}

/// Where clusters or seeds lie, by cell of a given size, for nearest
/// queries within one cell's reach.
struct Cells {
    size: f32,
    cells: IdMap<Vec<u32>>,
    planar: bool,
}

impl Cells {
    fn new(size: f32, planar: bool) -> Self {
        Self {
            size,
            cells: IdMap::default(),
            planar,
        }
    }

    fn cell(&self, p: Vec3) -> IVec3 {
        // (Clamped so that a neighbouring cell never overflows.)
        let c = (p / self.size)
            .floor()
            .clamp(Vec3::splat(-1e9), Vec3::splat(1e9));
        IVec3::new(
            c.x as i32,
            c.y as i32,
            if self.planar { 0 } else { c.z as i32 },
        )
    }

    fn key(c: IVec3) -> i64 {
        // 21 bits per axis, wrapping: a collision only merges two lists.
        let m = (1i64 << 21) - 1;
        ((c.x as i64) & m) | (((c.y as i64) & m) << 21) | (((c.z as i64) & m) << 42)
    }

    fn insert(&mut self, p: Vec3, item: u32) {
        self.cells
            .entry(Self::key(self.cell(p)))
            .or_default()
            .push(item);
    }

    /// The item nearest to `p` within `reach` (at most the cell size) by
    /// `position`, the lowest index on a tie.
    fn nearest(&self, p: Vec3, reach: f32, position: impl Fn(u32) -> Vec3) -> Option<u32> {
        self.nearest_where(p, reach, position, |_| true)
    }

    /// [`nearest`](Self::nearest) among the items `take` accepts.
    fn nearest_where(
        &self,
        p: Vec3,
        reach: f32,
        position: impl Fn(u32) -> Vec3,
        take: impl Fn(u32) -> bool,
    ) -> Option<u32> {
        let c = self.cell(p);
        let mut best: Option<(f32, u32)> = None;
        let z = if self.planar { 0 } else { 1 };
        for dz in -z..=z {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let Some(items) = self.cells.get(&Self::key(c + IVec3::new(dx, dy, dz))) else {
                        continue;
                    };
                    for &item in items {
                        let d2 = (position(item) - p).length_squared();
                        if d2 <= reach * reach
                            && best.is_none_or(|(b, i)| d2 < b || (d2 == b && item < i))
                            && take(item)
                        {
                            best = Some((d2, item));
                        }
                    }
                }
            }
        }
        best.map(|b| b.1)
    }
}

const NONE: u32 = u32::MAX;

/// The mean position and the member count of each of `clusters` clusters
/// (`of_fine`: each particle's, [`NONE`] for none; an empty one's mean is 0).
fn cluster_means(frame: &ParticleFrame, of_fine: &[u32], clusters: usize) -> (Vec<Vec3>, Vec<u32>) {
    let mut sum = vec![Vec3::ZERO; clusters];
    let mut count = vec![0u32; clusters];
    for (i, &c) in of_fine.iter().enumerate() {
        if c != NONE {
            sum[c as usize] += frame.positions[i];
            count[c as usize] += 1;
        }
    }
    let mean = sum
        .iter()
        .zip(&count)
        .map(|(s, &k)| if k > 0 { *s / k as f32 } else { Vec3::ZERO })
        .collect();
    (mean, count)
}

/// A small cluster merges only where the two make at most this many full
/// clusters.
pub const MERGED_MOST: f32 = 1.25;

/// Step 4 of [`coarsen`]: small clusters merge into a neighbour, the
/// smallest first (then the lowest index), each into the nearest cluster
/// within `join` of its mean that is not smaller and has not merged away.
fn merge_small(
    frame: &ParticleFrame,
    of_fine: &mut [u32],
    clusters: usize,
    full: f32,
    join: f32,
    planar: bool,
) {
    let (mean, count) = cluster_means(frame, of_fine, clusters);
    let mut small: Vec<usize> = (0..clusters)
        .filter(|&c| count[c] > 0 && (count[c] as f32) < 0.5 * full)
        .collect();
    if small.is_empty() {
        return;
    }
    small.sort_by_key(|&c| (count[c], c));
    let mut cells = Cells::new(join, planar);
    for c in 0..clusters {
        if count[c] > 0 {
            cells.insert(mean[c], c as u32);
        }
    }
    // Where each cluster's members go (itself unless merged).
    let mut into: Vec<u32> = (0..clusters as u32).collect();
    let mut size = count.clone();
    for c in small {
        if into[c] != c as u32 {
            continue;
        }
        let target = cells.nearest_where(
            mean[c],
            join,
            |k| mean[k as usize],
            |k| {
                let k = k as usize;
                k != c
                    && into[k] == k as u32
                    && size[k] >= size[c]
                    && (size[k] + size[c]) as f32 <= MERGED_MOST * full
            },
        );
        if let Some(k) = target {
            into[c] = k;
            size[k as usize] += size[c];
            size[c] = 0;
        }
    }
    for c in of_fine.iter_mut() {
        *c = into[*c as usize];
    }
}

/// The coarse particles of `input.frame`, following the clusters of the
/// frame before (see the module's documentation).
pub fn coarsen(input: CoarsenInput) -> CoarseFrame {
    let CoarsenInput {
        frame,
        previous,
        radius,
        effect_radius,
        dimension,
    } = input;
    let rc = radius * effect_radius;
    let n = frame.len();
    let planar = dimension == Dimension::Two;
    // Clusters carried from the frame before: (id, member sum, count).
    let mut ids: Vec<i64> = Vec::new();
    let mut of_fine = vec![NONE; n];
    let mut next_id = 0;
    if let Some((before, coarse)) = previous {
        next_id = coarse.next_id;
        ids = coarse.particles.ids.clone();
        for (i, &id) in frame.ids.iter().enumerate() {
            if let Some(j) = before.index_of(id) {
                of_fine[i] = coarse.of_fine[j];
            }
        }
    }
    let means = |of_fine: &[u32], clusters: usize| cluster_means(frame, of_fine, clusters);
    // 1. Members torn off their cluster leave it: those beyond KEEP of the
    //    mean of the members that are not (so that one member flying off
    //    does not pull the mean away from the others).
    let keep = KEEP * rc;
    let carried = of_fine.clone();
    let beyond = |mean: &[Vec3], i: usize| {
        let c = carried[i];
        c != NONE && (frame.positions[i] - mean[c as usize]).length_squared() > keep * keep
    };
    let (mean, _) = means(&carried, ids.len());
    let staying: Vec<u32> = (0..n)
        .map(|i| if beyond(&mean, i) { NONE } else { carried[i] })
        .collect();
    let (mean, _) = means(&staying, ids.len());
    for (i, c) in of_fine.iter_mut().enumerate() {
        if beyond(&mean, i) {
            *c = NONE;
        }
    }
    let (mean, count) = means(&of_fine, ids.len());
    // 2. Particles without a cluster join the nearest one within JOIN.
    let spacing = seed_spacing(dimension) * rc;
    let mut cells = Cells::new(keep.max(spacing), planar);
    for (c, m) in mean.iter().enumerate() {
        if count[c] > 0 {
            cells.insert(*m, c as u32);
        }
    }
    let join = JOIN * rc;
    let mut free = Vec::new();
    for (i, c) in of_fine.iter_mut().enumerate() {
        if *c == NONE {
            match cells.nearest(frame.positions[i], join, |k| mean[k as usize]) {
                Some(k) => *c = k,
                None => free.push(i),
            }
        }
    }
    // 3. The rest seed new clusters at least `spacing` from every cluster
    //    and seed, in file order, then join the nearest one.
    let mut centre = mean;
    for &i in &free {
        let p = frame.positions[i];
        if cells.nearest(p, spacing, |c| centre[c as usize]).is_none() {
            let c = ids.len() as u32;
            ids.push(next_id);
            next_id += 1;
            centre.push(p);
            cells.insert(p, c);
            of_fine[i] = c;
        }
    }
    for &i in &free {
        if of_fine[i] == NONE {
            let p = frame.positions[i];
            // Within `spacing` of some centre by construction.
            of_fine[i] = cells
                .nearest(p, spacing, |c| centre[c as usize])
                .expect("every particle lies within the seed spacing of a centre");
        }
    }
    // 4. A small cluster (under half a full one) merges into the nearest
    //    cluster within JOIN whose members, with its own, make at most
    //    MERGED_MOST full ones: fragments left by tearing do not pile up.
    let clusters = ids.len();
    let full = effect_radius.powi(dimension.count() as i32);
    merge_small(frame, &mut of_fine, clusters, full, join, planar);
    // Clusters with members, in id order, as particles.
    let mut sum = vec![Vec3::ZERO; clusters];
    let mut velocity = vec![Vec3::ZERO; clusters];
    let mut members = vec![0u32; clusters];
    for (i, &c) in of_fine.iter().enumerate() {
        let c = c as usize;
        sum[c] += frame.positions[i];
        if let Some(v) = frame.velocities.get(i) {
            velocity[c] += *v;
        }
        members[c] += 1;
    }
    let mut order: Vec<usize> = (0..clusters).filter(|&c| members[c] > 0).collect();
    order.sort_unstable_by_key(|&c| ids[c]);
    let mut index = vec![NONE; clusters];
    for (k, &c) in order.iter().enumerate() {
        index[c] = k as u32;
    }
    for c in of_fine.iter_mut() {
        *c = index[*c as usize];
    }
    let positions: Vec<Vec3> = order.iter().map(|&c| sum[c] / members[c] as f32).collect();
    let velocities: Vec<Vec3> = order
        .iter()
        .map(|&c| velocity[c] / members[c] as f32)
        .collect();
    let particles = ParticleFrame::from_parts(
        frame.number,
        frame.time,
        order.iter().map(|&c| ids[c]).collect(),
        positions,
        velocities,
    );
    let history = match previous {
        Some((_, coarse)) => std::iter::once(coarse.particles.clone())
            .chain(coarse.history.iter().cloned())
            .take(HISTORY)
            .collect(),
        None => Vec::new(),
    };
    CoarseFrame {
        particles: Arc::new(particles),
        counts: order.iter().map(|&c| members[c]).collect(),
        of_fine,
        history,
        radius: rc,
        full_count: full,
        next_id,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block of `w × h` particles at spacing 2R, moved by `shift`, ids in
    /// row order.
    fn block(w: usize, h: usize, r: f32, shift: Vec3, time: f32) -> ParticleFrame {
        let mut positions = Vec::new();
        for y in 0..h {
            for x in 0..w {
                positions.push(Vec3::new(x as f32, y as f32, 0.0) * 2.0 * r + shift);
            }
        }
        let n = positions.len();
        ParticleFrame::from_parts(
            1,
            time,
            (0..n as i64).collect(),
            positions,
            vec![Vec3::X; n],
        )
    }

    fn coarse_of(
        frame: &ParticleFrame,
        previous: Option<(&ParticleFrame, &CoarseFrame)>,
    ) -> CoarseFrame {
        coarsen(CoarsenInput {
            frame,
            previous,
            radius: 0.01,
            effect_radius: 4.0,
            dimension: Dimension::Two,
        })
    }

    #[test]
    fn clusters_hold_every_particle_once_and_about_e_squared_each() {
        let f = block(64, 32, 0.01, Vec3::ZERO, 0.0);
        let c = coarse_of(&f, None);
        assert_eq!(c.counts.iter().sum::<u32>() as usize, f.len());
        assert_eq!(c.of_fine.len(), f.len());
        // Every member lies within the keep distance of its cluster's mean.
        for (i, &k) in c.of_fine.iter().enumerate() {
            let d = (f.positions[i] - c.particles.positions[k as usize]).length();
            assert!(d <= KEEP * c.radius, "particle {i} is {d} from its cluster");
        }
        // About one cluster per (2E R)²: 2048 particles, 16 a full cluster.
        let mean = f.len() as f32 / c.counts.len() as f32;
        assert!((10.0..24.0).contains(&mean), "{mean} members a cluster");
        // The volume is kept: the shares add up to the particles' volume.
        let shares: f32 = (0..c.counts.len()).map(|i| c.volume_share(i)).sum();
        assert!((shares * 16.0 - f.len() as f32).abs() < 1e-3);
    }

    #[test]
    fn a_moving_block_keeps_its_clusters() {
        let a = block(40, 20, 0.01, Vec3::ZERO, 0.0);
        let ca = coarse_of(&a, None);
        let b = block(40, 20, 0.01, Vec3::new(0.013, -0.004, 0.0), 0.02);
        let cb = coarse_of(&b, Some((&a, &ca)));
        assert_eq!(ca.particles.ids, cb.particles.ids);
        assert_eq!(ca.of_fine, cb.of_fine);
        for (p, q) in ca.particles.positions.iter().zip(&cb.particles.positions) {
            assert!((*q - *p - Vec3::new(0.013, -0.004, 0.0)).length() < 1e-5);
        }
        assert_eq!(cb.history.len(), 1);
        assert_eq!(cb.history[0].ids, ca.particles.ids);
    }

    #[test]
    fn a_droplet_torn_off_makes_a_new_cluster_and_the_rest_keep_theirs() {
        let a = block(40, 20, 0.01, Vec3::ZERO, 0.0);
        let ca = coarse_of(&a, None);
        // Particle 0 (a corner) flies 0.3 away.
        let mut positions = a.positions.clone();
        positions[0] += Vec3::new(-0.3, 0.3, 0.0);
        let b = ParticleFrame::from_parts(2, 0.02, a.ids.clone(), positions, a.velocities.clone());
        let cb = coarse_of(&b, Some((&a, &ca)));
        let own = cb.of_fine[0] as usize;
        assert_eq!(cb.counts[own], 1);
        assert!(!ca.particles.ids.contains(&cb.particles.ids[own]));
        // Every other particle is in the cluster it was in.
        for i in 1..a.len() {
            let before = ca.particles.ids[ca.of_fine[i] as usize];
            let after = cb.particles.ids[cb.of_fine[i] as usize];
            assert_eq!(before, after, "particle {i}");
        }
        assert_eq!(cb.counts.iter().sum::<u32>() as usize, b.len());
    }

    #[test]
    fn clusters_are_the_same_for_the_same_frames() {
        let a = block(30, 30, 0.01, Vec3::ZERO, 0.0);
        let x = coarse_of(&a, None);
        let y = coarse_of(&a, None);
        assert_eq!(x.of_fine, y.of_fine);
        assert_eq!(x.particles.positions, y.particles.positions);
    }
}
