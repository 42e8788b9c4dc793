//! The editor, driven headless with egui_kittest (wgpu, on lavapipe in CI).

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::editor::{editor_on, run_until, settle_ui, wait_loaded};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use kanagawa::formats::bgeo;
use kanagawa::gui::EditorApp;
use kanagawa::params::ParamValue;
use kanagawa::session::{Detail, Renderer};

const R: f32 = 0.01;

/// A 12-frame 2D sequence: a resting pool and a block falling into it.
fn write_sequence(dir: &Path) {
    for k in 0..12 {
        let frame = block_and_spray(k);
        bgeo::write(
            std::fs::File::create(dir.join(format!("ParticleData_Fluid_{}.bgeo", k + 1))).unwrap(),
            &frame,
        )
        .unwrap();
    }
}

/// Frame `k` of the test sequence: common::falling_block's block falling
/// into its pool, and three free droplets of spray flying over them (the
/// droplet size slider sizes droplets, not bodies).
fn block_and_spray(k: usize) -> kanagawa::formats::RawFrame {
    let block = common::falling_block(k, R, (60, 12), 8, Vec3::new(0.5, 0.5, 0.0));
    let t = k as f32 / 25.0;
    let mut positions = block.positions.clone();
    let v = block
        .attribute(&["velocity"])
        .expect("the block's velocities");
    let mut velocities: Vec<Vec3> = (0..block.len())
        .map(|i| {
            Vec3::new(
                v.data.get_f32(3 * i),
                v.data.get_f32(3 * i + 1),
                v.data.get_f32(3 * i + 2),
            )
        })
        .collect();
    for d in 0..3 {
        positions.push(Vec3::new(0.2 + 0.1 * d as f32 + 0.6 * t, 0.75, 0.0));
        velocities.push(Vec3::new(0.6, 0.0, 0.0));
    }
    let ids: Vec<i64> = (0..positions.len() as i64).collect();
    common::raw_frame(&positions, &velocities, &ids)
}

/// A 3-frame 3D sequence: a block of water settling in place.
fn write_sequence_3d(dir: &Path) {
    let block = common::lattice(Vec3::splat(R), 14, 6, 10, R);
    for k in 0..3 {
        let positions: Vec<Vec3> = block
            .iter()
            .map(|p| *p - Vec3::new(0.0, 0.001 * k as f32 * p.y, 0.0))
            .collect();
        let velocities = vec![Vec3::ZERO; positions.len()];
        let ids: Vec<i64> = (0..positions.len() as i64).collect();
        let frame = common::raw_frame(&positions, &velocities, &ids);
        bgeo::write(
            std::fs::File::create(dir.join(format!("ParticleData_Fluid_{}.bgeo", k + 1))).unwrap(),
            &frame,
        )
        .unwrap();
    }
}

fn harness(dir: &Path) -> Harness<'static, EditorApp> {
    editor_on(dir, "fountain-2d")
}

/// The editor on a fresh copy of the test sequence, loaded (the folder
/// lives as long as the returned guard).
fn loaded_editor() -> (tempfile::TempDir, Harness<'static, EditorApp>) {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path());
    let mut harness = harness(dir.path());
    wait_loaded(&mut harness);
    (dir, harness)
}

/// The image once the viewport shows what was last asked for.
fn settled_image(harness: &mut Harness<'_, EditorApp>) -> kanagawa::render::RgbaImage {
    harness.step();
    run_until(harness, "the render of the latest request", |app| {
        app.render_settled()
    });
    harness.state().displayed_image().unwrap()
}

