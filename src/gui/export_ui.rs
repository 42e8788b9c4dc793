//! The export dialog: frame range, resolution, format and file, run in the
//! background with progress and cancel; an existing file is only replaced
//! after the user says so.

use std::path::PathBuf;

use crate::export::{ExportFormat, ExportSettings, Mp4Encoder};
use crate::sequence::FrameRange;
use crate::session::{ExportJob, ExportRequest, Framing};

/// The dialog's settings (remembered between runs); the export it starts
/// runs in the editor ([`crate::session::Editor::export_job`]).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ExportDialog {
    #[serde(skip)]
    pub open: bool,
    pub path: String,
    pub width: u32,
    pub height: u32,
    /// Frame numbers as the timeline shows them (inclusive).
    #[serde(skip)]
    pub first: i64,
    #[serde(skip)]
    pub last: i64,
    pub fps: f32,
    pub builtin_encoder: bool,
    /// A folder target gets SVG files (the 2D layers as vector paths)
    /// instead of PNG images.
    #[serde(default)]
    pub svg: bool,
    /// 2D: also a PNG sequence per layer (water, water line, bubbles, foam, streak).
    #[serde(default)]
    pub layers: bool,
    #[serde(skip)]
    pub confirm_replace: bool,
    /// Why the settings make no export (the editor tells an export's outcome).
    #[serde(skip)]
    pub message: Option<String>,
}

impl Default for ExportDialog {
    fn default() -> Self {
        Self {
            open: false,
            path: std::env::current_dir()
                .unwrap_or_default()
                .join("kanagawa.mp4")
                .display()
                .to_string(),
            width: 1280,
            height: 720,
            first: 0,
            last: 0,
            fps: 25.0,
            builtin_encoder: true,
            svg: false,
            layers: false,
            confirm_replace: false,
            message: None,
        }
    }
}

/// What the dialog asks the app to do.
pub enum ExportAction {
    None,
    /// Pick the target with a file dialog.
    Browse,
    /// Start with these settings (`overwrite` confirmed by the user when true).
    Start {
        overwrite: bool,
    },
    /// Stop the export under way.
    Cancel,
}

