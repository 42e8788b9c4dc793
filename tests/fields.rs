//! Particle fields (DESIGN.md §5): droplets keep their area or volume,
//! concave particles carve, and the blend operators behave.

mod common;

use std::sync::Arc;

use glam::Vec3;
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::params::Params;
use kanagawa::sequence::{Dimension, ParticleFrame};
use kanagawa::state::{ParticleState, VisualFrame};

const R: f32 = 0.01;

fn frame(
    positions: &[Vec3],
    velocities: &[Vec3],
    time: f32,
    dimension: Dimension,
) -> ParticleFrame {
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    ParticleFrame::from_raw(
        &common::raw_frame(positions, velocities, &ids),
        0,
        time,
        dimension,
    )
    .unwrap()
}

fn visual(states: &[ParticleState], air: &[f32]) -> VisualFrame {
    VisualFrame::settled(states.to_vec(), air.to_vec())
}

fn field(
    current: &ParticleFrame,
    history: &[Arc<ParticleFrame>],
    visual: &VisualFrame,
    params: &Params,
    dimension: Dimension,
) -> FrameField {
    let shapes = build_shapes(ShapeInput {
        frame: current,
        visual,
        history,
        params,
        radius: R,
        dimension,
        view: None,
    });
    FrameField::new(shapes, R, dimension)
}

/// A droplet moving along +x whose trail over 8 frames has length `length`.
fn moving_droplet_area(length: f32, m: f32, dimension: Dimension) -> f64 {
    let mut params = Params::defaults(dimension);
    params.tail_mid_tangent = m;
    params.history_frames = 8;
    params.joint_spacing = 0.05;
    params.max_tail_length = 64.0;
    let step = length / 8.0;
    let dt = 0.04;
    let v = Vec3::X * (step / dt);
    let history: Vec<Arc<ParticleFrame>> = (1..=8)
        .map(|k| {
            Arc::new(frame(
                &[Vec3::new(-(k as f32) * step, 0.0, 0.0)],
                &[v],
                -(k as f32) * dt,
                dimension,
            ))
        })
        .collect();
    let now = frame(&[Vec3::ZERO], &[v], 0.0, dimension);
    let f = field(
        &now,
        &history,
        &visual(&[ParticleState::Droplet], &[0.0]),
        &params,
        dimension,
    );
    let spacing = match dimension {
        Dimension::Two => R / 40.0,
        Dimension::Three => R / 14.0,
    };
    f.water_measure(spacing)
}

/// An isolated droplet keeps the area (volume) of a resting particle for
/// tail lengths 0 to 8R and mid tangents 0.2 to 1.2.
#[test]
fn isolated_droplet_keeps_its_area_and_volume() {
    let mut worst: f64 = 0.0;
    for dimension in [Dimension::Two, Dimension::Three] {
        let rest = match dimension {
            Dimension::Two => std::f64::consts::PI * (R as f64).powi(2),
            Dimension::Three => 4.0 / 3.0 * std::f64::consts::PI * (R as f64).powi(3),
        };
        println!(
            "{dimension:?}: relative error of the visible {} (L/R across, m down)",
            if dimension == Dimension::Two {
                "area"
            } else {
                "volume"
            }
        );
        println!("   m  | L=0      0.5R     1R       2R       4R       8R");
        for m in [0.2, 0.6, 1.0, 1.2] {
            let mut row = format!("  {m:.1} |");
            for l in [0.0, 0.5, 1.0, 2.0, 4.0, 8.0] {
                let measure = moving_droplet_area(l * R, m, dimension);
                let error = measure / rest - 1.0;
                worst = worst.max(error.abs());
                row += &format!(" {:+.2}%  ", 100.0 * error);
                assert!(
                    error.abs() < 0.03,
                    "{dimension:?} L = {l}R, m = {m}: error {:.2}%",
                    100.0 * error
                );
            }
            println!("{row}");
        }
    }
    println!("worst: {:.2}%", 100.0 * worst);
}

fn water_block(dimension: Dimension) -> Vec<Vec3> {
    match dimension {
        Dimension::Two => common::lattice(Vec3::new(-0.2, -0.2, 0.0), 21, 11, 1, R),
        Dimension::Three => common::lattice(Vec3::new(-0.1, -0.1, -0.06), 11, 6, 7, R),
    }
}

