//! The structs the GPU renderers share with their WGSL shaders, byte for
//! byte: `#[repr(C)]`, [`bytemuck::Pod`], fields named and ordered as in
//! `shaders/fields.wgsl`, `render2d.wgsl` and `render3d.wgsl`, padded by hand to WGSL's alignment rules (a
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
    /// 1: the output pixels are premultiplied by their alpha (a viewport
    /// texture), 0: straight alpha (images read back).
    pub premultiply: u32,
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

/// Per-image constants of `render3d.wgsl` (a uniform buffer): the camera,
/// the grid, the offsets of the tables packed after the index's cell
/// starts, the body lattice, the air index, the pattern and the style
/// (linear-light colours). Field by field as `View3D` in the shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct View3D {
    pub eye: [f32; 3],
    /// World size of one sample's footprint per unit of ray length.
    pub pixel_angle: f32,
    pub right: [f32; 3],
    /// tan(fov_y / 2).
    pub tan_half: f32,
    pub up: [f32; 3],
    pub aspect: f32,
    pub backward: [f32; 3],
    pub inv_aa: f32,
    pub width: u32,
    pub height: u32,
    pub samples_x: u32,
    pub samples_y: u32,
    pub aa: u32,
    /// Bit l: layer l (water, foam, bubbles) is drawn.
    pub drawn: u32,
    /// Bit l: the eye is inside layer l.
    pub start_inside: u32,
    pub under_water: u32,
    pub grid_min: [f32; 3],
    pub cell: f32,
    pub grid_max: [f32; 3],
    pub spacing: f32,
    pub grid_inv_cell: f32,
    pub cell_class_base: u32,
    pub lattice_slot_base: u32,
    pub lattice_cells_base: u32,
    pub lattice_n: u32,
    pub lattice_slots: u32,
    pub lattice_bound_base: u32,
    pub lattice_spacing: f32,
    pub body_lattice: u32,
    pub air_base: u32,
    pub air_starts_base: u32,
    pub air_state_base: u32,
    pub air_count: u32,
    pub lattice_sheet_bridge: f32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub air_origin: [f32; 3],
    pub air_inv_cell: f32,
    pub air_dims: [u32; 3],
    pub air_reach: f32,
    pub pattern_up: [f32; 3],
    pub pattern_ce: f32,
    pub pattern_e1: [f32; 3],
    pub pattern_tolerance: f32,
    pub pattern_e2: [f32; 3],
    pub crest_falloff: f32,
    pub band_axis: [f32; 3],
    pub band_frequency: f32,
    pub pattern_weights: [f32; 3],
    pub hard_cutoff: u32,
    pub pattern_water: [f32; 3],
    pub pattern: u32,
    pub crest_colour: [f32; 3],
    pub ambient: f32,
    pub wall_a: [f32; 3],
    pub specular: f32,
    pub wall_b: [f32; 3],
    pub shininess: f32,
    pub light: [f32; 3],
    pub toon_bands: u32,
    pub water: [f32; 3],
    pub bubble_opacity: f32,
    pub foam: [f32; 3],
    /// Half the silhouette width, in samples.
    pub half_width: f32,
    pub bubble: [f32; 3],
    pub depth_jump: f32,
    pub background: [f32; 4],
    pub water_line: [f32; 4],
    pub foam_line: [f32; 4],
    pub silhouettes: u32,
    pub _pad3: u32,
    pub _pad4: u32,
    pub _pad5: u32,
}

/// One ray's result before the silhouettes (`SampleOut` in `render3d.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct SampleOut {
    /// Premultiplied linear RGBA / 4 as four 16-bit fractions (`pack2x16unorm`).
    pub colour: [u32; 2],
    pub depth: f32,
    pub surface: u32,
}

// WGSL sizes: each a whole number of 16-byte rows (a struct holding a
// vec3 or vec4 is 16-byte aligned, its size rounded up to that).
const _: () = assert!(size_of::<FrameUniforms>() == 1264);
const _: () = assert!(size_of::<Point>() == 16);
const _: () = assert!(size_of::<Chunk>() == 48);
const _: () = assert!(size_of::<Ring>() == 64);
const _: () = assert!(size_of::<Blob>() == 48);
const _: () = assert!(size_of::<StreakSource>() == 48);
const _: () = assert!(size_of::<View3D>() == 496);
const _: () = assert!(size_of::<SampleOut>() == 16);
