//! `kanagawa render` and `kanagawa stats` from the command line.

mod common;

use std::process::Command;

fn kanagawa() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kanagawa"))
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn render_writes_one_png_per_frame_and_never_overwrites_without_asking() {
    let data = require_data!();
    let out = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        kanagawa()
            .arg("render")
            .arg(data.join("splishsplash/dambreak2d"))
            .args([
                "--preset", "wave-2d", "--frames", "30..32", "--size", "160x90", "--out",
            ])
            .arg(out.path())
            .args(extra)
            .output()
            .unwrap()
    };
    let first = run(&[]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    for k in 30..=32 {
        let path = out.path().join(format!("frame_{k:04}.png"));
        let image = kanagawa::render::RgbaImage::load_png(&path).unwrap();
        assert_eq!((image.width, image.height), (160, 90));
        // Something besides the background is drawn.
        let background = image.pixel(0, 0);
        assert!(
            image
                .pixels
                .chunks_exact(4)
                .filter(|p| *p != background)
                .count()
                > 500
        );
    }
    let before = std::fs::read(out.path().join("frame_0030.png")).unwrap();
    let again = run(&[]);
    assert!(!again.status.success());
    let message = String::from_utf8_lossy(&again.stderr);
    assert!(
        message.contains("already exists") && message.contains("--overwrite"),
        "{message}"
    );
    assert_eq!(
        std::fs::read(out.path().join("frame_0030.png")).unwrap(),
        before
    );
    assert!(run(&["--overwrite"]).status.success());
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(out.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

/// `--frames` with a step or a list renders just those frames, each the
/// image a plain range gives it (the visual state runs from frame 1 on).
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn frames_with_a_step_or_a_list_render_those_frames_only() {
    let data = require_data!();
    let render = |frames: &str| {
        let out = tempfile::tempdir().unwrap();
        let result = kanagawa()
            .arg("render")
            .arg(data.join("splishsplash/dambreak2d"))
            // A fixed view: by default it frames the frames rendered.
            .args(["--preset", "wave-2d", "--size", "96x54"])
            .args(["--view", "-3.6,-0.03,3.6,4.02", "--frames", frames, "--out"])
            .arg(out.path())
            .output()
            .unwrap();
        assert!(
            result.status.success(),
            "{frames}: {}",
            String::from_utf8_lossy(&result.stderr)
        );
        let mut names: Vec<String> = std::fs::read_dir(out.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        (out, names)
    };
    let (stepped, names) = render("20..31:5");
    assert_eq!(
        names,
        ["frame_0020.png", "frame_0025.png", "frame_0030.png"]
    );
    let (listed, names) = render("31,22,25");
    assert_eq!(
        names,
        ["frame_0022.png", "frame_0025.png", "frame_0031.png"]
    );
    let (range, _) = render("20..31");
    for (dir, k) in [(&stepped, 25), (&listed, 25), (&listed, 31)] {
        let name = format!("frame_{k:04}.png");
        assert_eq!(
            std::fs::read(dir.path().join(&name)).unwrap(),
            std::fs::read(range.path().join(&name)).unwrap(),
            "{name}"
        );
    }
    // A number the sequence does not have is named.
    let bad = kanagawa()
        .arg("render")
        .arg(data.join("splishsplash/dambreak2d"))
        .args(["--preset", "wave-2d", "--frames", "3,9999", "--out"])
        .arg(range.path().join("bad"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let message = String::from_utf8_lossy(&bad.stderr);
    assert!(message.contains("9999"), "{message}");
}

/// Farm rendering: `kanagawa state` computes the visual state once, and
/// chunks rendered from it with `render --state` are byte for byte the
/// frames of one whole run; a state file of other state parameters is
/// refused, a look change is not.
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn chunks_rendered_from_a_state_file_are_the_frames_of_one_run() {
    let data = require_data!();
    let input = data.join("splishsplash/dambreak2d");
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("dambreak.state");
    let run = |args: &[&str]| {
        let out = kanagawa().args(args).output().unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let input_arg = input.to_str().unwrap();
    let state_arg = state.to_str().unwrap();
    let compute = [
        "state", input_arg, "--preset", "wave-2d", "--out", state_arg,
    ];
    let (ok, err) = run(&compute);
    assert!(ok, "{err}");
    // Not replaced without asking.
    let (ok, err) = run(&compute);
    assert!(!ok && err.contains("--overwrite"), "{err}");
    // Renders `frames` into a folder of its own; (success, stderr, folder).
    let render = |frames: &str, tag: &str, extra: &[&str]| {
        let name = format!("out_{tag}_{}", frames.replace([':', '.', ','], "_"));
        let out = dir.path().join(name);
        let mut args = vec![
            "render", input_arg, "--preset", "wave-2d", "--size", "96x54",
        ];
        args.extend_from_slice(&["--frames", frames, "--overwrite", "--out"]);
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        let (ok, err) = run(&args);
        (ok, err, out)
    };
    // Every image of `chunk` is the same file in `whole`; how many.
    let same = common::same_images;

    let view = ["--view", "-3.6,-0.03,3.6,4.02"];
    let (ok, err, whole) = render("1..61", "whole", &view);
    assert!(ok, "{err}");
    let mut compared = 0;
    for chunk in ["1..20", "21..40", "41..61:4"] {
        let extra = [&view[..], &["--state", state_arg]].concat();
        let (ok, err, out) = render(chunk, "chunk", &extra);
        assert!(ok, "{chunk}: {err}");
        compared += same(&out, &whole);
    }
    assert_eq!(compared, 20 + 20 + 6);
    // Without --view, chunks from a state file frame the scene alike (by
    // all frames' particles), as one whole run from it does.
    let (ok, err, whole) = render("1..61", "framed", &["--state", state_arg]);
    assert!(ok, "{err}");
    let (ok, err, chunk) = render("30..33", "framed", &["--state", state_arg]);
    assert!(ok, "{err}");
    assert_eq!(same(&chunk, &whole), 4);
    // Other state parameters: refused, naming the file.
    let (ok, err, _) = render("5", "bad", &["--state", state_arg, "--set", "kappa_star=3"]);
    assert!(
        !ok && err.contains("dambreak.state") && err.contains("other inputs"),
        "{err}"
    );
    // Another look: the same state serves it.
    let (ok, err, _) = render(
        "5",
        "look",
        &["--state", state_arg, "--set", "water_fill=#ff0000"],
    );
    assert!(ok, "{err}");
}

/// `export --layers`: beside the composite, a PNG sequence with alpha per
/// layer; laid over the background in linear light in the renderer's
/// order they give the composite (within the passes' 8-bit rounding).
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn layer_passes_composite_to_the_exported_image() {
    let data = require_data!();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shot");
    let run = kanagawa()
        .arg("export")
        .arg(data.join("splishsplash/dambreak2d"))
        .args([
            "--preset", "wave-2d", "--frames", "30..31", "--size", "160x90",
        ])
        .args(["--view", "-3.6,-0.03,3.6,4.02", "--layers", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let params = kanagawa::params::builtin_preset("wave-2d")
        .unwrap()
        .params(kanagawa::sequence::Dimension::Two);
    let load = |folder: &std::path::Path, k: usize| {
        kanagawa::render::RgbaImage::load_png(&folder.join(format!("frame_{k:04}.png"))).unwrap()
    };
    let to_linear = |s: u8| {
        let s = s as f32 / 255.0;
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    let to_srgb = kanagawa::render::srgb::srgb8_of;
    // The files carry the simulation's frame numbers, as `render` names
    // them (compositors match sequences by frame number).
    assert_eq!(
        common::file_names(&out),
        ["frame_0030.png", "frame_0031.png"]
    );
    for k in 30..=31 {
        let composite = load(&out, k);
        let passes: Vec<_> = kanagawa::render::LAYER_PASSES
            .iter()
            .map(|layer| load(&dir.path().join(format!("shot_{layer}")), k))
            .collect();
        // Something of the water pass is drawn, and it is transparent elsewhere.
        let water = &passes[0];
        let opaque = water.pixels.chunks_exact(4).filter(|p| p[3] == 255).count();
        let clear = water.pixels.chunks_exact(4).filter(|p| p[3] == 0).count();
        assert!(
            opaque > 500 && clear > 500,
            "water pass: {opaque} opaque, {clear} clear"
        );
        let bg = params.background.to_linear();
        let order = kanagawa::render::layers2d::composite_order(&params);
        let mut rebuilt = kanagawa::render::RgbaImage::new(composite.width, composite.height);
        for i in 0..(composite.width * composite.height) as usize {
            let mut dst = [bg[0] * bg[3], bg[1] * bg[3], bg[2] * bg[3], bg[3]];
            for &p in &order {
                let px = &passes[p].pixels[i * 4..i * 4 + 4];
                let a = px[3] as f32 / 255.0;
                for c in 0..3 {
                    dst[c] = to_linear(px[c]) * a + dst[c] * (1.0 - a);
                }
                dst[3] = a + dst[3] * (1.0 - a);
            }
            let out = &mut rebuilt.pixels[i * 4..i * 4 + 4];
            for c in 0..3 {
                out[c] = to_srgb(dst[c] / dst[3].max(1e-9));
            }
            out[3] = (dst[3] * 255.0 + 0.5) as u8;
        }
        if let Err(why) = common::images::compare(&composite, &rebuilt, 3, 0.005) {
            let strip =
                common::images::write_strip(&composite, &rebuilt, "kanagawa-layers", "passes");
            panic!("frame {k}: {why}; see {}", strip.display());
        }
    }
    // 3D has no layer passes: a clear error.
    let bad = kanagawa()
        .arg("export")
        .arg(data.join("splishsplash/dambreak3d"))
        .args([
            "--preset", "wave-3d", "--frames", "1", "--size", "32x18", "--layers", "--out",
        ])
        .arg(dir.path().join("three"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("2D"));
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn stats_json_reports_states_air_and_water_per_frame() {
    let data = require_data!();
    let out = kanagawa()
        .arg("stats")
        .arg(data.join("splishsplash/dambreak2d"))
        .args(["--preset", "wave-2d", "--frames", "1..40", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let frames = json["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 40);
    for f in frames {
        let total = ["droplet", "concave", "bubble", "foam"]
            .iter()
            .map(|k| f[k].as_u64().unwrap())
            .sum::<u64>();
        assert_eq!(total, 3713);
        // wave-2d has no bubbles or foam.
        assert_eq!(f["bubble"], 0);
        assert_eq!(f["foam"], 0);
        let water = f["water"].as_f64().unwrap();
        assert!(
            (water - 3713.0 * 0.025 * 0.025).abs() < 0.1 * 2.32,
            "water {water}"
        );
    }
    assert_eq!(frames[0]["frame"], 1);
    assert!(frames[39]["concave"].as_u64().unwrap() > 0);
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn bad_presets_and_ranges_are_clear_errors() {
    let data = require_data!();
    let dir = tempfile::tempdir().unwrap();
    let preset = dir.path().join("mine.toml");
    std::fs::write(&preset, "[shape]\ntail_mid_tangent = 9.0\n").unwrap();
    let out = kanagawa()
        .arg("stats")
        .arg(data.join("splishsplash/dambreak2d"))
        .arg("--preset")
        .arg(&preset)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("mine.toml")
            && message.contains("tail_mid_tangent")
            && message.contains("0 to 2"),
        "{message}"
    );
    let out = kanagawa()
        .arg("stats")
        .arg(data.join("splishsplash/dambreak2d"))
        .args(["--preset", "wave-2d", "--frames", "70..80"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1–61"));
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn render_draws_3d_simulations_from_a_camera() {
    let data = require_data!();
    let out = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        kanagawa()
            .arg("render")
            .arg(data.join("splishsplash/dambreak3d"))
            .args(["--preset", "wave-3d", "--frames", "12", "--size", "96x54"])
            .arg("--out")
            .arg(out.path())
            .args(extra)
            .output()
            .unwrap()
    };
    let done = run(&["--camera", "-40,30,1.2"]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let image = kanagawa::render::RgbaImage::load_png(&out.path().join("frame_0012.png")).unwrap();
    assert_eq!((image.width, image.height), (96, 54));
    let background = image.pixel(0, 0);
    assert!(
        image
            .pixels
            .chunks_exact(4)
            .filter(|p| *p != background)
            .count()
            > 300
    );
    // Out of range, malformed, or the 2D framing option: clear errors.
    for (extra, needle) in [
        (&["--camera", "0,95", "--overwrite"][..], "camera_pitch"),
        (&["--camera", "0", "--overwrite"][..], "yaw,pitch"),
        (&["--view", "0,0,1,1", "--overwrite"][..], "--camera"),
    ] {
        let failed = run(extra);
        assert!(!failed.status.success());
        let message = String::from_utf8_lossy(&failed.stderr);
        assert!(message.contains(needle), "{extra:?}: {message}");
    }
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn the_cli_and_the_editor_export_the_same_frames() {
    use glam::Vec2;
    use kanagawa::export::ExportSettings;
    use kanagawa::params::{ParamValue, Rgba, builtin_preset};
    use kanagawa::pipeline::{ExportRequest, Framing};
    use kanagawa::render::View2D;
    use kanagawa::sequence::{FrameRange, Simulation, SimulationOptions};
    use kanagawa::session::ExportJob;
    use std::sync::Arc;

    let data = require_data!();
    let input = data.join("splishsplash/dambreak2d");
    let out = tempfile::tempdir().unwrap();
    let (cli_dir, editor_dir) = (out.path().join("cli"), out.path().join("editor"));
    let cli = kanagawa()
        .arg("export")
        .arg(&input)
        .args([
            "--preset", "wave-2d", "--frames", "30..32", "--size", "160x90",
        ])
        // Keys of a state, a shape and a look parameter (issue 25): the
        // editor's export takes the same.
        .args(["--key", "kappa_star@1=1", "--key", "kappa_star@40=6"])
        .args([
            "--key",
            "droplet_size@30=0.8",
            "--key",
            "droplet_size@32=1.5",
        ])
        .args([
            "--key",
            "water_fill@1=#204060",
            "--key",
            "water_fill@32=#80a0c0",
        ])
        .args(["--view", "-3.6,-0.03,3.6,4.02", "--out"])
        .arg(&cli_dir)
        .output()
        .unwrap();
    assert!(
        cli.status.success(),
        "{}",
        String::from_utf8_lossy(&cli.stderr)
    );

    let sim = Arc::new(Simulation::open(&input, SimulationOptions::default()).unwrap());
    let preset = builtin_preset("wave-2d").unwrap();
    let mut params = preset.params(sim.dimension());
    for (key, frame, value) in [
        ("kappa_star", 1, ParamValue::Float(1.0)),
        ("kappa_star", 40, ParamValue::Float(6.0)),
        ("droplet_size", 30, ParamValue::Float(0.8)),
        ("droplet_size", 32, ParamValue::Float(1.5)),
        (
            "water_fill",
            1,
            ParamValue::Color(Rgba::rgb(0x20, 0x40, 0x60)),
        ),
        (
            "water_fill",
            32,
            ParamValue::Color(Rgba::rgb(0x80, 0xa0, 0xc0)),
        ),
    ] {
        params.keys.set(key, frame, value).unwrap();
    }
    let mut settings = ExportSettings::new(&editor_dir).unwrap();
    settings.fps = sim.fps();
    let request = ExportRequest {
        settings,
        frames: FrameRange::parse("30..32", &sim.info().frame_numbers).unwrap(),
        width: 160,
        height: 90,
        params,
        emitters: sim.info().air_emitters.clone(),
        framing: Framing::Plane(View2D {
            min: Vec2::new(-3.6, -0.03),
            max: Vec2::new(3.6, 4.02),
        }),
        state_file: None,
        layers: false,
        state_budget: kanagawa::state::DEFAULT_STATE_BUDGET,
    };
    let report = ExportJob::start(sim, request, || {}).wait().unwrap();
    assert_eq!(report.frames, 3);
    let files = |dir: &std::path::Path| {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        names.sort();
        names
    };
    let (a, b) = (files(&cli_dir), files(&editor_dir));
    assert_eq!(a.len(), 3, "{a:?}");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.file_name(), y.file_name());
        assert!(
            std::fs::read(x).unwrap() == std::fs::read(y).unwrap(),
            "{x:?} differs"
        );
    }
}