#[test]
fn an_isolated_concave_particle_is_invisible() {
    for dimension in [Dimension::Two, Dimension::Three] {
        let params = Params::defaults(dimension);
        for air in [0.0, 0.5, 1.0] {
            let now = frame(&[Vec3::ZERO], &[Vec3::X], 0.0, dimension);
            let f = field(
                &now,
                &[],
                &visual(&[ParticleState::Concave], &[air]),
                &params,
                dimension,
            );
            assert_eq!(f.water_measure(R / 10.0), 0.0, "{dimension:?}, air {air}");
        }
    }
}

/// Water area (volume) around a crest tip: a block of water behind
/// (x < 0) whose front-most particle, on the middle of the front face,
/// moves forward (+x). Returns the water in front of the tip and behind it,
/// within 4R.
fn crest_tip(dimension: Dimension, concave: bool, asymmetry: bool) -> (f64, f64) {
    // `concave == false`: the tip particle is left out (the body alone).
    let mut params = Params::defaults(dimension);
    params.concave_asymmetry = asymmetry;
    let mut positions = water_block(dimension);
    let front = positions.iter().map(|p| p.x).fold(f32::MIN, f32::max);
    let mid = 0.5
        * (positions.iter().map(|p| p.y).fold(f32::MAX, f32::min)
            + positions.iter().map(|p| p.y).fold(f32::MIN, f32::max));
    let target = Vec3::new(front, mid, 0.0);
    let tip = (0..positions.len())
        .min_by(|&a, &b| {
            (positions[a] - target)
                .length()
                .total_cmp(&(positions[b] - target).length())
        })
        .unwrap();
    let centre = positions[tip];
    positions.iter_mut().for_each(|p| *p -= centre);
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    if concave {
        states[tip] = ParticleState::Concave;
        air[tip] = 1.0;
    } else {
        positions.remove(tip);
        states.pop();
        air.pop();
    }
    let velocities = vec![Vec3::X; positions.len()];
    let now = frame(&positions, &velocities, 0.0, dimension);
    let f = field(&now, &[], &visual(&states, &air), &params, dimension);
    let spacing = R / if dimension == Dimension::Two {
        20.0
    } else {
        8.0
    };
    let n = (4.0 * R / spacing) as i32;
    let cell = if dimension == Dimension::Two {
        (spacing as f64).powi(2)
    } else {
        (spacing as f64).powi(3)
    };
    let (mut ahead, mut behind) = (0.0, 0.0);
    let zs = if dimension == Dimension::Two {
        0..1
    } else {
        -n..n
    };
    for k in zs {
        for j in -n..n {
            for i in -n..n {
                let z = if dimension == Dimension::Two {
                    0.0
                } else {
                    (k as f32 + 0.5) * spacing
                };
                let q = Vec3::new((i as f32 + 0.5) * spacing, (j as f32 + 0.5) * spacing, z);
                if f.evaluate(q).water.value >= 0.5 {
                    if q.x > 0.0 {
                        ahead += cell
                    } else {
                        behind += cell
                    }
                }
            }
        }
    }
    (ahead, behind)
}

/// A concave particle at a crest tip carves the water behind it (the
/// crest body) and adds nothing in front; Eq. 7 makes the carving behind
/// stronger than a symmetric profile would, whose positive ring bulges out.
/// Measured against the body without the tip particle.
#[test]
fn a_concave_particle_carves_the_water_behind_it() {
    for dimension in [Dimension::Two, Dimension::Three] {
        let (ahead0, behind0) = crest_tip(dimension, false, true);
        let (ahead, behind) = crest_tip(dimension, true, true);
        let (ahead_sym, behind_sym) = crest_tip(dimension, true, false);
        println!(
            "{dimension:?}: water ahead/behind {ahead0:.3e}/{behind0:.3e}; carved {ahead:.3e}/{behind:.3e}; symmetric {ahead_sym:.3e}/{behind_sym:.3e}"
        );
        let removed_behind = behind0 - behind;
        let removed_ahead = ahead0 - ahead;
        let particle = match dimension {
            Dimension::Two => std::f64::consts::PI * (R as f64).powi(2),
            Dimension::Three => 4.0 / 3.0 * std::f64::consts::PI * (R as f64).powi(3),
        };
        assert!(
            removed_behind > 0.1 * particle,
            "{dimension:?}: too little carving behind ({removed_behind})"
        );
        assert!(
            removed_behind > removed_ahead,
            "{dimension:?}: behind {removed_behind}, ahead {removed_ahead}"
        );
        assert!(
            ahead <= ahead0 * 1.01,
            "{dimension:?}: the carving particle added water in front"
        );
        // Without Eq. 7 the positive ring adds water in front and fills in behind.
        assert!(
            ahead_sym > ahead,
            "{dimension:?}: symmetric ring should bulge ahead"
        );
        assert!(
            behind > 0.0 && behind_sym > behind,
            "{dimension:?}: asymmetry should carve deeper behind"
        );
    }
}