#[test]
fn moving_a_shape_slider_changes_the_rendered_viewport() {
    let (_dir, mut harness) = loaded_editor();
    // The falling block moves: show a frame where droplets have tails.
    harness.key_press(egui::Key::End);
    let before = settled_image(&mut harness);
    let generation = harness.state().session().unwrap().generation();
    // Drag the "droplet size" slider through its accessibility value.
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "droplet size")
        .set_value_accesskit(1.6);
    harness.step();
    assert_eq!(
        harness.state().params().get("droplet_size"),
        Some(ParamValue::Float(1.6))
    );
    let after = settled_image(&mut harness);
    assert_ne!(before.pixels, after.pixels, "the viewport did not change");
    // A shape change does not recompute the visual state.
    assert_eq!(harness.state().session().unwrap().generation(), generation);
    // It is an unsaved change of the preset, and undo brings it back.
    assert!(harness.state().is_dirty());
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    harness.step();
    assert_eq!(
        harness.state().params().get("droplet_size"),
        Some(ParamValue::Float(1.1)),
        "fountain-2d's droplet size after undo"
    );
    harness.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    harness.step();
    assert_eq!(
        harness.state().params().get("droplet_size"),
        Some(ParamValue::Float(1.6)),
        "redo"
    );
    // The screen itself shows the new image (rendered by wgpu).
    let screen = harness.render().expect("wgpu renders the UI");
    assert!(screen.width() > 0);
}

#[test]
fn the_gpu_preview_shows_the_cpu_renderers_image() {
    let (_dir, mut harness) = loaded_editor();
    harness.key_press(egui::Key::End);
    // The harness's adapter is lavapipe, a software one: automatic means the CPU.
    let cpu = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_renderer(), Some(Renderer::Cpu));
    harness
        .state_mut()
        .set_preview_renderer(Some(Renderer::Gpu));
    let gpu = settled_image(&mut harness);
    assert_eq!(
        harness.state().displayed_renderer(),
        Some(Renderer::Gpu),
        "the GPU preview did not draw: {:?}",
        harness.state().session().unwrap().error()
    );
    // Drawn from the GPU's texture as it is on the device, not read back.
    assert!(harness.state().shows_device_image());
    assert!(harness.state().displayed.is_none());
    assert!(
        gpu.pixels.chunks_exact(4).any(|p| p != &cpu.pixels[..4]),
        "the GPU image is blank"
    );
    match common::images::compare(&cpu, &gpu, 2, 0.005) {
        Ok(d) => eprintln!(
            "GPU preview vs CPU at {}×{}: at most {} per channel, {} pixels differ at all",
            gpu.width, gpu.height, d.max_channel, d.any
        ),
        Err(why) => {
            let strip = common::images::write_strip(&cpu, &gpu, "kanagawa-editor", "gpu_preview");
            panic!("GPU preview vs CPU: {why}; see {}", strip.display());
        }
    }
    // Back to the CPU.
    harness
        .state_mut()
        .set_preview_renderer(Some(Renderer::Cpu));
    let again = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_renderer(), Some(Renderer::Cpu));
    assert_eq!(again.pixels, cpu.pixels);
}

#[test]
fn scrubbing_shows_another_frame() {
    let (_dir, mut harness) = loaded_editor();
    assert_eq!(harness.state().current_frame(), 0);
    let first = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_frame(), Some(0));
    harness.key_press(egui::Key::End);
    harness.step();
    assert_eq!(harness.state().current_frame(), 11);
    let last = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_frame(), Some(11));
    assert_ne!(first.pixels, last.pixels);
    // Step back one frame with the arrow key, and play with space.
    harness.key_press(egui::Key::ArrowLeft);
    harness.step();
    assert_eq!(harness.state().current_frame(), 10);
    harness.key_press(egui::Key::Home);
    harness.key_press(egui::Key::Space);
    let start = Instant::now();
    while harness.state().current_frame() == 0 && start.elapsed() < Duration::from_secs(10) {
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        harness.state().current_frame() > 0,
        "playback did not advance"
    );
}

