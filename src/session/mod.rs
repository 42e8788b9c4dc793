//! The editor's engine, headless: a simulation with its visual state
//! computed in a background thread, frames rendered in another, and the
//! per-frame statistics the timeline plot shows. The GUI only sends
//! requests and polls results, so it never waits on computation; a waker
//! ([`Session::set_waker`]) tells it when there is something new to poll.
//! Above the session, the [`Editor`] holds the editor's policy (opening,
//! presets, playback, the preview scheduler), driven by commands.

pub mod document;
pub mod editor;
pub mod export_job;
mod render_worker;
mod state_worker;
pub mod workers;

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

pub use crate::pipeline::{ExportRequest, FrameStats, Framing, Renderer};
pub use document::{Document, PresetLoad, PresetRef};
pub use editor::{Command, Editor, EditorConfig, InputSource, KeyEdit, Playback, PlaybackCommand};
pub use export_job::ExportJob;
pub use render_worker::{Detail, GpuPreview, Overlay, OverlayData, RenderRequest, RenderResult};
pub use workers::Workers;

use crate::params::{AirEmitter, Params};
use crate::sequence::Simulation;
use crate::state::{StateMemory, VisualFrame, VisualTimeline};

/// State shared between the workers and the UI.
pub(crate) struct Shared {
    /// The visual state for the current parameters, within its memory
    /// budget: the state worker steps it on, the render worker takes its
    /// frames (those let go are computed again from a checkpoint). The UI
    /// thread never locks it.
    pub timeline: Mutex<VisualTimeline>,
    /// Frames of `timeline` computed so far (a prefix), without the lock.
    pub ready: AtomicUsize,
    /// `timeline`'s memory after its last change, without the lock.
    pub memory: Mutex<StateMemory>,
    pub stats: Mutex<Vec<FrameStats>>,
    /// Bumped whenever the visual state is dropped and restarted.
    pub generation: AtomicU64,
    /// Frames whose water measure is done.
    pub measured: AtomicUsize,
    pub error: Mutex<Option<Arc<SessionError>>>,
    pub shutdown: AtomicBool,
    /// The id of the newest render request: the render worker stops a
    /// render of an older one mid-way.
    pub latest_request: AtomicU64,
    /// Called by the workers whenever a result is ready to poll.
    pub waker: Mutex<Option<Waker>>,
}

/// What went wrong in the session's background work.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A frame could not be read (rendering or measuring it).
    #[error(transparent)]
    Read(#[from] crate::formats::ReadError),
    /// The visual state could not be computed.
    #[error(transparent)]
    State(#[from] crate::state::TimelineError),
    /// The GPU preview was asked for and the CPU drew the frame.
    #[error("GPU preview failed, drawing on the CPU: {0}")]
    GpuFallback(crate::render::GpuFailure),
}

/// What the workers call when they have a result (the editor asks egui to
/// repaint).
pub type Waker = Arc<dyn Fn() + Send + Sync>;

impl Shared {
    /// Records a worker's error (shown by the editor) and wakes the UI.
    pub(crate) fn fail(&self, error: SessionError) {
        *self.error.lock().unwrap_or_else(|e| e.into_inner()) = Some(Arc::new(error));
        self.wake();
    }

    /// Tells the UI there is something new to poll.
    pub(crate) fn wake(&self) {
        let waker = self.waker.lock().unwrap_or_else(|e| e.into_inner()).clone();
        if let Some(wake) = waker {
            wake();
        }
    }

    /// After the timeline dropped its state: the statistics go too, and
    /// everything is computed again from the first frame, under a new
    /// generation. Called with the timeline locked.
    pub(crate) fn restart(&self, timeline: &VisualTimeline) {
        self.generation.fetch_add(1, Ordering::Relaxed);
        // The frames the timeline kept (before the first keyed change of a
        // state parameter) keep their numbers.
        let kept = timeline.ready();
        self.ready.store(kept, Ordering::Relaxed);
        self.stats
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .truncate(kept);
        let measured = self.measured.load(Ordering::Relaxed).min(kept);
        self.measured.store(measured, Ordering::Relaxed);
        self.note_memory(timeline);
    }

    /// Records the timeline's memory for the status bar.
    pub(crate) fn note_memory(&self, timeline: &VisualTimeline) {
        *self.memory.lock().unwrap_or_else(|e| e.into_inner()) = timeline.memory();
    }

    pub(crate) fn lock_timeline(&self) -> std::sync::MutexGuard<'_, VisualTimeline> {
        self.timeline.lock().unwrap_or_else(|e| e.into_inner())
    }
}

pub(crate) enum StateCommand {
    SetParams(Box<Params>, Vec<AirEmitter>),
}

/// A loaded simulation and its workers.
pub struct Session {
    sim: Arc<Simulation>,
    shared: Arc<Shared>,
    state_tx: Sender<StateCommand>,
    render_tx: Sender<RenderRequest>,
    render_rx: Receiver<RenderResult>,
    threads: Vec<JoinHandle<()>>,
    next_request: u64,
}

impl Session {
    /// Starts computing the visual state of `sim` with `params`, kept
    /// within the default budget ([`crate::state::DEFAULT_STATE_BUDGET`]).
    pub fn new(sim: Arc<Simulation>, params: &Params, emitters: &[AirEmitter]) -> Self {
        Self::with_gpu(
            sim,
            params,
            emitters,
            None,
            crate::state::DEFAULT_STATE_BUDGET,
        )
    }

