//! The field primitive of every particle of a frame, from its state (DESIGN.md
//! §5): droplets with tails, concave and bubble rings, foam blobs and streak
//! sources, each kind in particle-id order.

use std::sync::{Arc, Mutex, OnceLock};

use glam::Vec3;
use rayon::prelude::*;

use super::blob::Blob;
use super::body::{BodyKernel, BodyPoint};
use super::closing::{ClosingShape, body_fillers};
use super::droplet::{HeadRadiusTable, SkeletonNode, contour_scale, skeleton, skeleton_nodes};
use super::ring::{Asymmetry, Ring, RingProfile, air_radii};
use super::streak::StreakSource;
use crate::params::{BubbleBlend, BubblePop, Params};
use crate::sequence::{Dimension, ParticleFrame};
use crate::spatial::grid::UniformGrid;
use crate::state::{ParticleState, VisualFrame};

/// Where the camera looks from, for the view-dependent crests of 3D scenes (Eq. 8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViewRay {
    /// An orthographic view along this direction.
    Direction(Vec3),
    /// A perspective view from this eye position.
    Eye(Vec3),
}

impl ViewRay {
    fn towards(&self, p: Vec3) -> Vec3 {
        match *self {
            ViewRay::Direction(d) => d.normalize_or_zero(),
            ViewRay::Eye(eye) => (p - eye).normalize_or_zero(),
        }
    }
}

/// A droplet: a range of skeleton nodes and its bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Droplet {
    pub id: i64,
    pub first_node: u32,
    pub node_count: u32,
    pub min: Vec3,
    pub max: Vec3,
}

/// A piece of a droplet's skeleton (a few consecutive segments, sharing its
/// end node with the next piece), indexed on its own so that a query near
/// the head of a long tail does not walk the whole tail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropletChunk {
    pub droplet: u32,
    pub first_node: u32,
    pub node_count: u32,
    pub min: Vec3,
    pub max: Vec3,
}

/// Segments per droplet chunk.
const CHUNK_SEGMENTS: usize = 6;

/// A 3D bubble is solid (a blob); a 2D bubble is a ring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BubbleShape {
    Ring(Ring),
    Solid(Blob),
}

impl BubbleShape {
    pub fn center(&self) -> Vec3 {
        match self {
            BubbleShape::Ring(r) => r.center,
            BubbleShape::Solid(b) => b.center,
        }
    }
    pub fn reach(&self) -> f32 {
        match self {
            BubbleShape::Ring(r) => r.reach(),
            BubbleShape::Solid(b) => b.reach(),
        }
    }
    #[inline]
    pub fn evaluate(&self, q: Vec3) -> (f32, Vec3) {
        match self {
            BubbleShape::Ring(r) => r.evaluate(q),
            BubbleShape::Solid(b) => b.evaluate(q),
        }
    }
}

/// Every primitive of one frame.
#[derive(Debug, Clone, Default)]
pub struct FrameShapes {
    pub droplets: Vec<Droplet>,
    pub nodes: Vec<SkeletonNode>,
    pub chunks: Vec<DropletChunk>,
    /// Droplets without a tail, as single discs (the common, fast case).
    pub discs: Vec<SkeletonNode>,
    pub droplet_phi_max: f32,
    /// Members of water bodies, drawn as one smooth surface, in id order.
    pub body: Vec<BodyPoint>,
    /// The body surface's kernel; `None` when body smoothing is off.
    pub body_kernel: Option<BodyKernel>,
    pub concave: Vec<(i64, Ring)>,
    pub bubbles: Vec<(i64, BubbleShape)>,
    pub bubble_blend: BubbleBlend,
    pub foam: Vec<(i64, Blob)>,
    pub streak: Vec<(i64, StreakSource)>,
}

