//! The 2D layers as separate passes for a compositor: each layer alone,
//! straight alpha on transparent, in the colours and coverages the CPU 2D
//! renderer composites ([`super::CpuRenderer`]): the water fill, the water
//! line, the bubbles (fill and line), the foam (fill and line) and the
//! streak. Laid "over" each other in linear light on the background, in
//! the renderer's order (the streak first or last, as `streak_placement`
//! says), they give its image (within the 8-bit rounding of the passes).

use rayon::prelude::*;

use super::cpu2d::{View2D, layer_coverages, over};
use super::srgb::encode_premultiplied;
use crate::fields::FrameField;
use crate::params::{Params, StreakPlacement};
use crate::util::RgbaImage;

/// The passes, in the order [`render_2d_passes`] returns them.
pub const LAYER_PASSES: [&str; 5] = ["water", "water_line", "bubbles", "foam", "streak"];

/// The frame's layers as the passes of [`LAYER_PASSES`], each `width` ×
/// `height` in `view`.
pub fn render_2d_passes(
    field: &FrameField,
    params: &Params,
    width: u32,
    height: u32,
    view: View2D,
) -> Vec<RgbaImage> {
    let c = |c: crate::params::Rgba| c.to_linear();
    let half_width = 0.5 * params.contour_width;
    let pixel = view.pixel_size(width, height);
    let mut passes: Vec<RgbaImage> = LAYER_PASSES
        .iter()
        .map(|_| RgbaImage::new(width, height))
        .collect();
    let row_bytes = width as usize * 4;
    // Row by row: every pass's row y at once.
    let rows: Vec<Vec<u8>> = (0..height as usize)
        .into_par_iter()
        .map(|y| {
            let mut row = vec![0u8; row_bytes * LAYER_PASSES.len()];
            for x in 0..width {
                let q = view.world(x, y as u32, width, height);
                if !field.reaches(q) {
                    continue;
                }
                let l = field.evaluate(q);
                let mut px = [[0.0f32; 4]; 5];
                let [(wf, wl), (bf, bl), (ff, fl)] =
                    layer_coverages(field, q, &l, pixel, half_width);
                over(&mut px[0], c(params.water_fill), wf);
                over(&mut px[1], c(params.water_line), wl);
                over(&mut px[2], c(params.bubble_fill), bf);
                over(&mut px[2], c(params.bubble_line), bl);
                over(&mut px[3], c(params.foam_fill), ff);
                over(&mut px[3], c(params.foam_line), fl);
                let streak = (params.streak_strength * l.streak).clamp(0.0, params.streak_opacity);
                over(&mut px[4], c(params.streak_color), streak);
                for (k, p) in px.into_iter().enumerate() {
                    let at = k * row_bytes + x as usize * 4;
                    row[at..at + 4].copy_from_slice(&encode_premultiplied(p));
                }
            }
            row
        })
        .collect();
    for (y, row) in rows.iter().enumerate() {
        for (k, pass) in passes.iter_mut().enumerate() {
            pass.pixels[y * row_bytes..(y + 1) * row_bytes]
                .copy_from_slice(&row[k * row_bytes..(k + 1) * row_bytes]);
        }
    }
    passes
}

/// The order the passes are laid over the background to give the
/// composite (indices into [`LAYER_PASSES`]).
pub fn composite_order(params: &Params) -> [usize; 5] {
    match params.streak_placement {
        StreakPlacement::Over => [0, 1, 2, 3, 4],
        StreakPlacement::Under => [4, 0, 1, 2, 3],
    }
}
