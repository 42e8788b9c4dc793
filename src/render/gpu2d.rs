//! The GPU 2D renderer (DESIGN.md §7): a wgpu compute shader,
//! `shaders/render2d.wgsl`, that is the twin of the CPU 2D renderer
//! ([`CpuRenderer`](super::CpuRenderer) given a 2D view).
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
//! - **sRGB encoding matches [`to_srgb8`](super::srgb::to_srgb8) exactly**: rather than a GPU `pow`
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
//!   [`RgbaImage`] (export, tests), or, when the request asks for it
//!   ([`RenderRequest::on_device`]), copied into a texture that stays on
//!   the device (the editor's viewport).
//! - **One door.** [`GpuRenderer2D`] is a [`FrameRenderer`]: it draws the
//!   requests of a 2D view (a 3D one is a [`GpuFailure`]); its buffers sit
//!   behind a mutex, so one renderer serves every thread.
//! - **Devices.** [`GpuRenderer2D::new`] picks an adapter honouring
//!   `WGPU_BACKEND` (and `WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF`);
//!   [`GpuRenderer2D::from_device`] takes an existing device and queue (the
//!   editor's, from eframe). With no GPU, Mesa's lavapipe runs it on the CPU
//!   — slowly: it is a correctness path there, not a fast one.

use std::sync::{Arc, Mutex};

use super::cpu2d::View2D;
use super::gpu::{
    AdapterPreference, GpuError, GpuImage, KeptBuffer, open_renderer, pixels_texture, pop_scope,
    read_mapped,
};
use super::gpu_data::FrameUniforms;
use super::gpu_frame::pack_frame;
use super::request::{
    FrameRenderer, FrameView, GpuFailure, RenderFailure, RenderOutput, RenderRequest,
};
use crate::fields::FrameField;
use crate::params::Params;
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

struct FrameResources {
    uniforms: wgpu::Buffer,
    storage: [KeptBuffer; 8],
    readback: KeptBuffer,
    bind_group: wgpu::BindGroup,
}

/// The GPU 2D renderer: a device, a long-lived pipeline and the per-frame
/// buffers it reuses. Create it once; [`FrameRenderer::render`] each frame.
pub struct GpuRenderer2D {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    resources: Mutex<Option<FrameResources>>,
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
        let (mut renderer, info) = open_renderer(preference, "kanagawa gpu2d", Self::from_device)?;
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
        pop_scope(scope)?;
        Ok(Self {
            device,
            queue,
            pipeline,
            layout,
            resources: Mutex::new(None),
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

    /// Renders a frame's layers into an image and reads it back.
    fn read_back(
        &self,
        field: &FrameField,
        params: &Params,
        (width, height): (u32, u32),
        view: View2D,
    ) -> Result<RgbaImage, GpuError> {
        if width == 0 || height == 0 {
            return Ok(RgbaImage::new(width, height));
        }
        let mut kept = self.resources.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.record(&mut kept, field, params, (width, height), view, false)?;
        let pixel_bytes = width as u64 * height as u64 * 4;
        let resources = kept.as_ref().expect("prepared");
        encoder.copy_buffer_to_buffer(
            &resources.storage[7].buffer,
            0,
            &resources.readback.buffer,
            0,
            pixel_bytes,
        );
        self.queue.submit([encoder.finish()]);
        pop_scope(scope)?;
        let mut image = RgbaImage::new(width, height);
        read_mapped(
            &self.device,
            &resources.readback.buffer,
            pixel_bytes,
            |bytes| image.pixels.copy_from_slice(bytes),
        )?;
        Ok(image)
    }

    /// Like [`read_back`](Self::read_back), leaving the image in a texture
    /// on the device (no read-back), its colours premultiplied by alpha as
    /// egui expects: what a viewport on the same device draws.
    fn to_texture(
        &self,
        field: &FrameField,
        params: &Params,
        (width, height): (u32, u32),
        view: View2D,
    ) -> Result<GpuImage, GpuError> {
        let (width, height) = (width.max(1), height.max(1));
        let mut kept = self.resources.lock().unwrap_or_else(|e| e.into_inner());
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.record(&mut kept, field, params, (width, height), view, true)?;
        let resources = kept.as_ref().expect("prepared");
        let texture = pixels_texture(
            &self.device,
            &mut encoder,
            &resources.storage[7].buffer,
            width,
            height,
        );
        self.queue.submit([encoder.finish()]);
        pop_scope(scope)?;
        Ok(GpuImage {
            texture,
            width,
            height,
        })
    }

    /// Uploads a frame and records its pass (pixels premultiplied when asked).
    fn record(
        &self,
        kept: &mut Option<FrameResources>,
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
        self.prepare(kept, &sizes, limit);
        let resources = kept.as_ref().expect("prepared");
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
    fn prepare(&self, kept: &mut Option<FrameResources>, sizes: &[u64; 8], limit: u64) {
        let device = &self.device;
        let storage_usage = |written: bool| {
            if written {
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC
            } else {
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST
            }
        };
        let readback_usage = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let (uniforms, mut storage, mut readback, mut bind_group) = match kept.take() {
            Some(r) => (
                r.uniforms,
                r.storage.map(Some),
                Some(r.readback),
                Some(r.bind_group),
            ),
            None => {
                let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("render2d uniforms"),
                    size: size_of::<FrameUniforms>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                (uniforms, std::array::from_fn(|_| None), None, None)
            }
        };
        for ((slot, (label, written)), &needed) in storage.iter_mut().zip(&STORAGE).zip(sizes) {
            let usage = storage_usage(*written);
            if KeptBuffer::ensure(slot, device, label, usage, (needed, limit)) {
                bind_group = None;
            }
        }
        let read_size = (sizes[7], limit);
        KeptBuffer::ensure(
            &mut readback,
            device,
            "render2d read-back",
            readback_usage,
            read_size,
        );
        let storage = storage.map(|slot| slot.expect("ensured above"));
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
        *kept = Some(FrameResources {
            uniforms,
            storage,
            readback: readback.expect("ensured above"),
            bind_group,
        });
    }
}

impl FrameRenderer for GpuRenderer2D {
    /// Draws a 2D view as the CPU 2D renderer does: its pixels read back,
    /// or left on the device when the request asks.
    fn render(&self, request: &RenderRequest<'_>) -> Result<RenderOutput, RenderFailure> {
        if request.cancel.is_cancelled() {
            return Err(RenderFailure::Cancelled);
        }
        let FrameView::Plane(view) = request.view else {
            return Err(GpuFailure::Gpu("the 2D GPU renderer draws 2D views only".into()).into());
        };
        let (field, params) = (request.field, request.params);
        let size = (request.width, request.height);
        Ok(if request.on_device {
            RenderOutput::OnDevice(Arc::new(self.to_texture(field, params, size, view)?))
        } else {
            RenderOutput::Pixels(self.read_back(field, params, size, view)?)
        })
    }
}
