//! One step of the effect state machine: from the visual state of the
//! previous frame and the kinematics of this one to this frame's state.
//!
//! Decisions are taken in parallel from the state at the start of the frame;
//! air transfers are then applied in particle-id order, so the result is the
//! same on any number of threads.

use glam::Vec3;

use super::body;
use super::bubbles::{self, AirFate, CarriedBubbles};
use super::random::{self, Purpose};
use super::{AirLedger, ParticleState, StateChanges, VisualFrame};
use crate::kinematics::Kinematics;
use crate::parallel::{Execution, map_indices};
use crate::params::{AirEmitter, Params};
use crate::sequence::{Dimension, ParticleFrame};

use ParticleState::{Bubble, Concave, Droplet, Foam};

/// Everything one step needs.
pub struct StepInput<'a> {
    /// Index of this frame in the sequence (0 for the first).
    pub frame_index: usize,
    pub frame: &'a ParticleFrame,
    pub kinematics: &'a Kinematics,
    /// The previous frame and its visual state; `None` for the first frame.
    pub previous: Option<(&'a ParticleFrame, &'a VisualFrame)>,
    /// Seconds since the previous frame.
    pub dt: f32,
    pub radius: f32,
    pub rest_density: f32,
    pub dimension: Dimension,
    pub params: &'a Params,
    pub emitters: &'a [AirEmitter],
    pub execution: Execution,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Decision {
    Stay,
    ToConcave,
    /// C → D: flew off as spray, releasing its air.
    Spray,
    /// C → D: would have become a bubble, but bubbles are off.
    Dissolve,
    /// B → D or F → D: flew off as spray, releasing its air (out of the
    /// water no bubble and no foam survives; taken at once, whatever the
    /// particle's time in state).
    SprayOut,
    ToBubble,
    /// B → D, air to this particle index.
    Transfer(u32),
    ToFoam,
    /// B → D at the surface with foam off.
    BurstBubble,
    /// F → D.
    BurstFoam,
}

/// A bubble hop must make at least this much progress along the flow (in
/// particle radii); otherwise the bubble is at the surface. Without a margin
/// a bubble at a flat surface would skate sideways on jitter and noise.
const MIN_HOP_PROGRESS: f32 = 0.5;

/// A particle's state carried over from the previous frame by id: state,
/// air, time in state (advanced by dt) and foam lifetime.
type Carried = (ParticleState, f32, f32, f32);

/// This frame's per-particle state, before the bubble air moves.
struct Applied {
    state: Vec<ParticleState>,
    air: Vec<f32>,
    time_in_state: Vec<f32>,
    foam_lifetime: Vec<f32>,
    time_below_surface: Vec<f32>,
    changes: StateChanges,
    /// Bubble air leaving particle i for j: (id of i, i, j).
    transfers: Vec<(i64, usize, usize)>,
}

/// Computes this frame's visual state (DESIGN.md §4; paper §3.3), in named
/// phases: carry the state over by id → local decisions (droplets,
/// concave and foam particles; concave ones absorb air) → bubble hops
/// (Eq. 1) → apply the decisions → move the bubble air in id order → air
/// emitters → body membership.
pub fn step(input: StepInput) -> VisualFrame {
    let step = Step::new(&input);
    let carried = step.carry();
    let below = step.time_below_surface();
    let mut ledger = step.lost_air();
    let drawn = bubbles::carry(
        input.previous.map(|(pf, vf)| (pf, &vf.bubbles[..])),
        input.frame,
    );
    let first = step.local_decisions(&carried, &below);
    let bubble = step.bubble_hops(&carried, &first, &drawn);
    let mut applied = step.apply(&carried, &first, &bubble, below, &mut ledger);
    move_bubble_air(&mut applied);
    let emitter_carry = step.emit(&mut applied, &mut ledger);
    let followed = bubbles::follow(
        drawn,
        input.frame,
        input.frame_index,
        |i| (air_fate(first[i].0, bubble[i]), first[i].1),
        &applied.state,
        input.params.bubble_travel_speed,
        input.dt,
    );
    let pops = bubbles::pops(
        input.previous.map(|(pf, vf)| (pf, &vf.pops[..])),
        input.frame,
        &followed.ended,
        input.dt,
    );
    let body = step.membership();
    ledger.total = applied.air.iter().map(|&a| a as f64).sum();
    VisualFrame {
        state: applied.state,
        air: applied.air,
        time_in_state: applied.time_in_state,
        foam_lifetime: applied.foam_lifetime,
        time_below_surface: applied.time_below_surface,
        mu: step.mu,
        body,
        emitter_carry,
        ledger,
        changes: applied.changes,
        bubbles: followed.bubbles,
        ended_bubbles: followed.ended,
        pops,
        coarse: None,
    }
}

/// What became of a bubble particle's air, from its decisions (as
/// [`Step::apply`] takes them).
fn air_fate(first: Decision, hop: Decision) -> AirFate {
    let decision = if first == Decision::SprayOut {
        first
    } else {
        hop
    };
    match decision {
        Decision::Transfer(j) => AirFate::Moved(j as usize),
        Decision::ToFoam | Decision::BurstBubble => AirFate::Surface,
        Decision::SprayOut => AirFate::Spray,
        _ => AirFate::Stays,
    }
}

