//! Settings from a SPlisHSPlasH `scene.json` beside the frames: export
//! frame rate, particle radius, 2D flag and rest density; and, from the
//! `kanagawa` section that `kanagawa simulate` adds, the scene's air
//! emitters.

use std::path::{Path, PathBuf};

use super::AirEmitterError;

/// A `scene.json` that cannot be used, naming the file and the key. A
/// variant that wraps another error shows it in its own message, so it does
/// not also report it as `source()` (the command line prints the chain).
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: not valid JSON: {error}", path.display())]
    Json {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error("{}: no `Configuration` section", path.display())]
    NoConfiguration { path: PathBuf },
    #[error("{}: `kanagawa.air_emitters` must be a list", path.display())]
    AirEmittersNotAList { path: PathBuf },
    /// Air emitter `number` (1, 2, … in the list) does not have the
    /// emitter's form (a missing `center`, an unknown key).
    #[error("{}: air emitter {number}: {error}", path.display())]
    AirEmitterSyntax {
        path: PathBuf,
        number: usize,
        error: serde_json::Error,
    },
    /// Air emitter `number` has a value out of range.
    #[error("{}: air emitter {number}: {error}", path.display())]
    AirEmitter {
        path: PathBuf,
        number: usize,
        error: AirEmitterError,
    },
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneSettings {
    pub path: PathBuf,
    pub fps: Option<f32>,
    pub radius: Option<f32>,
    pub two_d: Option<bool>,
    pub rest_density: Option<f32>,
    /// `kanagawa.air_emitters` (empty when absent).
    pub air_emitters: Vec<super::AirEmitter>,
}

/// Looks for `scene.json` in the frames' folder and its parent.
pub fn find_scene_settings(frames_dir: &Path) -> Option<Result<SceneSettings, SceneFileError>> {
    let candidates = [
        frames_dir.join("scene.json"),
        frames_dir.parent()?.join("scene.json"),
    ];
    let path = candidates.into_iter().find(|p| p.is_file())?;
    Some(read_scene_settings(&path))
}

pub fn read_scene_settings(path: &Path) -> Result<SceneSettings, SceneFileError> {
    let text = std::fs::read_to_string(path).map_err(|error| SceneFileError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|error| SceneFileError::Json {
            path: path.to_path_buf(),
            error,
        })?;
    let config = json
        .get("Configuration")
        .ok_or_else(|| SceneFileError::NoConfiguration {
            path: path.to_path_buf(),
        })?;
    let number = |v: Option<&serde_json::Value>| v.and_then(|v| v.as_f64()).map(|x| x as f32);
    let air_emitters = match json.get("kanagawa").and_then(|k| k.get("air_emitters")) {
        None => Vec::new(),
        Some(list) => read_air_emitters(path, list)?,
    };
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
        air_emitters,
    })
}

/// `[{center: [x, y, z], radius, rate, air, start, end?}, …]` (the serde
/// form of [`AirEmitter`](super::AirEmitter)).
fn read_air_emitters(
    path: &Path,
    list: &serde_json::Value,
) -> Result<Vec<super::AirEmitter>, SceneFileError> {
    let items = list
        .as_array()
        .ok_or_else(|| SceneFileError::AirEmittersNotAList {
            path: path.to_path_buf(),
        })?;
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let e: super::AirEmitter = serde_json::from_value(item.clone()).map_err(|error| {
                SceneFileError::AirEmitterSyntax {
                    path: path.to_path_buf(),
                    number: i + 1,
                    error,
                }
            })?;
            e.validate().map_err(|error| SceneFileError::AirEmitter {
                path: path.to_path_buf(),
                number: i + 1,
                error,
            })?;
            Ok(e)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_air_emitters_of_the_kanagawa_section() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("scene.json");
        std::fs::write(
            &path,
            r#"{"Configuration": {"sim2D": true, "particleRadius": 0.01, "dataExportFPS": 25},
                "Materials": [{"density0": 1000}],
                "kanagawa": {"air_emitters": [{"center": [0, 0.08, 0], "radius": 0.08, "rate": 8, "air": 0.8, "start": 0}]}}"#,
        )
        .unwrap();
        let s = read_scene_settings(&path).unwrap();
        assert_eq!(s.air_emitters.len(), 1);
        let e = s.air_emitters[0];
        assert_eq!(e.center, glam::Vec3::new(0.0, 0.08, 0.0));
        assert_eq!((e.radius, e.rate, e.air, e.end), (0.08, 8.0, 0.8, f32::MAX));
        std::fs::write(
            &path,
            r#"{"Configuration": {}, "kanagawa": {"air_emitters": [{"radius": 1}]}}"#,
        )
        .unwrap();
        assert!(
            read_scene_settings(&path)
                .unwrap_err()
                .to_string()
                .contains("center")
        );
        std::fs::write(
            &path,
            r#"{"Configuration": {}, "kanagawa": {"air_emitters": [{"center": [0, 0, 0], "radius": 1, "rte": 3}]}}"#,
        )
        .unwrap();
        let e = read_scene_settings(&path).unwrap_err().to_string();
        assert!(
            e.contains("air emitter 1") && e.contains("rte"),
            "an unknown key is an error: {e}"
        );
        std::fs::write(&path, r#"{"Configuration": {}}"#).unwrap();
        assert!(read_scene_settings(&path).unwrap().air_emitters.is_empty());
    }
}
