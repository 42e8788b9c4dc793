//! Scalar profiles shared by the particle fields: the cubic Hermite basis
//! and the smooth falloff φ(h) = φ_max (2h³ − 3h² + 1) of Eq. 4.

/// Hermite basis functions on t ∈ [0, 1]: (h00, h10, h01, h11).
#[inline]
pub fn hermite_basis(t: f32) -> (f32, f32, f32, f32) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + t,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    )
}

/// Derivatives of the Hermite basis with respect to t.
#[inline]
pub fn hermite_basis_derivative(t: f32) -> (f32, f32, f32, f32) {
    let t2 = t * t;
    (
        6.0 * t2 - 6.0 * t,
        3.0 * t2 - 4.0 * t + 1.0,
        -6.0 * t2 + 6.0 * t,
        3.0 * t2 - 2.0 * t,
    )
}

/// Cubic Hermite on a segment of length `len`: values p0, p1 and slopes
/// m0, m1 per unit length at its ends; returns (value, d/ds) at `t`.
#[inline]
pub fn hermite(t: f32, len: f32, p0: f32, m0: f32, p1: f32, m1: f32) -> (f32, f32) {
    let (h00, h10, h01, h11) = hermite_basis(t);
    let (d00, d10, d01, d11) = hermite_basis_derivative(t);
    let value = h00 * p0 + h10 * len * m0 + h01 * p1 + h11 * len * m1;
    let slope = (d00 * p0 + d10 * len * m0 + d01 * p1 + d11 * len * m1) / len.max(1e-12);
    (value, slope)
}

/// The falloff of Eq. 4 with its derivative: φ_max (2h³ − 3h² + 1) for
/// h < 1, else 0.
#[inline]
pub fn falloff(h: f32, phi_max: f32) -> (f32, f32) {
    if h >= 1.0 {
        return (0.0, 0.0);
    }
    let h2 = h * h;
    (
        phi_max * (2.0 * h2 * h - 3.0 * h2 + 1.0),
        phi_max * (6.0 * h2 - 6.0 * h),
    )
}

/// The h at which the falloff crosses the iso-value 0.5 (0.5 for φ_max = 1).
pub fn iso_h(phi_max: f32) -> f32 {
    if phi_max <= 0.5 {
        return 0.0;
    }
    let target = 0.5 / phi_max;
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if falloff(mid, 1.0).0 > target {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// The iso-value every layer is drawn at.
pub const ISO: f32 = 0.5;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_h_solves_the_falloff() {
        assert!((iso_h(1.0) - 0.5).abs() < 1e-6);
        for phi in [0.6, 1.0, 1.5, 3.0] {
            let h = iso_h(phi);
            assert!((falloff(h, phi).0 - 0.5).abs() < 1e-5);
        }
    }

    #[test]
    fn hermite_meets_its_end_conditions() {
        let (v0, s0) = hermite(0.0, 2.0, 1.0, 0.3, -1.0, 0.7);
        let (v1, s1) = hermite(1.0, 2.0, 1.0, 0.3, -1.0, 0.7);
        assert!((v0 - 1.0).abs() < 1e-6 && (s0 - 0.3).abs() < 1e-5);
        assert!((v1 + 1.0).abs() < 1e-6 && (s1 - 0.7).abs() < 1e-5);
    }
}