/// One step's input with the settings every phase derives from it.
struct Step<'a> {
    frame_index: usize,
    frame: &'a ParticleFrame,
    kin: &'a Kinematics,
    previous: Option<(&'a ParticleFrame, &'a VisualFrame)>,
    dt: f32,
    radius: f32,
    dimension: Dimension,
    p: &'a Params,
    emitters: &'a [AirEmitter],
    execution: Execution,
    n: usize,
    /// R_ref / R: resolution-dependent settings are given for particles
    /// of radius R_ref.
    scale: f32,
    curvature_scale: f32,
    emission_scale: f32,
    planar: bool,
    seed: u64,
    /// Density over the rest density (the file's, else the kinematics').
    mu: Vec<f32>,
}

impl<'a> Step<'a> {
    fn new(input: &StepInput<'a>) -> Self {
        let p = input.params;
        let scale = p.resolution_scale(input.radius);
        let rest_density = input.rest_density;
        let mu: Vec<f32> = match &input.frame.densities {
            Some(d) => d.iter().map(|&r| r / rest_density).collect(),
            None => input
                .kinematics
                .density
                .iter()
                .map(|&r| r / rest_density)
                .collect(),
        };
        Self {
            frame_index: input.frame_index,
            frame: input.frame,
            kin: input.kinematics,
            previous: input.previous,
            dt: input.dt,
            radius: input.radius,
            dimension: input.dimension,
            p,
            emitters: input.emitters,
            execution: input.execution,
            n: input.frame.len(),
            scale,
            curvature_scale: scale * scale,
            emission_scale: match input.dimension {
                Dimension::Two => scale * scale,
                Dimension::Three => scale * scale * scale,
            },
            planar: input.dimension == Dimension::Two,
            seed: p.seed as u64,
            mu,
        }
    }

    /// Each particle's state carried over by id; new particles start as
    /// droplets.
    fn carry(&self) -> Vec<Carried> {
        let (frame, previous, dt) = (self.frame, self.previous, self.dt);
        map_indices(self.n, self.execution, |i| {
            previous
                .and_then(|(pf, vf)| {
                    pf.index_of(frame.ids[i]).map(|j| {
                        (
                            vf.state[j],
                            vf.air[j],
                            vf.time_in_state[j] + dt,
                            vf.foam_lifetime[j],
                        )
                    })
                })
                .unwrap_or((Droplet, 0.0, 0.0, 0.0))
        })
    }

    /// Seconds since each particle was last a surface particle (0 at the
    /// surface; a new particle starts its count now).
    fn time_below_surface(&self) -> Vec<f32> {
        let (frame, kin, previous, dt) = (self.frame, self.kin, self.previous, self.dt);
        map_indices(self.n, self.execution, |i| {
            if kin.surface[i] {
                return 0.0;
            }
            previous
                .and_then(|(pf, vf)| {
                    pf.index_of(frame.ids[i])
                        .map(|j| vf.time_below_surface[j] + dt)
                })
                .unwrap_or(0.0)
        })
    }

    /// The ledger, with the air of the particles that left the simulation.
    fn lost_air(&self) -> AirLedger {
        let mut ledger = AirLedger::default();
        if let Some((pf, vf)) = self.previous {
            for (j, &id) in pf.ids.iter().enumerate() {
                if self.frame.index_of(id).is_none() {
                    ledger.lost += vf.air[j] as f64;
                }
            }
        }
        ledger
    }

    /// Pass 1: droplets, concave and foam particles decide alone; concave
    /// particles absorb air (DESIGN.md §4). Bubbles decide in
    /// [`bubble_hops`](Self::bubble_hops).
    fn local_decisions(&self, carried: &[Carried], below: &[f32]) -> Vec<(Decision, f32)> {
        let Self {
            frame,
            kin,
            dt,
            radius,
            p,
            curvature_scale,
            planar,
            ..
        } = *self;
        let mu = &self.mu;
        map_indices(self.n, self.execution, |i| {
            let (state, air, time, lifetime) = carried[i];
            let v = frame.velocities[i];
            let speed = v.length();
            let neighbours = kin.neighbours.count(i);
            match state {
                Droplet => {
                    // A crest moves out of its own body, not with it (DESIGN.md
                    // §3): the motion relative to the neighbourhood must point
                    // outward, or the leading face of a falling blob would read
                    // as a crest.
                    let mut relative = v - kin.mean_velocity[i];
                    if planar {
                        relative.z = 0.0;
                    }
                    let crest = p.concave_enabled
                        && kin.surface[i]
                        && kin.curvature[i] * curvature_scale > p.kappa_star
                        && speed > p.crest_min_speed
                        && neighbours >= p.spray_neighbours as usize
                        && relative.dot(kin.unit_normal(i)) > 0.0
                        && relative.length() > p.crest_relative_speed
                        && mu[i] < p.crest_max_density;
                    (
                        if crest {
                            Decision::ToConcave
                        } else {
                            Decision::Stay
                        },
                        air,
                    )
                }
                Concave => {
                    let n_hat = kin.unit_normal(i);
                    let facing = if speed > 0.0 {
                        (v / speed).dot(n_hat).max(0.0)
                    } else {
                        0.0
                    };
                    let absorbed = p.air_absorption * facing * speed * dt / (2.0 * radius);
                    let air = (air + absorbed).min(p.air_max.max(air));
                    let decision = if time < p.min_life_concave {
                        Decision::Stay
                    } else if neighbours < p.spray_neighbours as usize {
                        Decision::Spray
                    } else if (kin.velocity_difference[i] < p.vdiff_threshold
                        && mu[i] > p.density_threshold)
                        || below[i] >= p.concave_submerged_time
                    {
                        // Entered dense, homogeneous water, or was carried under
                        // the water for t_sub.
                        if p.bubbles_enabled {
                            Decision::ToBubble
                        } else {
                            Decision::Dissolve
                        }
                    } else {
                        Decision::Stay
                    };
                    (decision, air)
                }
                Bubble | Foam if neighbours < p.spray_neighbours as usize => {
                    (Decision::SprayOut, air)
                }
                Foam => {
                    let burst = time >= p.min_life_foam && time >= lifetime;
                    (
                        if burst {
                            Decision::BurstFoam
                        } else {
                            Decision::Stay
                        },
                        air,
                    )
                }
                // Bubbles decide in pass 2.
                Bubble => (Decision::Stay, air),
            }
        })
    }

