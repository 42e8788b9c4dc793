//! The background thread that renders the requested frame: always the
//! newest request, from the nearest frame whose visual state is ready.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, Sender};

use glam::Vec3;

use super::Shared;
use crate::fields::FrameField;
use crate::params::Params;
use crate::pipeline::{frame_field, render_frame_3d};
use crate::render::{Camera, RgbaImage, View2D, render_2d};
use crate::sequence::Simulation;
use crate::state::ParticleState;

/// Which renderer draws a 2D frame in the preview. The CPU renderer is the
/// reference (and what export uses); the GPU one is its wgpu twin, held to
/// the same image by `tests/gpu2d.rs`. 3D frames are always drawn on the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Renderer2D {
    #[default]
    Cpu,
    Gpu,
}

impl Renderer2D {
    pub fn label(self) -> &'static str {
        match self {
            Renderer2D::Cpu => "CPU",
            Renderer2D::Gpu => "GPU",
        }
    }
}

/// What the image shows of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RenderTarget {
    /// A 2D view rectangle.
    Plane(View2D),
    /// A 3D scene in this box, seen by the orbit camera of the look
    /// parameters (`camera_yaw`, `camera_pitch`, `camera_distance`, ...).
    Space { min: Vec3, max: Vec3 },
}

/// Inspection overlays drawn over the stylized frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Overlay {
    /// Particles as dots coloured by state.
    pub particles: bool,
    /// Droplet skeletons as polylines.
    pub skeletons: bool,
    /// The streak field as a heat map over the image.
    pub streak: bool,
}

/// Geometry for the overlays, in world units (the UI maps it to the screen).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OverlayData {
    pub particles: Vec<(Vec3, ParticleState)>,
    pub skeletons: Vec<Vec<Vec3>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RenderRequest {
    /// Set by [`super::Session::request_render`].
    pub id: u64,
    pub frame: usize,
    pub params: Params,
    pub target: RenderTarget,
    pub width: u32,
    pub height: u32,
    pub overlay: Overlay,
    /// Asked for; [`RenderResult::renderer`] says which one drew it.
    pub renderer: Renderer2D,
}

#[derive(Debug, Clone)]
pub struct RenderResult {
    pub request_id: u64,
    /// The frame asked for, and the one shown (the nearest ready one).
    pub requested_frame: usize,
    pub shown_frame: usize,
    /// The visual-state generation the image was made from.
    pub generation: u64,
    pub image: RgbaImage,
    pub overlay: OverlayData,
    pub target: RenderTarget,
    pub render_ms: f32,
    /// The renderer that drew the image (the CPU when the GPU was asked for
    /// but is missing or failed, or for 3D).
    pub renderer: Renderer2D,
}

pub(crate) fn run(
    sim: Arc<Simulation>,
    shared: Arc<Shared>,
    requests: Receiver<RenderRequest>,
    results: Sender<RenderResult>,
    gpu: Option<GpuPreview>,
) {
    while let Ok(mut request) = requests.recv() {
        // Only the newest request matters.
        while let Ok(newer) = requests.try_recv() {
            request = newer;
        }
        if shared.shutdown.load(Ordering::Relaxed) {
            return;
        }
        let generation = shared.generation.load(Ordering::Relaxed);
        let (shown, visual) = {
            let frames = shared.frames.read().unwrap_or_else(|e| e.into_inner());
            if frames.is_empty() {
                continue; // nothing to show yet; the UI asks again when frames are ready
            }
            let shown = request.frame.min(frames.len() - 1);
            (shown, frames[shown].clone())
        };
        let started = std::time::Instant::now();
        let mut renderer = Renderer2D::Cpu;
        let (image, overlay) = match request.target {
            RenderTarget::Plane(view) => {
                let field = match frame_field(&sim, shown, &visual, &request.params, None) {
                    Ok(f) => f,
                    Err(e) => {
                        shared.fail(e.to_string());
                        continue;
                    }
                };
                let gpu_image = match (&gpu, request.renderer) {
                    (Some(gpu), Renderer2D::Gpu) => {
                        match gpu.render(
                            &field,
                            &request.params,
                            request.width,
                            request.height,
                            view,
                        ) {
                            Ok(image) => Some(image),
                            Err(e) => {
                                shared.fail(format!("GPU preview failed, drawing on the CPU: {e}"));
                                None
                            }
                        }
                    }
                    _ => None,
                };
                renderer = if gpu_image.is_some() {
                    Renderer2D::Gpu
                } else {
                    Renderer2D::Cpu
                };
                let mut image = gpu_image.unwrap_or_else(|| {
                    render_2d(&field, &request.params, request.width, request.height, view)
                });
                if request.overlay.streak {
                    streak_heat(&field, &mut image, view);
                }
                (
                    image,
                    overlay_data(
                        &sim,
                        shown,
                        &visual,
                        &field,
                        &request.params,
                        request.overlay,
                    ),
                )
            }
            RenderTarget::Space { min, max } => {
                let camera =
                    Camera::from_params(&request.params, min, max, request.width, request.height);
                match render_frame_3d(
                    &sim,
                    shown,
                    &visual,
                    &request.params,
                    &camera,
                    request.width,
                    request.height,
                ) {
                    Ok(image) => (image, OverlayData::default()),
                    Err(e) => {
                        shared.fail(e.to_string());
                        continue;
                    }
                }
            }
        };
        let result = RenderResult {
            request_id: request.id,
            requested_frame: request.frame,
            shown_frame: shown,
            generation,
            image,
            overlay,
            target: request.target,
            render_ms: started.elapsed().as_secs_f32() * 1e3,
            renderer,
        };
        if results.send(result).is_err() {
            return;
        }
        shared.wake();
    }
}

