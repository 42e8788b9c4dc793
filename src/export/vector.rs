//! Vector outlines of the 2D layers: each layer's field sampled on a grid
//! over the view (at the pixel centres), its 0.5 contour traced by
//! marching squares with the crossings linearly interpolated (sub-pixel),
//! the segments joined into closed rings, simplified (Ramer–Douglas–Peucker)
//! and drawn as smooth closed curves (Catmull-Rom splines as cubic Béziers).
//!
//! Rings are closed everywhere: the grid reaches a margin beyond the view
//! and is bounded by samples that count as outside, so a region cut by the
//! view's border is closed out of sight, farther than half a contour line
//! from the border. Contours of one field never cross, so filling the rings
//! with the even-odd rule gives the regions with their holes.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::fields::{FrameField, ISO};
use crate::render::View2D;

/// A closed ring in pixel coordinates (x right, y down, (0, 0) the image's
/// top-left corner), the first point not repeated at the end.
pub type Ring = Vec<Vec2>;

/// The outlines of a frame's water, bubble and foam layers, in this order.
#[derive(Debug, Clone, Default)]
pub struct LayerOutlines {
    pub layers: [Vec<Ring>; 3],
}

/// How finely the outlines are traced.
#[derive(Debug, Clone, Copy)]
pub struct TraceOptions {
    /// Grid spacing in pixels.
    pub step: f32,
    /// The most a simplified ring strays from the traced one, in pixels.
    pub tolerance: f32,
    /// How far beyond the view the grid reaches, in pixels (more than half
    /// a contour line, so that rings closed out there stay out of sight).
    pub margin: f32,
}

impl TraceOptions {
    /// The spacing for an image: one pixel up to 4 Mpixel (3840×1080),
    /// two pixels beyond (the grid's memory stays under ~100 MB).
    pub fn for_image(width: u32, height: u32, contour_width: f32) -> Self {
        let step = if (width as u64) * (height as u64) <= 1 << 22 {
            1.0
        } else {
            2.0
        };
        Self {
            step,
            tolerance: 0.25,
            margin: 0.5 * contour_width.max(0.0) + 2.0 * step,
        }
    }
}

/// A layer's values on a grid; the outermost ring of samples is outside.
struct Grid {
    nx: usize,
    ny: usize,
    /// Pixel position of sample (0, 0) and the spacing.
    origin: Vec2,
    step: f32,
    values: [Vec<f32>; 3],
}

/// World position of a point in pixel coordinates (as [`View2D::world`]).
fn world(view: &View2D, p: Vec2, width: u32, height: u32) -> Vec3 {
    let u = p.x / width as f32;
    let v = p.y / height as f32;
    Vec3::new(
        view.min.x + u * (view.max.x - view.min.x),
        view.max.y - v * (view.max.y - view.min.y),
        0.0,
    )
}

fn sample(
    field: &FrameField,
    view: &View2D,
    width: u32,
    height: u32,
    options: TraceOptions,
) -> Grid {
    let step = options.step.max(0.25);
    let extra = (options.margin / step).ceil() as usize;
    // Real samples cover [-margin, size + margin]; one more outside ring.
    let count = |size: u32| (size as f32 / step).ceil() as usize + 2 * extra + 2;
    let (nx, ny) = (count(width), count(height));
    let origin = Vec2::splat(0.5 * step - (extra + 1) as f32 * step);
    let rows: Vec<Vec<[f32; 3]>> = (0..ny)
        .into_par_iter()
        .map(|j| {
            (0..nx)
                .map(|i| {
                    if j == 0 || j == ny - 1 || i == 0 || i == nx - 1 {
                        return [0.0; 3];
                    }
                    let p = origin + Vec2::new(i as f32, j as f32) * step;
                    let q = world(view, p, width, height);
                    if !field.reaches(q) {
                        return [0.0; 3];
                    }
                    let [water, foam, bubbles] = field.surface_values(q);
                    [water, bubbles, foam]
                })
                .collect()
        })
        .collect();
    let mut values: [Vec<f32>; 3] = Default::default();
    for (k, layer) in values.iter_mut().enumerate() {
        layer.reserve_exact(nx * ny);
        layer.extend(rows.iter().flatten().map(|v| v[k]));
    }
    Grid {
        nx,
        ny,
        origin,
        step,
        values,
    }
}

/// Traces the 0.5 contours of the water, bubble and foam layers over the
/// view of a `width`×`height` image.
pub fn trace_layers(
    field: &FrameField,
    view: &View2D,
    width: u32,
    height: u32,
    options: TraceOptions,
) -> LayerOutlines {
    let grid = sample(field, view, width, height, options);
    let mut out = LayerOutlines::default();
    for (k, rings) in out.layers.iter_mut().enumerate() {
        *rings = trace(
            &grid.values[k],
            grid.nx,
            grid.ny,
            |p| grid.origin + p * grid.step,
            options.tolerance,
        );
    }
    out
}

const NONE: u32 = u32::MAX;

