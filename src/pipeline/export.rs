//! A frame range exported to a video, GIF, PNG or SVG sequence: the one
//! export path of the `export` command and the editor's export dialog.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use std::path::{Path, PathBuf};

use crate::export::{
    ExportError, ExportFormat, ExportFrame, ExportReport, ExportSettings, Exporter, render_svg,
};
use crate::params::{AirEmitter, Params};
use crate::render::{LAYER_PASSES, render_2d_passes};
use crate::sequence::{FrameRange, Simulation};

use super::frame::render_frame;
use super::frame_field;
use super::target::{Framing, RenderTarget};
use super::visual_source::{VisualSource, VisualSourceError};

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
    /// A state file of the same inputs (`kanagawa state`) to take the
    /// visual state from instead of computing it.
    pub state_file: Option<std::path::PathBuf>,
    /// 2D: also a PNG sequence with alpha per layer ([`LAYER_PASSES`]),
    /// each in a folder beside the output ([`layer_folder`]).
    pub layers: bool,
    /// Bytes the computed visual state may keep
    /// ([`crate::state::DEFAULT_STATE_BUDGET`]).
    pub state_budget: usize,
}

/// The folder of a layer's PNG sequence: beside the output, named after it
/// (`shot.mp4` or `shot/` → `shot_water/`, `shot_water_line/`, …).
pub fn layer_folder(output: &Path, layer: &str) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "export".into());
    output.with_file_name(format!("{stem}_{layer}"))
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
    /// Computing the visual state failed (a frame could not be read) or
    /// was cancelled, or the state file does not serve these inputs.
    #[error(transparent)]
    State(#[from] VisualSourceError),
    /// Opening, rendering into or finishing the output failed, or was cancelled.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// The thread running the export ended without a result.
    #[error("the export thread stopped")]
    Stopped,
}

/// The file numbers of an image sequence of the frames `indices`: the
/// simulation's frame numbers, as `kanagawa render` names its files; 1, 2,
/// … (empty) when those are not distinct and non-negative.
fn file_numbers(sim: &Simulation, indices: &[usize]) -> Vec<u64> {
    let numbers = &sim.info().frame_numbers;
    let out: Vec<u64> = indices
        .iter()
        .filter_map(|&i| numbers.get(i).and_then(|&n| u64::try_from(n).ok()))
        .collect();
    let distinct: std::collections::HashSet<u64> = out.iter().copied().collect();
    if out.len() == indices.len() && distinct.len() == out.len() {
        out
    } else {
        Vec::new()
    }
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
    let indices = request.frames.indices();
    let settings = ExportSettings {
        numbers: file_numbers(sim, &indices),
        ..request.settings.clone()
    };
    // An exporter that is dropped unfinished removes what it opened (its
    // guard): every early return below cleans up the main output and the
    // layer passes opened so far.
    let exporter = Exporter::new(settings.clone(), request.width, request.height)?;
    // The layer passes' PNG sequences, opened (and checked) before any work.
    let mut layer_exporters = Vec::new();
    if request.layers {
        let Framing::Plane(_) = request.framing else {
            return Err(ExportError::Invalid {
                path: request.settings.path.clone(),
                reason: "layer passes are for 2D simulations".into(),
            }
            .into());
        };
        for layer in LAYER_PASSES {
            let mut settings = settings.clone();
            settings.path = layer_folder(&request.settings.path, layer);
            settings.format = ExportFormat::PngSequence;
            match Exporter::new(settings, request.width, request.height) {
                Ok(e) => layer_exporters.push(e),
                Err(e) => return Err(e.into()),
            }
        }
    }
    let first = request.frames.first;
    let source = VisualSource::prepare(
        sim,
        &request.params,
        &request.emitters,
        request.state_file.as_deref(),
        first,
        request.state_budget,
        cancel,
        |done, _| {
            progress(ExportProgress {
                stage: ExportStage::State,
                done,
                total: first + 1,
            })
        },
    )?;
    let target = RenderTarget::cpu(request.framing);
    let size = (request.width, request.height);
    let mut layer_error = None;
    let report = exporter.run_frames(
        indices.len(),
        |k| -> Result<_, VisualSourceError> {
            let index = indices[k];
            let visual = source.get(sim, index)?;
            // The frame's values (its keys'), for the SVG and the layer passes.
            let params = &*super::frame_params(sim, index, &request.params);
            let (out, field) = match vector_view {
                Some(view) => {
                    let field = frame_field(sim, index, &visual, params, None)?;
                    let svg = render_svg(&field, params, size.0, size.1, view);
                    (ExportFrame::Svg(svg), Arc::new(field))
                }
                None => {
                    let frame = render_frame(sim, index, &visual, &request.params, &target, size)?;
                    (ExportFrame::Image(frame.image), frame.field)
                }
            };
            if let (Framing::Plane(view), false) = (request.framing, layer_exporters.is_empty()) {
                let passes = render_2d_passes(&field, params, size.0, size.1, view);
                for (e, pass) in layer_exporters.iter_mut().zip(&passes) {
                    if let Err(error) = e.push_frame(pass) {
                        layer_error.get_or_insert(error);
                    }
                }
            }
            Ok(out)
        },
        |done, total| {
            progress(ExportProgress {
                stage: ExportStage::Frames,
                done,
                total,
            })
        },
        cancel,
    );
    let report = match (report, layer_error) {
        (Ok(report), None) => report,
        (Ok(_), Some(e)) | (Err(e), _) => return Err(e.into()),
    };
    for e in layer_exporters {
        e.finish()?;
    }
    Ok(report)
}
