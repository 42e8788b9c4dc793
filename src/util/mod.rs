//! Small pieces every stage uses and none owns: an RGBA image, writing a
//! file atomically, a seeded random number generator, floor and ceil
//! without libm.

pub mod atomic_file;
pub mod rgba_image;
pub mod rounding;
pub mod symmetric3;
pub mod xorshift;

pub use atomic_file::write_atomically;
pub use rgba_image::RgbaImage;
pub use xorshift::XorShift;
