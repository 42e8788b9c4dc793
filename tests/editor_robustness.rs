//! The editor survives bad input and cancelled work (issue 13, item 3):
//! each test drives the real `EditorApp` as a user would (drops files on
//! the window, clicks cancel, opens presets) and checks that nothing
//! panicked, that the error is on screen naming the file and what is
//! wrong, that the open simulation and its values were not reset, that no
//! worker thread is left running, and that no partial file is left behind.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use common::editor::{editor, editor_on, run_until, settle_ui, wait_loaded};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use kanagawa::formats::{bgeo, ply};
use kanagawa::gui::{EditorApp, EditorOptions, InputSource, PresetRef};
use kanagawa::params::{ParamValue, Params};

const R: f32 = 0.01;
/// The open simulation's own threads, which live as long as it is open.
const SESSION: [&str; 2] = ["kanagawa-render", "kanagawa-state"];

/// The particles of frame `k` of a small 2D scene: a resting pool and a
/// block of `block`² particles falling into it.
fn frame_at(k: usize, block: usize) -> kanagawa::formats::RawFrame {
    common::falling_block(k, R, (60, 12), block, Vec3::new(0.5, 0.5, 0.0))
}

/// Writes frames 1..=`frames` as SPlisHSPlasH names them.
fn write_sequence(dir: &Path, frames: usize) {
    std::fs::create_dir_all(dir).unwrap();
    for k in 0..frames {
        let file = std::fs::File::create(dir.join(format!("ParticleData_Fluid_{}.bgeo", k + 1)));
        bgeo::write(file.unwrap(), &frame_at(k, 8)).unwrap();
    }
}

/// Waits until the editor's background threads are exactly `expected`
/// (in any order): a cancelled or superseded job has ended.
fn wait_workers(harness: &mut Harness<'_, EditorApp>, expected: &[&str]) {
    let mut expected = expected.to_vec();
    expected.sort_unstable();
    run_until(harness, &format!("only {expected:?} to run"), |app| {
        let mut live = app.live_workers();
        live.sort_unstable();
        live == expected
    });
}

/// What must survive a failed open or a failed preset.
#[derive(Debug, PartialEq)]
struct Kept {
    pattern: String,
    frames: usize,
    params: Params,
    preset: String,
    dirty: bool,
}

fn kept(app: &EditorApp) -> Kept {
    let session = app.session().expect("a simulation is open");
    Kept {
        pattern: session.simulation().info().source.clone(),
        frames: session.simulation().len(),
        params: app.params().clone(),
        preset: app.preset_name().to_string(),
        dirty: app.is_dirty(),
    }
}

/// The editor on a fresh 12-frame sequence, loaded, with an unsaved tweak
/// made through the droplet size slider (so a reset would show).
fn tweaked_editor() -> (tempfile::TempDir, Harness<'static, EditorApp>) {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(&dir.path().join("sim"), 12);
    let mut harness = editor_on(&dir.path().join("sim"), "fountain-2d");
    wait_loaded(&mut harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Slider, "droplet size")
        .set_value_accesskit(1.6);
    harness.step();
    assert_eq!(
        harness.state().params().get("droplet_size"),
        Some(ParamValue::Float(1.6))
    );
    assert!(harness.state().is_dirty());
    (dir, harness)
}

/// A file dropped on the window, as the platform hands it to egui.
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn drop_on_window(harness: &mut Harness<'_, EditorApp>, path: &Path) {
    harness
        .input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.to_path_buf())));
    harness.step();
}

/// Drops `path`, waits for the load to end, and returns the error it shows
/// (the status bar's last one), checking that it is on screen.
fn drop_and_expect_error(harness: &mut Harness<'_, EditorApp>, path: &Path) -> String {
    let errors_before = harness.state().errors().len();
    drop_on_window(harness, path);
    assert!(harness.state().is_loading(), "the drop started no load");
    run_until(harness, "the dropped file's load", |app| !app.is_loading());
    settle_ui(harness);
    let errors = harness.state().errors();
    assert_eq!(errors.len(), errors_before + 1, "one new error: {errors:?}");
    let error = errors.last().unwrap().clone();
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(error.contains(&*name), "the error names the file: {error}");
    assert!(
        harness.query_by_label_contains(&name).is_some(),
        "the error is shown in the window: {error}"
    );
    error
}

/// Opens the export dialog on frames 1–40 at 640×360 to `target` and
/// clicks Export.
fn start_export(harness: &mut Harness<'_, EditorApp>, target: &Path) {
    harness.state_mut().open_export(target, (1, 40), (640, 360));
    settle_ui(harness);
    harness
        .get_by_role_and_label(egui::accesskit::Role::Button, "Export")
        .click();
    harness.step();
}

