//! The one parameter table. Every parameter of the stylization is defined
//! here once — key, group, label, unit, range, default and description —
//! and the command line, presets and the editor's controls all read it.

use super::error::ParamError;
use super::keys::Keys;
use super::value::{Choice, ParamGroup, ParamKind, ParamSpec, ParamValue, Rgba};
use crate::sequence::Dimension;

/// How the fields of bubble particles are combined (paper Eq. 13–14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BubbleBlend {
    /// O(): add where the fields' gradients oppose, else max (smooth clusters).
    #[default]
    Opposing,
    /// max(): sharp union.
    Max,
}

impl Choice for BubbleBlend {
    const OPTIONS: &'static [&'static str] = &["opposing", "max"];
    fn index(self) -> usize {
        self as usize
    }
    fn from_index(index: usize) -> Option<Self> {
        [BubbleBlend::Opposing, BubbleBlend::Max]
            .get(index)
            .copied()
    }
}

/// What a bubble leaves where it reaches the surface (DESIGN.md §4, drawn
/// bubbles): its pop, drawn for `pop_duration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BubblePop {
    /// 2D: its ring widens and thins out; 3D: a crown of small foam drops
    /// flies out and up.
    #[default]
    Ring,
    /// A puff of foam that shrinks away.
    Foam,
    /// Both.
    Both,
    /// Nothing: it ends in one frame (the paper's).
    None,
}

impl BubblePop {
    pub fn ring(self) -> bool {
        matches!(self, BubblePop::Ring | BubblePop::Both)
    }
    pub fn foam(self) -> bool {
        matches!(self, BubblePop::Foam | BubblePop::Both)
    }
}

impl Choice for BubblePop {
    const OPTIONS: &'static [&'static str] = &["ring", "foam", "both", "none"];
    fn index(self) -> usize {
        self as usize
    }
    fn from_index(index: usize) -> Option<Self> {
        [
            BubblePop::Ring,
            BubblePop::Foam,
            BubblePop::Both,
            BubblePop::None,
        ]
        .get(index)
        .copied()
    }
}

/// Whether the streak is drawn under or over the other layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StreakPlacement {
    #[default]
    Over,
    Under,
}

impl Choice for StreakPlacement {
    const OPTIONS: &'static [&'static str] = &["over", "under"];
    fn index(self) -> usize {
        self as usize
    }
    fn from_index(index: usize) -> Option<Self> {
        [StreakPlacement::Over, StreakPlacement::Under]
            .get(index)
            .copied()
    }
}

