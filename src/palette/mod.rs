//! A palette from a reference picture (the paper's §6.6: the artist matched
//! a reference artwork by hand): the look's colours taken from an image.
//!
//! The picture's pixels (a sample of at most [`MAX_SAMPLES`]) are grouped
//! by k-means in CIELAB, a perceptual colour space (distances there are
//! colour differences ΔE*ab), into at most [`CLUSTERS`] colours; colours
//! closer than [`MERGE_DELTA_E`] are one, and colours of under 0.5% of the
//! picture are dropped. The look's colours are then chosen by their roles,
//! from lightness L*, chroma C* and hue h:
//! - **water fill**: the most chromatic colour of a cool hue (cyan to
//!   violet, 150°–320°) covering at least 2% of the picture, else the most
//!   chromatic one;
//! - **water line**: the darkest colour, at least 15 L* darker than the
//!   fill (else the fill darkened to 40% of its L*); it also outlines
//!   bubbles and foam;
//! - **background**: the colour covering most of the picture of those left
//!   that differs from the fill by at least 15 ΔE (else the fill mixed 85%
//!   towards white);
//! - **foam** (also the crest, bubble and streak colour): the lightest
//!   colour left if L* ≥ 70, else a near-white of the water's hue;
//! - **wall bands** a and b: the colours left of a hue within 45° of the
//!   fill's, darker (the nearest in L*) and lighter (the most common), else
//!   the fill 15 L* darker and the fill mixed 70% towards the foam.
//!
//! Colours the picture does not hold are made from those it does, so every
//! picture gives a whole palette.

use std::path::{Path, PathBuf};

use crate::params::Rgba;

/// The most pixels the clustering reads (a regular sample of larger pictures).
pub const MAX_SAMPLES: usize = 40_000;
/// The most colours k-means finds.
pub const CLUSTERS: usize = 8;
/// Colours closer than this (ΔE*ab) are one.
pub const MERGE_DELTA_E: f32 = 4.0;
/// Colours covering less than this share of the picture are dropped.
const MIN_SHARE: f32 = 0.005;
/// The wall bands' hues lie within this of the water fill's (degrees).
pub const WALL_HUE: f32 = 45.0;
/// The background differs from the water fill by at least this (ΔE*ab).
pub const BACKGROUND_CONTRAST: f32 = 15.0;

/// A colour in CIELAB (D65).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lab {
    pub l: f32,
    pub a: f32,
    pub b: f32,
}

impl Lab {
    pub fn chroma(&self) -> f32 {
        self.a.hypot(self.b)
    }
    /// Hue angle in degrees, 0–360.
    pub fn hue(&self) -> f32 {
        self.b.atan2(self.a).to_degrees().rem_euclid(360.0)
    }
    fn mix(self, other: Lab, t: f32) -> Lab {
        Lab {
            l: self.l + (other.l - self.l) * t,
            a: self.a + (other.a - self.a) * t,
            b: self.b + (other.b - self.b) * t,
        }
    }
    fn with_lightness(self, l: f32) -> Lab {
        Lab {
            l: l.clamp(0.0, 100.0),
            ..self
        }
    }
}

const WHITE: [f32; 3] = [0.95047, 1.0, 1.08883];

fn linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn encoded(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let v = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (v * 255.0).round().clamp(0.0, 255.0) as u8
}

/// An sRGB colour in CIELAB.
pub fn lab(rgb: [u8; 3]) -> Lab {
    let [r, g, b] = rgb.map(linear);
    let x = 0.412_456_4 * r + 0.357_576_1 * g + 0.180_437_5 * b;
    let y = 0.212_672_9 * r + 0.715_152_2 * g + 0.072_175 * b;
    let z = 0.019_333_9 * r + 0.119_192 * g + 0.950_304_1 * b;
    let f = |t: f32| {
        let d = 6.0 / 29.0;
        if t > d * d * d {
            t.cbrt()
        } else {
            t / (3.0 * d * d) + 4.0 / 29.0
        }
    };
    let (fx, fy, fz) = (f(x / WHITE[0]), f(y / WHITE[1]), f(z / WHITE[2]));
    Lab {
        l: 116.0 * fy - 16.0,
        a: 500.0 * (fx - fy),
        b: 200.0 * (fy - fz),
    }
}

