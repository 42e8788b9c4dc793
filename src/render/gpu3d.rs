//! The GPU 3D renderer (DESIGN.md §7): wgpu compute passes,
//! `shaders/render3d.wgsl` after the shared `shaders/fields.wgsl`, the twin
//! of the CPU ray caster ([`CpuRenderer`](super::CpuRenderer) given a 3D
//! camera). The CPU path is the reference; `tests/gpu3d.rs` renders the
//! same frames on both and compares them (per channel within 4 levels on
//! 99% of the pixels).
//!
//! # Design
//!
//! - **What is uploaded.** The frame's primitives and index as the 2D
//!   renderer uploads them ([`gpu_frame::pack_frame`](super::gpu_frame::pack_frame)), and, packed into the
//!   same buffers so one pass binds no more than WebGPU's 8 storage
//!   buffers: after the index's cell starts, per cell its [`CellKind`] and
//!   its body-lattice slot, the cells of the slots, and the air index (cell
//!   starts, each particle's index and state); after the points, the air
//!   index's particles (position, air) in cell order.
//! - **Acceleration: the body lattice and the index cells, measured
//!   against the CPU's bricks.** On the CPU most of a 3D frame is building
//!   the bricks rays enter (on demand, behind the first surface never); a
//!   GPU cannot build on demand, and building every brick of a 190K frame
//!   (some 20K cells × 729 samples × 3 layers) costs more memory and work
//!   than the rays it saves. What the bricks are mostly for — the body
//!   surface, which gathers some 30 of the ~125 members listed per cell —
//!   the lattice does at a fraction: it is built for every cell with
//!   members, one invocation per point, and bounded per cell
//!   ([`BodyLattice::cell_bound`](super::body_lattice::BodyLattice::cell_bound)
//!   and its lower twin). A ray then jumps over empty cells and over cells
//!   of members only whose bound keeps the water on the ray's side (a
//!   body's halo, 4 R thick; its inside for rays under water), and
//!   elsewhere asks the field itself every half grid spacing — the body
//!   from the lattice, the other primitives exactly: the value the CPU's
//!   refinement uses, so both find the same crossings, and refine them the
//!   same way (bisection to a quarter of the pixel's footprint, a secant
//!   step, the exact gradient for the normal).
//! - **Buffers kept between frames.** The uniforms, the nine storage
//!   buffers and the read-back live as long as the renderer ([`KeptFrame`],
//!   behind a mutex: one renderer serves every thread), each sized from
//!   the Rust twin of its WGSL struct ([`gpu_data`], held to the shader's
//!   layout by `tests/gpu2d.rs`) and grown to the next power of two only
//!   when a frame needs more; the four bind groups are made again only
//!   then. Scrubbing a sequence allocates nothing per frame once its
//!   largest frame has been drawn.
//! - **Passes.** `body_lattice`, `lattice_bounds`, `trace_samples` (one
//!   invocation per sample: march, shade, store the premultiplied colour as
//!   halves, the depth and the surface), `finish` (per pixel: silhouettes
//!   from the samples' surface and depth jumps, the average of its
//!   antialias² samples, the CPU's exact sRGB encoding).
//! - **Output.** [`GpuRenderer3D`] is a [`FrameRenderer`] for requests of
//!   a 3D camera (a 2D view is a [`GpuFailure`]): it reads the pixels back
//!   (export, tests), or leaves them in a texture on the device when the
//!   request asks ([`RenderRequest::on_device`]), for a viewport that draws
//!   it as it is.
//! - With no GPU, Mesa's lavapipe runs it on the CPU: a correctness path
//!   there, not a fast one.

use std::sync::{Arc, Mutex};

use glam::Vec3;

use super::body_lattice::lattice_intervals;
use super::camera::Camera;
use super::cpu2d::View2D;
use super::cpu3d::{Setup, Style};
use super::gpu::{
    AdapterPreference, GpuError, GpuImage, KeptBuffer, open_renderer, pixels_texture, pop_scope,
    read_mapped,
};
use super::gpu_data::{self, View3D};
use super::gpu_frame;
use super::grid3d::{
    BODY_LATTICE_SPACING, CellKind, cell_kind, empty_distances, intervals_per_cell,
};
use super::pattern::{AirIndex, horizontal_axes};
use super::request::{
    FrameRenderer, FrameView, GpuFailure, RenderFailure, RenderOutput, RenderRequest,
};
use crate::fields::{FrameField, ShapeIndex};
use crate::params::Params;
use crate::util::RgbaImage;

