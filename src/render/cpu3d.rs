//! The CPU 3D renderer (DESIGN.md §7, paper §5.2–5.3), the reference the
//! GPU preview is checked against.
//!
//! Rays from a perspective [`Camera`] march through the sparse field grid
//! of [`FieldGrid`] (trilinear samples every half grid spacing, empty
//! cells jumped over, and where every drawn layer is on its side by more
//! than the margin, as far ahead as its brick's bound on the field's slope
//! allows — through the soft outer band of a body surface, whose field
//! falls over some 2.7 R); a change of side of the 0.5 iso-value of a layer is
//! refined by bisection on the exact field, down to a quarter of the
//! pixel's footprint, and finished by a secant step; the normal is the
//! gradient there ([`FieldGrid::surfaces`]: exact, but for the body
//! surface's part, which its lattice gives). Drawn: the water (φ_SD +
//! φ_SC) and the foam (φ_SF), opaque, the nearer wins; the bubbles (φ_SB)
//! as semi-transparent surfaces only when the eye is under water
//! (φ_water(eye) ≥ 0.5), in front of the first opaque surface. Seen from
//! under water the water surface is reached from inside (φ falls below
//! 0.5), and it is lit as if the light came through it (its outward normal
//! faces the light).
//!
//! Shading in linear light: Blinn-Phong diffuse with ambient, an optional
//! highlight, optional toon bands (diffuse quantized to `toon_bands` levels,
//! the highlight to on/off), the surface pattern of [`super::pattern`] as
//! the water's albedo, foam in its own colour. Silhouettes: lines where the
//! drawn surface or the depth jumps between neighbouring samples, centred
//! on the jump and `contour_width` pixels wide, anti-aliased by distance.
//! Antialiasing renders `antialias²` rays per pixel and averages them.
//!
//! Every sample is computed on its own, so the image does not depend on
//! threads: [`Execution::Sequential`] gives the same bytes.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use glam::Vec3;
use rayon::prelude::*;

use super::camera::{Camera, Ray};
use super::grid3d::{
    BUBBLES, CellSample, DrawnLayers, FOAM, FieldGrid, FieldRef, LAYERS, MARGIN, WATER,
};
use super::pattern::{AirIndex, Pattern};
use super::request::RenderRequest;
use super::srgb::encode_premultiplied;
use crate::fields::{FrameField, ISO, Kind};
use crate::parallel::Execution;
use crate::params::{Params, Rgba};
use crate::util::RgbaImage;

/// Bubble surfaces composited per ray, nearest first.
const MAX_BUBBLES: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Surface {
    Water,
    Foam,
}

/// A point on a surface: ray parameter, position, outward unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hit {
    t: f32,
    point: Vec3,
    normal: Vec3,
}

#[derive(Debug, Clone, Copy, Default)]
struct Trace {
    opaque: Option<(Surface, Hit)>,
    bubbles: [Option<Hit>; MAX_BUBBLES],
}

/// Everything a ray needs, shared by all rays of an image.
struct Tracer<'a> {
    grid: &'a FieldGrid<'a>,
    drawn: [bool; LAYERS],
    start_inside: [bool; LAYERS],
    /// World size of one sample's footprint per unit of ray length.
    pixel_angle: f32,
}

