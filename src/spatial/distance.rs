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
    // Along y: within each z slab, columns of stride nx.
    if ny > 1 {
        field.par_chunks_mut(nx * ny).for_each_init(
            || (Scratch::new(ny), vec![0.0f32; ny]),
            |(s, line), slab| {
                for x in 0..nx {
                    for y in 0..ny {
                        line[y] = slab[y * nx + x];
                    }
                    s.transform(line);
                    for y in 0..ny {
                        slab[y * nx + x] = line[y];
                    }
                }
            },
        );
    }
    // Along z: lines of stride nx·ny, gathered per (x, y) in row blocks.
    if nz > 1 {
        let plane = nx * ny;
        let lines: Vec<Vec<f32>> = (0..plane)
            .into_par_iter()
            .map_init(
                || Scratch::new(nz),
                |s, xy| {
                    let mut line: Vec<f32> = (0..nz).map(|z| field[z * plane + xy]).collect();
                    s.transform(&mut line);
                    line
                },
            )
            .collect();
        field
            .par_chunks_mut(plane)
            .enumerate()
            .for_each(|(z, slab)| {
                for (xy, v) in slab.iter_mut().enumerate() {
                    *v = lines[xy][z];
                }
            });
    }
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
}
