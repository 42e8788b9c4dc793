//! The GPU 2D renderer (DESIGN.md §7): a wgpu compute shader,
//! `shaders/render2d.wgsl`, that is the twin of [`render_2d`](super::render_2d).
//! The CPU path is the reference, this is the preview; `tests/gpu2d.rs`
//! renders the same frames on both and compares them within a tolerance.
//!
//! # Design
//!
//! - **What is uploaded.** A [`FrameField`] as it is: its primitives in
//!   storage buffers ([`gpu_data`](super::gpu_data) mirrors the WGSL structs)
//!   and its [`ShapeIndex`](crate::fields::ShapeIndex) — the cell starts and
//!   the packed entries (kind in the top 3 bits), cells in id order per
//!   kind — so the GPU gathers exactly the primitives the CPU does, in the
//!   same order. Seven storage buffers are read (starts, entries, points =
//!   skeleton nodes then discs, chunks, rings = concave then 2D bubbles,
//!   blobs = foam then solid bubbles, streak sources) and one is written
//!   (the pixels); WebGPU guarantees 8 per stage. Per-frame constants (the
//!   grid, the view, the look's linear colours) are one uniform buffer.
//! - **One invocation per pixel** (workgroups of 8×8) evaluates the layers
//!   as [`FrameField::evaluate`] does: the droplets' Σ with a tailed
//!   droplet's chunks folded to its nearest skeleton point first
//!   (`nodes_h`, the exact tapered-segment h), concave max*, bubbles O() or
//!   max, foam max, streak Σ — the same fold order and formulas, in f32 —
//!   then shades as `cpu2d` does: coverage from (φ − 0.5)/|∇φ| in pixels,
//!   "over" in linear light in the order background, streak under, water,
//!   bubbles, foam, streak over. Each WGSL function names its Rust twin.
//! - **sRGB encoding matches `to_srgb8` exactly**: rather than a GPU `pow`
//!   (whose last bits differ per driver), the shader looks the linear value
//!   up in a table of 255 thresholds, the least f32 the CPU encoding maps
//!   to each level, found once by bisection over the CPU function. What is
//!   left to differ is the field's last bits (GPU `sqrt`, `exp`, fused
//!   multiply-adds), visible only at a few anti-aliased edge pixels.
//! - **Resources.** The pipeline is built once per [`GpuRenderer2D`];
//!   per-frame buffers are kept and reallocated (to the next power of two)
//!   only when a frame needs more; the bind group is rebuilt only then.
//!   A buffer beyond the device's storage-binding or buffer-size limit is
//!   [`GpuError::BufferTooLarge`], never a wgpu panic.
//! - **Read-back, or not.** The pixels (one RGBA8 `u32` each, rows top to
//!   bottom) are copied to a mappable buffer and returned as an
//!   [`RgbaImage`] ([`GpuRenderer2D::render`]: export, tests), or copied
//!   into a texture that stays on the device
//!   ([`GpuRenderer2D::render_to_texture`]: the editor's viewport).
//! - **Devices.** [`GpuRenderer2D::new`] picks an adapter honouring
//!   `WGPU_BACKEND` (and `WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF`);
//!   [`GpuRenderer2D::from_device`] takes an existing device and queue (the
//!   editor's, from eframe). With no GPU, Mesa's lavapipe runs it on the CPU
//!   — slowly: it is a correctness path there, not a fast one.

use std::sync::OnceLock;

use glam::Vec3;

use super::cpu2d::{View2D, to_srgb8};
use super::gpu_data::{self, FrameUniforms};
use crate::fields::index::{INDEX_MASK, KIND_SHIFT, Kind};
use crate::fields::shapes::BubbleShape;
use crate::fields::{FrameField, blob::Blob, ring::Ring, streak::StreakSource};
use crate::params::{BubbleBlend, Params, Rgba, StreakPlacement};
use crate::util::RgbaImage;

/// The WGSL source of the 2D renderer: the shared fields, then the 2D pass.
pub const SHADER: &str = concat!(
    include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/fields.wgsl")),
    include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/shaders/render2d.wgsl"
    ))
);

/// Pixels per workgroup side (`@workgroup_size(8, 8, 1)` in the shader).
const WORKGROUP: u32 = 8;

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