impl FrameShapes {
    pub fn droplet_nodes(&self, d: &Droplet) -> &[SkeletonNode] {
        &self.nodes[d.first_node as usize..(d.first_node + d.node_count) as usize]
    }
    pub fn chunk_nodes(&self, c: &DropletChunk) -> &[SkeletonNode] {
        &self.nodes[c.first_node as usize..(c.first_node + c.node_count) as usize]
    }
    pub fn is_empty(&self) -> bool {
        self.droplets.is_empty()
            && self.body.is_empty()
            && self.concave.is_empty()
            && self.bubbles.is_empty()
            && self.foam.is_empty()
            && self.streak.is_empty()
    }
}

/// What building a frame's shapes needs.
pub struct ShapeInput<'a> {
    pub frame: &'a ParticleFrame,
    pub visual: &'a VisualFrame,
    /// Earlier frames, newest first (frame k−1, k−2, ...), at least
    /// `history_frames` of them where the sequence has them.
    pub history: &'a [Arc<ParticleFrame>],
    pub params: &'a Params,
    pub radius: f32,
    pub dimension: Dimension,
    /// 3D only: the camera, for Eq. 8. `None` means looking along −z.
    pub view: Option<ViewRay>,
}

/// The head-radius calibration for (m, dimension), computed once and kept.
pub fn head_radius_table(m: f32, dimension: Dimension) -> Arc<HeadRadiusTable> {
    static CACHE: OnceLock<Mutex<Vec<Arc<HeadRadiusTable>>>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    if let Some(t) = cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|t| t.m == m && t.dimension == dimension)
    {
        return t.clone();
    }
    let table = Arc::new(HeadRadiusTable::new(m, dimension));
    let mut cache = cache.lock().unwrap_or_else(|e| e.into_inner());
    if cache.len() >= 16 {
        cache.remove(0);
    }
    cache.push(table.clone());
    table
}

/// The unit vector perpendicular to unit `v` (in the plane of `v` and
/// `up`) on the side of `up`. When `v` is zero that is `up`; when `v` is
/// parallel to `up` there is no upper side, and the perpendicular turning
/// `v` anticlockwise in the xy plane is taken.
fn perpendicular_towards(v: Vec3, up: Vec3) -> Vec3 {
    let p = up - v * v.dot(up);
    if p.length_squared() > 1e-10 {
        return p.normalize();
    }
    if v == Vec3::ZERO {
        return up;
    }
    let turned = Vec3::new(-v.y, v.x, 0.0);
    if turned.length_squared() > 1e-10 {
        turned.normalize()
    } else {
        v.any_orthonormal_vector()
    }
}

/// The share of the maximum tail length a droplet keeps: the whole tail
/// when it is free, `body_tail` of it as a member of a water body (`body`
/// is its membership, [`crate::state::body`]). Membership is smoothed over
/// frames, so a droplet leaving a body grows its tail over a few frames
/// instead of popping; the area is kept either way (the head radius follows
/// the length).
pub fn body_tail_share(body_tail: f32, body: f32) -> f32 {
    // Half a member already counts as one: surface particles of a disordered
    // body hover around 0.7, and any tail of theirs would be hair.
    let t = (body / 0.5).clamp(0.0, 1.0);
    1.0 - (1.0 - body_tail) * t * t * (3.0 - 2.0 * t)
}

/// The membership from which a particle keeps droplet tails away: a
/// quarter (two or three neighbours in 2D). Loose clusters of a spray
/// sheet are drawn as one water component too, and tails running into
/// them were most of the hair left on SPlisHSPlasH's fountain2d
/// (fountain-2d: 0.121 px per px of outline without clearance, 0.105 with
/// members of at least one half, 0.077 with a quarter, 0.063 with every
/// particle — which would also take the tails of droplets flying in pairs).
const CLEARANCE_MEMBERSHIP: f32 = 0.25;

/// The particles of a frame's water bodies (membership at least
/// [`CLEARANCE_MEMBERSHIP`]), for keeping droplet tails
/// [`tail_clearance`](Params::tail_clearance) away from them.
struct BodyClearance {
    grid: UniformGrid,
    /// Member positions and particle indices, by the grid's index.
    members: Vec<(Vec3, usize)>,
    distance: f32,
}