#[test]
fn saving_and_reloading_a_preset_round_trips_every_parameter() {
    let (dir, mut harness) = loaded_editor();
    {
        let app = harness.state_mut();
        let p = app.params_mut();
        p.kappa_star = 2.25;
        p.tail_mid_tangent = 0.95;
        p.water_fill = kanagawa::params::Rgba::rgb(10, 20, 30);
        p.bubble_blend = kanagawa::params::BubbleBlend::Max;
        p.history_frames = 9;
        p.droplet_tails = false;
        p.gravity = [0.0, -5.0, 0.0];
    }
    harness.step();
    assert!(harness.state().is_dirty());
    let path: PathBuf = dir.path().join("mine.toml");
    let saved = harness.state().params().clone();
    harness.state_mut().save_to(path.clone());
    assert!(
        !harness.state().is_dirty(),
        "saving clears the unsaved mark"
    );
    assert_eq!(harness.state().preset_name(), "mine");
    // Change everything, then load the file again.
    harness
        .state_mut()
        .apply_preset(kanagawa::gui::PresetRef::Builtin("wave-2d".into()));
    assert_ne!(harness.state().params(), &saved);
    harness
        .state_mut()
        .apply_preset(kanagawa::gui::PresetRef::File(path.clone()));
    run_until(&mut harness, "the preset file read", |app| {
        !app.is_loading_preset()
    });
    assert_eq!(
        harness.state().params(),
        &saved,
        "every parameter round-trips"
    );
    let preset = kanagawa::params::Preset::load(&path).unwrap();
    assert_eq!(preset.values.len(), kanagawa::params::PARAMS.len());
}

/// In 3D the GPU preview draws through the GPU ray caster, onto the
/// viewport as a texture on the device, the CPU ray caster's image.
#[test]
fn the_3d_gpu_preview_shows_the_cpu_ray_casters_image() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence_3d(dir.path());
    let mut harness = editor_on(dir.path(), "wave-3d");
    wait_loaded(&mut harness);
    let cpu = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_renderer(), Some(Renderer::Cpu));
    harness
        .state_mut()
        .set_preview_renderer(Some(Renderer::Gpu));
    let gpu = settled_image(&mut harness);
    assert_eq!(
        harness.state().displayed_renderer(),
        Some(Renderer::Gpu),
        "the GPU preview did not draw: {:?}",
        harness.state().session().unwrap().error()
    );
    assert!(harness.state().shows_device_image());
    match common::images::compare(&cpu, &gpu, 4, 0.01) {
        Ok(d) => eprintln!(
            "3D GPU preview vs CPU at {}×{}: at most {} per channel, {} pixels differ at all",
            gpu.width, gpu.height, d.max_channel, d.any
        ),
        Err(why) => {
            let strip =
                common::images::write_strip(&cpu, &gpu, "kanagawa-editor", "gpu_preview_3d");
            panic!("3D GPU preview vs CPU: {why}; see {}", strip.display());
        }
    }
}

/// Dragging the 3D viewport orbits the camera: while the pointer is down
/// the viewport shows coarse images (a quarter of the resolution) of the
/// moved camera, and once it is released the full image of the new view.
#[test]
fn dragging_the_3d_viewport_shows_a_coarse_image_then_the_full_one() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence_3d(dir.path());
    let mut harness = editor_on(dir.path(), "wave-3d");
    wait_loaded(&mut harness);
    let before = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_detail(), Some(Detail::Full));
    let yaw = harness.state().params().camera_yaw;
    let centre = harness.state().viewport_rect().unwrap().center();
    harness.hover_at(centre);
    harness.drag_at(centre);
    harness.step();
    for i in 1..=5 {
        harness.hover_at(centre + egui::vec2(12.0 * i as f32, 0.0));
        harness.step();
    }
    assert_ne!(harness.state().params().camera_yaw, yaw, "the drag orbits");
    // The pointer is still down: the images that arrive are coarse.
    let shown = harness.state().displayed_count;
    run_until(&mut harness, "a coarse image of the moved camera", |app| {
        app.displayed_count > shown && app.displayed_detail() == Some(Detail::Coarse)
    });
    let coarse = harness.state().displayed.clone().unwrap();
    assert_eq!(
        (coarse.width, coarse.height),
        Detail::Coarse.size(before.width, before.height)
    );
    harness.drop_at(centre + egui::vec2(60.0, 0.0));
    let after = settled_image(&mut harness);
    assert_eq!(harness.state().displayed_detail(), Some(Detail::Full));
    assert_eq!((after.width, after.height), (before.width, before.height));
    assert_ne!(before.pixels, after.pixels, "the viewport did not change");
    // The full image of the new view stays: nothing more is asked for.
    let (count, request) = (harness.state().displayed_count, after.pixels.len());
    for _ in 0..5 {
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(harness.state().displayed_count, count);
    assert_eq!(
        harness.state().displayed.as_ref().unwrap().pixels.len(),
        request
    );
    assert!(harness.state().render_settled());
}

