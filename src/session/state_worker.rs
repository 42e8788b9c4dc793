//! The background thread that computes the visual state frame by frame,
//! then measures the water of each frame, restarting whenever parameters
//! change. The timeline lives in [`Shared`] so the render worker can take
//! frames from it; this thread holds its lock only for one step at a time.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, TryRecvError};

use super::{FrameStats, Shared, StateCommand};
use crate::params::{ParamGroup, Params};
use crate::pipeline::water_measure;
use crate::sequence::Simulation;

/// The next command: waits for one when there is nothing else to do
/// (`done`), else takes one if any is pending (`Some(None)`: none);
/// `None` once the session is gone.
fn next_command(commands: &Receiver<StateCommand>, done: bool) -> Option<Option<StateCommand>> {
    if done {
        return commands.recv().ok().map(Some);
    }
    match commands.try_recv() {
        Ok(c) => Some(Some(c)),
        Err(TryRecvError::Empty) => Some(None),
        Err(TryRecvError::Disconnected) => None,
    }
}

pub(crate) fn run(
    sim: Arc<Simulation>,
    shared: Arc<Shared>,
    params: Params,
    commands: Receiver<StateCommand>,
) {
    let mut params = params;
    loop {
        if shared.shutdown.load(Ordering::Relaxed) {
            return;
        }
        let ready = shared.ready.load(Ordering::Relaxed);
        let done = ready >= sim.len() && shared.measured.load(Ordering::Relaxed) >= sim.len();
        let Some(command) = next_command(&commands, done) else {
            return;
        };
        if let Some(StateCommand::SetParams(new, new_emitters)) = command {
            let groups = params.changed_groups(&new);
            let mut timeline = shared.lock_timeline();
            let invalidated = timeline.set_params(&new, &new_emitters);
            params = *new;
            if invalidated {
                shared.restart(&timeline);
            }
            if groups.contains(&ParamGroup::Shape) {
                // The water layer's shape changed: measure again.
                shared.measured.store(0, Ordering::Relaxed);
                for s in shared
                    .stats
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .iter_mut()
                {
                    s.water = None;
                }
            }
            continue;
        }
        if ready < sim.len() {
            let stepped = {
                let mut timeline = shared.lock_timeline();
                let stepped = timeline
                    .step()
                    .map(|k| k.and_then(|k| timeline.cached(k).map(|f| (k, f))));
                shared.note_memory(&timeline);
                stepped
            };
            match stepped {
                Ok(Some((k, frame))) => {
                    shared
                        .stats
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(FrameStats::of_state(&frame));
                    shared.ready.store(k + 1, Ordering::Relaxed);
                    shared.wake();
                }
                Ok(None) => {}
                Err(e) => {
                    shared.fail(e.into());
                    // Wait for new parameters (or shutdown) instead of spinning.
                    match commands.recv() {
                        Ok(StateCommand::SetParams(new, new_emitters)) => {
                            *shared.error.lock().unwrap_or_else(|e| e.into_inner()) = None;
                            let mut timeline = shared.lock_timeline();
                            timeline.set_params(&new, &new_emitters);
                            params = *new;
                            // From the first frame, the failed one tried again.
                            timeline.clear();
                            shared.restart(&timeline);
                        }
                        Err(_) => return,
                    }
                }
            }
            continue;
        }
        // All states ready: measure the water of the next frame (in order,
        // so a frame let go is computed again from the one before).
        let k = shared.measured.load(Ordering::Relaxed);
        if k < sim.len() {
            let visual = {
                let mut timeline = shared.lock_timeline();
                let visual = timeline.get(k);
                shared.note_memory(&timeline);
                visual
            };
            let measured = match visual {
                Ok(visual) => water_measure(&sim, k, &visual, &params).map_err(Into::into),
                Err(e) => Err(e.into()),
            };
            match measured {
                Ok(water) => {
                    if let Some(s) = shared
                        .stats
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .get_mut(k)
                    {
                        s.water = Some(water);
                    }
                    shared.measured.store(k + 1, Ordering::Relaxed);
                    shared.wake();
                }
                Err(e) => {
                    shared.measured.store(sim.len(), Ordering::Relaxed);
                    shared.fail(e);
                }
            }
        }
    }
}
