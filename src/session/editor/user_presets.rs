//! The user's own presets, in the user's config folder (listed in the
//! background: the UI thread never reads the disk).

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, channel};

use crate::session::{Waker, Workers};

/// `$XDG_CONFIG_HOME/kanagawa/presets` (or `~/.config/kanagawa/presets`).
pub fn user_preset_dir() -> PathBuf {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("kanagawa").join("presets")
}

/// The user's presets, by name: none when the folder does not exist yet,
/// an error that names the folder when it cannot be listed.
pub fn user_presets() -> Result<Vec<PathBuf>, String> {
    presets_in(&user_preset_dir())
}

/// The `.toml` files of `dir`, by name (see [`user_presets`]).
pub fn presets_in(dir: &std::path::Path) -> Result<Vec<PathBuf>, String> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("cannot list the presets in {}: {e}", dir.display())),
    };
    let mut out: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    out.sort();
    Ok(out)
}

/// Lists [`user_presets`] on a background thread; `wake` is called when
/// the list is ready.
pub fn scan_user_presets(wake: Waker, workers: &Workers) -> Receiver<Result<Vec<PathBuf>, String>> {
    let (tx, rx) = channel();
    workers
        .spawn("kanagawa-presets", move || {
            let _ = tx.send(user_presets());
            wake();
        })
        .expect("spawn the preset listing thread");
    rx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_folder_has_no_presets_and_a_file_in_its_place_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(presets_in(&dir.path().join("not yet")), Ok(Vec::new()));
        std::fs::write(dir.path().join("b.toml"), "").unwrap();
        std::fs::write(dir.path().join("a.toml"), "").unwrap();
        std::fs::write(dir.path().join("notes.txt"), "").unwrap();
        assert_eq!(
            presets_in(dir.path()),
            Ok(vec![dir.path().join("a.toml"), dir.path().join("b.toml")])
        );
        // A file where the folder should be cannot be listed: said, with its name.
        let why = presets_in(&dir.path().join("a.toml")).unwrap_err();
        assert!(why.contains("a.toml"), "{why}");
    }
}