impl BodyClearance {
    /// `None` when tails, the body surface or the clearance are off, or
    /// the frame has no body.
    fn new(
        frame: &ParticleFrame,
        visual: &VisualFrame,
        p: &Params,
        r_d: f32,
        bodies: bool,
        dimension: Dimension,
    ) -> Option<Self> {
        let distance = p.tail_clearance * r_d;
        if !(p.droplet_tails && bodies && distance > 0.0) {
            return None;
        }
        let members: Vec<(Vec3, usize)> = (0..frame.len())
            .filter(|&i| {
                visual
                    .body
                    .get(i)
                    .is_some_and(|&g| g >= CLEARANCE_MEMBERSHIP)
            })
            .map(|i| (frame.positions[i], i))
            .collect();
        if members.is_empty() {
            return None;
        }
        let positions: Vec<Vec3> = members.iter().map(|m| m.0).collect();
        Some(Self {
            grid: UniformGrid::for_radius(&positions, distance, dimension),
            members,
            distance,
        })
    }

    /// Whether a member other than particle `own` lies within the clearance of `q`.
    fn near(&self, q: Vec3, own: usize) -> bool {
        let d2 = self.distance * self.distance;
        let mut near = false;
        self.grid.for_each_candidate(q, |j| {
            let (x, i) = self.members[j as usize];
            near |= i != own && (x - q).length_squared() < d2;
        });
        near
    }

    /// Cuts `trail` (head first) of particle `own` where it runs into a
    /// body: between the last point clear of every body and the first one
    /// within the clearance (found by bisection, so the tail grows smoothly
    /// as the droplet flies off), or at the head when the head and the next
    /// point are both near (a droplet moving along or out of a body has no
    /// tail). A droplet falling onto a body keeps its tail: the trail leads
    /// away from the body.
    fn clip(&self, trail: &mut Vec<Vec3>, own: usize) {
        let Some(k) = (1..trail.len()).find(|&k| self.near(trail[k], own)) else {
            return;
        };
        if k == 1 && self.near(trail[0], own) {
            trail.truncate(1);
            return;
        }
        let (mut clear, mut near) = (trail[k - 1], trail[k]);
        for _ in 0..8 {
            let mid = 0.5 * (clear + near);
            if self.near(mid, own) {
                near = mid;
            } else {
                clear = mid;
            }
        }
        trail[k] = clear;
        trail.truncate(k + 1);
    }
}

/// The body surface's kernel for these parameters (`None`: off). The
/// kernel radius is `body_smoothing` R (at least 1.5 R). The surface radius
/// around the members' mean is over R, because the mean of a point near
/// the surface lies inside the outer row, the deeper the wider the kernel:
/// 1.2 R for a 3 R kernel, 1.28 R for 4 R, then 0.23 R more per R of
/// kernel up to 2.2 R (1.97 R at the 3D default of 7 R), so that a resting
/// block keeps the area (volume) of its summed discs (spheres): a 30 × 12
/// lattice within 1%, a 14 × 10 × 8 one within 4% up to 6 R and a
/// 24 × 20 × 16 one within 2% at 7 R and 8 R (its edges and corners round off more with a wider
/// kernel; a large face lies 0.2 R outside its summed spheres' at 4 R and
/// at 6 R).
///
/// In 3D the kernel bridges a sheet's slits by `sheet_bridge` (in R ×
/// body size); a 2D frame has no sheets.
pub fn body_kernel(p: &Params, radius: f32, dimension: Dimension) -> Option<BodyKernel> {
    (p.body_smoothing > 0.0).then(|| {
        // Sized by the body size, not the droplets': the kernel fills the
        // space between the particles of a body, whatever size its
        // droplets are drawn at.
        let r = radius * p.body_size;
        let support = p.body_smoothing.max(1.5);
        let surface = if support <= 4.0 {
            1.2 + 0.08 * (support - 3.0)
        } else {
            1.28 + 0.23 * (support - 4.0)
        };
        BodyKernel {
            support: r * support,
            radius: r * surface.clamp(1.0, 2.2),
            sheet_bridge: match dimension {
                Dimension::Two => 0.0,
                Dimension::Three => r * p.sheet_bridge,
            },
        }
    })
}

