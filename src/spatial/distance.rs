//! The exact Euclidean distance transform of a regular grid (Felzenszwalb
//! & Huttenlocher 2012): per node, the squared distance in node units to
//! the nearest node of a set, in linear time, one axis after the other,
//! each axis's lines in parallel. The body closing
//! ([`crate::fields::closing`]) and the artifact meter's morphology
//! ([`crate::measure`]) are built on it.

use rayon::prelude::*;

/// Replaces `field` — 0 on the set, infinite elsewhere (or any sampled
/// function f, giving min over y of |x − y|² + f(y)) — of a grid of `dims`
/// nodes (x fastest) by the squared distance to the set in node units.
pub fn squared_distance_transform(field: &mut [f32], dims: [usize; 3]) {
    let [nx, ny, nz] = dims;
    assert_eq!(field.len(), nx * ny * nz);
    // Along x: contiguous rows.
    field
        .par_chunks_mut(nx)
        .for_each_init(|| Scratch::new(nx), |s, row| s.transform(row));
    let plane = nx * ny;
    // Along y: the lines (z, x) of stride nx.
    if ny > 1 {
        along_strided(field, ny, nx, |line| (line / nx) * plane + line % nx);
    }
    // Along z: the lines (y, x) of stride nx·ny.
    if nz > 1 {
        along_strided(field, nz, plane, |line| line);
    }
}

/// The squared distance in node units from each node of a grid of `dims`
/// nodes (x fastest) to the nearest node where `field` is 0, bounded at
/// `bound` nodes (at most 15): min(d², bound²), written over `field`.
/// Exact, and much cheaper than [`squared_distance_transform`] when the
/// bound is a few nodes: a sweep per row, then per node the minimum over
/// the 2·bound + 1 rows (and planes) around it, along whole rows of bytes
/// at a time.
pub fn bounded_squared_distance_transform(field: &mut [u8], dims: [usize; 3], bound: usize) {
    let [nx, ny, nz] = dims;
    assert_eq!(field.len(), nx * ny * nz);
    assert!(bound <= 15, "a bound of {bound} nodes does not fit a byte");
    let most = (bound * bound) as u8;
    // Along x: the distance to the nearest zero of the row, both ways, as
    // byte counters that stop at the bound.
    let cap = bound as u8;
    field.par_chunks_mut(nx).for_each(|row| {
        // (Rows of the outside alone, or with none of it, at once.)
        if !row.contains(&0) {
            row.fill(most);
            return;
        }
        if row.iter().all(|&v| v == 0) {
            return;
        }
        // Forward: to the last zero at or before the node.
        let mut d = cap;
        for v in row.iter_mut() {
            d = if *v == 0 { 0 } else { (d + 1).min(cap) };
            *v = d;
        }
        // Backward: to the next zero at or after it (a node is a zero
        // exactly where its forward count is 0), and the nearer of both.
        let mut d = cap;
        for v in row.iter_mut().rev() {
            d = if *v == 0 { 0 } else { (d + 1).min(cap) };
            let near = (*v).min(d);
            *v = if near >= cap { most } else { near * near };
        }
    });
    // Along y, then z: the minimum over the lines within the bound.
    let plane = nx * ny;
    for (len, stride) in [(ny, nx), (nz, plane)] {
        if len == 1 {
            continue;
        }
        let source = field.to_vec();
        field.par_chunks_mut(nx).enumerate().for_each(|(row, out)| {
            let at = (row * nx / stride) % len;
            let lo = at.saturating_sub(bound);
            let hi = (at + bound + 1).min(len);
            for k in lo..hi {
                let step = k.abs_diff(at).pow(2);
                if step >= bound * bound {
                    continue;
                }
                let step = step as u8;
                let from = row * nx + k * stride - at * stride;
                for (v, &s) in out.iter_mut().zip(&source[from..from + nx]) {
                    *v = (*v).min(s.saturating_add(step));
                }
            }
        });
    }
}

/// Transforms every line of `len` nodes of stride `stride` that starts at
/// `start(line)`: gathered into contiguous lines in parallel, transformed,
/// and written back in parallel by rows of the field.
fn along_strided(
    field: &mut [f32],
    len: usize,
    stride: usize,
    start: impl Fn(usize) -> usize + Sync,
) {
    let mut lines = vec![0.0f32; field.len()];
    {
        let field = &*field;
        lines.par_chunks_mut(len).enumerate().for_each_init(
            || Scratch::new(len),
            |s, (line, out)| {
                let base = start(line);
                for (i, v) in out.iter_mut().enumerate() {
                    *v = field[base + i * stride];
                }
                s.transform(out);
            },
        );
    }
    // Node `base + i·stride` of line `line` goes back; per block of
    // `stride` consecutive nodes (one row of lines), in parallel.
    let per_block = stride;
    field
        .par_chunks_mut(per_block)
        .enumerate()
        .for_each(|(block, out)| {
            // Block `block` holds step i of the lines starting in its slab.
            let (slab, i) = (block / len, block % len);
            for (k, v) in out.iter_mut().enumerate() {
                let line = slab * per_block + k;
                *v = lines[line * len + i];
            }
        });
}

