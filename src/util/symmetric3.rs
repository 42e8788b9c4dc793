//! Eigen-decomposition of a symmetric 3×3 matrix (a covariance).

use glam::{Mat3, Vec3};

/// The eigenvalues of the symmetric matrix `m`, ascending (the closed form
/// of Smith 1961: the roots of the characteristic cubic by the
/// trigonometric method).
pub fn eigenvalues(m: Mat3) -> [f32; 3] {
    let (a00, a11, a22) = (m.x_axis.x, m.y_axis.y, m.z_axis.z);
    let (a01, a02, a12) = (m.y_axis.x, m.z_axis.x, m.z_axis.y);
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    if p1 <= 1e-12 * (q * q).max(f32::MIN_POSITIVE) {
        let mut e = [a00, a11, a22];
        e.sort_by(f32::total_cmp);
        return e;
    }
    let p2 = (a00 - q).powi(2) + (a11 - q).powi(2) + (a22 - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (m - Mat3::from_diagonal(Vec3::splat(q))) * (1.0 / p);
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f32::consts::FRAC_PI_3).cos();
    let mid = 3.0 * q - hi - lo;
    [lo, mid, hi]
}

/// A unit eigenvector of the symmetric matrix `m` for its eigenvalue
/// `lambda` (one of [`eigenvalues`]): the longest cross product of two
/// rows of m − λI, which are orthogonal to it. Where λ is a repeated
/// eigenvalue every direction of its plane (or space) is one, and the
/// rows give none: then the axis of m's diagonal least changed by λ.
pub fn eigenvector(m: Mat3, lambda: f32) -> Vec3 {
    let a = m - Mat3::from_diagonal(Vec3::splat(lambda));
    // Rows of a symmetric matrix are its columns.
    let (r0, r1, r2) = (a.x_axis, a.y_axis, a.z_axis);
    let mut best = r0.cross(r1);
    for c in [r0.cross(r2), r1.cross(r2)] {
        if c.length_squared() > best.length_squared() {
            best = c;
        }
    }
    let scale = r0.length_squared() + r1.length_squared() + r2.length_squared();
    if best.length_squared() > 1e-12 * scale * scale && best.length_squared() > 0.0 {
        return best.normalize();
    }
    let d = Vec3::new(a.x_axis.x.abs(), a.y_axis.y.abs(), a.z_axis.z.abs());
    if d.x <= d.y && d.x <= d.z {
        Vec3::X
    } else if d.y <= d.z {
        Vec3::Y
    } else {
        Vec3::Z
    }
}

/// A symmetric 3×3 matrix by its six distinct entries, for summing outer
/// products v vᵀ (second moments) at a third of a full matrix's cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Symmetric3 {
    pub xx: f32,
    pub yy: f32,
    pub zz: f32,
    pub xy: f32,
    pub xz: f32,
    pub yz: f32,
}

impl Symmetric3 {
    /// Adds w v vᵀ.
    #[inline]
    pub fn add_outer(&mut self, v: Vec3, w: f32) {
        let wv = v * w;
        self.xx += wv.x * v.x;
        self.yy += wv.y * v.y;
        self.zz += wv.z * v.z;
        self.xy += wv.x * v.y;
        self.xz += wv.x * v.z;
        self.yz += wv.y * v.z;
    }

    /// The full matrix.
    #[inline]
    pub fn to_mat3(self) -> Mat3 {
        Mat3::from_cols(
            Vec3::new(self.xx, self.xy, self.xz),
            Vec3::new(self.xy, self.yy, self.yz),
            Vec3::new(self.xz, self.yz, self.zz),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn the_eigenvalues_of_a_rotated_diagonal_matrix_are_its_diagonal() {
        for (d, q) in [
            (Vec3::new(3.0, 1.0, 2.0), Quat::IDENTITY),
            (
                Vec3::new(0.01, 4.0, 4.0),
                Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
            ),
            (
                Vec3::new(5.0, 0.2, 1.7),
                Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
            ),
        ] {
            let r = Mat3::from_quat(q);
            let m = r * Mat3::from_diagonal(d) * r.transpose();
            let mut want = d.to_array();
            want.sort_by(f32::total_cmp);
            let got = eigenvalues(m);
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g - w).abs() < 1e-4 * (1.0 + w.abs()),
                    "{got:?} vs {want:?}"
                );
            }
        }
        // A multiple of the identity, and a matrix of rank one.
        assert_eq!(eigenvalues(Mat3::from_diagonal(Vec3::splat(2.0))), [2.0; 3]);
        let v = Vec3::new(1.0, -2.0, 0.5);
        let e = eigenvalues(Mat3::from_cols(v * v.x, v * v.y, v * v.z));
        assert!(e[0].abs() < 1e-5 && e[1].abs() < 1e-5 && (e[2] - v.length_squared()).abs() < 1e-4);
    }

    #[test]
    fn the_eigenvectors_of_a_rotated_diagonal_matrix_are_its_rotated_axes() {
        let r = Mat3::from_quat(Quat::from_euler(glam::EulerRot::XYZ, 0.4, -0.9, 1.3));
        let d = Vec3::new(0.05, 2.0, 3.0);
        let m = r * Mat3::from_diagonal(d) * r.transpose();
        let e = eigenvalues(m);
        for (k, axis) in [r.x_axis, r.y_axis, r.z_axis].into_iter().enumerate() {
            let v = eigenvector(m, e[k]);
            assert!((v.dot(axis).abs() - 1.0).abs() < 1e-4, "{k}: {v} vs {axis}");
        }
        // A repeated eigenvalue: a unit vector of its eigenspace.
        let disc = Mat3::from_diagonal(Vec3::new(1.0, 1.0, 0.1));
        assert_eq!(eigenvector(disc, 0.1), Vec3::Z);
        let v = eigenvector(disc, 1.0);
        assert!(v.z.abs() < 1e-6 && (v.length() - 1.0).abs() < 1e-6, "{v}");
    }

    #[test]
    fn summed_outer_products_are_the_full_matrix_sums() {
        let (a, b) = (Vec3::new(1.0, -2.0, 0.5), Vec3::new(0.3, 0.7, -1.1));
        let mut s = Symmetric3::default();
        s.add_outer(a, 2.0);
        s.add_outer(b, 0.5);
        let outer = |v: Vec3| Mat3::from_cols(v * v.x, v * v.y, v * v.z);
        let want = outer(a) * 2.0 + outer(b) * 0.5;
        assert!(s.to_mat3().abs_diff_eq(want, 1e-6), "{:?}", s.to_mat3());
    }
}
