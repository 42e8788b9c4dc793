//! Linear light to 8-bit sRGB (IEC 61966-2-1), the last step of every
//! renderer: the CPU renderers, the layer passes and, through the table of
//! thresholds, the GPU shaders, which all give the same byte for the same
//! value.
//!
//! The encoding is defined once, with `powf` ([`srgb8_of`]); from it the
//! least linear value of each level is found by bisection (the thresholds,
//! which the shaders look up rather than calling a `pow` whose last bits
//! differ per driver), and the renderers encode through the thresholds
//! too: a table of the level at 4096 evenly spaced values gives the level
//! at or below, and at most two comparisons with the thresholds finish it —
//! the same byte as `powf` for every f32, at a fraction of its cost (three
//! `powf` a pixel were 4% of a 2D frame's CPU time).

use std::sync::OnceLock;

/// The encoding by its definition (`powf`): what every faster path equals.
pub fn srgb8_of(linear: f32) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Evenly spaced values of [0, 1] in the table of levels (a power of two:
/// `c · BUCKETS` is exact, so the bucket's value is never above `c`).
const BUCKETS: usize = 4096;

struct Tables {
    /// `thresholds[n]` = the least f32 that [`srgb8_of`] maps to n or more
    /// (n = 1..=255; `thresholds[0]` = 0).
    thresholds: [f32; 256],
    /// `levels[k]` = the level of k / BUCKETS (k = 0..=BUCKETS).
    levels: Vec<u8>,
}

fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut thresholds = [0.0f32; 256];
        // Bisection over the bit patterns of [0, 1], which order the
        // non-negative floats.
        for (n, slot) in thresholds.iter_mut().enumerate().skip(1) {
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if srgb8_of(f32::from_bits(mid)) as usize >= n {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *slot = f32::from_bits(lo);
        }
        let levels = (0..=BUCKETS)
            .map(|k| srgb8_of(k as f32 / BUCKETS as f32))
            .collect();
        Tables { thresholds, levels }
    })
}

/// The least linear value of each 8-bit level (the shaders' table).
pub fn srgb_thresholds() -> &'static [f32; 256] {
    &tables().thresholds
}

/// Linear light to an 8-bit sRGB value: [`srgb8_of`] for every f32.
#[inline]
pub fn to_srgb8(linear: f32) -> u8 {
    // (Not above 0 — negative, zero or NaN — is level 0, as clamping gives.)
    if linear.is_nan() || linear <= 0.0 {
        return 0;
    }
    let c = linear.min(1.0);
    let Tables { thresholds, levels } = tables();
    let mut n = levels[(c * BUCKETS as f32) as usize] as usize;
    while n < 255 && c >= thresholds[n + 1] {
        n += 1;
    }
    n as u8
}

/// Premultiplied linear RGBA to 8-bit sRGB with straight alpha, as the
/// CPU renderers and the layer passes write their pixels (all zero where
/// nothing covers the pixel).
#[inline]
pub fn encode_premultiplied(linear: [f32; 4]) -> [u8; 4] {
    let a = linear[3];
    if a > 0.0 {
        [
            to_srgb8(linear[0] / a),
            to_srgb8(linear[1] / a),
            to_srgb8(linear[2] / a),
            (a.clamp(0.0, 1.0) * 255.0 + 0.5) as u8,
        ]
    } else {
        [0; 4]
    }
}

/// The shader's `to_srgb8`, its CPU twin: the largest level whose
/// threshold `linear` reaches, by bisection over the thresholds.
pub fn to_srgb8_by_thresholds(linear: f32) -> u8 {
    let thresholds = srgb_thresholds();
    let mut n = 0usize;
    let mut step = 128;
    while step > 0 {
        let next = n + step;
        if next <= 255 && linear >= thresholds[next] {
            n = next;
        }
        step >>= 1;
    }
    n as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_encoding_gives_the_byte_of_the_definition() {
        let mut values: Vec<f32> = vec![-1.0, -0.0, 0.0, 1e-45, 1.0, 2.0, f32::NAN, f32::INFINITY];
        values.push(f32::NEG_INFINITY);
        // Every 197th float in [0, 1], and both sides of every threshold
        // and of every bucket of the table.
        values.extend((0..=1.0f32.to_bits()).step_by(197).map(f32::from_bits));
        for &t in &srgb_thresholds()[1..] {
            values.push(t);
            values.push(f32::from_bits(t.to_bits() - 1));
        }
        for k in 1..=BUCKETS {
            let v = k as f32 / BUCKETS as f32;
            values.push(v);
            values.push(f32::from_bits(v.to_bits() - 1));
        }
        for x in values {
            let exact = srgb8_of(x);
            assert_eq!(to_srgb8(x), exact, "at {x:e}");
            assert_eq!(to_srgb8_by_thresholds(x), exact, "at {x:e}");
        }
    }

    #[test]
    fn levels_rise_from_black_to_white() {
        assert_eq!(to_srgb8(0.0), 0);
        assert_eq!(to_srgb8(1.0), 255);
        // Mid grey in linear light is about 188 in sRGB.
        assert_eq!(to_srgb8(0.5), 188);
        assert!(srgb_thresholds().windows(2).all(|w| w[0] < w[1]));
    }
}
