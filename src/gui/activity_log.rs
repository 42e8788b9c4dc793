//! An optional log of the editor's activity, one CSV line a second, for
//! long unattended runs (`scripts/soak.sh`): set `KANAGAWA_EDITOR_LOG` to a
//! file path. Each line: seconds since start, the visual state's
//! generation, frames ready, frames measured, frames in the sequence,
//! playing (0/1), the playback frame, the frame and generation of the image
//! shown, and the state's memory in use (bytes). Within one generation,
//! `ready` never goes down: a frame once computed stays available (kept, or
//! computed again from a checkpoint). With a log open the editor repaints
//! at least once a second.

use std::io::Write;

use super::app::EditorApp;

pub(super) struct ActivityLog {
    file: std::io::BufWriter<std::fs::File>,
    last: f64,
}

impl ActivityLog {
    /// The log `KANAGAWA_EDITOR_LOG` names, if any (a file that cannot be
    /// created is reported once and ignored).
    pub(super) fn from_env() -> Option<Self> {
        let path = std::env::var_os("KANAGAWA_EDITOR_LOG")?;
        match std::fs::File::create(&path) {
            Ok(file) => {
                let mut file = std::io::BufWriter::new(file);
                let _ = writeln!(
                    file,
                    "seconds,generation,ready,measured,frames,playing,frame,shown_frame,shown_generation,state_bytes"
                );
                Some(Self {
                    file,
                    last: f64::MIN,
                })
            }
            Err(e) => {
                eprintln!("KANAGAWA_EDITOR_LOG: {}: {e}", path.to_string_lossy());
                None
            }
        }
    }
}

impl EditorApp {
    /// Writes the activity line of this second, if a log is open. A log
    /// keeps the editor repainting once a second, so that its last line is
    /// the state the editor shows (a worker's last result, a second after
    /// the line before, would otherwise wait for the next input).
    pub(super) fn log_activity(&mut self, ctx: &egui::Context, now: f64) {
        let Some(log) = &mut self.activity_log else {
            return;
        };
        let wait = 1.0 - (now - log.last);
        if wait > 0.0 {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(wait));
            return;
        }
        ctx.request_repaint_after(std::time::Duration::from_secs(1));
        log.last = now;
        let Some(session) = self.editor.session() else {
            return;
        };
        let (shown_frame, shown_generation) = self
            .editor
            .shown()
            .map_or((-1, -1), |s| (s.shown_frame as i64, s.generation as i64));
        let _ = writeln!(
            log.file,
            "{now:.1},{},{},{},{},{},{},{shown_frame},{shown_generation},{}",
            session.generation(),
            session.ready_frames(),
            session.measured_frames(),
            session.simulation().len(),
            self.editor.playback().playing as u8,
            self.editor.current_frame(),
            session.state_memory().used,
        );
        let _ = log.file.flush();
    }
}
