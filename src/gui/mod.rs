//! The desktop editor (eframe + egui, wgpu): widgets over the headless
//! [`crate::session::Editor`], which holds the policy (opening, presets,
//! playback, the preview scheduler). Everything it computes happens in
//! background threads; the UI queues commands and shows results.

mod activity_log;
mod app;
mod compare_ui;
mod dialogs;
mod export_ui;
mod frame;
mod inspect;
mod keys_ui;
mod menu;
mod params_ui;
mod preset_panel;
mod preview;
mod reference;
mod status;
mod timeline;
mod viewport;

pub use crate::session::{InputSource, PresetRef};
pub use app::{EditorApp, EditorOptions};

/// Opens the editor window on an input (default: the embedded scene).
pub fn run(options: EditorOptions) -> anyhow::Result<()> {
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("kanagawa")
            .with_inner_size([1400.0, 860.0])
            .with_min_inner_size([720.0, 480.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "kanagawa",
        native,
        Box::new(move |cc| Ok(Box::new(EditorApp::new(cc, options)))),
    )
    .map_err(|e| anyhow::anyhow!("the editor window could not be opened: {e}"))
}
