//! Image comparison for render tests: a per-channel tolerance plus the
//! share of pixels allowed beyond it, and expected | diff | actual strips
//! written for a person to look at when a comparison fails.

use std::path::PathBuf;

use kanagawa::render::RgbaImage;

/// How two images differ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference {
    /// Largest difference of any channel of any pixel.
    pub max_channel: u8,
    /// Pixels with any channel different at all.
    pub any: usize,
    /// Pixels with a channel differing by more than the tolerance.
    pub beyond: usize,
    pub pixels: usize,
}

impl Difference {
    pub fn share_beyond(&self) -> f64 {
        self.beyond as f64 / self.pixels.max(1) as f64
    }
    pub fn share_any(&self) -> f64 {
        self.any as f64 / self.pixels.max(1) as f64
    }
}

/// Measures how `actual` differs from `expected` (which must be the same size).
pub fn difference(expected: &RgbaImage, actual: &RgbaImage, tolerance: u8) -> Difference {
    assert_eq!(
        (expected.width, expected.height),
        (actual.width, actual.height),
        "image sizes differ"
    );
    let mut d = Difference {
        max_channel: 0,
        any: 0,
        beyond: 0,
        pixels: (expected.width * expected.height) as usize,
    };
    for (a, b) in expected
        .pixels
        .chunks_exact(4)
        .zip(actual.pixels.chunks_exact(4))
    {
        let most = a
            .iter()
            .zip(b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        d.max_channel = d.max_channel.max(most);
        d.any += (most > 0) as usize;
        d.beyond += (most > tolerance) as usize;
    }
    d
}

/// Per-channel tolerance and the share of pixels allowed beyond it.
pub fn compare(
    expected: &RgbaImage,
    actual: &RgbaImage,
    tolerance: u8,
    max_share: f64,
) -> Result<Difference, String> {
    if (expected.width, expected.height) != (actual.width, actual.height) {
        return Err(format!(
            "size {}×{} vs {}×{}",
            actual.width, actual.height, expected.width, expected.height
        ));
    }
    let d = difference(expected, actual, tolerance);
    if d.share_beyond() > max_share {
        Err(format!(
            "{} pixels ({:.2}%) differ by more than {tolerance} (at most {})",
            d.beyond,
            100.0 * d.share_beyond(),
            d.max_channel
        ))
    } else {
        Ok(d)
    }
}

/// Writes expected | difference (×8) | actual side by side into
/// `<temp>/<folder>/<name>_expected_diff_actual.png` and returns the path.
pub fn write_strip(expected: &RgbaImage, actual: &RgbaImage, folder: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(folder);
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (expected.width, expected.height);
    let mut strip = RgbaImage::new(3 * w, h);
    for y in 0..h {
        for x in 0..w {
            let (e, a) = (expected.pixel(x, y), actual.pixel(x, y));
            let d: Vec<u8> = e
                .iter()
                .zip(a.iter())
                .map(|(p, q)| p.abs_diff(*q).saturating_mul(8))
                .collect();
            for (k, px) in [e, [d[0], d[1], d[2], 255], a].into_iter().enumerate() {
                let i = ((y * 3 * w + k as u32 * w + x) * 4) as usize;
                strip.pixels[i..i + 4].copy_from_slice(&px);
            }
        }
    }
    let out = dir.join(format!("{name}_expected_diff_actual.png"));
    strip.save_png(&out).unwrap();
    out
}
