//! The CPU 2D renderer (DESIGN.md §7): the layers filled with their
//! colours, anti-aliased contour lines of a given pixel width, and the
//! streak under or over. Layers are composited in linear light, in the
//! order background, streak (under), water, bubbles, foam, streak (over).

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::fields::{FrameField, ISO, Layers, Sample};
use crate::parallel::Execution;
use crate::params::{Params, Rgba, StreakPlacement};
use crate::util::RgbaImage;

use super::request::RenderRequest;
use super::srgb::encode_premultiplied;

/// The world rectangle an image shows (y up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View2D {
    pub min: Vec2,
    pub max: Vec2,
}

impl View2D {
    /// A view of the box with a margin (a fraction of its size), widened
    /// so that its aspect ratio is the image's.
    pub fn fit(min: Vec2, max: Vec2, margin: f32, width: u32, height: u32) -> Self {
        let size = (max - min).max(Vec2::splat(1e-6));
        let pad = size * margin;
        let (mut lo, mut hi) = (min - pad, max + pad);
        let aspect = width as f32 / height.max(1) as f32;
        let span = hi - lo;
        if span.x / span.y < aspect {
            let extra = span.y * aspect - span.x;
            lo.x -= 0.5 * extra;
            hi.x += 0.5 * extra;
        } else {
            let extra = span.x / aspect - span.y;
            lo.y -= 0.5 * extra;
            hi.y += 0.5 * extra;
        }
        Self { min: lo, max: hi }
    }

    /// World position of the centre of pixel (x, y) (row 0 at the top).
    #[inline]
    pub fn world(&self, x: u32, y: u32, width: u32, height: u32) -> Vec3 {
        let u = (x as f32 + 0.5) / width as f32;
        let v = (y as f32 + 0.5) / height as f32;
        Vec3::new(
            self.min.x + u * (self.max.x - self.min.x),
            self.max.y - v * (self.max.y - self.min.y),
            0.0,
        )
    }

    /// World units per pixel (the mean of both axes).
    pub fn pixel_size(&self, width: u32, height: u32) -> f32 {
        0.5 * ((self.max.x - self.min.x) / width as f32 + (self.max.y - self.min.y) / height as f32)
    }
}

struct Style {
    background: [f32; 4],
    layers: [([f32; 4], [f32; 4]); 3],
    streak: [f32; 4],
    half_width: f32,
    streak_strength: f32,
    streak_opacity: f32,
    streak_over: bool,
}

impl Style {
    fn new(p: &Params) -> Self {
        let c = |c: Rgba| c.to_linear();
        Self {
            background: c(p.background),
            layers: [
                (c(p.water_fill), c(p.water_line)),
                (c(p.bubble_fill), c(p.bubble_line)),
                (c(p.foam_fill), c(p.foam_line)),
            ],
            streak: c(p.streak_color),
            half_width: 0.5 * p.contour_width,
            streak_strength: p.streak_strength,
            streak_opacity: p.streak_opacity,
            streak_over: p.streak_placement == StreakPlacement::Over,
        }
    }
}

/// "Over" compositing of a colour with coverage `alpha` onto premultiplied `dst`.
#[inline]
pub(super) fn over(dst: &mut [f32; 4], colour: [f32; 4], alpha: f32) {
    let a = (colour[3] * alpha).clamp(0.0, 1.0);
    if a <= 0.0 {
        return;
    }
    for c in 0..3 {
        dst[c] = colour[c] * a + dst[c] * (1.0 - a);
    }
    dst[3] = a + dst[3] * (1.0 - a);
}

/// The signed distance, in pixels, from a sample's point to its layer's
/// 0.5 iso-line (positive inside) to first order: (φ − 0.5) / |∇φ|.
/// `None` where the layer is absent (no value, no gradient).
#[inline]
fn first_order_distance(sample: Sample, pixel: f32) -> Option<f32> {
    if sample.value == 0.0 && sample.gradient == Vec3::ZERO {
        return None;
    }
    let g = sample.gradient.length() * pixel;
    Some(if g > 1e-9 {
        (sample.value - ISO) / g
    } else if sample.value >= ISO {
        f32::INFINITY
    } else {
        f32::NEG_INFINITY
    })
}

