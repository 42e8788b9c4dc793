//! Kinematics (DESIGN.md §3) against analytic cases and real SPlisHSPlasH frames.

mod common;

use common::Rng;
use glam::Vec3;
use kanagawa::kinematics::{Kinematics, KinematicsInput, KinematicsParams, NeighbourLists};
use kanagawa::parallel::Execution;
use kanagawa::sequence::{Dimension, Simulation, SimulationOptions};

const R: f32 = 0.0125;

/// A block of particles on a square (cubic) lattice of spacing 2R.
fn lattice(nx: usize, ny: usize, nz: usize) -> Vec<Vec3> {
    let mut out = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                out.push(Vec3::new(i as f32, j as f32, k as f32) * 2.0 * R);
            }
        }
    }
    out
}

fn compute(positions: &[Vec3], velocities: &[Vec3], dimension: Dimension) -> Kinematics {
    Kinematics::compute(
        KinematicsInput {
            positions,
            velocities,
            dimension,
            radius: R,
            rest_density: 1000.0,
            masses: None,
        },
        &KinematicsParams::default(),
    )
}

#[test]
fn resting_lattice_has_rest_density_inside() {
    for (dimension, block) in [
        (Dimension::Two, lattice(40, 40, 1)),
        (Dimension::Three, lattice(16, 16, 16)),
    ] {
        let v = vec![Vec3::ZERO; block.len()];
        let kin = compute(&block, &v, dimension);
        let h = 4.0 * R;
        let (lo, hi) = kanagawa::sequence::bounding_box(&block);
        let mut interior = 0;
        for (i, p) in block.iter().enumerate() {
            let inner = (*p - lo).min(hi - *p);
            let away = inner.x > h && inner.y > h && (dimension == Dimension::Two || inner.z > h);
            if away {
                interior += 1;
                let mu = kin.density[i] / 1000.0;
                assert!(
                    (mu - 1.0).abs() < 0.02,
                    "{dimension:?}: interior density {mu} ρ0"
                );
                assert!(
                    !kin.surface[i],
                    "{dimension:?}: interior particle flagged as surface"
                );
            }
        }
        assert!(interior > 100);
    }
}

/// Density computed by kanagawa against SPlisHSPlasH's own `density`
/// attribute, for particles farther than the support radius from the walls
/// (the file's density also counts the boundary).
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn density_matches_splishsplash_away_from_walls() {
    let data = require_data!();
    // Tank bounds from each scene.json (translation ± scale/2).
    let cases = [
        (
            "dambreak2d",
            Vec3::new(-2.0, 0.0, -1.0),
            Vec3::new(2.0, 4.0, 1.0),
        ),
        (
            "dambreak3d",
            Vec3::new(-1.25, 0.0, -0.65),
            Vec3::new(1.25, 2.0, 0.65),
        ),
    ];
    for (scene, lo, hi) in cases {
        let sim = Simulation::open(
            &data.join("splishsplash").join(scene).join("partio"),
            SimulationOptions::default(),
        )
        .unwrap();
        let h = 4.0 * sim.radius();
        for k in (0..sim.len()).step_by(8) {
            let f = sim.frame(k).unwrap();
            let kin = Kinematics::compute(
                KinematicsInput {
                    positions: &f.positions,
                    velocities: &f.velocities,
                    dimension: sim.dimension(),
                    radius: sim.radius(),
                    rest_density: 1000.0,
                    masses: None,
                },
                &KinematicsParams::default(),
            );
            let file = f.densities.as_ref().unwrap();
            let mut ratios = Vec::new();
            for (i, p) in f.positions.iter().enumerate() {
                let inner = (*p - lo).min(hi - *p);
                let wall = if sim.dimension() == Dimension::Two {
                    inner.x.min(inner.y)
                } else {
                    inner.min_element()
                };
                if wall > 1.2 * h {
                    ratios.push(kin.density[i] / file[i]);
                }
            }
            ratios.sort_by(f32::total_cmp);
            let median = ratios[ratios.len() / 2];
            let within = ratios.iter().filter(|r| (**r - 1.0).abs() < 0.005).count() as f32
                / ratios.len() as f32;
            assert!(
                (median - 1.0).abs() < 5e-4,
                "{scene} frame {k}: median ratio {median}"
            );
            // The rest are splash particles, whose exported density predates
            // the step's last position update.
            assert!(
                within > 0.97,
                "{scene} frame {k}: only {:.1}% within 0.5%",
                100.0 * within
            );
        }
    }
}

