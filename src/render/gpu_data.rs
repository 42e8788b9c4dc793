//! The structs the GPU renderers share with their WGSL shaders, byte for
//! byte: `#[repr(C)]`, [`bytemuck::Pod`], fields named and ordered as in
//! `shaders/render2d.wgsl`, padded by hand to WGSL's alignment rules (a
//! `vec3<f32>` is aligned to 16 bytes, so a scalar follows each one).
//! The sizes are asserted here; `tests/gpu2d.rs` checks every field's
//! offset against the layout naga computes from the shader.

use bytemuck::{Pod, Zeroable};

/// Per-frame constants of `render2d.wgsl` (a uniform buffer): the bin grid,
/// the view, the look and the sRGB encoding thresholds.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
    /// Lower corner of cell (0, 0, 0) of the [`ShapeIndex`](crate::fields::ShapeIndex).
    pub origin: [f32; 3],
    pub inv_cell: f32,
    /// Cells per axis.
    pub dims: [u32; 3],
    pub droplet_phi_max: f32,
    pub view_min: [f32; 2],
    pub view_max: [f32; 2],
    pub width: u32,
    pub height: u32,
    /// World units per pixel.
    pub pixel: f32,
    /// Half the contour width, in pixels.
    pub half_width: f32,
    /// Index of the first disc in the point buffer (after the skeleton nodes).
    pub disc_base: u32,
    /// Index of the first bubble in the ring buffer (after the concave
    /// rings) or, for solid bubbles, in the blob buffer (after the foam).
    pub bubble_base: u32,
    /// 1 when bubbles are solid blobs (3D fields), 0 for rings (2D).
    pub bubbles_solid: u32,
    /// 0: O() (opposing), 1: max.
    pub bubble_blend: u32,
    pub streak_strength: f32,
    pub streak_opacity: f32,
    /// 1: the streak is drawn over the other layers, 0: under.
    pub streak_over: u32,
    /// Index of the first body member in the point buffer (after the discs;
    /// a member's `reach` holds its weight).
    pub body_base: u32,
    /// The body surface's kernel radius and surface radius
    /// ([`BodyKernel`](crate::fields::body::BodyKernel)).
    pub body_support: f32,
    pub body_radius: f32,
    /// 1 when the frame has a body surface.
    pub body_enabled: u32,
    pub _pad: u32,
    /// Linear-light colours with straight alpha.
    pub background: [f32; 4],
    pub water_fill: [f32; 4],
    pub water_line: [f32; 4],
    pub bubble_fill: [f32; 4],
    pub bubble_line: [f32; 4],
    pub foam_fill: [f32; 4],
    pub foam_line: [f32; 4],
    pub streak_color: [f32; 4],
    /// `srgb_thresholds[n]`: the least linear value the CPU's sRGB encoding
    /// maps to n or more (n = 1..255; entry 0 is unused).
    pub srgb_thresholds: [f32; 256],
}

/// A skeleton node, a tailless droplet's disc, or a body member (its
/// weight in `reach`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Point {
    pub center: [f32; 3],
    pub reach: f32,
}

/// A piece of a droplet's skeleton with its bounding box.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Chunk {
    pub min: [f32; 3],
    pub droplet: u32,
    pub max: [f32; 3],
    pub first_node: u32,
    pub node_count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// A concave particle's or a 2D bubble's ring.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Ring {
    pub center: [f32; 3],
    pub r_e: f32,
    /// Asymmetry: v̂ (zero without motion).
    pub along: [f32; 3],
    pub r_o: f32,
    /// Asymmetry: the perpendicular of v̂ on the upper side.
    pub up: [f32; 3],
    pub phi_min: f32,
    pub phi_max: f32,
    /// Asymmetry: Ψ_offset.
    pub offset: f32,
    /// 1 when the ring has the crest asymmetry of Eq. 7.
    pub asymmetric: u32,
    pub _pad: u32,
}

/// A foam blob or a solid bubble.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Blob {
    pub center: [f32; 3],
    pub radius: f32,
    pub axis: [f32; 3],
    pub k: f32,
    pub phi_max: f32,
    pub stretch: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// A streak source.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct StreakSource {
    pub center: [f32; 3],
    pub air: f32,
    pub axis: [f32; 3],
    pub inv_radius: f32,
    pub stretch: f32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

// WGSL sizes: each a whole number of 16-byte rows (a struct holding a
// vec3 or vec4 is 16-byte aligned, its size rounded up to that).
const _: () = assert!(size_of::<FrameUniforms>() == 1264);
const _: () = assert!(size_of::<Point>() == 16);
const _: () = assert!(size_of::<Chunk>() == 48);
const _: () = assert!(size_of::<Ring>() == 64);
const _: () = assert!(size_of::<Blob>() == 48);
const _: () = assert!(size_of::<StreakSource>() == 48);
