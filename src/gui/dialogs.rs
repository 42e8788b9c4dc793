//! File dialogs (rfd) run off the UI thread; their answers arrive on a
//! channel the app polls, so the window keeps drawing while one is open.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};

/// What a dialog was opened for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DialogPurpose {
    OpenSimulationFile,
    OpenSimulationFolder,
    OpenPreset,
    SavePresetAs,
    ExportTarget,
    OpenReference,
}

pub struct Dialogs {
    tx: Sender<(DialogPurpose, Option<PathBuf>)>,
    rx: Receiver<(DialogPurpose, Option<PathBuf>)>,
    open: bool,
}

impl Default for Dialogs {
    fn default() -> Self {
        let (tx, rx) = channel();
        Self {
            tx,
            rx,
            open: false,
        }
    }
}

impl Dialogs {
    /// Opens a dialog in a background thread.
    pub fn open(&mut self, purpose: DialogPurpose, start: Option<PathBuf>, ctx: &egui::Context) {
        if self.open {
            return;
        }
        self.open = true;
        let tx = self.tx.clone();
        let ctx = ctx.clone();
        std::thread::spawn(move || {
            let mut dialog = rfd::AsyncFileDialog::new();
            if let Some(dir) = start.as_ref().and_then(|p| {
                if p.is_dir() {
                    Some(p.clone())
                } else {
                    p.parent().map(|d| d.to_path_buf())
                }
            }) {
                dialog = dialog.set_directory(dir);
            }
            let picked = pollster::block_on(async {
                match purpose {
                    DialogPurpose::OpenSimulationFile => dialog
                        .add_filter(
                            "particles",
                            &[
                                "bgeo", "gz", "vtk", "vtu", "vtp", "ply", "csv", "txt", "xyz",
                            ],
                        )
                        .set_title("Open a simulation frame or sequence")
                        .pick_file()
                        .await
                        .map(|f| f.path().to_path_buf()),
                    DialogPurpose::OpenSimulationFolder => dialog
                        .set_title("Open a folder of frames")
                        .pick_folder()
                        .await
                        .map(|f| f.path().to_path_buf()),
                    DialogPurpose::OpenReference => dialog
                        .add_filter("picture", &["png", "jpg", "jpeg"])
                        .set_title("Open a reference picture")
                        .pick_file()
                        .await
                        .map(|f| f.path().to_path_buf()),
                    DialogPurpose::OpenPreset => dialog
                        .add_filter("preset", &["toml"])
                        .set_title("Open a preset")
                        .pick_file()
                        .await
                        .map(|f| f.path().to_path_buf()),
                    DialogPurpose::SavePresetAs => dialog
                        .add_filter("preset", &["toml"])
                        .set_title("Save the preset as")
                        .set_file_name("my-preset.toml")
                        .save_file()
                        .await
                        .map(|f| f.path().to_path_buf()),
                    DialogPurpose::ExportTarget => dialog
                        .add_filter("MP4 video", &["mp4"])
                        .add_filter("animated GIF", &["gif"])
                        .set_title("Export to")
                        .set_file_name("kanagawa.mp4")
                        .save_file()
                        .await
                        .map(|f| f.path().to_path_buf()),
                }
            });
            let _ = tx.send((purpose, picked));
            ctx.request_repaint();
        });
    }

    /// The answer of the dialog, once it is closed.
    pub fn poll(&mut self) -> Option<(DialogPurpose, Option<PathBuf>)> {
        let answer = self.rx.try_recv().ok();
        if answer.is_some() {
            self.open = false;
        }
        answer
    }
}