/// Why the dialog's settings make no export.
#[derive(Debug, thiserror::Error)]
pub enum ExportRequestError {
    /// The output path (its format, or where it is).
    #[error(transparent)]
    Output(#[from] crate::export::ExportError),
    /// The frame range.
    #[error(transparent)]
    Frames(#[from] crate::sequence::FrameRangeError),
}

impl ExportDialog {
    /// Opens the dialog for a sequence (frame numbers of the files).
    pub fn show_for(&mut self, numbers: &[i64], fps: f32) {
        if !self.open {
            self.first = numbers.first().copied().unwrap_or(0);
            self.last = numbers.last().copied().unwrap_or(0);
            self.fps = fps;
        }
        self.open = true;
        self.message = None;
    }

    /// The request for the chosen settings.
    pub fn request(
        &self,
        numbers: &[i64],
        overwrite: bool,
        params: &crate::params::Params,
        emitters: &[crate::params::AirEmitter],
        target: Framing,
    ) -> Result<ExportRequest, ExportRequestError> {
        let path = PathBuf::from(self.path.trim());
        let mut settings = ExportSettings::new(&path)?;
        if self.svg && settings.format == ExportFormat::PngSequence {
            settings.format = ExportFormat::SvgSequence;
        }
        settings.fps = self.fps;
        settings.overwrite = overwrite;
        settings.encoder = if self.builtin_encoder {
            Mp4Encoder::BuiltIn
        } else {
            Mp4Encoder::Ffmpeg
        };
        let frames = FrameRange::by_numbers(numbers, Some(self.first), Some(self.last))?;
        Ok(ExportRequest {
            settings,
            frames,
            width: self.width,
            height: self.height,
            params: params.clone(),
            emitters: emitters.to_vec(),
            framing: target,
            state_file: None,
            layers: self.layers && matches!(target, crate::pipeline::Framing::Plane(_)),
            state_budget: crate::state::DEFAULT_STATE_BUDGET,
        })
    }

    /// Draws the dialog window, with the export under way (`job`) or the
    /// last one's `outcome`.
    pub fn ui(
        &mut self,
        ctx: &egui::Context,
        numbers: &[i64],
        job: Option<&ExportJob>,
        outcome: Option<&str>,
    ) -> ExportAction {
        let mut action = ExportAction::None;
        if !self.open {
            return action;
        }
        let mut open = self.open;
        egui::Window::new("Export").open(&mut open).resizable(false).collapsible(false).show(ctx, |ui| {
            let running = job.is_some();
            ui.add_enabled_ui(!running, |ui| {
                ui.horizontal(|ui| {
                    let label = ui.label("file");
                    ui.add(egui::TextEdit::singleline(&mut self.path).desired_width(320.0)).labelled_by(label.id);
                    if ui.button("Browse…").clicked() {
                        action = ExportAction::Browse;
                    }
                });
                let mut format = ExportFormat::from_path(std::path::Path::new(self.path.trim()));
                if matches!(format, Ok(ExportFormat::PngSequence)) {
                    ui.checkbox(&mut self.svg, "SVG (vector paths of the 2D layers) instead of PNG")
                        .on_hover_text("One SVG file per frame: water, bubbles and foam as filled, outlined paths (no streak); 2D views only");
                    if self.svg {
                        format = Ok(ExportFormat::SvgSequence);
                    }
                }
                ui.label(match &format {
                    Ok(ExportFormat::Mp4) => "MP4 (H.264) video".to_string(),
                    Ok(ExportFormat::Gif) => "animated GIF".to_string(),
                    Ok(ExportFormat::PngSequence) => "PNG sequence with alpha (a folder of frame_<number>.png, by the frames' numbers)".to_string(),
                    Ok(ExportFormat::SvgSequence) => "SVG sequence (a folder of frame_<number>.svg, the streak left out)".to_string(),
                    Err(e) => e.to_string(),
                });
                let (lo, hi) = (numbers.first().copied().unwrap_or(0), numbers.last().copied().unwrap_or(0));
                ui.horizontal(|ui| {
                    ui.label("frames");
                    ui.add(egui::DragValue::new(&mut self.first).range(lo..=hi));
                    ui.label("to");
                    ui.add(egui::DragValue::new(&mut self.last).range(lo..=hi));
                });
                ui.horizontal(|ui| {
                    ui.label("size");
                    ui.add(egui::DragValue::new(&mut self.width).range(16..=7680).suffix(" px"));
                    ui.label("×");
                    ui.add(egui::DragValue::new(&mut self.height).range(16..=4320).suffix(" px"));
                    for (w, h) in [(1280, 720), (1920, 1080), (640, 360)] {
                        if ui.small_button(format!("{w}×{h}")).clicked() {
                            (self.width, self.height) = (w, h);
                        }
                    }
                });
                ui.horizontal(|ui| {
                    ui.label("frame rate");
                    ui.add(egui::DragValue::new(&mut self.fps).range(1.0..=120.0).speed(0.2).suffix(" fps"));
                });
                if matches!(format, Ok(ExportFormat::Mp4)) {
                    ui.checkbox(&mut self.builtin_encoder, "built-in H.264 encoder (off: the ffmpeg program)")
                        .on_hover_text("The built-in encoder (OpenH264) needs nothing installed; ffmpeg gives smaller files");
                }
                ui.checkbox(&mut self.layers, "layer passes (2D): a PNG sequence per layer beside the file")
                    .on_hover_text("water, water_line, bubbles, foam and streak, each with alpha, in folders named after the file (kanagawa_water/, …), for a compositor");
            });
            ui.separator();
            if let Some(job) = job {
                ui.add(egui::ProgressBar::new(job.progress()).show_percentage().animate(true));
                if ui.button("Cancel").clicked() {
                    action = ExportAction::Cancel;
                }
            } else if self.confirm_replace {
                ui.colored_label(egui::Color32::YELLOW, format!("{} exists. Replace it?", self.path.trim()));
                ui.horizontal(|ui| {
                    if ui.button("Replace").clicked() {
                        self.confirm_replace = false;
                        action = ExportAction::Start { overwrite: true };
                    }
                    if ui.button("Keep it").clicked() {
                        self.confirm_replace = false;
                    }
                });
            } else if ui.button("Export").clicked() {
                if std::path::Path::new(self.path.trim()).exists() {
                    self.confirm_replace = true;
                } else {
                    action = ExportAction::Start { overwrite: false };
                }
            }
            if let Some(m) = self.message.as_deref().or(outcome) {
                ui.label(m);
            }
        });
        if job.is_none() {
            self.open = open;
        }
        action
    }
}

impl super::app::EditorApp {
    /// The export dialog, and what the user asked of it: a target to
    /// browse for, an export to start on the editor's framing, or to stop.
    pub(super) fn export_ui(&mut self, ctx: &egui::Context) {
        let numbers = self
            .editor
            .session()
            .map(|s| s.simulation().info().frame_numbers.clone())
            .unwrap_or_default();
        let (job, outcome) = (self.editor.export_job(), self.editor.export_outcome());
        match self.saved.export.ui(ctx, &numbers, job, outcome) {
            ExportAction::None => {}
            ExportAction::Browse => {
                let start = Some(PathBuf::from(self.saved.export.path.clone()));
                self.dialogs
                    .open(super::dialogs::DialogPurpose::ExportTarget, start, ctx);
            }
            ExportAction::Start { overwrite } => self.start_export(&numbers, overwrite),
            ExportAction::Cancel => self.command(crate::session::Command::CancelExport),
        }
    }

    /// Asks the editor to export what the dialog says, framed as the
    /// viewport is (or the dialog says why it cannot).
    fn start_export(&mut self, numbers: &[i64], overwrite: bool) {
        let export = &mut self.saved.export;
        let Some(target) = self.editor.export_framing(export.width, export.height) else {
            return;
        };
        if self.editor.session().is_none() {
            return;
        }
        let doc = self.editor.document();
        match export.request(numbers, overwrite, &doc.params, &doc.emitters, target) {
            Ok(request) => {
                export.message = None;
                self.commands
                    .push(crate::session::Command::StartExport(Box::new(request)));
            }
            Err(e) => export.message = Some(e.to_string()),
        }
    }
}