/// Every file under `dir` whose name says it is temporary or partial.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            if path.is_dir() {
                stack.push(path);
            } else if name.starts_with('.') || name.ends_with(".tmp") || name.ends_with(".partial")
            {
                out.push(path);
            }
        }
    }
    out
}

/// The largest single allocation since [`LARGEST_ALLOCATION`] was last
/// reset: reading a 1 GB file whole would need one of about 1 GB (the
/// other tests of this file, running alongside, never come near 256 MB).
static LARGEST_ALLOCATION: AtomicUsize = AtomicUsize::new(0);

struct Counting;

// SAFETY: every call is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST_ALLOCATION.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST_ALLOCATION.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST_ALLOCATION.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn dropping_files_that_are_no_particle_files_shows_why_and_keeps_the_simulation() {
    let (dir, mut harness) = tweaked_editor();
    let before = kept(harness.state());
    // A PDF (unknown format), and prose in a .txt (a text table by name).
    let pdf = dir.path().join("report.pdf");
    std::fs::write(
        &pdf,
        b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n1 0 obj << /Type /Catalog >>\n",
    )
    .unwrap();
    let error = drop_and_expect_error(&mut harness, &pdf);
    assert!(error.contains("not recognised"), "{error}");
    let notes = dir.path().join("notes.txt");
    std::fs::write(
        &notes,
        "Shot 12: the wave should break earlier.\nAsk Kai.\n",
    )
    .unwrap();
    let error = drop_and_expect_error(&mut harness, &notes);
    assert!(error.contains("name the columns"), "{error}");
    assert_eq!(kept(harness.state()), before, "the simulation was reset");
    wait_workers(&mut harness, &SESSION);
}

#[test]
fn dropping_an_empty_folder_shows_why_and_keeps_the_simulation() {
    let (dir, mut harness) = tweaked_editor();
    let before = kept(harness.state());
    let empty = dir.path().join("nothing-here");
    std::fs::create_dir(&empty).unwrap();
    let error = drop_and_expect_error(&mut harness, &empty);
    assert!(error.contains("no particle files"), "{error}");
    assert_eq!(kept(harness.state()), before, "the simulation was reset");
    wait_workers(&mut harness, &SESSION);
}

/// 1 GB files of random bytes (sparse: random first bytes, the rest a
/// hole, so they cost no disk) are refused from their first bytes, by
/// content or by the magic number their name calls for, never read whole.
#[test]
fn dropping_a_1gb_random_file_is_refused_from_its_first_bytes() {
    let (dir, mut harness) = tweaked_editor();
    let before = kept(harness.state());
    let mut rng = common::Rng::new(13);
    LARGEST_ALLOCATION.store(0, Ordering::Relaxed);
    for (name, expect) in [
        ("noise.bin", "not recognised"),
        ("noise.bgeo", "not a BGEO file"),
        ("noise.csv", "not UTF-8"),
    ] {
        let path = dir.path().join(name);
        let head: Vec<u8> = (0..256 * 1024).map(|_| rng.next_u64() as u8).collect();
        std::fs::write(&path, &head).unwrap();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(1 << 30)
            .unwrap();
        let error = drop_and_expect_error(&mut harness, &path);
        assert!(error.contains(expect), "{name}: {error}");
        std::fs::remove_file(&path).unwrap();
    }
    let largest = LARGEST_ALLOCATION.load(Ordering::Relaxed);
    assert!(
        largest < 256 << 20,
        "a file was read into memory ({} MB allocated at once)",
        largest >> 20
    );
    assert_eq!(kept(harness.state()), before, "the simulation was reset");
    wait_workers(&mut harness, &SESSION);
}