/// A CIELAB colour in sRGB (out-of-gamut colours clipped).
pub fn srgb(c: Lab) -> [u8; 3] {
    let fy = (c.l + 16.0) / 116.0;
    let (fx, fz) = (fy + c.a / 500.0, fy - c.b / 200.0);
    let f_inv = |t: f32| {
        let d = 6.0 / 29.0;
        if t > d {
            t * t * t
        } else {
            3.0 * d * d * (t - 4.0 / 29.0)
        }
    };
    let (x, y, z) = (
        WHITE[0] * f_inv(fx),
        WHITE[1] * f_inv(fy),
        WHITE[2] * f_inv(fz),
    );
    let r = 3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z;
    let g = -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z;
    let b = 0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z;
    [encoded(r), encoded(g), encoded(b)]
}

/// The colour difference ΔE*ab (CIE 1976) of two colours.
pub fn delta_e(a: Lab, b: Lab) -> f32 {
    ((a.l - b.l).powi(2) + (a.a - b.a).powi(2) + (a.b - b.b).powi(2)).sqrt()
}

/// A colour of the picture and the share of its pixels nearest to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cluster {
    pub lab: Lab,
    pub share: f32,
}

/// The picture's colours by k-means in CIELAB (k-means++ seeding from a
/// fixed seed, so a picture always gives the same colours), merged and
/// thinned as the module says, most common first.
pub fn clusters(pixels: &[[u8; 3]]) -> Vec<Cluster> {
    if pixels.is_empty() {
        return Vec::new();
    }
    let step = pixels.len().div_ceil(MAX_SAMPLES).max(1);
    let points: Vec<Lab> = pixels.iter().step_by(step).map(|&p| lab(p)).collect();
    let d2 = |a: Lab, b: Lab| (a.l - b.l).powi(2) + (a.a - b.a).powi(2) + (a.b - b.b).powi(2);
    // k-means++: each next centre drawn with probability ∝ its squared
    // distance to the nearest centre so far (a fixed xorshift sequence).
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut centres = vec![points[0]];
    let mut nearest: Vec<f32> = points.iter().map(|&p| d2(p, points[0])).collect();
    while centres.len() < CLUSTERS {
        let total: f64 = nearest.iter().map(|&d| d as f64).sum();
        if total <= 0.0 {
            break;
        }
        let mut pick = uniform() * total;
        let mut chosen = points.len() - 1;
        for (i, &d) in nearest.iter().enumerate() {
            pick -= d as f64;
            if pick <= 0.0 && d > 0.0 {
                chosen = i;
                break;
            }
        }
        let c = points[chosen];
        centres.push(c);
        for (n, &p) in nearest.iter_mut().zip(&points) {
            *n = n.min(d2(p, c));
        }
    }
    let mut counts = vec![0usize; centres.len()];
    for _ in 0..40 {
        let mut sums = vec![[0.0f64; 3]; centres.len()];
        counts.iter_mut().for_each(|c| *c = 0);
        for &p in &points {
            let k = (0..centres.len())
                .min_by(|&a, &b| d2(p, centres[a]).total_cmp(&d2(p, centres[b])))
                .expect("a centre");
            sums[k][0] += p.l as f64;
            sums[k][1] += p.a as f64;
            sums[k][2] += p.b as f64;
            counts[k] += 1;
        }
        let mut moved = 0.0f32;
        for (k, c) in centres.iter_mut().enumerate() {
            if counts[k] == 0 {
                continue;
            }
            let n = counts[k] as f64;
            let next = Lab {
                l: (sums[k][0] / n) as f32,
                a: (sums[k][1] / n) as f32,
                b: (sums[k][2] / n) as f32,
            };
            moved = moved.max(delta_e(*c, next));
            *c = next;
        }
        if moved < 0.01 {
            break;
        }
    }
    let total = points.len() as f32;
    let mut out: Vec<Cluster> = centres
        .iter()
        .zip(&counts)
        .filter(|(_, n)| **n > 0)
        .map(|(&lab, &n)| Cluster {
            lab,
            share: n as f32 / total,
        })
        .collect();
    // Merge colours closer than MERGE_DELTA_E (weighted means), most common first.
    out.sort_by(|a, b| b.share.total_cmp(&a.share));
    let mut merged: Vec<Cluster> = Vec::new();
    for c in out {
        match merged
            .iter_mut()
            .find(|m| delta_e(m.lab, c.lab) < MERGE_DELTA_E)
        {
            Some(m) => {
                let w = c.share / (m.share + c.share);
                m.lab = m.lab.mix(c.lab, w);
                m.share += c.share;
            }
            None => merged.push(c),
        }
    }
    merged.retain(|c| c.share >= MIN_SHARE);
    merged.sort_by(|a, b| b.share.total_cmp(&a.share));
    merged
}

