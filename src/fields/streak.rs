//! The streak (Eq. 10): a soft halo of tiny bubbles, W_q = Σ V_air (3/π)
//! exp(−ε³) with ε = |q − x| / h_s truncated at 3, optionally stretched
//! along the particle's velocity (paper Fig. 17).

use glam::Vec3;

/// Beyond this ε the streak kernel is cut off.
pub const CUTOFF: f32 = 3.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreakSource {
    pub center: Vec3,
    pub air: f32,
    pub inv_radius: f32,
    /// Unit velocity direction (zero: circular).
    pub axis: Vec3,
    /// Length of the kernel along `axis` relative to across (≥ 1).
    pub stretch: f32,
}

impl StreakSource {
    pub fn reach(&self) -> f32 {
        CUTOFF / self.inv_radius * self.stretch.max(1.0)
    }

    #[inline]
    pub fn evaluate(&self, q: Vec3) -> f32 {
        let offset = q - self.center;
        let along = self.axis.dot(offset);
        let metric = offset + self.axis * (along * (1.0 / self.stretch.max(1.0) - 1.0));
        let eps = metric.length() * self.inv_radius;
        if eps >= CUTOFF {
            return 0.0;
        }
        self.air * (3.0 / std::f32::consts::PI) * (-(eps * eps * eps)).exp()
    }
}
