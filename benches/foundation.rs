//! Foundation benchmarks: reading frames and per-frame kinematics, on the
//! real dambreak3d frames (when ../shared/data is there) and on synthetic
//! 20K (2D), 190K and 1M (3D) particle sets. Prints a table.
//!
//! `cargo bench --bench foundation` (add `-- --quick` for fewer repetitions).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use kanagawa::formats::{self, bgeo};
use kanagawa::kinematics::{Kinematics, KinematicsInput, KinematicsParams, NeighbourLists};
use kanagawa::parallel::Execution;
use kanagawa::sequence::{Dimension, ParticleFrame, Simulation, SimulationOptions};
use kanagawa::synthetic::liquid_block;

struct Row {
    case: String,
    particles: usize,
    median: Duration,
    min: Duration,
    target_ms: Option<f64>,
}

/// Median and minimum of `runs` timed calls (after one warm-up).
fn time(runs: usize, mut f: impl FnMut()) -> (Duration, Duration) {
    f();
    let mut samples: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    samples.sort();
    (samples[samples.len() / 2], samples[0])
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Median and minimum of `gzip -dc FILE > /dev/null` as a process (`None`,
/// with a note, where there is no gzip).
fn gunzip_command(path: &std::path::Path, runs: usize) -> Option<(Duration, Duration)> {
    let run = || {
        std::process::Command::new("gzip")
            .arg("-dc")
            .arg(path)
            .stdout(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !run() {
        eprintln!("note: no gzip -dc row (gzip did not run)");
        return None;
    }
    Some(time(runs, || {
        run();
    }))
}

fn kinematics_row(
    case: &str,
    frame: &ParticleFrame,
    dimension: Dimension,
    radius: f32,
    runs: usize,
    target_ms: Option<f64>,
) -> Row {
    let input = KinematicsInput {
        positions: &frame.positions,
        velocities: &frame.velocities,
        dimension,
        radius,
        rest_density: 1000.0,
        masses: None,
    };
    let params = KinematicsParams::default();
    let (median, min) = time(runs, || {
        std::hint::black_box(Kinematics::compute(input, &params));
    });
    Row {
        case: case.into(),
        particles: frame.len(),
        median,
        min,
        target_ms,
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = |n: usize| if quick { n.div_ceil(3).max(2) } else { n };
    let mut rows = Vec::new();
    let radius = 0.01;

    let data =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/splishsplash/dambreak3d");
    if data.is_dir() {
        let sim = Simulation::open(&data.join("partio"), SimulationOptions::default())
            .expect("dambreak3d opens");
        let files: Vec<PathBuf> = (0..sim.len())
            .map(|i| sim.path(i).unwrap().to_path_buf())
            .collect();
        let (median, min) = time(runs(5), || {
            for f in &files {
                std::hint::black_box(formats::read_file(f).unwrap());
            }
        });
        let n = sim.frame(0).unwrap().len();
        rows.push(Row {
            case: "read dambreak3d .bgeo (per frame)".into(),
            particles: n,
            median: median / files.len() as u32,
            min: min / files.len() as u32,
            target_ms: None,
        });
        let vtk = data.join("vtk/ParticleData_Fluid_33.vtk");
        let (median, min) = time(runs(20), || {
            std::hint::black_box(formats::read_file(&vtk).unwrap());
        });
        rows.push(Row {
            case: "read dambreak3d .vtk".into(),
            particles: n,
            median,
            min,
            target_ms: None,
        });
        let frames: Vec<_> = (0..sim.len()).map(|i| sim.frame(i).unwrap()).collect();
        let params = KinematicsParams::default();
        let (median, min) = time(runs(5), || {
            for f in &frames {
                let input = KinematicsInput {
                    positions: &f.positions,
                    velocities: &f.velocities,
                    dimension: Dimension::Three,
                    radius: sim.radius(),
                    rest_density: 1000.0,
                    masses: None,
                };
                std::hint::black_box(Kinematics::compute(input, &params));
            }
        });
        rows.push(Row {
            case: "kinematics dambreak3d (per frame)".into(),
            particles: n,
            median: median / frames.len() as u32,
            min: min / frames.len() as u32,
            target_ms: None,
        });
    } else {
        eprintln!(
            "note: {} is missing; real-data rows skipped",
            data.display()
        );
    }

    let tmp = std::env::temp_dir().join(format!("kanagawa-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    for (label, count, dimension, kin_target, read_target) in [
        ("20K 2D", 20_000, Dimension::Two, Some(10.0), None),
        (
            "190K 3D",
            190_000,
            Dimension::Three,
            Some(150.0),
            Some(100.0),
        ),
        ("1M 3D", 1_000_000, Dimension::Three, None, None),
    ] {
        let raw = liquid_block(count, radius, dimension, 1);
        let path = tmp.join(format!("block_{count}.bgeo"));
        bgeo::write(std::fs::File::create(&path).expect("create"), &raw).expect("write bgeo");
        let big = count >= 1_000_000;
        let (median, min) = time(runs(if big { 3 } else { 10 }), || {
            std::hint::black_box(formats::read_file(&path).unwrap());
        });
        rows.push(Row {
            case: format!("read {label} .bgeo.gz"),
            particles: count,
            median,
            min,
            target_ms: read_target,
        });
        if big {
            // The yardstick for reading a big frame: at most 2×
            // what `gzip -dc FILE > /dev/null` takes for the same file.
            if let Some((g_median, g_min)) = gunzip_command(&path, runs(3)) {
                rows.push(Row {
                    case: format!(
                        "  gzip -dc of it (read / gzip {:.2}×)",
                        ms(median) / ms(g_median)
                    ),
                    particles: count,
                    median: g_median,
                    min: g_min,
                    target_ms: None,
                });
            }
        }
        let frame = ParticleFrame::from_raw(&raw, 0, 0.0, dimension).expect("valid frame");
        let (median, min) = time(runs(if big { 3 } else { 10 }), || {
            std::hint::black_box(NeighbourLists::build(
                &frame.positions,
                4.0 * radius,
                dimension,
                Execution::Parallel,
            ));
        });
        rows.push(Row {
            case: format!("  of which neighbour lists {label}"),
            particles: count,
            median,
            min,
            target_ms: None,
        });
        rows.push(kinematics_row(
            &format!("kinematics {label}"),
            &frame,
            dimension,
            radius,
            runs(if big { 3 } else { 10 }),
            kin_target,
        ));
    }
    let _ = std::fs::remove_dir_all(&tmp);

    println!(
        "\n{:<38} {:>10} {:>12} {:>10} {:>10}  status",
        "case", "particles", "median ms", "min ms", "target"
    );
    println!("{}", "-".repeat(92));
    for r in &rows {
        let (target, status) = match r.target_ms {
            Some(t) => (
                format!("≤ {t:.0}"),
                if ms(r.median) <= t { "ok" } else { "MISSED" },
            ),
            None => ("-".into(), ""),
        };
        println!(
            "{:<38} {:>10} {:>12.2} {:>10.2} {:>10}  {status}",
            r.case,
            r.particles,
            ms(r.median),
            ms(r.min),
            target
        );
    }
    println!("\n{} threads", rayon::current_num_threads());
}
