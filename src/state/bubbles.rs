//! Drawn bubbles (DESIGN.md §4, "Bubbles that move like bubbles"): the air
//! of a bubble particle followed as one bubble from its birth to its end,
//! and the point it is drawn at.
//!
//! The state machine moves a bubble's air from particle to particle (Eq. 1):
//! a hop goes about one support radius, so a bubble drawn at the particle
//! that carries its air jumps by 2–4 R at every hop and rests between hops
//! — with large particles it moves in jerks, and where the air keeps going
//! back and forth between two resting particles it looks stuck. Here each
//! bubble keeps an identity (its birth frame and the id of the particle it
//! was born on) and a *drawn centre*, stored as an offset from its carrier.
//! At a hop the drawn centre stays where it was and the offset takes up the
//! hop; then the drawn centre travels to its carrier at the travel speed
//! (`bubble_travel_speed`, relative to the water, which carries both),
//! steering its velocity towards the carrier a part at a time, so it turns
//! corners of its path in a curve rather than a kink; the air hops on once
//! the drawn bubble is within two frames' travel of it, so it never stops. The air, the
//! states and the ledger are the machine's; only where the bubble is drawn
//! and when its air may hop change. A travel speed of 0 is the paper's:
//! hops whenever Eq. 1 asks, drawn at the carrier.
//!
//! Merging bubbles (two airs reaching one particle) go on as the larger
//! one; the smaller ends there. Every end is recorded with its kind and
//! where it was drawn, for `kanagawa stats --bubbles`; a bubble that
//! reached the surface leaves a [`Pop`] there, which the shapes draw for a
//! few frames (a ring that widens and fades, a puff of foam, or both).

use glam::Vec3;

use crate::sequence::ParticleFrame;

use super::ParticleState;

/// A bubble of the visual state: whose air it is and where it is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawnBubble {
    /// Index of the particle carrying its air in this frame.
    pub carrier: u32,
    /// Its identity: the frame index it was born at and the id of the
    /// particle it was born on.
    pub born_frame: u32,
    pub born_id: i64,
    /// The drawn centre minus the carrier's position.
    pub offset: Vec3,
    /// The drawn centre's velocity relative to the water.
    pub velocity: Vec3,
}

impl DrawnBubble {
    /// The identity, as one ordered key.
    pub fn identity(&self) -> (u32, i64) {
        (self.born_frame, self.born_id)
    }
}

/// How a bubble ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum BubbleEndKind {
    /// Reached the surface: its air became foam, joined foam, or burst
    /// (foam off).
    Surface = 0,
    /// Its air joined a larger bubble's.
    Merged = 1,
    /// Its water flew off as spray (out of the water no air survives).
    Spray = 2,
    /// Its carrier left the simulation.
    Lost = 3,
}

impl BubbleEndKind {
    pub const ALL: [BubbleEndKind; 4] = [
        BubbleEndKind::Surface,
        BubbleEndKind::Merged,
        BubbleEndKind::Spray,
        BubbleEndKind::Lost,
    ];
    pub fn name(self) -> &'static str {
        match self {
            BubbleEndKind::Surface => "surface",
            BubbleEndKind::Merged => "merged",
            BubbleEndKind::Spray => "spray",
            BubbleEndKind::Lost => "left",
        }
    }
}

/// A bubble that ended in this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndedBubble {
    pub born_frame: u32,
    pub born_id: i64,
    pub kind: BubbleEndKind,
    /// Id of the particle that carried its air when it ended.
    pub particle: i64,
    /// Where it was drawn when it ended (its carrier's position this frame,
    /// or the last one it had, plus its offset).
    pub centre: Vec3,
    /// Its air when it ended.
    pub air: f32,
}

/// What became of a bubble particle's air this frame (the machine's
/// decision for a particle that was a bubble).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AirFate {
    /// It stays on the particle.
    Stays,
    /// It moved to the particle of this index.
    Moved(usize),
    /// It reached the surface (foam or burst).
    Surface,
    /// It flew off as spray.
    Spray,
}

/// The drawn bubbles of the previous frame, on this frame's particles.
#[derive(Debug, Default)]
pub struct CarriedBubbles {
    /// (this frame's index of the carrier, the bubble), by index.
    pub on: Vec<(usize, DrawnBubble)>,
    /// Those whose carrier left the simulation, ended.
    pub ended: Vec<EndedBubble>,
}

