//! SVG export of the 2D layers: the SVG, rasterised by resvg at the
//! image's size, agrees with the CPU renderer's image on ≥ 99% of the
//! pixels (each channel within 24 of 255: the two anti-alias the edges
//! differently — the CPU by the distance estimate (φ − 0.5)/|∇φ|, resvg by
//! exact area coverage of the traced curve — so edge pixels differ by up
//! to about half a level step; flat areas and the lines' cores agree to a
//! few levels), holes are holes, the files are small and few in path
//! segments, and `kanagawa export --format svg` writes `frame_0001.svg`, …
//! (on the bundled sample, and on a real 16K frame when ../shared/data is
//! there).

mod common;

use std::path::Path;
use std::process::Command;

use glam::{Vec2, Vec3};
use kanagawa::export::{ExportError, ExportFormat, ExportSettings, Exporter, render_svg};
use kanagawa::fields::{FrameField, ShapeInput, build_shapes};
use kanagawa::params::{Params, Rgba};
use kanagawa::render::{RenderRequest, RgbaImage, View2D};
use kanagawa::sequence::Dimension;
use kanagawa::state::ParticleState;

use common::scenes::{R, frame, small_scene, visual};

/// Per-channel tolerance of a pixel that agrees (see the module comment).
const TOLERANCE: u8 = 24;

/// The SVG drawn by resvg at `width`×`height` (straight alpha).
fn rasterise(svg: &str, width: u32, height: u32) -> RgbaImage {
    let tree = resvg::usvg::Tree::from_str(
        svg,
        &resvg::usvg::Options::default(),
        &resvg::usvg::Resolvers::default(),
    )
    .expect("the SVG parses");
    assert_eq!(
        (tree.size().width(), tree.size().height()),
        (width as f32, height as f32)
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height).unwrap();
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::identity(),
        &mut pixmap.as_mut(),
    );
    let mut image = RgbaImage::new(width, height);
    for (dst, p) in image.pixels.chunks_mut(4).zip(pixmap.pixels()) {
        let c = p.demultiply();
        dst.copy_from_slice(&[c.red(), c.green(), c.blue(), c.alpha()]);
    }
    image
}

/// The fraction of pixels whose channels all lie within `TOLERANCE`.
fn agreement(a: &RgbaImage, b: &RgbaImage) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let close = a
        .pixels
        .chunks(4)
        .zip(b.pixels.chunks(4))
        .filter(|(p, q)| p.iter().zip(*q).all(|(x, y)| x.abs_diff(*y) <= TOLERANCE))
        .count();
    close as f64 / (a.width as f64 * a.height as f64)
}

/// [`agreement`] over the pixels whose 3×3 neighbourhood in `cpu` is one
/// colour (no edge passes through them).
fn interior_agreement(cpu: &RgbaImage, other: &RgbaImage) -> f64 {
    let (w, h) = (cpu.width, cpu.height);
    let (mut flat, mut close) = (0usize, 0usize);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let c = cpu.pixel(x, y);
            let uniform = (y - 1..=y + 1).all(|v| (x - 1..=x + 1).all(|u| cpu.pixel(u, v) == c));
            if uniform {
                flat += 1;
                let o = other.pixel(x, y);
                if c.iter().zip(o).all(|(a, b)| a.abs_diff(b) <= TOLERANCE) {
                    close += 1;
                }
            }
        }
    }
    close as f64 / flat.max(1) as f64
}

/// (subpaths, cubic segments) of all `d` attributes of an SVG.
fn path_counts(svg: &str) -> (usize, usize) {
    let (mut subpaths, mut numbers) = (0, 0);
    for part in svg.split(" d=\"").skip(1) {
        let d = &part[..part.find('"').unwrap()];
        subpaths += d.matches('M').count();
        numbers += d
            .replace(['M', 'c', 'z'], " ")
            .replace('-', " -")
            .split_whitespace()
            .count();
    }
    (subpaths, (numbers - 2 * subpaths) / 6)
}

fn field_of(
    positions: &[Vec3],
    states: &[ParticleState],
    history: &[std::sync::Arc<kanagawa::sequence::ParticleFrame>],
    params: &Params,
) -> FrameField {
    let now = frame(positions, &vec![Vec3::ZERO; positions.len()], 0.0);
    field_from(
        &now,
        &visual(states, &vec![0.0; states.len()]),
        history,
        params,
    )
}

fn field_from(
    now: &kanagawa::sequence::ParticleFrame,
    visual: &kanagawa::state::VisualFrame,
    history: &[std::sync::Arc<kanagawa::sequence::ParticleFrame>],
    params: &Params,
) -> FrameField {
    let shapes = build_shapes(ShapeInput {
        frame: now,
        visual,
        history,
        params,
        radius: R,
        dimension: Dimension::Two,
        view: None,
    });
    FrameField::new(shapes, R, Dimension::Two)
}

