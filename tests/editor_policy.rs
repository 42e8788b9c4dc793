//! The editor's policy, headless: [`kanagawa::session::Editor`] driven by
//! commands on a small synthetic simulation, with time given explicitly.
//! No window, no egui, no wgpu (these run with `--no-default-features`
//! too): opening, resuming, scrubbing and playback, a drag then its
//! release, cancelling a load, an export.

mod common;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};
use kanagawa::export::ExportSettings;
use kanagawa::formats::bgeo;
use kanagawa::params::{ParamValue, Preset};
use kanagawa::sequence::{Dimension, FrameRange};
use kanagawa::session::editor::{PlaneView, Resume, SETTLE_S};
use kanagawa::session::{
    Command, Detail, Document, Editor, EditorConfig, ExportRequest, Framing, InputSource, Playback,
    PlaybackCommand, PresetRef, Renderer,
};

const R: f32 = 0.01;
const FRAMES: usize = 12;
/// The viewport the tests lay out, in points (one pixel each).
const VIEWPORT: Vec2 = Vec2::new(160.0, 120.0);

/// A 12-frame 2D sequence: a resting pool and a block falling into it.
fn write_sequence(dir: &Path) {
    for k in 0..FRAMES {
        let frame = common::falling_block(k, R, (30, 6), 4, Vec3::new(0.3, 0.3, 0.0));
        let file = dir.join(format!("ParticleData_Fluid_{}.bgeo", k + 1));
        bgeo::write(std::fs::File::create(file).unwrap(), &frame).unwrap();
    }
}

/// A folder with the test sequence (alive as long as the guard).
fn sequence() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    write_sequence(dir.path());
    dir
}

/// A fresh start's configuration on `dir` with `preset`; `wakes` counts
/// the editor's calls of its waker.
fn config(dir: &Path, preset: &str, wakes: &Arc<AtomicUsize>) -> EditorConfig {
    let wakes = wakes.clone();
    EditorConfig {
        input: Some(InputSource::Path(dir.to_path_buf())),
        preset: Some(preset.into()),
        waker: Arc::new(move || {
            wakes.fetch_add(1, Ordering::SeqCst);
        }),
        ..EditorConfig::new(dir.join("scene-cache"))
    }
}

