//! Roughness of a 3D water surface (reference `../shared/tools/look3d.py`):
//! rendered with a flat Lambert look — no pattern, no toon bands, no
//! highlight, no outlines — a smooth surface shades smoothly, while one that
//! shows a bump per particle or a ridge per lattice row shades in speckles.
//! The measure is the mean |Laplacian| of the luminance (0–255, lightly
//! blurred, σ = 0.7 px) over the water pixels at least 3 px inside the
//! silhouette.

use super::mask::{CROSS, Mask};
use crate::params::{ParamValue, Rgba};
use crate::util::RgbaImage;

/// The overrides of the flat Lambert look (the same as `look3d.sh`).
pub fn lambert_look_overrides() -> Vec<(&'static str, ParamValue)> {
    vec![
        ("background", ParamValue::Color(Rgba::rgb(0xff, 0xff, 0xff))),
        ("water_fill", ParamValue::Color(Rgba::rgb(0x30, 0x70, 0xc0))),
        ("surface_pattern", ParamValue::Bool(false)),
        ("toon_bands", ParamValue::Int(0)),
        ("specular", ParamValue::Float(0.0)),
        ("ambient", ParamValue::Float(0.15)),
        ("silhouettes", ParamValue::Bool(false)),
        ("contour_width", ParamValue::Float(0.0)),
    ]
}

/// The mean |Laplacian| of shading over the water of a Lambert-look image;
/// `None` when no water pixel lies 3 px inside the silhouette.
pub fn shading_roughness(image: &RgbaImage) -> Option<f64> {
    let (w, h) = (image.width as usize, image.height as usize);
    let mut water = Mask::new(w, h);
    let mut lum = vec![0.0f64; w * h];
    for (k, px) in image.pixels.chunks_exact(4).enumerate() {
        let (r, g, b) = (px[0] as f64, px[1] as f64, px[2] as f64);
        lum[k] = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        water.bits[k] = (255.0 - r) + (255.0 - g) + (255.0 - b) > 30.0;
    }
    let inner = water.erode(&CROSS).erode(&CROSS).erode(&CROSS);
    let smooth = gaussian(&lum, w, h, 0.7);
    let (mut sum, mut n) = (0.0, 0usize);
    for y in 0..h {
        for x in 0..w {
            if !inner.get(x, y) {
                continue;
            }
            let at = |u: isize, v: isize| smooth[reflect(v, h) * w + reflect(u, w)];
            let (xi, yi) = (x as isize, y as isize);
            let lap = at(xi - 1, yi) + at(xi + 1, yi) + at(xi, yi - 1) + at(xi, yi + 1)
                - 4.0 * at(xi, yi);
            sum += lap.abs();
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// Index `i` reflected into `0..n` about the edges (d c b a | a b c d).
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    let period = 2 * n;
    let mut i = i.rem_euclid(period);
    if i >= n {
        i = period - 1 - i;
    }
    i as usize
}

/// A separable Gaussian blur truncated at 4σ, edges reflected.
fn gaussian(values: &[f64], w: usize, h: usize, sigma: f64) -> Vec<f64> {
    let radius = (4.0 * sigma + 0.5) as isize;
    let mut kernel: Vec<f64> = (-radius..=radius)
        .map(|k| (-0.5 * (k * k) as f64 / (sigma * sigma)).exp())
        .collect();
    let total: f64 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= total);
    let mut rows = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            rows[y * w + x] = (-radius..=radius)
                .zip(&kernel)
                .map(|(k, wt)| wt * values[y * w + reflect(x as isize + k, w)])
                .sum();
        }
    }
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            out[y * w + x] = (-radius..=radius)
                .zip(&kernel)
                .map(|(k, wt)| wt * rows[reflect(y as isize + k, h) * w + x])
                .sum();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(shade: impl Fn(usize, usize) -> u8) -> RgbaImage {
        let mut im = RgbaImage::new(200, 160);
        for y in 0..160 {
            for x in 0..200 {
                let i = (y * 200 + x) * 4;
                let v = if (8..192).contains(&x) && (8..152).contains(&y) {
                    shade(x, y)
                } else {
                    255
                };
                im.pixels[i..i + 4].copy_from_slice(&[v / 3, v / 2, v, 255]);
            }
        }
        im
    }

    #[test]
    fn speckled_shading_is_rougher_than_a_gradient() {
        let smooth = shading_roughness(&image(|x, _| 60 + x as u8 / 2)).unwrap();
        let bumpy =
            shading_roughness(&image(|x, y| 100 + 40 * ((x / 2 + y / 2) % 2) as u8)).unwrap();
        // Near the silhouette the blur mixes in the background, so even a
        // ramp is not 0; speckles are far rougher.
        assert!(bumpy > 3.0 * smooth, "{bumpy} vs {smooth}");
        let mut white = RgbaImage::new(8, 8);
        white.pixels.fill(255);
        assert_eq!(shading_roughness(&white), None, "no water, no measure");
    }

    #[test]
    fn reflection_mirrors_the_edge_pixel() {
        assert_eq!(reflect(-1, 5), 0);
        assert_eq!(reflect(-2, 5), 1);
        assert_eq!(reflect(5, 5), 4);
        assert_eq!(reflect(6, 5), 3);
    }
}
