//! Combining particle fields (paper §5.1, Eq. 13–14). Each operator works
//! on (value, gradient) pairs so that contours can be drawn from the
//! combined gradient.

use glam::Vec3;

/// A field value with its gradient.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub value: f32,
    pub gradient: Vec3,
}

impl Sample {
    pub const ZERO: Sample = Sample {
        value: 0.0,
        gradient: Vec3::ZERO,
    };
    pub fn new(value: f32, gradient: Vec3) -> Self {
        Self { value, gradient }
    }
}

/// Σ: a smooth union (droplets).
#[inline]
pub fn sum(a: Sample, b: Sample) -> Sample {
    Sample {
        value: a.value + b.value,
        gradient: a.gradient + b.gradient,
    }
}

/// max*: the contribution of largest magnitude (concave particles: the
/// strongest carving or the highest lip wins).
#[inline]
pub fn max_star(a: Sample, b: Sample) -> Sample {
    if a.value.abs() > b.value.abs() { a } else { b }
}

/// max: a sharp union (foam, or bubbles by choice).
#[inline]
pub fn max(a: Sample, b: Sample) -> Sample {
    if a.value >= b.value { a } else { b }
}

/// O(): add where the gradients oppose (∇a·∇b ≤ 0, the gap between two
/// bubbles), else max — smooth where bubbles meet, sharp elsewhere.
#[inline]
pub fn opposing(a: Sample, b: Sample) -> Sample {
    if a.gradient.dot(b.gradient) <= 0.0 {
        sum(a, b)
    } else {
        max(a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: f32, g: [f32; 3]) -> Sample {
        Sample::new(v, Vec3::from_array(g))
    }

    #[test]
    fn identities() {
        let a = s(0.7, [1.0, 0.0, 0.0]);
        let b = s(-0.9, [0.0, 1.0, 0.0]);
        let z = Sample::ZERO;
        // The zero field is neutral for sum, max* and (for non-negative fields) max.
        assert_eq!(sum(a, z), a);
        assert_eq!(max_star(a, z), a);
        assert_eq!(max_star(z, b), b);
        assert_eq!(max(a, z), a);
        // max* keeps the larger magnitude, negative or not; it is symmetric.
        assert_eq!(max_star(a, b), b);
        assert_eq!(max_star(b, a), b);
        // max is idempotent and commutative.
        assert_eq!(max(a, a), a);
        assert_eq!(max(a, b), max(b, a));
        // O adds when gradients oppose or are orthogonal, maxes when they agree.
        let left = s(0.4, [-1.0, 0.0, 0.0]);
        let right = s(0.3, [1.0, 0.0, 0.0]);
        assert!((opposing(left, right).value - 0.7).abs() < 1e-6);
        let same = s(0.3, [-0.5, 0.1, 0.0]);
        assert_eq!(opposing(left, same), left);
        assert_eq!(opposing(a, z).value, a.value);
    }
}