/// On a flat surface the lip the concave particle raises sits behind its
/// motion, not in front of it (Ψ_v of Eq. 7).
#[test]
fn the_crest_lip_is_raised_behind_the_motion() {
    let dimension = Dimension::Two;
    let params = Params::defaults(dimension);
    let mut positions = water_block(dimension);
    let top = positions.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let crest = (0..positions.len())
        .min_by(|&a, &b| {
            (positions[a] - Vec3::new(0.0, top, 0.0))
                .length()
                .total_cmp(&(positions[b] - Vec3::new(0.0, top, 0.0)).length())
        })
        .unwrap();
    let centre = positions[crest];
    positions.iter_mut().for_each(|p| *p -= centre);
    let mut states = vec![ParticleState::Droplet; positions.len()];
    let mut air = vec![0.0; positions.len()];
    states[crest] = ParticleState::Concave;
    air[crest] = 1.0;
    let now = frame(&positions, &vec![Vec3::X; positions.len()], 0.0, dimension);
    let f = field(&now, &[], &visual(&states, &air), &params, dimension);
    // The concave particle's own field at 45° up-behind versus 45° up-ahead.
    let ring = f.shapes.concave[0].1;
    let d = 0.5 * (ring.profile.r_e + ring.profile.r_o);
    let behind = ring
        .evaluate(Vec3::new(-d, d, 0.0) * std::f32::consts::FRAC_1_SQRT_2)
        .0;
    let ahead = ring
        .evaluate(Vec3::new(d, d, 0.0) * std::f32::consts::FRAC_1_SQRT_2)
        .0;
    assert!(
        behind > 0.0 && behind > ahead + 0.05,
        "lip behind {behind}, ahead {ahead}"
    );
}

/// The current 2D frame (k = 0) and its 8-frame history (k = 1..=8, `dt`
/// apart) of particles at `positions(k)` frames back.
fn frames_of_motion(
    positions: &dyn Fn(usize) -> Vec<Vec3>,
    velocities: &[Vec3],
    dt: f32,
) -> (ParticleFrame, Vec<Arc<ParticleFrame>>) {
    let history = (1..=8)
        .map(|k| {
            Arc::new(frame(
                &positions(k),
                velocities,
                -(k as f32) * dt,
                Dimension::Two,
            ))
        })
        .collect();
    (
        frame(&positions(0), velocities, 0.0, Dimension::Two),
        history,
    )
}

/// How a moving water body is drawn: the paper's summed droplets with
/// tails everywhere, or body members (membership 1) as one smooth surface.
#[derive(Clone, Copy, PartialEq)]
enum BodyLook {
    PaperTails,
    SmoothBody,
}

/// A block of water moving as one, over an 8-frame history, with an
/// isolated droplet flying beside it (a free particle). Returns the share
/// of sample points in the block's middle that are not water, the block's
/// water area, and how far behind the flying droplet its water reaches (in R).
fn moving_block(look: BodyLook, speed: f32) -> (f64, f64, f32) {
    let mut params = Params::defaults(Dimension::Two);
    params.history_frames = 8;
    params.max_tail_length = 10.0;
    if look == BodyLook::PaperTails {
        params.body_smoothing = 0.0;
        params.body_tail = 1.0;
    }
    let block = common::lattice(Vec3::ZERO, 30, 12, 1, R);
    let spray = Vec3::new(0.3, 0.4, 0.0);
    let step = Vec3::X * (speed * R);
    let dt = 0.04;
    let positions = |k: usize| -> Vec<Vec3> {
        let mut p: Vec<Vec3> = block.iter().map(|q| *q - step * k as f32).collect();
        p.push(spray - step * k as f32);
        p
    };
    let velocities = vec![step / dt; block.len() + 1];
    let (now, history) = frames_of_motion(&positions, &velocities, dt);
    let mut vis = visual(
        &vec![ParticleState::Droplet; block.len() + 1],
        &vec![0.0; block.len() + 1],
    );
    vis.body = vec![1.0; block.len() + 1];
    *vis.body.last_mut().unwrap() = 0.0;
    let f = field(&now, &history, &vis, &params, Dimension::Two);
    // The middle of the block: 4R in from every side.
    let (lo, hi) = (
        Vec3::new(8.0 * R, 8.0 * R, 0.0),
        Vec3::new(52.0 * R, 16.0 * R, 0.0),
    );
    let (mut dry, mut samples) = (0usize, 0usize);
    let mut y = lo.y;
    while y <= hi.y {
        let mut x = lo.x;
        while x <= hi.x {
            samples += 1;
            dry += (f.evaluate(Vec3::new(x, y, 0.0)).water.value < 0.5) as usize;
            x += R / 8.0;
        }
        y += R / 8.0;
    }
    let behind = (0..200)
        .map(|k| k as f32 * 0.1 * R)
        .take_while(|d| f.evaluate(spray - Vec3::X * *d).water.value >= 0.5)
        .last()
        .unwrap_or(0.0);
    // The block alone: measure without the droplet's share.
    let area = f.water_measure(R / 10.0) - std::f64::consts::PI * (R as f64).powi(2);
    (dry as f64 / samples as f64, area, behind / R)
}

