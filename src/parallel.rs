//! How per-particle work runs — on all cores, or on one as the reference —
//! shared by every stage (kinematics, the solver, the state machine and the
//! renderers). Every parallel pass in kanagawa computes each element the
//! same way as its sequential twin, so both give the same bytes (tested on
//! 2 and 3 threads).

use rayon::prelude::*;

/// How per-particle work is run: on all cores, or on one (the reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Execution {
    #[default]
    Parallel,
    Sequential,
}

/// Maps a per-element computation in either execution mode; the result is
/// identical in both since each element is computed the same way.
pub(crate) fn map_indices<T: Send>(
    n: usize,
    execution: Execution,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
    match execution {
        Execution::Parallel => (0..n).into_par_iter().map(f).collect(),
        Execution::Sequential => (0..n).map(f).collect(),
    }
}

/// A way to stop long work early (the editor's preview stops an outdated
/// render when a newer request arrives). Checked between stages and per row
/// of the CPU 3D ray caster; work that sees it set returns no result, never
/// a partial one.
#[derive(Clone, Copy, Default)]
pub struct Cancel<'a>(Option<&'a (dyn Fn() -> bool + Sync)>);

impl<'a> Cancel<'a> {
    /// Never cancelled (the CLI, export, tests).
    pub const NEVER: Cancel<'static> = Cancel(None);

    /// Cancelled once `cancelled` returns true.
    pub fn when(cancelled: &'a (dyn Fn() -> bool + Sync)) -> Self {
        Self(Some(cancelled))
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.is_some_and(|f| f())
    }
}

impl std::fmt::Debug for Cancel<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Cancel"
        } else {
            "Cancel::NEVER"
        })
    }
}
