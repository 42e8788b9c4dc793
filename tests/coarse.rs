//! Coarse visual particles (`effect_radius`, issue 23): on a breaking wave
//! of the built-in solver, the clusters hold every simulation particle once,
//! keep their identity from frame to frame (their ids persist, their count
//! and their states change little between frames), draw droplets with their
//! members' area, and state files keep them for farm chunks.

mod common;

use std::collections::HashSet;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use kanagawa::state::VisualTimeline;

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn coarse_visual_particles_keep_their_identity_and_volume() {
    let data = require_data!();
    let sim = kanagawa::sequence::Simulation::open(
        &data.join("splishsplash/dambreak2d16k"),
        Default::default(),
    )
    .unwrap();
    let sim = Arc::new(sim);
    let preset = kanagawa::params::builtin_preset("wave-2d").unwrap();
    let mut params = preset.params(sim.dimension());
    params.effect_radius = 2.0;
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &preset.emitters);
    let last = 59;
    timeline
        .compute_until(last, &AtomicBool::new(false), |_, _| {})
        .unwrap();
    // (ids, clusters, ids of the clusters in a state of the water)
    let mut previous: Option<(HashSet<i64>, usize, Vec<i64>)> = None;
    let (mut kept, mut seen) = (0usize, 0usize);
    let (mut water_kept, mut water_seen) = (0usize, 0usize);
    for k in 0..=last {
        let visual = timeline.get(k).unwrap();
        let coarse = visual
            .coarse
            .clone()
            .expect("coarse particles at effect radius 2");
        let fine = sim.frame(k).unwrap();
        // Every simulation particle is in one cluster; the volume is kept.
        assert_eq!(coarse.of_fine.len(), fine.len(), "frame {k}");
        assert_eq!(
            coarse.counts.iter().map(|&c| c as usize).sum::<usize>(),
            fine.len(),
            "frame {k}"
        );
        assert!(
            coarse.counts.iter().all(|&c| c > 0),
            "frame {k}: an empty cluster"
        );
        assert_eq!(visual.len(), coarse.particles.len(), "frame {k}");
        // About E² = 4 members a cluster.
        let mean = fine.len() as f32 / coarse.particles.len() as f32;
        assert!(
            (2.5..6.0).contains(&mean),
            "frame {k}: {mean} members a cluster"
        );
        let ids: HashSet<i64> = coarse.particles.ids.iter().copied().collect();
        let water: Vec<i64> = coarse
            .particles
            .ids
            .iter()
            .zip(&visual.state)
            .filter(|(_, s)| **s != kanagawa::state::ParticleState::Droplet)
            .map(|(&id, _)| id)
            .collect();
        if let Some((before, count, before_water)) = &previous {
            kept += before.intersection(&ids).count();
            seen += before.len();
            water_kept += before_water.iter().filter(|id| ids.contains(id)).count();
            water_seen += before_water.len();
            // The number of clusters changes by at most 3% a frame.
            let change = (ids.len() as f32 - *count as f32).abs() / *count as f32;
            assert!(
                change <= 0.03,
                "frame {k}: {count} → {} clusters",
                ids.len()
            );
        }
        previous = Some((ids, coarse.particles.len(), water));
    }
    // Nearly every cluster lives on into the next frame, and every crest
    // (a state that lasts at least its minimum lifetime) nearly always:
    // the state follows the cluster, it does not pop.
    let persist = kept as f32 / seen as f32;
    let crests = water_kept as f32 / water_seen.max(1) as f32;
    eprintln!(
        "clusters living on a frame: {persist}; crests: {crests} of {water_seen} crest-frames"
    );
    assert!(water_seen >= 100, "only {water_seen} crest-frames");
    assert!(persist >= 0.97, "{persist} of the clusters live on a frame");
    assert!(crests >= 0.95, "{crests} of the crests live on a frame");
}

#[test]
fn coarse_droplets_have_their_members_area() {
    use kanagawa::sequence::{Dimension, ParticleFrame};
    use kanagawa::state::{ParticleState, VisualFrame};
    // Two free clusters far apart: one full (16 members at E = 4), one of 4.
    let r = 0.01;
    let mut positions = Vec::new();
    for (origin, side) in [(glam::Vec3::ZERO, 4), (glam::Vec3::new(1.0, 0.0, 0.0), 2)] {
        for y in 0..side {
            for x in 0..side {
                positions.push(origin + glam::Vec3::new(x as f32, y as f32, 0.0) * 2.0 * r);
            }
        }
    }
    let n = positions.len();
    let fine = ParticleFrame::from_parts(
        1,
        0.0,
        (0..n as i64).collect(),
        positions,
        vec![glam::Vec3::ZERO; n],
    );
    let coarse = kanagawa::coarse::coarsen(kanagawa::coarse::CoarsenInput {
        frame: &fine,
        previous: None,
        radius: r,
        effect_radius: 4.0,
        dimension: Dimension::Two,
    });
    assert_eq!(coarse.counts, [16, 4]);
    let visual = VisualFrame::settled(vec![ParticleState::Droplet; 2], vec![0.0; 2]);
    let preset = kanagawa::params::builtin_preset("wave-2d").unwrap();
    let params = preset.params(Dimension::Two);
    let shares = coarse.volume_shares();
    let shapes = kanagawa::fields::build_shapes_with(
        kanagawa::fields::ShapeInput {
            frame: &coarse.particles,
            visual: &visual,
            history: &[],
            params: &params,
            radius: coarse.radius,
            dimension: Dimension::Two,
            view: None,
        },
        Some(&shares),
    );
    // Resting droplets are discs; the one of 4 members has half the radius
    // (a quarter of the area) of the full one.
    assert_eq!(shapes.discs.len(), 2);
    let ratio = shapes.discs[1].reach / shapes.discs[0].reach;
    assert!((ratio - 0.5).abs() < 1e-4, "radius ratio {ratio}");
}

#[test]
fn chunks_rendered_from_a_state_file_of_coarse_particles_are_the_frames_of_one_run() {
    let spec = kanagawa::scenes::scene("splash-2d", Some(1500), 1)
        .unwrap()
        .with_seconds(1.6);
    let (dir, _sim) = common::simulated(&spec);
    let out = tempfile::tempdir().unwrap();
    let state = out.path().join("s.state");
    let input = dir.path().to_str().unwrap();
    let coarse = ["--preset", "splash-2d", "--set", "effect_radius=2"];
    // (A fixed view: without one, a render from a state file frames the
    // scene by every frame's particles, one without by the frames it draws.)
    let view = ["--view=-1,-0.05,1,1.075"];
    common::kanagawa_ok(
        &[
            &["state", input][..],
            &coarse,
            &["--out", state.to_str().unwrap()],
        ]
        .concat(),
    );
    let render = |frames: &str, folder: &str, extra: &[&str]| {
        let folder = out.path().join(folder);
        let args = [
            &["render", input][..],
            &coarse,
            &[
                "--frames",
                frames,
                "--size",
                "480x270",
                "--out",
                folder.to_str().unwrap(),
            ],
            &view,
            extra,
        ]
        .concat();
        common::kanagawa_ok(&args);
        folder
    };
    let whole = render("1..41", "whole", &[]);
    // A chunk late enough that its droplets' trails reach back into frames
    // it does not render: the history comes from the state file.
    let chunk = render("30..41", "chunk", &["--state", state.to_str().unwrap()]);
    let compared = common::same_images(&chunk, &whole);
    assert_eq!(compared, 12);
}