/// The paper's tails on every droplet stripe a moving body and lose its
/// area (each droplet keeps its own area only when isolated). Drawn as one
/// smooth surface, the moving body stays solid and keeps the area of the
/// resting block drawn as summed discs, while a free droplet keeps its
/// whole tail.
#[test]
fn a_moving_body_is_solid_and_keeps_its_area_while_free_droplets_keep_tails() {
    let (_, area_rest, _) = moving_block(BodyLook::PaperTails, 0.0);
    let (dry_paper, area_paper, tail_paper) = moving_block(BodyLook::PaperTails, 1.5);
    let (dry_solid, area_solid, tail_solid) = moving_block(BodyLook::SmoothBody, 1.5);
    println!(
        "moving block: not water in its middle {:.1}% with the paper's tails, {:.2}% as a smooth \
         body; area vs summed discs at rest {:+.1}% (tails), {:+.2}% (smooth body); \
         free droplet's water behind it {tail_paper:.1}R and {tail_solid:.1}R",
        100.0 * dry_paper,
        100.0 * dry_solid,
        100.0 * (area_paper / area_rest - 1.0),
        100.0 * (area_solid / area_rest - 1.0),
    );
    assert!(dry_paper > 0.05, "whole tails should stripe a moving body");
    assert_eq!(dry_solid, 0.0, "the body should be solid");
    assert!(
        (area_solid / area_rest - 1.0).abs() < 0.03,
        "area {area_solid} vs {area_rest} at rest"
    );
    // The free droplet keeps its tail: well beyond a disc's R.
    assert!(tail_paper > 4.0 && (tail_solid - tail_paper).abs() < 1e-3);
}

/// A droplet flying straight up out of a resting body (`falling`: down onto
/// it), its head `height` above the body's top row (in R), with
/// `clearance` as tail_clearance:
/// the water behind its head (in R, along its trail), whether the trail's
/// line is dry anywhere between the head and the body's top row, and the
/// droplet's skeleton nodes (1: a disc, no tail).
fn droplet_over_a_body(height: f32, clearance: f32, falling: bool) -> (f32, bool, u32) {
    let mut params = Params::defaults(Dimension::Two);
    params.history_frames = 8;
    params.max_tail_length = 10.0;
    params.tail_clearance = clearance;
    let block = common::lattice(Vec3::ZERO, 30, 12, 1, R);
    let top = block.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    let head = Vec3::new(29.0 * R, top + height * R, 0.0);
    let dt = 0.04;
    let step = Vec3::Y * (if falling { -1.5 } else { 1.5 } * R);
    let positions = |k: usize| -> Vec<Vec3> {
        let mut p = block.clone();
        p.push(head - step * k as f32);
        p
    };
    let mut velocities = vec![Vec3::ZERO; block.len() + 1];
    *velocities.last_mut().unwrap() = step / dt;
    let (now, history) = frames_of_motion(&positions, &velocities, dt);
    let n = block.len() + 1;
    let mut vis = visual(&vec![ParticleState::Droplet; n], &vec![0.0; n]);
    vis.body = vec![1.0; n];
    *vis.body.last_mut().unwrap() = 0.0;
    let f = field(&now, &history, &vis, &params, Dimension::Two);
    let water = |d: f32| f.evaluate(head - Vec3::Y * d).water.value >= 0.5;
    let behind = (0..400)
        .map(|k| k as f32 * 0.05 * R)
        .take_while(|&d| water(d))
        .last()
        .unwrap_or(0.0);
    let gap = (0..400)
        .map(|k| k as f32 * 0.05 * R)
        .take_while(|&d| d < height * R)
        .any(|d| !water(d));
    let droplets = &f.shapes.droplets;
    assert_eq!(
        droplets.len(),
        1,
        "only the flying particle draws a droplet"
    );
    (behind / R, gap, droplets[0].node_count)
}