/// A folder with particle files of several formats and names, other files,
/// a PLY file under a .bgeo name and a broken last frame: the largest
/// group opens, what was set aside is noted, the broken frame's error
/// names it once the visual state reaches it, and the rest works.
#[test]
fn a_folder_of_mixed_formats_opens_its_largest_sequence_and_names_the_broken_frame() {
    let dir = tempfile::tempdir().unwrap();
    let mixed = dir.path().join("mixed");
    write_sequence(&mixed, 6);
    // Frame 3 is a PLY file under the sequence's name: read by its content.
    let mut bytes = Vec::new();
    ply::write(&mut bytes, &frame_at(2, 8)).unwrap();
    std::fs::write(mixed.join("ParticleData_Fluid_3.bgeo"), bytes).unwrap();
    // Frame 6 is broken (cut short).
    let last = mixed.join("ParticleData_Fluid_6.bgeo");
    let whole = std::fs::read(&last).unwrap();
    std::fs::write(&last, &whole[..whole.len() / 2]).unwrap();
    // Other formats and other files beside it.
    let mut bytes = Vec::new();
    kanagawa::formats::vtk_legacy::write(&mut bytes, &frame_at(0, 4)).unwrap();
    std::fs::write(mixed.join("preview_1.vtk"), &bytes).unwrap();
    std::fs::write(mixed.join("preview_2.vtk"), &bytes).unwrap();
    std::fs::write(mixed.join("notes.txt"), "the wave should break earlier\n").unwrap();
    std::fs::write(mixed.join("thumbnail.png"), b"\x89PNG\r\n\x1a\n").unwrap();

    let mut harness = editor_on(&mixed, "fountain-2d");
    run_until(&mut harness, "the folder's load", |app| !app.is_loading());
    run_until(&mut harness, "the broken frame's error", |app| {
        app.session().is_some_and(|s| s.error().is_some())
    });
    settle_ui(&mut harness);
    let app = harness.state();
    assert!(app.errors().is_empty(), "{:?}", app.errors());
    let session = app.session().unwrap();
    assert_eq!(session.simulation().len(), 6);
    assert!(
        session
            .simulation()
            .info()
            .source
            .contains("ParticleData_Fluid_{}.bgeo"),
        "{}",
        session.simulation().info().source
    );
    let notes = session.simulation().info().warnings.join("\n");
    assert!(notes.contains("preview_{}.vtk"), "{notes}");
    let error = session.error().unwrap().to_string();
    assert!(error.contains("ParticleData_Fluid_6.bgeo"), "{error}");
    let ready = session.ready_frames();
    assert!(
        (1..6).contains(&ready),
        "{ready} frames ready before the broken one"
    );
    assert!(
        harness
            .query_by_label_contains("ParticleData_Fluid_6.bgeo")
            .is_some(),
        "the error is shown in the window: {error}"
    );
    // The readable frames show (the ply one included), the broken one does not crash.
    harness.key_press(egui::Key::Home);
    for _ in 0..5 {
        harness.key_press(egui::Key::ArrowRight);
        harness.step();
    }
    run_until(&mut harness, "a rendered frame", |app| {
        app.displayed_count > 0
    });
    wait_workers(&mut harness, &SESSION);
}

/// Cancelling the opening of a folder of large frames: the open
/// simulation stays, the status bar says it was cancelled, and the loading
/// thread ends.
#[test]
fn cancelling_a_load_keeps_the_simulation_and_ends_the_loading_thread() {
    let (dir, mut harness) = tweaked_editor();
    // Large frames take a while to read; if this machine reads them before
    // the click lands, try again with larger ones.
    let mut cancelled = None;
    for (attempt, block) in [(1, 500), (2, 1000)] {
        let big = dir.path().join(format!("big{attempt}"));
        std::fs::create_dir(&big).unwrap();
        for k in 0..3 {
            let file = std::fs::File::create(big.join(format!("frame_{k}.bgeo"))).unwrap();
            bgeo::write(std::io::BufWriter::new(file), &frame_at(k, block)).unwrap();
        }
        let before = kept(harness.state());
        drop_on_window(&mut harness, &big);
        if !harness.state().is_loading() {
            continue;
        }
        harness.get_by_label("cancel").click();
        harness.step();
        if !harness.state().is_loading()
            && harness
                .state()
                .notice()
                .is_some_and(|n| n.contains("cancelled"))
        {
            cancelled = Some(before);
            break;
        }
        eprintln!("note: attempt {attempt} loaded before the click; trying larger frames");
        wait_loaded(&mut harness);
    }
    let before = cancelled.expect("the load could not be cancelled in time");
    settle_ui(&mut harness);
    let notice = harness.state().notice().unwrap().to_string();
    assert!(
        notice.contains("big"),
        "the notice names the folder: {notice}"
    );
    assert!(harness.query_by_label_contains("cancelled").is_some());
    wait_workers(&mut harness, &SESSION);
    // The load's result, had it come, was not opened.
    settle_ui(&mut harness);
    assert_eq!(kept(harness.state()), before, "the simulation was replaced");
    assert!(
        harness.state().errors().is_empty(),
        "{:?}",
        harness.state().errors()
    );
}

/// The built-in scene the simulation tests run: small, but many frames.
fn scene(seed: u64) -> InputSource {
    InputSource::Scene {
        name: "splash-2d".into(),
        particles: 1500,
        seed,
    }
}

