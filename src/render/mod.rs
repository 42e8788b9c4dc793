//! Turning a frame's fields into pictures: the CPU 2D renderer and images.

pub mod cpu2d;
pub mod image;

pub use cpu2d::{View2D, render_2d};
pub use image::RgbaImage;
