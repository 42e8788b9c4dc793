//! The fuzz targets' logic, one function per input kind, each taking the
//! raw bytes of one input. `fuzz/fuzz_targets/*.rs` (cargo-fuzz, nightly)
//! call [`check`]; `tests/fuzz_corpus.rs` replays every corpus file through
//! the same function on stable. A target panics when an invariant breaks:
//! a reader panicked, an error does not name the file, a reader allocated
//! more than its budget (a bounded multiple of the input's size, see
//! [`alloc_budget`]; only measured where [`PeakAlloc`] is the global
//! allocator), or what was read does not hold together.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::formats::{self, Format};
use crate::params::Preset;
use crate::sequence::{self, Dimension, ParticleFrame, Simulation, SimulationOptions};

/// The fuzz targets, by name (the file names under `fuzz/fuzz_targets/` and
/// the folders under `fuzz/corpus/`).
pub const TARGETS: &[&str] = &[
    "reader_bgeo",
    "reader_vtk",
    "reader_vtu",
    "reader_ply",
    "reader_text",
    "discover",
    "preset",
    "scene_json",
    "state_file",
];

/// Runs target `name` on one input, checking its invariants and, where
/// [`PeakAlloc`] is the global allocator, that its peak allocation stays
/// within [`alloc_budget`]. Returns the input's error message, if any.
pub fn check(name: &str, data: &[u8]) -> Option<String> {
    let (error, peak) = measure(|| run(name, data));
    let budget = alloc_budget(name, data);
    assert!(
        peak <= budget,
        "{name}: an input of {} bytes made the reader allocate {peak} bytes at its peak \
         (budget {budget})",
        data.len()
    );
    error
}

/// Runs target `name` on one input (its invariants only); returns the
/// input's error message (the first, where a target reads twice), if any.
pub fn run(name: &str, data: &[u8]) -> Option<String> {
    match name {
        "reader_bgeo" => reader(Format::Bgeo, "bgeo", data),
        "reader_vtk" => reader(Format::VtkLegacy, "vtk", data),
        "reader_vtu" => reader(Format::VtkXml, "vtu", data),
        "reader_ply" => reader(Format::Ply, "ply", data),
        "reader_text" => reader(Format::Text, "csv", data),
        "discover" => discover(data),
        "preset" => preset(data),
        "scene_json" => scene_json(data),
        "state_file" => state_file(data),
        other => panic!("no fuzz target `{other}` (known: {})", TARGETS.join(", ")),
    }
}

