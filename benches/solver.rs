//! Built-in solver benchmarks: for every built-in scene and each of its
//! sizes (the paper's particle counts), solver steps per second and
//! wall-clock time per exported frame (25 fps) over the first simulated
//! frames, plus the end-to-end time of the embedded default scene
//! (`kanagawa simulate` with no scene: solve + write .bgeo). Prints a table.
//!
//! `cargo bench --bench solver` (add `-- --quick` to measure fewer frames,
//! `-- SCENE...` to run only some scenes).

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use kanagawa::kinematics::NeighbourLists;
use kanagawa::parallel::Execution;
use kanagawa::scenes::{self, SCENES, default_scene};
use kanagawa::sequence::Dimension;

struct Row {
    case: String,
    particles: usize,
    radius: f32,
    frames: usize,
    steps: u64,
    wall: f64,
    density_iterations: f64,
    divergence_iterations: f64,
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let quick = args.iter().any(|a| a == "--quick");
    let only: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    for info in SCENES {
        if !only.is_empty() && !only.iter().any(|o| o.as_str() == info.name) {
            continue;
        }
        let mut sizes: Vec<usize> = info.sizes.to_vec();
        if !sizes.contains(&info.default_particles) {
            sizes.push(info.default_particles);
        }
        sizes.sort();
        for &n in &sizes {
            let spec = scenes::scene(info.name, Some(n), 1).expect("built-in scene");
            // Frames measured: fewer for the big 3D runs.
            let frames = match (info.dimension, n, quick) {
                (_, _, true) => 2,
                (Dimension::Two, _, _) => 10,
                (Dimension::Three, n, _) if n >= 100_000 => 2,
                (Dimension::Three, _, _) => 5,
            };
            let mut solver = spec.solver(Execution::Parallel).expect("solver");
            let (mut di, mut vi, mut count) = (0usize, 0usize, 0usize);
            let t = Instant::now();
            for k in 2..=frames + 1 {
                solver.advance_to(spec.frame_time(k), |s| {
                    di += s.density.iterations;
                    vi += s.divergence.iterations;
                    count += 1;
                });
                std::hint::black_box(solver.frame());
            }
            let wall = t.elapsed().as_secs_f64();
            let row = Row {
                case: info.name.to_string(),
                particles: solver.len(),
                radius: spec.radius,
                frames,
                steps: solver.steps(),
                wall,
                density_iterations: di as f64 / count.max(1) as f64,
                divergence_iterations: vi as f64 / count.max(1) as f64,
            };
            eprintln!(
                "{:<12} {:>7} particles: {:.2} s per frame",
                row.case,
                row.particles,
                row.wall / row.frames as f64
            );
            rows.push(row);
        }
    }

    // Neighbour search: the kinematics lists vs the solver's own build, on
    // a settled 2D pool and a 3D one.
    let mut neighbour_rows = Vec::new();
    for (name, n) in [("bubbles-2d", 10_000), ("bubbles-3d", 80_000)] {
        if !only.is_empty() && !only.iter().any(|o| o.as_str() == name) {
            continue;
        }
        let spec = scenes::scene(name, Some(n), 1).expect("scene");
        let (x, _) = spec.initial_state();
        let h = 4.0 * spec.radius;
        let runs = 5;
        let t = Instant::now();
        for _ in 0..runs {
            std::hint::black_box(NeighbourLists::build(
                &x,
                h,
                spec.dimension,
                Execution::Parallel,
            ));
        }
        let lists = t.elapsed().as_secs_f64() / runs as f64;
        let mut solver = spec.solver(Execution::Parallel).expect("solver");
        let t = Instant::now();
        for _ in 0..runs {
            std::hint::black_box(kanagawa::solver::bench_neighbourhood(&mut solver));
        }
        let own = t.elapsed().as_secs_f64() / runs as f64;
        neighbour_rows.push((name, x.len(), lists, own));
    }

    let mut default_row = None;
    if only.is_empty() || only.iter().any(|o| o.as_str() == "default") {
        let spec = default_scene();
        let dir =
            std::env::temp_dir().join(format!("kanagawa-bench-default-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let t = Instant::now();
        let summary = scenes::simulate_to_dir(
            &spec,
            &dir,
            Execution::Parallel,
            &mut |_| {},
            &AtomicBool::new(false),
        )
        .expect("default scene simulates");
        default_row = Some((
            spec,
            summary.frames,
            summary.steps,
            t.elapsed().as_secs_f64(),
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }

    println!();
    println!("built-in solver (DFSPH), {threads} thread(s); first frames of each scene at 25 fps");
    println!(
        "| scene | particles | R (m) | frames | steps | steps/s | s per frame | density it. | divergence it. |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in &rows {
        println!(
            "| {} | {} | {:.5} | {} | {} | {:.0} | {:.3} | {:.1} | {:.1} |",
            r.case,
            r.particles,
            r.radius,
            r.frames,
            r.steps,
            r.steps as f64 / r.wall,
            r.wall / r.frames as f64,
            r.density_iterations,
            r.divergence_iterations
        );
    }
    if !neighbour_rows.is_empty() {
        println!();
        println!(
            "| neighbourhood (h = 4R) | particles | NeighbourLists::build: pairs + distances (ms) | solver step set-up: cell sort + pairs with W, ∇W + wall terms + densities + DFSPH factors (ms) |"
        );
        println!("|---|---:|---:|---:|");
        for (name, n, a, b) in &neighbour_rows {
            println!("| {name} | {n} | {:.2} | {:.2} |", a * 1e3, b * 1e3);
        }
    }
    if let Some((spec, frames, steps, wall)) = default_row {
        println!();
        println!(
            "embedded default ({} with {} particles, {} s, {} frames, {} steps, solve + write): {:.1} s",
            spec.name, spec.particles, spec.seconds, frames, steps, wall
        );
    }
}