fn open(harness: &mut Harness<'_, EditorApp>, source: InputSource) {
    harness.state_mut().open(source);
    harness.step();
}

/// Waits until the built-in scene has simulated at least one frame.
fn wait_simulating(harness: &mut Harness<'_, EditorApp>) {
    run_until(harness, "the first simulated frame", |app| {
        app.loading_progress().is_some_and(|(done, _)| done >= 1)
    });
    let (done, total) = harness.state().loading_progress().unwrap();
    assert!(
        done < total,
        "the simulation ended before it was interrupted"
    );
}

/// Cancelling a built-in scene's simulation mid-way: the open simulation
/// stays, the simulation thread ends, the cache holds no partial frame and
/// is not taken as complete.
#[test]
fn cancelling_a_simulation_mid_way_keeps_the_simulation_and_leaves_no_partial_frame() {
    let cache = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path(), 12);
    let mut harness = editor(EditorOptions {
        input: Some(InputSource::Path(dir.path().to_path_buf())),
        preset: Some("fountain-2d".into()),
        simulation_cache: Some(cache.path().to_path_buf()),
        ..Default::default()
    });
    wait_loaded(&mut harness);
    let before = kept(harness.state());
    open(&mut harness, scene(7));
    wait_simulating(&mut harness);
    harness.get_by_label("cancel").click();
    harness.step();
    assert!(!harness.state().is_loading());
    wait_workers(&mut harness, &SESSION);
    settle_ui(&mut harness);
    assert!(harness.query_by_label_contains("cancelled").is_some());
    assert_eq!(kept(harness.state()), before, "the simulation was replaced");
    assert!(
        harness.state().errors().is_empty(),
        "{:?}",
        harness.state().errors()
    );
    assert_eq!(leftovers(cache.path()), Vec::<PathBuf>::new());
    let spec = kanagawa::scenes::scene("splash-2d", Some(1500), 7).unwrap();
    let run = cache.path().join(kanagawa::scenes::run::cache_key(&spec));
    assert!(run.is_dir(), "the simulation never started");
    assert!(!kanagawa::scenes::run::is_complete(&spec, &run));
}

/// Cancelling an export mid-way (a video, then a PNG sequence) and closing
/// the editor during one: no output file, no temporary file, no export
/// thread left; the editor goes on.
#[test]
fn cancelling_an_export_mid_way_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(&dir.path().join("sim"), 40);
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let mut harness = editor_on(&dir.path().join("sim"), "fountain-2d");
    wait_loaded(&mut harness);
    for target in [out.join("clip.mp4"), out.join("frames")] {
        start_export(&mut harness, &target);
        // Mid-way: the visual state is done and frames are being written.
        run_until(&mut harness, "the first exported frame", |app| {
            app.export_progress().is_some_and(|p| p > 0.52)
        });
        harness
            .get_by_role_and_label(egui::accesskit::Role::Button, "Cancel")
            .click();
        run_until(&mut harness, "the export to stop", |app| {
            !app.export_status().0
        });
        settle_ui(&mut harness);
        let message = harness.state().export_status().1.unwrap_or_default();
        assert!(message.contains("cancelled"), "{message}");
        assert!(harness.query_by_label_contains("cancelled").is_some());
        wait_workers(&mut harness, &SESSION);
        assert_eq!(leftovers(&out), Vec::<PathBuf>::new());
        if target.extension().is_some() {
            assert!(!target.exists(), "a cancelled video was left");
        } else {
            // The frames done are complete images.
            for entry in std::fs::read_dir(&target).into_iter().flatten().flatten() {
                image::open(entry.path()).unwrap_or_else(|e| {
                    panic!("{}: a partial image ({e})", entry.path().display())
                });
            }
        }
    }
    // Closing the window mid-export cancels it and cleans up before it ends.
    let target = out.join("closing.mp4");
    start_export(&mut harness, &target);
    run_until(&mut harness, "the export to start", |app| {
        app.export_progress().is_some_and(|p| p > 0.0)
    });
    assert!(
        harness.state_mut().shutdown(Duration::from_secs(60)),
        "threads left after closing: {:?}",
        harness.state().live_workers()
    );
    assert!(!target.exists());
    assert_eq!(leftovers(&out), Vec::<PathBuf>::new());
}