/// Renders both ways; returns (CPU image, rasterised SVG, SVG).
fn both(
    field: &FrameField,
    params: &Params,
    w: u32,
    h: u32,
    view: View2D,
) -> (RgbaImage, RgbaImage, String) {
    let cpu = common::cpu_image(&RenderRequest::plane(field, params, (w, h), view));
    let svg = render_svg(field, params, w, h, view);
    let raster = rasterise(&svg, w, h);
    (cpu, raster, svg)
}

#[test]
fn the_small_scene_agrees_with_the_cpu_image() {
    let (now, history, visual, mut params) = small_scene();
    // The SVG leaves the streak out: compare without it.
    params.streak_opacity = 0.0;
    let field = field_from(&now, &visual, &history, &params);
    let (w, h) = (320u32, 200u32);
    // The block is cut by the view's left and bottom borders: rings
    // closed out of sight.
    let view = View2D {
        min: Vec2::new(-0.1, -0.165),
        max: Vec2::new(0.412, 0.155),
    };
    let (cpu, raster, svg) = both(&field, &params, w, h, view);
    let agree = agreement(&cpu, &raster);
    let (subpaths, segments) = path_counts(&svg);
    eprintln!(
        "small scene {w}x{h}: {:.2}% of pixels agree, {} bytes, {subpaths} subpaths, {segments} segments",
        100.0 * agree,
        svg.len()
    );
    assert!(agree >= 0.99, "{:.2}% agree", 100.0 * agree);
    assert!(interior_agreement(&cpu, &raster) >= 0.999);
    // No line along the view's border (the closing runs outside it): the
    // left column is water fill in the SVG where it is in the CPU image.
    let fill = params.water_fill.0;
    let water_rows: Vec<u32> = (0..h).filter(|&y| cpu.pixel(0, y) == fill).collect();
    assert!(water_rows.len() > 20, "the block reaches the left border");
    for y in water_rows {
        let got = raster.pixel(0, y);
        assert!(
            got.iter().zip(fill).all(|(a, b)| a.abs_diff(b) <= 2),
            "left column, row {y}: {got:?}, not the fill {fill:?}"
        );
    }
    assert!(
        svg.contains("<g id=\"water\"")
            && svg.contains("<g id=\"bubbles\"")
            && svg.contains("<g id=\"foam\"")
    );
    assert!(svg.contains("streak layer is not drawn"));
    assert!(subpaths >= 3, "{subpaths}");
    // No pixel-sized polygons: far fewer segments than pixels (and than the
    // contour's length in pixels).
    assert!(segments * 100 < (w * h) as usize, "{segments} segments");
    assert!(svg.len() < 20_000, "{} bytes", svg.len());
}

#[test]
fn a_ring_of_water_has_a_hole_in_both() {
    let mut params = Params::defaults(Dimension::Two);
    params.background = Rgba::rgb(255, 255, 255);
    params.water_fill = Rgba::rgb(0, 0, 200);
    params.water_line = Rgba::rgb(200, 0, 0);
    // Particles on two circles: a ring of water around a dry middle.
    let mut positions = Vec::new();
    for (radius, n) in [(0.1f32, 32), (0.1 + 1.7 * R, 36)] {
        for k in 0..n {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            positions.push(Vec3::new(radius * a.cos(), radius * a.sin(), 0.0));
        }
    }
    let states = vec![ParticleState::Droplet; positions.len()];
    let field = field_of(&positions, &states, &[], &params);
    let (w, h) = (240u32, 240u32);
    let view = View2D::fit(Vec2::splat(-0.15), Vec2::splat(0.15), 0.0, w, h);
    let (cpu, raster, svg) = both(&field, &params, w, h, view);
    let agree = agreement(&cpu, &raster);
    // Away from the edges the two agree everywhere; on them (7% of this
    // small image: two circles of 2 px red lines on white and blue, the
    // most contrast an edge can have) the CPU blends the anti-aliased
    // edge in linear light and resvg in sRGB (up to ~60 levels at half
    // coverage), and the CPU's distance estimate strays from the true
    // distance in the notches between the particles: a lower bar.
    let interior = interior_agreement(&cpu, &raster);
    eprintln!(
        "ring {w}x{h}: {:.2}% of pixels agree, {:.3}% away from edges",
        100.0 * agree,
        100.0 * interior
    );
    assert!(
        interior >= 0.999,
        "{:.3}% agree away from edges",
        100.0 * interior
    );
    assert!(agree >= 0.95, "{:.2}% agree", 100.0 * agree);
    // The middle is background in both, the ring water in both.
    let white = [255, 255, 255, 255];
    assert_eq!(cpu.pixel(w / 2, h / 2), white);
    assert_eq!(raster.pixel(w / 2, h / 2), white);
    let on_ring = (w / 2 + ((0.1 + 0.85 * R) / (0.3 / w as f32)) as u32, h / 2);
    assert_eq!(cpu.pixel(on_ring.0, on_ring.1), [0, 0, 200, 255]);
    assert_eq!(raster.pixel(on_ring.0, on_ring.1), [0, 0, 200, 255]);
    assert!(svg.contains("fill-rule=\"evenodd\""));
    assert_eq!(path_counts(&svg).0, 2, "an outer ring and its hole");
}

