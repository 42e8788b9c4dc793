//! The presets shipped in `presets/`, built into the binary so that
//! `--preset wave-2d` works from anywhere.

use std::path::Path;

use super::preset::{Preset, PresetError, PresetErrorKind};

/// (name, TOML text) of every shipped preset.
pub const BUILTIN_PRESETS: &[(&str, &str)] = &[
    ("wave-2d", include_str!("../../presets/wave-2d.toml")),
    (
        "fountain-2d",
        include_str!("../../presets/fountain-2d.toml"),
    ),
    ("bubbles-2d", include_str!("../../presets/bubbles-2d.toml")),
    ("rain-2d", include_str!("../../presets/rain-2d.toml")),
    ("splash-2d", include_str!("../../presets/splash-2d.toml")),
    ("cartoon-2d", include_str!("../../presets/cartoon-2d.toml")),
    ("wave-3d", include_str!("../../presets/wave-3d.toml")),
    (
        "fountain-3d",
        include_str!("../../presets/fountain-3d.toml"),
    ),
    ("bubbles-3d", include_str!("../../presets/bubbles-3d.toml")),
];

/// A shipped preset by name.
pub fn builtin_preset(name: &str) -> Option<Preset> {
    BUILTIN_PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(n, text)| {
            let mut preset = Preset::parse(text)
                .unwrap_or_else(|e| panic!("shipped preset {n} is invalid: {e}"));
            if preset.name.is_empty() {
                preset.name = n.to_string();
            }
            preset
        })
}

/// A preset by file path, or by the name of a shipped one.
pub fn resolve_preset(name_or_path: &str) -> Result<Preset, PresetError> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        return Preset::load(path);
    }
    shipped_preset(name_or_path)
}

/// A shipped preset by name; an unknown name is an error listing the
/// shipped ones.
pub fn shipped_preset(name: &str) -> Result<Preset, PresetError> {
    builtin_preset(name).ok_or_else(|| {
        PresetErrorKind::NotFound {
            name: name.to_string(),
            shipped: BUILTIN_PRESETS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", "),
        }
        .into()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_preset_parses_and_names_itself() {
        for (name, _) in BUILTIN_PRESETS {
            let p = builtin_preset(name).unwrap();
            assert_eq!(&p.name, name);
            assert!(!p.description.is_empty(), "{name} has no description");
        }
        assert!(
            resolve_preset("no-such-preset")
                .unwrap_err()
                .to_string()
                .contains("wave-2d")
        );
    }
}
