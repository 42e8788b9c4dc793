//! Keyframed parameters (issue 25, item 1): a preset's `[keys]` drive
//! `render`, `state` and farm chunks frame by frame, and the editor's
//! timeline keeps the state of the frames before a key's change.
//!
//! A shape or look parameter's key gives, at each frame, the image of an
//! unkeyed render with that frame's value. A state parameter cannot be
//! checked that way: the state of a frame is stepped from every frame
//! before it, each with its own value, so an unkeyed render with the
//! frame's value (every earlier frame stepped with it too) is another
//! state. Its tests say what does hold: frames before a key's change are
//! those of an unkeyed run, later ones are not, and a state file and its
//! chunks give the keyed run's frames.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use kanagawa::params::{ParamValue, Preset, builtin_preset};
use kanagawa::state::VisualTimeline;

/// The shipped preset `base` with `keys` (TOML of `[keys.…]` tables)
/// written as a preset file.
fn keyed_preset(dir: &Path, base: &str, name: &str, keys: &str) -> PathBuf {
    let mut text = builtin_preset(base).unwrap().to_toml();
    text += keys;
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

const VIEW: &str = "--view=-1,-0.05,1,1.075";

fn render(input: &str, out: &Path, folder: &str, frames: &str, extra: &[&str]) -> PathBuf {
    let folder = out.join(folder);
    let args = [
        &["render", input, "--frames", frames, "--size", "320x180"][..],
        &["--out", folder.to_str().unwrap(), VIEW],
        extra,
    ]
    .concat();
    common::kanagawa_ok(&args);
    folder
}

#[test]
fn a_keyed_shape_or_look_parameter_draws_each_frame_with_its_value_there() {
    let spec = kanagawa::scenes::scene("wave-2d", Some(1200), 1)
        .unwrap()
        .with_seconds(0.5);
    let (dir, sim) = common::simulated(&spec);
    let out = tempfile::tempdir().unwrap();
    let first = sim.frame_number(0);
    let last = sim.frame_number(sim.len() - 1);
    let keys = format!(
        "\n[keys.droplet_size]\ninterpolation = \"linear\"\n{first} = 0.6\n{last} = 1.6\n\
         \n[keys.water_fill]\ninterpolation = \"smooth\"\n{first} = \"#203060\"\n{last} = \"#a0d0f0\"\n"
    );
    let preset = keyed_preset(out.path(), "wave-2d", "keyed", &keys);
    let input = dir.path().to_str().unwrap();
    let keyed = render(
        input,
        out.path(),
        "keyed",
        "1..",
        &["--preset", preset.to_str().unwrap()],
    );
    let params = Preset::load(&preset).unwrap().params(sim.dimension());
    // Three frames: the first key, between the keys, the last key.
    for index in [0, sim.len() / 2, sim.len() - 1] {
        let n = sim.frame_number(index);
        let at = params.at_frame(n);
        let size = format!("droplet_size={:?}", at.droplet_size);
        let fill = format!("water_fill={}", at.water_fill);
        let plain = render(
            input,
            out.path(),
            &format!("plain{n}"),
            &n.to_string(),
            &["--preset", "wave-2d", "--set", &size, "--set", &fill],
        );
        assert_eq!(common::same_images(&plain, &keyed), 1, "frame {n}");
    }
    // The keys do change the frames: the middle one is neither end's look.
    let n = sim.frame_number(sim.len() / 2);
    let first_look = render(
        input,
        out.path(),
        "first_look",
        &n.to_string(),
        &[
            "--preset",
            "wave-2d",
            "--set",
            "droplet_size=0.6",
            "--set",
            "water_fill=#203060",
        ],
    );
    let name = format!("frame_{n:04}.png");
    assert_ne!(
        std::fs::read(first_look.join(&name)).unwrap(),
        std::fs::read(keyed.join(&name)).unwrap()
    );
}

#[test]
fn a_keyed_state_parameter_steps_each_frame_with_its_value() {
    // A splash at 1,500 particles: a κ* as low as 0.3 makes its crests
    // (at the paper's 2 it has none at this resolution).
    let spec = kanagawa::scenes::scene("splash-2d", Some(1500), 1)
        .unwrap()
        .with_seconds(1.6);
    let (dir, sim) = common::simulated(&spec);
    let sim = Arc::new(sim);
    let preset = builtin_preset("splash-2d").unwrap();
    let mut low = preset.params(sim.dimension());
    low.kappa_star = 0.3;
    let mut high = low.clone();
    high.kappa_star = 8.0;
    // κ* held at 0.3 until frame m, 8 from there.
    let m = sim.len() / 2;
    let mut keyed = low.clone();
    keyed
        .keys
        .set("kappa_star", sim.frame_number(0), ParamValue::Float(0.3))
        .unwrap();
    keyed
        .keys
        .set("kappa_star", sim.frame_number(m), ParamValue::Float(8.0))
        .unwrap();
    keyed
        .keys
        .set_interpolation("kappa_star", kanagawa::params::Interpolation::Constant);
    let cancel = AtomicBool::new(false);
    let run = |params: &kanagawa::params::Params| {
        let mut t = VisualTimeline::new(sim.clone(), params, &preset.emitters);
        t.compute_until(sim.len() - 1, &cancel, |_, _| {}).unwrap();
        (0..sim.len())
            .map(|k| t.get(k).unwrap())
            .collect::<Vec<_>>()
    };
    let (a, b) = (run(&low), run(&keyed));
    for k in 0..m {
        assert_eq!(
            a[k].state, b[k].state,
            "frame {k}: before the key, κ* = 0.3"
        );
        assert_eq!(a[k].air, b[k].air, "frame {k}");
    }
    let crests = |v: &[Arc<kanagawa::state::VisualFrame>]| -> usize {
        v[m..]
            .iter()
            .map(|f| {
                f.state
                    .iter()
                    .filter(|s| **s == kanagawa::state::ParticleState::Concave)
                    .count()
            })
            .sum()
    };
    // κ* = 8 from frame m: fewer crests after it than with κ* = 0.3 held.
    let (crests_low, crests_keyed) = (crests(&a), crests(&b));
    assert!(
        crests_keyed < crests_low,
        "crests from frame {m}: {crests_keyed} keyed, {crests_low} at κ* = 0.3"
    );
    // And the keyed run is not a run at 8 throughout either.
    let c = run(&high);
    assert!((0..m).any(|k| c[k].state != b[k].state));

    // The editor's timeline: moving the key to a later frame keeps every
    // frame before the frame where the values first differ, and the frames
    // it computes again are the moved key's run.
    let mut timeline = VisualTimeline::new(sim.clone(), &keyed, &preset.emitters);
    timeline
        .compute_until(sim.len() - 1, &cancel, |_, _| {})
        .unwrap();
    let mut moved = keyed.clone();
    let later = m + 3;
    assert!(
        moved
            .keys
            .move_key("kappa_star", sim.frame_number(m), sim.frame_number(later))
    );
    assert!(timeline.set_params(&moved, &preset.emitters));
    assert_eq!(
        timeline.ready(),
        m,
        "the frames before the first change stay"
    );
    let fresh = run(&moved);
    for (k, frame) in fresh.iter().enumerate() {
        assert_eq!(timeline.get(k).unwrap().state, frame.state, "frame {k}");
    }
    // A look or shape key leaves the state alone.
    let mut looked = moved.clone();
    looked
        .keys
        .set("contour_width", sim.frame_number(4), ParamValue::Float(5.0))
        .unwrap();
    assert!(!timeline.set_params(&looked, &preset.emitters));
    assert_eq!(timeline.ready(), sim.len());

    // An effect radius keyed across 1 and back: the visual particles change
    // at each crossing (coarse, then the simulation's, then coarse again)
    // and the state starts afresh there.
    let mut coarse = low.clone();
    for (frame, e) in [(0, 2.0), (9, 2.0), (10, 1.0), (19, 1.0), (20, 2.0)] {
        coarse
            .keys
            .set(
                "effect_radius",
                sim.frame_number(frame),
                ParamValue::Float(e),
            )
            .unwrap();
    }
    let frames = run(&coarse);
    for (k, f) in frames.iter().enumerate() {
        let e = coarse.at_frame(sim.frame_number(k)).effect_radius;
        assert_eq!(f.coarse.is_some(), e > 1.0, "frame {k}: E {e}");
        let particles = f
            .coarse
            .as_ref()
            .map_or(sim.frame(k).unwrap().len(), |c| c.particles.len());
        assert_eq!(f.len(), particles, "frame {k}");
    }

    // Farm chunks of a state file of the keyed preset are the keyed run's
    // frames; a state file of other keys is refused.
    let out = tempfile::tempdir().unwrap();
    // (With the effect radius keyed up from 1 within the chunk: its first
    // coarse frame's history starts there, as in the whole run.)
    let keys = format!(
        "\n[keys.kappa_star]\ninterpolation = \"linear\"\n{} = 0.3\n{} = 8.0\n\
         \n[keys.effect_radius]\ninterpolation = \"constant\"\n{} = 1.0\n{} = 2.0\n",
        sim.frame_number(0),
        sim.frame_number(sim.len() - 1),
        sim.frame_number(0),
        sim.frame_number(sim.len() - 6),
    );
    let file = keyed_preset(out.path(), "splash-2d", "keyed", &keys);
    let preset_arg = ["--preset", file.to_str().unwrap()];
    let input = dir.path().to_str().unwrap();
    let state = out.path().join("s.state");
    common::kanagawa_ok(
        &[
            &["state", input][..],
            &preset_arg,
            &["--out", state.to_str().unwrap()],
        ]
        .concat(),
    );
    let whole = render(input, out.path(), "whole", "1..", &preset_arg);
    let last = sim.frame_number(sim.len() - 1);
    let tail = format!("{}..{last}", sim.frame_number(sim.len() - 10));
    let chunk = render(
        input,
        out.path(),
        "chunk",
        &tail,
        &[&preset_arg[..], &["--state", state.to_str().unwrap()]].concat(),
    );
    assert_eq!(common::same_images(&chunk, &whole), 10);
    let unkeyed = std::process::Command::new(env!("CARGO_BIN_EXE_kanagawa"))
        .args(["render", input, "--preset", "splash-2d", "--frames", &tail])
        .args(["--state", state.to_str().unwrap(), "--out"])
        .arg(out.path().join("refused"))
        .output()
        .unwrap();
    assert!(
        !unkeyed.status.success(),
        "a state file of other keys is refused"
    );
}