/// Polls (at the fixed time `now`: playback does not move) until `done`
/// holds; the timeout only guards against a hang.
fn wait(editor: &mut Editor, now: f64, what: &str, mut done: impl FnMut(&Editor) -> bool) {
    let start = Instant::now();
    loop {
        editor.poll(now);
        if done(editor) {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}; errors: {:?}",
            editor.errors()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits until the simulation is open with its preset and every frame's
/// visual state is ready (then nothing in the background changes what the
/// scheduler sees).
fn wait_loaded(editor: &mut Editor) {
    wait(editor, 0.0, "the simulation and its visual state", |e| {
        !e.is_loading()
            && !e.is_loading_preset()
            && e.session()
                .is_some_and(|s| s.ready_frames() == s.simulation().len())
    });
    assert!(editor.errors().is_empty(), "{:?}", editor.errors());
}

/// The editor on the test sequence, loaded, its viewport laid out.
fn loaded(dir: &Path) -> Editor {
    let mut editor = Editor::new(config(dir, "fountain-2d", &Arc::default()));
    wait_loaded(&mut editor);
    editor.apply(Command::Viewport {
        size: VIEWPORT,
        pixels_per_point: 1.0,
    });
    editor
}

/// The id, frame and detail of the latest request.
fn asked(editor: &Editor) -> (u64, usize, Detail) {
    let r = editor.requested().expect("a render was asked for");
    (r.id, r.frame, r.detail)
}

fn shipped(name: &str) -> Preset {
    PresetRef::Builtin(name.into()).load().unwrap().unwrap()
}

#[test]
fn opening_a_folder_takes_its_preset_opens_at_its_first_frame_and_fits_the_view() {
    let dir = sequence();
    let wakes = Arc::new(AtomicUsize::new(0));
    let mut editor = Editor::new(config(dir.path(), "fountain-2d", &wakes));
    assert!(editor.is_loading());
    let describe = editor.loader().unwrap().describe().to_string();
    assert!(
        describe.contains(&*dir.path().to_string_lossy()),
        "{describe}"
    );
    assert!(editor.session().is_none());
    wait_loaded(&mut editor);
    assert!(
        wakes.load(Ordering::SeqCst) > 0,
        "the loader woke the caller"
    );
    let session = editor.session().unwrap();
    assert_eq!(session.simulation().len(), FRAMES);
    assert_eq!(editor.frames(), FRAMES);
    assert_eq!(editor.document().preset_name(), "fountain-2d");
    assert_eq!(
        editor.params(),
        &shipped("fountain-2d").params(Dimension::Two)
    );
    assert!(!editor.document().is_dirty());
    assert_eq!(
        editor.current_frame(),
        0,
        "a folder opens at its first frame"
    );
    assert_eq!(
        editor.source(),
        &InputSource::Path(dir.path().to_path_buf())
    );
    // Nothing is asked for before the viewport is laid out.
    assert_eq!(editor.update(0.0), None);
    assert!(editor.requested().is_none());
    assert_eq!(editor.view(), None);
    editor.apply(Command::Viewport {
        size: VIEWPORT,
        pixels_per_point: 1.0,
    });
    // The opening view fits the scene in the viewport.
    let view = editor.view().expect("fitted to the laid-out viewport");
    let seen = view.world_rect(VIEWPORT);
    let (lo, hi) = editor.scene_bounds().unwrap();
    assert!(seen.min.cmple(lo).all() && seen.max.cmpge(hi).all());
    assert!(editor.space_bounds().is_none(), "a 2D scene");
    // The first render: the first frame, in full, at the viewport's size,
    // on the CPU (there is no GPU preview).
    editor.update(0.0);
    let request = editor.requested().unwrap().clone();
    assert_eq!((request.frame, request.detail), (0, Detail::Full));
    assert_eq!((request.width, request.height), (160, 120));
    assert_eq!(request.renderer, Renderer::Cpu);
    assert_eq!(request.target, Framing::Plane(seen));
    // Half the preview resolution on a screen of two pixels per point:
    // the same pixels.
    editor.apply(Command::SetPreviewScale(0.5));
    editor.apply(Command::Viewport {
        size: VIEWPORT,
        pixels_per_point: 2.0,
    });
    editor.update(0.0);
    assert_eq!(
        editor.requested().unwrap().id,
        request.id,
        "nothing changed"
    );
}

#[test]
fn the_last_runs_input_comes_back_at_its_frame_with_its_unsaved_values() {
    let dir = sequence();
    // What the last run left: this input, at frame 7, droplets resized.
    let mut doc = Document::new(Dimension::Two, Vec::new());
    let fountain = shipped("fountain-2d");
    doc.apply(PresetRef::Builtin("fountain-2d".into()), Some(&fountain));
    doc.params.droplet_size = 1.5;
    let resume = Resume {
        input: InputSource::Path(dir.path().to_path_buf()),
        preset: PresetRef::Builtin("fountain-2d".into()),
        values: Some(doc.to_preset("fountain-2d").to_toml()),
        playback: Playback {
            frame: 7,
            ..Playback::default()
        },
    };
    let start = |input: Option<InputSource>| {
        let mut editor = Editor::new(EditorConfig {
            resume: Some(resume.clone()),
            input,
            ..EditorConfig::new(dir.path().join("scene-cache"))
        });
        wait_loaded(&mut editor);
        editor
    };
    let editor = start(None);
    assert_eq!(editor.current_frame(), 7);
    assert_eq!(editor.params().droplet_size, 1.5);
    assert!(editor.document().is_dirty(), "unsaved values of the preset");
    assert_eq!(editor.document().preset_name(), "fountain-2d");
    // The same values go on to the next run.
    let next = editor.resume_point();
    assert_eq!(next.input, resume.input);
    assert_eq!(next.playback.frame, 7);
    assert_eq!(
        Preset::parse(next.values.as_deref().unwrap())
            .unwrap()
            .params(Dimension::Two)
            .droplet_size,
        1.5
    );
    drop(editor);
    // Another input: its first frame, the preset's own values.
    let other = sequence();
    let editor = start(Some(InputSource::Path(other.path().to_path_buf())));
    assert_eq!(editor.current_frame(), 0);
    assert_eq!(editor.params(), &fountain.params(Dimension::Two));
    assert!(!editor.document().is_dirty());
}

#[test]
fn scrubbing_asks_for_the_frame_scrubbed_to_and_playback_follows_the_callers_clock() {
    let dir = sequence();
    let mut editor = loaded(dir.path());
    editor.update(0.0);
    let (first, frame, detail) = asked(&editor);
    assert_eq!((frame, detail), (0, Detail::Full));
    let mut last = first;
    for k in [5, 11, 3] {
        editor.apply(Command::Playback(PlaybackCommand::Seek(k)));
        assert_eq!(editor.current_frame(), k);
        editor.update(0.0);
        let (id, frame, detail) = asked(&editor);
        assert!(id > last, "a new request for frame {k}");
        // The frame alone is not an edit: scrubbing asks for full images.
        assert_eq!((frame, detail), (k, Detail::Full));
        last = id;
    }
    // Nothing changed: nothing more is asked for.
    editor.update(0.0);
    assert_eq!(asked(&editor).0, last);
    // Past the end: the last frame.
    editor.apply(Command::Playback(PlaybackCommand::Seek(99)));
    assert_eq!(editor.current_frame(), FRAMES - 1);
    editor.apply(Command::Playback(PlaybackCommand::Seek(3)));
    editor.update(0.0);
    // The image that arrives shows it.
    wait(&mut editor, 0.0, "the render of frame 3", |e| {
        e.render_settled()
    });
    let shown = editor.shown().unwrap();
    assert_eq!((shown.requested_frame, shown.shown_frame), (3, 3));
    assert_eq!((shown.image.width, shown.image.height), (160, 120));
    assert_eq!(shown.detail, Detail::Full);
    // Playback moves by the time the caller gives: 25 fps, 0.1 s = 2 frames.
    assert_eq!(editor.playback().fps, 25.0);
    editor.poll(10.0);
    assert_eq!(editor.current_frame(), 3, "paused: time moves nothing");
    editor.apply(Command::Playback(PlaybackCommand::Play));
    editor.poll(10.0);
    assert_eq!(editor.current_frame(), 3, "no time has passed");
    editor.poll(10.1);
    assert_eq!(editor.current_frame(), 5);
    assert_eq!(
        editor.update(10.1),
        Some(0.03),
        "playing: called again soon"
    );
    editor.apply(Command::Playback(PlaybackCommand::Pause));
    editor.poll(20.0);
    assert_eq!(editor.current_frame(), 5, "paused");
    assert_eq!(editor.update(20.0), None, "nothing to wait for");
}

#[test]
fn a_drag_asks_for_coarse_images_and_its_release_for_the_full_one_after_the_settle_time() {
    let dir = sequence();
    let mut editor = loaded(dir.path());
    assert_eq!(editor.update(0.0), None);
    let (full, _, detail) = asked(&editor);
    assert_eq!(detail, Detail::Full);
    let view = editor.view().unwrap();
    let pan = |by: f32| PlaneView {
        center: [view.center[0] + by, view.center[1]],
        ..view
    };
    // Dragging: each move of the view asks for a coarse image.
    editor.apply(Command::BeginDrag);
    editor.apply(Command::SetView(pan(0.01)));
    let wake = editor.update(1.0).expect("called again to refine");
    assert!((wake - (SETTLE_S + 0.01)).abs() < 1e-9, "{wake}");
    let (coarse, _, detail) = asked(&editor);
    assert!(coarse > full);
    assert_eq!(detail, Detail::Coarse);
    editor.apply(Command::SetView(pan(0.02)));
    editor.update(1.05);
    let (moved, frame, detail) = asked(&editor);
    assert!(moved > coarse);
    assert_eq!((frame, detail), (0, Detail::Coarse));
    let target = editor.requested().unwrap().target;
    assert_eq!(
        target,
        Framing::Plane(pan(0.02).world_rect(VIEWPORT)),
        "the moved view"
    );
    // Released: still coarse until it has rested for SETTLE_S.
    editor.apply(Command::EndDrag);
    let wake = editor.update(1.1).expect("called again to refine");
    assert!((wake - (SETTLE_S - 0.05 + 0.01)).abs() < 1e-9, "{wake}");
    assert_eq!(asked(&editor).0, moved, "nothing new asked for yet");
    // Rested: the full image of the same view.
    assert_eq!(editor.update(1.05 + SETTLE_S + 1e-3), None);
    let (refined, frame, detail) = asked(&editor);
    assert!(refined > moved);
    assert_eq!((frame, detail), (0, Detail::Full));
    assert_eq!(editor.requested().unwrap().target, target);
    // And not again.
    editor.update(2.0);
    assert_eq!(asked(&editor).0, refined);
    // A new value is input too: coarse at once, full once it rests.
    let mut params = editor.params().clone();
    params.droplet_size = 1.6;
    let emitters = editor.document().emitters.clone();
    editor.apply(Command::SetValues {
        params: Box::new(params),
        emitters,
    });
    assert!(editor.document().is_dirty());
    editor.update(3.0);
    let (edited, _, detail) = asked(&editor);
    assert!(edited > refined);
    assert_eq!(detail, Detail::Coarse);
    assert_eq!(editor.requested().unwrap().params.droplet_size, 1.6);
    editor.update(3.0 + SETTLE_S);
    assert_eq!(asked(&editor).2, Detail::Full);
    wait(&mut editor, 4.0, "the full image", |e| e.render_settled());
    assert_eq!(editor.shown_detail(), Some(Detail::Full));
}

#[test]
fn cancelling_a_load_says_so_and_opens_nothing() {
    let dir = sequence();
    let mut editor = Editor::new(config(dir.path(), "fountain-2d", &Arc::default()));
    assert!(editor.is_loading());
    editor.apply(Command::CancelLoading);
    assert!(!editor.is_loading());
    let notice = editor.notice().unwrap_or_default().to_string();
    assert!(notice.starts_with("cancelled opening"), "{notice}");
    assert!(notice.contains(&*dir.path().to_string_lossy()), "{notice}");
    // Its thread ends, and nothing is opened.
    wait(&mut editor, 0.0, "the loading thread to end", |e| {
        e.workers().count("kanagawa-load") == 0
    });
    for _ in 0..20 {
        editor.poll(0.0);
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(editor.session().is_none());
    assert!(editor.errors().is_empty(), "{:?}", editor.errors());
    assert_eq!(editor.update(0.0), None);
    // Cancelling with nothing being opened changes nothing.
    editor.apply(Command::CancelLoading);
    assert_eq!(editor.notice(), Some(notice.as_str()));
    // Opening one while another opens: the first is cancelled, the second
    // opens (and the notice is gone).
    let second = sequence();
    editor.apply(Command::Open(InputSource::Path(dir.path().to_path_buf())));
    editor.apply(Command::Open(InputSource::Path(
        second.path().to_path_buf(),
    )));
    assert_eq!(editor.notice(), None);
    wait_loaded(&mut editor);
    let source = editor.session().unwrap().simulation().info().source.clone();
    assert!(
        source.contains(&*second.path().to_string_lossy()),
        "{source}"
    );
    assert_eq!(
        editor.source(),
        &InputSource::Path(second.path().to_path_buf())
    );
    assert!(
        editor.shutdown(Duration::from_secs(30)),
        "{:?}",
        editor.workers()
    );
}

#[test]
fn an_export_runs_in_the_editor_framed_as_the_viewport_and_tells_its_outcome() {
    let dir = sequence();
    let mut editor = loaded(dir.path());
    let out = dir.path().join("frames");
    let request = |editor: &Editor| {
        let numbers = editor
            .session()
            .unwrap()
            .simulation()
            .info()
            .frame_numbers
            .clone();
        ExportRequest {
            settings: ExportSettings::new(&out).unwrap(),
            frames: FrameRange::by_numbers(&numbers, Some(numbers[2]), Some(numbers[4])).unwrap(),
            width: 64,
            height: 48,
            params: editor.params().clone(),
            emitters: editor.document().emitters.clone(),
            framing: editor.export_framing(64, 48).unwrap(),
            state_file: None,
            layers: false,
            state_budget: 1,
        }
    };
    // The export frames what the viewport shows, widened to its aspect.
    let Framing::Plane(framed) = editor.export_framing(64, 48).unwrap() else {
        panic!("a 2D view");
    };
    let seen = editor.view().unwrap().world_rect(VIEWPORT);
    assert!(framed.min.cmple(seen.min).all() && framed.max.cmpge(seen.max).all());
    editor.apply(Command::StartExport(Box::new(request(&editor))));
    assert!(editor.is_exporting());
    assert_eq!(
        editor.update(0.0),
        Some(0.03),
        "exporting: called again soon"
    );
    wait(&mut editor, 0.0, "the export", |e| !e.is_exporting());
    let outcome = editor.export_outcome().unwrap_or_default().to_string();
    assert!(outcome.starts_with("wrote 3 frames"), "{outcome}");
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files.len(), 3, "{files:?}");
    assert_eq!(image::open(out.join(&files[0])).unwrap().width(), 64);
    // Cancelled at once: its outcome says so; closing leaves no thread.
    let mut again = request(&editor);
    again.settings.overwrite = true;
    editor.apply(Command::StartExport(Box::new(again)));
    editor.apply(Command::CancelExport);
    wait(&mut editor, 0.0, "the cancelled export", |e| {
        !e.is_exporting()
    });
    let outcome = editor.export_outcome().unwrap_or_default().to_string();
    assert!(outcome.contains("cancelled"), "{outcome}");
    editor.apply(Command::ForgetExportOutcome);
    assert_eq!(editor.export_outcome(), None);
    assert!(
        editor.shutdown(Duration::from_secs(30)),
        "{:?}",
        editor.workers()
    );
}

#[test]
fn a_reference_pictures_palette_and_eyedropper_set_the_look_undoably() {
    let dir = sequence();
    let mut editor = loaded(dir.path());
    editor.update(0.0);
    let before = editor.params().clone();
    let photo = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/palette/coffee-320.jpg");
    editor.apply(Command::OpenReference(photo.clone()));
    wait(&mut editor, 0.0, "the reference picture", |e| {
        e.reference().is_some()
    });
    let palette = kanagawa::palette::palette_from_file(&photo).unwrap();
    assert_eq!(editor.reference().unwrap().palette, palette);
    // The palette into the look, every colour of it.
    editor.apply(Command::ApplyPalette);
    for (key, colour) in palette.assignments() {
        assert_eq!(
            editor.params().get(key),
            Some(ParamValue::Color(colour)),
            "{key}"
        );
    }
    assert_eq!(editor.params().kappa_star, before.kappa_star);
    editor.update(1.0);
    editor.update(2.5);
    // The eyedropper: the 3 × 3 mean around a pixel into one colour.
    let image = image::open(&photo).unwrap().to_rgba8();
    editor.apply(Command::PickColour {
        key: "background",
        x: 10,
        y: 10,
    });
    let picked = kanagawa::session::editor::pick(&image, 10, 10);
    assert_eq!(editor.params().background, picked);
    editor.update(3.0);
    editor.update(4.5);
    // Undo goes back a step at a time: the pick, then the palette.
    editor.apply(Command::Undo);
    assert_eq!(
        editor.params().background.0[..3],
        srgb_of(&palette.background)
    );
    editor.apply(Command::Undo);
    assert_eq!(editor.params().water_fill, before.water_fill);
    assert_eq!(editor.params().background, before.background);
    // Only colours of the look take a pick; a picture that cannot be read is named.
    editor.apply(Command::PickColour {
        key: "kappa_star",
        x: 0,
        y: 0,
    });
    assert!(editor.errors().last().unwrap().contains("kappa_star"));
    editor.apply(Command::OpenReference(
        dir.path().join("no-such-picture.png"),
    ));
    wait(&mut editor, 0.0, "the failed read", |e| {
        !e.is_loading_reference()
    });
    assert!(
        editor
            .errors()
            .last()
            .unwrap()
            .contains("no-such-picture.png"),
        "{:?}",
        editor.errors()
    );
    editor.apply(Command::CloseReference);
    assert!(editor.reference().is_none());
}

fn srgb_of(c: &kanagawa::palette::Lab) -> [u8; 3] {
    kanagawa::palette::srgb(*c)
}

#[test]
fn keys_recompute_the_state_from_their_frame_only_and_edits_at_a_frame_key_it() {
    use kanagawa::session::KeyEdit;
    let dir = sequence();
    let mut editor = loaded(dir.path());
    editor.update(0.0);
    let session = |e: &Editor| e.session().unwrap().generation();
    let generation = session(&editor);
    // Keying κ* at frame 1 with its value changes no frame's values: the
    // state stays.
    editor.apply(Command::Key(KeyEdit::Toggle("kappa_star")));
    assert!(editor.params().keys.has_key("kappa_star", 1));
    editor.poll(0.0);
    assert_eq!(session(&editor), generation);
    assert_eq!(editor.ready_frames(), FRAMES);
    // Held (constant) until a second key at frame 9: frames 1–8 keep
    // their values, so their state stays. (Linear, the frames between
    // would blend towards the new key: they change from frame 2 on.)
    editor.apply(Command::Key(KeyEdit::Interpolation {
        key: "kappa_star",
        interpolation: kanagawa::params::Interpolation::Constant,
    }));
    editor.apply(Command::Key(KeyEdit::Set {
        key: "kappa_star",
        frame: 9,
        value: ParamValue::Float(6.0),
    }));
    let mut lowest = FRAMES;
    wait(&mut editor, 0.0, "the state from frame 9 on", |e| {
        lowest = lowest.min(e.ready_frames());
        session(e) != generation && e.ready_frames() == FRAMES
    });
    assert!(lowest >= 8, "frames before the key were dropped: {lowest}");
    // Undo takes the key away again (one step).
    editor.apply(Command::Undo);
    assert!(!editor.params().keys.has_key("kappa_star", 9));
    assert!(editor.params().keys.has_key("kappa_star", 1));
    // With the water colour keyed, the palette keys it at the current frame
    // and sets the other colours' one value.
    let photo = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/palette/coffee-320.jpg");
    editor.apply(Command::OpenReference(photo.clone()));
    wait(&mut editor, 0.0, "the reference picture", |e| {
        e.reference().is_some()
    });
    editor.apply(Command::Key(KeyEdit::Toggle("water_fill")));
    let before = editor.params().clone();
    editor.apply(Command::Playback(PlaybackCommand::Seek(5)));
    editor.apply(Command::ApplyPalette);
    let palette = kanagawa::palette::palette_from_file(&photo).unwrap();
    let fill = palette
        .assignments()
        .into_iter()
        .find(|(k, _)| *k == "water_fill")
        .unwrap()
        .1;
    let p = editor.params();
    assert!(p.keys.has_key("water_fill", 6));
    assert_eq!(
        p.water_fill, before.water_fill,
        "the keyed value is the key's"
    );
    assert_eq!(p.at_frame(6).water_fill, fill);
    assert_eq!(p.at_frame(1).water_fill, before.water_fill);
    assert_ne!(p.background, before.background);
    // Moving a key stays within the sequence; clearing a track keeps the
    // value of the current frame.
    editor.apply(Command::Key(KeyEdit::Move {
        key: "water_fill",
        from: 6,
        to: 400,
    }));
    assert!(editor.params().keys.has_key("water_fill", FRAMES as i64));
    editor.apply(Command::Key(KeyEdit::Clear("water_fill")));
    assert!(!editor.params().keys.is_keyed("water_fill"));
}

#[test]
fn a_b_compare_renders_b_on_the_same_frame_and_view_with_its_own_state() {
    let dir = sequence();
    let mut editor = loaded(dir.path());
    editor.apply(Command::Playback(PlaybackCommand::Seek(9)));
    editor.apply(Command::CompareWithSnapshot);
    // (The scheduler asks again as B's state gets ready: step, not poll;
    // each call's clock starts later than the last one's end.)
    let settled = |editor: &mut Editor, now: f64| {
        let start = Instant::now();
        loop {
            // The clock moves on, so a change settles into the full image.
            editor.step(now + start.elapsed().as_secs_f64());
            if editor.render_settled() && editor.compare().is_some_and(|c| c.settled()) {
                return;
            }
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "A's and B's images"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    };
    settled(&mut editor, 1.0);
    let a = editor.shown().unwrap().image.clone();
    let b = editor.compare().unwrap().shown().unwrap();
    assert_eq!(b.shown_frame, 9);
    assert_eq!(b.image.pixels, a.pixels, "a snapshot draws what A drew");
    // A changes, B stays; both follow the frame.
    let mut params = editor.params().clone();
    params.contour_width = 6.0;
    editor.apply(Command::SetValues {
        params: Box::new(params),
        emitters: editor.document().emitters.clone(),
    });
    editor.apply(Command::Playback(PlaybackCommand::Seek(4)));
    settled(&mut editor, 200.0);
    let b2 = editor.compare().unwrap().shown().unwrap();
    assert_eq!(b2.shown_frame, 4);
    assert_eq!(b2.target, editor.shown().unwrap().target, "the same view");
    assert_ne!(editor.shown().unwrap().image.pixels, b2.image.pixels);
    // A preset of other state parameters has a visual state of its own.
    editor.apply(Command::CompareWithPreset(PresetRef::Builtin(
        "bubbles-2d".into(),
    )));
    settled(&mut editor, 400.0);
    let c = editor.compare().unwrap();
    assert_eq!(c.label(), "bubbles-2d");
    assert_eq!(c.session().unwrap().ready_frames(), FRAMES);
    assert_eq!(
        c.params().kappa_star,
        shipped("bubbles-2d").params(Dimension::Two).kappa_star
    );
    editor.apply(Command::SetCompareSplit(2.0));
    assert_eq!(editor.compare().unwrap().split(), 1.0);
    // Swap takes B's values (one undo step back).
    let a_values = editor.params().clone();
    editor.apply(Command::SwapCompare);
    assert_eq!(editor.compare().unwrap().params(), &a_values);
    editor.apply(Command::Undo);
    assert_eq!(editor.params(), &a_values);
    editor.apply(Command::StopCompare);
    assert!(editor.compare().is_none());
}
