//! The artifact meter of the 2D look (references `../shared/tools/look2d.py`
//! and `look2d_v2.py`): on a frame rendered with a flat look —
//! white background, pure blue water and line, concave crests, bubbles,
//! foam and streak off — it counts
//! - **pinholes**: holes of the water mask (background enclosed by water)
//!   whose centre of mass has at least 3 particles within 2R: the fill failed
//!   where there is water;
//! - **holes** (`look2d_v2.py`, what a viewer sees whatever the particles
//!   near it): enclosed holes of a body smaller than π(5R)², gaps between
//!   clumps of particles included;
//! - **notch**: background pixels that a closing of the bodies with a disc
//!   of radius 2R fills — slits, lace and bites narrower than 4R — per
//!   pixel of body outline;
//! - **hair**: pixels of the body components (at least 200 R² in area)
//!   that an opening with a disc of radius R removes, per pixel of the
//!   bodies' outline: thin strands glued to a body. Isolated droplets are
//!   their own components and never count.

use glam::Vec3;
use serde::Serialize;

use super::mask::{CROSS, Mask, centres};
use crate::params::{ParamValue, Rgba};
use crate::render::{RgbaImage, View2D};

/// The overrides that turn any 2D preset into the flat look the meter reads
/// (the same as `look2d.sh`).
pub fn flat_look_overrides() -> Vec<(&'static str, ParamValue)> {
    let white = Rgba::rgb(0xff, 0xff, 0xff);
    let blue = Rgba::rgb(0, 0, 0xff);
    vec![
        ("background", ParamValue::Color(white)),
        ("water_fill", ParamValue::Color(blue)),
        ("water_line", ParamValue::Color(blue)),
        ("concave_enabled", ParamValue::Bool(false)),
        ("bubbles_enabled", ParamValue::Bool(false)),
        ("foam_enabled", ParamValue::Bool(false)),
        ("streak_opacity", ParamValue::Float(0.0)),
    ]
}

/// What the meter found on one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Artifacts {
    /// Enclosed holes with at least 3 particles within 2R of their centre
    /// (the first meter, `look2d.py`).
    pub pinholes: usize,
    /// Holes smaller than π(5R)² enclosed by a body, whatever the
    /// particles near them (`look2d_v2.py`).
    pub holes: usize,
    /// Background pixels a closing of the bodies by a disc of 2R fills
    /// (slits, lace and bites narrower than 4R), holes aside, per pixel of
    /// body outline.
    pub notch: f64,
    /// Body pixels an opening by a disc of R removes (thin strands), per
    /// pixel of body outline.
    pub hair: f64,
    /// Pixels of the body components.
    pub body_px: usize,
}

/// The water mask of a flat-look image: clearly blue pixels.
pub fn water_mask(image: &RgbaImage) -> Mask {
    let (w, h) = (image.width as usize, image.height as usize);
    let mut mask = Mask::new(w, h);
    for (bit, px) in mask.bits.iter_mut().zip(image.pixels.chunks_exact(4)) {
        *bit = px[2] > 160 && px[0] < 128 && px[1] < 128;
    }
    mask
}

