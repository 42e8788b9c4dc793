//! Connected components of a set of grid nodes, face-connected (4
//! neighbours in 2D, 6 in 3D — scipy.ndimage.label's default): the
//! artifact meter's holes and bodies ([`crate::measure`]) and the body
//! closing's small openings ([`crate::fields::closing`]).

/// A label per node (0 outside the set, 1.. inside, numbered in scan
/// order) and the node count of each label.
pub struct Components {
    pub labels: Vec<u32>,
    /// `sizes[k]` is the number of nodes with label k + 1.
    pub sizes: Vec<usize>,
}

/// A run of set nodes along x: nodes `start..end` of line `line`
/// (`z · ny + y`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    pub line: u32,
    pub start: u32,
    pub end: u32,
}

/// The face-connected components of a set as its runs along x, each with
/// its component's label (1.., in scan order): what [`Components`] paints
/// per node, for callers that need only a few components' nodes.
pub struct RunComponents {
    /// The runs in scan order.
    pub runs: Vec<Run>,
    /// The label of each run.
    pub labels: Vec<u32>,
    /// `sizes[k]` is the number of nodes with label k + 1.
    pub sizes: Vec<usize>,
}

impl RunComponents {
    /// The components of the nodes set in `inside`, a grid of `dims` nodes
    /// (x fastest): the set's runs along x are joined to the runs they
    /// overlap on the previous line along y and z with a union-find, so
    /// the cost grows with the number of runs, not of nodes (a grid of a
    /// million nodes is a few thousand runs).
    pub fn of(inside: &[bool], dims: [usize; 3]) -> Self {
        let [nx, ny, nz] = dims;
        assert_eq!(inside.len(), nx * ny * nz);
        let lines = ny * nz;
        // The runs of each line: `first[l]..first[l + 1]` index `runs`.
        let mut runs: Vec<Run> = Vec::new();
        let mut first = Vec::with_capacity(lines + 1);
        for (l, line) in inside.chunks_exact(nx.max(1)).take(lines).enumerate() {
            first.push(runs.len());
            let mut x = 0;
            while x < nx {
                if !line[x] {
                    x += 1;
                    continue;
                }
                let start = x;
                while x < nx && line[x] {
                    x += 1;
                }
                runs.push(Run {
                    line: l as u32,
                    start: start as u32,
                    end: x as u32,
                });
            }
        }
        first.push(runs.len());
        let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
        let line_runs = |l: usize| first[l]..first[l + 1];
        for z in 0..nz {
            for y in 0..ny {
                let line = z * ny + y;
                if y > 0 {
                    join_overlapping(&runs, line_runs(line), line_runs(line - 1), &mut parent);
                }
                if z > 0 {
                    join_overlapping(&runs, line_runs(line), line_runs(line - ny), &mut parent);
                }
            }
        }
        // Labels in the order of each component's first run: scan order.
        let mut label_of_root = vec![0u32; runs.len()];
        let mut sizes = Vec::new();
        let mut labels = Vec::with_capacity(runs.len());
        for (k, run) in runs.iter().enumerate() {
            let root = find(&mut parent, k as u32) as usize;
            if label_of_root[root] == 0 {
                sizes.push(0);
                label_of_root[root] = sizes.len() as u32;
            }
            let label = label_of_root[root];
            sizes[label as usize - 1] += (run.end - run.start) as usize;
            labels.push(label);
        }
        Self {
            runs,
            labels,
            sizes,
        }
    }

    /// Per label (index 0: outside the set, false), whether it has a node
    /// on the grid's border (its faces along the axes of more than one
    /// node).
    pub fn touching_border(&self, dims: [usize; 3]) -> Vec<bool> {
        let [nx, ny, nz] = dims;
        let mut touch = vec![false; self.sizes.len() + 1];
        for (run, &l) in self.runs.iter().zip(&self.labels) {
            let (y, z) = (run.line as usize % ny, run.line as usize / ny);
            let on = |c: usize, n: usize| n > 1 && (c == 0 || c + 1 == n);
            touch[l as usize] |= nx == 1
                || ny == 1
                || on(y, ny)
                || on(z, nz)
                || (nx > 1 && (run.start == 0 || run.end as usize == nx));
        }
        touch
    }
}

impl Components {
    /// The face-connected components of the nodes set in `inside`, a grid
    /// of `dims` nodes (x fastest), labelled by runs ([`RunComponents`]).
    pub fn of(inside: &[bool], dims: [usize; 3]) -> Self {
        let RunComponents {
            runs,
            labels: run_labels,
            sizes,
        } = RunComponents::of(inside, dims);
        let mut labels = vec![0u32; inside.len()];
        for (run, label) in runs.iter().zip(run_labels) {
            let row = run.line as usize * dims[0];
            labels[row + run.start as usize..row + run.end as usize].fill(label);
        }
        Self { labels, sizes }
    }