/// The lower envelope of parabolas of one line (Felzenszwalb & Huttenlocher).
struct Scratch {
    vertices: Vec<usize>,
    bounds: Vec<f32>,
    values: Vec<f32>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            vertices: vec![0; n],
            bounds: vec![0.0; n + 1],
            values: vec![0.0; n],
        }
    }

    fn transform(&mut self, f: &mut [f32]) {
        let n = f.len();
        self.values[..n].copy_from_slice(f);
        let g = &self.values;
        // A constant line (all in the set, or all beyond the bound) stays.
        if g[..n].iter().all(|&x| x == g[0]) {
            return;
        }
        let Some(first) = (0..n).find(|&q| g[q].is_finite()) else {
            return;
        };
        let (v, z) = (&mut self.vertices, &mut self.bounds);
        let mut k = 0usize;
        v[0] = first;
        z[0] = f32::NEG_INFINITY;
        z[1] = f32::INFINITY;
        for q in first + 1..n {
            if !g[q].is_finite() {
                continue;
            }
            loop {
                let p = v[k];
                let s = ((g[q] + (q * q) as f32) - (g[p] + (p * p) as f32))
                    / (2.0 * (q as f32 - p as f32));
                if s <= z[k] && k > 0 {
                    k -= 1;
                } else {
                    k += 1;
                    v[k] = q;
                    z[k] = s;
                    z[k + 1] = f32::INFINITY;
                    break;
                }
            }
        }
        let mut k = 0usize;
        for (q, out) in f.iter_mut().enumerate() {
            while z[k + 1] < q as f32 {
                k += 1;
            }
            let p = v[k];
            let dq = q as f32 - p as f32;
            *out = dq * dq + g[p];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_transform_is_exact_on_a_line_and_a_plane() {
        let mut f = vec![f32::INFINITY; 7 * 5];
        f[2 * 7 + 3] = 0.0;
        squared_distance_transform(&mut f, [7, 5, 1]);
        for y in 0..5 {
            for x in 0..7 {
                let want = (x as f32 - 3.0).powi(2) + (y as f32 - 2.0).powi(2);
                assert_eq!(f[y * 7 + x], want, "({x}, {y})");
            }
        }
        let mut f = vec![f32::INFINITY; 4 * 3 * 5];
        f[0] = 0.0;
        f[4 * 3 * 5 - 1] = 0.0;
        squared_distance_transform(&mut f, [4, 3, 5]);
        for (flat, &v) in f.iter().enumerate() {
            let (x, y, z) = (flat % 4, (flat / 4) % 3, flat / 12);
            let a = (x * x + y * y + z * z) as f32;
            let b = ((3 - x).pow(2) + (2 - y).pow(2) + (4 - z).pow(2)) as f32;
            assert_eq!(v, a.min(b));
        }
    }

    #[test]
    fn the_transform_of_a_bounded_field_is_the_clamped_distance() {
        // Nodes off the set start at b² instead of infinity: the result is
        // min(distance², b²), what a closing needs near its outline.
        let (dims, b2) = ([13usize, 7, 6], 5.0f32);
        let n = dims.iter().product::<usize>();
        let set: Vec<usize> = (0..n).filter(|k| (k * 37) % 41 == 0).collect();
        let mut f: Vec<f32> = (0..n)
            .map(|k| if set.contains(&k) { 0.0 } else { b2 })
            .collect();
        squared_distance_transform(&mut f, dims);
        let at = |k: usize| [k % 13, (k / 13) % 7, k / 91].map(|c| c as f32);
        for (k, &v) in f.iter().enumerate() {
            let p = at(k);
            let want = set
                .iter()
                .map(|&q| {
                    let q = at(q);
                    (0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f32>()
                })
                .fold(b2, f32::min);
            assert_eq!(v, want, "{k}");
        }
    }

    #[test]
    fn the_bounded_transform_is_the_clamped_distance() {
        for (dims, bound) in [
            ([23usize, 17, 1], 4usize),
            ([13, 7, 6], 2),
            ([9, 1, 1], 3),
            ([61, 40, 1], 15),
            ([40, 30, 1], 5),
        ] {
            let n = dims.iter().product::<usize>();
            // Sparse nodes, and on the last grid rows wholly in the set,
            // wholly out of it, and a block.
            let set: Vec<bool> = (0..n)
                .map(|k| match dims {
                    [40, 30, 1] => {
                        let (x, y) = (k % 40, k / 40);
                        y < 4 || (y > 20 && y < 26 && x > 10 && x < 30)
                    }
                    _ => (k * 37) % 53 == 0,
                })
                .collect();
            let mut exact: Vec<f32> = set
                .iter()
                .map(|&s| if s { 0.0 } else { f32::INFINITY })
                .collect();
            squared_distance_transform(&mut exact, dims);
            let mut bounded: Vec<u8> = set.iter().map(|&s| if s { 0 } else { 1 }).collect();
            bounded_squared_distance_transform(&mut bounded, dims, bound);
            for (k, (&e, &b)) in exact.iter().zip(&bounded).enumerate() {
                assert_eq!(b as f32, e.min((bound * bound) as f32), "{dims:?} {k}");
            }
        }
    }
}
