//! Binary images and the few morphological operations the artifact meters
//! need: connected components (4-connected, as scipy's default), erosion
//! and dilation by a structuring element with everything outside the image
//! taken as empty (discs through the distance transform), and centres of
//! mass.

use crate::spatial::distance::squared_distance_transform;

/// A boolean image, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    pub width: usize,
    pub height: usize,
    pub bits: Vec<bool>,
}

/// The integer radius of a disc of radius `r` pixels, as the meters round
/// it: `max(1, round(r))`, ties to even as Python rounds.
pub fn disc_radius(r: f64) -> isize {
    (r.round_ties_even() as isize).max(1)
}

/// The 4-neighbourhood cross with its centre.
pub const CROSS: [(isize, isize); 5] = [(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)];

pub use crate::spatial::components::Components;

impl Mask {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            bits: vec![false; width * height],
        }
    }

    #[inline]
    pub fn get(&self, x: usize, y: usize) -> bool {
        self.bits[y * self.width + x]
    }

    pub fn count(&self) -> usize {
        self.bits.iter().filter(|&&b| b).count()
    }

    pub fn not(&self) -> Mask {
        Mask {
            width: self.width,
            height: self.height,
            bits: self.bits.iter().map(|b| !b).collect(),
        }
    }

    /// Pixels set in `self` and not in `other`.
    pub fn and_not(&self, other: &Mask) -> Mask {
        Mask {
            width: self.width,
            height: self.height,
            bits: self
                .bits
                .iter()
                .zip(&other.bits)
                .map(|(&a, &b)| a && !b)
                .collect(),
        }
    }

    /// Pixels whose every offset of the element lies in the mask (outside
    /// the image counts as empty).
    pub fn erode(&self, element: &[(isize, isize)]) -> Mask {
        self.morph(element, true)
    }

    /// Pixels with any offset of the (symmetric) element in the mask.
    pub fn dilate(&self, element: &[(isize, isize)]) -> Mask {
        self.morph(element, false)
    }

    /// The squared distance in pixels from every pixel to the nearest set
    /// pixel (infinite in a mask with none).
    pub fn squared_distance(&self) -> Vec<f32> {
        let mut field: Vec<f32> = self
            .bits
            .iter()
            .map(|&b| if b { 0.0 } else { f32::INFINITY })
            .collect();
        squared_distance_transform(&mut field, [self.width, self.height, 1]);
        field
    }

    /// Dilation by [`disc_offsets`]`(r)`, from the distance transform (the
    /// same pixels as [`dilate`](Self::dilate) with that element, in time
    /// independent of the radius).
    pub fn dilate_disc(&self, r: f64) -> Mask {
        let r2 = disc_radius(r).pow(2) as f32;
        self.with_bits(self.squared_distance().iter().map(|&d| d <= r2).collect())
    }

    /// Erosion by [`disc_offsets`]`(r)`, outside the image counting as
    /// empty (as [`erode`](Self::erode)).
    pub fn erode_disc(&self, r: f64) -> Mask {
        let pad = disc_radius(r) as usize + 1;
        let outside = self.padded(pad).not();
        let kept = outside.dilate_disc(r).not();
        kept.cropped(pad, self.width, self.height)
    }

    /// Dilation then erosion by a disc on an unbounded empty plane: fills
    /// what the disc cannot enter.
    pub fn close_disc(&self, r: f64) -> Mask {
        let pad = 2 * disc_radius(r) as usize + 2;
        let closed = self.padded(pad).dilate_disc(r).erode_disc(r);
        closed.cropped(pad, self.width, self.height)
    }

    /// Erosion then dilation by a disc (outside the image empty).
    pub fn open_disc(&self, r: f64) -> Mask {
        self.erode_disc(r).dilate_disc(r)
    }

    /// The mask framed by `pad` empty pixels on every side.
    fn padded(&self, pad: usize) -> Mask {
        let (w, h) = (self.width + 2 * pad, self.height + 2 * pad);
        let mut out = Mask::new(w, h);
        for y in 0..self.height {
            out.bits[(y + pad) * w + pad..(y + pad) * w + pad + self.width]
                .copy_from_slice(&self.bits[y * self.width..(y + 1) * self.width]);
        }
        out
    }

    /// The `width` × `height` window at (`pad`, `pad`).
    fn cropped(&self, pad: usize, width: usize, height: usize) -> Mask {
        let mut out = Mask::new(width, height);
        for y in 0..height {
            let from = (y + pad) * self.width + pad;
            out.bits[y * width..(y + 1) * width].copy_from_slice(&self.bits[from..from + width]);
        }
        out
    }

    fn with_bits(&self, bits: Vec<bool>) -> Mask {
        Mask {
            width: self.width,
            height: self.height,
            bits,
        }
    }

    fn morph(&self, element: &[(isize, isize)], all: bool) -> Mask {
        let (w, h) = (self.width as isize, self.height as isize);
        let mut bits = vec![false; self.bits.len()];
        for y in 0..h {
            for x in 0..w {
                let test = |&(dx, dy): &(isize, isize)| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && u < w && v < h && self.bits[(v * w + u) as usize]
                };
                bits[(y * w + x) as usize] = if all {
                    element.iter().all(test)
                } else {
                    element.iter().any(test)
                };
            }
        }
        Mask {
            width: self.width,
            height: self.height,
            bits,
        }
    }

    /// 4-connected components, labelled in scan order.
    pub fn components(&self) -> Components {
        Components::of(&self.bits, [self.width, self.height, 1])
    }
}

