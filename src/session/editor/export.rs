//! An export started from the editor: one at a time, on the open
//! simulation, with the visual state's memory budget the editor uses, run
//! on the editor's workers ([`crate::session::ExportJob`]); its outcome is
//! the editor's to tell.

use std::sync::atomic::Ordering;

use super::Editor;
use crate::session::{ExportJob, ExportRequest};

impl Editor {
    /// Starts `request` on the open simulation (nothing without one, or
    /// while another export runs).
    pub(super) fn start_export(&mut self, mut request: ExportRequest) {
        let Some(session) = &self.session else {
            return;
        };
        if self.export.is_some() {
            return;
        }
        request.state_budget = self.state_memory_mb.max(1) << 20;
        let wake = self.waker.clone();
        self.export_message = None;
        self.export = Some(ExportJob::start_in(
            session.simulation().clone(),
            request,
            move || wake(),
            &self.workers,
        ));
    }

    /// Stops the export under way: its thread ends at its next check and
    /// cleans up its output (no partial file).
    pub(super) fn cancel_export(&self) {
        if let Some(job) = &self.export {
            job.cancel.store(true, Ordering::Relaxed);
        }
    }

    /// The export's outcome, once it is over.
    pub(super) fn poll_export(&mut self) {
        let Some(result) = self.export.as_ref().and_then(|job| job.poll()) else {
            return;
        };
        self.export = None;
        self.export_message = Some(match result {
            Ok(r) => format!(
                "wrote {} frames to {} ({} kB)",
                r.frames,
                r.path.display(),
                r.bytes / 1000
            ),
            Err(e) => e.to_string(),
        });
    }
}
