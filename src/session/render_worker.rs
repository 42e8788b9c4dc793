//! The background thread that renders the requested frame: always the
//! newest request, from the nearest frame whose visual state is ready. A
//! newer request stops the render of an older one mid-way, and a coarse
//! request of a 3D frame reuses the fields built for an earlier camera.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, Sender};

use glam::Vec3;

use super::{SessionError, Shared};
use crate::fields::FrameField;
use crate::parallel::Cancel;
use crate::params::Params;
use crate::pipeline::{
    Device, FieldCache, FieldReuse, Framing, RenderOptions, RenderTarget, Renderer,
    render_frame_with,
};
use crate::render::{DeviceImage, FrameRenderer, RenderFailure, RenderOutput, RgbaImage, View2D};
use crate::sequence::Simulation;
use crate::state::ParticleState;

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

/// The resolution of a preview image: coarse while the user drags the
/// camera or a slider (shown scaled up at once), full once the input stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Detail {
    /// A quarter of the width and of the height (a sixteenth of the
    /// pixels); in 3D drawn from the fields of the last camera when they
    /// are kept (their carved crests face that camera).
    Coarse,
    #[default]
    Full,
}

impl Detail {
    /// The image size for a viewport of `width` × `height` pixels.
    pub fn size(self, width: u32, height: u32) -> (u32, u32) {
        match self {
            Detail::Full => (width, height),
            Detail::Coarse => (
                ((width as f32 / 4.0).round() as u32).max(1),
                ((height as f32 / 4.0).round() as u32).max(1),
            ),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct RenderRequest {
    /// Set by [`super::Session::request_render`].
    pub id: u64,
    pub frame: usize,
    pub params: Params,
    pub target: Framing,
    /// The viewport's size in pixels; the image is [`Detail::size`] of it.
    pub width: u32,
    pub height: u32,
    pub detail: Detail,
    pub overlay: Overlay,
    /// Asked for; [`RenderResult::renderer`] says which one drew it.
    pub renderer: Renderer,
}

#[derive(Debug, Clone)]
pub struct RenderResult {
    pub request_id: u64,
    /// The frame asked for, and the one shown (the nearest ready one).
    pub requested_frame: usize,
    pub shown_frame: usize,
    /// The visual-state generation the image was made from.
    pub generation: u64,
    /// The pixels; empty (0×0) when the GPU left the image on the device.
    pub image: RgbaImage,
    /// The image on the editor's wgpu device (the GPU renderers draw there
    /// and nothing is read back): what the viewport shows.
    pub on_device: Option<DeviceImage>,
    pub overlay: OverlayData,
    pub target: Framing,
    /// The detail asked for (the image's size tells the pixels).
    pub detail: Detail,
    pub render_ms: f32,
    /// The renderer that drew the image (the CPU when the GPU was asked for
    /// but is missing or failed).
    pub renderer: Renderer,
}

pub(crate) fn run(
    sim: Arc<Simulation>,
    shared: Arc<Shared>,
    requests: Receiver<RenderRequest>,
    results: Sender<RenderResult>,
    gpu: Option<GpuPreview>,
) {
    // The fields of the last frame: a 2D pan, zoom or colour and the coarse
    // images of a 3D camera move draw them again without building them.
    let mut fields = FieldCache::new();
    while let Ok(mut request) = requests.recv() {
        // Only the newest request matters.
        while let Ok(newer) = requests.try_recv() {
            request = newer;
        }
        if shared.shutdown.load(Ordering::Relaxed) {
            return;
        }
        // The frame's state, computed again from a checkpoint if it was let
        // go (under the lock, so the generation matches the state).
        let (generation, shown, visual) = {
            let mut timeline = shared.lock_timeline();
            let ready = timeline.ready();
            if ready == 0 {
                continue; // nothing to show yet; the UI asks again when frames are ready
            }
            let shown = request.frame.min(ready - 1);
            let visual = timeline.get(shown);
            shared.note_memory(&timeline);
            match visual {
                Ok(visual) => (shared.generation.load(Ordering::Relaxed), shown, visual),
                Err(e) => {
                    drop(timeline);
                    shared.fail(SessionError::State(e));
                    continue;
                }
            }
        };
        let started = std::time::Instant::now();
        let device = match (&gpu, request.renderer) {
            (Some(gpu), Renderer::Gpu) => Device::Gpu(gpu),
            _ => Device::Cpu,
        };
        let target = RenderTarget {
            framing: request.target,
            device,
        };
        let size = request.detail.size(request.width, request.height);
        // A newer request (or closing) stops this render: it sends nothing.
        let id = request.id;
        let outdated = || {
            shared.latest_request.load(Ordering::Relaxed) != id
                || shared.shutdown.load(Ordering::Relaxed)
        };
        let options = RenderOptions {
            cancel: Cancel::when(&outdated),
            reuse: Some(FieldReuse {
                cache: &mut fields,
                state: generation,
                any_eye: request.detail == Detail::Coarse,
            }),
            // The GPU's image stays on the device the viewport draws with,
            // but for the streak heat map, painted over the pixels here.
            on_device: !(request.overlay.streak && matches!(request.target, Framing::Plane(_))),
        };
        let frame = match render_frame_with(
            &sim,
            shown,
            &visual,
            &request.params,
            &target,
            size,
            options,
        ) {
            Ok(Some(frame)) => frame,
            Ok(None) => continue, // cancelled: the newer request is waiting
            Err(e) => {
                shared.fail(SessionError::Read(e));
                continue;
            }
        };
        if let Some(why) = &frame.gpu_fallback {
            shared.fail(SessionError::GpuFallback(why.clone()));
        }
        let renderer = frame.drawn_by;
        let on_device = frame.on_device;
        let mut image = frame.image;
        let overlay = match request.target {
            Framing::Plane(view) => {
                if request.overlay.streak {
                    streak_heat(&frame.field, &mut image, view);
                }
                overlay_data(&sim, shown, &visual, &frame.field, request.overlay)
            }
            Framing::Space { .. } => OverlayData::default(),
        };
        let result = RenderResult {
            request_id: request.id,
            requested_frame: request.frame,
            shown_frame: shown,
            generation,
            image,
            on_device,
            overlay,
            target: request.target,
            detail: request.detail,
            render_ms: started.elapsed().as_secs_f32() * 1e3,
            renderer,
        };
        if results.send(result).is_err() {
            return;
        }
        shared.wake();
    }
}

/// The GPU 2D and 3D renderers shared by the sessions of one editor: built from the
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
    Ready(Box<GpuRenderers>),
    Failed(String),
}

/// The 2D and 3D GPU renderers on the preview's device.
#[cfg(feature = "gpu")]
struct GpuRenderers {
    plane: crate::render::GpuRenderer2D,
    space: crate::render::GpuRenderer3D,
}

impl GpuPreview {
    /// A preview on this device (e.g. eframe's); the renderers are built on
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

    /// Runs `draw` with the renderers, building them on the first call.
    #[cfg(feature = "gpu")]
    fn with_renderers<T>(
        &self,
        draw: impl FnOnce(&GpuRenderers) -> Result<T, RenderFailure>,
    ) -> Result<T, RenderFailure> {
        let mut slot = self.slot.lock().unwrap_or_else(|e| e.into_inner());
        let built = match &*slot {
            GpuSlot::Device(device, queue) => Some(
                crate::render::GpuRenderer2D::from_device(device.clone(), queue.clone()).and_then(
                    |plane| {
                        crate::render::GpuRenderer3D::from_device(device.clone(), queue.clone())
                            .map(|space| GpuRenderers { plane, space })
                    },
                ),
            ),
            _ => None,
        };
        match built {
            Some(Ok(renderers)) => *slot = GpuSlot::Ready(Box::new(renderers)),
            Some(Err(e)) => *slot = GpuSlot::Failed(e.to_string()),
            None => {}
        }
        match &*slot {
            GpuSlot::Ready(renderers) => draw(renderers),
            GpuSlot::Failed(why) => Err(crate::render::GpuFailure::Gpu(why.clone()).into()),
            GpuSlot::Device(..) => unreachable!("replaced above"),
        }
    }
}

impl FrameRenderer for GpuPreview {
    /// The 2D or the 3D GPU renderer, as the request's view asks.
    #[cfg(feature = "gpu")]
    fn render(
        &self,
        request: &crate::render::RenderRequest<'_>,
    ) -> Result<RenderOutput, RenderFailure> {
        use crate::render::FrameView;
        self.with_renderers(|r| match request.view {
            FrameView::Plane(_) => r.plane.render(request),
            FrameView::Space { .. } => r.space.render(request),
        })
    }

    #[cfg(not(feature = "gpu"))]
    fn render(
        &self,
        _request: &crate::render::RenderRequest<'_>,
    ) -> Result<RenderOutput, RenderFailure> {
        Err(crate::render::GpuFailure::NotBuilt.into())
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
    overlay: Overlay,
) -> OverlayData {
    let mut data = OverlayData::default();
    if overlay.particles
        && let Ok((frame, _)) = crate::pipeline::visual_particles(sim, index, visual)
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
