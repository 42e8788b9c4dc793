//! Presets in the editor: the shipped ones and the user's own (in the
//! user's config folder), opening and saving, and what is unsaved.

use std::path::{Path, PathBuf};

use crate::params::{AirEmitter, Params, Preset};
use crate::render::image::write_atomically;
use crate::sequence::Dimension;

/// Which preset the editor holds and what it was when loaded or saved.
#[derive(Debug, Clone)]
pub struct PresetState {
    pub name: String,
    /// The user's file, for Save; `None` for a shipped preset (Save asks for a file).
    pub path: Option<PathBuf>,
    pub saved_params: Params,
    pub saved_emitters: Vec<AirEmitter>,
}

impl PresetState {
    pub fn new(
        name: impl Into<String>,
        path: Option<PathBuf>,
        params: &Params,
        emitters: &[AirEmitter],
    ) -> Self {
        Self {
            name: name.into(),
            path,
            saved_params: params.clone(),
            saved_emitters: emitters.to_vec(),
        }
    }
    pub fn is_dirty(&self, params: &Params, emitters: &[AirEmitter]) -> bool {
        &self.saved_params != params || self.saved_emitters != emitters
    }
}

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

/// Writes a preset holding every parameter (through a temporary file).
pub fn save_preset(
    path: &Path,
    name: &str,
    params: &Params,
    dimension: Dimension,
    emitters: &[AirEmitter],
) -> Result<(), String> {
    let preset = Preset::from_params(name, params, Some(dimension), emitters.to_vec());
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    write_atomically(path, preset.to_toml().as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))
}