/// The render worker wakes the UI when its image is ready: the next frame
/// shows it, with no timer in between.
#[test]
fn a_finished_render_is_shown_on_the_frame_after_its_wake() {
    let (_dir, mut harness) = loaded_editor();
    settled_image(&mut harness);
    // Nothing else left to wake for: every frame's state and water measured.
    run_until(&mut harness, "the water measures", |app| {
        app.session()
            .is_some_and(|s| s.measured_frames() == s.simulation().len())
    });
    let woken = Arc::new(AtomicBool::new(false));
    {
        let woken = woken.clone();
        harness
            .state()
            .session()
            .unwrap()
            .set_waker(move || woken.store(true, Ordering::SeqCst));
    }
    let shown = harness.state().displayed_count;
    harness.state_mut().params_mut().droplet_size = 1.5;
    // One frame sends the request.
    harness.step();
    let start = Instant::now();
    while !woken.load(Ordering::SeqCst) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the render worker never woke the UI"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    harness.step();
    assert!(
        harness.state().displayed_count > shown,
        "the frame after the wake shows the new image"
    );
}

/// `edit DIR` uses the air emitters of the folder's scene.json, as
/// `render DIR` does, when the preset defines none.
#[test]
fn a_folder_opens_with_the_air_emitters_of_its_scene_json() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path());
    std::fs::write(
        dir.path().join("scene.json"),
        r#"{"Configuration": {"sim2D": true, "particleRadius": 0.01, "dataExportFPS": 25},
            "kanagawa": {"air_emitters": [{"center": [0.3, 0.1, 0], "radius": 0.05, "rate": 8, "air": 0.8, "start": 0}]}}"#,
    )
    .unwrap();
    let mut harness = harness(dir.path());
    wait_loaded(&mut harness);
    let emitters = harness.state().emitters();
    assert_eq!(emitters.len(), 1, "the scene's emitter: {emitters:?}");
    assert_eq!(emitters[0].center, Vec3::new(0.3, 0.1, 0.0));
}

/// A preset file that does not parse is never silently replaced by the
/// defaults: its error, naming the file, is shown in the editor.
#[test]
fn a_broken_preset_file_shows_its_error() {
    let (dir, mut harness) = loaded_editor();
    let path = dir.path().join("broken.toml");
    std::fs::write(&path, "[shape]\ndroplet_size = \"big\"\n").unwrap();
    let before = harness.state().params().clone();
    harness
        .state_mut()
        .apply_preset(kanagawa::gui::PresetRef::File(path));
    run_until(&mut harness, "the preset file read", |app| {
        !app.is_loading_preset()
    });
    settle_ui(&mut harness);
    // Nothing is silently reset: the values stay as they were.
    assert_eq!(harness.state().params(), &before);
    let errors = harness.state().errors();
    assert!(
        errors.iter().any(|e| e.contains("broken.toml")),
        "the error names the file: {errors:?}"
    );
    assert!(
        harness.query_by_label_contains("broken.toml").is_some(),
        "the error is shown in the window"
    );
}

