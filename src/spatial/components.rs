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

impl Components {
    /// The face-connected components of the nodes set in `inside`, a grid
    /// of `dims` nodes (x fastest).
    pub fn of(inside: &[bool], dims: [usize; 3]) -> Self {
        let [nx, ny, nz] = dims;
        assert_eq!(inside.len(), nx * ny * nz);
        let (row, slab) = (nx, nx * ny);
        let mut labels = vec![0u32; inside.len()];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        for start in 0..inside.len() {
            if !inside[start] || labels[start] != 0 {
                continue;
            }
            let label = sizes.len() as u32 + 1;
            let mut size = 0;
            labels[start] = label;
            stack.push(start);
            while let Some(k) = stack.pop() {
                size += 1;
                let (x, y, z) = (k % nx, (k / row) % ny, k / slab);
                let mut visit = |q: usize| {
                    if inside[q] && labels[q] == 0 {
                        labels[q] = label;
                        stack.push(q);
                    }
                };
                if x > 0 {
                    visit(k - 1);
                }
                if x + 1 < nx {
                    visit(k + 1);
                }
                if y > 0 {
                    visit(k - row);
                }
                if y + 1 < ny {
                    visit(k + row);
                }
                if z > 0 {
                    visit(k - slab);
                }
                if z + 1 < nz {
                    visit(k + slab);
                }
            }
            sizes.push(size);
        }
        Self { labels, sizes }
    }

    /// Per label (index 0: outside the set), whether it has a node on the
    /// grid's border (its faces along the axes of more than one node).
    pub fn touching_border(&self, dims: [usize; 3]) -> Vec<bool> {
        let [nx, ny, nz] = dims;
        let mut touch = vec![false; self.sizes.len() + 1];
        for (k, &l) in self.labels.iter().enumerate() {
            if l == 0 || touch[l as usize] {
                continue;
            }
            let (x, y, z) = (k % nx, (k / nx) % ny, k / (nx * ny));
            let on = |c: usize, n: usize| n > 1 && (c == 0 || c + 1 == n);
            touch[l as usize] = on(x, nx) || on(y, ny) || on(z, nz) || nx == 1 || ny == 1;
        }
        touch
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
}
