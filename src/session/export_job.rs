//! An export running in the background ([`export_sequence`], the one
//! export path, on its own thread): progress, cancel and the outcome.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, channel};

use super::Workers;
use crate::export::ExportReport;
use crate::pipeline::{ExportRequest, ExportRunError, export_sequence};
use crate::sequence::Simulation;

pub struct ExportJob {
    /// Steps done and in all: the visual state up to the last frame, then each frame.
    pub done: Arc<AtomicUsize>,
    pub total: usize,
    pub cancel: Arc<AtomicBool>,
    result: Receiver<Result<ExportReport, ExportRunError>>,
}

impl ExportJob {
    pub fn start(
        sim: Arc<Simulation>,
        request: ExportRequest,
        wake: impl Fn() + Send + 'static,
    ) -> Self {
        Self::start_in(sim, request, wake, &Workers::default())
    }

    /// As [`ExportJob::start`], its thread (`kanagawa-export`) spawned in
    /// `workers`: it leaves the set once the output is finished or, on
    /// cancel or error, cleaned up.
    pub fn start_in(
        sim: Arc<Simulation>,
        request: ExportRequest,
        wake: impl Fn() + Send + 'static,
        workers: &Workers,
    ) -> Self {
        let total = request.steps();
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        {
            let (done, cancel) = (done.clone(), cancel.clone());
            workers
                .spawn("kanagawa-export", move || {
                    let result = export_sequence(
                        &sim,
                        &request,
                        |p| {
                            done.store(p.overall(&request), Ordering::Relaxed);
                            wake();
                        },
                        &cancel,
                    );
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
    pub fn poll(&self) -> Option<Result<ExportReport, ExportRunError>> {
        self.result.try_recv().ok()
    }

    pub fn progress(&self) -> f32 {
        self.done.load(Ordering::Relaxed) as f32 / self.total.max(1) as f32
    }

    /// Blocks until the export is over (tools and tests).
    pub fn wait(self) -> Result<ExportReport, ExportRunError> {
        self.result.recv().unwrap_or(Err(ExportRunError::Stopped))
    }
}
