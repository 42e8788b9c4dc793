//! The background thread that computes the visual state frame by frame,
//! then measures the water of each frame, restarting whenever parameters
//! change.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, TryRecvError};

use super::{FrameStats, Shared, StateCommand};
use crate::params::{AirEmitter, ParamGroup, Params};
use crate::pipeline::water_measure;
use crate::sequence::Simulation;
use crate::state::VisualTimeline;

pub(crate) fn run(
    sim: Arc<Simulation>,
    shared: Arc<Shared>,
    params: Params,
    emitters: Vec<AirEmitter>,
    commands: Receiver<StateCommand>,
) {
    let mut timeline = VisualTimeline::new(sim.clone(), &params, &emitters);
    let mut params = params;
    loop {
        if shared.shutdown.load(Ordering::Relaxed) {
            return;
        }
        // Take every pending command; block only when there is nothing to do.
        let done =
            timeline.ready() >= sim.len() && shared.measured.load(Ordering::Relaxed) >= sim.len();
        let command = if done {
            match commands.recv() {
                Ok(c) => Some(c),
                Err(_) => return,
            }
        } else {
            match commands.try_recv() {
                Ok(c) => Some(c),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => return,
            }
        };
        if let Some(StateCommand::SetParams(new, new_emitters)) = command {
            let groups = params.changed_groups(&new);
            let invalidated = timeline.set_params(&new, &new_emitters);
            params = *new;
            if invalidated {
                shared.restart();
            } else if groups.contains(&ParamGroup::Shape) {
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
        if timeline.ready() < sim.len() {
            match timeline.step() {
                Ok(Some(k)) => {
                    let frame = timeline.get(k).expect("just computed");
                    shared
                        .stats
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(FrameStats::of_state(&frame));
                    shared
                        .frames
                        .write()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(frame);
                    shared.wake();
                }
                Ok(None) => {}
                Err(e) => {
                    shared.fail(e.into());
                    // Wait for new parameters (or shutdown) instead of spinning.
                    match commands.recv() {
                        Ok(StateCommand::SetParams(new, new_emitters)) => {
                            *shared.error.lock().unwrap_or_else(|e| e.into_inner()) = None;
                            timeline.set_params(&new, &new_emitters);
                            params = *new;
                            shared.restart();
                        }
                        Err(_) => return,
                    }
                }
            }
            continue;
        }
        // All states ready: measure the water of the next frame.
        let k = shared.measured.load(Ordering::Relaxed);
        if k < sim.len() {
            let Some(visual) = timeline.get(k) else {
                continue;
            };
            match water_measure(&sim, k, &visual, &params) {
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
                    shared.fail(e.into());
                }
            }
        }
    }
}