impl Tracer<'_> {
    fn value(&self, ray: &Ray, layer: usize, t: f32) -> f32 {
        self.grid.exact(ray.at(t))[layer]
    }

    /// The crossing of `layer`'s iso-value in [ta, tb] for a ray on side
    /// `inside` at ta, given the exact value `fb` at tb; `None` when the
    /// exact field does not change side there.
    fn refine(
        &self,
        ray: &Ray,
        layer: usize,
        (mut ta, mut tb): (f32, f32),
        mut fb: f32,
        inside: bool,
    ) -> Option<f32> {
        let is_in = |v: f32| v >= ISO;
        let mut fa = self.value(ray, layer, ta);
        if is_in(fa) != inside {
            // The exact field crossed already, before the samples showed it.
            return Some(ta);
        }
        if is_in(fb) == inside {
            // Both ends on the same side (the trilinear field said otherwise):
            // look inside the interval once.
            let (a, b) = (ta, tb);
            let mut found = false;
            for j in 1..4 {
                let tj = a + (b - a) * j as f32 / 4.0;
                let fj = self.value(ray, layer, tj);
                if is_in(fj) != inside {
                    (tb, fb) = (tj, fj);
                    found = true;
                    break;
                }
                (ta, fa) = (tj, fj);
            }
            if !found {
                return None;
            }
        }
        let floor = 1e-5 * self.grid.spacing();
        for _ in 0..24 {
            if tb - ta <= (0.25 * self.pixel_angle * ta).max(floor) {
                break;
            }
            let tm = 0.5 * (ta + tb);
            let fm = self.value(ray, layer, tm);
            if is_in(fm) == inside {
                (ta, fa) = (tm, fm);
            } else {
                (tb, fb) = (tm, fm);
            }
        }
        let denom = fa - fb;
        let s = if denom.abs() > 1e-12 {
            ((fa - ISO) / denom).clamp(0.0, 1.0)
        } else {
            0.5
        };
        Some(ta + (tb - ta) * s)
    }

    fn hit(&self, ray: &Ray, layer: usize, t: f32) -> Hit {
        let point = ray.at(t);
        let l = self.grid.surfaces(point);
        let g = match layer {
            WATER => l.water.gradient,
            FOAM => l.foam.gradient,
            _ => l.bubbles.gradient,
        };
        Hit {
            t,
            point,
            // The fields fall outward: the outward normal is −∇φ.
            normal: (-g).try_normalize().unwrap_or(-ray.direction),
        }
    }

    fn trace(&self, ray: &Ray) -> Trace {
        let mut out = Trace::default();
        let Some((t0, t1)) = self.grid.clip(ray) else {
            return out;
        };
        let inv = ray.direction.recip();
        let dt = 0.5 * self.grid.spacing();
        let mut side = self.start_inside;
        let (mut t, mut t_prev) = (t0, t0);
        let mut bubbles = 0;
        while t < t1 {
            let t_next = (t + dt).min(t1);
            let sample = self.grid.sample(ray, inv, t_next, side);
            // Trilinear values, and exact ones where known.
            let (values, mut exact) = match sample {
                CellSample::Skip { .. } => ([0.0; LAYERS], None),
                CellSample::Grid { values, .. } => (values, None),
                CellSample::Exact(v) => (v, Some(v)),
            };
            let mut opaque: Option<(Surface, usize, f32)> = None;
            for layer in [WATER, FOAM, BUBBLES] {
                if !self.drawn[layer] || matches!(sample, CellSample::Skip { .. }) {
                    continue;
                }
                let v = values[layer];
                let grid_crossed = (v >= ISO) != side[layer];
                let near = if side[layer] {
                    v < ISO + MARGIN
                } else {
                    v >= ISO - MARGIN
                };
                if !near {
                    continue;
                }
                let fb = exact.get_or_insert_with(|| self.grid.exact(ray.at(t_next)))[layer];
                if (fb >= ISO) == side[layer] && !grid_crossed {
                    continue;
                }
                let Some(th) = self.refine(ray, layer, (t_prev, t_next), fb, side[layer]) else {
                    continue;
                };
                let entering = !side[layer];
                side[layer] = entering;
                let candidate = match layer {
                    WATER => Some(Surface::Water),
                    FOAM if entering => Some(Surface::Foam),
                    _ => None,
                };
                if let Some(surface) = candidate {
                    if opaque.is_none_or(|(_, _, t)| th < t) {
                        opaque = Some((surface, layer, th));
                    }
                } else if layer == BUBBLES && entering && bubbles < MAX_BUBBLES {
                    out.bubbles[bubbles] = Some(self.hit(ray, BUBBLES, th));
                    bubbles += 1;
                }
            }
            if let Some((surface, layer, th)) = opaque {
                out.opaque = Some((surface, self.hit(ray, layer, th)));
                for b in &mut out.bubbles {
                    if b.is_some_and(|b| b.t > th) {
                        *b = None;
                    }
                }
                break;
            }
            (t, t_prev) = (t_next, t_next);
            match sample {
                CellSample::Skip { exit } if exit > t => (t, t_prev) = (exit, exit),
                CellSample::Grid {
                    values,
                    slope,
                    exit,
                } => {
                    // Every drawn layer on its side by more than the margin
                    // stays there for (gap / slope) of the ray (within the cell).
                    let mut reach = f32::INFINITY;
                    for layer in [WATER, FOAM, BUBBLES] {
                        if !self.drawn[layer] {
                            continue;
                        }
                        let v = values[layer];
                        let gap = if side[layer] {
                            v - (ISO + MARGIN)
                        } else {
                            (ISO - MARGIN) - v
                        };
                        reach = reach.min(if gap > 0.0 {
                            gap / slope[layer].max(1e-12)
                        } else {
                            0.0
                        });
                    }
                    let jump = (t + reach).min(exit);
                    if jump > t + dt {
                        (t, t_prev) = (jump - dt, jump - dt);
                    }
                }
                _ => {}
            }
        }
        out
    }
}

