//! The editor driven headless with egui_kittest: a harness on a folder and
//! the waits the editor tests share.

use std::path::Path;
use std::time::{Duration, Instant};

use egui_kittest::Harness;
use kanagawa::gui::{EditorApp, EditorOptions, InputSource};

/// The editor with `options` (saved settings ignored), 1280×800, on wgpu.
pub fn editor(options: EditorOptions) -> Harness<'static, EditorApp> {
    let options = EditorOptions {
        ignore_saved: true,
        ..options
    };
    Harness::builder()
        .with_size(egui::Vec2::new(1280.0, 800.0))
        .wgpu()
        .build_eframe(move |cc| EditorApp::new(cc, options))
}

/// The editor on the simulation in `dir`, stylized with `preset`.
pub fn editor_on(dir: &Path, preset: &str) -> Harness<'static, EditorApp> {
    editor(EditorOptions {
        input: Some(InputSource::Path(dir.to_path_buf())),
        preset: Some(preset.into()),
        ..Default::default()
    })
}

/// Steps the UI (background threads keep working) until `done` holds; the
/// timeout only guards against a hang.
pub fn run_until(
    harness: &mut Harness<'_, EditorApp>,
    what: &str,
    mut done: impl FnMut(&EditorApp) -> bool,
) {
    let start = Instant::now();
    while !done(harness.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}; errors: {:?}, workers: {:?}",
            harness.state().errors(),
            harness.state().live_workers()
        );
        harness.step();
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits until the simulation and its preset are loaded, every frame's
/// visual state is ready and a first image is shown.
pub fn wait_loaded(harness: &mut Harness<'_, EditorApp>) {
    run_until(harness, "the simulation and a first image", |app| {
        !app.is_loading()
            && !app.is_loading_preset()
            && app
                .session()
                .is_some_and(|s| s.ready_frames() == s.simulation().len())
            && app.displayed_count > 0
    });
}

/// Steps until egui's windows and labels show the latest state (windows
/// take a frame to size).
pub fn settle_ui(harness: &mut Harness<'_, EditorApp>) {
    for _ in 0..4 {
        harness.step();
    }
}