/// Measures a flat-look image of the particles at `positions` seen
/// through `view`, with particle radius `radius` (world units).
pub fn measure_artifacts(
    image: &RgbaImage,
    positions: &[Vec3],
    view: View2D,
    radius: f32,
) -> Artifacts {
    let water = water_mask(image);
    let (w, h) = (water.width, water.height);
    let scale = w as f64 / (view.max.x - view.min.x) as f64;
    let r_px = radius as f64 * scale;

    // Particles in pixel coordinates, binned for the 2R query.
    let points: Vec<(f64, f64)> = positions
        .iter()
        .map(|p| {
            (
                (p.x as f64 - view.min.x as f64) * scale,
                (view.max.y as f64 - p.y as f64) * scale,
            )
        })
        .collect();
    let reach = 2.0 * r_px;
    let bins = PointBins::new(&points, reach.max(1.0));

    // Pinholes: background components that do not touch the border.
    let background = water.not();
    let holes = background.components();
    let border = holes.touching_border([w, h, 1]);
    let pinholes = centres(&holes, w)
        .iter()
        .enumerate()
        .filter(|&(k, _)| !border[k + 1])
        .filter(|&(_, &(cx, cy))| bins.count_within(&points, cx, cy, reach) >= 3)
        .count();

    // The bodies: water components of at least 200 R².
    let parts = water.components();
    let min_body = 200.0 * r_px * r_px;
    let is_body: Vec<bool> = std::iter::once(false)
        .chain(parts.sizes.iter().map(|&s| s as f64 >= min_body))
        .collect();
    let mut body = Mask::new(w, h);
    for (bit, &l) in body.bits.iter_mut().zip(&parts.labels) {
        *bit = is_body[l as usize];
    }
    // Holes: what the bodies enclose (the rest of the image, 4-connected,
    // not touching its border); small ones are the fill's failures.
    let rest = body.not().components();
    let border = rest.touching_border([w, h, 1]);
    let small_area = std::f64::consts::PI * (5.0 * r_px).powi(2);
    let mut enclosed = Mask::new(w, h);
    let mut small = Mask::new(w, h);
    for (k, &l) in rest.labels.iter().enumerate() {
        if l > 0 && !border[l as usize] {
            enclosed.bits[k] = true;
            small.bits[k] = (rest.sizes[l as usize - 1] as f64) < small_area;
        }
    }
    let holes = (1..=rest.sizes.len())
        .filter(|&l| !border[l] && (rest.sizes[l - 1] as f64) < small_area)
        .count();
    // Notch: what a closing by a disc of 2R adds at the bodies, holes aside.
    let mut solid = body.clone();
    solid
        .bits
        .iter_mut()
        .zip(&small.bits)
        .for_each(|(b, &s)| *b |= s);
    let notch = solid
        .close_disc(2.0 * r_px)
        .and_not(&body)
        .and_not(&enclosed)
        .count();
    let outline = body.and_not(&body.erode(&CROSS)).count().max(1);
    // Hair: what an opening by a disc of radius R removes from the bodies.
    let thin = body.and_not(&body.open_disc(r_px)).count();
    Artifacts {
        pinholes,
        holes,
        notch: notch as f64 / outline as f64,
        hair: thin as f64 / outline as f64,
        body_px: body.count(),
    }
}

/// Points binned on a square grid for radius queries.
struct PointBins {
    cell: f64,
    origin: (f64, f64),
    columns: usize,
    rows: usize,
    starts: Vec<usize>,
    entries: Vec<usize>,
}

impl PointBins {
    fn new(points: &[(f64, f64)], cell: f64) -> Self {
        let finite = points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
        for p in finite {
            lo = (lo.0.min(p.0), lo.1.min(p.1));
            hi = (hi.0.max(p.0), hi.1.max(p.1));
        }
        if lo.0 > hi.0 {
            lo = (0.0, 0.0);
            hi = (0.0, 0.0);
        }
        let columns = (((hi.0 - lo.0) / cell) as usize + 1).min(1 << 14);
        let rows = (((hi.1 - lo.1) / cell) as usize + 1).min(1 << 14);
        let cell_of = |p: &(f64, f64)| -> Option<usize> {
            if !(p.0.is_finite() && p.1.is_finite()) {
                return None;
            }
            let c = (((p.0 - lo.0) / cell) as usize).min(columns - 1);
            let r = (((p.1 - lo.1) / cell) as usize).min(rows - 1);
            Some(r * columns + c)
        };
        let mut starts = vec![0usize; columns * rows + 1];
        for p in points {
            if let Some(c) = cell_of(p) {
                starts[c + 1] += 1;
            }
        }
        for k in 1..starts.len() {
            starts[k] += starts[k - 1];
        }
        let mut fill = starts.clone();
        let mut entries = vec![0; starts[columns * rows]];
        for (i, p) in points.iter().enumerate() {
            if let Some(c) = cell_of(p) {
                entries[fill[c]] = i;
                fill[c] += 1;
            }
        }
        Self {
            cell,
            origin: lo,
            columns,
            rows,
            starts,
            entries,
        }
    }