/// The WGSL source of the 3D renderer: the shared fields, then the 3D passes.
pub const SHADER: &str = concat!(
    include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/fields.wgsl")),
    include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/shaders/render3d.wgsl"
    ))
);

/// Samples per workgroup side of the trace and finish passes.
const WORKGROUP: u32 = 8;
/// Invocations per workgroup of the lattice passes.
const LINEAR_GROUP: u32 = 64;
const NONE: u32 = u32::MAX;
/// vec4s a body-lattice point takes: its sums and its sheet frame
/// (`body_lattice::LatticePoint`).
const LATTICE_POINT_VEC4S: usize = 2;

/// The storage buffers, in the order of [`GpuRenderer3D::buffer_sizes`]:
/// the frame's tables and shapes (uploaded), then the body lattice, the
/// samples and the pixels (written on the device).
const STORAGE: [&str; 9] = [
    "index tables",
    "index entries",
    "points",
    "droplet chunks",
    "rings",
    "blobs",
    "body lattice",
    "samples",
    "pixels",
];

/// The air index as the shader reads it: particles sorted by cell.
struct AirGrid {
    origin: Vec3,
    inv_cell: f32,
    dims: [u32; 3],
    /// Per cell (x fastest) its first particle, then the count.
    starts: Vec<u32>,
    /// (position, air) in cell order.
    points: Vec<gpu_data::Point>,
    /// Per particle in cell order: index << 3 | state.
    states: Vec<u32>,
}

