//! The user's own presets, in the user's config folder (listed in the
//! background: the UI thread never reads the disk).

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, channel};

use crate::session::Workers;

/// `$XDG_CONFIG_HOME/kanagawa/presets` (or `~/.config/kanagawa/presets`).
pub fn user_preset_dir() -> PathBuf {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("kanagawa").join("presets")
}

/// The user's presets, by name.
pub fn user_presets() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(user_preset_dir())
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

/// Lists [`user_presets`] on a background thread; the UI is woken when the
/// list is ready.
pub fn scan_user_presets(ctx: &egui::Context, workers: &Workers) -> Receiver<Vec<PathBuf>> {
    let (tx, rx) = channel();
    let ctx = ctx.clone();
    workers
        .spawn("kanagawa-presets", move || {
            let _ = tx.send(user_presets());
            ctx.request_repaint();
        })
        .expect("spawn the preset listing thread");
    rx
}
