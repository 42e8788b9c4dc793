//! Export: MP4 (built-in encoder and ffmpeg), GIF and PNG sequences on
//! synthetic frames, overwrite refusal, cancel, odd sizes, and the
//! `kanagawa export` command on real data. Everything is written into
//! temporary folders. The ffmpeg checks need `ffmpeg` and `ffprobe`; without
//! them they are skipped with a note, except under CI=true.

mod common;

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};

use kanagawa::export::{
    ExportError, ExportFormat, ExportSettings, Exporter, Mp4Encoder, export_frames,
};
use kanagawa::render::RgbaImage;

const BACKGROUND: [u8; 4] = [20, 40, 120, 255];
const SQUARE: [u8; 4] = [240, 160, 40, 255];

/// Frame `i` of a moving square: 16 px (a quarter of the height) on a flat
/// background, moving 4 px right per frame.
fn square_frame(width: u32, height: u32, i: usize) -> RgbaImage {
    let mut image = RgbaImage::new(width, height);
    let side = (height / 3).max(4);
    let x0 = 2 + 4 * i as u32;
    let y0 = height / 3;
    for y in 0..height {
        for x in 0..width {
            let inside = (x0..x0 + side).contains(&x) && (y0..y0 + side).contains(&y);
            let k = ((y * width + x) * 4) as usize;
            image.pixels[k..k + 4].copy_from_slice(if inside { &SQUARE } else { &BACKGROUND });
        }
    }
    image
}

fn settings(path: &Path) -> ExportSettings {
    let mut s = ExportSettings::new(path).unwrap();
    s.fps = 25.0;
    s
}

fn export(
    settings: ExportSettings,
    width: u32,
    height: u32,
    count: usize,
) -> kanagawa::export::ExportReport {
    let never = AtomicBool::new(false);
    export_frames(
        settings,
        (width, height),
        count,
        |i| Ok::<_, std::io::Error>(square_frame(width, height, i)),
        |_, _| {},
        &never,
    )
    .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn no_temp_files(dir: &Path) {
    let names = names(dir);
    assert!(
        names.iter().all(|n| !n.ends_with(".tmp")),
        "temporary files left: {names:?}"
    );
}

/// Whether `program` runs; without it a test is skipped (a note), except in CI.
fn have(program: &str) -> bool {
    if Command::new(program).arg("-version").output().is_ok() {
        return true;
    }
    if common::ci() {
        panic!("CI=true but `{program}` is not installed (apt-get install ffmpeg)");
    }
    eprintln!("note: `{program}` is not installed; skipping a check that needs it");
    false
}

macro_rules! require_ffmpeg {
    () => {
        if !(have("ffmpeg") && have("ffprobe")) {
            return;
        }
    };
}

/// (width, height, frames) by ffprobe, counting decoded frames.
fn ffprobe(path: &Path) -> (u32, u32, usize) {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames,width,height"])
        .args(["-of", "csv=p=0"])
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Vec<&str> = text.trim().split(',').collect();
    assert_eq!(v.len(), 3, "ffprobe said {text:?}");
    (
        v[0].parse().unwrap(),
        v[1].parse().unwrap(),
        v[2].parse().unwrap(),
    )
}

/// The first frame decoded by ffmpeg, as RGBA.
fn first_frame(path: &Path, width: u32, height: u32) -> RgbaImage {
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(path)
        .args(["-frames:v", "1", "-f", "rawvideo", "-pix_fmt", "rgba", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.stdout.len(), (width * height * 4) as usize);
    RgbaImage {
        width,
        height,
        pixels: out.stdout,
    }
}

fn close(got: [u8; 4], want: [u8; 4], tolerance: i32) -> bool {
    (0..3).all(|c| (got[c] as i32 - want[c] as i32).abs() <= tolerance)
}

/// The background corner and the square's centre of frame 0 came back.
fn colours_match(image: &RgbaImage, height: u32, tolerance: i32) {
    let side = (height / 3).max(4);
    let centre = (2 + side / 2, height / 3 + side / 2);
    let bg = image.pixel(1, 1);
    let sq = image.pixel(centre.0, centre.1);
    assert!(close(bg, BACKGROUND, tolerance), "background {bg:?}");
    assert!(close(sq, SQUARE, tolerance), "square {sq:?}");
}

fn check_mp4(encoder: Mp4Encoder, width: u32, height: u32) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("square.mp4");
    let mut s = settings(&path);
    s.encoder = encoder;
    let report = export(s, width, height, 10);
    let (w, h) = (width + width % 2, height + height % 2);
    assert_eq!((report.frames, report.width, report.height), (10, w, h));
    assert_eq!(report.bytes, std::fs::metadata(&path).unwrap().len());
    assert_eq!(ffprobe(&path), (w, h, 10));
    colours_match(&first_frame(&path, w, h), height, 24);
    assert_eq!(names(dir.path()), ["square.mp4"]);
}

#[test]
fn mp4_built_in_encoder_writes_ten_frames_of_the_right_size_and_colours() {
    require_ffmpeg!();
    check_mp4(Mp4Encoder::BuiltIn, 64, 48);
    check_mp4(Mp4Encoder::Auto, 320, 240);
}

#[test]
fn mp4_through_ffmpeg_writes_ten_frames_of_the_right_size_and_colours() {
    require_ffmpeg!();
    check_mp4(Mp4Encoder::Ffmpeg, 64, 48);
}

#[test]
fn mp4_of_an_odd_size_is_padded_to_even() {
    require_ffmpeg!();
    check_mp4(Mp4Encoder::BuiltIn, 65, 47);
    check_mp4(Mp4Encoder::Ffmpeg, 65, 47);
}

#[test]
fn mp4_built_in_encoder_needs_no_ffmpeg() {
    // Checked without decoding: an MP4 with its boxes, any machine.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mp4");
    let report = export(settings(&path), 33, 17, 10);
    assert_eq!((report.frames, report.width, report.height), (10, 34, 18));
    assert_eq!(report.encoder, "openh264");
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[4..8], b"ftyp");
    for tag in [&b"moov"[..], b"mdat", b"avcC"] {
        assert!(bytes.windows(4).any(|w| w == tag), "no {tag:?} box");
    }
}