/// Builds the primitives of a frame (DESIGN.md §5, and its "Bodies and
/// droplets" rules), in phases: the particles in id order, the droplets'
/// skeletons (in parallel, the costly part), the primitive of every
/// particle by its state, then the fillers that close the water bodies.
pub fn build_shapes(input: ShapeInput) -> FrameShapes {
    build_shapes_with(input, None)
}

/// [`build_shapes`] of coarse visual particles ([`crate::coarse`]):
/// `input`'s frame, visual state, history and radius are theirs, and
/// `volume_share` gives each one's members over E^d, so that a droplet is
/// drawn with its members' area (volume).
pub fn build_shapes_with(input: ShapeInput, volume_share: Option<&[f32]>) -> FrameShapes {
    let builder = ShapeBuilder::new(input, volume_share);
    let frame = builder.frame;
    let mut order: Vec<usize> = (0..frame.len()).collect();
    order.sort_unstable_by_key(|&i| frame.ids[i]);
    let droplet_nodes = builder.droplet_skeletons(&order);
    let mut shapes = FrameShapes {
        body_kernel: builder.body_kernel,
        droplet_phi_max: builder.p.droplet_phi_max,
        bubble_blend: builder.p.bubble_blend,
        ..Default::default()
    };
    for (rank, &i) in order.iter().enumerate() {
        builder.push_particle(&mut shapes, i, &droplet_nodes[rank]);
    }
    builder.push_pops(&mut shapes);
    builder.close_bodies(&mut shapes);
    shapes
}

/// What building a frame's shapes shares between its phases: the input,
/// and the settings derived from it once.
struct ShapeBuilder<'a> {
    frame: &'a ParticleFrame,
    visual: &'a VisualFrame,
    history: &'a [Arc<ParticleFrame>],
    p: &'a Params,
    /// The particle radius R.
    r: f32,
    dimension: Dimension,
    view: Option<ViewRay>,
    /// Against gravity (+y without gravity).
    up: Vec3,
    body_kernel: Option<BodyKernel>,
    /// The droplets' contour scale k (DESIGN.md §5, droplet).
    droplet_k: f32,
    /// The droplets' radius, R × droplet size.
    r_d: f32,
    table: Arc<HeadRadiusTable>,
    /// Earlier frames a trail walks back through.
    history_len: usize,
    clearance: Option<BodyClearance>,
    /// Coarse visual particles' shares of a full cluster's volume.
    volume_share: Option<&'a [f32]>,
}

impl<'a> ShapeBuilder<'a> {
    fn new(input: ShapeInput<'a>, volume_share: Option<&'a [f32]>) -> Self {
        let ShapeInput {
            frame,
            visual,
            history,
            params: p,
            radius: r,
            dimension,
            view,
        } = input;
        let up = {
            let g = Vec3::from_array(p.gravity);
            if g.length_squared() > 0.0 {
                -g.normalize()
            } else {
                Vec3::Y
            }
        };
        let body_kernel = body_kernel(p, r, dimension);
        let r_d = r * p.droplet_size;
        let clearance = BodyClearance::new(frame, visual, p, r_d, body_kernel.is_some(), dimension);
        Self {
            frame,
            visual,
            history,
            p,
            r,
            dimension,
            view,
            up,
            body_kernel,
            droplet_k: contour_scale(p.droplet_phi_max),
            r_d,
            table: head_radius_table(p.tail_mid_tangent, dimension),
            history_len: (p.history_frames as usize).min(history.len()),
            clearance,
            volume_share,
        }
    }

    /// Particle `i`'s membership of a water body.
    fn membership(&self, i: usize) -> f32 {
        self.visual.body.get(i).copied().unwrap_or(0.0)
    }

    /// Whether particle `i` draws a droplet: members of a body draw no
    /// droplet of their own, the body surface is theirs, and a joining
    /// droplet shrunk under [`MIN_DROPLET_SHARE`] none either.
    fn draws_droplet(&self, i: usize) -> bool {
        self.visual.state[i] == ParticleState::Droplet && self.joining_share(i) > MIN_DROPLET_SHARE
    }