/// The trail of a droplet that left a body runs back into it: with the
/// whole trail its tail is a strand glued to the body (hair); with the
/// clearance the tail stops short of the body, and a droplet still beside
/// the body has none. A droplet falling onto a body keeps its tail.
#[test]
fn a_droplet_leaving_a_body_keeps_its_tail_off_the_body() {
    let (glued, glued_gap, _) = droplet_over_a_body(8.0, 0.0, false);
    let (tail, gap, _) = droplet_over_a_body(8.0, 2.5, false);
    let (_, _, beside) = droplet_over_a_body(2.0, 2.5, false);
    let (_, _, beside_glued) = droplet_over_a_body(2.0, 0.0, false);
    let (_, _, falling) = droplet_over_a_body(2.0, 2.5, true);
    println!(
        "droplet 8R above a body: water behind it {glued:.1}R without clearance (into the body), \
         {tail:.1}R with"
    );
    assert!(
        !glued_gap,
        "without clearance the tail should reach the body"
    );
    assert!(gap, "the tail should stop short of the body");
    assert!(tail > 3.0, "the droplet should keep a tail: {tail}R");
    assert!(
        beside_glued > 1,
        "2R above a body, the whole trail is a tail"
    );
    assert_eq!(beside, 1, "a droplet beside a body has no tail");
    assert!(falling > 1, "a droplet falling onto a body keeps its tail");
}

/// A disordered body (a lattice jittered by up to 0.45R) drawn as summed
/// discs leaves pinholes; as a smooth body it has none, and its outline is
/// no bead per particle.
#[test]
fn a_disordered_body_has_no_pinholes() {
    let mut rng = 12345u64;
    let mut jitter = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 33) as f32 / (1u64 << 31) as f32 - 0.5) * 0.9 * R
    };
    let positions: Vec<Vec3> = common::lattice(Vec3::ZERO, 24, 16, 1, R)
        .into_iter()
        .map(|p| p + Vec3::new(jitter(), jitter(), 0.0))
        .collect();
    let n = positions.len();
    let now = frame(&positions, &vec![Vec3::ZERO; n], 0.0, Dimension::Two);
    let mut vis = visual(&vec![ParticleState::Droplet; n], &vec![0.0; n]);
    vis.body = vec![1.0; n];
    let holes = |smoothing: f32| {
        let mut params = Params::defaults(Dimension::Two);
        params.droplet_phi_max = 1.0;
        params.body_smoothing = smoothing;
        let f = field(&now, &[], &vis, &params, Dimension::Two);
        // Dry sample points at least 3R inside the block.
        let mut dry = 0;
        for j in 0..96 {
            for i in 0..160 {
                let q = Vec3::new(
                    3.0 * R + i as f32 * 0.25 * R,
                    3.0 * R + j as f32 * 0.25 * R,
                    0.0,
                );
                dry += (f.evaluate(q).water.value < 0.5) as usize;
            }
        }
        dry
    };
    let (discs, smooth) = (holes(0.0), holes(3.0));
    println!("dry points inside a disordered block: summed discs {discs}, smooth body {smooth}");
    assert!(discs > 0, "the test should have holes to fill");
    assert_eq!(smooth, 0);
}

/// The foam blob of a single foam particle with this μ and air.
fn foam_radius(params: &Params, mu: f32, air: f32) -> f32 {
    let current = frame(&[Vec3::ZERO], &[Vec3::ZERO], 0.0, Dimension::Two);
    let mut v = visual(&[ParticleState::Foam], &[air]);
    v.mu = vec![mu];
    let shapes = build_shapes(ShapeInput {
        frame: &current,
        visual: &v,
        history: &[],
        params,
        radius: R,
        dimension: Dimension::Two,
        view: None,
    });
    assert_eq!(shapes.foam.len(), 1);
    shapes.foam[0].1.radius
}