    fn count_within(&self, points: &[(f64, f64)], x: f64, y: f64, r: f64) -> usize {
        let c0 = ((x - r - self.origin.0) / self.cell).floor().max(0.0) as usize;
        let c1 = ((x + r - self.origin.0) / self.cell).floor();
        let r0 = ((y - r - self.origin.1) / self.cell).floor().max(0.0) as usize;
        let r1 = ((y + r - self.origin.1) / self.cell).floor();
        if c1 < 0.0 || r1 < 0.0 {
            return 0;
        }
        let c1 = (c1 as usize).min(self.columns - 1);
        let r1 = (r1 as usize).min(self.rows - 1);
        let mut n = 0;
        for row in r0..=r1 {
            for col in c0..=c1 {
                let cell = row * self.columns + col;
                for &i in &self.entries[self.starts[cell]..self.starts[cell + 1]] {
                    let (px, py) = points[i];
                    if (px - x).powi(2) + (py - y).powi(2) <= r * r {
                        n += 1;
                    }
                }
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn paint(image: &mut RgbaImage, inside: impl Fn(u32, u32) -> bool) {
        for y in 0..image.height {
            for x in 0..image.width {
                let i = (y as usize * image.width as usize + x as usize) * 4;
                let c = if inside(x, y) {
                    [0, 0, 255, 255]
                } else {
                    [255, 255, 255, 255]
                };
                image.pixels[i..i + 4].copy_from_slice(&c);
            }
        }
    }

    /// A 100×100 px view of 100×100 world units: one unit per pixel, y up.
    fn view() -> View2D {
        View2D {
            min: Vec2::ZERO,
            max: Vec2::splat(100.0),
        }
    }

    fn lattice(x0: f32, x1: f32, y0: f32, y1: f32, step: f32) -> Vec<Vec3> {
        let mut out = Vec::new();
        let mut y = y0;
        while y <= y1 {
            let mut x = x0;
            while x <= x1 {
                out.push(Vec3::new(x, y, 0.0));
                x += step;
            }
            y += step;
        }
        out
    }

    #[test]
    fn a_hole_among_particles_is_a_pinhole_and_an_air_pocket_is_not() {
        let mut image = RgbaImage::new(100, 100);
        // A block from x 10..90, rows 10..90, with two holes: one at pixel
        // (30, 30) among particles, one at (70, 70) where there are none.
        paint(&mut image, |x, y| {
            let block = (10..90).contains(&x) && (10..90).contains(&y);
            let hole_a = x.abs_diff(30) <= 1 && y.abs_diff(30) <= 1;
            let hole_b = x.abs_diff(70) <= 3 && y.abs_diff(70) <= 3;
            block && !hole_a && !hole_b
        });
        // Particles every 2 px over the block except around the second hole
        // (pixel row 70 is world y = 30).
        let particles: Vec<Vec3> = lattice(11.0, 89.0, 11.0, 89.0, 2.0)
            .into_iter()
            .filter(|p| (p.x - 70.0).abs() > 8.0 || (p.y - 30.0).abs() > 8.0)
            .collect();
        let a = measure_artifacts(&image, &particles, view(), 1.5);
        assert_eq!(a.pinholes, 1);
        assert!(a.hair < 0.05, "a block has no hair: {}", a.hair);
    }

    #[test]
    fn strands_on_a_body_are_hair_and_a_separate_droplet_is_not() {
        let mut plain = RgbaImage::new(100, 100);
        paint(&mut plain, |x, y| {
            (20..80).contains(&x) && (40..90).contains(&y)
        });
        let base = measure_artifacts(&plain, &[], view(), 3.0);
        let mut hairy = RgbaImage::new(100, 100);
        // Five 1 px strands, 15 px long, on top of the body, and a thin
        // droplet with a tail far from it.
        paint(&mut hairy, |x, y| {
            let body = (20..80).contains(&x) && (40..90).contains(&y);
            let strand = (25..75).step_by(10).any(|s| x == s) && (25..40).contains(&y);
            let droplet = (5..15).contains(&y) && x == 50;
            body || strand || droplet
        });
        let hair = measure_artifacts(&hairy, &[], view(), 3.0);
        assert!(
            hair.hair > base.hair + 0.2,
            "{} vs {}",
            hair.hair,
            base.hair
        );
        assert_eq!(hair.body_px, base.body_px + 5 * 15);
        // The droplet alone is not a body.
        let mut lone = RgbaImage::new(100, 100);
        paint(&mut lone, |x, y| (5..15).contains(&y) && x == 50);
        assert_eq!(measure_artifacts(&lone, &[], view(), 3.0).body_px, 0);
    }
}
