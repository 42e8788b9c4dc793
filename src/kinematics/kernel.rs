//! SPH kernels: SPlisHSPlasH's cubic spline (support radius `h`, zero at
//! `r ≥ h`) and Ihmsen et al.'s linear weighting `W̃(r) = 1 − r/h`.

use glam::Vec3;

use crate::spatial::Dimension;

/// The cubic spline kernel with support radius `h`, normalised for the
/// dimension, exactly as SPlisHSPlasH's `CubicKernel` / `CubicKernel2D`.
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: f32,
    inv_h: f32,
    k: f32,
    l: f32,
}

impl CubicSpline {
    pub fn new(h: f32, dimension: Dimension) -> Self {
        let pi = std::f32::consts::PI;
        let (k, l) = match dimension {
            Dimension::Two => (40.0 / (7.0 * pi * h * h), 240.0 / (7.0 * pi * h * h)),
            Dimension::Three => (8.0 / (pi * h * h * h), 48.0 / (pi * h * h * h)),
        };
        Self {
            h,
            inv_h: 1.0 / h,
            k,
            l,
        }
    }

    pub fn support(&self) -> f32 {
        self.h
    }

    /// W(r).
    #[inline]
    pub fn value(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q <= 0.5 {
            let q2 = q * q;
            self.k * (6.0 * q2 * q - 6.0 * q2 + 1.0)
        } else if q <= 1.0 {
            let f = 1.0 - q;
            self.k * 2.0 * f * f * f
        } else {
            0.0
        }
    }

    /// dW/dr at distance `r` (≤ 0 inside the support).
    #[inline]
    pub fn derivative(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q <= 0.5 {
            self.l * q * (3.0 * q - 2.0) * self.inv_h
        } else if q <= 1.0 {
            let f = 1.0 - q;
            -self.l * f * f * self.inv_h
        } else {
            0.0
        }
    }

    /// ∇W(x_ij) with respect to x_i, for `x_ij = x_i − x_j` at distance `r`.
    #[inline]
    pub fn gradient(&self, x_ij: Vec3, r: f32) -> Vec3 {
        if r <= 1.0e-9 * self.h {
            return Vec3::ZERO;
        }
        x_ij * (self.derivative(r) / r)
    }
}

/// Ihmsen et al. 2012's weighting `W̃(r) = 1 − r/h` for `r ≤ h`, else 0.
#[inline]
pub fn linear_weight(r: f32, h: f32) -> f32 {
    if r <= h { 1.0 - r / h } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel integrates to one over its support.
    #[test]
    fn cubic_spline_is_normalised() {
        for dimension in [Dimension::Two, Dimension::Three] {
            let h = 0.1f64;
            let w = CubicSpline::new(h as f32, dimension);
            let n = 400;
            let dr = h / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    let shell = match dimension {
                        Dimension::Two => 2.0 * std::f64::consts::PI * r,
                        Dimension::Three => 4.0 * std::f64::consts::PI * r * r,
                    };
                    w.value(r as f32) as f64 * shell * dr
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-3, "{dimension:?}: {integral}");
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let w = CubicSpline::new(1.0, Dimension::Three);
        for i in 1..99 {
            let r = i as f32 / 100.0;
            let e = 1e-3;
            let fd = (w.value(r + e) - w.value(r - e)) / (2.0 * e);
            assert!((fd - w.derivative(r)).abs() < 1e-2 * w.value(0.0), "r={r}");
        }
    }
}