/// The most a target may allocate at its peak for an input: a bounded
/// multiple of what the input holds. Compressed data counts at what it can
/// inflate to (zlib and gzip inflate at most 1032 to 1); a frame's arrays
/// take at most 8 bytes per input byte (an i64 from a 1-byte value) per
/// copy, and a reader keeps a few copies while it resolves a frame.
///
/// A `scene.json` is the exception: a few hundred bytes describe a scene
/// of millions of particles, whose initial lattice the reader lays out to
/// count them. Its reader is bounded by the scene limits instead
/// ([`MOST_PARTICLES`](crate::scenes::splishsplash::MOST_PARTICLES) and
/// [`MOST_DOMAIN_CELLS`](crate::scenes::splishsplash::MOST_DOMAIN_CELLS)):
/// 1 GiB at most, whatever the file says.
pub fn alloc_budget(name: &str, data: &[u8]) -> usize {
    const FIXED: usize = 4 << 20;
    if name == "scene_json" {
        return 1 << 30;
    }
    let compressed = match name {
        "reader_bgeo" | "reader_vtk" | "reader_vtu" | "reader_ply" | "reader_text" => {
            formats::bgeo::is_gzip(data)
                || (name == "reader_vtu" && contains(data, b"vtkZLibDataCompressor"))
        }
        "state_file" => true,
        _ => false,
    };
    let expanded = if compressed {
        data.len().saturating_mul(1032)
    } else {
        data.len()
    };
    expanded.saturating_mul(64).saturating_add(FIXED)
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// Asserts that an error message names the input file; returns it.
fn names_file(message: String, path: &Path) -> Option<String> {
    let name = path.file_name().expect("a file name").to_string_lossy();
    assert!(
        message.contains(name.as_ref()),
        "the error does not name the file {}: {message}",
        path.display()
    );
    Some(message)
}

/// A particle reader: the bytes as a file of `format`, then the frame
/// resolved (ids, non-finite values) as a simulation's first frame is.
fn reader(format: Format, extension: &str, data: &[u8]) -> Option<String> {
    let path = PathBuf::from(format!("fuzz-input.{extension}"));
    let raw = match formats::parse_as(format, &path, data) {
        Ok(raw) => raw,
        Err(e) => return names_file(e.to_string(), &path),
    };
    let n = raw.len();
    for a in &raw.attributes {
        assert_eq!(
            a.data.len(),
            a.components * n,
            "attribute `{}` does not hold a value per particle",
            a.name
        );
    }
    let dimension = sequence::detect_dimension(&raw.positions);
    match ParticleFrame::from_raw(&raw, 0, 0.0, dimension) {
        Ok(frame) => {
            assert_eq!(frame.len(), n);
            None
        }
        Err(e) => names_file(e.in_file(&path).to_string(), &path),
    }
}

/// A scratch folder for one input, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Self {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("kanagawa-fuzz-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("a scratch folder");
        Self(path)
    }
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Sequence discovery: the first line of the input is what the user opens
/// (a pattern such as `frame_####.vtk`, a file or folder name, empty for
/// the folder itself), every other line a file to create in the folder
/// (`dir/name` makes a subfolder). Every frame file holds the same small
/// CSV table, `scene.json` a minimal scene.
fn discover(data: &[u8]) -> Option<String> {
    let text = String::from_utf8_lossy(data);
    let mut lines = text.split('\n');
    let input = lines.next().unwrap_or("").trim_end_matches('\r');
    let scratch = Scratch::new();
    let root = scratch.path();
    for name in lines.take(64) {
        let name = name.trim_end_matches('\r');
        let parts: Vec<&str> = name.split('/').collect();
        if name.is_empty()
            || name.len() > 200
            || name.contains('\0')
            || parts.len() > 3
            || parts
                .iter()
                .any(|p| p.is_empty() || *p == "." || *p == "..")
        {
            continue;
        }
        let path = root.join(name);
        if let Some(parent) = path.parent()
            && std::fs::create_dir_all(parent).is_err()
        {
            continue;
        }
        let content: &[u8] = if name.ends_with("scene.json") {
            br#"{"Configuration": {"particleRadius": 0.025, "sim2D": true}}"#
        } else {
            b"x,y,id\n0,0,1\n0.05,0,2\n"
        };
        let _ = std::fs::write(&path, content);
    }
    // (Only paths inside the scratch folder: an absolute path or `..`
    // would open the fuzzing machine's own files.)
    if input.contains('\0') || input.starts_with('/') || input.split('/').any(|p| p == "..") {
        return None;
    }
    let target = if input.is_empty() {
        root.to_path_buf()
    } else {
        root.join(input)
    };
    let under_root = |message: String| {
        assert!(
            message.contains(&root.display().to_string()),
            "the error does not name the file or folder: {message}"
        );
        Some(message)
    };
    match sequence::discover(&target) {
        Err(e) => under_root(e.to_string()),
        Ok(found) => {
            assert!(!found.files.is_empty(), "a sequence without frames");
            for w in found.files.windows(2) {
                assert!(w[0].number < w[1].number, "frames out of order");
            }
            for &(a, b) in &found.gaps {
                assert!(a <= b, "an empty gap");
                assert!(
                    !found.files.iter().any(|f| (a..=b).contains(&f.number)),
                    "a gap over a present frame"
                );
            }
            match Simulation::open(&target, SimulationOptions::default()) {
                Ok(sim) => {
                    assert_eq!(sim.len(), found.files.len());
                    None
                }
                Err(e) => under_root(e.to_string()),
            }
        }
    }
}

