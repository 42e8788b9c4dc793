//! The visual state (paper §3.3, DESIGN.md §4): every simulated particle's
//! effect state — droplet, concave, bubble, foam — with its air and time in
//! state, computed frame after frame from the first, and cached per frame.

pub mod body;
pub mod bubbles;

use std::sync::Arc;

use crate::coarse::CoarseFrame;
use bubbles::{DrawnBubble, EndedBubble, Pop};
mod machine;
pub mod random;
pub mod state_file;
mod store;
mod timeline;

pub use machine::{StepInput, step};
pub use state_file::{
    StateFile, StateFileError, StateFileWriter, inputs_checksum, write_state_file,
};
pub use store::{DEFAULT_STATE_BUDGET, StateMemory, StateStore};
pub use timeline::{TimelineError, VisualTimeline};

/// The effect state of a visual particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
#[repr(u8)]
pub enum ParticleState {
    /// S_D: water, drawn as a (possibly elongated) droplet.
    #[default]
    Droplet = 0,
    /// S_C: at a wave crest, carving a concavity with its air.
    Concave = 1,
    /// S_B: air under water.
    Bubble = 2,
    /// S_F: air at the surface.
    Foam = 3,
}

impl ParticleState {
    pub const ALL: [ParticleState; 4] = [
        ParticleState::Droplet,
        ParticleState::Concave,
        ParticleState::Bubble,
        ParticleState::Foam,
    ];
    pub fn name(self) -> &'static str {
        match self {
            ParticleState::Droplet => "droplet",
            ParticleState::Concave => "concave",
            ParticleState::Bubble => "bubble",
            ParticleState::Foam => "foam",
        }
    }
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The only state changes the machine makes (DESIGN.md §4): the paper's
/// graph plus the spray edge C → D (B → D and F → D are also taken by
/// bubbles and foam flying off as spray). A droplet receiving bubble air (D → B) is
/// the bubble moving on, counted in [`StateChanges::bubble_moves`], and an
/// emitter turning a droplet into a bubble is counted as emission.
pub const ALLOWED_EDGES: [(ParticleState, ParticleState); 6] = [
    (ParticleState::Droplet, ParticleState::Concave),
    (ParticleState::Concave, ParticleState::Bubble),
    (ParticleState::Concave, ParticleState::Droplet),
    (ParticleState::Bubble, ParticleState::Droplet),
    (ParticleState::Bubble, ParticleState::Foam),
    (ParticleState::Foam, ParticleState::Droplet),
];

/// How many particles changed state in a frame, by edge.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StateChanges {
    /// `edges[from][to]`.
    pub edges: [[u32; 4]; 4],
    /// Droplets that became bubbles by receiving a bubble's air.
    pub bubble_moves: u32,
    /// Droplets that became bubbles at an air emitter.
    pub emitted_bubbles: u32,
}

impl StateChanges {
    pub fn count(&self, from: ParticleState, to: ParticleState) -> u32 {
        self.edges[from.index()][to.index()]
    }
    fn record(&mut self, from: ParticleState, to: ParticleState) {
        self.edges[from.index()][to.index()] += 1;
    }
}

/// Where air came from and went in one frame (sums over particles, in
/// units of particle rest volume). Transfers between particles move air but
/// do not change the total.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AirLedger {
    /// Taken in by concave particles.
    pub absorbed: f64,
    /// Created by air emitters.
    pub emitted: f64,
    /// Released by concave particles flying off as spray (C → D).
    pub released_spray: f64,
    /// Released by bubble and foam particles flying off as spray (B → D,
    /// F → D): out of the water no air survives.
    pub released_out_of_water: f64,
    /// Released by concave particles that would have become bubbles with
    /// bubbles off (dense, homogeneous water, or carried under water for t_sub).
    pub released_dissolved: f64,
    /// Released by bursting foam (F → D), or bubbles at the surface with foam off.
    pub released_burst: f64,
    /// Carried by particles that left the simulation.
    pub lost: f64,
    /// Total air after the frame.
    pub total: f64,
}

impl AirLedger {
    /// Total air the ledger says there should be, given the previous total.
    pub fn expected_total(&self, previous_total: f64) -> f64 {
        previous_total + self.absorbed + self.emitted
            - self.released_spray
            - self.released_out_of_water
            - self.released_dissolved
            - self.released_burst
            - self.lost
    }
}