/// The image's settings, in linear light (shared with the GPU twin).
pub(crate) struct Style {
    pub(crate) background: [f32; 4],
    pub(crate) water: [f32; 3],
    pub(crate) foam: [f32; 3],
    pub(crate) bubble: [f32; 3],
    pub(crate) lines: [[f32; 4]; 2],
    pub(crate) light: Vec3,
    pub(crate) ambient: f32,
    pub(crate) specular: f32,
    pub(crate) shininess: f32,
    pub(crate) toon_bands: u32,
    pub(crate) bubble_opacity: f32,
    pub(crate) pattern: Option<Pattern>,
}

fn rgb(c: Rgba) -> [f32; 3] {
    let l = c.to_linear();
    [l[0], l[1], l[2]]
}

impl Style {
    pub(crate) fn new(p: &Params, radius: f32) -> Self {
        let light = Vec3::from_array(p.light_direction)
            .try_normalize()
            .unwrap_or(Vec3::Y);
        Self {
            background: p.background.to_linear(),
            water: rgb(p.water_fill),
            foam: rgb(p.foam_fill),
            bubble: rgb(p.bubble_fill),
            lines: [p.water_line.to_linear(), p.foam_line.to_linear()],
            light,
            ambient: p.ambient,
            specular: p.specular,
            shininess: p.shininess,
            toon_bands: p.toon_bands,
            bubble_opacity: p.bubble_opacity,
            pattern: p.surface_pattern.then(|| Pattern::new(p, radius)),
        }
    }

    /// Blinn-Phong with ambient and optional toon bands. `lit_normal` is
    /// the normal the light is taken on, `normal` the one facing the eye.
    fn shade(&self, albedo: [f32; 3], normal: Vec3, lit_normal: Vec3, to_eye: Vec3) -> [f32; 3] {
        let n_l = lit_normal.dot(self.light);
        let mut diffuse = n_l.max(0.0);
        let mut highlight = if self.specular > 0.0 && n_l > 0.0 {
            let h = (self.light + to_eye).normalize_or_zero();
            normal.dot(h).max(0.0).powf(self.shininess)
        } else {
            0.0
        };
        match self.toon_bands {
            0 => {}
            1 => {
                diffuse = 1.0;
                highlight = if highlight >= 0.5 { 1.0 } else { 0.0 };
            }
            b => {
                let b = b as f32;
                diffuse = (diffuse * b).floor().min(b - 1.0) / (b - 1.0);
                highlight = if highlight >= 0.5 { 1.0 } else { 0.0 };
            }
        }
        let light = self.ambient + (1.0 - self.ambient) * diffuse;
        let spec = self.specular * highlight;
        [
            albedo[0] * light + spec,
            albedo[1] * light + spec,
            albedo[2] * light + spec,
        ]
    }
}

/// One ray's result before outlines: premultiplied linear colour, depth and
/// surface (0 none, 1 water, 2 foam).
#[derive(Debug, Clone, Copy, Default)]
struct SampleOut {
    colour: [f32; 4],
    depth: f32,
    surface: u8,
}

#[inline]
fn over(dst: &mut [f32; 4], colour: [f32; 3], alpha: f32) {
    let a = alpha.clamp(0.0, 1.0);
    for c in 0..3 {
        dst[c] = colour[c] * a + dst[c] * (1.0 - a);
    }
    dst[3] = a + dst[3] * (1.0 - a);
}