impl AirGrid {
    /// Cells at least the kernel support wide, so the 27 cells around a
    /// point hold every particle within reach; at most about 4 cells a
    /// particle (wider cells for sparse frames).
    fn new(air: &AirIndex) -> Self {
        let (positions, states, amounts) = air.particles();
        let (reach, _, _) = air.settings();
        if positions.is_empty() {
            return Self {
                origin: Vec3::ZERO,
                inv_cell: 1.0,
                dims: [1, 1, 1],
                starts: vec![0, 0],
                points: Vec::new(),
                states: Vec::new(),
            };
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let extent = (hi - lo).max(Vec3::splat(1e-6));
        let budget = (4 * positions.len() + 64) as f32;
        let mut cell = reach.max(1e-9);
        let dims_for = |cell: f32| (extent / cell).floor().as_uvec3() + 1;
        while {
            let d = dims_for(cell);
            (d.x as f32) * (d.y as f32) * (d.z as f32) > budget
        } {
            cell *= 1.5;
        }
        let d = dims_for(cell);
        let inv_cell = 1.0 / cell;
        let flat = |p: Vec3| {
            let c = ((p - lo) * inv_cell).floor().as_uvec3().min(d - 1);
            ((c.z * d.y + c.y) * d.x + c.x) as usize
        };
        let cells = (d.x * d.y * d.z) as usize;
        let mut starts = vec![0u32; cells + 1];
        for p in positions {
            starts[flat(*p) + 1] += 1;
        }
        for i in 0..cells {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut points = vec![bytemuck::Zeroable::zeroed(); positions.len()];
        let mut packed = vec![0u32; positions.len()];
        for (i, p) in positions.iter().enumerate() {
            let c = flat(*p);
            let r = fill[c] as usize;
            fill[c] += 1;
            points[r] = gpu_data::Point {
                center: p.to_array(),
                reach: amounts[i],
            };
            packed[r] = ((i as u32) << 3) | states[i] as u32;
        }
        Self {
            origin: lo,
            inv_cell,
            dims: d.to_array(),
            starts,
            points,
            states: packed,
        }
    }
}

/// A 3D frame packed for the shader (no GPU needed).
pub struct FrameData3D {
    pub frame: gpu_data::FrameUniforms,
    pub view: View3D,
    /// The index's cell starts, then the tables `view` points into.
    pub tables: Vec<u32>,
    pub entries: Vec<u32>,
    /// Skeleton nodes, discs, body members, then the air index's particles.
    pub points: Vec<gpu_data::Point>,
    pub chunks: Vec<gpu_data::Chunk>,
    pub rings: Vec<gpu_data::Ring>,
    pub blobs: Vec<gpu_data::Blob>,
    /// vec4s of the body lattice: blocks, then one bound per slot.
    pub lattice_len: usize,
}

/// Packs a 3D frame seen by `camera` for the shader (DESIGN.md §7, the 3D
/// fast path), in phases: the 2D renderer's buffers, the index cells'
/// tables ([`CellTables`]), the air index ([`AirTables`]), then the view's
/// uniforms ([`view_3d`]).
pub fn pack_frame_3d(
    field: &FrameField,
    air: &AirIndex,
    params: &Params,
    camera: &Camera,
    width: u32,
    height: u32,
) -> Result<FrameData3D, GpuError> {
    let setup = Setup::new(field, params, camera, width, height);
    let style = Style::new(params, field.radius);
    let flat = gpu_frame::pack_frame(
        field,
        params,
        width,
        height,
        View2D {
            min: glam::Vec2::ZERO,
            max: glam::Vec2::ONE,
        },
    )?;
    let mut tables: Vec<u32> = flat.starts.to_vec();
    let cells = CellTables::pack(field, &setup, &mut tables);
    let mut points = flat.points;
    let air_tables = AirTables::pack(air, &mut tables, &mut points);
    let view = view_3d(
        &setup,
        &style,
        params,
        camera,
        (width, height),
        &cells,
        &air_tables,
    );
    Ok(FrameData3D {
        frame: flat.uniforms,
        view,
        tables,
        entries: flat.entries.to_vec(),
        points,
        chunks: flat.chunks,
        rings: flat.rings,
        blobs: flat.blobs,
        lattice_len: cells.lattice_len,
    })
}

/// Where the index cells' tables lie in `tables`, and the grid they
/// describe: per cell its [`CellKind`] (with the distance to the nearest
/// cell that is not empty), per cell its body-lattice slot, and the cells
/// of the slots.
struct CellTables {
    origin: Vec3,
    cell: f32,
    grid_max: Vec3,
    /// The march's step: the cell over the intervals per cell.
    spacing: f32,
    has_lattice: bool,
    /// Lattice intervals per cell side.
    lattice_n: usize,
    lattice_slots: usize,
    /// Lattice points per slot, (n + 1)³.
    block: usize,
    /// vec4s of the body lattice: blocks, then one bound per slot.
    lattice_len: usize,
    /// The body kernel's sheet bridge (0: no sheet frames).
    sheet_bridge: f32,
    cell_class_base: u32,
    lattice_slot_base: u32,
    lattice_cells_base: u32,
}

impl CellTables {
    /// Appends the cells' tables to `tables` (after the index's cell starts).
    fn pack(field: &FrameField, setup: &Setup, tables: &mut Vec<u32>) -> Self {
        let index = &field.index;
        let cell = index.cell_size();
        let n = intervals_per_cell(cell, setup.grid_spacing);
        let spacing = cell / n as f32;
        let has_lattice = field.shapes.body_kernel.is_some() && !field.shapes.body.is_empty();
        let lattice_n = field.shapes.body_kernel.as_ref().map_or(1, |kernel| {
            lattice_intervals(cell, BODY_LATTICE_SPACING * cell / n as f32, kernel)
        });
        let lists: Vec<&[u32]> = index.cell_lists().collect();
        let cell_class_base = tables.len() as u32;
        let kinds: Vec<u32> = lists
            .iter()
            .map(|list| match cell_kind(list, setup.drawn) {
                CellKind::Empty => 0,
                CellKind::Exact => 1,
                CellKind::Bricked { body_only } if body_only && has_lattice => 3,
                CellKind::Bricked { .. } => 2,
            })
            .collect();
        // The kind in the low byte, the distance to the nearest cell that is
        // not empty above it.
        let reach = empty_distances(&kinds, index.dims(), |k| k == 0);
        tables.extend(
            kinds
                .iter()
                .zip(&reach)
                .map(|(&kind, &reach)| kind | (reach as u32) << 8),
        );
        let lattice_slot_base = tables.len() as u32;
        let mut lattice_cells = Vec::new();
        for (flat_index, list) in lists.iter().enumerate() {
            if has_lattice && !ShapeIndex::body_entries(list).is_empty() {
                tables.push(lattice_cells.len() as u32);
                lattice_cells.push(flat_index as u32);
            } else {
                tables.push(NONE);
            }
        }
        let lattice_cells_base = tables.len() as u32;
        let lattice_slots = lattice_cells.len();
        tables.extend(&lattice_cells);
        let m = lattice_n + 1;
        let block = m * m * m;
        let origin = index.origin();
        Self {
            origin,
            cell,
            grid_max: origin + index.dims().as_vec3() * cell,
            spacing,
            has_lattice,
            lattice_n,
            lattice_slots,
            block,
            lattice_len: lattice_slots * block * LATTICE_POINT_VEC4S + lattice_slots,
            sheet_bridge: field.shapes.body_kernel.map_or(0.0, |k| k.sheet_bridge),
            cell_class_base,
            lattice_slot_base,
            lattice_cells_base,
        }
    }
}

/// Where the air index lies: its cell starts and its particles' states in
/// `tables`, its particles in `points`; and its settings.
struct AirTables {
    reach: f32,
    weights: [f32; 3],
    origin: Vec3,
    inv_cell: f32,
    dims: [u32; 3],
    count: u32,
    starts_base: u32,
    state_base: u32,
    points_base: u32,
}

impl AirTables {
    /// Appends the air index, sorted by cell ([`AirGrid`]), to `tables`
    /// and `points`.
    fn pack(air: &AirIndex, tables: &mut Vec<u32>, points: &mut Vec<gpu_data::Point>) -> Self {
        let grid = AirGrid::new(air);
        let starts_base = tables.len() as u32;
        tables.extend(&grid.starts);
        let state_base = tables.len() as u32;
        tables.extend(&grid.states);
        let points_base = points.len() as u32;
        points.extend(&grid.points);
        let (reach, _, weights) = air.settings();
        Self {
            reach,
            weights,
            origin: grid.origin,
            inv_cell: grid.inv_cell,
            dims: grid.dims,
            count: grid.points.len() as u32,
            starts_base,
            state_base,
            points_base,
        }
    }
}

/// The view's uniforms: the camera, the sampling, the grid and lattice,
/// the air index, the surface pattern (DESIGN.md §7, section 5.3 of the
/// paper) and the style.
fn view_3d(
    setup: &Setup,
    style: &Style,
    params: &Params,
    camera: &Camera,
    (width, height): (u32, u32),
    cells: &CellTables,
    air_tables: &AirTables,
) -> View3D {
    let (right, up, backward) = camera.axes();
    let pattern = style.pattern;
    let (e1, e2) = horizontal_axes(pattern.map_or(Vec3::Y, |p| p.up));
    let bit = |l: [bool; 3]| l[0] as u32 | (l[1] as u32) << 1 | (l[2] as u32) << 2;
    let drawn = [setup.drawn.water, setup.drawn.foam, setup.drawn.bubbles];
    View3D {
        eye: camera.eye().to_array(),
        pixel_angle: setup.pixel_angle,
        right: right.to_array(),
        tan_half: (0.5 * camera.fov_y_deg.to_radians()).tan(),
        up: up.to_array(),
        aspect: width as f32 / height.max(1) as f32,
        backward: backward.to_array(),
        inv_aa: 1.0 / setup.aa as f32,
        width,
        height,
        samples_x: setup.samples.0 as u32,
        samples_y: setup.samples.1 as u32,
        aa: setup.aa,
        drawn: bit(drawn),
        start_inside: bit(setup.start_inside),
        under_water: setup.under_water as u32,
        grid_min: cells.origin.to_array(),
        cell: cells.cell,
        grid_max: cells.grid_max.to_array(),
        spacing: cells.spacing,
        grid_inv_cell: 1.0 / cells.cell,
        cell_class_base: cells.cell_class_base,
        lattice_slot_base: cells.lattice_slot_base,
        lattice_cells_base: cells.lattice_cells_base,
        lattice_n: cells.lattice_n as u32,
        lattice_slots: cells.lattice_slots as u32,
        lattice_bound_base: (cells.lattice_slots * cells.block * LATTICE_POINT_VEC4S) as u32,
        lattice_spacing: cells.cell / cells.lattice_n as f32,
        body_lattice: cells.has_lattice as u32,
        air_base: air_tables.points_base,
        air_starts_base: air_tables.starts_base,
        air_state_base: air_tables.state_base,
        air_count: air_tables.count,
        lattice_sheet_bridge: cells.sheet_bridge,
        _pad1: 0,
        _pad2: 0,
        air_origin: air_tables.origin.to_array(),
        air_inv_cell: air_tables.inv_cell,
        air_dims: air_tables.dims,
        air_reach: air_tables.reach,
        pattern_up: pattern.map_or(Vec3::Y, |p| p.up).to_array(),
        pattern_ce: pattern.map_or(0.0, |p| p.ce),
        pattern_e1: e1.to_array(),
        pattern_tolerance: pattern.map_or(0.0, |p| p.tolerance),
        pattern_e2: e2.to_array(),
        crest_falloff: pattern.map_or(1.0, |p| p.crest_falloff),
        band_axis: pattern.map_or(Vec3::Z, |p| p.band_axis).to_array(),
        band_frequency: pattern.map_or(0.0, |p| p.band_frequency),
        pattern_weights: air_tables.weights,
        hard_cutoff: pattern.is_some_and(|p| p.hard_cutoff) as u32,
        pattern_water: pattern.map_or(style.water, |p| p.water),
        pattern: pattern.is_some() as u32,
        crest_colour: pattern.map_or(style.water, |p| p.crest),
        ambient: style.ambient,
        wall_a: pattern.map_or(style.water, |p| p.wall_a),
        specular: style.specular,
        wall_b: pattern.map_or(style.water, |p| p.wall_b),
        shininess: style.shininess,
        light: style.light.to_array(),
        toon_bands: style.toon_bands,
        water: style.water,
        bubble_opacity: style.bubble_opacity,
        foam: style.foam,
        half_width: if params.silhouettes {
            setup.half_width
        } else {
            0.0
        },
        bubble: style.bubble,
        depth_jump: setup.depth_jump,
        background: style.background,
        water_line: style.lines[0],
        foam_line: style.lines[1],
        silhouettes: params.silhouettes as u32,
        _pad3: 0,
        _pad4: 0,
        _pad5: 0,
    }
}

/// The GPU 3D renderer: a device and its four compute pipelines. Create it
/// once; [`FrameRenderer::render`] each frame.
pub struct GpuRenderer3D {
    device: wgpu::Device,
    queue: wgpu::Queue,
    lattice: wgpu::ComputePipeline,
    bounds: wgpu::ComputePipeline,
    trace: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
    adapter: Option<wgpu::AdapterInfo>,
    /// The buffers and bind groups kept between frames; held while a frame
    /// is uploaded, drawn and read back, so one renderer serves every
    /// thread.
    kept: Mutex<KeptFrame>,
}

impl GpuRenderer3D {
    /// Opens the default adapter (honouring `WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME` and `WGPU_POWER_PREF`) and builds the pipelines.
    pub fn new() -> Result<Self, GpuError> {
        Self::with_preference(AdapterPreference::Default)
    }

    /// Like [`new`](Self::new), choosing the adapter by `preference`.
    pub fn with_preference(preference: AdapterPreference) -> Result<Self, GpuError> {
        let (mut renderer, info) = open_renderer(preference, "kanagawa gpu3d", Self::from_device)?;
        renderer.adapter = Some(info);
        Ok(renderer)
    }

    /// Builds the renderer on an existing device (for example eframe's).
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue) -> Result<Self, GpuError> {
        let limits = device.limits();
        if limits.max_storage_buffers_per_shader_stage < 8
            || limits.max_compute_invocations_per_workgroup < LINEAR_GROUP
            || limits.max_compute_workgroup_size_x < LINEAR_GROUP
            || limits.max_compute_workgroup_size_y < WORKGROUP
        {
            return Err(GpuError::Unsupported(format!(
                "the device's limits are too low for the 3D compute renderer \
                 ({} storage buffers per stage, {} invocations per workgroup; it needs 8 and {})",
                limits.max_storage_buffers_per_shader_stage,
                limits.max_compute_invocations_per_workgroup,
                LINEAR_GROUP
            )));
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render3d.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let (lattice, bounds, trace, finish) = (
            pipeline("body_lattice"),
            pipeline("lattice_bounds"),
            pipeline("trace_samples"),
            pipeline("finish"),
        );
        pop_scope(scope)?;
        Ok(Self {
            device,
            queue,
            lattice,
            bounds,
            trace,
            finish,
            adapter: None,
            kept: Mutex::new(KeptFrame::default()),
        })
    }

    /// The adapter this renderer opened (None when given a device).
    pub fn adapter_info(&self) -> Option<&wgpu::AdapterInfo> {
        self.adapter.as_ref()
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Renders a frame's fields as seen by `camera`, as the CPU ray caster
    /// does, and reads the image back.
    fn read_back(
        &self,
        field: &FrameField,
        air: &AirIndex,
        params: &Params,
        camera: &Camera,
        (width, height): (u32, u32),
    ) -> Result<RgbaImage, GpuError> {
        if width == 0 || height == 0 {
            return Ok(RgbaImage::new(width, height));
        }
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.encode(
            &mut kept,
            field,
            air,
            params,
            camera,
            (width, height),
            false,
        )?;
        let bytes = width as u64 * height as u64 * 4;
        let usage = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let limit = self.device.limits().max_buffer_size;
        let device = &self.device;
        KeptBuffer::ensure(
            &mut kept.readback,
            device,
            "render3d read-back",
            usage,
            (bytes, limit),
        );
        let readback = &kept.readback.as_ref().expect("ensured above").buffer;
        encoder.copy_buffer_to_buffer(kept.buffer(8), 0, readback, 0, bytes);
        self.queue.submit([encoder.finish()]);
        pop_scope(scope)?;
        let mut image = RgbaImage::new(width, height);
        read_mapped(&self.device, readback, bytes, |b| {
            image.pixels.copy_from_slice(b)
        })?;
        Ok(image)
    }

    /// Like [`read_back`](Self::read_back), leaving the image in a texture
    /// on the device (no read-back): what a viewport on the same device
    /// draws, its colours premultiplied by alpha as egui expects.
    fn to_texture(
        &self,
        field: &FrameField,
        air: &AirIndex,
        params: &Params,
        camera: &Camera,
        (width, height): (u32, u32),
    ) -> Result<GpuImage, GpuError> {
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let (width, height) = (width.max(1), height.max(1));
        let mut encoder =
            self.encode(&mut kept, field, air, params, camera, (width, height), true)?;
        let pixels = kept.buffer(8);
        let texture = pixels_texture(&self.device, &mut encoder, pixels, width, height);
        self.queue.submit([encoder.finish()]);
        pop_scope(scope)?;
        Ok(GpuImage {
            texture,
            width,
            height,
        })
    }

    /// Records the four passes (DESIGN.md §7, the 3D fast path); returns
    /// the encoder, the image in `kept`'s pixel buffer (premultiplied by
    /// alpha when asked: what egui expects of a texture). In phases: the
    /// frame packed ([`pack_frame_3d`]), its sizes checked against the
    /// device's limits, the kept buffers grown where they must be and the
    /// frame uploaded, the passes recorded.
    #[allow(clippy::too_many_arguments)]
    fn encode(
        &self,
        kept: &mut KeptFrame,
        field: &FrameField,
        air: &AirIndex,
        params: &Params,
        camera: &Camera,
        (width, height): (u32, u32),
        premultiply: bool,
    ) -> Result<wgpu::CommandEncoder, GpuError> {
        let mut data = pack_frame_3d(field, air, params, camera, width, height)?;
        data.frame.premultiply = premultiply as u32;
        let (sizes, limit) = self.buffer_sizes(&data, (width, height))?;
        self.upload(kept, &data, (&sizes, limit));
        let groups = kept.groups.as_ref().expect("made by upload");
        self.record_passes(&data, groups, (width, height))
    }

    /// The storage buffers' sizes in [`STORAGE`] order, from the shader
    /// structs' Rust twins ([`gpu_data`], whose layouts `tests/gpu2d.rs`
    /// holds to the WGSL), each within the device's limit (returned too),
    /// as is the trace pass's workgroup grid.
    fn buffer_sizes(
        &self,
        data: &FrameData3D,
        (width, height): (u32, u32),
    ) -> Result<([u64; 9], u64), GpuError> {
        let limits = self.device.limits();
        let limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let samples = data.view.samples_x as u64 * data.view.samples_y as u64;
        let max_groups = limits.max_compute_workgroups_per_dimension;
        if data.view.samples_x.div_ceil(WORKGROUP) > max_groups
            || data.view.samples_y.div_ceil(WORKGROUP) > max_groups
        {
            return Err(GpuError::ImageTooLarge { width, height });
        }
        let bytes = |count: u64, element: usize| count * element as u64;
        let sizes = [
            bytes(data.tables.len() as u64, size_of::<u32>()),
            bytes(data.entries.len() as u64, size_of::<u32>()),
            bytes(data.points.len() as u64, size_of::<gpu_data::Point>()),
            bytes(data.chunks.len() as u64, size_of::<gpu_data::Chunk>()),
            bytes(data.rings.len() as u64, size_of::<gpu_data::Ring>()),
            bytes(data.blobs.len() as u64, size_of::<gpu_data::Blob>()),
            bytes(data.lattice_len as u64, size_of::<[f32; 4]>()),
            bytes(samples, size_of::<gpu_data::SampleOut>()),
            bytes(width as u64 * height as u64, size_of::<u32>()),
        ];
        for (&what, &bytes) in STORAGE.iter().zip(&sizes) {
            if bytes > limit {
                return Err(GpuError::BufferTooLarge { what, bytes, limit });
            }
        }
        Ok((sizes, limit))
    }

    /// Writes the frame into the kept buffers: the uniforms, and the
    /// storage buffers in [`STORAGE`] order, each grown first where the
    /// frame needs more than it holds (the lattice, the samples and the
    /// pixels are written on the device; the pixels are copied out). The
    /// bind groups are made again when a buffer was.
    fn upload(&self, kept: &mut KeptFrame, data: &FrameData3D, (sizes, limit): (&[u64; 9], u64)) {
        let device = &self.device;
        let uniforms = kept.uniforms.get_or_insert_with(|| {
            let uniform = |label: &str, size: usize| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: size as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            };
            (
                uniform("render3d frame", size_of::<gpu_data::FrameUniforms>()),
                uniform("render3d view", size_of::<View3D>()),
            )
        });
        self.queue
            .write_buffer(&uniforms.0, 0, bytemuck::bytes_of(&data.frame));
        self.queue
            .write_buffer(&uniforms.1, 0, bytemuck::bytes_of(&data.view));
        let contents: [&[u8]; 9] = [
            bytemuck::cast_slice(&data.tables),
            bytemuck::cast_slice(&data.entries),
            bytemuck::cast_slice(&data.points),
            bytemuck::cast_slice(&data.chunks),
            bytemuck::cast_slice(&data.rings),
            bytemuck::cast_slice(&data.blobs),
            &[],
            &[],
            &[],
        ];
        let mut grown = false;
        for (k, (slot, &needed)) in kept.storage.iter_mut().zip(sizes).enumerate() {
            let copied_out = if k == 8 {
                wgpu::BufferUsages::COPY_SRC
            } else {
                wgpu::BufferUsages::empty()
            };
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | copied_out;
            grown |= KeptBuffer::ensure(slot, device, STORAGE[k], usage, (needed, limit));
        }
        for (k, bytes) in contents.iter().enumerate() {
            if !bytes.is_empty() {
                self.queue.write_buffer(kept.buffer(k), 0, bytes);
            }
        }
        if grown || kept.groups.is_none() {
            kept.groups = Some(self.bind_groups(kept));
        }
    }

    /// The bind groups of the four passes over the kept buffers, in pass
    /// order.
    fn bind_groups(&self, kept: &KeptFrame) -> [wgpu::BindGroup; 4] {
        let (frame, view) = kept.uniforms.as_ref().expect("made by upload");
        let [
            tables,
            entries,
            points,
            chunks,
            rings,
            blobs,
            lattice,
            samples,
            pixels,
        ] = std::array::from_fn(|k| kept.buffer(k));
        let bind = |pipeline: &wgpu::ComputePipeline, bindings: &[(u32, &wgpu::Buffer)]| {
            let entries: Vec<wgpu::BindGroupEntry> = bindings
                .iter()
                .map(|&(binding, buffer)| wgpu::BindGroupEntry {
                    binding,
                    resource: buffer.as_entire_binding(),
                })
                .collect();
            self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &pipeline.get_bind_group_layout(0),
                entries: &entries,
            })
        };
        let lattice_group = bind(
            &self.lattice,
            &[
                (0, frame),
                (1, tables),
                (2, entries),
                (3, points),
                (9, view),
                (12, lattice),
            ],
        );
        let bounds_group = bind(&self.bounds, &[(0, frame), (9, view), (12, lattice)]);
        let trace_group = bind(
            &self.trace,
            &[
                (0, frame),
                (1, tables),
                (2, entries),
                (3, points),
                (4, chunks),
                (5, rings),
                (6, blobs),
                (7, lattice),
                (8, samples),
                (9, view),
            ],
        );
        let finish_group = bind(
            &self.finish,
            &[(0, frame), (9, view), (10, samples), (11, pixels)],
        );
        [lattice_group, bounds_group, trace_group, finish_group]
    }