    /// The share of its radius particle `i`'s droplet keeps while it is
    /// partly a body member ([`Params::joining_droplet_shrink`]): 1 for a
    /// free droplet, 0 for a member (whose body surface draws it).
    fn joining_share(&self, i: usize) -> f32 {
        if self.body_kernel.is_none() {
            return 1.0;
        }
        let g = self.membership(i);
        if g >= 1.0 {
            0.0
        } else {
            (1.0 - g).powf(self.p.joining_droplet_shrink)
        }
    }

    /// Phase 2: the skeleton nodes of every droplet, in `order`, in
    /// parallel (empty for particles that draw none).
    fn droplet_skeletons(&self, order: &[usize]) -> Vec<Vec<SkeletonNode>> {
        order
            .par_iter()
            .map(|&i| {
                if !self.draws_droplet(i) {
                    return Vec::new();
                }
                self.droplet_skeleton(i)
            })
            .collect()
    }

    /// The skeleton nodes of particle `i`'s droplet (DESIGN.md §5,
    /// droplet): its trail back through the history, cut where it runs
    /// into a body, its joints within the tail length it keeps, and the
    /// head radius that keeps its area.
    fn droplet_skeleton(&self, i: usize) -> Vec<SkeletonNode> {
        let (frame, p, r) = (self.frame, self.p, self.r);
        // A coarse droplet has the area (volume) of its members.
        let r_d = match self.volume_share {
            Some(share) => self.r_d * share[i].powf(1.0 / self.dimension.count() as f32),
            None => self.r_d,
        };
        let r_d = r_d * self.joining_share(i);
        let (id, x, v) = (frame.ids[i], frame.positions[i], frame.velocities[i]);
        let mut trail = Vec::with_capacity(self.history_len + 1);
        trail.push(x);
        if p.droplet_tails {
            // Walk back by id; a jump no motion explains (an emitter
            // reusing ids) ends the trail.
            let (mut last, mut last_time, mut last_speed) = (x, frame.time, v.length());
            for f in &self.history[..self.history_len] {
                let Some(j) = f.index_of(id) else { break };
                let q = f.positions[j];
                let speed = f.velocities.get(j).map_or(last_speed, |w| w.length());
                let dt = (last_time - f.time).abs();
                if (q - last).length() > 3.0 * last_speed.max(speed) * dt + 2.0 * r {
                    break;
                }
                trail.push(q);
                (last, last_time, last_speed) = (q, f.time, speed);
            }
        }
        if let Some(clearance) = &self.clearance {
            clearance.clip(&mut trail, i);
        }
        let max_length = p.max_tail_length * r_d * body_tail_share(p.body_tail, self.membership(i));
        let joints = skeleton(&trail, p.joint_spacing * r_d, max_length);
        let length: f32 = joints.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        let head = r_d * self.table.head_radius(length / r_d);
        let mut nodes = Vec::with_capacity(if joints.len() > 1 { 16 } else { 1 });
        skeleton_nodes(
            &joints,
            head,
            p.tail_mid_tangent,
            self.droplet_k,
            &mut nodes,
        );
        nodes
    }

