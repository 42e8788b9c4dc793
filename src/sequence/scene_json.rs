//! Settings from a SPlisHSPlasH `scene.json` beside the frames: export
//! frame rate, particle radius, 2D flag and rest density.

use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneSettings {
    pub path: PathBuf,
    pub fps: Option<f32>,
    pub radius: Option<f32>,
    pub two_d: Option<bool>,
    pub rest_density: Option<f32>,
}

/// Looks for `scene.json` in the frames' folder and its parent.
pub fn find_scene_settings(frames_dir: &Path) -> Option<Result<SceneSettings, String>> {
    let candidates = [
        frames_dir.join("scene.json"),
        frames_dir.parent()?.join("scene.json"),
    ];
    let path = candidates.into_iter().find(|p| p.is_file())?;
    Some(read_scene_settings(&path))
}

pub fn read_scene_settings(path: &Path) -> Result<SceneSettings, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not valid JSON: {e}", path.display()))?;
    let config = json
        .get("Configuration")
        .ok_or_else(|| format!("{}: no `Configuration` section", path.display()))?;
    let number = |v: Option<&serde_json::Value>| v.and_then(|v| v.as_f64()).map(|x| x as f32);
    Ok(SceneSettings {
        path: path.to_path_buf(),
        fps: number(config.get("dataExportFPS")).filter(|f| *f > 0.0),
        radius: number(config.get("particleRadius")).filter(|r| *r > 0.0),
        // SPlisHSPlasH simulates in 3D unless `sim2D` is set.
        two_d: Some(
            config
                .get("sim2D")
                .and_then(|v| v.as_bool())
                .unwrap_or(false),
        ),
        rest_density: json
            .get("Materials")
            .and_then(|m| m.get(0))
            .and_then(|m| number(m.get("density0")))
            .filter(|d| *d > 0.0),
    })
}