/// A scene.json beside the frames that cannot be used is not silently
/// ignored: the editor's info panel says why, naming the file.
#[test]
fn a_broken_scene_file_shows_its_error() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path());
    std::fs::write(dir.path().join("scene.json"), "{ \"Configuration\": [1, 2").unwrap();
    let mut harness = harness(dir.path());
    wait_loaded(&mut harness);
    settle_ui(&mut harness);
    let notes = &harness
        .state()
        .session()
        .unwrap()
        .simulation()
        .info()
        .warnings;
    assert!(
        notes.iter().any(|n| n.contains("scene.json")),
        "the reader's note names the file: {notes:?}"
    );
    assert!(
        harness.query_by_label_contains("scene.json").is_some(),
        "the note is shown in the window"
    );
}

#[test]
fn exporting_a_ten_frame_range_writes_a_video_of_ten_frames() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path());
    let out = dir.path().join("clip.mp4");
    let mut harness = harness(dir.path());
    wait_loaded(&mut harness);
    harness.state_mut().open_export(&out, (2, 11), (320, 180));
    settle_ui(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Button, "Export")
        .click();
    harness.step();
    run_until(&mut harness, "the export", |app| {
        !app.export_status().0 && app.export_status().1.is_some()
    });
    let (_, message) = harness.state().export_status();
    assert!(out.is_file(), "no video: {message:?}");
    match common::ffprobe_frames(&out) {
        Some((frames, w, h)) => {
            assert_eq!(frames, 10);
            assert_eq!((w, h), (320, 180));
        }
        None => eprintln!(
            "note: ffprobe is not installed; checked only that {} exists",
            out.display()
        ),
    }
    // Exporting again asks before replacing the file.
    let before = std::fs::read(&out).unwrap();
    harness
        .get_by_role_and_label(egui::accesskit::Role::Button, "Export")
        .click();
    settle_ui(&mut harness);
    assert!(
        harness.query_by_label("Replace").is_some(),
        "no confirmation before replacing"
    );
    harness.get_by_label("Keep it").click();
    settle_ui(&mut harness);
    assert!(harness.query_by_label("Replace").is_none());
    assert_eq!(std::fs::read(&out).unwrap(), before);
}

#[test]
fn exporting_svg_from_the_dialog_writes_one_svg_per_frame() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path());
    let out = dir.path().join("vector");
    let mut harness = harness(dir.path());
    wait_loaded(&mut harness);
    harness.state_mut().open_export(&out, (2, 4), (160, 90));
    settle_ui(&mut harness);
    harness
        .get_by_role_and_label(
            egui::accesskit::Role::CheckBox,
            "SVG (vector paths of the 2D layers) instead of PNG",
        )
        .click();
    settle_ui(&mut harness);
    assert!(harness.query_by_label_contains("SVG sequence").is_some());
    harness
        .get_by_role_and_label(egui::accesskit::Role::Button, "Export")
        .click();
    harness.step();
    run_until(&mut harness, "the export", |app| {
        !app.export_status().0 && app.export_status().1.is_some()
    });
    let (_, message) = harness.state().export_status();
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap_or_else(|e| panic!("no folder ({e}): {message:?}"))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // Frames 2..4, named by their frame numbers as `render` names them.
    assert_eq!(
        names,
        ["frame_0002.svg", "frame_0003.svg", "frame_0004.svg"],
        "{message:?}"
    );
    let svg = std::fs::read_to_string(out.join("frame_0002.svg")).unwrap();
    assert!(svg.contains("viewBox=\"0 0 160 90\"") && svg.contains("<g id=\"water\""));
}