    /// Phase 3: particle `i`'s primitive by its state (DESIGN.md §5),
    /// with its streak source where its state makes one; `nodes` is its
    /// droplet's skeleton.
    fn push_particle(&self, shapes: &mut FrameShapes, i: usize, nodes: &[SkeletonNode]) {
        let (p, r) = (self.p, self.r);
        let id = self.frame.ids[i];
        let x = self.frame.positions[i];
        let v = self.frame.velocities[i];
        let air = self.visual.air[i];
        match self.visual.state[i] {
            ParticleState::Droplet => {
                let g = self.membership(i);
                if shapes.body_kernel.is_some() && g > 0.0 {
                    shapes.body.push(BodyPoint {
                        center: x,
                        weight: g.min(1.0),
                    });
                }
                if self.draws_droplet(i) {
                    push_droplet(shapes, id, nodes);
                }
            }
            ParticleState::Concave => {
                shapes.concave.push((id, self.concave_ring(x, v, air)));
                if p.streak_from_concave {
                    push_streak(shapes, p, r, id, x, v, air);
                }
            }
            ParticleState::Bubble => {
                // Its particle is water of the body around the air: a
                // bubble drawn away from it (state::bubbles) leaves no
                // pinhole there.
                let g = self.membership(i);
                if shapes.body_kernel.is_some() && g > 0.0 {
                    shapes.body.push(BodyPoint {
                        center: x,
                        weight: g.min(1.0),
                    });
                }
                // Drawn where it has travelled to (state::bubbles).
                let c = x + self.visual.bubble_offset(i);
                shapes.bubbles.push((id, self.bubble(c, v, air)));
                if p.streak_from_bubbles {
                    push_streak(shapes, p, r, id, c, v, air);
                }
            }
            ParticleState::Foam => {
                let blob = self.foam_blob(i, x, air);
                shapes.foam.push((id, blob));
                if p.streak_from_foam {
                    push_streak(shapes, p, r, id, blob.center, v, air);
                }
            }
        }
    }

    /// A concave particle's ring (DESIGN.md §5, concave: Eq. 5–8), its
    /// asymmetry seen from the camera in 3D.
    fn concave_ring(&self, x: Vec3, v: Vec3, air: f32) -> Ring {
        let (p, dimension, view) = (self.p, self.dimension, self.view);
        let (r_e, r_o) = air_radii(self.r * p.concave_size, air, dimension);
        let asymmetry = p.concave_asymmetry.then(|| {
            let along = match (dimension, view) {
                (Dimension::Three, Some(view)) => {
                    // Eq. 8: the velocity projected on the image plane.
                    let r_dir = view.towards(x);
                    let v_perp = v.cross(r_dir);
                    r_dir.cross(v_perp).normalize_or_zero()
                }
                _ => v.normalize_or_zero(),
            };
            let plane_up = match (dimension, view) {
                // The upward perpendicular within the image plane.
                (Dimension::Three, Some(view)) => {
                    let r_dir = view.towards(x);
                    perpendicular_towards(r_dir, self.up)
                }
                _ => self.up,
            };
            Asymmetry {
                along,
                up: perpendicular_towards(along, plane_up),
                offset: p.psi_offset,
            }
        });
        Ring {
            center: x,
            profile: RingProfile {
                r_e,
                r_o,
                phi_min: p.concave_phi_min,
            },
            phi_max: p.concave_phi_max,
            asymmetry,
        }
    }

    /// A bubble (DESIGN.md §5, bubble: Eq. 9): a ring in 2D, a solid blob
    /// stretched along fast motion in 3D (Eq. 11).
    fn bubble(&self, x: Vec3, v: Vec3, air: f32) -> BubbleShape {
        let p = self.p;
        let (r_e, r_o) = air_radii(self.r * p.bubble_size, air, self.dimension);
        let (r_e, r_o) = (
            r_e * (1.0 - 0.25 * p.bubble_gamma),
            r_o * (1.0 + 0.25 * p.bubble_gamma),
        );
        match self.dimension {
            Dimension::Two => BubbleShape::Ring(Ring {
                center: x,
                profile: RingProfile {
                    r_e: r_e.max(0.0),
                    r_o: r_o.max(1e-6),
                    phi_min: p.concave_phi_min,
                },
                phi_max: p.bubble_phi_max,
                asymmetry: None,
            }),
            Dimension::Three => {
                // Eq. 11: solid, stretched along fast motion.
                let speed = v.length();
                let excess = (speed - p.bubble_v_star).clamp(0.0, 2.0);
                let stretch = if p.bubble_elongation {
                    1.0 + 0.5 * excess
                } else {
                    1.0
                };
                BubbleShape::Solid(Blob {
                    center: x,
                    radius: r_o.max(1e-6),
                    k: contour_scale(p.bubble_phi_max),
                    phi_max: p.bubble_phi_max,
                    axis: v.normalize_or_zero(),
                    stretch,
                })
            }
        }
    }