    /// Pass 2: bubbles pick the neighbour their air hops to (Eq. 1). A hop
    /// goes about one support radius, so a bubble would rise at a speed
    /// proportional to R: at a transfer frame the air makes as many hops in
    /// a row as the resolution scale R_ref/R gives (carried over from frame
    /// to frame), each from the last receiver towards its own target.
    /// Bubble air never goes to a concave particle, nor to foam that bursts
    /// now, nor to a bubble or foam particle that flies off as spray now.
    fn bubble_hops(
        &self,
        carried: &[Carried],
        first: &[(Decision, f32)],
        drawn: &CarriedBubbles,
    ) -> Vec<Decision> {
        let Self {
            frame_index,
            frame,
            kin,
            dt,
            radius,
            p,
            scale,
            planar,
            seed,
            ..
        } = *self;
        let gradual = p.bubble_travel_speed > 0.0;
        let ineligible: Vec<bool> = (0..self.n)
            .map(|i| {
                carried[i].0 == Concave
                    || (gradual && carried[i].0 == Bubble)
                    || matches!(
                        first[i].0,
                        Decision::ToConcave | Decision::BurstFoam | Decision::SprayOut
                    )
            })
            .collect();
        let g = Vec3::from_array(p.gravity);
        let interval = p.transfer_interval.max(1) as usize;
        let speed = p.bubble_travel_speed;
        let hops = if frame_index % interval == 0 {
            let k = (frame_index / interval) as f64;
            let s = f64::from(scale);
            ((k + 1.0) * s).floor() as i64 - (k * s).floor() as i64
        } else {
            0
        };
        map_indices(self.n, self.execution, |i| {
            let (state, _, time, _) = carried[i];
            // The minimum life holds the state (no foam, no burst before
            // it). With the gradual travel a hop is no change of state —
            // the bubble goes on, drawn where it was — so a bubble born at
            // an emitter sets off at once instead of resting there.
            let young = time < p.min_life_bubble;
            if state != Bubble
                || first[i].0 == Decision::SprayOut
                || (young && speed <= 0.0)
                || hops <= 0
                || bubbles::travelling(drawn.offset(i), speed, dt)
            {
                return Decision::Stay;
            }
            let mut f_d =
                -dt * p.buoyancy * g + p.drag * (kin.mean_velocity[i] - frame.velocities[i]);
            if p.transfer_jitter > 0.0 {
                f_d += p.transfer_jitter
                    * f_d.length()
                    * random::direction(seed, frame.ids[i], frame_index, planar);
            }
            let along = f_d.normalize_or_zero();
            // The neighbour of `c` nearest to its target, if the air gets on.
            let hop = |c: usize| {
                let x = frame.positions[c];
                let target = x + f_d;
                kin.neighbours
                    .of(c)
                    .filter(|&j| !ineligible[j] && j != i)
                    .min_by(|&a, &b| {
                        let da = (frame.positions[a] - target).length_squared();
                        let db = (frame.positions[b] - target).length_squared();
                        da.total_cmp(&db).then(frame.ids[a].cmp(&frame.ids[b]))
                    })
                    .filter(|&j| (frame.positions[j] - x).dot(along) > MIN_HOP_PROGRESS * radius)
            };
            // With the gradual travel the air does not hop onto another
            // bubble (one of the two drawn bubbles would vanish at once); a
            // bubble held up by others above it waits under the water.
            let held_up = || {
                gradual
                    && kin.neighbours.of(i).any(|j| {
                        j != i
                            && carried[j].0 == Bubble
                            && (frame.positions[j] - frame.positions[i]).dot(along)
                                > MIN_HOP_PROGRESS * radius
                    })
            };
            let Some(mut receiver) = hop(i) else {
                return if young || held_up() {
                    Decision::Stay
                } else if p.foam_enabled {
                    Decision::ToFoam
                } else {
                    Decision::BurstBubble
                };
            };
            for _ in 1..hops {
                match hop(receiver) {
                    Some(j) => receiver = j,
                    None => break,
                }
            }
            Decision::Transfer(receiver as u32)
        })
    }

