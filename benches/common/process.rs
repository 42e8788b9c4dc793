//! What the benchmarks that time whole processes share: the release binary
//! beside the bench, and a child's wall time and peak RSS.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Runs `command` (its output dropped) and returns its peak resident set
/// (MB, by `wait4`) and wall time; `None`, with a note, when it cannot
/// start or fails.
pub fn peak_rss(mut command: std::process::Command) -> Option<(f64, Duration)> {
    let start = Instant::now();
    // Reaped by `wait4` below, which also gives the peak RSS.
    #[allow(clippy::zombie_processes)]
    let child = command
        .stdout(std::process::Stdio::null())
        .spawn()
        .map_err(|e| eprintln!("note: {command:?} did not start: {e}"))
        .ok()?;
    let mut status = 0;
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    if waited != pid || !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
        eprintln!("note: {command:?} failed");
        return None;
    }
    Some((usage.ru_maxrss as f64 / 1024.0, start.elapsed()))
}

/// The `kanagawa` binary of the same build as the running bench
/// (target/release/deps/<bench>-… → target/release/kanagawa).
pub fn kanagawa() -> PathBuf {
    let exe = std::env::current_exe().expect("bench path");
    exe.parent()
        .and_then(Path::parent)
        .map(|d| d.join("kanagawa"))
        .filter(|p| p.exists())
        .expect("build the binary first: cargo build --release")
}