    /// Phase 3b: the pops of the bubbles that reached the surface in the
    /// last `pop_duration` seconds (state::bubbles::Pop), by `bubble_pop`:
    /// a ring — in 2D the bubble's own ring, widening by `pop_growth` and
    /// thinning out as its φ_max falls to ½; in 3D a crown of six small
    /// foam drops that fly out and up and shrink away — and a puff of foam
    /// of the bubble's size that shrinks away.
    fn push_pops(&self, shapes: &mut FrameShapes) {
        let (p, r) = (self.p, self.r);
        if p.bubble_pop == BubblePop::None {
            return;
        }
        let foam_k = contour_scale(p.foam_phi_max);
        for pop in &self.visual.pops {
            if pop.age >= p.pop_duration {
                continue;
            }
            let Some(i) = self.frame.index_of(pop.particle) else {
                continue;
            };
            let x = self.frame.positions[i];
            let t = (pop.age / p.pop_duration).clamp(0.0, 1.0);
            // Fast at first, then slower.
            let ease = 1.0 - (1.0 - t) * (1.0 - t);
            let grow = 1.0 + (p.pop_growth - 1.0) * ease;
            let (r_e, r_o) = air_radii(r * p.bubble_size, pop.air, self.dimension);
            let surface = x + self.up * (p.foam_raise * r);
            let blob = |center: Vec3, radius: f32| Blob {
                center,
                radius: radius.max(1e-6),
                k: foam_k,
                phi_max: p.foam_phi_max,
                axis: Vec3::ZERO,
                stretch: 1.0,
            };
            if p.bubble_pop.ring() {
                match self.dimension {
                    Dimension::Two => shapes.bubbles.push((
                        pop.particle,
                        BubbleShape::Ring(Ring {
                            center: x + pop.offset,
                            profile: RingProfile {
                                r_e: (r_e * grow * (1.0 - 0.25 * p.bubble_gamma)).max(0.0),
                                r_o: (r_o * grow * (1.0 + 0.25 * p.bubble_gamma)).max(1e-6),
                                phi_min: p.concave_phi_min,
                            },
                            phi_max: p.bubble_phi_max + (0.5 - p.bubble_phi_max) * t,
                            asymmetry: None,
                        }),
                    )),
                    Dimension::Three => {
                        let (a, b) = self.up.any_orthonormal_pair();
                        // Out past the foam it leaves (about 1.5 r_o).
                        let reach = 1.5 * r_o * grow;
                        let rise = 4.0 * r_o * t * (1.0 - t);
                        for k in 0..6 {
                            let angle = std::f32::consts::TAU * k as f32 / 6.0;
                            let out = a * angle.cos() + b * angle.sin();
                            shapes.foam.push((
                                pop.particle,
                                blob(
                                    surface + out * reach + self.up * rise,
                                    0.4 * r_o * (1.0 - t),
                                ),
                            ));
                        }
                    }
                }
            }
            if p.bubble_pop.foam() {
                shapes
                    .foam
                    .push((pop.particle, blob(surface, r_o * (1.0 - t).sqrt())));
            }
        }
    }

    /// Particle `i`'s foam blob (DESIGN.md §5, foam): its size from its
    /// clamped density and air, capped, raised against gravity.
    fn foam_blob(&self, i: usize, x: Vec3, air: f32) -> Blob {
        let (p, r) = (self.p, self.r);
        let mu = self.visual.mu[i].clamp(p.foam_mu_min, p.foam_mu_max);
        // Foam size applies before the cap: foam_max_radius bounds the blob.
        let radius = ((1.0 / mu).powi(2) * (1.0 + p.foam_alpha * air) * p.foam_size)
            .min(p.foam_max_radius)
            * r;
        Blob {
            center: x + self.up * (p.foam_raise * r),
            radius,
            k: contour_scale(p.foam_phi_max),
            phi_max: p.foam_phi_max,
            axis: Vec3::ZERO,
            stretch: 1.0,
        }
    }