fn shade_trace(
    trace: &Trace,
    ray: &Ray,
    style: &Style,
    air: &AirIndex,
    under_water: bool,
) -> SampleOut {
    let to_eye = -ray.direction;
    let facing = |n: Vec3| if n.dot(to_eye) < 0.0 { -n } else { n };
    let b = style.background;
    let mut out = SampleOut {
        colour: [b[0] * b[3], b[1] * b[3], b[2] * b[3], b[3]],
        depth: f32::INFINITY,
        surface: 0,
    };
    if let Some((surface, hit)) = trace.opaque {
        let n = facing(hit.normal);
        let (albedo, lit) = match surface {
            Surface::Water => {
                let albedo = match &style.pattern {
                    Some(p) => p.albedo(&air.sample(hit.point), hit.point, hit.normal).0,
                    None => style.water,
                };
                // From under water the light comes through the surface.
                (albedo, if under_water { hit.normal } else { n })
            }
            Surface::Foam => (style.foam, n),
        };
        let c = style.shade(albedo, n, lit, to_eye);
        out.colour = [c[0], c[1], c[2], 1.0];
        out.depth = hit.t;
        out.surface = match surface {
            Surface::Water => 1,
            Surface::Foam => 2,
        };
    }
    // Bubbles back to front, each more opaque towards its rim.
    for hit in trace.bubbles.iter().rev().flatten() {
        let n = facing(hit.normal);
        let rim = (1.0 - n.dot(to_eye).abs()).powi(3);
        let alpha = style.bubble_opacity + (1.0 - style.bubble_opacity) * rim;
        let c = style.shade(style.bubble, n, n, to_eye);
        over(&mut out.colour, c, alpha);
    }
    out
}

/// Outlines where the surface or the depth jumps between neighbouring
/// samples: each jump is a point midway between the two samples, and a
/// sample within half the line width of one is covered by the line colour
/// of the nearer surface (coverage falling linearly over the last pixel).
struct Outline {
    /// Half the line width, in samples.
    half_width: f32,
    /// Smallest depth jump outlined, in scene units.
    depth_jump: f32,
    pixel_angle: f32,
    /// Line colours of water and foam.
    lines: [[f32; 4]; 2],
}

fn outline(
    samples: &mut [SampleOut],
    width: usize,
    height: usize,
    style: &Outline,
    execution: Execution,
) {
    let Outline {
        half_width,
        depth_jump,
        pixel_angle,
        lines,
    } = *style;
    if half_width <= 0.0 || width == 0 || height == 0 {
        return;
    }
    let jump = |a: &SampleOut, b: &SampleOut| -> Option<u8> {
        if a.surface == 0 && b.surface == 0 {
            return None;
        }
        let near = if a.depth <= b.depth { a } else { b };
        let differs = a.surface != b.surface || {
            let t = near.depth;
            (a.depth - b.depth).abs() > depth_jump.max(6.0 * pixel_angle * t)
        };
        differs.then_some(near.surface)
    };
    // Per sample: the surface of the jump to its right and below (0: none).
    let mut right = vec![0u8; width * height];
    let mut down = vec![0u8; width * height];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if x + 1 < width
                && let Some(s) = jump(&samples[i], &samples[i + 1])
            {
                right[i] = s;
            }
            if y + 1 < height
                && let Some(s) = jump(&samples[i], &samples[i + width])
            {
                down[i] = s;
            }
        }
    }
    // Summed-area table of jumps, to skip samples far from every line.
    let w1 = width + 1;
    let mut sat = vec![0u32; w1 * (height + 1)];
    for y in 0..height {
        let mut row = 0u32;
        for x in 0..width {
            let i = y * width + x;
            row += (right[i] != 0) as u32 + (down[i] != 0) as u32;
            sat[(y + 1) * w1 + x + 1] = sat[y * w1 + x + 1] + row;
        }
    }
    let reach = (half_width + 0.5).ceil() as i64;
    let line_row = |(y, row): (usize, &mut [SampleOut])| {
        let y0 = (y as i64 - reach).max(0) as usize;
        let y1 = ((y as i64 + reach) as usize).min(height - 1);
        for (x, out) in row.iter_mut().enumerate() {
            let x0 = (x as i64 - reach).max(0) as usize;
            let x1 = ((x as i64 + reach) as usize).min(width - 1);
            let count = sat[(y1 + 1) * w1 + x1 + 1] + sat[y0 * w1 + x0]
                - sat[y0 * w1 + x1 + 1]
                - sat[(y1 + 1) * w1 + x0];
            if count == 0 {
                continue;
            }
            let mut best = (f32::INFINITY, 0u8);
            for qy in y0..=y1 {
                for qx in x0..=x1 {
                    let i = qy * width + qx;
                    for (s, mx, my) in [
                        (right[i], qx as f32 + 0.5, qy as f32),
                        (down[i], qx as f32, qy as f32 + 0.5),
                    ] {
                        if s == 0 {
                            continue;
                        }
                        let d = ((mx - x as f32).powi(2) + (my - y as f32).powi(2)).sqrt();
                        if d < best.0 || (d == best.0 && s < best.1) {
                            best = (d, s);
                        }
                    }
                }
            }
            let coverage = (half_width + 0.5 - best.0).clamp(0.0, 1.0);
            if coverage > 0.0 {
                let c = lines[(best.1 - 1) as usize];
                over(&mut out.colour, [c[0], c[1], c[2]], coverage * c[3]);
            }
        }
    };
    match execution {
        Execution::Parallel => samples.par_chunks_mut(width).enumerate().for_each(line_row),
        Execution::Sequential => samples.chunks_mut(width).enumerate().for_each(line_row),
    }
}

