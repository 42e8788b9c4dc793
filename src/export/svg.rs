//! SVG sequences: `frame_0001.svg`, … in a folder, each frame's 2D layers
//! as vector paths ([`render_svg`]), each file written atomically.
//!
//! A frame is a `width`×`height` SVG whose viewBox is the image in pixels
//! (row 0 at the top, the framing of the PNG): the background as a
//! rectangle, then a group per layer — water, bubbles, foam, in the CPU
//! renderer's order — with one path of closed cubic Bézier subpaths traced
//! from the layer's 0.5 contour ([`super::vector`]), filled with the even-odd
//! rule (holes are subpaths) in the preset's fill colour and stroked with
//! its line colour, `contour_width` px wide, centred on the contour as the
//! CPU draws the line. The streak, a soft heat map rather than a region, is
//! not drawn (a comment in the file says so).

use std::fmt::Write as _;
use std::io::Write as _;

use glam::Vec2;

use super::png::FileSequence;
use super::vector::{Ring, TraceOptions, catmull_rom, trace_layers};
use super::{ExportError, ExportSettings, Sink};
use crate::fields::FrameField;
use crate::params::{Params, Rgba};
use crate::render::{RgbaImage, View2D};

/// A frame's water, bubble and foam layers as an SVG document.
pub fn render_svg(
    field: &FrameField,
    params: &Params,
    width: u32,
    height: u32,
    view: View2D,
) -> String {
    let options = TraceOptions::for_image(width, height, params.contour_width);
    let outlines = trace_layers(field, &view, width, height, options);
    let mut out = String::new();
    let _ = write!(
        out,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\">\n\
         <!-- kanagawa: the 2D layers traced from their 0.5 contours; the streak layer is not drawn (raster exports only) -->\n"
    );
    let _ = writeln!(
        out,
        "<rect width=\"{width}\" height=\"{height}\"{}/>",
        paint("fill", params.background)
    );
    let line = params.contour_width.max(0.0);
    let layers = [
        ("water", params.water_fill, params.water_line),
        ("bubbles", params.bubble_fill, params.bubble_line),
        ("foam", params.foam_fill, params.foam_line),
    ];
    for ((name, fill, stroke), rings) in layers.into_iter().zip(&outlines.layers) {
        if rings.is_empty() {
            continue;
        }
        let _ = write!(
            out,
            "<g id=\"{name}\"{} fill-rule=\"evenodd\"",
            paint("fill", fill)
        );
        if line > 0.0 && stroke.0[3] > 0 {
            let _ = write!(
                out,
                "{} stroke-width=\"{}\" stroke-linejoin=\"round\"",
                paint("stroke", stroke),
                number(line)
            );
        }
        out.push_str(">\n<path d=\"");
        path_data(&mut out, rings);
        out.push_str("\"/>\n</g>\n");
    }
    out.push_str("</svg>\n");
    out
}

/// ` fill="#rrggbb"` (and ` fill-opacity` when not opaque, `none` when clear).
fn paint(what: &str, colour: Rgba) -> String {
    let [r, g, b, a] = colour.0;
    if a == 0 {
        return format!(" {what}=\"none\"");
    }
    let mut s = format!(" {what}=\"#{r:02x}{g:02x}{b:02x}\"");
    if a < 255 {
        let _ = write!(s, " {what}-opacity=\"{}\"", number(a as f32 / 255.0));
    }
    s
}

/// A number with at most three decimals, without trailing zeros.
fn number(v: f32) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// A coordinate in hundredths of a pixel.
fn hundredths(p: Vec2) -> (i64, i64) {
    ((p.x * 100.0).round() as i64, (p.y * 100.0).round() as i64)
}

/// Appends `v` / 100 with no trailing zeros, a space before it unless it
/// starts with a minus sign (the path grammar needs nothing else).
fn push_coord(out: &mut String, v: i64) {
    if v >= 0 {
        out.push(' ');
    }
    let (sign, a) = if v < 0 { ("-", -v) } else { ("", v) };
    let (whole, frac) = (a / 100, a % 100);
    let _ = match frac {
        0 => write!(out, "{sign}{whole}"),
        f if f % 10 == 0 => write!(out, "{sign}{whole}.{}", f / 10),
        f => write!(out, "{sign}{whole}.{f:02}"),
    };
}

/// The rings as closed subpaths: an absolute move to the first point, then
/// relative cubic segments (from rounded positions, so nothing drifts).
fn path_data(out: &mut String, rings: &[Ring]) {
    for ring in rings {
        let start = hundredths(ring[0]);
        out.push('M');
        push_coord(out, start.0);
        push_coord(out, start.1);
        out.push('c');
        let mut at = start;
        for [c1, c2, end] in catmull_rom(ring) {
            let (c1, c2, end) = (hundredths(c1), hundredths(c2), hundredths(end));
            for p in [c1, c2, end] {
                push_coord(out, p.0 - at.0);
                push_coord(out, p.1 - at.1);
            }
            at = end;
        }
        out.push('z');
    }
}

pub(crate) struct SvgSequence {
    files: FileSequence,
}

impl SvgSequence {
    pub fn open(settings: &ExportSettings) -> Result<Self, ExportError> {
        Ok(Self {
            files: FileSequence::open(settings, "svg", "an SVG sequence")?,
        })
    }
}

impl Sink for SvgSequence {
    fn push(&mut self, _image: &RgbaImage) -> Result<(), ExportError> {
        Err(ExportError::Invalid {
            path: self.files.dir().to_path_buf(),
            reason: "an SVG sequence takes vector frames (render_svg), not images".into(),
        })
    }

    fn push_svg(&mut self, svg: &str) -> Result<(), ExportError> {
        self.files.write(|file| file.write_all(svg.as_bytes()))
    }

    fn finish(self: Box<Self>) -> Result<(&'static str, u64, usize), ExportError> {
        let removed = self.files.finish()?;
        Ok(("svg", self.files.bytes(), removed))
    }

    fn kept(&self) -> usize {
        self.files.written()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinates_are_short() {
        let mut s = String::new();
        for v in [0, 150, -150, 1234, -5, 100] {
            push_coord(&mut s, v);
        }
        assert_eq!(s, " 0 1.5-1.5 12.34-0.05 1");
        assert_eq!(number(2.0), "2");
        assert_eq!(number(0.5), "0.5");
        assert_eq!(number(-0.0), "0");
        assert_eq!(paint("fill", Rgba::rgb(1, 2, 255)), " fill=\"#0102ff\"");
        assert_eq!(
            paint("stroke", Rgba::with_alpha(0, 0, 0, 51)),
            " stroke=\"#000000\" stroke-opacity=\"0.2\""
        );
    }

    #[test]
    fn a_ring_is_a_closed_relative_path() {
        let ring = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(10.0, 0.0),
            Vec2::new(10.0, 10.0),
            Vec2::new(0.0, 10.0),
        ];
        let mut s = String::new();
        path_data(&mut s, &[ring]);
        assert!(s.starts_with("M 0 0c"), "{s}");
        assert!(s.ends_with('z'), "{s}");
        // Four segments of six numbers.
        let numbers = s[1..s.len() - 1]
            .replace('c', " ")
            .replace('-', " -")
            .split_whitespace()
            .count();
        assert_eq!(numbers, 2 + 4 * 6);
    }
}