    /// Phase 4: the fillers that close the water bodies' holes and slits
    /// (DESIGN.md §5, "Bodies and droplets"), when the body surface and
    /// its closing are on.
    fn close_bodies(&self, shapes: &mut FrameShapes) {
        let p = self.p;
        if shapes.body_kernel.is_some() && p.body_closing > 0.0 {
            let r_body = self.r * p.body_size;
            let closed = closed_particles(self.frame, self.visual);
            shapes.body.extend(body_fillers(
                &closed,
                ClosingShape {
                    radius: r_body,
                    closing: p.body_closing * r_body,
                    min_pocket: p.body_min_pocket * r_body,
                    dimension: self.dimension,
                },
            ));
        }
    }
}

/// A droplet of skeleton `nodes` into the shapes: a disc when it has no
/// tail, its tail indexed in chunks that share their end nodes, and the
/// droplet with its bounds.
fn push_droplet(shapes: &mut FrameShapes, id: i64, nodes: &[SkeletonNode]) {
    let first = shapes.nodes.len() as u32;
    shapes.nodes.extend_from_slice(nodes);
    let count = shapes.nodes.len() as u32 - first;
    let droplet = shapes.droplets.len() as u32;
    let bounds = |nodes: &[SkeletonNode]| {
        nodes.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), n| {
                (
                    lo.min(n.center - Vec3::splat(n.reach)),
                    hi.max(n.center + Vec3::splat(n.reach)),
                )
            },
        )
    };
    let mut start = first as usize;
    let end = (first + count) as usize;
    if count == 1 {
        shapes.discs.push(shapes.nodes[start]);
    }
    // A tail is indexed in chunks that share their end nodes.
    while start + 1 < end {
        let stop = (start + CHUNK_SEGMENTS + 1).min(end);
        let (lo, hi) = bounds(&shapes.nodes[start..stop]);
        shapes.chunks.push(DropletChunk {
            droplet,
            first_node: start as u32,
            node_count: (stop - start) as u32,
            min: lo,
            max: hi,
        });
        start = stop - 1;
    }
    let (lo, hi) = bounds(&shapes.nodes[first as usize..end]);
    shapes.droplets.push(Droplet {
        id,
        first_node: first,
        node_count: count,
        min: lo,
        max: hi,
    });
}

/// The smallest share of its radius a joining droplet is drawn with
/// ([`Params::joining_droplet_shrink`]): below it the droplet would be a
/// speck a pixel or two wide (R is 2.5–3.5 pixels in the look matrix's
/// views), dust on the outline rather than a droplet. A droplet leaving a
/// body appears at this size and grows. On ../shared's fountain2d
/// (splash-2d) 0.05 left a notch of 0.042, 0.4 leaves 0.039.
const MIN_DROPLET_SHARE: f32 = 0.4;

/// The membership from which a droplet's disc belongs to the body that
/// [`body_fillers`] closes: a droplet flying beside a body counts as half a
/// member ([`crate::state::body::with_neighbours`]) and is closed into it
/// (else the sliver of background between them is a hole or a slit); a
/// droplet flying free has less.
const CLOSING_MEMBERSHIP: f32 = 0.45;

/// The particles whose discs make up the water bodies to close: members
/// of a body and every particle in a state of the water (crest, bubble,
/// foam), so that the closing fills only the gaps between them. Free
/// droplets are not closed: they stay separate droplets.
fn closed_particles(frame: &ParticleFrame, visual: &VisualFrame) -> Vec<Vec3> {
    (0..frame.len())
        .filter(|&i| match visual.state[i] {
            ParticleState::Droplet => visual.body.get(i).is_some_and(|&g| g >= CLOSING_MEMBERSHIP),
            _ => true,
        })
        .map(|i| frame.positions[i])
        .collect()
}

fn push_streak(
    shapes: &mut FrameShapes,
    p: &Params,
    r: f32,
    id: i64,
    center: Vec3,
    v: Vec3,
    air: f32,
) {
    if air <= 0.0 {
        return;
    }
    shapes.streak.push((
        id,
        StreakSource {
            center,
            air,
            inv_radius: 1.0 / (p.streak_radius * r),
            axis: v.normalize_or_zero(),
            stretch: 1.0 + p.streak_stretch * v.length(),
        },
    ));
}
