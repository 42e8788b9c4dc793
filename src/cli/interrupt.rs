//! Ctrl-C for long commands (`export`, `mesh`): the first one asks the
//! command to stop and clean up (no partial file is left), a second one
//! ends the program at once.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by Ctrl-C.
pub(super) static CANCEL: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    CANCEL.store(true, Ordering::Relaxed);
    // A second Ctrl-C ends the program at once.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
    }
}

/// Installs the Ctrl-C handler; also ignores SIGPIPE, so that a child
/// (ffmpeg) failing early is an error to report rather than the end.
pub(super) fn install() {
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
        libc::signal(
            libc::SIGINT,
            on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
}

/// True once Ctrl-C was pressed.
pub(super) fn interrupted() -> bool {
    CANCEL.load(Ordering::Relaxed)
}