    /// Applies the decisions: the new states, air and times, the air
    /// released into the ledger, and the bubble air that moves.
    fn apply(
        &self,
        carried: &[Carried],
        first: &[(Decision, f32)],
        bubble: &[Decision],
        below: Vec<f32>,
        ledger: &mut AirLedger,
    ) -> Applied {
        let Self {
            frame_index,
            frame,
            kin,
            p,
            seed,
            n,
            ..
        } = *self;
        let mut state = Vec::with_capacity(n);
        let mut air = Vec::with_capacity(n);
        let mut time_in_state = Vec::with_capacity(n);
        let mut foam_lifetime = Vec::with_capacity(n);
        let mut time_below_surface = below;
        let mut changes = StateChanges::default();
        let mut transfers: Vec<(i64, usize, usize)> = Vec::new();
        for i in 0..n {
            let (s0, air0, t0, life0) = carried[i];
            let (d1, air1) = first[i];
            let decision = if s0 == Bubble && d1 != Decision::SprayOut {
                bubble[i]
            } else {
                d1
            };
            let (s, a, t, life) = match decision {
                Decision::Stay => (s0, air1, t0, life0),
                Decision::ToConcave => {
                    time_below_surface[i] = 0.0;
                    (Concave, air1, 0.0, 0.0)
                }
                Decision::Spray => {
                    ledger.released_spray += air1 as f64;
                    (Droplet, 0.0, 0.0, 0.0)
                }
                Decision::Dissolve => {
                    ledger.released_dissolved += air1 as f64;
                    (Droplet, 0.0, 0.0, 0.0)
                }
                Decision::SprayOut => {
                    ledger.released_out_of_water += air1 as f64;
                    (Droplet, 0.0, 0.0, 0.0)
                }
                Decision::ToBubble => (Bubble, air1, 0.0, 0.0),
                Decision::Transfer(j) => {
                    transfers.push((frame.ids[i], i, j as usize));
                    // Air and time move with the bubble below.
                    (Droplet, air0, t0, 0.0)
                }
                Decision::ToFoam => {
                    let foam_neighbours = kin
                        .neighbours
                        .of(i)
                        .filter(|&j| carried[j].0 == Foam)
                        .count();
                    let u = random::unit(seed, frame.ids[i], frame_index, Purpose::FoamLifetime, 0);
                    let (lo, hi) = (
                        p.foam_lifetime_min.min(p.foam_lifetime_max),
                        p.foam_lifetime_max.max(p.foam_lifetime_min),
                    );
                    let lifetime =
                        (lo + (hi - lo) * u) * (1.0 + p.foam_crowd_bonus * foam_neighbours as f32);
                    (Foam, air1, 0.0, lifetime)
                }
                Decision::BurstBubble | Decision::BurstFoam => {
                    ledger.released_burst += air1 as f64;
                    (Droplet, 0.0, 0.0, 0.0)
                }
            };
            if s != s0 {
                changes.record(s0, s);
            }
            ledger.absorbed += (air1 - air0).max(0.0) as f64 * f64::from(s0 == Concave);
            state.push(s);
            air.push(a);
            time_in_state.push(t);
            foam_lifetime.push(life);
        }
        Applied {
            state,
            air,
            time_in_state,
            foam_lifetime,
            time_below_surface,
            changes,
            transfers,
        }
    }

    /// Air emitters turn droplets inside them into bubbles; returns each
    /// emitter's carry of fractional bubbles for the next frame.
    fn emit(&self, applied: &mut Applied, ledger: &mut AirLedger) -> Vec<f32> {
        let Self {
            frame_index,
            frame,
            previous,
            dt,
            p,
            emitters,
            n,
            emission_scale,
            seed,
            ..
        } = *self;
        let Applied {
            state,
            air,
            time_in_state,
            changes,
            ..
        } = applied;
        let time_now = frame.time;
        let mut emitter_carry: Vec<f32> = match previous {
            Some((_, vf)) if vf.emitter_carry.len() == emitters.len() => vf.emitter_carry.clone(),
            _ => vec![0.0; emitters.len()],
        };
        for (e_index, (emitter, carry)) in emitters.iter().zip(emitter_carry.iter_mut()).enumerate()
        {
            // With bubbles switched off there is nothing for an emitter to make.
            if !p.bubbles_enabled || !emitter.active_at(time_now) || frame_index == 0 {
                continue;
            }
            *carry += emitter.rate * emission_scale * dt;
            let mut candidates: Vec<usize> = (0..n)
                .filter(|&i| state[i] == Droplet && emitter.contains(frame.positions[i]))
                .collect();
            candidates.sort_unstable_by_key(|&i| frame.ids[i]);
            let mut emitted = 0u64;
            while *carry >= 1.0 && !candidates.is_empty() {
                let pick =
                    random::hash(seed, e_index as i64, frame_index, Purpose::Emitter, emitted)
                        as usize
                        % candidates.len();
                let i = candidates.swap_remove(pick);
                state[i] = Bubble;
                air[i] = emitter.air;
                time_in_state[i] = 0.0;
                ledger.emitted += emitter.air as f64;
                changes.emitted_bubbles += 1;
                *carry -= 1.0;
                emitted += 1;
            }
            // Nothing to turn into a bubble: do not build up a debt.
            *carry = carry.min(1.0);
        }
        emitter_carry
    }

