//! Marks a build without `../shared/data` (the real simulations beside the
//! project) with `cfg(no_shared_data)`: the tests that read it are then
//! ignored with their reason, not passed, and this script names them in
//! one line (`cargo test` shows them as ignored).

use std::path::Path;

/// The attribute that ignores a test when the data is missing.
const MARK: &str = "cfg_attr(no_shared_data, ignore";

fn main() {
    println!("cargo::rustc-check-cfg=cfg(no_shared_data)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=tests");
    println!("cargo::rerun-if-env-changed=CI");
    // Read when the script runs (not `env!`, fixed when it was compiled):
    // a moved or copied checkout looks beside itself.
    let root = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let data = Path::new(&root).join("../shared/data");
    // A folder that appears or goes makes this run again (its own mtime,
    // not every file under it).
    println!("cargo::rerun-if-changed={}", data.join("..").display());
    if data.is_dir() {
        return;
    }
    println!("cargo::rustc-cfg=no_shared_data");
    let mut skipped = Vec::new();
    if let Ok(entries) = std::fs::read_dir("tests") {
        let mut files: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for path in files {
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let mut lines = text.lines();
            while let Some(line) = lines.next() {
                if !line.contains(MARK) {
                    continue;
                }
                // The test's name: the next `fn` line.
                if let Some(name) = lines
                    .by_ref()
                    .find_map(|l| l.trim().strip_prefix("fn ").map(str::to_owned))
                {
                    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
                    let name = name.split('(').next().unwrap_or_default().to_owned();
                    skipped.push(format!("{stem}::{name}"));
                }
            }
        }
    }
    println!(
        "cargo::warning={} is missing: {} tests that read it are ignored: {}",
        data.display(),
        skipped.len(),
        skipped.join(", ")
    );
}