    /// Records the passes: the body lattice and its bounds (when the frame
    /// has lattice slots), the samples' trace, the pixels' finish.
    fn record_passes(
        &self,
        data: &FrameData3D,
        groups: &[wgpu::BindGroup; 4],
        (width, height): (u32, u32),
    ) -> Result<wgpu::CommandEncoder, GpuError> {
        let max_groups = self.device.limits().max_compute_workgroups_per_dimension;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render3d"),
            });
        let linear = |count: u64| {
            let groups = count.div_ceil(LINEAR_GROUP as u64).max(1);
            let x = groups.min(max_groups as u64);
            (x as u32, groups.div_ceil(x) as u32)
        };
        let slots = data.view.lattice_slots as u64;
        let points_count = slots * (data.view.lattice_n as u64 + 1).pow(3);
        let pipelines = [&self.lattice, &self.bounds, &self.trace, &self.finish];
        let dispatches = [
            linear(points_count),
            linear(slots),
            (
                data.view.samples_x.div_ceil(WORKGROUP),
                data.view.samples_y.div_ceil(WORKGROUP),
            ),
            (width.div_ceil(WORKGROUP), height.div_ceil(WORKGROUP)),
        ];
        for (k, ((pipeline, group), (x, y))) in pipelines
            .into_iter()
            .zip(groups)
            .zip(dispatches)
            .enumerate()
        {
            if k < 2 && slots == 0 {
                continue;
            }
            if y > max_groups {
                return Err(GpuError::ImageTooLarge { width, height });
            }
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("render3d"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        Ok(encoder)
    }
}