#[test]
fn the_exporter_writes_svg_frames_and_refuses_images_and_overwrites() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("svg");
    let settings = ExportSettings::with_format(&out, ExportFormat::SvgSequence);
    let svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"4\" height=\"4\"/>\n";
    let mut exporter = Exporter::new(settings.clone(), 4, 4).unwrap();
    exporter.push_svg(svg).unwrap();
    exporter.push_svg(svg).unwrap();
    let e = exporter.push_frame(&RgbaImage::new(4, 4)).unwrap_err();
    assert!(e.to_string().contains("vector frames"), "{e}");
    let report = exporter.finish().unwrap();
    assert_eq!((report.frames, report.encoder), (2, "svg"));
    assert_eq!(report.bytes, 2 * svg.len() as u64);
    assert_eq!(
        common::file_names(&out),
        ["frame_0001.svg", "frame_0002.svg"]
    );
    // Without overwrite an existing sequence is refused before any frame.
    match Exporter::new(settings.clone(), 4, 4) {
        Err(ExportError::Exists { count, .. }) => assert_eq!(count, 2),
        other => panic!("{other:?}"),
    }
    // An image format refuses SVG documents, naming its target.
    let png = dir.path().join("png");
    let mut exporter = Exporter::new(ExportSettings::new(&png).unwrap(), 4, 4).unwrap();
    let e = exporter.push_svg(svg).unwrap_err();
    assert!(e.to_string().contains(&*png.to_string_lossy()), "{e}");
}

#[test]
fn the_format_parses() {
    assert_eq!(
        "svg".parse::<ExportFormat>().unwrap(),
        ExportFormat::SvgSequence
    );
    assert_eq!(
        "PNG".parse::<ExportFormat>().unwrap(),
        ExportFormat::PngSequence
    );
    assert_eq!("mp4".parse::<ExportFormat>().unwrap(), ExportFormat::Mp4);
    let e = "pdf".parse::<ExportFormat>().unwrap_err();
    assert!(e.to_string().contains("svg"), "{e}");
}

fn kanagawa(args: &[&str], input: &Path, out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_kanagawa"))
        .arg("export")
        .arg(input)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn export_command_writes_svg_files_of_the_sample() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/samples/falling-block-2d");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames");
    let args = [
        "--preset", "wave-2d", "--frames", "1..2", "--size", "160x90", "--format", "svg",
    ];
    let run = kanagawa(&args, &sample, &out);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let names = common::file_names(&out);
    assert_eq!(names, ["frame_0001.svg", "frame_0002.svg"]);
    for name in &names {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        let image = rasterise(&svg, 160, 90);
        assert!(svg.contains("<g id=\"water\""), "{name}");
        assert_eq!(image.pixel(0, 0)[3], 255);
    }
    // Again: refused without --overwrite, the files untouched.
    let before = std::fs::read(out.join("frame_0001.svg")).unwrap();
    let again = kanagawa(&args, &sample, &out);
    assert!(!again.status.success());
    let message = String::from_utf8_lossy(&again.stderr);
    assert!(
        message.contains("already exists") && message.contains("--overwrite"),
        "{message}"
    );
    assert_eq!(std::fs::read(out.join("frame_0001.svg")).unwrap(), before);
    // A bad format is a clear error.
    let bad = kanagawa(
        &["--preset", "wave-2d", "--format", "pdf"],
        &sample,
        &dir.path().join("x"),
    );
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown format"));
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn export_command_svg_of_a_real_16k_frame_agrees_with_its_png() {
    let data = require_data!();
    let input = data.join("splishsplash/dambreak2d16k");
    let dir = tempfile::tempdir().unwrap();
    let common = [
        "--preset",
        "wave-2d",
        "--frames",
        "40..40",
        "--size",
        "1280x720",
        "--view",
        "-1.55,-0.05,1.55,1.694",
        "--set",
        "streak_opacity=0",
    ];
    let mut results = Vec::new();
    for format in ["svg", "png"] {
        let out = dir.path().join(format);
        let mut args = common.to_vec();
        args.extend(["--format", format]);
        let run = kanagawa(&args, &input, &out);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        // Frame 40, named by its number as `render` names it.
        results.push(out.join(format!("frame_0040.{format}")));
    }
    let svg = std::fs::read_to_string(&results[0]).unwrap();
    let png = image::open(&results[1]).unwrap().to_rgba8();
    let cpu = RgbaImage {
        width: png.width(),
        height: png.height(),
        pixels: png.into_raw(),
    };
    let raster = rasterise(&svg, 1280, 720);
    let agree = agreement(&cpu, &raster);
    let (subpaths, segments) = path_counts(&svg);
    eprintln!(
        "dambreak2d16k frame 40, 1280x720: {:.2}% of pixels agree, {} bytes, {subpaths} subpaths, {segments} segments",
        100.0 * agree,
        svg.len()
    );
    assert!(agree >= 0.99, "{:.2}% agree", 100.0 * agree);
    assert!(segments * 100 < 1280 * 720, "{segments} segments");
    assert!(svg.len() < 400_000, "{} bytes", svg.len());
}