#[test]
fn normals_point_out_of_a_flat_free_surface_and_curvature_vanishes() {
    for dimension in [Dimension::Two, Dimension::Three] {
        let block = match dimension {
            Dimension::Two => lattice(40, 20, 1),
            Dimension::Three => lattice(14, 10, 14),
        };
        // Moving up, so that the crest test (v̂·n̂ ≥ 0.6) does not zero κ.
        let v = vec![Vec3::Y; block.len()];
        let kin = compute(&block, &v, dimension);
        let (lo, hi) = kanagawa::sequence::bounding_box(&block);
        let h = 4.0 * R;
        let mut checked = 0;
        for (i, p) in block.iter().enumerate() {
            let sideways = (p.x - lo.x).min(hi.x - p.x) > h
                && (dimension == Dimension::Two || (p.z - lo.z).min(hi.z - p.z) > h);
            if sideways && (hi.y - p.y) < 1e-6 {
                checked += 1;
                assert!(
                    kin.surface[i],
                    "{dimension:?}: top particle not on the surface (|n| = {})",
                    kin.normal[i].length()
                );
                let n = kin.unit_normal(i);
                assert!(n.dot(Vec3::Y) > 0.99, "{dimension:?}: top normal {n}");
                assert!(
                    kin.curvature[i].abs() < 0.05,
                    "{dimension:?}: κ = {} on a flat surface",
                    kin.curvature[i]
                );
            }
            if sideways && (p.y - lo.y) < 1e-6 {
                assert!(
                    kin.unit_normal(i).dot(-Vec3::Y) > 0.99,
                    "bottom normal points down"
                );
            }
        }
        assert!(checked > 10);
    }
}

/// Particles filling a disc (ball) of `rings` shells at spacing 2R, each
/// shell evenly populated, with one particle exactly at the top.
fn round_blob(dimension: Dimension, rings: usize) -> Vec<Vec3> {
    let pi = std::f32::consts::PI;
    let mut out = vec![Vec3::ZERO];
    for k in 1..=rings {
        let radius = 2.0 * R * k as f32;
        match dimension {
            Dimension::Two => {
                let count = (2.0 * pi * k as f32).round() as usize;
                for m in 0..count {
                    let a = pi / 2.0 + 2.0 * pi * m as f32 / count as f32;
                    out.push(radius * Vec3::new(a.cos(), a.sin(), 0.0));
                }
            }
            Dimension::Three => {
                let latitudes = (pi * k as f32).round() as usize;
                for j in 0..=latitudes {
                    let polar = pi * j as f32 / latitudes as f32;
                    let count = ((2.0 * pi * k as f32 * polar.sin()).round() as usize).max(1);
                    for m in 0..count {
                        let a = 2.0 * pi * m as f32 / count as f32;
                        out.push(
                            radius
                                * Vec3::new(
                                    polar.sin() * a.cos(),
                                    polar.cos(),
                                    polar.sin() * a.sin(),
                                ),
                        );
                    }
                }
            }
        }
    }
    out
}

/// κ of the top particle of a round blob moving outward (or inward).
fn crest_curvature(dimension: Dimension, rings: usize, outward: bool) -> f32 {
    let blob = round_blob(dimension, rings);
    let sign = if outward { 1.0 } else { -1.0 };
    let v: Vec<Vec3> = blob.iter().map(|p| sign * p.normalize_or_zero()).collect();
    let kin = compute(&blob, &v, dimension);
    let top = (0..blob.len())
        .max_by(|&a, &b| blob[a].y.total_cmp(&blob[b].y))
        .unwrap();
    assert!(
        kin.surface[top],
        "{dimension:?}: top of the blob is not on the surface"
    );
    kin.curvature[top]
}

#[test]
fn curvature_is_positive_on_a_convex_crest_and_grows_with_its_sharpness() {
    for dimension in [Dimension::Two, Dimension::Three] {
        let broad = crest_curvature(dimension, 12, true);
        let sharp = crest_curvature(dimension, 3, true);
        // 1 − n̂_i·n̂_j grows with the square of the angle between normals.
        assert!(broad > 0.0, "{dimension:?}: broad crest κ = {broad}");
        assert!(
            sharp > 0.03 && sharp > 4.0 * broad,
            "{dimension:?}: sharp crest κ = {sharp}, broad {broad}"
        );
        // Moving inward, the same crest is not one.
        assert_eq!(crest_curvature(dimension, 3, false), 0.0);
    }
}