/// The closed 0.5 contours of `values` (`nx`×`ny`, row-major, the border
/// samples below 0.5), mapped from grid to pixel coordinates by `to_pixel`
/// and simplified to `tolerance` (the contours of DESIGN.md §7, 2D, as
/// vector paths). In phases: the crossed cell edges linked
/// into rings by marching squares ([`link_crossings`]), then the rings
/// walked and each edge placed where the values cross 0.5
/// ([`walk_rings`]).
pub fn trace(
    values: &[f32],
    nx: usize,
    ny: usize,
    to_pixel: impl Fn(Vec2) -> Vec2,
    tolerance: f32,
) -> Vec<Ring> {
    assert_eq!(values.len(), nx * ny);
    if nx < 2 || ny < 2 {
        return Vec::new();
    }
    let links = link_crossings(values, nx, ny);
    let point = |e: u32| to_pixel(edge_crossing(values, nx, e));
    walk_rings(&links, point, tolerance)
}

/// Marching squares: per edge (2·(j·nx + i) from (i, j) to (i+1, j), + 1
/// to (i, j+1)) its two neighbours on the ring through it, `NONE` where
/// it is not crossed. Each crossed edge touches two segments.
fn link_crossings(values: &[f32], nx: usize, ny: usize) -> Vec<[u32; 2]> {
    let inside = |i: usize, j: usize| values[j * nx + i] >= ISO;
    let mut links: Vec<[u32; 2]> = vec![[NONE; 2]; 2 * nx * ny];
    let mut link = |a: u32, b: u32| {
        for (from, to) in [(a, b), (b, a)] {
            let slot = &mut links[from as usize];
            if slot[0] == NONE {
                slot[0] = to;
            } else {
                slot[1] = to;
            }
        }
    };
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (
                inside(i, j),
                inside(i + 1, j),
                inside(i + 1, j + 1),
                inside(i, j + 1),
            );
            let top = (2 * (j * nx + i)) as u32;
            let left = top + 1;
            let right = (2 * (j * nx + i + 1) + 1) as u32;
            let bottom = (2 * ((j + 1) * nx + i)) as u32;
            let crossed = [
                (a != b, top),
                (b != c, right),
                (c != d, bottom),
                (d != a, left),
            ];
            let n = crossed.iter().filter(|c| c.0).count();
            if n == 2 {
                let mut it = crossed.iter().filter(|c| c.0).map(|c| c.1);
                let (e0, e1) = (it.next().unwrap(), it.next().unwrap());
                link(e0, e1);
            } else if n == 4 {
                // A saddle: the cell's mean decides which corners connect.
                let centre = 0.25
                    * (values[j * nx + i]
                        + values[j * nx + i + 1]
                        + values[(j + 1) * nx + i + 1]
                        + values[(j + 1) * nx + i]);
                if a == (centre >= ISO) {
                    // b and d are cut off.
                    link(top, right);
                    link(bottom, left);
                } else {
                    // a and c are cut off.
                    link(left, top);
                    link(right, bottom);
                }
            }
        }
    }
    links
}