/// The GPU 2D renderer shared by the sessions of one editor: built from the
/// editor's wgpu device on first use (so building its pipeline never blocks
/// the UI thread), then kept. Without the `gpu` feature it never renders.
#[derive(Clone)]
pub struct GpuPreview {
    #[cfg(feature = "gpu")]
    slot: Arc<std::sync::Mutex<GpuSlot>>,
}

#[cfg(feature = "gpu")]
enum GpuSlot {
    Device(wgpu::Device, wgpu::Queue),
    Ready(Box<crate::render::GpuRenderer2D>),
    Failed(String),
}

impl GpuPreview {
    /// A preview on this device (e.g. eframe's); the renderer is built on
    /// the render thread the first time a GPU frame is asked for.
    #[cfg(feature = "gpu")]
    pub fn new(device: wgpu::Device, queue: wgpu::Queue) -> Self {
        Self {
            slot: Arc::new(std::sync::Mutex::new(GpuSlot::Device(device, queue))),
        }
    }

    /// Why the GPU preview cannot render, once that is known.
    pub fn failure(&self) -> Option<String> {
        #[cfg(feature = "gpu")]
        {
            match &*self.slot.lock().unwrap_or_else(|e| e.into_inner()) {
                GpuSlot::Failed(why) => Some(why.clone()),
                _ => None,
            }
        }
        #[cfg(not(feature = "gpu"))]
        Some("built without the `gpu` feature".into())
    }

    #[cfg(feature = "gpu")]
    fn render(
        &self,
        field: &FrameField,
        params: &Params,
        width: u32,
        height: u32,
        view: View2D,
    ) -> Result<RgbaImage, String> {
        let mut slot = self.slot.lock().unwrap_or_else(|e| e.into_inner());
        let built = match &*slot {
            GpuSlot::Device(device, queue) => Some(crate::render::GpuRenderer2D::from_device(
                device.clone(),
                queue.clone(),
            )),
            _ => None,
        };
        match built {
            Some(Ok(renderer)) => *slot = GpuSlot::Ready(Box::new(renderer)),
            Some(Err(e)) => *slot = GpuSlot::Failed(e.to_string()),
            None => {}
        }
        match &mut *slot {
            GpuSlot::Ready(renderer) => renderer
                .render(field, params, width, height, view)
                .map_err(|e| e.to_string()),
            GpuSlot::Failed(why) => Err(why.clone()),
            GpuSlot::Device(..) => unreachable!("replaced above"),
        }
    }

    #[cfg(not(feature = "gpu"))]
    fn render(
        &self,
        _field: &FrameField,
        _params: &Params,
        _width: u32,
        _height: u32,
        _view: View2D,
    ) -> Result<RgbaImage, String> {
        Err("built without the `gpu` feature".into())
    }
}

/// Tints the image by the streak field W (magenta, stronger where W is larger).
fn streak_heat(field: &FrameField, image: &mut RgbaImage, view: View2D) {
    let (w, h) = (image.width, image.height);
    for y in 0..h {
        for x in 0..w {
            let q = view.world(x, y, w, h);
            if !field.reaches(q) {
                continue;
            }
            let s = field.evaluate(q).streak;
            if s <= 0.0 {
                continue;
            }
            let a = (s / (1.0 + s)).clamp(0.0, 0.85);
            let i = ((y * w + x) * 4) as usize;
            let tint = [230.0, 40.0, 200.0];
            for (channel, t) in image.pixels[i..i + 3].iter_mut().zip(tint) {
                *channel = (*channel as f32 * (1.0 - a) + t * a) as u8;
            }
        }
    }
}

fn overlay_data(
    sim: &Simulation,
    index: usize,
    visual: &crate::state::VisualFrame,
    field: &FrameField,
    _params: &Params,
    overlay: Overlay,
) -> OverlayData {
    let mut data = OverlayData::default();
    if overlay.particles
        && let Ok(frame) = sim.frame(index)
    {
        data.particles = frame
            .positions
            .iter()
            .zip(&visual.state)
            .map(|(p, s)| (*p, *s))
            .collect();
    }
    if overlay.skeletons {
        data.skeletons = field
            .shapes
            .droplets
            .iter()
            .filter(|d| d.node_count > 1)
            .map(|d| {
                field
                    .shapes
                    .droplet_nodes(d)
                    .iter()
                    .map(|n| n.center)
                    .collect()
            })
            .collect();
    }
    data
}