/// The look's colours by role (see the module).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palette {
    pub background: Lab,
    pub water_fill: Lab,
    pub water_line: Lab,
    pub foam: Lab,
    pub wall_a: Lab,
    pub wall_b: Lab,
}

fn hue_distance(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

fn is_cool(c: &Cluster) -> bool {
    (150.0..=320.0).contains(&c.lab.hue()) && c.lab.chroma() >= 10.0
}

impl Palette {
    /// The palette of these colours (most common first, as [`clusters`]
    /// gives them); `None` for none.
    pub fn from_clusters(clusters: &[Cluster]) -> Option<Palette> {
        let chroma = |i: usize| clusters[i].lab.chroma();
        let most_chromatic = |list: Vec<usize>| {
            list.into_iter()
                .max_by(|&a, &b| chroma(a).total_cmp(&chroma(b)))
        };
        let all: Vec<usize> = (0..clusters.len()).collect();
        let cool: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&i| is_cool(&clusters[i]) && clusters[i].share >= 0.02)
            .collect();
        let water = most_chromatic(cool).or_else(|| most_chromatic(all))?;
        let fill = clusters[water].lab;
        let mut taken = vec![water];
        let left = |taken: &[usize]| {
            (0..clusters.len())
                .filter(|i| !taken.contains(i))
                .collect::<Vec<_>>()
        };
        let darkest = left(&taken)
            .into_iter()
            .min_by(|&a, &b| clusters[a].lab.l.total_cmp(&clusters[b].lab.l))
            .filter(|&i| clusters[i].lab.l <= fill.l - 15.0);
        let water_line = match darkest {
            Some(i) => {
                taken.push(i);
                clusters[i].lab
            }
            None => fill.with_lightness(0.4 * fill.l),
        };
        // The background must stand apart from the water.
        let background = match left(&taken)
            .into_iter()
            .find(|&i| delta_e(clusters[i].lab, fill) >= BACKGROUND_CONTRAST)
        {
            Some(i) => {
                taken.push(i);
                clusters[i].lab
            }
            None => fill.mix(
                Lab {
                    l: 96.0,
                    a: 0.0,
                    b: 0.0,
                },
                0.85,
            ),
        };
        let lightest = left(&taken)
            .into_iter()
            .max_by(|&a, &b| clusters[a].lab.l.total_cmp(&clusters[b].lab.l))
            .filter(|&i| clusters[i].lab.l >= 70.0);
        let foam = match lightest {
            Some(i) => {
                taken.push(i);
                clusters[i].lab
            }
            None => Lab {
                l: 96.0,
                a: 0.15 * fill.a,
                b: 0.15 * fill.b,
            },
        };
        let near_hue: Vec<usize> = left(&taken)
            .into_iter()
            .filter(|&i| hue_distance(clusters[i].lab.hue(), fill.hue()) <= WALL_HUE)
            .collect();
        let wall_a = near_hue
            .iter()
            .copied()
            .filter(|&i| clusters[i].lab.l < fill.l)
            .min_by(|&a, &b| (fill.l - clusters[a].lab.l).total_cmp(&(fill.l - clusters[b].lab.l)))
            .map_or(fill.with_lightness(fill.l - 15.0), |i| clusters[i].lab);
        let wall_b = near_hue
            .iter()
            .copied()
            .filter(|&i| clusters[i].lab.l > fill.l)
            .max_by(|&a, &b| clusters[a].share.total_cmp(&clusters[b].share))
            .map_or(fill.mix(foam, 0.7), |i| clusters[i].lab);
        Some(Palette {
            background,
            water_fill: fill,
            water_line,
            foam,
            wall_a,
            wall_b,
        })
    }

    /// The look parameters this palette sets, as (key, colour).
    pub fn assignments(&self) -> Vec<(&'static str, Rgba)> {
        let c = |l: Lab| {
            let [r, g, b] = srgb(l);
            Rgba::rgb(r, g, b)
        };
        vec![
            ("background", c(self.background)),
            ("water_fill", c(self.water_fill)),
            ("water_line", c(self.water_line)),
            ("bubble_fill", c(self.foam)),
            ("bubble_line", c(self.water_line)),
            ("foam_fill", c(self.foam)),
            ("foam_line", c(self.water_line)),
            ("streak_color", c(self.foam)),
            ("crest_color", c(self.foam)),
            ("wall_color_a", c(self.wall_a)),
            ("wall_color_b", c(self.wall_b)),
        ]
    }
}