/// Centre of mass (x, y) in pixel indices of every component of an image
/// `width` pixels wide.
pub fn centres(components: &Components, width: usize) -> Vec<(f64, f64)> {
    let mut sum = vec![(0.0f64, 0.0f64); components.sizes.len()];
    for (p, &l) in components.labels.iter().enumerate() {
        if l > 0 {
            let s = &mut sum[l as usize - 1];
            s.0 += (p % width) as f64;
            s.1 += (p / width) as f64;
        }
    }
    sum.iter()
        .zip(&components.sizes)
        .map(|(&(x, y), &n)| (x / n as f64, y / n as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Offsets of a disc of radius `r` pixels: the structuring element
    /// the disc morphology stands for.
    fn disc_offsets(r: f64) -> Vec<(isize, isize)> {
        let r = disc_radius(r);
        let mut out = Vec::new();
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r {
                    out.push((dx, dy));
                }
            }
        }
        out
    }

    fn from_rows(rows: &[&str]) -> Mask {
        let mut m = Mask::new(rows[0].len(), rows.len());
        for (y, row) in rows.iter().enumerate() {
            for (x, c) in row.chars().enumerate() {
                m.bits[y * m.width + x] = c == '#';
            }
        }
        m
    }

    #[test]
    fn components_are_four_connected() {
        let m = from_rows(&["#..#", ".#..", "....", "##.#"]);
        let c = m.components();
        // The diagonal pair is two components.
        assert_eq!(c.sizes, vec![1, 1, 1, 2, 1]);
        let border = c.touching_border([4, 4, 1]);
        assert!(!border[3], "the middle pixel does not touch the border");
        assert!(border[1] && border[4]);
    }

    #[test]
    fn opening_removes_thin_strands_and_keeps_blocks() {
        let mut rows = vec![String::from("...................."); 12];
        for row in rows.iter_mut().take(10).skip(2) {
            row.replace_range(2..10, "########");
        }
        // A strand one pixel thick sticking out of the block.
        rows[5].replace_range(10..18, "########");
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let m = from_rows(&refs);
        let element = disc_offsets(2.0);
        let opened = m.erode(&element).dilate(&element);
        let thin = m.and_not(&opened);
        // The strand goes (all but where it joins the block), the block
        // stays but for a few pixels at its corners.
        assert!((11..18).all(|x| thin.get(x, 5)), "the strand is removed");
        assert!((8..=20).contains(&thin.count()), "{}", thin.count());
        assert!(opened.get(5, 5) && opened.get(2, 5) && opened.get(9, 6));
    }

    #[test]
    fn disc_radius_rounds_like_python() {
        assert_eq!(disc_offsets(2.5).len(), disc_offsets(2.0).len());
        assert_eq!(disc_offsets(0.2).len(), 5);
    }

    #[test]
    fn disc_morphology_matches_the_element_loop() {
        let mut m = Mask::new(40, 30);
        for (i, b) in m.bits.iter_mut().enumerate() {
            let (x, y) = (i % 40, i / 40);
            *b = ((x * 7 + y * 13) % 11 < 6 && x > 3) || (10..20).contains(&x) && y < 25;
        }
        for r in [1.0, 2.4, 3.6] {
            let e = disc_offsets(r);
            assert_eq!(m.dilate_disc(r), m.dilate(&e), "dilate {r}");
            assert_eq!(m.erode_disc(r), m.erode(&e), "erode {r}");
            assert_eq!(m.open_disc(r), m.erode(&e).dilate(&e), "open {r}");
            let pad = 2 * disc_radius(r) as usize + 2;
            let closed = m.padded(pad).dilate(&e).erode(&e).cropped(pad, 40, 30);
            assert_eq!(m.close_disc(r), closed, "close {r}");
        }
    }
}