macro_rules! define_params {
    ($( $(#[doc = $doc:literal])+ $key:ident : $kind:ident $(<$choice:ty>)? {
        group: $group:ident, label: $label:literal, unit: $unit:literal $(, $name:ident : $value:expr)* $(,)?
    } )*) => {
        /// Every parameter of the stylization (flat); [`PARAMS`] describes them.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Params {
            $( $(#[doc = $doc])+ pub $key: define_params!(@ty $kind $(<$choice>)?), )*
            /// Values keyed at frames (params::keys): a keyed parameter's
            /// value at a frame is its track's there, not the field above.
            pub keys: Keys,
        }

        /// The parameter table, in display order.
        pub const PARAMS: &[ParamSpec] = &[
            $( ParamSpec {
                key: stringify!($key),
                label: $label,
                group: ParamGroup::$group,
                unit: $unit,
                description: concat!($($doc),+),
                kind: define_params!(@kind $kind $(<$choice>)? { $($name: $value),* }),
            }, )*
        ];

        impl Params {
            fn blank() -> Self {
                Self { $( $key: Default::default(), )* keys: Keys::default() }
            }
            /// The value of a parameter by key.
            pub fn get(&self, key: &str) -> Option<ParamValue> {
                match key {
                    $( stringify!($key) => Some(define_params!(@get $kind self.$key)), )*
                    _ => None,
                }
            }
            fn set_unchecked(&mut self, key: &str, value: ParamValue) -> bool {
                match key {
                    $( stringify!($key) => define_params!(@set $kind $(<$choice>)? self.$key, value), )*
                    _ => false,
                }
            }
        }
    };

    (@ty float) => { f32 };
    (@ty int) => { u32 };
    (@ty toggle) => { bool };
    (@ty color) => { Rgba };
    (@ty vec3) => { [f32; 3] };
    (@ty choice<$t:ty>) => { $t };

    (@kind float { min: $min:expr, max: $max:expr, default: $d:expr }) => {
        ParamKind::Float { min: $min, max: $max, default_2d: $d, default_3d: $d, logarithmic: false }
    };
    (@kind float { min: $min:expr, max: $max:expr, default: $d:expr, default_3d: $d3:expr }) => {
        ParamKind::Float { min: $min, max: $max, default_2d: $d, default_3d: $d3, logarithmic: false }
    };
    (@kind float { min: $min:expr, max: $max:expr, default: $d:expr, log: $log:expr }) => {
        ParamKind::Float { min: $min, max: $max, default_2d: $d, default_3d: $d, logarithmic: $log }
    };
    (@kind int { min: $min:expr, max: $max:expr, default: $d:expr }) => {
        ParamKind::Int { min: $min, max: $max, default_2d: $d, default_3d: $d }
    };
    (@kind int { min: $min:expr, max: $max:expr, default: $d:expr, default_3d: $d3:expr }) => {
        ParamKind::Int { min: $min, max: $max, default_2d: $d, default_3d: $d3 }
    };
    (@kind toggle { default: $d:expr }) => { ParamKind::Bool { default: $d } };
    (@kind color { default: $d:expr }) => { ParamKind::Color { default: $d } };
    (@kind vec3 { min: $min:expr, max: $max:expr, default: $d:expr }) => { ParamKind::Vec3 { min: $min, max: $max, default: $d } };
    (@kind choice<$t:ty> { default: $d:expr }) => {
        ParamKind::Choice { options: <$t as Choice>::OPTIONS, default: $d as usize }
    };

    (@get float $e:expr) => { ParamValue::Float($e) };
    (@get int $e:expr) => { ParamValue::Int($e as i64) };
    (@get toggle $e:expr) => { ParamValue::Bool($e) };
    (@get color $e:expr) => { ParamValue::Color($e) };
    (@get vec3 $e:expr) => { ParamValue::Vec3($e) };
    (@get choice $e:expr) => { ParamValue::Choice(Choice::index($e)) };

    (@set float $place:expr, $v:expr) => { match $v { ParamValue::Float(x) => { $place = x; true } _ => false } };
    (@set int $place:expr, $v:expr) => { match $v { ParamValue::Int(x) if x >= 0 => { $place = x as u32; true } _ => false } };
    (@set toggle $place:expr, $v:expr) => { match $v { ParamValue::Bool(x) => { $place = x; true } _ => false } };
    (@set color $place:expr, $v:expr) => { match $v { ParamValue::Color(x) => { $place = x; true } _ => false } };
    (@set vec3 $place:expr, $v:expr) => { match $v { ParamValue::Vec3(x) => { $place = x; true } _ => false } };
    (@set choice<$t:ty> $place:expr, $v:expr) => {
        match $v { ParamValue::Choice(i) => match <$t as Choice>::from_index(i) { Some(x) => { $place = x; true } None => false }, _ => false }
    };
}

define_params! {
    // ---------------------------------------------------------------- state
    /// Scale of the effects E (the paper's §6.7): the visual state and the shapes are of coarse visual particles of radius E·R, each a cluster of about E^d simulation particles followed by id from frame to frame (a cluster keeps its members while they stay within 1.6 E·R of its mean; torn-off ones join or seed others), with their volume kept: droplets, crests, bubbles, foam and the body are made as a simulation E times coarser would make them. 1: every simulation particle is a visual particle. State files keep the coarse particles, so farm chunks render them as one whole run does.
    effect_radius: float { group: State, label: "effect radius E", unit: "R", min: 1.0, max: 8.0, default: 1.0 }
    /// Follow droplets that reach a wave crest into the concave state (carved crests).
    concave_enabled: toggle { group: State, label: "concave crests", unit: "", default: true }
    /// Let concave particles that enter dense water become bubbles (off: they release their air).
    bubbles_enabled: toggle { group: State, label: "bubbles", unit: "", default: true }
    /// Let bubbles that reach the surface become foam (off: they burst).
    foam_enabled: toggle { group: State, label: "foam", unit: "", default: true }
    /// Curvature threshold κ* above which a moving surface droplet becomes concave.
    kappa_star: float { group: State, label: "crest curvature κ*", unit: "", min: 0.0, max: 20.0, default: 1.5, default_3d: 3.0 }
    /// The particle radius R_ref the resolution-dependent state settings are given for; they are scaled to the simulation's radius R so that a scene looks the same at every resolution. κ* — the curvature κ of a surface with curvature radius ρ grows as (R/ρ)², so κ (R_ref/R)² is compared with κ* (a fixed κ* found 6.5× fewer crests on fountain-2d at 20K than at 3K particles), and κ* means one curvature radius in metres. Air emitters — a bubble carries the air of one particle, so they emit (R_ref/R)² (2D) or (R_ref/R)³ (3D) times their rate, the same air volume per second. 0: unscaled (the paper's).
    reference_radius: float { group: State, label: "reference particle radius", unit: "m", min: 0.0, max: 1.0, default: 0.0125, default_3d: 0.025 }
    /// A crest must move at least this fast (resting corners are not crests).
    crest_min_speed: float { group: State, label: "min crest speed", unit: "m/s", min: 0.0, max: 20.0, default: 0.5 }
    /// A crest moves out of its own body, not with it (DESIGN.md §3): a droplet becomes concave only where its velocity relative to the local mean velocity, v − v̄, points outward ((v − v̄)·n̂ > 0) and is faster than this. Without it the leading face of any blob moving along its normal (a falling block) reads as a crest. Measured on drop2d7k (splash-2d): 0.05 leaves 29–31 concave particles on the falling block before impact, 0.2 none; on dambreak2d16k (wave-2d) 0.2 keeps 6–10 on the breaking wave (frames 41–51), 0.3 only 2–5.
    crest_relative_speed: float { group: State, label: "crest relative speed", unit: "m/s", min: 0.0, max: 5.0, default: 0.2 }
    /// A crest is at the free surface, where a particle misses neighbours and its SPH density ratio μ = ρ/ρ0 is low; at or above this μ the particle is in compressed water and its long colour-field normal comes from a gap inside it (the shear band of a collapsing dam, an air pocket), not from the outer surface. Measured: 1.0 leaves 56 concave particles instead of 134 in the column of dambreak2d16k as it starts to collapse (frames 2–9) and keeps the breaking wave's crests on dambreak2d (5.4 per frame, frames 31–61); 0.95 also removes those drawn inside the water under dambreak2d's breaking wave (17 at the start), but it is not resolution independent: fountain-2d at 3000 particles then keeps 2–4× less foam and air per unit of water than at 20000.
    crest_max_density: float { group: State, label: "crest max density μ", unit: "ρ0", min: 0.0, max: 2.0, default: 1.0 }
    /// Concave → bubble when the velocity difference to the neighbours falls below this (homogeneous flow).
    vdiff_threshold: float { group: State, label: "v_diff threshold", unit: "m/s", min: 0.0, max: 50.0, default: 0.3, default_3d: 1.0 }
    /// Concave → bubble only where the relative density μ = ρ/ρ0 exceeds this.
    density_threshold: float { group: State, label: "density threshold μ", unit: "ρ0", min: 0.0, max: 2.0, default: 0.9 }
    /// A concave, bubble or foam particle with fewer neighbours than this is spray: it releases its air and becomes a droplet (concave after its minimum lifetime; bubble and foam at once, since out of the water no air survives).
    spray_neighbours: int { group: State, label: "spray neighbours", unit: "", min: 0, max: 100, default: 3, default_3d: 6 }
    /// t_sub: a concave particle that has not been a surface particle for this long was carried under the water; after its minimum lifetime it becomes a bubble (or, with bubbles off, a droplet releasing its air) whatever its v_diff.
    concave_submerged_time: float { group: State, label: "concave under water t_sub", unit: "s", min: 0.0, max: 10.0, default: 0.25 }
    /// Air absorption rate k_abs of concave particles.
    air_absorption: float { group: State, label: "air absorption k_abs", unit: "", min: 0.0, max: 20.0, default: 1.0 }
    /// Most air a particle carries, as a fraction of its rest volume.
    air_max: float { group: State, label: "max air", unit: "V", min: 0.0, max: 4.0, default: 1.0 }
    /// Buoyancy k_b pulling bubble air up (Eq. 1).
    buoyancy: float { group: State, label: "buoyancy k_b", unit: "", min: 0.0, max: 20.0, default: 2.0 }
    /// Drag k_d carrying bubble air with the local flow (Eq. 1).
    drag: float { group: State, label: "drag k_d", unit: "", min: 0.0, max: 5.0, default: 0.8 }
    /// Bubble air moves every this many frames: one hop to a neighbour for particles of the reference radius, R_ref/R hops in a row (carried over between frames) for radius R, so bubbles rise at the same speed at every resolution.
    transfer_interval: int { group: State, label: "transfer interval", unit: "frames", min: 1, max: 50, default: 1 }
    /// Random jitter of the bubble flow direction, relative to its length (keeps bubbles from sticking).
    transfer_jitter: float { group: State, label: "transfer jitter", unit: "", min: 0.0, max: 2.0, default: 0.15 }
    /// Bubbles travel gradually (DESIGN.md §4, drawn bubbles; the paper's §6.7 fix): when its air hops to a neighbour (Eq. 1, about one support radius), the drawn bubble stays where it was and travels to its new carrier at this speed relative to the water, and the air hops on only once it has arrived. So a bubble neither jumps 2–4 R at a hop nor rests between hops; it rises at most this fast relative to the water. 0: the paper's (the air hops whenever Eq. 1 asks, the bubble is drawn at the particle carrying it).
    bubble_travel_speed: float { group: State, label: "bubble travel speed", unit: "m/s", min: 0.0, max: 10.0, default: 0.25 }
    /// Seed of every random choice of the visual state (jitter, foam lifetimes, emitters).
    seed: int { group: State, label: "seed", unit: "", min: 0, max: 1000000, default: 1 }
    /// Minimum time in the concave state before any transition (against flicker).
    min_life_concave: float { group: State, label: "min life concave", unit: "s", min: 0.0, max: 10.0, default: 0.2 }
    /// Minimum time a bubble exists before it hops or turns to foam.
    min_life_bubble: float { group: State, label: "min life bubble", unit: "s", min: 0.0, max: 10.0, default: 0.08 }
    /// Minimum time in the foam state before it may burst.
    min_life_foam: float { group: State, label: "min life foam", unit: "s", min: 0.0, max: 10.0, default: 0.5 }
    /// Shortest foam lifetime (each foam particle draws its lifetime between min and max).
    foam_lifetime_min: float { group: State, label: "foam lifetime min", unit: "s", min: 0.0, max: 60.0, default: 2.0 }
    /// Longest foam lifetime.
    foam_lifetime_max: float { group: State, label: "foam lifetime max", unit: "s", min: 0.0, max: 60.0, default: 5.0 }
    /// Foam lives longer among foam: lifetime × (1 + this × foam neighbours).
    foam_crowd_bonus: float { group: State, label: "foam crowd bonus", unit: "", min: 0.0, max: 2.0, default: 0.0 }
    /// Gravity of the simulation (sets "up" for bubbles, foam and crests).
    gravity: vec3 { group: State, label: "gravity", unit: "m/s²", min: -100.0, max: 100.0, default: [0.0, -9.81, 0.0] }
    /// Support radius of the kinematics in particle radii (SPlisHSPlasH: 4).
    support_factor: float { group: State, label: "support radius", unit: "R", min: 2.0, max: 8.0, default: 4.0 }
    /// 3D: a particle of a thin sheet (its neighbours within twice the support radius lie in a plane: the smallest spread at most this share of the largest, the middle one at least 0.4 of it) counts its membership of a water body by the sheet's number density per area, as a 2D body would, instead of per volume. A splash sheet thrown up a wall is one or two particles thick (MLS-MPM lines its particles up in rows about 6 R apart), so by volume its particles have too few neighbours to be members and were drawn as beads in rows; as members they are drawn as one sheet, torn where the sheet is sparse. Particles with no neighbour within the support stay droplets, and so do small clusters and lines of particles. 0: off (membership by volume everywhere, before). No effect in 2D.
    sheet_flatness: float { group: State, label: "sheet flatness", unit: "", min: 0.0, max: 0.6, default: 0.0, default_3d: 0.3 }
    /// |n| of the colour-field normal above which a particle is on the surface.
    surface_threshold: float { group: State, label: "surface threshold", unit: "", min: 0.01, max: 2.0, default: 0.35 }
    /// A crest must move outward: v̂·n̂ at least this.
    crest_alignment: float { group: State, label: "crest alignment", unit: "", min: -1.0, max: 1.0, default: 0.6 }

    // ---------------------------------------------------------------- shape
    /// Draw droplets with tails along their recent trajectory (off: circles / spheres).
    droplet_tails: toggle { group: Shape, label: "droplet tails", unit: "", default: true }
    /// Frames of history T the droplet skeleton follows.
    history_frames: int { group: Shape, label: "history T", unit: "frames", min: 1, max: 32, default: 6 }
    /// Minimum spacing ε_joints between skeleton joints.
    joint_spacing: float { group: Shape, label: "joint spacing ε", unit: "R", min: 0.05, max: 8.0, default: 0.5 }
    /// Longest droplet skeleton L_max.
    max_tail_length: float { group: Shape, label: "max tail length", unit: "R", min: 0.0, max: 64.0, default: 8.0 }
    /// Share of the tail kept by droplets that belong to a water body (by their neighbour count, smoothed over recent frames; free droplets keep the whole tail): 1 is the paper's, 0 leaves tails to droplets that are leaving or have left a body.
    body_tail: float { group: Shape, label: "tail inside water", unit: "×", min: 0.0, max: 1.0, default: 0.0 }
    /// A droplet's tail ends this far from the particles of any water body (the current frame's members): the trail of a droplet that left a body runs back into it, and a tail touching the body would be a strand glued to its outline (hair). A droplet moving along or out of a body has no tail while it is within this distance of it and grows one as it flies away; a droplet falling onto a body keeps its tail (its trail leads away from the body). 0: off.
    tail_clearance: float { group: Shape, label: "tail clearance from bodies", unit: "R", min: 0.0, max: 8.0, default: 2.5 }
    /// A droplet of a particle partly inside a water body (its membership g between 0 and 1, by its neighbour count smoothed over recent frames) is drawn with its radius × (1 − g)^this: the body surface already draws g of that particle, and a whole droplet on top of it is a bead glued to the outline (on SPlisHSPlasH's fountain2d the jet's ragged underside: half the notches of its outline). So a droplet shrinks into the body it joins and grows out of the body it leaves; a free droplet (g = 0) keeps its size and area. 0: whole droplets (before).
    joining_droplet_shrink: float { group: Shape, label: "joining droplet shrink", unit: "", min: 0.0, max: 8.0, default: 2.0 }
    /// Kernel radius of the smooth body surface: particles of a water body are drawn as one surface through their kernel-weighted mean position (no pinholes, no bead per particle) instead of summed discs; 0: summed discs everywhere (the paper's). Wider is smoother: in 2D 3.25 R rounds off the cusps where the lobes of a breaking jet's outline meet (SPlisHSPlasH's fountain2d: notch 0.054 at 3 R, 0.044), 3.5 R drew single-pixel holes between droplets on the edge of a FLIP body; real 3D particle sets (MLS-MPM lines, clumped SPH) are drawn as lumps and worms at 4 R, as one body with grooves along MPM's particle lines at 6 R, as one smooth body at 7 R (the 3D default) and smoother still at 8 R, at about 1.1× and 1.3× the cost of 6 R; the surface radius grows with it, so a resting body keeps its volume.
    body_smoothing: float { group: Shape, label: "body smoothing", unit: "R", min: 0.0, max: 8.0, default: 3.25, default_3d: 7.0 }
    /// Closing radius of water bodies: gaps, holes and bites of a body that a disc (sphere) of this radius cannot enter are filled, as a closing (dilate, then erode) of the members' discs does — real particle sets clump (SPH), line up (MPM) or jitter (FLIP), and their gaps would be drawn as lace. Air pockets wider than the disc stay open. Needs the body smoothing; 0: off (the 3D default: there the wider body kernel does the work, and the closing would cost about 1.4× the frame more).
    body_closing: float { group: Shape, label: "body closing", unit: "R", min: 0.0, max: 6.0, default: 3.5, default_3d: 0.0 }
    /// The smallest air pocket a closed body keeps open, as the radius of the disc (sphere) of its area (volume): smaller enclosed openings are filled too — a cartoon fill shows trapped air as bubbles, never as small holes in the fill. The simulation's own pockets (farther than R + closing from every particle, and larger) stay open. 0: only the closing.
    body_min_pocket: float { group: Shape, label: "smallest air pocket", unit: "R", min: 0.0, max: 20.0, default: 5.0 }
    /// Slope of the tail radius at its middle, −m r_t per unit length (0.2: bulgy, 1.2: pointed).
    tail_mid_tangent: float { group: Shape, label: "tail mid tangent m", unit: "", min: 0.0, max: 2.0, default: 0.6 }
    /// Field maximum φ_max of droplets.
    droplet_phi_max: float { group: Shape, label: "droplet φ_max", unit: "", min: 0.55, max: 4.0, default: 0.75 }
    /// Size multiplier of droplets: the radius of free droplets (with their tails) and of the droplets of particles leaving or joining a body, in R. The water bodies keep their size (see `body_size`): a smaller size makes the spray finer without tearing the bodies into lace, a larger one fattens the spray without swelling the pool. With the body surface off (`body_smoothing` 0) every particle is a droplet and the whole water scales, as in the paper.
    droplet_size: float { group: Shape, label: "droplet size", unit: "×", min: 0.1, max: 4.0, default: 1.0 }
    /// Size multiplier of the water bodies: the body surface's kernel and surface radius, its closing and the smallest pocket it keeps, in R (the particles' own spacing at 1). Above 1 a body is fuller and closes wider gaps between the lanes of a jet (fountain-2d draws its bodies at 1.1×); below 1 it thins, and under about 0.8 the kernel no longer spans the gaps between the particles of a disordered body.
    body_size: float { group: Shape, label: "body size", unit: "×", min: 0.5, max: 2.0, default: 1.0 }
    /// 3D: along a thin sheet of water (the body members reaching a point lie in a plane: their covariance's smallest spread at most 0.15–0.28 of the largest, the middle one at least 0.3–0.45), the body surface measures a point's distance from the members' mean across the sheet, and the part along the sheet only beyond this, in R × body size. A splash sheet torn into strands a few R apart is drawn as one sheet instead of strands with slits between them; the sheet's torn rim reaches out by at most this. Bodies' own faces, lines of particles and lone members are drawn as before. 0: off (the distance measured alike every way). No effect in 2D.
    sheet_bridge: float { group: Shape, label: "sheet bridge", unit: "R", min: 0.0, max: 5.0, default: 0.0, default_3d: 1.5 }
    /// Field minimum φ_min of concave particles (the carving air).
    concave_phi_min: float { group: Shape, label: "concave φ_min", unit: "", min: -4.0, max: 0.0, default: -1.0 }
    /// Field maximum φ_max of concave particles (below 0.5: invisible alone).
    concave_phi_max: float { group: Shape, label: "concave φ_max", unit: "", min: 0.0, max: 0.499, default: 0.4 }
    /// Ψ_offset of the crest asymmetry (Eq. 7): larger keeps more of the lip in front.
    psi_offset: float { group: Shape, label: "Ψ offset", unit: "", min: -1.0, max: 2.0, default: 0.3 }
    /// Shape the crest lip by the motion (Eq. 7; off: symmetric).
    concave_asymmetry: toggle { group: Shape, label: "crest asymmetry", unit: "", default: true }
    /// Size multiplier of concave particles.
    concave_size: float { group: Shape, label: "concave size", unit: "×", min: 0.1, max: 4.0, default: 1.0 }
    /// Field maximum φ_max,B of bubbles (above 0.5: a visible ring).
    bubble_phi_max: float { group: Shape, label: "bubble φ_max", unit: "", min: 0.5, max: 4.0, default: 1.0 }
    /// Bubble width modifier γ (Eq. 9): thinner (< 0) or wider (> 0) rings.
    bubble_gamma: float { group: Shape, label: "bubble width γ", unit: "", min: -3.0, max: 3.9, default: 0.0 }
    /// Size multiplier of bubbles.
    bubble_size: float { group: Shape, label: "bubble size", unit: "×", min: 0.1, max: 4.0, default: 1.0 }
    /// How bubble fields combine.
    bubble_blend: choice<BubbleBlend> { group: Shape, label: "bubble blend", unit: "", default: BubbleBlend::Opposing }
    /// What a bubble leaves where it reaches the surface, for the pop duration (the paper's future work, "the behavior of bubbles reaching the surface level"): "ring" — 2D: its ring widens by the pop growth and thins out (φ_max,B falls to ½); 3D: a crown of six small foam drops flies out and up and shrinks away; "foam" — a puff of foam of its size that shrinks away; "both"; "none" — it ends in one frame, as in the paper.
    bubble_pop: choice<BubblePop> { group: Shape, label: "bubble pop", unit: "", default: BubblePop::Ring }
    /// How long the pop of a bubble at the surface is drawn.
    pop_duration: float { group: Shape, label: "pop duration", unit: "s", min: 0.04, max: 1.0, default: 0.24 }
    /// How much wider than the bubble its pop ring (2D) or crown (3D) grows.
    pop_growth: float { group: Shape, label: "pop growth", unit: "×", min: 1.0, max: 4.0, default: 1.8 }
    /// 3D: stretch fast bubbles along their motion (Eq. 11).
    bubble_elongation: toggle { group: Shape, label: "bubble elongation", unit: "", default: true }
    /// 3D: speed above which bubbles stretch (v*).
    bubble_v_star: float { group: Shape, label: "bubble stretch speed v*", unit: "m/s", min: 0.0, max: 20.0, default: 0.5 }
    /// Streak kernel radius h_s (Eq. 10).
    streak_radius: float { group: Shape, label: "streak radius h_s", unit: "R", min: 0.25, max: 32.0, default: 3.0 }
    /// Stretch of the streak kernel along the velocity per m/s (0: circular).
    streak_stretch: float { group: Shape, label: "streak stretch", unit: "s/m", min: 0.0, max: 10.0, default: 0.0 }
    /// Bubbles produce streak.
    streak_from_bubbles: toggle { group: Shape, label: "streak from bubbles", unit: "", default: true }
    /// Concave particles produce streak.
    streak_from_concave: toggle { group: Shape, label: "streak from concave", unit: "", default: false }
    /// Foam produces streak.
    streak_from_foam: toggle { group: Shape, label: "streak from foam", unit: "", default: false }
    /// Field maximum φ_max,F of foam.
    foam_phi_max: float { group: Shape, label: "foam φ_max", unit: "", min: 0.55, max: 4.0, default: 1.0 }
    /// Foam scale α_F: growth of foam with its air (Eq. 12).
    foam_alpha: float { group: Shape, label: "foam scale α_F", unit: "", min: 0.0, max: 10.0, default: 1.0 }
    /// Foam is drawn raised by this, against gravity.
    foam_raise: float { group: Shape, label: "foam raise", unit: "R", min: -8.0, max: 16.0, default: 1.0 }
    /// Lower clamp of μ in the foam size (1/μ)² (a surface particle's μ is often 0.3–0.5; 0.3 grew foam of 11 R).
    foam_mu_min: float { group: Shape, label: "foam μ min", unit: "ρ0", min: 0.05, max: 1.0, default: 0.7 }
    /// Upper clamp of μ in the foam size.
    foam_mu_max: float { group: Shape, label: "foam μ max", unit: "ρ0", min: 1.0, max: 4.0, default: 1.5 }
    /// Size multiplier of foam.
    foam_size: float { group: Shape, label: "foam size", unit: "×", min: 0.1, max: 4.0, default: 1.0 }
    /// Largest foam radius r_o: the foam size (1/μ)² (1 + α_F V_air) R × foam size is capped at this, so foam size scales below the cap and never past it.
    foam_max_radius: float { group: Shape, label: "foam max radius", unit: "R", min: 0.5, max: 32.0, default: 3.0 }

    // ---------------------------------------------------------------- look
    /// Background colour.
    background: color { group: Look, label: "background", unit: "", default: Rgba::rgb(0xf4, 0xec, 0xd8) }
    /// Water fill colour.
    water_fill: color { group: Look, label: "water", unit: "", default: Rgba::rgb(0x2b, 0x5c, 0x9e) }
    /// Water contour colour.
    water_line: color { group: Look, label: "water line", unit: "", default: Rgba::rgb(0x10, 0x24, 0x4a) }
    /// Bubble fill colour.
    bubble_fill: color { group: Look, label: "bubbles", unit: "", default: Rgba::rgb(0xf2, 0xf7, 0xff) }
    /// Bubble contour colour.
    bubble_line: color { group: Look, label: "bubble line", unit: "", default: Rgba::rgb(0x10, 0x24, 0x4a) }
    /// Foam fill colour.
    foam_fill: color { group: Look, label: "foam", unit: "", default: Rgba::rgb(0xff, 0xff, 0xff) }
    /// Foam contour colour.
    foam_line: color { group: Look, label: "foam line", unit: "", default: Rgba::rgb(0x10, 0x24, 0x4a) }
    /// Streak colour.
    streak_color: color { group: Look, label: "streak", unit: "", default: Rgba::rgb(0xff, 0xff, 0xff) }
    /// Width of the contour lines.
    contour_width: float { group: Look, label: "contour width", unit: "px", min: 0.0, max: 20.0, default: 2.0 }
    /// Streak opacity per unit of streak field.
    streak_strength: float { group: Look, label: "streak strength", unit: "", min: 0.0, max: 50.0, default: 1.0 }
    /// Highest streak opacity.
    streak_opacity: float { group: Look, label: "streak max opacity", unit: "", min: 0.0, max: 1.0, default: 0.7 }
    /// Draw the streak under or over the water.
    streak_placement: choice<StreakPlacement> { group: Look, label: "streak placement", unit: "", default: StreakPlacement::Over }

    // ------------------------------------------------------------ look, 3D
    /// 3D: camera angle around the vertical axis (0: looking along −z, 90: along −x).
    camera_yaw: float { group: Look, label: "camera yaw", unit: "°", min: -360.0, max: 360.0, default: -30.0 }
    /// 3D: camera elevation above the target (positive: looking down).
    camera_pitch: float { group: Look, label: "camera pitch", unit: "°", min: -90.0, max: 90.0, default: 20.0 }
    /// 3D: camera distance as a multiple of the distance at which the particles' bounding box just fits.
    camera_distance: float { group: Look, label: "camera distance", unit: "×", min: 0.01, max: 20.0, default: 1.0, log: true }
    /// 3D: vertical field of view of the perspective camera.
    camera_fov: float { group: Look, label: "camera field of view", unit: "°", min: 5.0, max: 120.0, default: 40.0 }
    /// 3D: the point the camera orbits, inside the particles' bounding box (0 to 1 per axis).
    camera_target: vec3 { group: Look, label: "camera target", unit: "box", min: -2.0, max: 3.0, default: [0.5, 0.5, 0.5] }
    /// 3D: direction towards the light, in world space (normalized when used).
    light_direction: vec3 { group: Look, label: "light direction", unit: "", min: -1.0, max: 1.0, default: [0.35, 1.0, 0.55] }
    /// 3D: light that reaches surfaces facing away from the light (0: black shadows, 1: flat colour).
    ambient: float { group: Look, label: "ambient", unit: "", min: 0.0, max: 1.0, default: 0.35 }
    /// 3D: strength of the Blinn-Phong highlight (0: none).
    specular: float { group: Look, label: "specular", unit: "", min: 0.0, max: 2.0, default: 0.2 }
    /// 3D: Blinn-Phong exponent (larger: smaller, sharper highlights).
    shininess: float { group: Look, label: "shininess", unit: "", min: 1.0, max: 1024.0, default: 48.0, log: true }
    /// 3D: quantize the diffuse light into this many toon bands (0: smooth shading).
    toon_bands: int { group: Look, label: "toon bands", unit: "", min: 0, max: 16, default: 0 }
    /// 3D: outline silhouettes and depth jumps with the water / foam line colour, `contour width` pixels wide.
    silhouettes: toggle { group: Look, label: "silhouettes", unit: "", default: true }
    /// 3D: a depth jump larger than this between neighbouring pixels is outlined.
    silhouette_depth: float { group: Look, label: "silhouette depth jump", unit: "R", min: 0.1, max: 100.0, default: 4.0, log: true }
    /// 3D: colour the water surface by the crest / wall / elsewhere pattern of paper §5.3.
    surface_pattern: toggle { group: Look, label: "surface pattern", unit: "", default: true }
    /// 3D: crest threshold c_e on n·w (w = up): flatter surfaces with air are crest, steeper ones wall.
    pattern_ce: float { group: Look, label: "crest threshold c_e", unit: "", min: -1.0, max: 1.0, default: 0.85 }
    /// 3D: support radius of the compact kernel that gathers the local air V_air,h of concave and bubble particles.
    pattern_radius: float { group: Look, label: "pattern air radius", unit: "R", min: 0.5, max: 16.0, default: 3.0 }
    /// 3D: tolerance the crest (V_air,h⁸) and wall (V_air,h) air tests must exceed.
    pattern_tolerance: float { group: Look, label: "pattern air tolerance", unit: "", min: 0.0, max: 1.0, default: 0.001 }
    /// 3D: weights of the anisotropic nearest-state distance on (horizontal, vertical when the particle is above, horizontal).
    pattern_weights: vec3 { group: Look, label: "nearest-state weights", unit: "", min: 0.0, max: 16.0, default: [0.03125, 0.25, 0.03125] }
    /// 3D: colour of wave crests (the air colour), fading to the water colour away from the air.
    crest_color: color { group: Look, label: "crest", unit: "", default: Rgba::rgb(0xf6, 0xf3, 0xe8) }
    /// 3D: distance from the nearest air-carrying particle over which the crest colour fades to the water colour.
    crest_falloff: float { group: Look, label: "crest falloff", unit: "R", min: 0.1, max: 32.0, default: 3.0 }
    /// 3D: cut the crest colour off sharply at the falloff distance instead of fading it.
    crest_hard_cutoff: toggle { group: Look, label: "crest hard cut-off", unit: "", default: false }
    /// 3D: wall band colour where I_air = 0.
    wall_color_a: color { group: Look, label: "wall A", unit: "", default: Rgba::rgb(0x2a, 0x55, 0x8f) }
    /// 3D: wall band colour where I_air = 1.
    wall_color_b: color { group: Look, label: "wall B", unit: "", default: Rgba::rgb(0xc9, 0xdc, 0xe8) }
    /// 3D: wall bands per scene unit along the band axis (4: the paper's cos(8π h_z)).
    wall_bands: float { group: Look, label: "wall bands", unit: "1/m", min: 0.0, max: 200.0, default: 4.0 }
    /// 3D: the axis the wall bands vary along (the paper's z).
    wall_band_axis: vec3 { group: Look, label: "wall band axis", unit: "", min: -1.0, max: 1.0, default: [0.0, 0.0, 1.0] }
    /// 3D, camera under water: opacity of the bubble surfaces seen face-on (rising to 1 at their rims).
    bubble_opacity: float { group: Look, label: "bubble opacity", unit: "", min: 0.0, max: 1.0, default: 0.5 }
    /// 3D: spacing of the field grid the rays march through (smaller: thinner features kept, slower).
    grid_spacing: float { group: Look, label: "grid spacing", unit: "R", min: 0.1, max: 2.0, default: 0.5 }
    /// 3D: samples per pixel along each axis (1: none; 2: 4 rays per pixel).
    antialias: int { group: Look, label: "antialiasing", unit: "×", min: 1, max: 4, default: 1 }
}

impl Params {
    /// (R_ref / R) for particles of radius `radius`, or 1 when the
    /// reference radius is 0: κ is multiplied by its square before it is
    /// compared with κ*, emitter rates by its power `dimension`.
    pub fn resolution_scale(&self, radius: f32) -> f32 {
        let r_ref = self.reference_radius;
        if r_ref > 0.0 && radius > 0.0 {
            r_ref / radius
        } else {
            1.0
        }
    }

    /// Every parameter at its default for a dimension.
    pub fn defaults(dimension: Dimension) -> Self {
        let mut p = Self::blank();
        for spec in PARAMS {
            let ok = p.set_unchecked(spec.key, spec.kind.default_for(dimension));
            debug_assert!(ok, "default of {} has the wrong kind", spec.key);
        }
        p
    }

    /// Sets a parameter by key, checking its type and range.
    pub fn set(&mut self, key: &str, value: ParamValue) -> Result<(), ParamError> {
        let spec = spec(key).ok_or_else(|| ParamError::UnknownKey {
            key: key.to_string(),
            hint: "",
        })?;
        let value = spec.kind.check(value).map_err(|e| ParamError::Value {
            key: key.to_string(),
            error: Box::new(e),
        })?;
        // Whole numbers given for a float parameter arrive as Int.
        let value = match (spec.kind, value) {
            (ParamKind::Float { .. }, ParamValue::Int(v)) => ParamValue::Float(v as f32),
            _ => value,
        };
        if self.set_unchecked(key, value) {
            Ok(())
        } else {
            Err(ParamError::WrongKind {
                key: key.to_string(),
                value,
            })
        }
    }

    /// The groups in which two parameter sets differ, their keys included.
    pub fn changed_groups(&self, other: &Params) -> Vec<ParamGroup> {
        let mut groups: Vec<ParamGroup> = PARAMS
            .iter()
            .filter(|s| {
                self.get(s.key) != other.get(s.key)
                    || self.keys.track(s.key) != other.keys.track(s.key)
            })
            .map(|s| s.group)
            .collect();
        groups.sort();
        groups.dedup();
        groups
    }

    /// The kinematics settings these parameters imply.
    pub fn kinematics(&self) -> crate::kinematics::KinematicsParams {
        crate::kinematics::KinematicsParams {
            support_factor: self.support_factor,
            surface_threshold: self.surface_threshold,
            crest_alignment: self.crest_alignment,
        }
    }
}

/// The table row of a parameter.
pub fn spec(key: &str) -> Option<&'static ParamSpec> {
    PARAMS.iter().find(|s| s.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_is_described_and_its_default_is_in_range() {
        for dimension in [Dimension::Two, Dimension::Three] {
            let p = Params::defaults(dimension);
            for s in PARAMS {
                assert!(
                    !s.description.trim().is_empty(),
                    "{} has no description",
                    s.key
                );
                assert!(!s.label.is_empty());
                let v = p.get(s.key).unwrap();
                assert_eq!(v, s.kind.default_for(dimension), "{}", s.key);
                s.kind
                    .check(v)
                    .unwrap_or_else(|e| panic!("{}: default {e}", s.key));
            }
        }
        let keys: std::collections::HashSet<_> = PARAMS.iter().map(|s| s.key).collect();
        assert_eq!(keys.len(), PARAMS.len(), "duplicate keys");
    }

    #[test]
    fn set_checks_range_and_kind() {
        let mut p = Params::defaults(Dimension::Two);
        p.set("kappa_star", ParamValue::Float(2.5)).unwrap();
        assert_eq!(p.kappa_star, 2.5);
        p.set("kappa_star", ParamValue::Int(3)).unwrap();
        assert_eq!(p.kappa_star, 3.0);
        let e = p
            .set("kappa_star", ParamValue::Float(25.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("kappa_star") && e.contains("0 to 20"), "{e}");
        assert!(p.set("kappa_star", ParamValue::Bool(true)).is_err());
        assert!(p.set("no_such_thing", ParamValue::Float(1.0)).is_err());
        p.set("bubble_blend", ParamValue::Choice(1)).unwrap();
        assert_eq!(p.bubble_blend, BubbleBlend::Max);
        assert!(p.set("bubble_blend", ParamValue::Choice(7)).is_err());
        assert_eq!(Params::defaults(Dimension::Three).kappa_star, 3.0);
    }

    #[test]
    fn changed_groups_names_what_to_invalidate() {
        let a = Params::defaults(Dimension::Two);
        let mut b = a.clone();
        assert!(a.changed_groups(&b).is_empty());
        b.tail_mid_tangent = 1.0;
        assert_eq!(a.changed_groups(&b), vec![ParamGroup::Shape]);
        b.kappa_star = 2.0;
        b.contour_width = 3.0;
        assert_eq!(
            a.changed_groups(&b),
            vec![ParamGroup::State, ParamGroup::Shape, ParamGroup::Look]
        );
    }
}