#[test]
fn foam_never_grows_past_its_maximum_radius() {
    let mut params = Params::defaults(Dimension::Two);
    assert_eq!(params.foam_mu_min, 0.7);
    // At rest density and no air: R.
    assert!((foam_radius(&params, 1.0, 0.0) - R).abs() < 1e-6);
    // A thin surface particle is clamped to μ = 0.7: (1/0.7)² R ≈ 2 R.
    let thin = foam_radius(&params, 0.3, 0.0);
    assert!((thin - R / 0.49).abs() < 1e-5, "{thin}");
    // Even with the old clamp of 0.3, lots of air and a large foam size,
    // the blob stops at foam_max_radius · R.
    params.foam_mu_min = 0.3;
    params.foam_size = 4.0;
    for air in [0.0, 1.0, 4.0, 40.0] {
        for mu in [0.05, 0.3, 0.5, 1.0] {
            let r = foam_radius(&params, mu, air);
            assert!(
                r <= params.foam_max_radius * R * (1.0 + 1e-6),
                "μ {mu}, air {air}: radius {} R",
                r / R
            );
        }
    }
    assert!((foam_radius(&params, 0.3, 4.0) - 3.0 * R).abs() < 1e-6);
    params.foam_max_radius = 8.0;
    assert!((foam_radius(&params, 0.3, 4.0) - 8.0 * R).abs() < 1e-6);
    // Below the cap the foam size still scales the blob.
    params.foam_size = 2.0;
    assert!((foam_radius(&params, 1.0, 0.0) - 2.0 * R).abs() < 1e-6);
}

/// A resting block of members keeps the area (2D) or volume (3D) of its
/// summed discs (spheres) with the smooth body surface at the kernel radii
/// the presets use (3.25 R in 2D, 7 R in 3D) and between: the surface radius
/// around the members' mean grows with the kernel, which puts the mean of
/// a point near the surface deeper inside the outer layer.
#[test]
fn a_resting_block_keeps_its_area_and_volume_with_the_smooth_body() {
    // A kernel rounds a block's edges and corners off over its radius: the
    // 3D default's 7 R kernel and 8 R are measured on a larger block (on
    // the small one they keep 0.95 and 0.93 of the volume, on this one
    // 0.99 and 0.98).
    for (dimension, positions, smoothings) in [
        (
            Dimension::Two,
            common::lattice(Vec3::ZERO, 30, 12, 1, R),
            &[3.0, 4.0, 5.0, 6.0, 8.0][..],
        ),
        (
            Dimension::Three,
            common::lattice(Vec3::ZERO, 14, 10, 8, R),
            &[3.0, 4.0, 5.0, 6.0][..],
        ),
        (
            Dimension::Three,
            common::lattice(Vec3::ZERO, 24, 20, 16, R),
            &[7.0, 8.0][..],
        ),
    ] {
        let n = positions.len();
        let now = frame(&positions, &vec![Vec3::ZERO; n], 0.0, dimension);
        let mut vis = visual(&vec![ParticleState::Droplet; n], &vec![0.0; n]);
        vis.body = vec![1.0; n];
        let measure = |smoothing: f32| {
            let mut params = Params::defaults(dimension);
            params.body_smoothing = smoothing;
            params.body_closing = 0.0;
            field(&now, &[], &vis, &params, dimension).water_measure(R / 4.0)
        };
        let discs = measure(0.0);
        for &smoothing in smoothings {
            let share = measure(smoothing) / discs;
            println!(
                "{dimension:?} block, body smoothing {smoothing} R: {share:.3} of the summed discs'"
            );
            assert!(
                (0.95..1.05).contains(&share),
                "{dimension:?}, {smoothing} R: {share}"
            );
        }
    }
}

/// A droplet of a particle partly inside a body (membership g) is drawn
/// with its radius × (1 − g)^p (`joining_droplet_shrink`), so it is no
/// bead glued on the body's own share of it; one under 40% of its radius
/// is not drawn, and a free droplet keeps its size (and so its area).
#[test]
fn a_joining_droplet_shrinks_into_the_body_and_a_free_one_keeps_its_size() {
    let block = common::lattice(Vec3::ZERO, 10, 6, 1, R);
    // Beside the top row (at y = 10R) and far from everything.
    let (beside, free) = (
        Vec3::new(9.0 * R, 13.0 * R, 0.0),
        Vec3::new(80.0 * R, 80.0 * R, 0.0),
    );
    let mut positions = block.clone();
    positions.extend([beside, free]);
    let n = positions.len();
    let now = frame(&positions, &vec![Vec3::ZERO; n], 0.0, Dimension::Two);
    let reach_at = |g: f32, p: f32| -> (Option<f32>, Option<f32>) {
        let mut params = Params::defaults(Dimension::Two);
        params.joining_droplet_shrink = p;
        let mut vis = visual(&vec![ParticleState::Droplet; n], &vec![0.0; n]);
        vis.body = vec![1.0; n];
        vis.body[n - 2] = g;
        vis.body[n - 1] = 0.0;
        let f = field(&now, &[], &vis, &params, Dimension::Two);
        let at = |q: Vec3| {
            f.shapes
                .discs
                .iter()
                .find(|d| (d.center - q).length() < 1e-6)
                .map(|d| d.reach)
        };
        (at(beside), at(free))
    };
    let (_, whole) = reach_at(0.0, 2.0);
    let whole = whole.expect("a free droplet is drawn");
    for (g, p, share) in [
        (0.0, 2.0, 1.0),
        (0.2, 2.0, 0.64),
        (0.3, 2.0, 0.49),
        (0.5, 1.0, 0.5),
        (0.5, 0.0, 1.0),
    ] {
        let (joining, free_reach) = reach_at(g, p);
        assert_eq!(free_reach, Some(whole), "the free droplet keeps its size");
        let joining = joining.expect("a joining droplet is drawn");
        assert!(
            (joining / whole - share).abs() < 1e-4,
            "membership {g}, p {p}: radius share {} instead of {share}",
            joining / whole
        );
    }
    // (1 − 0.5)² = 25% of its radius, under 40%: a speck, not drawn; a
    // member draws none.
    assert_eq!(reach_at(0.5, 2.0).0, None);
    assert_eq!(reach_at(1.0, 0.0).0, None);
}