#[test]
fn a_reference_picture_beside_the_viewport_gives_the_look_its_colours() {
    let (_dir, mut harness) = loaded_editor();
    let photo =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/palette/rocket-320.jpg");
    harness.state_mut().open_reference(photo.clone());
    run_until(&mut harness, "the reference picture", |app| {
        app.reference().is_some()
    });
    settle_ui(&mut harness);
    // The palette, at a click.
    harness.get_by_label("Take its palette").click();
    settle_ui(&mut harness);
    let palette = kanagawa::palette::palette_from_file(&photo).unwrap();
    for (key, colour) in palette.assignments() {
        assert_eq!(
            harness.state().params().get(key),
            Some(ParamValue::Color(colour)),
            "{key}"
        );
    }
    // The eyedropper: find the background's control, arm it, then click
    // the picture.
    harness.get_by_label("find").focus();
    harness.get_by_label("find").type_text("background colour");
    settle_ui(&mut harness);
    harness.get_by_label("pick").click();
    settle_ui(&mut harness);
    assert_eq!(harness.state().eyedropper(), Some("background"));
    // (The picture is the editor's one image widget; the viewport is painted.)
    harness.get_by_role(egui::accesskit::Role::Image).click();
    settle_ui(&mut harness);
    assert_eq!(harness.state().eyedropper(), None);
    let picked = harness.state().params().background;
    let image = image::open(&photo).unwrap().to_rgba8();
    let near = image.pixels().any(|p| {
        p.0[..3]
            .iter()
            .zip(&picked.0[..3])
            .all(|(a, b)| (*a as i32 - *b as i32).abs() <= 40)
    });
    assert!(near, "{picked} is no colour of the picture");
    assert_ne!(
        picked,
        palette.assignments()[0].1,
        "the pick did not change the background"
    );
    harness.get_by_label("Close").click();
    settle_ui(&mut harness);
    assert!(harness.state().reference().is_none());
}

#[test]
fn keyframes_are_set_retimed_dragged_and_undone_from_the_controls() {
    let (_dir, mut harness) = loaded_editor();
    harness.get_by_label("find").focus();
    harness.get_by_label("find").type_text("droplet_size");
    settle_ui(&mut harness);
    let keys = |h: &Harness<'_, EditorApp>| -> Vec<i64> {
        h.state()
            .params()
            .keys
            .track("droplet_size")
            .map(|t| t.keys.keys().copied().collect())
            .unwrap_or_default()
    };
    // The key button keys the value at the first frame (number 1).
    harness.get_by_label("key droplet size").click();
    settle_ui(&mut harness);
    assert_eq!(keys(&harness), vec![1]);
    // At the last frame the slider sets a second key; the value of the
    // frames before stays.
    harness.get_by_label(">|").click();
    settle_ui(&mut harness);
    assert_eq!(harness.state().current_frame(), 11);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "droplet size")
        .set_value_accesskit(1.6);
    settle_ui(&mut harness);
    assert_eq!(keys(&harness), vec![1, 12]);
    let params = harness.state().params().clone();
    assert_eq!(params.at_frame(1).droplet_size, 1.1, "fountain-2d's");
    assert_eq!(params.at_frame(12).droplet_size, 1.6);
    let middle = params.at_frame(6).droplet_size;
    assert!(1.1 < middle && middle < 1.6, "{middle}");
    // The viewport draws the last frame with the keyed value.
    let keyed = settled_image(&mut harness);
    // K over the control removes the key at this frame; undo brings it back.
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "droplet size")
        .hover();
    harness.step();
    harness.key_press(egui::Key::K);
    settle_ui(&mut harness);
    assert_eq!(keys(&harness), vec![1]);
    assert_ne!(settled_image(&mut harness).pixels, keyed.pixels);
    harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle_ui(&mut harness);
    assert_eq!(keys(&harness), vec![1, 12], "undo covers keys");
    assert_eq!(settled_image(&mut harness).pixels, keyed.pixels);
    // Drag the last key to the middle of the curve: it moves to a frame
    // between, and the value there is its.
    let from = harness
        .get_by_label("key of droplet size at frame 12")
        .rect()
        .center();
    let start = harness
        .get_by_label("key of droplet size at frame 1")
        .rect()
        .center();
    let to = egui::pos2(0.5 * (start.x + from.x), from.y);
    harness.drag_at(from);
    harness.step();
    for t in [0.25f32, 0.5, 0.75, 1.0] {
        harness.hover_at(from + (to - from) * t);
        harness.step();
    }
    harness.drop_at(to);
    settle_ui(&mut harness);
    let moved = keys(&harness);
    assert_eq!(moved.len(), 2, "{moved:?}");
    assert!((5..=8).contains(&moved[1]), "{moved:?}");
    let at = harness.state().params().at_frame(moved[1]).droplet_size;
    assert_eq!(at, 1.6);
    // Interpolation: constant holds the first key's value up to the next.
    harness.get_by_label("interpolation").click();
    settle_ui(&mut harness);
    harness.get_by_label("constant").click();
    settle_ui(&mut harness);
    let params = harness.state().params().clone();
    assert_eq!(
        params.keys.track("droplet_size").unwrap().interpolation,
        kanagawa::params::Interpolation::Constant
    );
    assert_eq!(params.at_frame(moved[1] - 1).droplet_size, 1.1);
}

