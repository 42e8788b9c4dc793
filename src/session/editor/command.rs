//! What the user (or a tool) asks of the editor, and how the editor does it.

use std::path::PathBuf;

use glam::Vec2;

use super::{Editor, InputSource, KeyEdit, Orbit, PlaneView, PlaybackCommand};
use crate::params::{AirEmitter, Params};
use crate::session::{ExportRequest, Overlay, PresetRef, Renderer};

/// What the user (or a tool) asks of the editor.
#[derive(Debug, Clone)]
pub enum Command {
    /// Opens a simulation in the background, with the preset in use.
    Open(InputSource),
    /// Opens a simulation with its own preset: a built-in scene's namesake
    /// (when one is shipped), else the defaults.
    OpenWithItsPreset(InputSource),
    /// Stops the load under way (the open simulation stays).
    CancelLoading,
    ApplyPreset(PresetRef),
    /// Saves the values as a preset file, which becomes the preset.
    SavePreset(PathBuf),
    /// Back to the preset's values.
    Revert,
    Undo,
    Redo,
    /// New values (a slider, an emitter): they go to the session.
    SetValues {
        params: Box<Params>,
        emitters: Vec<AirEmitter>,
    },
    Playback(PlaybackCommand),
    /// The viewport is laid out at `size` points, `pixels_per_point`
    /// pixels each: the view follows it until the user moves it.
    Viewport {
        size: Vec2,
        pixels_per_point: f32,
    },
    /// The user panned or zoomed the 2D view.
    SetView(PlaneView),
    /// Fits the 2D view to the scene again.
    FitView,
    /// Moves the 3D camera.
    Orbit(Orbit),
    /// A drag (or a pointer held down) starts or ends: the preview is
    /// coarse while one lasts and until [`SETTLE_S`](super::SETTLE_S) after it.
    BeginDrag,
    EndDrag,
    SetOverlay(Overlay),
    SetPreviewScale(f32),
    /// The preview renderer (`None`: automatic).
    SetRenderer(Option<Renderer>),
    /// The visual state's memory budget in MiB (for the next simulation
    /// opened, and exports).
    SetStateMemory(usize),
    /// Forgets the last error.
    DismissError,
    /// Exports the open simulation (its state budget is the editor's).
    StartExport(Box<ExportRequest>),
    /// Stops the export under way; it cleans up its output.
    CancelExport,
    /// Forgets the last export's outcome (the dialog opens again).
    ForgetExportOutcome,
    /// Opens a reference picture (PNG or JPEG) beside the viewport, in the
    /// background, and finds its palette.
    OpenReference(PathBuf),
    CloseReference,
    /// The reference picture's palette into the look (undoable).
    ApplyPalette,
    /// The eyedropper: the colour at pixel (x, y) of the reference picture
    /// into the look colour `key` (undoable).
    PickColour {
        key: &'static str,
        x: u32,
        y: u32,
    },
    /// A change to the keyframes (undoable).
    Key(KeyEdit),
    /// A/B compare: the viewport split between the current values and a
    /// snapshot of them as they are now…
    CompareWithSnapshot,
    /// …or a preset.
    CompareWithPreset(PresetRef),
    /// The divider, as a share of the viewport's width.
    SetCompareSplit(f32),
    /// The current values become B and B's the current ones (undoable).
    SwapCompare,
    StopCompare,
}

impl Editor {
    /// Does what `command` asks.
    pub fn apply(&mut self, command: Command) {
        match command {
            Command::Open(source) => self.open(source),
            Command::OpenWithItsPreset(source) => {
                self.wanted_preset = PresetRef::Defaults;
                self.open(source);
            }
            Command::CancelLoading => self.cancel_loading(),
            Command::ApplyPreset(reference) => self.apply_preset(reference),
            Command::SavePreset(path) => self.save_preset(path),
            Command::Revert => {
                self.doc.revert();
                self.push_params();
            }
            Command::Undo => {
                if self.doc.undo() {
                    self.push_params();
                }
            }
            Command::Redo => {
                if self.doc.redo() {
                    self.push_params();
                }
            }
            Command::SetValues { params, emitters } => {
                self.doc.params = *params;
                self.doc.emitters = emitters;
                self.push_params();
            }
            Command::Playback(command) => self.playback.apply(command, self.frames()),
            Command::Viewport {
                size,
                pixels_per_point,
            } => {
                self.scene.resize(size);
                self.pixels_per_point = pixels_per_point;
            }
            Command::SetView(view) => self.scene.view = Some(view),
            Command::FitView => {
                self.scene.view = None;
                if let Some(size) = self.scene.viewport {
                    self.scene.resize(size);
                }
            }
            // A keyed camera gets a key at the current frame.
            Command::Orbit(orbit) => self.change_shown(|p| orbit.apply_to(p)),
            Command::BeginDrag => self.preview.dragging = true,
            Command::EndDrag => self.preview.dragging = false,
            Command::SetOverlay(overlay) => self.overlay = overlay,
            Command::SetPreviewScale(scale) => self.preview_scale = scale,
            Command::SetRenderer(renderer) => self.renderer = renderer,
            Command::SetStateMemory(mb) => self.state_memory_mb = mb,
            Command::DismissError => {
                self.errors.pop();
            }
            Command::StartExport(request) => self.start_export(*request),
            Command::CancelExport => self.cancel_export(),
            Command::ForgetExportOutcome => self.export_message = None,
            Command::OpenReference(path) => self.open_reference(path),
            Command::CloseReference => {
                self.reference = None;
                self.reference_load = None;
            }
            Command::ApplyPalette => self.apply_palette(),
            Command::PickColour { key, x, y } => self.pick_colour(key, x, y),
            Command::Key(edit) => self.edit_key(edit),
            Command::CompareWithSnapshot => self.compare_with_snapshot(),
            Command::CompareWithPreset(reference) => self.compare_with_preset(reference),
            Command::SetCompareSplit(split) => self.set_compare_split(split),
            Command::SwapCompare => self.swap_compare(),
            Command::StopCompare => self.stop_compare(),
        }
    }
}