/// A splash sheet thrown up a wall (3D) as MLS-MPM draws one: a single
/// layer of particles in the plane z = 0, in rows `row_gap` apart with
/// `along` between the particles of a row (in R, jittered), rising at
/// 0.5 m/s, over 4 frames. Returns the share of points of its middle
/// (5 R in from its edges) that are not water at the last frame, with
/// wave-3d's look and `sheet_flatness`, and the body membership of its
/// middle particles.
fn rising_sheet(row_gap: f32, along: f32, sheet_flatness: f32) -> (f64, f32) {
    use kanagawa::sequence::{Simulation, SimulationOptions};
    use kanagawa::state::VisualTimeline;
    let (rows, per_row) = (9, 24);
    let mut rng = common::Rng::new(9);
    let sheet: Vec<Vec3> = (0..rows * per_row)
        .map(|k| {
            let (i, j) = ((k % per_row) as f32, (k / per_row) as f32);
            Vec3::new(i * along, j * row_gap, 0.0) * R
                + Vec3::new(
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                ) * R
        })
        .collect();
    let speed = 0.5;
    let fps = 25.0;
    let ids: Vec<i64> = (0..sheet.len() as i64).collect();
    let frames = (0..4)
        .map(|k| {
            let lift = Vec3::Y * (speed * k as f32 / fps);
            let positions: Vec<Vec3> = sheet.iter().map(|&p| p + lift).collect();
            let velocities = vec![Vec3::Y * speed; sheet.len()];
            (k as i64, common::raw_frame(&positions, &velocities, &ids))
        })
        .collect();
    let options = SimulationOptions {
        fps: Some(fps),
        radius: Some(R),
        dimension: Some(Dimension::Three),
        ..Default::default()
    };
    let sim = Arc::new(Simulation::from_frames("rising sheet", frames, options).unwrap());
    let mut params = kanagawa::params::shipped_preset("wave-3d")
        .unwrap()
        .params(Dimension::Three);
    params.sheet_flatness = sheet_flatness;
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &[]);
    timeline
        .compute_until(3, &std::sync::atomic::AtomicBool::new(false), |_, _| {})
        .unwrap();
    let visual = timeline.get(3).unwrap();
    let field = kanagawa::pipeline::frame_field(&sim, 3, &visual, &params, None).unwrap();
    let lift = Vec3::Y * (speed * 3.0 / fps);
    let extent = Vec3::new(
        (per_row - 1) as f32 * along,
        (rows - 1) as f32 * row_gap,
        0.0,
    ) * R;
    let inner = 5.0 * R;
    let (mut dry, mut samples) = (0usize, 0usize);
    let step = R / 2.0;
    let mut y = inner;
    while y <= extent.y - inner {
        let mut x = inner;
        while x <= extent.x - inner {
            samples += 1;
            dry += (field.evaluate(Vec3::new(x, y, 0.0) + lift).water.value < 0.5) as usize;
            x += step;
        }
        y += step;
    }
    let middle: Vec<usize> = (0..sheet.len())
        .filter(|&k| {
            let p = sheet[k];
            p.x > inner && p.x < extent.x - inner && p.y > inner && p.y < extent.y - inner
        })
        .collect();
    let g = middle.iter().map(|&k| visual.body[k]).sum::<f32>() / middle.len() as f32;
    (dry as f64 / samples as f64, g)
}