/// Why a picture gave no palette.
#[derive(Debug, thiserror::Error)]
pub enum PaletteError {
    #[error("{path}: {error}")]
    Image {
        path: PathBuf,
        error: image::ImageError,
    },
    #[error("{path}: the picture has no pixels")]
    Empty { path: PathBuf },
}

/// The palette of an RGB(A) picture's pixels (transparent ones skipped).
pub fn palette_of(image: &image::RgbaImage) -> Option<Palette> {
    let pixels: Vec<[u8; 3]> = image
        .pixels()
        .filter(|p| p.0[3] >= 128)
        .map(|p| [p.0[0], p.0[1], p.0[2]])
        .collect();
    Palette::from_clusters(&clusters(&pixels))
}

/// The palette of the picture in `path` (PNG or JPEG).
pub fn palette_from_file(path: &Path) -> Result<Palette, PaletteError> {
    let image = image::ImageReader::open(path)
        .map_err(|e| PaletteError::Image {
            path: path.to_path_buf(),
            error: image::ImageError::IoError(e),
        })?
        .with_guessed_format()
        .map_err(|e| PaletteError::Image {
            path: path.to_path_buf(),
            error: image::ImageError::IoError(e),
        })?
        .decode()
        .map_err(|error| PaletteError::Image {
            path: path.to_path_buf(),
            error,
        })?
        .to_rgba8();
    palette_of(&image).ok_or_else(|| PaletteError::Empty {
        path: path.to_path_buf(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lab_round_trips_and_knows_white_and_black() {
        let w = lab([255, 255, 255]);
        assert!((w.l - 100.0).abs() < 0.01 && w.chroma() < 0.01, "{w:?}");
        let k = lab([0, 0, 0]);
        assert!(k.l.abs() < 0.01, "{k:?}");
        for rgb in [[43, 92, 158], [244, 236, 216], [16, 36, 74], [200, 30, 10]] {
            assert_eq!(srgb(lab(rgb)), rgb);
        }
        // A known value: sRGB red is L* 53.24, a* 80.09, b* 67.20.
        let r = lab([255, 0, 0]);
        assert!(
            (r.l - 53.24).abs() < 0.05 && (r.a - 80.09).abs() < 0.1 && (r.b - 67.2).abs() < 0.1
        );
    }

    #[test]
    fn a_few_flat_colours_are_found_exactly() {
        let colours = [[244, 236, 216], [43, 92, 158], [16, 36, 74]];
        let pixels: Vec<[u8; 3]> = (0..1000).map(|i| colours[i % 3]).collect();
        let c = clusters(&pixels);
        assert_eq!(c.len(), 3, "{c:?}");
        for rgb in colours {
            assert!(
                c.iter().any(|k| delta_e(k.lab, lab(rgb)) < 0.01),
                "{rgb:?} in {c:?}"
            );
        }
    }
}