    /// Per label (index 0: outside the set), whether it has a node on the
    /// grid's border (its faces along the axes of more than one node).
    pub fn touching_border(&self, dims: [usize; 3]) -> Vec<bool> {
        let [nx, ny, nz] = dims;
        let mut touch = vec![false; self.sizes.len() + 1];
        if nx == 1 || ny == 1 {
            for &l in &self.labels {
                touch[l as usize] = true;
            }
            touch[0] = false;
            return touch;
        }
        let plane = nx * ny;
        for z in 0..nz {
            let slab = &self.labels[z * plane..(z + 1) * plane];
            let whole = nz > 1 && (z == 0 || z + 1 == nz);
            for y in 0..ny {
                let row = &slab[y * nx..(y + 1) * nx];
                if whole || y == 0 || y + 1 == ny {
                    for &l in row {
                        touch[l as usize] = true;
                    }
                } else {
                    touch[row[0] as usize] = true;
                    touch[row[nx - 1] as usize] = true;
                }
            }
        }
        touch[0] = false;
        touch
    }
}

/// The root of run `k`, halving the path on the way.
fn find(parent: &mut [u32], mut k: u32) -> u32 {
    while parent[k as usize] != k {
        let up = parent[parent[k as usize] as usize];
        parent[k as usize] = up;
        k = up;
    }
    k
}

/// Joins every run of line `a` to the runs of line `b` it shares an x with.
fn join_overlapping(
    runs: &[Run],
    a: std::ops::Range<usize>,
    b: std::ops::Range<usize>,
    parent: &mut [u32],
) {
    let (mut i, mut j) = (a.start, b.start);
    while i < a.end && j < b.end {
        let (r, s) = (runs[i], runs[j]);
        if r.start < s.end && s.start < r.end {
            let (x, y) = (find(parent, i as u32), find(parent, j as u32));
            if x != y {
                parent[x.max(y) as usize] = x.min(y);
            }
        }
        if r.end < s.end { i += 1 } else { j += 1 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_are_face_connected_in_2d_and_3d() {
        // 2D: two diagonal pixels are two components.
        let c = Components::of(&[true, false, false, true], [2, 2, 1]);
        assert_eq!(c.sizes, vec![1, 1]);
        // 3D: a column through z is one; a node alone in the middle of a
        // 3×3×3 grid touches no border.
        let mut inside = vec![false; 27];
        inside[13] = true;
        for z in 0..3 {
            inside[z * 9] = true;
        }
        let c = Components::of(&inside, [3, 3, 3]);
        assert_eq!(c.sizes, vec![3, 1]);
        assert_eq!(c.touching_border([3, 3, 3]), vec![false, true, false]);
    }

    /// Flood fill from each unlabelled node in scan order: the definition.
    fn flooded(inside: &[bool], [nx, ny, nz]: [usize; 3]) -> (Vec<u32>, Vec<usize>) {
        let mut labels = vec![0u32; inside.len()];
        let mut sizes = Vec::new();
        for start in 0..inside.len() {
            if !inside[start] || labels[start] != 0 {
                continue;
            }
            sizes.push(0);
            let label = sizes.len() as u32;
            labels[start] = label;
            let mut stack = vec![start];
            while let Some(k) = stack.pop() {
                sizes[label as usize - 1] += 1;
                let (x, y, z) = (k % nx, (k / nx) % ny, k / (nx * ny));
                let mut next = Vec::new();
                if x > 0 {
                    next.push(k - 1)
                }
                if x + 1 < nx {
                    next.push(k + 1)
                }
                if y > 0 {
                    next.push(k - nx)
                }
                if y + 1 < ny {
                    next.push(k + nx)
                }
                if z > 0 {
                    next.push(k - nx * ny)
                }
                if z + 1 < nz {
                    next.push(k + nx * ny)
                }
                for q in next {
                    if inside[q] && labels[q] == 0 {
                        labels[q] = label;
                        stack.push(q);
                    }
                }
            }
        }
        (labels, sizes)
    }

    #[test]
    fn runs_label_as_a_flood_fill_does() {
        let mut seed = 7u32;
        for dims in [[37, 23, 1], [11, 9, 7], [1, 13, 1], [64, 1, 1]] {
            for density in [3u32, 5, 7] {
                let inside: Vec<bool> = (0..dims.iter().product::<usize>())
                    .map(|_| {
                        seed ^= seed << 13;
                        seed ^= seed >> 17;
                        seed ^= seed << 5;
                        seed % 10 < density
                    })
                    .collect();
                let c = Components::of(&inside, dims);
                let (labels, sizes) = flooded(&inside, dims);
                assert_eq!(c.labels, labels, "{dims:?} {density}");
                assert_eq!(c.sizes, sizes, "{dims:?} {density}");
                let [nx, ny, nz] = dims;
                let mut touch = vec![false; sizes.len() + 1];
                for (k, &l) in labels.iter().enumerate() {
                    let (x, y, z) = (k % nx, (k / nx) % ny, k / (nx * ny));
                    let on = |c: usize, n: usize| n > 1 && (c == 0 || c + 1 == n);
                    if l > 0 && (on(x, nx) || on(y, ny) || on(z, nz) || nx == 1 || ny == 1) {
                        touch[l as usize] = true;
                    }
                }
                assert_eq!(c.touching_border(dims), touch, "{dims:?} {density}");
                let runs = RunComponents::of(&inside, dims);
                assert_eq!(runs.touching_border(dims), touch, "{dims:?} {density}");
            }
        }
    }
}
