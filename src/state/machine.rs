//! One step of the effect state machine: from the visual state of the
//! previous frame and the kinematics of this one to this frame's state.
//!
//! Decisions are taken in parallel from the state at the start of the frame;
//! air transfers are then applied in particle-id order, so the result is the
//! same on any number of threads.

use glam::Vec3;

use super::body;
use super::random::{self, Purpose};
use super::{AirLedger, ParticleState, StateChanges, VisualFrame};
use crate::kinematics::Kinematics;
use crate::kinematics::grid::{Execution, map_indices};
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

/// Computes this frame's visual state.
pub fn step(input: StepInput) -> VisualFrame {
    let StepInput {
        frame_index,
        frame,
        kinematics: kin,
        previous,
        dt,
        radius,
        rest_density,
        dimension,
        params: p,
        emitters,
        execution,
    } = input;
    let n = frame.len();
    let planar = dimension == Dimension::Two;
    let seed = p.seed as u64;

    // Carry each particle's state over by id; new particles start as droplets.
    let carried: Vec<(ParticleState, f32, f32, f32)> = map_indices(n, execution, |i| {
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
    });
    let mut ledger = AirLedger::default();
    if let Some((pf, vf)) = previous {
        for (j, &id) in pf.ids.iter().enumerate() {
            if frame.index_of(id).is_none() {
                ledger.lost += vf.air[j] as f64;
            }
        }
    }
    let mu: Vec<f32> = match &frame.densities {
        Some(d) => d.iter().map(|&r| r / rest_density).collect(),
        None => kin.density.iter().map(|&r| r / rest_density).collect(),
    };

    // Pass 1: droplets, concave and foam decide alone; concave particles absorb.
    let first: Vec<(Decision, f32)> = map_indices(n, execution, |i| {
        let (state, air, time, lifetime) = carried[i];
        let v = frame.velocities[i];
        let speed = v.length();
        let neighbours = kin.neighbours.count(i);
        match state {
            Droplet => {
                let crest = p.concave_enabled
                    && kin.surface[i]
                    && kin.curvature[i] > p.kappa_star
                    && speed > p.crest_min_speed
                    && neighbours >= p.spray_neighbours as usize;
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
                } else if kin.velocity_difference[i] < p.vdiff_threshold
                    && mu[i] > p.density_threshold
                {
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
            Bubble => (Decision::Stay, air),
        }
    });
    // Bubble air never goes to a concave particle, nor to foam that bursts now.
    let ineligible: Vec<bool> = (0..n)
        .map(|i| {
            carried[i].0 == Concave
                || matches!(first[i].0, Decision::ToConcave | Decision::BurstFoam)
        })
        .collect();

    // Pass 2: bubbles pick the neighbour their air hops to (Eq. 1).
    let g = Vec3::from_array(p.gravity);
    let hop_frame = frame_index % p.transfer_interval.max(1) as usize == 0;
    let bubble: Vec<Decision> = map_indices(n, execution, |i| {
        let (state, _, time, _) = carried[i];
        if state != Bubble || time < p.min_life_bubble || !hop_frame {
            return Decision::Stay;
        }
        let x = frame.positions[i];
        let mut f_d = -dt * p.buoyancy * g + p.drag * (kin.mean_velocity[i] - frame.velocities[i]);
        if p.transfer_jitter > 0.0 {
            f_d += p.transfer_jitter
                * f_d.length()
                * random::direction(seed, frame.ids[i], frame_index, planar);
        }
        let target = x + f_d;
        let best = kin
            .neighbours
            .of(i)
            .filter(|&j| !ineligible[j])
            .min_by(|&a, &b| {
                let da = (frame.positions[a] - target).length_squared();
                let db = (frame.positions[b] - target).length_squared();
                da.total_cmp(&db).then(frame.ids[a].cmp(&frame.ids[b]))
            });
        let along = f_d.normalize_or_zero();
        match best {
            Some(j) if (frame.positions[j] - x).dot(along) > MIN_HOP_PROGRESS * radius => {
                Decision::Transfer(j as u32)
            }
            _ if p.foam_enabled => Decision::ToFoam,
            _ => Decision::BurstBubble,
        }
    });

    // Apply.
    let mut state = Vec::with_capacity(n);
    let mut air = Vec::with_capacity(n);
    let mut time_in_state = Vec::with_capacity(n);
    let mut foam_lifetime = Vec::with_capacity(n);
    let mut changes = StateChanges::default();
    let mut transfers: Vec<(i64, usize, usize)> = Vec::new();
    for i in 0..n {
        let (s0, air0, t0, life0) = carried[i];
        let (d1, air1) = first[i];
        let decision = if s0 == Bubble { bubble[i] } else { d1 };
        let (s, a, t, life) = match decision {
            Decision::Stay => (s0, air1, t0, life0),
            Decision::ToConcave => (Concave, air1, 0.0, 0.0),
            Decision::Spray => {
                ledger.released_spray += air1 as f64;
                (Droplet, 0.0, 0.0, 0.0)
            }
            Decision::Dissolve => {
                ledger.released_dissolved += air1 as f64;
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

    // Bubble air hops one neighbour, in id order; what arrives this frame
    // does not hop again until the next.
    transfers.sort_unstable_by_key(|t| t.0);
    let mut incoming: Vec<(usize, f32, f32)> = Vec::with_capacity(transfers.len());
    for &(_, i, j) in &transfers {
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

    // Air emitters turn droplets inside them into bubbles.
    let time_now = frame.time;
    let mut emitter_carry: Vec<f32> = match previous {
        Some((_, vf)) if vf.emitter_carry.len() == emitters.len() => vf.emitter_carry.clone(),
        _ => vec![0.0; emitters.len()],
    };
    for (e_index, (emitter, carry)) in emitters.iter().zip(emitter_carry.iter_mut()).enumerate() {
        if !emitter.active_at(time_now) || frame_index == 0 {
            continue;
        }
        *carry += emitter.rate * dt;
        let mut candidates: Vec<usize> = (0..n)
            .filter(|&i| state[i] == Droplet && emitter.contains(frame.positions[i]))
            .collect();
        candidates.sort_unstable_by_key(|&i| frame.ids[i]);
        let mut emitted = 0u64;
        while *carry >= 1.0 && !candidates.is_empty() {
            let pick = random::hash(seed, e_index as i64, frame_index, Purpose::Emitter, emitted)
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

    // Body membership by neighbour count, smoothed by id over the frames.
    let body: Vec<f32> = map_indices(n, execution, |i| {
        let now = body::membership(kin.neighbours.count(i), dimension, p.support_factor);
        let previous = previous.and_then(|(pf, vf)| {
            pf.index_of(frame.ids[i])
                .and_then(|j| vf.body.get(j).copied())
        });
        body::smoothed(previous, now)
    });

    ledger.total = air.iter().map(|&a| a as f64).sum();
    VisualFrame {
        state,
        air,
        time_in_state,
        foam_lifetime,
        mu,
        body,
        emitter_carry,
        ledger,
        changes,
    }
}