impl CarriedBubbles {
    /// The offset of the carried bubble on particle `i` (zero if none).
    pub fn offset(&self, i: usize) -> Vec3 {
        match self.on.binary_search_by_key(&i, |&(k, _)| k) {
            Ok(k) => self.on[k].1.offset,
            Err(_) => Vec3::ZERO,
        }
    }
}

/// The previous frame's drawn bubbles carried onto this frame's particles by id.
pub fn carry(
    previous: Option<(&ParticleFrame, &[DrawnBubble])>,
    frame: &ParticleFrame,
) -> CarriedBubbles {
    let Some((pf, bubbles)) = previous else {
        return CarriedBubbles::default();
    };
    let mut carried = CarriedBubbles::default();
    for b in bubbles {
        let c = b.carrier as usize;
        match frame.index_of(pf.ids[c]) {
            Some(i) => carried.on.push((i, *b)),
            None => carried.ended.push(EndedBubble {
                born_frame: b.born_frame,
                born_id: b.born_id,
                kind: BubbleEndKind::Lost,
                particle: pf.ids[c],
                centre: pf.positions[c] + b.offset,
                air: 0.0,
            }),
        }
    }
    carried.on.sort_unstable_by_key(|&(i, _)| i);
    carried
}

/// This frame's drawn bubbles and the bubbles that ended in it.
pub struct Followed {
    pub bubbles: Vec<DrawnBubble>,
    pub ended: Vec<EndedBubble>,
}

/// Follows the carried bubbles through this frame's air moves.
///
/// `fate(i)` says what became of the air of carried bubble particle `i`
/// and how much air it had before it moved, `state` is every
/// particle's state after the moves (and the emitters); a drawn bubble
/// travels to its carrier at `speed` for `dt` (speed 0: drawn at the
/// carrier).
pub fn follow(
    carried: CarriedBubbles,
    frame: &ParticleFrame,
    frame_index: usize,
    fate: impl Fn(usize) -> (AirFate, f32),
    state: &[ParticleState],
    speed: f32,
    dt: f32,
) -> Followed {
    // Candidates for each receiving particle: (receiver, air, bubble with
    // its drawn centre as the offset from the receiver).
    let CarriedBubbles { on, mut ended } = carried;
    let mut arriving: Vec<(usize, f32, DrawnBubble)> = Vec::with_capacity(on.len());
    for (i, b) in on {
        let centre = frame.positions[i] + b.offset;
        let (fate, air) = fate(i);
        let end = |kind| EndedBubble {
            born_frame: b.born_frame,
            born_id: b.born_id,
            kind,
            particle: frame.ids[i],
            centre,
            air,
        };
        let receiver = match fate {
            AirFate::Stays => i,
            AirFate::Moved(j) => j,
            AirFate::Surface => {
                ended.push(end(BubbleEndKind::Surface));
                continue;
            }
            AirFate::Spray => {
                ended.push(end(BubbleEndKind::Spray));
                continue;
            }
        };
        if state[receiver] != ParticleState::Bubble {
            // Its air joined foam: it reached the surface.
            ended.push(end(BubbleEndKind::Surface));
            continue;
        }
        arriving.push((
            receiver,
            air,
            DrawnBubble {
                carrier: receiver as u32,
                offset: centre - frame.positions[receiver],
                ..b
            },
        ));
    }
    // The largest air on a particle goes on (ties: the older bubble); the
    // others merge into it.
    arriving.sort_unstable_by(|a, b| {
        a.0.cmp(&b.0)
            .then(b.1.total_cmp(&a.1))
            .then(a.2.identity().cmp(&b.2.identity()))
    });
    let mut bubbles: Vec<DrawnBubble> = Vec::with_capacity(arriving.len());
    for (receiver, air, b) in arriving {
        if bubbles
            .last()
            .is_some_and(|l| l.carrier as usize == receiver)
        {
            ended.push(EndedBubble {
                born_frame: b.born_frame,
                born_id: b.born_id,
                kind: BubbleEndKind::Merged,
                particle: frame.ids[receiver],
                centre: frame.positions[receiver] + b.offset,
                air,
            });
        } else {
            bubbles.push(b);
        }
    }
    // Bubbles born in this frame (a concave particle under the water, an
    // emitter) are drawn at their particle.
    let mut born = Vec::new();
    let mut next = bubbles.iter().map(|b| b.carrier as usize).peekable();
    for (i, s) in state.iter().enumerate() {
        if *s != ParticleState::Bubble {
            continue;
        }
        while next.peek().is_some_and(|&c| c < i) {
            next.next();
        }
        if next.peek() == Some(&i) {
            continue;
        }
        born.push(DrawnBubble {
            carrier: i as u32,
            born_frame: frame_index as u32,
            born_id: frame.ids[i],
            offset: Vec3::ZERO,
            velocity: Vec3::ZERO,
        });
    }
    bubbles.extend(born);
    bubbles.sort_unstable_by_key(|b| b.carrier);
    for b in &mut bubbles {
        travel(b, speed, dt);
    }
    ended.sort_unstable_by_key(|e| (e.born_frame, e.born_id));
    Followed { bubbles, ended }
}

