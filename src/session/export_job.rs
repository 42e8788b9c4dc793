//! An export running in the background: its own visual state (for the
//! parameters it started with), frames rendered one by one into the
//! exporter, progress and cancel.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, channel};

use super::RenderTarget;
use crate::export::{ExportReport, ExportSettings, export_frames};
use crate::params::{AirEmitter, Params};
use crate::pipeline::{frame_field, render_frame_3d};
use crate::render::{Camera, render_2d};
use crate::sequence::Simulation;
use crate::state::VisualTimeline;

/// What to export.
#[derive(Debug, Clone)]
pub struct ExportRequest {
    pub settings: ExportSettings,
    /// Frame indices, inclusive.
    pub first: usize,
    pub last: usize,
    pub width: u32,
    pub height: u32,
    pub params: Params,
    pub emitters: Vec<AirEmitter>,
    pub target: RenderTarget,
}

pub struct ExportJob {
    /// Steps done and in all: the visual state up to the last frame, then each frame.
    pub done: Arc<AtomicUsize>,
    pub total: usize,
    pub cancel: Arc<AtomicBool>,
    result: Receiver<Result<ExportReport, String>>,
}

impl ExportJob {
    pub fn start(
        sim: Arc<Simulation>,
        request: ExportRequest,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        let frames = request.last - request.first + 1;
        let total = request.last + 1 + frames;
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        {
            let (done, cancel) = (done.clone(), cancel.clone());
            std::thread::Builder::new()
                .name("kanagawa-export".into())
                .spawn(move || {
                    let result = run(&sim, &request, &done, &cancel, &wake);
                    let _ = tx.send(result);
                    wake();
                })
                .expect("spawn the export thread");
        }
        Self {
            done,
            total,
            cancel,
            result: rx,
        }
    }

    /// The outcome, once the export is over.
    pub fn poll(&self) -> Option<Result<ExportReport, String>> {
        self.result.try_recv().ok()
    }

    pub fn progress(&self) -> f32 {
        self.done.load(Ordering::Relaxed) as f32 / self.total.max(1) as f32
    }

    /// Blocks until the export is over (tools and tests).
    pub fn wait(self) -> Result<ExportReport, String> {
        self.result
            .recv()
            .unwrap_or_else(|_| Err("the export thread stopped".into()))
    }
}

fn run(
    sim: &Arc<Simulation>,
    request: &ExportRequest,
    done: &AtomicUsize,
    cancel: &AtomicBool,
    wake: &impl Fn(),
) -> Result<ExportReport, String> {
    let mut timeline = VisualTimeline::new(sim.clone(), &request.params, &request.emitters);
    timeline
        .compute_until(request.last, cancel, |k, _| {
            done.store(k, Ordering::Relaxed);
            wake();
        })
        .map_err(|e| e.to_string())?;
    let base = request.last + 1;
    let frames = request.last - request.first + 1;
    let camera = match request.target {
        RenderTarget::Space { min, max } => Some(Camera::from_params(
            &request.params,
            min,
            max,
            request.width,
            request.height,
        )),
        RenderTarget::Plane(_) => None,
    };
    export_frames(
        request.settings.clone(),
        (request.width, request.height),
        frames,
        |k| -> Result<_, crate::formats::ReadError> {
            let index = request.first + k;
            let visual = timeline
                .get(index)
                .expect("state computed up to the last frame");
            match (request.target, &camera) {
                (RenderTarget::Plane(view), _) => {
                    let field = frame_field(sim, index, &visual, &request.params, None)?;
                    Ok(render_2d(
                        &field,
                        &request.params,
                        request.width,
                        request.height,
                        view,
                    ))
                }
                (_, Some(camera)) => render_frame_3d(
                    sim,
                    index,
                    &visual,
                    &request.params,
                    camera,
                    request.width,
                    request.height,
                ),
                _ => unreachable!("a 3D target has a camera"),
            }
        },
        |k, _| {
            done.store(base + k, Ordering::Relaxed);
            wake();
        },
        cancel,
    )
    .map_err(|e| e.to_string())
}