/// A preset file; one that loads also gives its parameters in both
/// dimensions and survives writing and reading back.
fn preset(data: &[u8]) -> Option<String> {
    let scratch = Scratch::new();
    let path = scratch.path().join("fuzz-input.toml");
    std::fs::write(&path, data).expect("writing the input");
    match Preset::load(&path) {
        Err(e) => names_file(e.to_string(), &path),
        Ok(preset) => {
            let _ = preset.params(Dimension::Two);
            let _ = preset.params(Dimension::Three);
            let text = preset.to_toml();
            let back = Preset::parse(&text).unwrap_or_else(|e| {
                panic!("a loaded preset does not read back: {e}\n{text}");
            });
            assert_eq!(back, preset, "a preset changes when written and read back");
            None
        }
    }
}

/// A `scene.json`: both of its readers, the settings beside frames and the
/// scene for the built-in solver.
fn scene_json(data: &[u8]) -> Option<String> {
    let scratch = Scratch::new();
    let dir = scratch.path().join("fuzzscene");
    std::fs::create_dir(&dir).expect("a scene folder");
    let path = dir.join("scene.json");
    std::fs::write(&path, data).expect("writing the input");
    let settings = match sequence::scene_json::read_scene_settings(&path) {
        Err(e) => names_file(e.to_string(), &path),
        Ok(_) => None,
    };
    let scene = match crate::scenes::splishsplash::read_splishsplash_scene(&path) {
        Err(e) => names_file(e.to_string(), &path),
        Ok(scene) => {
            assert!(scene.spec.validate().is_ok(), "a scene read is not valid");
            None
        }
    };
    scene.or(settings)
}

/// A state file of the farm step: opened, and its first frames read (with
/// the particle count a frame claims, as a simulation of that size would).
fn state_file(data: &[u8]) -> Option<String> {
    use crate::state::state_file::{StateFile, StateFileError};
    let scratch = Scratch::new();
    let path = scratch.path().join("fuzz-input.state");
    std::fs::write(&path, data).expect("writing the input");
    let file = match StateFile::open(&path) {
        Ok(file) => file,
        Err(e) => return names_file(e.to_string(), &path),
    };
    let mut first_error = None;
    for index in 0..file.len().min(8) {
        let error = match file.frame(index, 4096) {
            Ok(frame) => {
                assert_eq!(frame.len(), 4096);
                None
            }
            Err(StateFileError::Particles { held, .. }) if held <= 1 << 16 => {
                match file.frame(index, held) {
                    Ok(frame) => {
                        assert_eq!(frame.len(), held);
                        None
                    }
                    Err(e) => names_file(e.to_string(), &path),
                }
            }
            Err(e) => names_file(e.to_string(), &path),
        };
        first_error = first_error.or(error);
    }
    first_error
}

/// A global allocator that counts the bytes in use and their peak, for
/// [`measure`]. Install it with `#[global_allocator]` in a fuzz target or
/// test binary.
pub struct PeakAlloc;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

impl PeakAlloc {
    fn grow(size: usize) {
        let now = IN_USE.fetch_add(size, Ordering::Relaxed) + size;
        PEAK.fetch_max(now, Ordering::Relaxed);
    }
    fn shrink(size: usize) {
        IN_USE.fetch_sub(size, Ordering::Relaxed);
    }
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for PeakAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        INSTALLED.store(true, Ordering::Relaxed);
        // SAFETY: the caller's layout, as for `System`.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            Self::grow(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        INSTALLED.store(true, Ordering::Relaxed);
        // SAFETY: as above.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            Self::grow(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) };
        Self::shrink(layout.size());
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `System`.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            Self::shrink(layout.size());
            Self::grow(new_size);
        }
        p
    }
}

/// Runs `f` and returns its result with the most bytes it had allocated
/// at once beyond what was in use before (0 when [`PeakAlloc`] is not the
/// global allocator). Counts every thread: measure one input at a time.
pub fn measure<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = IN_USE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let out = f();
    let peak = PEAK.load(Ordering::Relaxed).saturating_sub(before);
    if INSTALLED.load(Ordering::Relaxed) {
        (out, peak)
    } else {
        (out, 0)
    }
}
