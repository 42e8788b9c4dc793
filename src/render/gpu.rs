//! What the GPU renderers share of the device (feature `gpu`): opening an
//! adapter and its device, the errors of the GPU path, buffers kept
//! between frames, reading a buffer back, and an image left on the device
//! as a texture. gpu2d and gpu3d
//! depend on it (and on [`super::gpu_frame`]'s packing), not on each
//! other.

use crate::util::RgbaImage;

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

/// Which adapter [`GpuRenderer2D::with_preference`](super::gpu2d::GpuRenderer2D::with_preference) asks for.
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

/// Pops a validation error scope (`push_error_scope`) once its work is
/// recorded and submitted: a validation error that work made is a
/// [`GpuError::Device`], never a wgpu panic.
pub(crate) fn pop_scope(scope: wgpu::ErrorScopeGuard) -> Result<(), GpuError> {
    match pollster::block_on(scope.pop()) {
        Some(error) => Err(GpuError::Device(error.to_string())),
        None => Ok(()),
    }
}

/// Opens a device chosen by `preference` and builds a renderer on it with
/// `build` (its `from_device`), returning the adapter's description too.
pub(crate) fn open_renderer<T>(
    preference: AdapterPreference,
    label: &str,
    build: impl FnOnce(wgpu::Device, wgpu::Queue) -> Result<T, GpuError>,
) -> Result<(T, wgpu::AdapterInfo), GpuError> {
    let (device, queue, info) = open_device(preference, label)?;
    Ok((build(device, queue)?, info))
}

/// Smallest allocation of a kept buffer (covers one element of every
/// struct the shaders read).
pub(crate) const MIN_BUFFER: u64 = 256;

/// A buffer kept between frames, grown when a frame needs more: to the
/// next power of two of what it needs, within the device's limit, so a
/// sequence whose frames grow reallocates a few times, not every frame.
pub(crate) struct KeptBuffer {
    pub buffer: wgpu::Buffer,
    pub capacity: u64,
}

impl KeptBuffer {
    /// A buffer of at least `needed` bytes (and at most `limit`, unless it
    /// needs more: the caller has checked the limit).
    pub fn new(
        device: &wgpu::Device,
        label: &str,
        usage: wgpu::BufferUsages,
        needed: u64,
        limit: u64,
    ) -> Self {
        let capacity = needed
            .next_power_of_two()
            .min(limit)
            .max(needed)
            .max(MIN_BUFFER)
            .next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        Self {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: capacity,
                usage,
                mapped_at_creation: false,
            }),
            capacity,
        }
    }

    /// Makes `slot` hold a buffer of at least `needed` bytes, keeping the
    /// one it holds when that is large enough; true when it made a new one
    /// (bind groups over the old one must be made again).
    pub fn ensure(
        slot: &mut Option<Self>,
        device: &wgpu::Device,
        label: &str,
        usage: wgpu::BufferUsages,
        (needed, limit): (u64, u64),
    ) -> bool {
        if slot.as_ref().is_some_and(|kept| kept.capacity >= needed) {
            return false;
        }
        *slot = Some(Self::new(device, label, usage, needed, limit));
        true
    }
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

/// The pixels of a rendered image, still on the device.
#[derive(Debug)]
pub struct GpuImage {
    /// `Rgba8Unorm` holding sRGB-encoded values premultiplied by alpha (as
    /// egui's renderer expects of a native texture); `TEXTURE_BINDING |
    /// COPY_SRC`.
    pub texture: wgpu::Texture,
    pub width: u32,
    pub height: u32,
}

/// Copies RGBA8 pixels (one `u32` each, rows top to bottom) into a new
/// `Rgba8Unorm` texture on the device (the bytes as they are: sRGB-encoded
/// values, as egui samples its textures).
pub fn pixels_texture(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    pixels: &wgpu::Buffer,
    width: u32,
    height: u32,
) -> wgpu::Texture {
    let (width, height) = (width.max(1), height.max(1));
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("rendered image"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    // Rows of a buffer-to-texture copy are 256-byte aligned: copy row by
    // row when the image's rows are not.
    let row = width * 4;
    let aligned = row.is_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let (rows_per_copy, copies) = if aligned { (height, 1) } else { (1, height) };
    for k in 0..copies {
        let y = k * rows_per_copy;
        encoder.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: pixels,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: y as u64 * row as u64,
                    bytes_per_row: Some(row).filter(|_| aligned),
                    rows_per_image: Some(height).filter(|_| aligned),
                },
            },
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y, z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::Extent3d {
                width,
                height: rows_per_copy,
                depth_or_array_layers: 1,
            },
        );
    }
    texture
}

/// Reads an RGBA8 texture back into an image (for tests and screenshots of
/// what a viewport shows; the viewport itself never reads back).
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<RgbaImage, GpuError> {
    let (width, height) = (texture.width(), texture.height());
    let row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture read-back"),
        size: row as u64 * height as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let mut image = RgbaImage::new(width, height);
    let row_bytes = width as usize * 4;
    read_mapped(device, &buffer, row as u64 * height as u64, |view| {
        for (y, out) in image.pixels.chunks_exact_mut(row_bytes).enumerate() {
            let from = y * row as usize;
            out.copy_from_slice(&view[from..from + row_bytes]);
        }
    })?;
    Ok(image)
}