#[test]
fn a_b_compare_splits_the_viewport_between_the_values_and_a_snapshot_or_a_preset() {
    let (_dir, mut harness) = loaded_editor();
    harness.key_press(egui::Key::End);
    let a = settled_image(&mut harness);
    harness.get_by_label("View").click();
    settle_ui(&mut harness);
    harness
        .get_by_label("Compare with a snapshot of these values")
        .click();
    settle_ui(&mut harness);
    let settled_b = |h: &mut Harness<'_, EditorApp>| {
        h.step();
        run_until(h, "B's image", |app| app.compare_settled());
        h.step();
        h.state().compare_image().unwrap()
    };
    // B is the values as they were: the same image of the same frame.
    let (b, frame) = settled_b(&mut harness);
    assert_eq!(frame, 11);
    assert_eq!((b.width, b.height), (a.width, a.height));
    assert_eq!(b.pixels, a.pixels, "a snapshot draws what A drew");
    // A goes on changing; B stays.
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "droplet size")
        .set_value_accesskit(1.6);
    harness.step();
    let a2 = settled_image(&mut harness);
    assert_ne!(a2.pixels, a.pixels);
    let (b2, _) = settled_b(&mut harness);
    assert_eq!(b2.pixels, b.pixels, "B is the snapshot's");
    // Both follow the scrubber.
    harness.key_press(egui::Key::ArrowLeft);
    harness.step();
    let _ = settled_image(&mut harness);
    let (_, frame) = settled_b(&mut harness);
    assert_eq!(frame, 10);
    assert_eq!(harness.state().displayed_frame(), Some(10));
    // The divider drags.
    assert_eq!(harness.state().compare_split(), Some(0.5));
    let at = harness.get_by_label("compare divider").rect().center();
    harness.drag_at(at);
    harness.step();
    for dx in [20.0, 40.0, 60.0] {
        harness.hover_at(at + egui::vec2(dx, 0.0));
        harness.step();
    }
    harness.drop_at(at + egui::vec2(60.0, 0.0));
    harness.step();
    let split = harness.state().compare_split().unwrap();
    assert!(split > 0.55, "{split}");
    // Swap: the values become the snapshot's, B the changed ones.
    harness.get_by_label("View").click();
    settle_ui(&mut harness);
    harness.get_by_label("Swap A and B").click();
    harness.step();
    assert_eq!(harness.state().params().droplet_size, 1.1);
    // A preset with other state parameters: B has its own visual state.
    harness.get_by_label("View").click();
    settle_ui(&mut harness);
    harness.get_by_label("Compare with a preset").click();
    settle_ui(&mut harness);
    harness.get_by_label("splash-2d").click();
    harness.step();
    let (b3, _) = settled_b(&mut harness);
    assert_ne!(b3.pixels, b.pixels);
    let splash = kanagawa::params::builtin_preset("splash-2d")
        .unwrap()
        .params(kanagawa::sequence::Dimension::Two);
    let compare = harness.state().editor().compare().unwrap();
    assert_eq!(compare.label(), "splash-2d");
    assert_eq!(compare.params().kappa_star, splash.kappa_star);
    assert_eq!(compare.split(), split, "the divider stays where it was");
    harness.get_by_label("View").click();
    settle_ui(&mut harness);
    harness.get_by_label("Stop comparing").click();
    harness.step();
    assert!(harness.state().editor().compare().is_none());
}
