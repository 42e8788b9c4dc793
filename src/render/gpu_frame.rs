//! A frame's primitives and index packed for the shaders (feature `gpu`;
//! no device needed): what `shaders/fields.wgsl` reads, shared by the 2D
//! and the 3D GPU renderer, with the sRGB thresholds (`super::srgb`).

use glam::Vec3;

use super::cpu2d::View2D;
use super::gpu::GpuError;
use super::gpu_data::{self, FrameUniforms};
use super::srgb::srgb_thresholds;
use crate::fields::index::{INDEX_MASK, KIND_SHIFT, Kind};
use crate::fields::shapes::BubbleShape;
use crate::fields::{FrameField, blob::Blob, ring::Ring, streak::StreakSource};
use crate::params::{BubbleBlend, Params, Rgba, StreakPlacement};

// The shader hard-codes the entry packing and the kinds.
const _: () = assert!(KIND_SHIFT == 29 && INDEX_MASK == 0x1fff_ffff);
const _: () = assert!(
    Kind::Droplet as u32 == 0
        && Kind::Concave as u32 == 1
        && Kind::Bubble as u32 == 2
        && Kind::Foam as u32 == 3
        && Kind::Streak as u32 == 4
        && Kind::Disc as u32 == 5
        && Kind::Body as u32 == 6
);

/// A frame's primitives and index, packed for the shader.
pub struct FrameData<'a> {
    pub uniforms: FrameUniforms,
    pub starts: &'a [u32],
    pub entries: &'a [u32],
    pub points: Vec<gpu_data::Point>,
    pub chunks: Vec<gpu_data::Chunk>,
    pub rings: Vec<gpu_data::Ring>,
    pub blobs: Vec<gpu_data::Blob>,
    pub streaks: Vec<gpu_data::StreakSource>,
}

fn linear(c: Rgba) -> [f32; 4] {
    c.to_linear()
}

fn ring(r: &Ring) -> gpu_data::Ring {
    let (along, up, offset) = r
        .asymmetry
        .map_or((Vec3::ZERO, Vec3::ZERO, 0.0), |a| (a.along, a.up, a.offset));
    gpu_data::Ring {
        center: r.center.to_array(),
        r_e: r.profile.r_e,
        along: along.to_array(),
        r_o: r.profile.r_o,
        up: up.to_array(),
        phi_min: r.profile.phi_min,
        phi_max: r.phi_max,
        offset,
        asymmetric: r.asymmetry.is_some() as u32,
        _pad: 0,
    }
}

fn blob(b: &Blob) -> gpu_data::Blob {
    gpu_data::Blob {
        center: b.center.to_array(),
        radius: b.radius,
        axis: b.axis.to_array(),
        k: b.k,
        phi_max: b.phi_max,
        stretch: b.stretch,
        _pad0: 0,
        _pad1: 0,
    }
}

fn streak(s: &StreakSource) -> gpu_data::StreakSource {
    gpu_data::StreakSource {
        center: s.center.to_array(),
        air: s.air,
        axis: s.axis.to_array(),
        inv_radius: s.inv_radius,
        stretch: s.stretch,
        _pad0: 0,
        _pad1: 0,
        _pad2: 0,
    }
}

/// Packs a frame for the shader (no GPU needed).
pub fn pack_frame<'a>(
    field: &'a FrameField,
    params: &Params,
    width: u32,
    height: u32,
    view: View2D,
) -> Result<FrameData<'a>, GpuError> {
    let shapes = &field.shapes;
    let index = &field.index;
    let mut points: Vec<gpu_data::Point> = shapes
        .nodes
        .iter()
        .chain(&shapes.discs)
        .map(|n| gpu_data::Point {
            center: n.center.to_array(),
            reach: n.reach,
        })
        .chain(shapes.body.iter().map(|b| gpu_data::Point {
            center: b.center.to_array(),
            reach: b.weight,
        }))
        .collect();
    let disc_base = shapes.nodes.len() as u32;
    let body_base = disc_base + shapes.discs.len() as u32;
    if points.is_empty() {
        points.push(bytemuck::Zeroable::zeroed());
    }
    let chunks = shapes
        .chunks
        .iter()
        .map(|c| gpu_data::Chunk {
            min: c.min.to_array(),
            droplet: c.droplet,
            max: c.max.to_array(),
            first_node: c.first_node,
            node_count: c.node_count,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        })
        .collect();
    let mut rings: Vec<gpu_data::Ring> = shapes.concave.iter().map(|(_, r)| ring(r)).collect();
    let mut blobs: Vec<gpu_data::Blob> = shapes.foam.iter().map(|(_, b)| blob(b)).collect();
    let solid = shapes
        .bubbles
        .iter()
        .filter(|(_, b)| matches!(b, BubbleShape::Solid(_)))
        .count();
    let bubbles_solid = solid > 0;
    if bubbles_solid && solid < shapes.bubbles.len() {
        return Err(GpuError::Unsupported(
            "a frame mixing ring and solid bubbles".into(),
        ));
    }
    let bubble_base = if bubbles_solid {
        blobs.len()
    } else {
        rings.len()
    } as u32;
    for (_, b) in &shapes.bubbles {
        match b {
            BubbleShape::Ring(r) => rings.push(ring(r)),
            BubbleShape::Solid(b) => blobs.push(blob(b)),
        }
    }
    let streaks = shapes.streak.iter().map(|(_, s)| streak(s)).collect();
    let dims = index.dims();
    let uniforms = FrameUniforms {
        origin: index.origin().to_array(),
        inv_cell: index.inv_cell(),
        dims: [dims.x as u32, dims.y as u32, dims.z as u32],
        droplet_phi_max: shapes.droplet_phi_max,
        view_min: view.min.to_array(),
        view_max: view.max.to_array(),
        width,
        height,
        pixel: view.pixel_size(width, height),
        half_width: 0.5 * params.contour_width,
        disc_base,
        bubble_base,
        bubbles_solid: bubbles_solid as u32,
        bubble_blend: match shapes.bubble_blend {
            BubbleBlend::Opposing => 0,
            BubbleBlend::Max => 1,
        },
        streak_strength: params.streak_strength,
        streak_opacity: params.streak_opacity,
        streak_over: (params.streak_placement == StreakPlacement::Over) as u32,
        body_base,
        body_support: shapes.body_kernel.map_or(0.0, |k| k.support),
        body_radius: shapes.body_kernel.map_or(0.0, |k| k.radius),
        body_enabled: shapes.body_kernel.is_some() as u32,
        premultiply: 0,
        background: linear(params.background),
        water_fill: linear(params.water_fill),
        water_line: linear(params.water_line),
        bubble_fill: linear(params.bubble_fill),
        bubble_line: linear(params.bubble_line),
        foam_fill: linear(params.foam_fill),
        foam_line: linear(params.foam_line),
        streak_color: linear(params.streak_color),
        srgb_thresholds: *srgb_thresholds(),
    };
    Ok(FrameData {
        uniforms,
        starts: index.starts(),
        entries: index.entries(),
        points,
        chunks,
        rings,
        blobs,
        streaks,
    })
}