/// On dambreak2d, as measured in DESIGN.md: κ stays below 3.5, almost no
/// particle passes the 2D crest threshold κ* = 1.5 before the wave, and tens
/// do while it runs up and breaks (frames 30–60).
#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn crest_counts_on_dambreak2d_match_the_design_measurements() {
    let data = require_data!();
    let sim = Simulation::open(
        &data.join("splishsplash/dambreak2d/partio"),
        SimulationOptions::default(),
    )
    .unwrap();
    let mut breaking = Vec::new();
    for k in 0..sim.len() {
        let f = sim.frame(k).unwrap();
        let kin = Kinematics::compute(
            KinematicsInput {
                positions: &f.positions,
                velocities: &f.velocities,
                dimension: Dimension::Two,
                radius: sim.radius(),
                rest_density: 1000.0,
                masses: None,
            },
            &KinematicsParams::default(),
        );
        let max = kin.curvature.iter().copied().fold(0.0, f32::max);
        assert!(max <= 3.5, "frame {k}: κ max {max}");
        let crests = (0..f.len())
            .filter(|&i| kin.curvature[i] > 1.5 && f.velocities[i].length() > 0.5)
            .count();
        if k < 10 {
            assert!(crests <= 3, "frame {k}: {crests} crests before the wave");
        }
        if (30..60).contains(&k) {
            breaking.push(crests);
        }
    }
    let mean = breaking.iter().sum::<usize>() as f32 / breaking.len() as f32;
    assert!(
        (8.0..=40.0).contains(&mean),
        "mean crest count while breaking: {mean} ({breaking:?})"
    );
}

fn brute_force(positions: &[Vec3], radius: f32) -> Vec<Vec<usize>> {
    (0..positions.len())
        .map(|i| {
            (0..positions.len())
                .filter(|&j| {
                    j != i && (positions[j] - positions[i]).length_squared() < radius * radius
                })
                .collect()
        })
        .collect()
}

#[test]
fn grid_neighbour_search_equals_brute_force() {
    let mut rng = Rng::new(7);
    for dimension in [Dimension::Two, Dimension::Three] {
        for (count, spread, far) in [(1500, 1.0, false), (1500, 1.0, true), (300, 5.0, false)] {
            let mut positions: Vec<Vec3> = (0..count)
                .map(|_| {
                    let z = if dimension == Dimension::Three {
                        rng.range(0.0, spread)
                    } else {
                        0.0
                    };
                    Vec3::new(rng.range(0.0, spread), rng.range(-spread, 0.0), z)
                })
                .collect();
            if far {
                // A far-flung particle forces the hashed cell table.
                positions.push(Vec3::new(
                    1.0e4,
                    -3.0e3,
                    if dimension == Dimension::Three {
                        7.0e3
                    } else {
                        0.0
                    },
                ));
            }
            let radius = 0.08;
            let expected = brute_force(&positions, radius);
            for execution in [Execution::Parallel, Execution::Sequential] {
                let lists = NeighbourLists::build(&positions, radius, dimension, execution);
                for (i, want) in expected.iter().enumerate() {
                    let mut got: Vec<usize> = lists.of(i).collect();
                    got.sort_unstable();
                    assert_eq!(&got, want, "{dimension:?} particle {i}");
                    assert_eq!(lists.count(i), want.len());
                }
            }
        }
    }
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn parallel_kinematics_equal_sequential_bit_for_bit() {
    let data = require_data!();
    for scene in ["dambreak2d", "dambreak3d"] {
        let sim = Simulation::open(
            &data.join("splishsplash").join(scene).join("partio"),
            SimulationOptions::default(),
        )
        .unwrap();
        let f = sim.frame(sim.len() / 2).unwrap();
        let input = KinematicsInput {
            positions: &f.positions,
            velocities: &f.velocities,
            dimension: sim.dimension(),
            radius: sim.radius(),
            rest_density: 1000.0,
            masses: None,
        };
        let b = Kinematics::compute_sequential(input, &KinematicsParams::default());
        for threads in [2, 3] {
            let a = common::on_threads(threads, || {
                Kinematics::compute(input, &KinematicsParams::default())
            });
            assert_eq!(a.density, b.density, "{scene}, {threads} threads");
            assert_eq!(a.normal, b.normal);
            assert_eq!(a.surface, b.surface);
            assert_eq!(a.curvature, b.curvature);
            assert_eq!(a.velocity_difference, b.velocity_difference);
            assert_eq!(a.mean_velocity, b.mean_velocity);
            for i in 0..f.len() {
                assert!(a.neighbours.of(i).eq(b.neighbours.of(i)));
            }
        }
    }
}