#[test]
fn missing_ffmpeg_is_a_clear_error_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mp4");
    let mut s = settings(&path);
    s.encoder = Mp4Encoder::Ffmpeg;
    s.ffmpeg = PathBuf::from("/nonexistent/ffmpeg-for-the-test");
    let error = Exporter::new(s, 64, 48).unwrap_err();
    assert!(
        matches!(error, ExportError::FfmpegMissing { .. }),
        "{error}"
    );
    let message = error.to_string();
    assert!(
        message.contains("a.mp4")
            && message.contains("not installed")
            && message.contains("apt-get install ffmpeg")
            && message.contains("--encoder builtin"),
        "{message}"
    );
    assert!(names(dir.path()).is_empty());
}

#[test]
fn gif_decodes_back_to_ten_looping_frames_with_close_colours() {
    use image::AnimationDecoder;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("square.gif");
    let report = export(settings(&path), 64, 48, 10);
    assert_eq!((report.frames, report.width, report.height), (10, 64, 48));
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        bytes.windows(11).any(|w| w == b"NETSCAPE2.0"),
        "no loop extension"
    );
    let decoder = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes)).unwrap();
    let frames = decoder.into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), 10);
    for (i, frame) in frames.iter().enumerate() {
        assert_eq!(frame.delay().numer_denom_ms(), (40, 1), "25 fps = 4 cs");
        let buffer = frame.buffer();
        assert_eq!(buffer.dimensions(), (64, 48));
        let image = RgbaImage {
            width: 64,
            height: 48,
            pixels: buffer.as_raw().clone(),
        };
        let want = square_frame(64, 48, i);
        for (x, y) in [(1, 1), (10, 20), (63, 47), (2 + 4 * i as u32 + 8, 24)] {
            assert!(
                close(image.pixel(x, y), want.pixel(x, y), 12),
                "frame {i} at ({x}, {y}): {:?} vs {:?}",
                image.pixel(x, y),
                want.pixel(x, y)
            );
        }
    }
    no_temp_files(dir.path());
}