/// The signed distance, in pixels, from `q` to a layer's 0.5 iso-line
/// (positive inside; `None` where the layer is absent): the first-order
/// estimate of `sample` (the layer at `q`), refined where it says the line
/// is within `near` pixels by a second Newton step from the point it
/// points at (`layer` picks the layer from the field there). Where the
/// field only dips towards 0.5 and does not cross it — a shallow gap
/// between rows of particles inside a body — the first estimate is small
/// on the dip's slopes, but at the point it points at the field is still
/// above 0.5 with a vanishing gradient: the refined distance is large and
/// no contour line is drawn there. Across a real crossing the second step
/// only corrects the first by its curvature; where it would overshoot to
/// the other side of `q` (the first step crossed the line into a flat
/// field), the crossing is interpolated between the two points instead;
/// inside, where it goes on in the same direction and the field at the
/// point it then points at has not come halfway to 0.5, there is no line
/// within reach (a body's field rippled under the pixel, seen from far
/// off). Outside it is left as it is: there, at the corner of a notch, the
/// same test dropped pixels of a real outline.
#[inline]
pub fn iso_distance(
    field: &FrameField,
    q: Vec3,
    sample: Sample,
    layer: fn(&Layers) -> Sample,
    pixel: f32,
    near: f32,
) -> Option<f32> {
    let d = first_order_distance(sample, pixel)?;
    if d.is_nan() || d.abs() >= near {
        return Some(d);
    }
    let n = sample.gradient / sample.gradient.length();
    let at = q - n * (d * pixel);
    let there = layer(&field.evaluate_surfaces(at));
    let Some(more) = first_order_distance(there, pixel) else {
        return Some(d);
    };
    let refined = d + more;
    if (d > 0.0 && refined < 0.0) || (d < 0.0 && refined > 0.0) {
        // The point the first step pointed at is on the other side, so the
        // line lies between it and `q`: the second step, which would put
        // `q` itself on the other side, overshot where the field flattens
        // beyond the line (the saddle of a notch between two lobes; there
        // it drew a pixel of background inside the fill). The crossing is
        // then interpolated between the two values.
        let t = (sample.value - ISO) / (sample.value - there.value);
        return Some(d * t);
    }
    if d > 0.0 && more > 0.0 && refined < near {
        // The second step went on in the same direction, so the first fell
        // short: the field may not be near linear over the pixel
        // (particles under a pixel apart ripple it). The line is where the
        // estimate says only if the field at the point it now points at
        // has come at least halfway to the iso-value (two steps towards a
        // real crossing all but reach it); inside a body the ripples never
        // get there, and their would-be lines drew a stipple over a body
        // seen from far off.
        let beyond = layer(&field.evaluate_surfaces(q - n * (refined * pixel)));
        if beyond.value - ISO > 0.5 * (sample.value - ISO) {
            return Some(near);
        }
    }
    Some(refined)
}

/// The layers of the 2D renderers, in compositing order, with the sample
/// each takes from [`Layers`].
pub const LAYER_SAMPLES: [fn(&Layers) -> Sample; 3] = [|l| l.water, |l| l.bubbles, |l| l.foam];

/// Fill coverage and contour-line coverage of a layer at a pixel from its
/// signed distance to the iso-line in pixels ([`iso_distance`]).
#[inline]
pub fn coverage(distance: Option<f32>, half_width: f32) -> (f32, f32) {
    let Some(distance) = distance else {
        return (0.0, 0.0);
    };
    let fill = (distance + 0.5).clamp(0.0, 1.0);
    let line = if half_width > 0.0 {
        (half_width + 0.5 - distance.abs()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (fill, line)
}

/// The (fill, line) coverages of the water, bubble and foam layers at `q`
/// (`layers` = the field there).
#[inline]
pub fn layer_coverages(
    field: &FrameField,
    q: Vec3,
    layers: &Layers,
    pixel: f32,
    half_width: f32,
) -> [(f32, f32); 3] {
    LAYER_SAMPLES.map(|layer| {
        let d = iso_distance(field, q, layer(layers), layer, pixel, half_width + 0.5);
        coverage(d, half_width)
    })
}

/// Renders a frame's layers into an image seen through `view`, as
/// `request` asks (its size and execution): the 2D half of
/// [`CpuRenderer`](super::CpuRenderer), the door to it.
pub(super) fn render_2d(request: &RenderRequest<'_>, view: View2D) -> RgbaImage {
    let RenderRequest {
        field,
        params,
        width,
        height,
        execution,
        ..
    } = *request;
    let style = Style::new(params);
    let pixel = view.pixel_size(width, height);
    let mut image = RgbaImage::new(width, height);
    let row_bytes = width as usize * 4;
    let background = {
        let mut dst = [0.0f32; 4];
        over(&mut dst, style.background, 1.0);
        encode_premultiplied(dst)
    };
    let shade_row = |(y, row): (usize, &mut [u8])| {
        for x in 0..width {
            let q = view.world(x, y as u32, width, height);
            if !field.reaches(q) {
                row[x as usize * 4..x as usize * 4 + 4].copy_from_slice(&background);
                continue;
            }
            let layers = field.evaluate(q);
            // Premultiplied linear RGBA, starting from the background.
            let mut dst = [0.0f32; 4];
            over(&mut dst, style.background, 1.0);
            let streak_alpha =
                (style.streak_strength * layers.streak).clamp(0.0, style.streak_opacity);
            if !style.streak_over {
                over(&mut dst, style.streak, streak_alpha);
            }
            let coverages = layer_coverages(field, q, &layers, pixel, style.half_width);
            for ((f, l), (fill, line)) in coverages.into_iter().zip(style.layers) {
                over(&mut dst, fill, f);
                over(&mut dst, line, l);
            }
            if style.streak_over {
                over(&mut dst, style.streak, streak_alpha);
            }
            row[x as usize * 4..x as usize * 4 + 4].copy_from_slice(&encode_premultiplied(dst));
        }
    };
    match execution {
        Execution::Parallel => image
            .pixels
            .par_chunks_mut(row_bytes)
            .enumerate()
            .for_each(shade_row),
        Execution::Sequential => image
            .pixels
            .chunks_mut(row_bytes)
            .enumerate()
            .for_each(shade_row),
    }
    image
}
