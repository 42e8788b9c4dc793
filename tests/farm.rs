//! The Flamenco job type (`farm/flamenco/kanagawa.js`): its job compiler,
//! run by Node with a stand-in for Flamenco's `author` API, makes a state
//! task and one render task per chunk after it; the commands it makes,
//! run in order, render the frames of one whole run. Without Node the
//! test is skipped with a note, except under CI=true, where it fails.

mod common;

use std::path::PathBuf;
use std::process::Command;

/// Runs `command` and fails the test, with its output, unless it succeeds.
fn run_ok(command: &mut Command) -> std::process::Output {
    let out = command.output().unwrap();
    assert!(
        out.status.success(),
        "{command:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Frames `frames` of the folders `a` and `b` are equal byte for byte.
fn assert_same_frames(
    a: &std::path::Path,
    b: &std::path::Path,
    frames: std::ops::RangeInclusive<u32>,
) {
    for k in frames {
        let name = format!("frame_{k:04}.png");
        assert_eq!(
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap(),
            "{name}: the chunks and the whole run differ"
        );
    }
}

fn compile_job(settings: serde_json::Value) -> Option<serde_json::Value> {
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("farm/flamenco/compile_job_test.js");
    let job = serde_json::json!({ "settings": settings }).to_string();
    let out = match Command::new("node").arg(&script).arg(job).output() {
        Ok(out) => out,
        Err(e) => {
            let ci = common::ci();
            assert!(
                !ci,
                "CI=true but Node is missing ({e}): apt-get install nodejs"
            );
            eprintln!("note: no Node ({e}); skipping the Flamenco job type test");
            return None;
        }
    };
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn the_flamenco_job_renders_in_chunks_the_frames_of_one_run() {
    let data = require_data!();
    let input = data.join("splishsplash/dambreak2d");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("renders");
    let exe = env!("CARGO_BIN_EXE_kanagawa");
    let Some(job) = compile_job(serde_json::json!({
        "kanagawa": exe,
        "input": input,
        "preset": "wave-2d",
        "frames": "3-14",
        "chunk_size": 5,
        "size": "96x54",
        "render_output_path": out,
        "extra_args": "--set water_fill=#204080",
    })) else {
        return;
    };
    assert_eq!(job["label"], "Kanagawa Render");
    let tasks = job["tasks"].as_array().unwrap();
    let names: Vec<&str> = tasks.iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "visual-state",
            "render-3..7",
            "render-8..12",
            "render-13..14"
        ]
    );
    for task in &tasks[1..] {
        assert_eq!(task["dependencies"], serde_json::json!(["visual-state"]));
    }
    // Run the tasks' commands in order, as workers would.
    for task in tasks {
        for command in task["commands"].as_array().unwrap() {
            assert_eq!(command["type"], "exec");
            let p = &command["parameters"];
            let args: Vec<&str> = p["args"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_str().unwrap())
                .collect();
            run_ok(Command::new(p["exe"].as_str().unwrap()).args(&args));
        }
    }
    // One whole run, from the same state file (so it frames the scene the same).
    let whole = dir.path().join("whole");
    let state = out.join("kanagawa.state");
    run_ok(
        Command::new(exe)
            .arg("render")
            .arg(&input)
            .args([
                "--preset", "wave-2d", "--size", "96x54", "--frames", "3..14",
            ])
            .args(["--set", "water_fill=#204080", "--state"])
            .arg(&state)
            .arg("--out")
            .arg(&whole),
    );
    assert_same_frames(&out, &whole, 3..=14);
    // A bad frame range is the compiler's clear error.
    let bad = compile_job(serde_json::json!({
        "kanagawa": exe, "input": input, "preset": "wave-2d", "frames": "20-3",
        "chunk_size": 5, "size": "96x54", "render_output_path": out,
    }))
    .unwrap();
    assert!(
        bad["error"].as_str().unwrap().contains("after the last"),
        "{bad}"
    );
}

/// A single-node Slurm cluster on this machine (`farm/slurm/localhost.sh
/// start`), for as long as the guard lives: the `SLURM_CONF` its commands
/// need, and whether this test started it (then it stops it again).
struct SlurmCluster {
    conf: String,
    started: bool,
}

impl SlurmCluster {
    /// `None` where Slurm is not installed or cannot be started here
    /// (with a note), except under CI=true, where that fails.
    fn start() -> Option<Self> {
        let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("farm/slurm/localhost.sh");
        let was_up = Command::new(&script)
            .arg("status")
            .output()
            .is_ok_and(|o| o.status.success());
        let out = Command::new(&script).arg("start").output().unwrap();
        if !out.status.success() {
            let why = String::from_utf8_lossy(&out.stderr);
            assert!(
                !common::ci(),
                "CI=true but no Slurm cluster could be started: {why}"
            );
            eprintln!("note: skipping the Slurm test: {why}");
            return None;
        }
        let line = String::from_utf8_lossy(&out.stdout);
        let conf = line
            .trim()
            .strip_prefix("export SLURM_CONF=")
            .unwrap_or_else(|| panic!("localhost.sh start printed {line:?}"))
            .to_string();
        Some(Self {
            conf,
            started: !was_up,
        })
    }
}

impl Drop for SlurmCluster {
    fn drop(&mut self) {
        if self.started {
            let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("farm/slurm/localhost.sh");
            let _ = Command::new(script).arg("stop").output();
        }
    }
}

fn chunk_names(listing: &str) -> Vec<&str> {
    listing
        .lines()
        .filter(|l| l.starts_with("render-"))
        .collect()
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn a_slurm_job_array_renders_the_bytes_of_one_whole_run() {
    let data = require_data!();
    let input = data.join("splishsplash/dambreak2d");
    let Some(cluster) = SlurmCluster::start() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("renders");
    let exe = env!("CARGO_BIN_EXE_kanagawa");
    let view = "-0.4,-0.02,2.02,1.34";
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("farm/slurm/render.sh");
    let run = &mut Command::new(&script);
    run.env("SLURM_CONF", &cluster.conf)
        .args(["--kanagawa", exe, "--input"])
        .arg(&input)
        .args([
            "--preset",
            "wave-2d",
            "--frames",
            "3..14",
            "--chunk-size",
            "5",
        ])
        .args(["--size", "96x54", "--view", view, "--out"])
        .arg(&out)
        .args(["--wait", "--", "--set", "water_fill=#204080"]);
    let listing = String::from_utf8_lossy(&run_ok(run).stdout).to_string();
    let chunks = chunk_names(&listing);
    assert_eq!(chunks, ["render-3..7", "render-8..12", "render-13..14"]);
    // The Flamenco job type makes the same chunks of the same settings.
    if let Some(job) = compile_job(serde_json::json!({
        "kanagawa": exe, "input": input, "preset": "wave-2d", "frames": "3-14",
        "chunk_size": 5, "size": "96x54", "render_output_path": out,
    })) {
        let names: Vec<&str> = job["tasks"].as_array().unwrap()[1..]
            .iter()
            .map(|t| t["name"].as_str().unwrap())
            .collect();
        assert_eq!(names, chunks);
    }
    // One whole run without a state file, framed by the same view.
    let whole = dir.path().join("whole");
    run_ok(
        Command::new(exe)
            .arg("render")
            .arg(&input)
            .args([
                "--preset", "wave-2d", "--size", "96x54", "--frames", "3..14",
            ])
            .args(["--view", view, "--set", "water_fill=#204080"])
            .arg("--out")
            .arg(&whole),
    );
    assert_same_frames(&out, &whole, 3..=14);
    // A state job that fails (an unknown preset) fails the whole job, and
    // no chunk is rendered.
    let bad_out = dir.path().join("bad");
    let run = Command::new(&script)
        .env("SLURM_CONF", &cluster.conf)
        .args(["--kanagawa", exe, "--input"])
        .arg(&input)
        .args(["--preset", "no-such-preset", "--frames", "3..4", "--out"])
        .arg(&bad_out)
        .arg("--wait")
        .output()
        .unwrap();
    assert!(!run.status.success());
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("FAILED"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(!bad_out.join("frame_0003.png").exists());
}