impl FrameRenderer for GpuRenderer3D {
    /// Draws a 3D camera's view as the CPU ray caster does: its pixels read
    /// back, or left on the device when the request asks.
    fn render(&self, request: &RenderRequest<'_>) -> Result<RenderOutput, RenderFailure> {
        if request.cancel.is_cancelled() {
            return Err(RenderFailure::Cancelled);
        }
        let FrameView::Space { camera, air } = request.view else {
            return Err(GpuFailure::Gpu("the 3D GPU renderer draws 3D cameras only".into()).into());
        };
        let (field, params) = (request.field, request.params);
        let size = (request.width, request.height);
        Ok(if request.on_device {
            RenderOutput::OnDevice(Arc::new(self.to_texture(field, air, params, camera, size)?))
        } else {
            RenderOutput::Pixels(self.read_back(field, air, params, camera, size)?)
        })
    }
}

/// The buffers the 3D renderer keeps between frames (DESIGN.md §7): the
/// frame's and the view's uniforms, the storage buffers in [`STORAGE`]
/// order and the read-back, each grown when a frame needs more than it
/// holds; the bind groups over them, made again only when one was.
#[derive(Default)]
struct KeptFrame {
    uniforms: Option<(wgpu::Buffer, wgpu::Buffer)>,
    storage: [Option<KeptBuffer>; 9],
    readback: Option<KeptBuffer>,
    groups: Option<[wgpu::BindGroup; 4]>,
}

impl KeptFrame {
    /// The storage buffer `k` of [`STORAGE`] (after an upload).
    fn buffer(&self, k: usize) -> &wgpu::Buffer {
        &self.storage[k].as_ref().expect("made by upload").buffer
    }
}