/// How long a pop is kept in the visual state (s): the longest a pop is
/// drawn (`pop_duration` goes up to this).
pub const POP_KEPT: f32 = 1.0;

/// Where a bubble reached the surface, kept for [`POP_KEPT`] so the
/// shapes can draw its pop (a widening ring, a puff of foam) for a few
/// frames; it moves with the water of the particle that carried it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pop {
    /// The bubble's identity.
    pub born_frame: u32,
    pub born_id: i64,
    /// Id of the particle its air reached the surface on.
    pub particle: i64,
    /// Where the bubble was drawn then, from that particle.
    pub offset: Vec3,
    /// Seconds since it reached the surface (0 in that frame).
    pub age: f32,
    /// Its air.
    pub air: f32,
}

/// This frame's pops: the previous frame's, `dt` older while younger than
/// [`POP_KEPT`] and on particles still in the simulation, and one for
/// every bubble that reached the surface in this frame (`ended`).
pub fn pops(
    previous: Option<(&ParticleFrame, &[Pop])>,
    frame: &ParticleFrame,
    ended: &[EndedBubble],
    dt: f32,
) -> Vec<Pop> {
    let mut out: Vec<Pop> = match previous {
        Some((_, pops)) => pops
            .iter()
            .filter(|p| p.age + dt < POP_KEPT && frame.index_of(p.particle).is_some())
            .map(|p| Pop {
                age: p.age + dt,
                ..*p
            })
            .collect(),
        None => Vec::new(),
    };
    for e in ended {
        if e.kind != BubbleEndKind::Surface {
            continue;
        }
        let Some(i) = frame.index_of(e.particle) else {
            continue;
        };
        out.push(Pop {
            born_frame: e.born_frame,
            born_id: e.born_id,
            particle: e.particle,
            offset: e.centre - frame.positions[i],
            age: 0.0,
            air: e.air,
        });
    }
    out
}

/// Share of the way from its velocity to the one towards its carrier a
/// drawn bubble steers in a frame: a full turn takes about three frames.
pub const STEER: f32 = 0.35;

/// The air of a bubble whose drawn centre is within this many frames'
/// travel of its carrier may hop on.
pub const LEAD_FRAMES: f32 = 2.0;

/// Moves a drawn bubble towards its carrier for `dt` at most at `speed`
/// (relative to the water), steering its velocity ([`STEER`]); never past
/// the carrier. Speed 0: at the carrier.
pub fn travel(b: &mut DrawnBubble, speed: f32, dt: f32) {
    if speed <= 0.0 || dt <= 0.0 {
        b.offset = Vec3::ZERO;
        b.velocity = Vec3::ZERO;
        return;
    }
    let to = -b.offset;
    let d = to.length();
    let wanted = if d > 0.0 {
        to * (speed.min(d / dt) / d)
    } else {
        Vec3::ZERO
    };
    let mut v = b.velocity + (wanted - b.velocity) * STEER;
    let s = v.length();
    if s > speed {
        v *= speed / s;
    }
    if (v * dt).length() >= d {
        // It arrives.
        b.velocity = to / dt;
        b.offset = Vec3::ZERO;
        return;
    }
    b.velocity = v;
    b.offset += v * dt;
}