/// What an image's rays start from, shared by the CPU ray caster and its GPU
/// twin: the samples, whether the eye is under water and which layers are
/// drawn and on which side of them the eye is.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Setup {
    /// Rays per pixel edge.
    pub aa: u32,
    /// Samples per row and column (`aa` × the image's).
    pub samples: (usize, usize),
    /// World size of one sample's footprint per unit of ray length.
    pub pixel_angle: f32,
    pub drawn: DrawnLayers,
    pub start_inside: [bool; LAYERS],
    pub under_water: bool,
    /// Distance between the field grid's samples.
    pub grid_spacing: f32,
    /// Half the silhouette width, in samples.
    pub half_width: f32,
    /// Smallest depth jump outlined, in scene units.
    pub depth_jump: f32,
}

impl Setup {
    pub(crate) fn new(
        field: &FrameField,
        params: &Params,
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Self {
        let at_eye = field.evaluate(camera.eye());
        let under_water = at_eye.water.value >= ISO;
        let has = |kind: Kind| match kind {
            Kind::Foam => !field.shapes.foam.is_empty(),
            Kind::Bubble => !field.shapes.bubbles.is_empty(),
            _ => true,
        };
        let drawn = DrawnLayers {
            water: true,
            foam: has(Kind::Foam),
            bubbles: under_water && has(Kind::Bubble),
        };
        let aa = params.antialias.clamp(1, 4);
        let samples = (width as usize * aa as usize, height as usize * aa as usize);
        let pixel_angle =
            2.0 * (0.5 * camera.fov_y_deg.to_radians()).tan() / samples.1.max(1) as f32;
        Self {
            aa,
            samples,
            pixel_angle,
            drawn,
            start_inside: [
                under_water,
                drawn.foam && at_eye.foam.value >= ISO,
                drawn.bubbles && at_eye.bubbles.value >= ISO,
            ],
            under_water,
            grid_spacing: params.grid_spacing * field.radius,
            half_width: 0.5 * params.contour_width * aa as f32,
            depth_jump: params.silhouette_depth * field.radius,
        }
    }
}

/// Renders a 3D frame's fields as `request` asks (its size, execution,
/// cancel and kept grid), seen by `camera`; `air` holds the particles'
/// states and air for the surface pattern ([`AirIndex::new`]): the 3D half
/// of [`CpuRenderer`](super::CpuRenderer), the door to it. Stops early
/// once the request's cancel is set (checked per row of samples and
/// between the passes): `None` then, never a partial image. A kept grid
/// gives the image a fresh one does (a brick is the same whichever render
/// sampled it).
pub(super) fn render_3d(
    request: &RenderRequest<'_>,
    camera: &Camera,
    air: &AirIndex,
) -> Option<RgbaImage> {
    let RenderRequest {
        field,
        params,
        width,
        height,
        cancel,
        kept_grid,
        ..
    } = *request;
    if cancel.is_cancelled() {
        return None;
    }
    let setup = Setup::new(field, params, camera, width, height);
    let (spacing, drawn) = (setup.grid_spacing, setup.drawn);
    let kept = kept_grid.and_then(|kept| kept.grid_for(field, spacing, drawn));
    let fresh;
    let grid = match &kept {
        Some(kept) => &kept.grid,
        None => {
            fresh = FieldGrid::new(field, spacing, drawn);
            &fresh
        }
    };
    render_on(grid, setup, request, camera, air)
}

/// A brick grid kept between renders of one frame's fields (the editor's
/// preview while the camera moves): the bricks one render sampled are there
/// for the next, whose rays mostly cross the same ones. Renders of other
/// fields ([`RenderRequest::field`]) draw from a fresh grid.
pub struct KeptGrid {
    field: Arc<FrameField>,
    grid: Mutex<Option<Arc<SpacedGrid>>>,
}

/// A grid with the spacing and layers it was built for.
struct SpacedGrid {
    spacing: f32,
    drawn: DrawnLayers,
    grid: FieldGrid<'static>,
}

impl KeptGrid {
    /// No grid yet, for renders of `field`.
    pub fn new(field: Arc<FrameField>) -> Self {
        Self {
            field,
            grid: Mutex::new(None),
        }
    }