/// A 3D splash sheet too thin for its particles to be members by volume
/// (rows 6 R apart, 2.5 R between the particles of a row: 2 neighbours
/// within the support each) is drawn as one solid sheet when membership
/// counts it per area (`sheet_flatness`), and as rows of beads when it
/// does not.
#[test]
fn a_sparse_splash_sheet_is_drawn_as_one_sheet() {
    let (dry_sheet, g_sheet) = rising_sheet(6.0, 2.5, 0.3);
    let (dry_volume, g_volume) = rising_sheet(6.0, 2.5, 0.0);
    println!(
        "sheet in rows: not water in its middle {:.1}% by area (membership {g_sheet:.2}), \
         {:.1}% by volume (membership {g_volume:.2})",
        100.0 * dry_sheet,
        100.0 * dry_volume
    );
    assert!(g_sheet > 0.9, "{g_sheet}");
    assert_eq!(dry_sheet, 0.0, "the sheet should be solid");
    assert!(
        g_volume < 0.6 && dry_volume > 0.05,
        "{g_volume} {dry_volume}"
    );
}

/// The water area of a resting 2D block of members (membership 1), and of
/// a free droplet alone, drawn with `droplet_size`; and the share of the
/// block's middle that is not water.
fn block_and_droplet(droplet_size: f32, body_size: f32) -> (f64, f64, f64) {
    let mut params = Params::defaults(Dimension::Two);
    params.droplet_size = droplet_size;
    params.body_size = body_size;
    let block = common::lattice(Vec3::ZERO, 30, 12, 1, R);
    let still = vec![Vec3::ZERO; block.len()];
    let now = frame(&block, &still, 0.0, Dimension::Two);
    let mut vis = visual(
        &vec![ParticleState::Droplet; block.len()],
        &vec![0.0; block.len()],
    );
    vis.body = vec![1.0; block.len()];
    let f = field(&now, &[], &vis, &params, Dimension::Two);
    let mut dry = (0usize, 0usize);
    for j in 0..40 {
        for i in 0..100 {
            let q = Vec3::new(8.0 + 0.44 * i as f32, 6.0 + 0.3 * j as f32, 0.0) * R;
            dry.0 += (f.evaluate(q).water.value < 0.5) as usize;
            dry.1 += 1;
        }
    }
    let block_area = f.water_measure(R / 10.0);
    let lone = [Vec3::new(0.5, 0.5, 0.0)];
    let droplet = frame(&lone, &[Vec3::ZERO], 0.0, Dimension::Two);
    let d = field(
        &droplet,
        &[],
        &visual(&[ParticleState::Droplet], &[0.0]),
        &params,
        Dimension::Two,
    );
    (
        block_area,
        d.water_measure(R / 20.0),
        dry.0 as f64 / dry.1 as f64,
    )
}

/// `droplet_size` sizes the droplets, not the water bodies: a body stays
/// solid and keeps its area from 0.4× to 2×, while a free droplet's area
/// goes with the square of its size (once the body's kernel was sized in
/// droplet radii, 0.4× tore bodies into lace and 2× swelled them);
/// `body_size` sizes the bodies.
#[test]
fn droplet_size_sizes_the_droplets_and_not_the_body() {
    let (block_1, droplet_1, dry_1) = block_and_droplet(1.0, 1.0);
    assert_eq!(dry_1, 0.0);
    for size in [0.4, 2.0] {
        let (block, droplet, dry) = block_and_droplet(size, 1.0);
        println!(
            "droplet size {size}: block area {:+.2}%, droplet area ×{:.2}, block middle dry {:.1}%",
            100.0 * (block / block_1 - 1.0),
            droplet / droplet_1,
            100.0 * dry
        );
        assert_eq!(
            dry, 0.0,
            "the body should stay solid at droplet size {size}"
        );
        assert!(
            (block / block_1 - 1.0).abs() < 0.005,
            "block {block} vs {block_1}"
        );
        let want = (size * size) as f64;
        assert!(
            (droplet / droplet_1 / want - 1.0).abs() < 0.05,
            "droplet ×{}",
            droplet / droplet_1
        );
    }
    // A fuller body: its outline moves out by about 0.2 × its surface
    // radius; the droplet is unchanged.
    let (block, droplet, dry) = block_and_droplet(1.0, 1.2);
    println!(
        "body size 1.2: block area {:+.2}%",
        100.0 * (block / block_1 - 1.0)
    );
    assert_eq!(dry, 0.0);
    assert!(block / block_1 > 1.02, "block {block} vs {block_1}");
    assert!((droplet / droplet_1 - 1.0).abs() < 1e-3);
}