/// True while the drawn bubble with this offset is farther from its
/// carrier than [`LEAD_FRAMES`] of travel at `speed` for `dt`: its air waits.
pub fn travelling(offset: Vec3, speed: f32, dt: f32) -> bool {
    speed > 0.0 && offset.length() > LEAD_FRAMES * speed * dt
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(positions: &[Vec3], ids: &[i64]) -> ParticleFrame {
        ParticleFrame::from_parts(
            0,
            0.0,
            ids.to_vec(),
            positions.to_vec(),
            vec![Vec3::ZERO; positions.len()],
        )
    }

    #[test]
    fn a_hop_keeps_the_drawn_centre_and_travels_it_to_the_carrier() {
        let x = [
            Vec3::ZERO,
            Vec3::new(0.0, 4.0, 0.0),
            Vec3::new(0.0, 8.0, 0.0),
        ];
        let f = frame(&x, &[10, 11, 12]);
        let b = DrawnBubble {
            carrier: 0,
            born_frame: 3,
            born_id: 10,
            offset: Vec3::ZERO,
            velocity: Vec3::ZERO,
        };
        let state = [
            ParticleState::Droplet,
            ParticleState::Bubble,
            ParticleState::Droplet,
        ];
        let carried = || CarriedBubbles {
            on: vec![(0, b)],
            ended: Vec::new(),
        };
        let out = follow(
            carried(),
            &f,
            4,
            |_| (AirFate::Moved(1), 0.5),
            &state,
            1.0,
            1.0,
        );
        assert!(out.ended.is_empty());
        assert_eq!(out.bubbles.len(), 1);
        let b1 = out.bubbles[0];
        assert_eq!((b1.carrier, b1.identity()), (1, (3, 10)));
        // It stays where it was, 4 below its new carrier, and sets off
        // towards it steering a part of the way to full speed.
        assert!((b1.velocity - Vec3::new(0.0, STEER, 0.0)).length() < 1e-6);
        assert!((b1.offset - Vec3::new(0.0, STEER - 4.0, 0.0)).length() < 1e-6);
        assert!(travelling(b1.offset, 1.0, 1.0));
        // It speeds up to the travel speed and never passes its carrier.
        let mut b = b1;
        let mut offsets = vec![b.offset.y];
        for _ in 0..20 {
            travel(&mut b, 1.0, 1.0);
            assert!(b.velocity.length() <= 1.0 + 1e-6);
            offsets.push(b.offset.y);
        }
        assert!(offsets.windows(2).all(|w| w[1] >= w[0] && w[1] <= 0.0));
        assert!(b.offset.length() < 0.05, "{offsets:?}");
        assert!(!travelling(b.offset, 1.0, 1.0));
        // Travel 0: drawn at the carrier (the paper's).
        let out = follow(
            carried(),
            &f,
            4,
            |_| (AirFate::Moved(1), 0.5),
            &state,
            0.0,
            1.0,
        );
        assert_eq!(out.bubbles[0].offset, Vec3::ZERO);
    }

    #[test]
    fn merging_bubbles_go_on_as_the_larger_and_ends_are_named() {
        let x = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(5.0, 5.0, 0.0),
            Vec3::new(9.0, 9.0, 0.0),
        ];
        let f = frame(&x, &[1, 2, 3, 4, 5]);
        let bubble = |carrier: u32, born_id: i64| DrawnBubble {
            carrier,
            born_frame: 0,
            born_id,
            offset: Vec3::ZERO,
            velocity: Vec3::ZERO,
        };
        let carried = CarriedBubbles {
            on: vec![
                (0, bubble(0, 1)),
                (1, bubble(1, 2)),
                (3, bubble(3, 4)),
                (4, bubble(4, 5)),
            ],
            ended: Vec::new(),
        };
        use ParticleState::*;
        // 0 and 1 both move to 2 (1 has more air), 3 reaches the surface,
        // 4 flies off; particle 2 ... is a bubble now.
        let state = [Droplet, Droplet, Bubble, Foam, Droplet];
        let air = [0.2, 0.3, 0.0, 0.4, 0.1];
        let fate = |i: usize| {
            let f = match i {
                0 | 1 => AirFate::Moved(2),
                3 => AirFate::Surface,
                _ => AirFate::Spray,
            };
            (f, air[i])
        };
        let out = follow(carried, &f, 1, fate, &state, 0.0, 1.0);
        assert_eq!(out.bubbles.len(), 1);
        assert_eq!(out.bubbles[0].identity(), (0, 2));
        let kinds: Vec<_> = out.ended.iter().map(|e| (e.born_id, e.kind)).collect();
        assert_eq!(
            kinds,
            vec![
                (1, BubbleEndKind::Merged),
                (4, BubbleEndKind::Surface),
                (5, BubbleEndKind::Spray)
            ]
        );
        // A bubble with no carried one is born now.
        let out = follow(
            CarriedBubbles::default(),
            &f,
            7,
            |_| (AirFate::Stays, 0.0),
            &state,
            0.0,
            1.0,
        );
        assert_eq!(out.bubbles.len(), 1);
        assert_eq!(out.bubbles[0].identity(), (7, 3));
    }
}
