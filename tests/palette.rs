//! A palette from a reference picture (`kanagawa params --palette-from`,
//! `src/palette/`): flat-colour drawings made here, whose colours are
//! known, and two photographs of scikit-image's sample data
//! (tests/data/palette/README.md).

use std::path::Path;
use std::process::Command;

use image::{Rgba, RgbaImage};
use kanagawa::palette::{Lab, Palette, clusters, delta_e, lab, palette_from_file, palette_of};
use kanagawa::params::{ParamGroup, Params, parse_assignment, spec};
use kanagawa::sequence::Dimension;

/// A drawing of flat colours with hard edges: `bands` are (colour, share)
/// of horizontal bands, each with a disc of the next colour in it, so
/// regions are not just stripes.
fn drawing(bands: &[([u8; 3], f32)]) -> RgbaImage {
    let (w, h) = (400u32, 300u32);
    let mut img = RgbaImage::new(w, h);
    let mut y0 = 0.0;
    for ([r, g, b], share) in bands {
        let y1 = y0 + share * h as f32;
        for y in y0.round() as u32..(y1.round() as u32).min(h) {
            for x in 0..w {
                img.put_pixel(x, y, Rgba([*r, *g, *b, 255]));
            }
        }
        y0 = y1;
    }
    img
}

fn close(found: Lab, rgb: [u8; 3], what: &str, palette: &Palette) {
    let d = delta_e(found, lab(rgb));
    assert!(d <= 5.0, "{what}: ΔE {d:.1} from {rgb:?} in {palette:?}");
}

#[test]
fn a_hokusai_drawing_gives_its_colours_back_by_role() {
    let (paper, blue, navy, white, pale, deep) = (
        [244, 236, 216],
        [43, 92, 158],
        [16, 36, 74],
        [255, 255, 255],
        [201, 220, 232],
        [29, 63, 115],
    );
    let img = drawing(&[
        (paper, 0.5),
        (blue, 0.25),
        (navy, 0.08),
        (white, 0.07),
        (pale, 0.05),
        (deep, 0.05),
    ]);
    let p = palette_of(&img).expect("a palette");
    close(p.background, paper, "background", &p);
    close(p.water_fill, blue, "water fill", &p);
    close(p.water_line, navy, "water line", &p);
    close(p.foam, white, "foam", &p);
    close(p.wall_a, deep, "wall a", &p);
    close(p.wall_b, pale, "wall b", &p);
}

#[test]
fn a_night_drawing_gives_its_colours_back_by_role() {
    let (night, teal, black, cream, mint, dark_teal) = (
        [27, 31, 58],
        [31, 138, 138],
        [0, 0, 0],
        [248, 240, 192],
        [143, 208, 200],
        [18, 86, 86],
    );
    let img = drawing(&[
        (night, 0.45),
        (teal, 0.3),
        (black, 0.08),
        (cream, 0.07),
        (mint, 0.05),
        (dark_teal, 0.05),
    ]);
    let p = palette_of(&img).expect("a palette");
    close(p.background, night, "background", &p);
    close(p.water_fill, teal, "water fill", &p);
    close(p.water_line, black, "water line", &p);
    close(p.foam, cream, "foam", &p);
    close(p.wall_a, dark_teal, "wall a", &p);
    close(p.wall_b, mint, "wall b", &p);
}

#[test]
fn a_picture_without_some_roles_still_gives_a_whole_palette() {
    // Cream and orange only: no cool colour, nothing dark, nothing left
    // for the foam or the walls.
    let img = drawing(&[([244, 236, 216], 0.6), ([230, 120, 30], 0.4)]);
    let p = palette_of(&img).expect("a palette");
    close(p.water_fill, [230, 120, 30], "water fill", &p);
    close(p.background, [244, 236, 216], "background", &p);
    assert!(p.water_line.l <= p.water_fill.l - 15.0, "{p:?}");
    assert!(p.foam.l >= 90.0, "{p:?}");
    assert!(
        p.wall_a.l < p.water_fill.l && p.wall_b.l > p.water_fill.l,
        "{p:?}"
    );
    assert_eq!(p.assignments().len(), 11);
}

/// The share of the picture's pixels within ΔE 10 of `c`.
fn share_near(img: &RgbaImage, c: Lab) -> f32 {
    let near = img
        .pixels()
        .filter(|p| delta_e(lab([p.0[0], p.0[1], p.0[2]]), c) <= 10.0)
        .count();
    near as f32 / (img.width() * img.height()) as f32
}

#[test]
fn photographs_give_palettes_of_their_own_colours() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/palette");
    for (name, cool) in [("rocket-320.jpg", true), ("coffee-320.jpg", false)] {
        let path = dir.join(name);
        let p = palette_from_file(&path).unwrap();
        let img = image::open(&path).unwrap().to_rgba8();
        // The water is the dusk sky's blue on the rocket; the coffee holds
        // no cool colour, so its water is its most chromatic (the saucer's red).
        let hue = p.water_fill.hue();
        assert_eq!(
            (150.0..=320.0).contains(&hue),
            cool,
            "{name}: water hue {hue} in {p:?}"
        );
        assert!(p.water_line.l <= p.water_fill.l - 15.0, "{name}: {p:?}");
        assert!(delta_e(p.background, p.water_fill) >= 15.0, "{name}: {p:?}");
        assert!(p.foam.l > p.water_fill.l, "{name}: {p:?}");
        // The colours it takes are the picture's.
        for (role, c) in [
            ("background", p.background),
            ("water fill", p.water_fill),
            ("water line", p.water_line),
            ("foam", p.foam),
        ] {
            let s = share_near(&img, c);
            assert!(s >= 0.005, "{name}: {role} {c:?} is near {s} of the pixels");
        }
        // The same picture, the same palette.
        assert_eq!(palette_from_file(&path).unwrap(), p);
        let k = clusters(
            &img.pixels()
                .map(|p| [p.0[0], p.0[1], p.0[2]])
                .collect::<Vec<_>>(),
        );
        assert!(k.len() >= 4 && k.len() <= 8, "{name}: {} colours", k.len());
    }
}

#[test]
fn the_command_line_prints_set_arguments_of_look_parameters() {
    let photo = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/palette/rocket-320.jpg");
    let out = Command::new(env!("CARGO_BIN_EXE_kanagawa"))
        .args(["params", "--palette-from"])
        .arg(&photo)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = String::from_utf8(out.stdout).unwrap();
    let args: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(args.len(), 22, "{line}");
    let palette = palette_from_file(&photo).unwrap();
    for ((key, colour), pair) in palette.assignments().iter().zip(args.chunks(2)) {
        assert_eq!(pair, ["--set", &format!("{key}={colour}")]);
    }
    // They are look parameters of the one table: `--set` takes them.
    let mut params = Params::defaults(Dimension::Two);
    for pair in args.chunks(2) {
        let (key, value) = parse_assignment(pair[1]).unwrap();
        assert_eq!(spec(key).unwrap().group, ParamGroup::Look, "{key}");
        params.set(key, value).unwrap();
    }
    let [r, g, b] = kanagawa::palette::srgb(palette.water_fill);
    assert_eq!(params.water_fill, kanagawa::params::Rgba::rgb(r, g, b));
    // A picture that is not there is named.
    let missing = Command::new(env!("CARGO_BIN_EXE_kanagawa"))
        .args(["params", "--palette-from", "no-such-picture.png"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no-such-picture.png"));
}