    /// As [`Session::new`], with a GPU renderer for frames that ask for
    /// [`Renderer::Gpu`] and the visual state kept within `state_budget`
    /// bytes.
    pub fn with_gpu(
        sim: Arc<Simulation>,
        params: &Params,
        emitters: &[AirEmitter],
        gpu: Option<GpuPreview>,
        state_budget: usize,
    ) -> Self {
        Self::with_workers(
            sim,
            params,
            emitters,
            gpu,
            state_budget,
            &Workers::default(),
        )
    }

    /// As [`Session::with_gpu`], its two threads spawned in `workers`
    /// (`kanagawa-state`, `kanagawa-render`; both end when it is dropped).
    pub fn with_workers(
        sim: Arc<Simulation>,
        params: &Params,
        emitters: &[AirEmitter],
        gpu: Option<GpuPreview>,
        state_budget: usize,
        workers: &Workers,
    ) -> Self {
        let timeline = VisualTimeline::new(sim.clone(), params, emitters).with_budget(state_budget);
        let shared = Arc::new(Shared {
            memory: Mutex::new(timeline.memory()),
            timeline: Mutex::new(timeline),
            ready: AtomicUsize::new(0),
            stats: Mutex::new(Vec::new()),
            generation: AtomicU64::new(0),
            measured: AtomicUsize::new(0),
            error: Mutex::new(None),
            shutdown: AtomicBool::new(false),
            latest_request: AtomicU64::new(0),
            waker: Mutex::new(None),
        });
        let (state_tx, state_rx) = channel();
        let (render_tx, render_rx_worker) = channel();
        let (result_tx, render_rx) = channel();
        let state = {
            let (sim, shared, params) = (sim.clone(), shared.clone(), params.clone());
            workers
                .spawn("kanagawa-state", move || {
                    state_worker::run(sim, shared, params, state_rx)
                })
                .expect("spawn the state thread")
        };
        let render = {
            let (sim, shared) = (sim.clone(), shared.clone());
            workers
                .spawn("kanagawa-render", move || {
                    render_worker::run(sim, shared, render_rx_worker, result_tx, gpu)
                })
                .expect("spawn the render thread")
        };
        Self {
            sim,
            shared,
            state_tx,
            render_tx,
            render_rx,
            threads: vec![state, render],
            next_request: 1,
        }
    }

    pub fn simulation(&self) -> &Arc<Simulation> {
        &self.sim
    }

    /// New parameters: a state change restarts the visual state in the
    /// background; a shape change only re-measures the water.
    pub fn set_params(&self, params: &Params, emitters: &[AirEmitter]) {
        let _ = self.state_tx.send(StateCommand::SetParams(
            Box::new(params.clone()),
            emitters.to_vec(),
        ));
    }

    /// Frames whose visual state is ready (a prefix of the sequence).
    pub fn ready_frames(&self) -> usize {
        self.shared.ready.load(Ordering::Relaxed)
    }

    /// The memory the visual state keeps, and its budget.
    pub fn state_memory(&self) -> StateMemory {
        *self.shared.memory.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Frames whose water area/volume is measured.
    pub fn measured_frames(&self) -> usize {
        self.shared.measured.load(Ordering::Relaxed)
    }

    pub fn generation(&self) -> u64 {
        self.shared.generation.load(Ordering::Relaxed)
    }

    /// The visual state of a ready frame, computed again from a checkpoint
    /// if it was let go. It waits for the state worker's step under way: for
    /// tools and tests, not the UI thread.
    pub fn visual_frame(&self, index: usize) -> Option<Arc<VisualFrame>> {
        let mut timeline = self.shared.lock_timeline();
        if index >= timeline.ready() {
            return None;
        }
        let frame = timeline.get(index).ok();
        self.shared.note_memory(&timeline);
        frame
    }

    pub fn stats(&self) -> Vec<FrameStats> {
        self.shared
            .stats
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// An error of the background work (e.g. a frame that cannot be read).
    pub fn error(&self) -> Option<Arc<SessionError>> {
        self.shared
            .error
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Calls `wake` (from a worker thread) whenever a render, a frame of
    /// the visual state, a water measure or an error is ready to poll, so
    /// the UI shows it on its next frame instead of polling on a timer.
    pub fn set_waker(&self, wake: impl Fn() + Send + Sync + 'static) {
        *self.shared.waker.lock().unwrap_or_else(|e| e.into_inner()) = Some(Arc::new(wake));
    }

    /// Asks for a frame to be rendered; returns the request's id. Older
    /// requests still waiting are dropped in favour of the newest, and the
    /// render of an older one under way is stopped (it sends no image).
    pub fn request_render(&mut self, mut request: RenderRequest) -> u64 {
        request.id = self.next_request;
        self.next_request += 1;
        let id = request.id;
        self.shared.latest_request.store(id, Ordering::Relaxed);
        let _ = self.render_tx.send(request);
        id
    }

    /// The newest finished render, if any arrived since the last call.
    pub fn poll_render(&self) -> Option<RenderResult> {
        let mut latest = None;
        while let Ok(result) = self.render_rx.try_recv() {
            latest = Some(result);
        }
        latest
    }

    /// Blocks until a render arrives (for tools and tests, not the UI).
    pub fn wait_render(&self, timeout: std::time::Duration) -> Option<RenderResult> {
        self.render_rx.recv_timeout(timeout).ok()
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, Ordering::Relaxed);
        // Dropping the senders wakes both workers.
        let (dead_state, _) = channel();
        let (dead_render, _) = channel();
        drop(std::mem::replace(&mut self.state_tx, dead_state));
        drop(std::mem::replace(&mut self.render_tx, dead_render));
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