/// What can go wrong on the GPU path.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found: {0}")]
    NoAdapter(String),
    #[error("could not open the GPU device: {0}")]
    RequestDevice(#[from] wgpu::RequestDeviceError),
    #[error(
        "the {what} need {bytes} bytes, more than this GPU binds in one buffer ({limit} bytes); \
         render with the CPU renderer, or a smaller image"
    )]
    BufferTooLarge {
        what: &'static str,
        bytes: u64,
        limit: u64,
    },
    #[error("a {width}×{height} image is beyond this GPU's dispatch limit")]
    ImageTooLarge { width: u32, height: u32 },
    #[error("the GPU renderer cannot draw this frame: {0}")]
    Unsupported(String),
    #[error("GPU error: {0}")]
    Device(String),
    #[error("reading the image back from the GPU failed: {0}")]
    ReadBack(String),
}

/// Which adapter [`GpuRenderer2D::with_preference`] asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AdapterPreference {
    /// wgpu's default choice (`WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF` honoured).
    #[default]
    Default,
    /// A software adapter (lavapipe, `DeviceType::Cpu`) when there is one:
    /// what tests want, for the same result on every machine.
    Cpu,
}

/// Opens an adapter chosen by `preference` (honouring `WGPU_BACKEND`,
/// `WGPU_ADAPTER_NAME` and `WGPU_POWER_PREF`) and a device with its limits.
pub fn open_device(
    preference: AdapterPreference,
    label: &str,
) -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo), GpuError> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(async {
        if preference == AdapterPreference::Cpu {
            let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
            let adapters = instance.enumerate_adapters(backends).await;
            if let Some(a) = adapters
                .into_iter()
                .find(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
            {
                return Ok(a);
            }
        }
        wgpu::util::initialize_adapter_from_env_or_default(&instance, None).await
    })
    .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some(label),
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    Ok((device, queue, adapter.get_info()))
}

/// Maps the first `bytes` of a `MAP_READ` buffer once the device is done
/// with it, hands them to `take` and unmaps it.
pub(crate) fn read_mapped(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    bytes: u64,
    take: impl FnOnce(&[u8]),
) -> Result<(), GpuError> {
    let slice = buffer.slice(..bytes);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        let _ = sender.send(result);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| GpuError::ReadBack(e.to_string()))?;
    receiver
        .recv()
        .map_err(|e| GpuError::ReadBack(e.to_string()))?
        .map_err(|e| GpuError::ReadBack(e.to_string()))?;
    {
        let view = slice
            .get_mapped_range()
            .map_err(|e| GpuError::ReadBack(e.to_string()))?;
        take(&view);
    }
    buffer.unmap();
    Ok(())
}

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

/// `thresholds[n]` = the least f32 that [`to_srgb8`] maps to n or more
/// (n = 1..=255), found by bisection over the bit patterns of [0, 1]
/// (which order non-negative floats) — computed once.
pub fn srgb_thresholds() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut table = [0.0f32; 256];
        for (n, slot) in table.iter_mut().enumerate().skip(1) {
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if to_srgb8(f32::from_bits(mid)) as usize >= n {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *slot = f32::from_bits(lo);
        }
        table
    })
}

