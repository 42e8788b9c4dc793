//! A frame range exported to a video, GIF, PNG or SVG sequence: the one
//! export path of the `export` command and the editor's export dialog.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use crate::export::{ExportError, ExportFrame, ExportReport, ExportSettings, Exporter, render_svg};
use crate::params::{AirEmitter, Params};
use crate::sequence::{FrameRange, Simulation};
use crate::state::{TimelineError, VisualTimeline};

use super::frame::render_frame;
use super::frame_field;
use super::target::{Framing, RenderTarget};

/// What to export.
#[derive(Debug, Clone)]
pub struct ExportRequest {
    pub settings: ExportSettings,
    pub frames: FrameRange,
    pub width: u32,
    pub height: u32,
    pub params: Params,
    pub emitters: Vec<AirEmitter>,
    pub framing: Framing,
}

/// What an export is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportStage {
    /// Computing the visual state from the first frame of the sequence.
    State,
    /// Rendering and writing the frames of the range.
    Frames,
}

/// How far an export is: `done` of `total` steps of its current stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportProgress {
    pub stage: ExportStage,
    pub done: usize,
    pub total: usize,
}

impl ExportRequest {
    /// Steps of both stages together: the visual state up to the last
    /// frame, then each frame of the range.
    pub fn steps(&self) -> usize {
        self.frames.last + 1 + self.frames.len()
    }
}

impl ExportProgress {
    /// Steps done of [`ExportRequest::steps`].
    pub fn overall(&self, request: &ExportRequest) -> usize {
        match self.stage {
            ExportStage::State => self.done,
            ExportStage::Frames => request.frames.last + 1 + self.done,
        }
    }
}

/// Why an export stopped.
#[derive(Debug, thiserror::Error)]
pub enum ExportRunError {
    /// Computing the visual state failed (a frame could not be read) or was cancelled.
    #[error(transparent)]
    State(#[from] TimelineError),
    /// Opening, rendering into or finishing the output failed, or was cancelled.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// The thread running the export ended without a result.
    #[error("the export thread stopped")]
    Stopped,
}

/// Exports `request.frames` of `sim`: opens the output first (so a path
/// that cannot be written fails before any work), computes the visual
/// state with the request's parameters and emitters, then renders each
/// frame on the CPU into the exporter (an SVG sequence: each frame's 2D
/// layers traced as vector paths, [`render_svg`]). Checks `cancel`
/// throughout; on cancel or error the output is cleaned up (no partial file
/// is left).
pub fn export_sequence(
    sim: &Arc<Simulation>,
    request: &ExportRequest,
    mut progress: impl FnMut(ExportProgress),
    cancel: &AtomicBool,
) -> Result<ExportReport, ExportRunError> {
    let vector_view = match (request.settings.format.is_vector(), request.framing) {
        (false, _) => None,
        (true, Framing::Plane(view)) => Some(view),
        (true, Framing::Space { .. }) => {
            return Err(ExportError::Invalid {
                path: request.settings.path.clone(),
                reason: "SVG export draws the layers of a 2D view; a 3D scene can be exported as PNG, GIF or MP4".into(),
            }
            .into());
        }
    };
    let exporter = Exporter::new(request.settings.clone(), request.width, request.height)?;
    let last = request.frames.last;
    let mut timeline = VisualTimeline::new(sim.clone(), &request.params, &request.emitters);
    let state = timeline.compute_until(last, cancel, |done, _| {
        progress(ExportProgress {
            stage: ExportStage::State,
            done,
            total: last + 1,
        })
    });
    if let Err(e) = state {
        // Removes what the exporter opened.
        let _ = exporter.cancel();
        return Err(e.into());
    }
    let target = RenderTarget::cpu(request.framing);
    let size = (request.width, request.height);
    let first = request.frames.first;
    Ok(exporter.run_frames(
        request.frames.len(),
        |k| -> Result<_, TimelineError> {
            let index = first + k;
            let visual = timeline
                .get(index)
                .ok_or(TimelineError::Missing { index })?;
            if let Some(view) = vector_view {
                let field = frame_field(sim, index, &visual, &request.params, None)?;
                let svg = render_svg(&field, &request.params, size.0, size.1, view);
                return Ok(ExportFrame::Svg(svg));
            }
            let frame = render_frame(sim, index, &visual, &request.params, &target, size)?;
            Ok(ExportFrame::Image(frame.image))
        },
        |done, total| {
            progress(ExportProgress {
                stage: ExportStage::Frames,
                done,
                total,
            })
        },
        cancel,
    )?)
}