/// The visual state of every particle of one frame, in the frame's particle
/// order (the order of the file, so it lines up with the frame whenever the
/// frame is read again).
#[derive(Debug, Clone, PartialEq)]
pub struct VisualFrame {
    pub state: Vec<ParticleState>,
    /// Air V_air as a fraction of rest volume.
    pub air: Vec<f32>,
    /// Seconds since the particle entered its state.
    pub time_in_state: Vec<f32>,
    /// Lifetime of foam particles (0 for others).
    pub foam_lifetime: Vec<f32>,
    /// Seconds since the particle was last a surface particle (0 while it is
    /// one; also reset when it becomes concave). A concave particle under
    /// the water for `concave_submerged_time` becomes a bubble.
    pub time_below_surface: Vec<f32>,
    /// Relative density μ = ρ/ρ0 (the file's density where present).
    pub mu: Vec<f32>,
    /// Body membership in [0, 1] (0: a free droplet, 1: inside or on a
    /// water body; [`body`]), smoothed over the particle's recent frames.
    /// Empty when not computed: every particle then counts as free.
    pub body: Vec<f32>,
    /// Fractional bubbles owed by each air emitter.
    pub emitter_carry: Vec<f32>,
    pub ledger: AirLedger,
    pub changes: StateChanges,
    /// The bubbles drawn in this frame, by carrier ([`bubbles`]): every
    /// bubble particle has one.
    pub bubbles: Vec<DrawnBubble>,
    /// The bubbles that ended in this frame.
    pub ended_bubbles: Vec<EndedBubble>,
    /// Where bubbles reached the surface in the last [`bubbles::POP_KEPT`] seconds.
    pub pops: Vec<Pop>,
    /// The coarse visual particles the state is of, with an effect radius
    /// over 1 ([`crate::coarse`]): then every per-particle vector above is
    /// indexed by them, not by the simulation frame's particles.
    pub coarse: Option<Arc<CoarseFrame>>,
}

impl VisualFrame {
    /// A frame of these states and air, settled: every particle 1 s in its
    /// state, at rest density, with a 3 s foam lifetime, never below the
    /// surface, and no body membership computed (every particle free). For
    /// hand-built cases in tests and benchmarks.
    pub fn settled(state: Vec<ParticleState>, air: Vec<f32>) -> Self {
        assert_eq!(state.len(), air.len(), "one air value per particle");
        let n = state.len();
        Self {
            state,
            air,
            time_in_state: vec![1.0; n],
            foam_lifetime: vec![3.0; n],
            time_below_surface: vec![0.0; n],
            mu: vec![1.0; n],
            body: Vec::new(),
            emitter_carry: Vec::new(),
            ledger: AirLedger::default(),
            changes: StateChanges::default(),
            bubbles: Vec::new(),
            ended_bubbles: Vec::new(),
            pops: Vec::new(),
            coarse: None,
        }
    }

    pub fn len(&self) -> usize {
        self.state.len()
    }
    pub fn is_empty(&self) -> bool {
        self.state.is_empty()
    }
    /// Number of particles in each state, indexed by [`ParticleState::index`].
    pub fn counts(&self) -> [usize; 4] {
        let mut c = [0; 4];
        for s in &self.state {
            c[s.index()] += 1;
        }
        c
    }
    /// Where particle `i`'s bubble is drawn, as an offset from the
    /// particle (zero for a particle with no drawn bubble).
    pub fn bubble_offset(&self, i: usize) -> glam::Vec3 {
        match self
            .bubbles
            .binary_search_by_key(&(i as u32), |b| b.carrier)
        {
            Ok(k) => self.bubbles[k].offset,
            Err(_) => glam::Vec3::ZERO,
        }
    }
    pub fn total_air(&self) -> f64 {
        self.air.iter().map(|&a| a as f64).sum()
    }
    /// Bytes the frame's arrays hold on the heap (their capacities).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.state.capacity() * size_of::<ParticleState>()
            + (self.air.capacity()
                + self.time_in_state.capacity()
                + self.foam_lifetime.capacity()
                + self.time_below_surface.capacity()
                + self.mu.capacity()
                + self.body.capacity()
                + self.emitter_carry.capacity())
                * size_of::<f32>()
            + self.bubbles.capacity() * size_of::<DrawnBubble>()
            + self.ended_bubbles.capacity() * size_of::<EndedBubble>()
            + self.pops.capacity() * size_of::<Pop>()
            + self.coarse.as_ref().map_or(0, |c| c.heap_bytes())
    }
}