/// The shader's `to_srgb8`, the CPU twin: the largest level whose
/// threshold `linear` reaches (equal to [`to_srgb8`] for every f32).
pub fn to_srgb8_by_thresholds(linear: f32) -> u8 {
    let thresholds = srgb_thresholds();
    let mut n = 0usize;
    let mut step = 128;
    while step > 0 {
        let next = n + step;
        if next <= 255 && linear >= thresholds[next] {
            n = next;
        }
        step >>= 1;
    }
    n as u8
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

/// A buffer kept between frames, grown when a frame needs more.
struct Slot {
    buffer: wgpu::Buffer,
    capacity: u64,
}

/// The storage buffers, in binding order (bindings 1..=8).
const STORAGE: [(&str, bool); 8] = [
    ("index cell starts", false),
    ("index entries", false),
    ("skeleton nodes and discs", false),
    ("droplet chunks", false),
    ("rings", false),
    ("blobs", false),
    ("streak sources", false),
    ("output pixels", true),
];

/// Smallest allocation (covers one element of every struct).
const MIN_BUFFER: u64 = 256;

struct FrameResources {
    uniforms: wgpu::Buffer,
    storage: Vec<Slot>,
    readback: Slot,
    bind_group: wgpu::BindGroup,
}

/// The GPU 2D renderer: a device, a long-lived pipeline and the per-frame
/// buffers it reuses. Create it once; [`render`](Self::render) each frame.
pub struct GpuRenderer2D {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    resources: Option<FrameResources>,
    adapter: Option<wgpu::AdapterInfo>,
}

impl GpuRenderer2D {
    /// Opens the default adapter (honouring `WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME` and `WGPU_POWER_PREF`) and builds the pipeline.
    pub fn new() -> Result<Self, GpuError> {
        Self::with_preference(AdapterPreference::Default)
    }

    /// Like [`new`](Self::new), choosing the adapter by `preference`.
    pub fn with_preference(preference: AdapterPreference) -> Result<Self, GpuError> {
        let (device, queue, info) = open_device(preference, "kanagawa gpu2d")?;
        let mut renderer = Self::from_device(device, queue)?;
        renderer.adapter = Some(info);
        Ok(renderer)
    }

    /// Builds the renderer on an existing device (for example eframe's).
    pub fn from_device(device: wgpu::Device, queue: wgpu::Queue) -> Result<Self, GpuError> {
        let limits = device.limits();
        if limits.max_storage_buffers_per_shader_stage < STORAGE.len() as u32
            || limits.max_compute_invocations_per_workgroup < WORKGROUP * WORKGROUP
            || limits.max_compute_workgroup_size_x < WORKGROUP
            || limits.max_compute_workgroup_size_y < WORKGROUP
        {
            return Err(GpuError::Unsupported(format!(
                "the device's limits are too low for the 2D compute renderer \
                 ({} storage buffers per stage, {} invocations per workgroup; it needs {} and {})",
                limits.max_storage_buffers_per_shader_stage,
                limits.max_compute_invocations_per_workgroup,
                STORAGE.len(),
                WORKGROUP * WORKGROUP
            )));
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render2d.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let mut entries = vec![wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }];
        for (k, (_, written)) in STORAGE.iter().enumerate() {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: k as u32 + 1,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage {
                        read_only: !written,
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            });
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render2d bindings"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render2d"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("render2d"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(error.to_string()));
        }
        Ok(Self {
            device,
            queue,
            pipeline,
            layout,
            resources: None,
            adapter: None,
        })
    }

    /// The adapter this renderer opened (None when given a device).
    pub fn adapter_info(&self) -> Option<&wgpu::AdapterInfo> {
        self.adapter.as_ref()
    }

    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// Renders a frame's layers into an image, as [`render_2d`](super::render_2d) does.
    pub fn render(
        &mut self,
        field: &FrameField,
        params: &Params,
        width: u32,
        height: u32,
        view: View2D,
    ) -> Result<RgbaImage, GpuError> {
        if width == 0 || height == 0 {
            return Ok(RgbaImage::new(width, height));
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.record(field, params, (width, height), view, false)?;
        let pixel_bytes = width as u64 * height as u64 * 4;
        let resources = self.resources.as_ref().expect("prepared");
        encoder.copy_buffer_to_buffer(
            &resources.storage[7].buffer,
            0,
            &resources.readback.buffer,
            0,
            pixel_bytes,
        );
        self.queue.submit([encoder.finish()]);
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(error.to_string()));
        }
        let mut image = RgbaImage::new(width, height);
        read_mapped(
            &self.device,
            &resources.readback.buffer,
            pixel_bytes,
            |bytes| image.pixels.copy_from_slice(bytes),
        )?;
        Ok(image)
    }

    /// Like [`render`](Self::render), leaving the image in a texture on
    /// the device (no read-back), its colours premultiplied by alpha as
    /// egui expects: what a viewport on the same device draws.
    pub fn render_to_texture(
        &mut self,
        field: &FrameField,
        params: &Params,
        width: u32,
        height: u32,
        view: View2D,
    ) -> Result<super::gpu3d::GpuImage, GpuError> {
        let (width, height) = (width.max(1), height.max(1));
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.record(field, params, (width, height), view, true)?;
        let resources = self.resources.as_ref().expect("prepared");
        let texture = super::gpu3d::pixels_texture(
            &self.device,
            &mut encoder,
            &resources.storage[7].buffer,
            width,
            height,
        );
        self.queue.submit([encoder.finish()]);
        if let Some(error) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(error.to_string()));
        }
        Ok(super::gpu3d::GpuImage {
            texture,
            width,
            height,
        })
    }

    /// Uploads a frame and records its pass (pixels premultiplied when asked).
    fn record(
        &mut self,
        field: &FrameField,
        params: &Params,
        (width, height): (u32, u32),
        view: View2D,
        premultiply: bool,
    ) -> Result<wgpu::CommandEncoder, GpuError> {
        let limits = self.device.limits();
        let groups = (width.div_ceil(WORKGROUP), height.div_ceil(WORKGROUP));
        if groups.0 > limits.max_compute_workgroups_per_dimension
            || groups.1 > limits.max_compute_workgroups_per_dimension
        {
            return Err(GpuError::ImageTooLarge { width, height });
        }
        let mut data = pack_frame(field, params, width, height, view)?;
        data.uniforms.premultiply = premultiply as u32;
        let pixel_bytes = width as u64 * height as u64 * 4;
        let contents: [&[u8]; 8] = [
            bytemuck::cast_slice(data.starts),
            bytemuck::cast_slice(data.entries),
            bytemuck::cast_slice(&data.points),
            bytemuck::cast_slice(&data.chunks),
            bytemuck::cast_slice(&data.rings),
            bytemuck::cast_slice(&data.blobs),
            bytemuck::cast_slice(&data.streaks),
            &[],
        ];
        let mut sizes: [u64; 8] = contents.map(|c| c.len() as u64);
        sizes[7] = pixel_bytes;
        let limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        for ((what, _), &bytes) in STORAGE.iter().zip(&sizes) {
            if bytes > limit {
                return Err(GpuError::BufferTooLarge { what, bytes, limit });
            }
        }
        self.prepare(&sizes, limit);
        let resources = self.resources.as_ref().expect("prepared");
        self.queue
            .write_buffer(&resources.uniforms, 0, bytemuck::bytes_of(&data.uniforms));
        for (slot, bytes) in resources.storage.iter().zip(contents) {
            if !bytes.is_empty() {
                self.queue.write_buffer(&slot.buffer, 0, bytes);
            }
        }
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render2d"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("render2d"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &resources.bind_group, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        }
        Ok(encoder)
    }

    /// Makes every buffer at least as large as `sizes` needs (and the
    /// read-back as large as the pixels), rebuilding the bind group when one
    /// was reallocated.
    fn prepare(&mut self, sizes: &[u64; 8], limit: u64) {
        let device = &self.device;
        let grown = |needed: u64| {
            needed
                .next_power_of_two()
                .min(limit)
                .max(needed)
                .max(MIN_BUFFER)
        };
        let new_slot = |label: &str, usage: wgpu::BufferUsages, needed: u64| {
            let capacity = grown(needed);
            Slot {
                buffer: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: capacity,
                    usage,
                    mapped_at_creation: false,
                }),
                capacity,
            }
        };
        let storage_usage = |written: bool| {
            if written {
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC
            } else {
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST
            }
        };
        let readback_usage = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let (uniforms, mut storage, mut readback, mut bind_group) = match self.resources.take() {
            Some(r) => (r.uniforms, r.storage, r.readback, Some(r.bind_group)),
            None => {
                let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("render2d uniforms"),
                    size: size_of::<FrameUniforms>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let storage = STORAGE
                    .iter()
                    .zip(sizes)
                    .map(|((label, written), &n)| new_slot(label, storage_usage(*written), n))
                    .collect();
                let readback = new_slot("render2d read-back", readback_usage, sizes[7]);
                (uniforms, storage, readback, None)
            }
        };
        for ((slot, (label, written)), &needed) in storage.iter_mut().zip(&STORAGE).zip(sizes) {
            if slot.capacity < needed {
                *slot = new_slot(label, storage_usage(*written), needed);
                bind_group = None;
            }
        }
        if readback.capacity < sizes[7] {
            readback = new_slot("render2d read-back", readback_usage, sizes[7]);
        }
        let bind_group = match bind_group {
            Some(b) => b,
            None => {
                let mut entries = vec![wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                }];
                for (k, slot) in storage.iter().enumerate() {
                    entries.push(wgpu::BindGroupEntry {
                        binding: k as u32 + 1,
                        resource: slot.buffer.as_entire_binding(),
                    });
                }
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("render2d"),
                    layout: &self.layout,
                    entries: &entries,
                })
            }
        };
        self.resources = Some(FrameResources {
            uniforms,
            storage,
            readback,
            bind_group,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_encoding_equals_the_cpu_encoding() {
        let mut values: Vec<f32> = vec![-1.0, -0.0, 0.0, 1.0, 2.0, f32::NAN, f32::INFINITY];
        // Every 251st float in [0, 1], and both sides of every threshold.
        values.extend((0..=1.0f32.to_bits()).step_by(251).map(f32::from_bits));
        for &t in &srgb_thresholds()[1..] {
            values.push(t);
            values.push(f32::from_bits(t.to_bits() - 1));
        }
        for x in values {
            assert_eq!(to_srgb8_by_thresholds(x), to_srgb8(x), "at {x:e}");
        }
    }
}