/// Where on edge `e` the values cross 0.5, in grid coordinates.
fn edge_crossing(values: &[f32], nx: usize, e: u32) -> Vec2 {
    let cell = (e / 2) as usize;
    let (i, j) = (cell % nx, cell / nx);
    let (i1, j1) = if e.is_multiple_of(2) {
        (i + 1, j)
    } else {
        (i, j + 1)
    };
    let v0 = values[j * nx + i];
    let v1 = values[j1 * nx + i1];
    let t = if v1 != v0 {
        ((ISO - v0) / (v1 - v0)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let p0 = Vec2::new(i as f32, j as f32);
    let p1 = Vec2::new(i1 as f32, j1 as f32);
    p0 + (p1 - p0) * t
}

/// Follows the links from every edge not yet visited; each ring that
/// closes (at least 3 points, `point` placing each edge) is simplified to
/// `tolerance`.
fn walk_rings(links: &[[u32; 2]], point: impl Fn(u32) -> Vec2, tolerance: f32) -> Vec<Ring> {
    let mut visited = vec![false; links.len()];
    let mut rings = Vec::new();
    for start in 0..links.len() {
        if visited[start] || links[start][0] == NONE {
            continue;
        }
        let mut ring = Vec::new();
        let (mut prev, mut cur) = (NONE, start as u32);
        let mut closed = false;
        loop {
            visited[cur as usize] = true;
            ring.push(point(cur));
            let [n0, n1] = links[cur as usize];
            let next = if n0 != prev { n0 } else { n1 };
            if next == NONE {
                break;
            }
            if next == start as u32 {
                closed = true;
                break;
            }
            if visited[next as usize] {
                break;
            }
            (prev, cur) = (cur, next);
        }
        if closed && ring.len() >= 3 {
            let ring = simplify_closed(&ring, tolerance);
            if ring.len() >= 3 {
                rings.push(ring);
            }
        }
    }
    rings
}

/// Ramer–Douglas–Peucker on a closed ring: no point of the ring is farther
/// than `tolerance` from the simplified one.
pub fn simplify_closed(ring: &[Vec2], tolerance: f32) -> Ring {
    if ring.len() <= 4 || tolerance <= 0.0 {
        return ring.to_vec();
    }
    // Split at the point farthest from the first: two open chains.
    let far = (1..ring.len())
        .max_by(|&a, &b| {
            ring[a]
                .distance_squared(ring[0])
                .total_cmp(&ring[b].distance_squared(ring[0]))
        })
        .unwrap_or(1);
    let mut keep = vec![false; ring.len() + 1];
    keep[0] = true;
    keep[far] = true;
    keep[ring.len()] = true;
    let at = |k: usize| ring[k % ring.len()];
    let mut stack = vec![(0usize, far), (far, ring.len())];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (pa, pb) = (at(a), at(b));
        let (mut worst, mut worst_d) = (a, 0.0f32);
        for k in a + 1..b {
            let d = segment_distance(at(k), pa, pb);
            if d > worst_d {
                (worst, worst_d) = (k, d);
            }
        }
        if worst_d > tolerance {
            keep[worst] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
    (0..ring.len())
        .filter(|&k| keep[k])
        .map(|k| ring[k])
        .collect()
}

fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// The cubic Bézier segments of the closed Catmull-Rom spline through a
/// ring's points: for each point, (control 1, control 2, end).
pub fn catmull_rom(ring: &[Vec2]) -> Vec<[Vec2; 3]> {
    let n = ring.len();
    (0..n)
        .map(|k| {
            let p0 = ring[(k + n - 1) % n];
            let p1 = ring[k];
            let p2 = ring[(k + 1) % n];
            let p3 = ring[(k + 2) % n];
            [p1 + (p2 - p0) / 6.0, p2 - (p3 - p1) / 6.0, p2]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A disc of radius `r` (grid units) with a hole of radius `hole`, as
    /// a smooth field: 1 at the ring's middle, 0.5 on its edges.
    fn annulus(n: usize, r: f32, hole: f32) -> Vec<f32> {
        let c = n as f32 / 2.0;
        let mid = 0.5 * (r + hole);
        let half = 0.5 * (r - hole);
        let mut v = vec![0.0; n * n];
        for j in 1..n - 1 {
            for i in 1..n - 1 {
                let d = Vec2::new(i as f32 - c, j as f32 - c).length();
                v[j * n + i] = (1.0 - 0.5 * (d - mid).abs() / half).max(0.0);
            }
        }
        v
    }

    #[test]
    fn an_annulus_gives_two_round_rings() {
        let n = 64;
        let rings = trace(&annulus(n, 20.0, 8.0), n, n, |p| p, 0.25);
        assert_eq!(rings.len(), 2, "{rings:?}");
        let c = Vec2::splat(n as f32 / 2.0);
        let mut radii: Vec<f32> = rings
            .iter()
            .map(|r| r.iter().map(|p| p.distance(c)).sum::<f32>() / r.len() as f32)
            .collect();
        radii.sort_by(f32::total_cmp);
        assert!((radii[0] - 8.0).abs() < 0.1, "{radii:?}");
        assert!((radii[1] - 20.0).abs() < 0.1, "{radii:?}");
        for ring in &rings {
            // Simplified: far fewer points than the ~1 per grid edge crossed.
            assert!(ring.len() < 60, "{}", ring.len());
            for seg in catmull_rom(ring) {
                let d = seg[2].distance(c);
                assert!((d - 8.0).abs() < 0.35 || (d - 20.0).abs() < 0.35, "{d}");
            }
        }
    }

    #[test]
    fn the_grid_is_coarser_for_huge_images_and_reaches_past_the_line() {
        let small = TraceOptions::for_image(1920, 1080, 2.5);
        assert_eq!(small.step, 1.0);
        assert!(small.margin > 1.25 + 1.0);
        let huge = TraceOptions::for_image(7680, 4320, 2.5);
        assert_eq!(huge.step, 2.0);
        assert!(huge.margin > 1.25 + 2.0);
    }

    #[test]
    fn flat_or_empty_fields_give_nothing() {
        assert!(trace(&[0.0; 16], 4, 4, |p| p, 0.25).is_empty());
        assert!(trace(&[], 0, 0, |p| p, 0.25).is_empty());
        // One inside sample: a small diamond.
        let mut v = vec![0.0; 25];
        v[12] = 1.0;
        let rings = trace(&v, 5, 5, |p| p, 0.0);
        assert_eq!(rings.len(), 1);
        assert_eq!(rings[0].len(), 4);
    }

    #[test]
    fn a_saddle_joins_by_the_cell_mean() {
        // Two diagonal inside corners; the mean decides one or two rings.
        let grid = |centre_high: bool| {
            let hi = if centre_high { 1.0 } else { 0.6 };
            let mut v = vec![0.0; 16];
            v[5] = hi;
            v[10] = hi;
            v
        };
        assert_eq!(trace(&grid(true), 4, 4, |p| p, 0.0).len(), 1);
        assert_eq!(trace(&grid(false), 4, 4, |p| p, 0.0).len(), 2);
    }
}
