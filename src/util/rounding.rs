//! ⌊v⌋ and ⌈v⌉ as integers without a call to the C library: on x86-64
//! without SSE 4.1 (Rust's default target) `f32::floor` and `f32::ceil` are
//! calls to `floorf` and `ceilf`. Used where a cell or span is looked up
//! per point: the closing's splat, the index's row spans, the neighbour
//! grid and the body lattice (a 953K-particle 3D frame spent 2–5% of its
//! time in those calls; its time did not measurably change, 19.3 s for
//! three frames either way).
//! Each gives what `v.floor() as T` (`v.ceil() as T`) gives: the same
//! integer for every finite `v`, saturated at the type's bounds, and 0
//! for NaN.

/// ⌊v⌋ as an i64.
#[inline]
pub fn floor_i64(v: f32) -> i64 {
    let i = v as i64;
    i.saturating_sub(i64::from((i as f32) > v))
}

/// ⌈v⌉ as an i64.
#[inline]
pub fn ceil_i64(v: f32) -> i64 {
    let i = v as i64;
    i.saturating_add(i64::from((i as f32) < v))
}

/// ⌊v⌋ as an i32.
#[inline]
pub fn floor_i32(v: f32) -> i32 {
    floor_i64(v).clamp(i32::MIN.into(), i32::MAX.into()) as i32
}

/// ⌈v⌉ as an i32.
#[inline]
pub fn ceil_i32(v: f32) -> i32 {
    ceil_i64(v).clamp(i32::MIN.into(), i32::MAX.into()) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn they_are_floor_and_ceil() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999_999_8,
            -2.999_999_8,
            16_777_217.0,
            -16_777_217.0,
            3.0e9,
            -3.0e9,
            1.0e20,
            -1.0e20,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut rng = crate::util::XorShift::new(2);
        values.extend((0..10_000).map(|_| rng.range(-1.0e4, 1.0e4)));
        for v in values {
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
            assert_eq!(ceil_i64(v), v.ceil() as i64, "{v}");
            assert_eq!(floor_i32(v), v.floor() as i32, "{v}");
            assert_eq!(ceil_i32(v), v.ceil() as i32, "{v}");
        }
    }
}
