//! Deterministic randomness for the visual state: a value is a pure hash of
//! (seed, particle id, frame, purpose), so results do not depend on thread
//! count or evaluation order.

use glam::Vec3;

/// What a random number is for (keeps streams independent).
#[derive(Debug, Clone, Copy)]
#[repr(u64)]
pub enum Purpose {
    Jitter = 1,
    FoamLifetime = 2,
    Emitter = 3,
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit hash of the inputs.
pub fn hash(seed: u64, id: i64, frame: usize, purpose: Purpose, salt: u64) -> u64 {
    let mut h = splitmix(seed ^ 0x6B61_6E61_6761_7761);
    h = splitmix(h ^ id as u64);
    h = splitmix(h ^ frame as u64);
    h = splitmix(h ^ (purpose as u64) << 56);
    splitmix(h ^ salt)
}

/// Uniform in [0, 1).
pub fn unit(seed: u64, id: i64, frame: usize, purpose: Purpose, salt: u64) -> f32 {
    (hash(seed, id, frame, purpose, salt) >> 40) as f32 / (1u64 << 24) as f32
}

/// A uniformly distributed direction (in the xy plane for 2D).
pub fn direction(seed: u64, id: i64, frame: usize, planar: bool) -> Vec3 {
    let a = unit(seed, id, frame, Purpose::Jitter, 0) * std::f32::consts::TAU;
    if planar {
        return Vec3::new(a.cos(), a.sin(), 0.0);
    }
    let z = unit(seed, id, frame, Purpose::Jitter, 1) * 2.0 - 1.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * a.cos(), r * a.sin(), z)
}