/// Opening another simulation while the first is still being simulated:
/// the first is cancelled (its thread ends, no partial frame), the second
/// opens. Then opening a third while the second's visual state is still
/// being computed: the second's workers end, one session's remain.
#[test]
fn opening_a_second_simulation_while_the_first_is_computing() {
    let cache = tempfile::tempdir().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (second, third) = (dir.path().join("second"), dir.path().join("third"));
    write_sequence(&second, 40);
    write_sequence(&third, 12);
    let mut harness = editor(EditorOptions {
        input: Some(scene(11)),
        preset: Some("fountain-2d".into()),
        simulation_cache: Some(cache.path().to_path_buf()),
        ..Default::default()
    });
    wait_simulating(&mut harness);
    drop_on_window(&mut harness, &second);
    run_until(&mut harness, "the second simulation", |app| {
        !app.is_loading() && app.session().is_some()
    });
    let pattern = |app: &EditorApp| app.session().unwrap().simulation().info().source.clone();
    assert!(pattern(harness.state()).contains("second"));
    // The second's visual state is under way (40 frames) when the third opens.
    let ready = harness.state().session().unwrap().ready_frames();
    drop_on_window(&mut harness, &third);
    wait_loaded(&mut harness);
    assert!(pattern(harness.state()).contains("third"));
    eprintln!("the second simulation had {ready} of 40 frames ready when the third was opened");
    wait_workers(&mut harness, &SESSION);
    assert!(
        harness.state().errors().is_empty(),
        "{:?}",
        harness.state().errors()
    );
    assert_eq!(leftovers(cache.path()), Vec::<PathBuf>::new());
}

/// Applies a preset file as File › Open preset does, and returns its error.
fn apply_broken_preset(harness: &mut Harness<'_, EditorApp>, path: &Path) -> String {
    let before = kept(harness.state());
    harness
        .state_mut()
        .apply_preset(PresetRef::File(path.to_path_buf()));
    run_until(harness, "the preset file read", |app| {
        !app.is_loading_preset()
    });
    settle_ui(harness);
    assert_eq!(kept(harness.state()), before, "the values were reset");
    let error = harness.state().errors().last().cloned().unwrap_or_default();
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(error.contains(&*name), "the error names the file: {error}");
    assert!(
        harness.query_by_label_contains(&name).is_some(),
        "the error is shown in the window"
    );
    error
}

/// Starting the editor with a broken preset: its error is shown and says
/// that the defaults are used.
fn start_with_preset(preset: &str, dir: &Path) -> String {
    let mut harness = editor(EditorOptions {
        input: Some(InputSource::Path(dir.to_path_buf())),
        preset: Some(preset.into()),
        ..Default::default()
    });
    wait_loaded(&mut harness);
    settle_ui(&mut harness);
    let errors = harness.state().errors().to_vec();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("default values"), "{}", errors[0]);
    assert_eq!(harness.state().preset_name(), "defaults");
    assert!(
        harness
            .query_by_label_contains("preset not applied")
            .is_some()
    );
    wait_workers(&mut harness, &SESSION);
    errors[0].clone()
}

#[test]
fn a_preset_with_an_unknown_key_shows_its_error_and_changes_nothing() {
    let (dir, mut harness) = tweaked_editor();
    let path = dir.path().join("typo.toml");
    std::fs::write(&path, "[shape]\ndroplet_sise = 1.2\n").unwrap();
    let error = apply_broken_preset(&mut harness, &path);
    assert!(
        error.contains("unknown parameter `droplet_sise`"),
        "{error}"
    );
    wait_workers(&mut harness, &SESSION);
    drop(harness);
    // At startup too, and for a shipped preset's name that does not exist.
    let error = start_with_preset(path.to_str().unwrap(), &dir.path().join("sim"));
    assert!(
        error.contains("typo.toml") && error.contains("droplet_sise"),
        "{error}"
    );
    let error = start_with_preset("wave-2D", &dir.path().join("sim"));
    assert!(
        error.contains("wave-2D") && error.contains("wave-2d"),
        "{error}"
    );
}

#[test]
fn a_preset_with_an_out_of_range_value_shows_its_error_and_changes_nothing() {
    let (dir, mut harness) = tweaked_editor();
    let path = dir.path().join("huge.toml");
    std::fs::write(&path, "[shape]\ndroplet_size = 1000.0\n").unwrap();
    let error = apply_broken_preset(&mut harness, &path);
    assert!(
        error.contains("droplet_size") && error.contains("out of range"),
        "{error}"
    );
    wait_workers(&mut harness, &SESSION);
    drop(harness);
    let error = start_with_preset(path.to_str().unwrap(), &dir.path().join("sim"));
    assert!(
        error.contains("huge.toml") && error.contains("out of range"),
        "{error}"
    );
}