    /// The kept grid when it was built for this spacing and these layers,
    /// else a new one, kept; `None` for fields other than the kept ones.
    fn grid_for(
        &self,
        field: &FrameField,
        spacing: f32,
        drawn: DrawnLayers,
    ) -> Option<Arc<SpacedGrid>> {
        if !std::ptr::eq(&*self.field, field) {
            return None;
        }
        let mut kept = self.grid.lock().unwrap_or_else(|e| e.into_inner());
        let fits = |k: &SpacedGrid| k.spacing == spacing && k.drawn == drawn;
        if !kept.as_deref().is_some_and(fits) {
            *kept = Some(Arc::new(SpacedGrid {
                spacing,
                drawn,
                grid: FieldGrid::new(FieldRef::Shared(self.field.clone()), spacing, drawn),
            }));
        }
        kept.clone()
    }
}

/// The render from `grid`, built over the request's fields for `setup`'s
/// spacing and layers.
fn render_on(
    grid: &FieldGrid<'_>,
    setup: Setup,
    request: &RenderRequest<'_>,
    camera: &Camera,
    air: &AirIndex,
) -> Option<RgbaImage> {
    let RenderRequest {
        field,
        params,
        width,
        height,
        execution,
        cancel,
        ..
    } = *request;
    let Setup {
        aa,
        samples: (sw, sh),
        pixel_angle,
        drawn,
        start_inside,
        under_water,
        ..
    } = setup;
    let style = Style::new(params, field.radius);
    let tracer = Tracer {
        grid,
        drawn: [drawn.water, drawn.foam, drawn.bubbles],
        start_inside,
        pixel_angle,
    };
    let mut samples = vec![SampleOut::default(); sw * sh];
    let inv_aa = 1.0 / aa as f32;
    // Set by a row that saw the cancel (its samples are left unset).
    let skipped = AtomicBool::new(false);
    let trace_row = |(y, row): (usize, &mut [SampleOut])| {
        if cancel.is_cancelled() {
            skipped.store(true, Ordering::Relaxed);
            return;
        }
        for (x, out) in row.iter_mut().enumerate() {
            let ray = camera.ray(
                (x as f32 + 0.5) * inv_aa - 0.5,
                (y as f32 + 0.5) * inv_aa - 0.5,
                width,
                height,
            );
            let trace = tracer.trace(&ray);
            *out = shade_trace(&trace, &ray, &style, air, under_water);
        }
    };
    match execution {
        Execution::Parallel => samples
            .par_chunks_mut(sw.max(1))
            .enumerate()
            .for_each(trace_row),
        Execution::Sequential => samples
            .chunks_mut(sw.max(1))
            .enumerate()
            .for_each(trace_row),
    }
    if skipped.load(Ordering::Relaxed) || cancel.is_cancelled() {
        return None;
    }
    if params.silhouettes {
        let lines = Outline {
            half_width: setup.half_width,
            depth_jump: setup.depth_jump,
            pixel_angle,
            lines: style.lines,
        };
        outline(&mut samples, sw, sh, &lines, execution);
    }
    // Average each pixel's samples (premultiplied, linear) and encode.
    let mut image = RgbaImage::new(width, height);
    let row_bytes = width as usize * 4;
    let weight = 1.0 / (aa * aa) as f32;
    let encode_row = |(y, row): (usize, &mut [u8])| {
        for x in 0..width as usize {
            let mut sum = [0.0f32; 4];
            for sy in 0..aa as usize {
                for sx in 0..aa as usize {
                    let s = &samples[(y * aa as usize + sy) * sw + x * aa as usize + sx];
                    for (acc, c) in sum.iter_mut().zip(s.colour) {
                        *acc += c;
                    }
                }
            }
            row[x * 4..x * 4 + 4].copy_from_slice(&encode_premultiplied(sum.map(|c| c * weight)));
        }
    };
    match execution {
        Execution::Parallel => image
            .pixels
            .par_chunks_mut(row_bytes.max(1))
            .enumerate()
            .for_each(encode_row),
        Execution::Sequential => image
            .pixels
            .chunks_mut(row_bytes.max(1))
            .enumerate()
            .for_each(encode_row),
    }
    Some(image)
}
