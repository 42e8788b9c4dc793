//! The background threads of an editor (or a session), by name, while
//! they run: every worker is spawned through a [`Workers`] set and leaves
//! it when its work is over (even by a panic), so the editor and its tests
//! can tell that a cancelled load, simulation or export really stopped.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// A set of running worker threads, shared by cloning.
#[derive(Clone, Default)]
pub struct Workers {
    live: Arc<Mutex<Vec<(u64, &'static str)>>>,
    next: Arc<AtomicU64>,
}

/// Removes its worker from the set when dropped (the end of the thread's
/// work, or its unwinding).
struct Registration {
    live: Arc<Mutex<Vec<(u64, &'static str)>>>,
    id: u64,
}

impl Drop for Registration {
    fn drop(&mut self) {
        self.live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .retain(|(id, _)| *id != self.id);
    }
}

impl Workers {
    /// Spawns a named thread that counts as live until `work` returns.
    /// It is in the set before this returns, so a job just started is
    /// never missed.
    pub fn spawn<T: Send + 'static>(
        &self,
        name: &'static str,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> std::io::Result<JoinHandle<T>> {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        self.live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((id, name));
        let registration = Registration {
            live: self.live.clone(),
            id,
        };
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let _registration = registration;
                work()
            })
        // A failed spawn drops the closure, and with it the registration.
    }

    /// The names of the workers still running (one entry per thread).
    pub fn live(&self) -> Vec<&'static str> {
        self.live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .map(|(_, name)| *name)
            .collect()
    }

    /// How many workers of this name are running.
    pub fn count(&self, name: &str) -> usize {
        self.live().iter().filter(|n| **n == name).count()
    }
}

impl std::fmt::Debug for Workers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Workers").field(&self.live()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_worker_is_live_until_its_work_returns_or_panics() {
        let workers = Workers::default();
        let (go, wait) = std::sync::mpsc::channel::<()>();
        let handle = workers
            .spawn("kanagawa-test", move || {
                let _ = wait.recv();
            })
            .unwrap();
        assert_eq!(workers.live(), ["kanagawa-test"]);
        go.send(()).unwrap();
        handle.join().unwrap();
        assert!(workers.live().is_empty());
        let handle = workers
            .spawn("kanagawa-panics", || panic!("a worker's bug"))
            .unwrap();
        assert!(handle.join().is_err());
        assert!(workers.live().is_empty());
    }
}