#[test]
fn png_sequence_keeps_alpha_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let frame = |i: usize| {
        let mut image = square_frame(64, 48, i);
        for (k, p) in image.pixels.chunks_exact_mut(4).enumerate() {
            p[3] = ((k * 7 + i * 31) % 256) as u8;
        }
        image
    };
    let never = AtomicBool::new(false);
    let report = export_frames(
        settings(&out),
        (64, 48),
        10,
        |i| Ok::<_, std::io::Error>(frame(i)),
        |_, _| {},
        &never,
    )
    .unwrap();
    assert_eq!(report.format, ExportFormat::PngSequence);
    assert_eq!(report.frames, 10);
    let expected: Vec<String> = (1..=10).map(|k| format!("frame_{k:04}.png")).collect();
    assert_eq!(names(&out), expected);
    for (i, name) in expected.iter().enumerate() {
        let back = RgbaImage::load_png(&out.join(name)).unwrap();
        assert_eq!(back, frame(i), "frame {i}");
    }
}

#[test]
fn an_existing_target_is_refused_before_rendering_and_left_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let precious = b"not a video, but somebody's file".to_vec();
    for name in ["x.mp4", "x.gif"] {
        let path = dir.path().join(name);
        std::fs::write(&path, &precious).unwrap();
        let rendered = Cell::new(0);
        let never = AtomicBool::new(false);
        let error = export_frames(
            settings(&path),
            (64, 48),
            10,
            |i| {
                rendered.set(rendered.get() + 1);
                Ok::<_, std::io::Error>(square_frame(64, 48, i))
            },
            |_, _| {},
            &never,
        )
        .unwrap_err();
        assert!(matches!(error, ExportError::Exists { .. }), "{error}");
        let message = error.to_string();
        assert!(
            message.contains(name) && message.contains("already exists"),
            "{message}"
        );
        assert_eq!(rendered.get(), 0, "nothing is rendered");
        assert_eq!(std::fs::read(&path).unwrap(), precious);

        let mut s = settings(&path);
        s.overwrite = true;
        export(s, 64, 48, 3);
        assert_ne!(std::fs::read(&path).unwrap(), precious);
    }
    // PNG sequence: any frame file of the folder blocks it.
    let frames = dir.path().join("frames");
    std::fs::create_dir(&frames).unwrap();
    std::fs::write(frames.join("frame_0007.png"), &precious).unwrap();
    let error = Exporter::new(settings(&frames), 64, 48).unwrap_err();
    assert!(error.to_string().contains("frame_0007.png"), "{error}");
    assert_eq!(
        std::fs::read(frames.join("frame_0007.png")).unwrap(),
        precious
    );
    no_temp_files(dir.path());
    no_temp_files(&frames);
}

#[test]
fn png_sequence_with_overwrite_replaces_the_whole_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    export(settings(&out), 16, 12, 6);
    std::fs::write(out.join("notes.txt"), b"keep me").unwrap();
    let mut s = settings(&out);
    s.overwrite = true;
    let report = export(s, 16, 12, 4);
    assert_eq!(report.removed_stale, 2);
    let mut expected: Vec<String> = (1..=4).map(|k| format!("frame_{k:04}.png")).collect();
    expected.push("notes.txt".into());
    assert_eq!(names(&out), expected);
}

/// Cancels after the third frame; returns what the export said.
fn cancel_after_three(settings: ExportSettings) -> ExportError {
    let cancel = AtomicBool::new(false);
    let rendered = Cell::new(0);
    let error = export_frames(
        settings,
        (64, 48),
        10,
        |i| {
            rendered.set(rendered.get() + 1);
            Ok::<_, std::io::Error>(square_frame(64, 48, i))
        },
        |done, _| {
            if done == 3 {
                cancel.store(true, Ordering::Relaxed);
            }
        },
        &cancel,
    )
    .unwrap_err();
    assert_eq!(rendered.get(), 3);
    error
}

#[test]
fn cancel_leaves_no_target_and_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let ffmpeg = Command::new("ffmpeg").arg("-version").output().is_ok();
    let mut cases = vec![("a.mp4", Mp4Encoder::BuiltIn), ("a.gif", Mp4Encoder::Auto)];
    if ffmpeg {
        cases.push(("b.mp4", Mp4Encoder::Ffmpeg));
    }
    for (name, encoder) in cases {
        let path = dir.path().join(name);
        let mut s = settings(&path);
        s.encoder = encoder;
        let error = cancel_after_three(s);
        assert!(
            matches!(error, ExportError::Cancelled { frames_kept: 0, .. }),
            "{error}"
        );
        assert!(!path.exists(), "{name} was written");
        assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
    }
    // An existing target stays as it was, even when overwriting was allowed.
    let path = dir.path().join("old.mp4");
    std::fs::write(&path, b"old").unwrap();
    let mut s = settings(&path);
    s.overwrite = true;
    cancel_after_three(s);
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert_eq!(names(dir.path()), ["old.mp4"]);
}

