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
}