    /// Body membership by neighbour count (in 3D a thin sheet's per area:
    /// [`body::with_sheets`]), raised near a body, smoothed by id over the
    /// frames (DESIGN.md §5, "Bodies and droplets").
    fn membership(&self) -> Vec<f32> {
        let Self {
            frame,
            kin,
            previous,
            dimension,
            p,
            execution,
            n,
            ..
        } = *self;
        let mut counted: Vec<f32> = map_indices(n, execution, |i| {
            body::membership(kin.neighbours.count(i), dimension, p.support_factor)
        });
        if dimension == Dimension::Three {
            counted = body::with_sheets(
                &frame.positions,
                &kin.neighbours,
                counted,
                kin.support,
                p.sheet_flatness,
                p.support_factor,
                execution,
            );
        }
        map_indices(n, execution, |i| {
            let near = kin.neighbours.of(i).map(|j| counted[j]).fold(0.0, f32::max);
            let now = body::with_neighbours(counted[i], near);
            let previous = previous.and_then(|(pf, vf)| {
                pf.index_of(frame.ids[i])
                    .and_then(|j| vf.body.get(j).copied())
            });
            body::smoothed(previous, now)
        })
    }
}

/// Bubble air hops one neighbour, in id order; what arrives this frame
/// does not hop again until the next.
fn move_bubble_air(applied: &mut Applied) {
    let Applied {
        state,
        air,
        time_in_state,
        changes,
        transfers,
        ..
    } = applied;
    transfers.sort_unstable_by_key(|t| t.0);
    let mut incoming: Vec<(usize, f32, f32)> = Vec::with_capacity(transfers.len());
    for &(_, i, j) in transfers.iter() {
        incoming.push((j, air[i], time_in_state[i]));
        air[i] = 0.0;
        time_in_state[i] = 0.0;
    }
    for (j, a, t) in incoming {
        match state[j] {
            Droplet => {
                state[j] = Bubble;
                air[j] = a;
                time_in_state[j] = t;
                changes.bubble_moves += 1;
            }
            Bubble => {
                air[j] += a;
                time_in_state[j] = time_in_state[j].max(t);
            }
            Foam => air[j] += a,
            Concave => unreachable!("bubble air never goes to a concave particle"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::{Attribute, Format, RawFrame};
    use crate::kinematics::KinematicsInput;

    const R: f32 = 0.0125;
    const RHO: f32 = 1000.0;
    const DT: f32 = 0.04;

    /// Particles on a square lattice of spacing 2R, lower corner at `origin`.
    fn lattice(origin: Vec3, nx: usize, ny: usize) -> Vec<Vec3> {
        let mut out = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                out.push(origin + Vec3::new(i as f32, j as f32, 0.0) * 2.0 * R);
            }
        }
        out
    }

    /// A 2D frame with ids 0, 1, ...
    fn frame(positions: &[Vec3], velocities: &[Vec3]) -> ParticleFrame {
        let ids: Vec<i64> = (0..positions.len() as i64).collect();
        let raw = RawFrame {
            format: Format::Bgeo,
            positions: positions.to_vec(),
            attributes: vec![
                Attribute::int("id", 1, ids),
                Attribute::float(
                    "velocity",
                    3,
                    velocities.iter().flat_map(|v| v.to_array()).collect(),
                ),
            ],
        };
        ParticleFrame::from_raw(&raw, 0, 0.0, Dimension::Two).unwrap()
    }

    fn kinematics(frame: &ParticleFrame, p: &Params) -> Kinematics {
        Kinematics::compute_sequential(
            KinematicsInput {
                positions: &frame.positions,
                velocities: &frame.velocities,
                dimension: Dimension::Two,
                radius: R,
                rest_density: RHO,
                masses: None,
            },
            &p.kinematics(),
        )
    }

    fn run(
        frame_index: usize,
        frame: &ParticleFrame,
        kin: &Kinematics,
        previous: Option<(&ParticleFrame, &VisualFrame)>,
        p: &Params,
    ) -> VisualFrame {
        step(StepInput {
            frame_index,
            frame,
            kinematics: kin,
            previous,
            dt: DT,
            radius: R,
            rest_density: RHO,
            dimension: Dimension::Two,
            params: p,
            emitters: &[],
            execution: Execution::Sequential,
        })
    }

    /// A visual frame of droplets, settled (1 s in state), with no air.
    fn droplets(n: usize) -> VisualFrame {
        let mut v = VisualFrame::settled(vec![Droplet; n], vec![0.0; n]);
        v.foam_lifetime.fill(0.0);
        v
    }

    fn balanced(now: &VisualFrame, previous_total: f64) -> bool {
        (now.ledger.total - now.ledger.expected_total(previous_total)).abs() < 1e-6
            && (now.ledger.total - now.total_air()).abs() < 1e-6
    }

    /// Crest candidates by the curvature test alone (Ihmsen's).
    fn curvature_crests(frame: &ParticleFrame, kin: &Kinematics, p: &Params) -> Vec<usize> {
        (0..frame.len())
            .filter(|&i| {
                kin.surface[i]
                    && kin.curvature[i] * p.resolution_scale(R).powi(2) > p.kappa_star
                    && frame.velocities[i].length() > p.crest_min_speed
                    && kin.neighbours.count(i) >= p.spray_neighbours as usize
            })
            .collect()
    }

    /// The jittered block of the falling-block test with one particle of
    /// its leading face (a curvature crest) moving out of it: positions,
    /// velocities, that particle.
    fn block_with_a_particle_leaving(p: &Params) -> (Vec<Vec3>, Vec<Vec3>, usize) {
        let positions = jittered(lattice(Vec3::ZERO, 16, 10), 0.3);
        let mut velocities = vec![Vec3::new(0.0, -2.0, 0.0); positions.len()];
        let f = frame(&positions, &velocities);
        let i = curvature_crests(&f, &kinematics(&f, p), p)[0];
        velocities[i] = Vec3::new(0.0, -2.6, 0.0);
        (positions, velocities, i)
    }

    #[test]
    fn a_falling_block_is_no_crest_but_a_particle_leaving_its_body_is() {
        let p = Params::defaults(Dimension::Two);
        // Jittered like simulated particles: a perfect lattice has no
        // curvature above κ* at all.
        let positions = jittered(lattice(Vec3::ZERO, 16, 10), 0.3);
        let mut velocities = vec![Vec3::new(0.0, -2.0, 0.0); positions.len()];
        let f = frame(&positions, &velocities);
        let kin = kinematics(&f, &p);
        let candidates = curvature_crests(&f, &kin, &p);
        assert!(
            !candidates.is_empty(),
            "the leading face of the block should pass the curvature test"
        );
        let v = run(0, &f, &kin, None, &p);
        assert_eq!(
            v.counts()[Concave.index()],
            0,
            "a falling block has no crest"
        );
        assert_eq!(v.changes.count(Droplet, Concave), 0);

        // One particle of the leading face moves out of the block.
        let i = candidates[0];
        velocities[i] = Vec3::new(0.0, -2.6, 0.0);
        let f = frame(&positions, &velocities);
        let kin = kinematics(&f, &p);
        assert!(kin.curvature[i] > p.kappa_star);
        let v = run(0, &f, &kin, None, &p);
        assert_eq!(v.state[i], Concave, "moving out of its body, it is a crest");
        assert_eq!(v.counts()[Concave.index()], 1);
        // ... unless the relative speed threshold is above its relative speed.
        let relative = (f.velocities[i] - kin.mean_velocity[i]).length();
        let mut strict = p.clone();
        strict.crest_relative_speed = relative + 0.01;
        let v = run(0, &f, &kin, None, &strict);
        assert_eq!(v.counts()[Concave.index()], 0);
        // Moving into its body (slower than the block) is no crest either.
        velocities[i] = Vec3::new(0.0, -1.4, 0.0);
        let f = frame(&positions, &velocities);
        let kin = kinematics(&f, &p);
        assert!(kin.curvature[i] > p.kappa_star);
        let v = run(0, &f, &kin, None, &p);
        assert_eq!(v.state[i], Droplet);
    }

    #[test]
    fn bubbles_and_foam_flying_off_as_spray_become_droplets_and_release_their_air() {
        let mut p = Params::defaults(Dimension::Two);
        p.transfer_jitter = 0.0;
        let mut positions = lattice(Vec3::ZERO, 20, 8);
        let top = 7 * 20;
        // A bubble on the pool's top row; a foam particle just above it,
        // whose only neighbour is that bubble; a lone bubble far away.
        let b = top + 10;
        let s = positions.len();
        positions.push(positions[b] + Vec3::new(0.0, 3.5 * R, 0.0));
        let q = positions.len();
        positions.push(Vec3::new(2.0, 0.5, 0.0));
        let velocities = vec![Vec3::ZERO; positions.len()];
        let f = frame(&positions, &velocities);
        let kin = kinematics(&f, &p);
        assert_eq!(kin.neighbours.count(s), 1);
        assert_eq!(kin.neighbours.count(q), 0);
        assert!(kin.neighbours.of(b).any(|j| j == s));

        let mut before = droplets(positions.len());
        before.state[b] = Bubble;
        before.air[b] = 0.5;
        // Just entered their states: the spray edge does not wait.
        before.state[s] = Foam;
        before.air[s] = 0.3;
        before.time_in_state[s] = 0.0;
        before.foam_lifetime[s] = 3.0;
        before.state[q] = Bubble;
        before.air[q] = 0.7;
        before.time_in_state[q] = 0.0;
        before.ledger.total = before.total_air();

        let now = run(1, &f, &kin, Some((&f, &before)), &p);
        assert_eq!(now.state[s], Droplet);
        assert_eq!(now.state[q], Droplet);
        assert_eq!((now.air[s], now.air[q]), (0.0, 0.0));
        assert!((now.ledger.released_out_of_water - 1.0).abs() < 1e-6);
        assert_eq!(now.ledger.released_burst, 0.0);
        assert_eq!(now.changes.count(Foam, Droplet), 1);
        assert_eq!(now.changes.count(Bubble, Droplet), 1);
        // The bubble below would have hopped up to the foam particle; that
        // leaves now, so the bubble is at the surface and turns to foam.
        assert_eq!(now.state[b], Foam);
        assert_eq!(now.air[b], 0.5);
        assert_eq!(now.changes.count(Bubble, Foam), 1);
        assert!(balanced(&now, before.ledger.total));
        assert!((now.ledger.total - 0.5).abs() < 1e-6);

        // A pair of bubbles flying off together: neither passes air on.
        let pair = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 2.0 * R, 0.0)];
        let f = frame(&pair, &[Vec3::ZERO; 2]);
        let kin = kinematics(&f, &p);
        let mut before = droplets(2);
        before.state = vec![Bubble; 2];
        before.air = vec![0.25, 0.5];
        before.ledger.total = 0.75;
        let now = run(1, &f, &kin, Some((&f, &before)), &p);
        assert_eq!(now.state, vec![Droplet; 2]);
        assert_eq!(now.changes.count(Bubble, Droplet), 2);
        assert_eq!(now.changes.bubble_moves, 0);
        assert!((now.ledger.released_out_of_water - 0.75).abs() < 1e-6);
        assert!(balanced(&now, 0.75));
        assert_eq!(now.ledger.total, 0.0);
    }

    /// Steps a still pool with one concave particle deep inside and one on
    /// its top row until the deep one leaves the concave state; returns the
    /// frame at which it did and the frames.
    fn submerge(p: &Params, frames: usize) -> (usize, usize, Vec<VisualFrame>) {
        let positions = lattice(Vec3::ZERO, 20, 12);
        let f = frame(&positions, &vec![Vec3::ZERO; positions.len()]);
        let kin = kinematics(&f, p);
        let deep = 5 * 20 + 10;
        let top = 11 * 20 + 10;
        assert!(!kin.surface[deep] && kin.surface[top]);
        let mut v = droplets(positions.len());
        for i in [deep, top] {
            v.state[i] = Concave;
            v.air[i] = 0.5;
        }
        v.ledger.total = v.total_air();
        let mut out = vec![v];
        for k in 1..=frames {
            let now = run(k, &f, &kin, Some((&f, &out[k - 1])), p);
            assert!(balanced(&now, out[k - 1].ledger.total), "frame {k}");
            out.push(now);
        }
        (deep, top, out)
    }

    #[test]
    fn a_concave_particle_carried_under_the_water_becomes_a_bubble_after_t_sub() {
        let mut p = Params::defaults(Dimension::Two);
        // Whatever its v_diff: the v_diff test alone never fires.
        p.vdiff_threshold = 0.0;
        let t_sub = p.concave_submerged_time;
        let (deep, top, frames) = submerge(&p, 12);
        let left = (1..frames.len())
            .find(|&k| frames[k].state[deep] != Concave)
            .expect("the submerged concave particle leaves the concave state");
        assert_eq!(frames[left].state[deep], Bubble);
        assert_eq!(frames[left].air[deep], 0.5);
        assert_eq!(frames[left].changes.count(Concave, Bubble), 1);
        // It waited t_sub below the surface, and not a frame longer.
        assert!(frames[left - 1].time_below_surface[deep] < t_sub);
        assert!(left as f32 * DT >= t_sub - 1e-5);
        assert!(((left - 1) as f32 * DT) < t_sub);
        // The one at the surface stays concave.
        assert!(frames.iter().all(|v| v.state[top] == Concave));
        assert!(frames.iter().all(|v| v.time_below_surface[top] == 0.0));

        // A long t_sub keeps it concave.
        let mut patient = p.clone();
        patient.concave_submerged_time = 10.0;
        let (deep, _, frames) = submerge(&patient, 12);
        assert!(frames.iter().all(|v| v.state[deep] == Concave));

        // With bubbles off it releases its air and becomes a droplet.
        let mut no_bubbles = p.clone();
        no_bubbles.bubbles_enabled = false;
        let (deep, _, frames) = submerge(&no_bubbles, 12);
        let k = (1..frames.len())
            .find(|&k| frames[k].state[deep] != Concave)
            .unwrap();
        assert_eq!(k, left);
        assert_eq!(frames[k].state[deep], Droplet);
        assert_eq!(frames[k].air[deep], 0.0);
        assert!((frames[k].ledger.released_dissolved - 0.5).abs() < 1e-6);
        assert_eq!(frames[k].changes.count(Concave, Droplet), 1);
    }

    #[test]
    fn a_crest_in_a_full_neighbourhood_is_no_crest() {
        // The particle leaving the falling block's face is a crest at the
        // density the kinematics give it (the face misses neighbours) ...
        let p = Params::defaults(Dimension::Two);
        let (positions, velocities, i) = block_with_a_particle_leaving(&p);
        let f = frame(&positions, &velocities);
        let kin = kinematics(&f, &p);
        assert!(kin.density[i] / RHO < p.crest_max_density);
        assert_eq!(run(0, &f, &kin, None, &p).state[i], Concave);
        // ... but not where the simulation says its neighbourhood is full
        // (μ from the file's densities): its long normal comes from a gap
        // inside the water, as along a collapsing dam's shear band.
        let mut raw = RawFrame {
            format: Format::Bgeo,
            positions: positions.clone(),
            attributes: vec![
                Attribute::int("id", 1, (0..positions.len() as i64).collect()),
                Attribute::float(
                    "velocity",
                    3,
                    velocities.iter().flat_map(|v| v.to_array()).collect(),
                ),
            ],
        };
        let mut density = vec![0.7 * RHO; positions.len()];
        density[i] = p.crest_max_density * RHO;
        raw.attributes.push(Attribute::float("density", 1, density));
        let full = ParticleFrame::from_raw(&raw, 0, 0.0, Dimension::Two).unwrap();
        assert_eq!(run(0, &full, &kin, None, &p).state[i], Droplet);
        let mut lax = p.clone();
        lax.crest_max_density = 2.0;
        assert_eq!(run(0, &full, &kin, None, &lax).state[i], Concave);
    }

    #[test]
    fn kappa_star_is_a_curvature_radius_in_metres() {
        // The same particles twice as fine (R_ref = 2R: the simulation's
        // radius is half the reference) curve twice as tightly in metres
        // as their κ says at R_ref: κ counts four times.
        let p = Params::defaults(Dimension::Two);
        assert_eq!(p.resolution_scale(R), 1.0);
        let (positions, velocities, i) = block_with_a_particle_leaving(&p);
        let f = frame(&positions, &velocities);
        let kin = kinematics(&f, &p);
        let mut coarse = p.clone();
        coarse.kappa_star = 1.5 * kin.curvature[i];
        assert_eq!(run(0, &f, &kin, None, &coarse).state[i], Droplet);
        let mut fine = coarse.clone();
        fine.reference_radius = 2.0 * R;
        assert_eq!(run(0, &f, &kin, None, &fine).state[i], Concave);
        // Off, κ is compared raw.
        let mut raw = fine.clone();
        raw.reference_radius = 0.0;
        assert_eq!(run(0, &f, &kin, None, &raw).state[i], Droplet);
    }

    #[test]
    fn bubbles_rise_as_far_per_second_at_every_resolution() {
        // A still pool, a bubble near its bottom. With R_ref = R its air
        // hops once per frame; with R_ref = 2R (the particles are half the
        // reference) it makes two hops in a row, and rises twice as far in
        // units of R: as far in metres as particles of the reference size.
        let mut p = Params::defaults(Dimension::Two);
        p.transfer_jitter = 0.0;
        let positions = lattice(Vec3::ZERO, 20, 16);
        let f = frame(&positions, &vec![Vec3::ZERO; positions.len()]);
        let kin = kinematics(&f, &p);
        let b = 20 + 10;
        let mut before = droplets(positions.len());
        before.state[b] = Bubble;
        before.air[b] = 0.5;
        before.ledger.total = 0.5;
        let rise = |p: &Params| {
            let now = run(1, &f, &kin, Some((&f, &before)), p);
            assert!(balanced(&now, 0.5));
            assert_eq!(now.counts()[Bubble.index()], 1);
            let j = (0..positions.len())
                .find(|&j| now.state[j] == Bubble)
                .unwrap();
            assert_eq!(now.air[j], 0.5);
            (positions[j].y - positions[b].y) / R
        };
        let one = rise(&p);
        assert!(one >= 1.9, "one hop rises {one} R");
        let mut fine = p.clone();
        fine.reference_radius = 2.0 * R;
        let two = rise(&fine);
        assert!((two - 2.0 * one).abs() < 0.5, "{two} R vs {one} R");
        // Coarser than the reference: every other frame (scale ½).
        let mut coarse = p.clone();
        coarse.reference_radius = 0.5 * R;
        let moved: Vec<bool> = (1..5)
            .map(|k| {
                let now = run(k, &f, &kin, Some((&f, &before)), &coarse);
                now.state[b] != Bubble
            })
            .collect();
        assert_eq!(moved.iter().filter(|&&m| m).count(), 2, "{moved:?}");
    }

    /// Moves each particle by up to `amount` R in x and y (deterministic).
    fn jittered(mut positions: Vec<Vec3>, amount: f32) -> Vec<Vec3> {
        for (i, q) in positions.iter_mut().enumerate() {
            let u = random::unit(7, i as i64, 0, Purpose::FoamLifetime, 0);
            let w = random::unit(7, i as i64, 0, Purpose::FoamLifetime, 1);
            *q += Vec3::new(2.0 * u - 1.0, 2.0 * w - 1.0, 0.0) * amount * R;
        }
        positions
    }

    #[test]
    fn heap_bytes_counts_every_per_particle_vector() {
        let v = droplets(10);
        assert_eq!(v.heap_bytes(), 10 * (1 + 5 * 4));
    }
}