#[test]
fn cancel_of_a_png_sequence_keeps_the_complete_frames_only() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let error = cancel_after_three(settings(&out));
    assert!(
        matches!(error, ExportError::Cancelled { frames_kept: 3, .. }),
        "{error}"
    );
    assert_eq!(
        names(&out),
        ["frame_0001.png", "frame_0002.png", "frame_0003.png"]
    );
    for k in 1..=3 {
        RgbaImage::load_png(&out.join(format!("frame_{k:04}.png"))).unwrap();
    }
}

#[test]
fn a_render_error_cleans_up_and_names_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.gif");
    let never = AtomicBool::new(false);
    let error = export_frames(
        settings(&path),
        (64, 48),
        10,
        |i| {
            if i == 4 {
                Err(std::io::Error::other("the simulation file is truncated"))
            } else {
                Ok(square_frame(64, 48, i))
            }
        },
        |_, _| {},
        &never,
    )
    .unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("a.gif") && message.contains("frame 4") && message.contains("truncated"),
        "{message}"
    );
    assert!(names(dir.path()).is_empty());
}

#[test]
fn a_frame_of_the_wrong_size_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mp4");
    let mut exporter = Exporter::new(settings(&path), 64, 48).unwrap();
    exporter.push_frame(&square_frame(64, 48, 0)).unwrap();
    let error = exporter.push_frame(&square_frame(32, 48, 1)).unwrap_err();
    assert!(error.to_string().contains("32x48"), "{error}");
    drop(exporter);
    assert!(names(dir.path()).is_empty());
    // Nothing pushed, nothing written.
    let exporter = Exporter::new(settings(&path), 64, 48).unwrap();
    assert!(matches!(
        exporter.finish(),
        Err(ExportError::NoFrames { .. })
    ));
    assert!(names(dir.path()).is_empty());
}

#[test]
fn the_format_follows_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let f = |p: &Path| ExportFormat::from_path(p);
    assert_eq!(f(Path::new("a/b.mp4")).unwrap(), ExportFormat::Mp4);
    assert_eq!(f(Path::new("B.MP4")).unwrap(), ExportFormat::Mp4);
    assert_eq!(f(Path::new("b.gif")).unwrap(), ExportFormat::Gif);
    assert_eq!(
        f(Path::new("out/frames")).unwrap(),
        ExportFormat::PngSequence
    );
    let folder = dir.path().join("with.dot");
    std::fs::create_dir(&folder).unwrap();
    assert_eq!(f(&folder).unwrap(), ExportFormat::PngSequence);
    let error = f(Path::new("b.webm")).unwrap_err();
    assert!(error.to_string().contains(".webm"), "{error}");
    assert_eq!(
        "builtin".parse::<Mp4Encoder>().unwrap(),
        Mp4Encoder::BuiltIn
    );
    assert!("vp9".parse::<Mp4Encoder>().is_err());
}

#[test]
fn the_exporter_can_run_on_a_background_thread() {
    fn is_send<T: Send>() {}
    is_send::<Exporter>();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bg.mp4");
    let s = settings(&path);
    let report = std::thread::spawn(move || export(s, 32, 32, 5))
        .join()
        .unwrap();
    assert_eq!(report.frames, 5);
    assert!(path.exists());
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn export_command_writes_a_ten_frame_video() {
    let data = require_data!();
    require_ffmpeg!();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mp4");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_kanagawa"))
            .arg("export")
            .arg(data.join("splishsplash/dambreak2d"))
            .args([
                "--preset", "wave-2d", "--frames", "10..19", "--size", "160x90", "--out",
            ])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    let first = run(&[]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert_eq!(ffprobe(&out), (160, 90, 10));
    let before = std::fs::read(&out).unwrap();
    let again = run(&[]);
    assert!(!again.status.success());
    let message = String::from_utf8_lossy(&again.stderr);
    assert!(
        message.contains("already exists") && message.contains("--overwrite"),
        "{message}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), before);
    assert_eq!(names(dir.path()), ["x.mp4"]);
}
