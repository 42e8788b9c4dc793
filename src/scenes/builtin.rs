//! The registry of built-in scenes. Geometry is in metres with gravity
//! along −y; 2D scenes lie in the xy plane (z = 0). Each function builds
//! the scene's geometry; [`SceneSpec::fit`] then picks the radius.

use glam::{Vec2, Vec3};

use super::{EXPORT_FPS, FluidBlock, SceneSpec};
use crate::params::AirEmitter;
use crate::sequence::Dimension;
use crate::solver::{Aabb, Emitter, EmitterKind, Wall};

/// One entry of the registry.
pub struct SceneInfo {
    pub name: &'static str,
    pub description: &'static str,
    pub dimension: Dimension,
    /// The paper's particle count for this scene.
    pub default_particles: usize,
    /// Other sizes the paper used (benchmarked too).
    pub sizes: &'static [usize],
    /// Default duration (s).
    pub seconds: f32,
    /// When the scene shows its effect best (the editor opens it there):
    /// the jet in full flight, the wave plunging, the splash.
    pub showcase_seconds: f32,
    geometry: fn() -> SceneSpec,
}

impl SceneInfo {
    /// The scene with about `particles` particles and `seed`.
    pub fn build(&self, particles: usize, seed: u64) -> SceneSpec {
        let mut spec = (self.geometry)();
        spec.name = self.name.into();
        spec.description = self.description.into();
        spec.dimension = self.dimension;
        spec.seconds = self.seconds;
        spec.seed = seed;
        spec.fit(particles)
    }
}

/// The embedded default: `fountain-2d` with a few thousand particles.
pub const DEFAULT_SCENE: &str = "fountain-2d";
pub const DEFAULT_PARTICLES: usize = 3000;
pub const DEFAULT_SECONDS: f32 = 4.0;
/// The look the embedded default opens with: every effect of the method
/// at once (fountain-2d's own preset is the paper's, droplets only).
pub const DEFAULT_PRESET: &str = "cartoon-2d";
/// When the embedded default opens (frame 74): its jet a solid arch whose
/// end tears into droplets with tails, bubbles with streaks under the
/// water and foam on it. (At 2.28 s, frame 58, the jet was whole and its
/// droplets few: the first picture showed little but bubbles.)
pub const DEFAULT_OPENING_SECONDS: f32 = 2.92;

pub static SCENES: &[SceneInfo] = &[
    SceneInfo {
        name: "wave-2d",
        description: "A collapsing wave: a 1.0 × 1.4 m column released over a 0.22 m deep pool in a 5 m tank plunges forward and runs up a beach (paper Fig. 22)",
        dimension: Dimension::Two,
        default_particles: 26_000,
        sizes: &[26_000],
        seconds: 4.0,
        showcase_seconds: 1.6,
        geometry: wave_2d,
    },
    SceneInfo {
        name: "fountain-2d",
        description: "A fountain: a jet at 5.5 m/s from a nozzle at 65° rises about 1.3 m, breaks into droplets and lands in a 0.3 m pool (paper Fig. 21)",
        dimension: Dimension::Two,
        default_particles: 20_000,
        sizes: &[3_000, 20_000],
        seconds: 4.0,
        showcase_seconds: 2.4,
        geometry: fountain_2d,
    },
    SceneInfo {
        name: "bubbles-2d",
        description: "A still 1.6 × 1.0 m pool, floor at y = 0 centred on x = 0, with an air emitter at its bottom for a bubble column (paper Fig. 20)",
        dimension: Dimension::Two,
        default_particles: 10_000,
        sizes: &[10_000],
        seconds: 6.0,
        showcase_seconds: 3.0,
        geometry: bubbles_2d,
    },
    SceneInfo {
        name: "rain-2d",
        description: "Rain: drops of 7 cm falling at random places into a 0.3 m pool, ten a second (paper Fig. 19)",
        dimension: Dimension::Two,
        default_particles: 12_000,
        sizes: &[12_000],
        seconds: 4.0,
        showcase_seconds: 2.0,
        geometry: rain_2d,
    },
    SceneInfo {
        name: "splash-2d",
        description: "A splash: a 0.5 × 0.4 m block dropped from 0.6 m into a 0.4 m pool (paper Fig. 18)",
        dimension: Dimension::Two,
        default_particles: 15_000,
        sizes: &[15_000],
        seconds: 3.0,
        showcase_seconds: 1.0,
        geometry: splash_2d,
    },
    SceneInfo {
        name: "wave-3d",
        description: "A breaking wave: a 1.0 × 1.1 × 0.6 m column released over a shallow pool in a 4 m channel plunges and runs up a beach (paper Figs. 1, 12, 24)",
        dimension: Dimension::Three,
        default_particles: 82_000,
        sizes: &[82_000, 160_000, 190_000],
        seconds: 3.0,
        showcase_seconds: 1.4,
        geometry: wave_3d,
    },
    SceneInfo {
        name: "fountain-3d",
        description: "A fountain: a jet at 3 m/s from a nozzle at 60° arcs into a shallow 1 × 1 m basin (paper Fig. 12)",
        dimension: Dimension::Three,
        default_particles: 1_000,
        sizes: &[1_000, 10_000],
        seconds: 3.0,
        showcase_seconds: 1.6,
        geometry: fountain_3d,
    },
    SceneInfo {
        name: "bubbles-3d",
        description: "A still 0.8 × 0.6 × 0.8 m pool, floor at y = 0 centred on x = z = 0, with an air emitter at its bottom for a bubble column (paper Fig. 23)",
        dimension: Dimension::Three,
        default_particles: 20_000,
        sizes: &[20_000],
        seconds: 4.0,
        showcase_seconds: 2.4,
        geometry: bubbles_3d,
    },
    SceneInfo {
        name: "droplets-3d",
        description: "Droplets: three balls of water and a light rain of drops falling into a shallow basin, splashing into droplets",
        dimension: Dimension::Three,
        default_particles: 15_000,
        sizes: &[15_000],
        seconds: 3.0,
        showcase_seconds: 1.2,
        geometry: droplets_3d,
    },
];

/// A template: everything but the fitted radius and counts.
fn base(dimension: Dimension, min: Vec3, max: Vec3, viscosity: f32) -> SceneSpec {
    SceneSpec {
        name: String::new(),
        description: String::new(),
        dimension,
        particles: 0,
        initial_particles: 0,
        seconds: 0.0,
        seed: 0,
        radius: 0.0,
        rest_density: 1000.0,
        fps: EXPORT_FPS,
        gravity: Vec3::new(0.0, -9.81, 0.0),
        viscosity,
        jitter: 0.001,
        domain: Aabb::new(min, max),
        walls: Vec::new(),
        blocks: Vec::new(),
        emitters: Vec::new(),
        air_emitters: Vec::new(),
    }
}

fn still_box(min: Vec3, max: Vec3) -> FluidBlock {
    FluidBlock::Box {
        min,
        max,
        velocity: Vec3::ZERO,
    }
}

fn v2(x: f32, y: f32) -> Vec3 {
    Vec3::new(x, y, 0.0)
}

fn wave_2d() -> SceneSpec {
    let mut s = base(Dimension::Two, v2(0.0, 0.0), v2(5.0, 2.2), 0.01);
    s.walls.push(Wall::segment_2d(v2(3.4, 0.0), v2(5.0, 0.64)));
    s.blocks.push(still_box(v2(0.0, 0.0), v2(1.0, 1.4)));
    s.blocks.push(still_box(v2(0.0, 0.0), v2(5.0, 0.22)));
    s
}

fn fountain_2d() -> SceneSpec {
    let mut s = base(Dimension::Two, v2(-2.0, 0.0), v2(2.0, 2.6), 0.01);
    s.blocks.push(still_box(v2(-2.0, 0.0), v2(2.0, 0.3)));
    let angle = 65f32.to_radians();
    s.emitters.push(Emitter {
        position: v2(-1.5, 0.5),
        direction: v2(angle.cos(), angle.sin()),
        speed: 5.5,
        width: 0.08,
        kind: EmitterKind::Jet,
        jitter: 0.03,
        start: 0.0,
        end: 3.0,
    });
    s
}

/// The air emitter of the bubble scenes: the one presets/bubbles-2d.toml
/// and bubbles-3d.toml carry (centre 8 cm above the floor's centre).
fn bubble_column(rate: f32) -> AirEmitter {
    AirEmitter {
        center: Vec3::new(0.0, 0.08, 0.0),
        radius: 0.08,
        rate,
        air: 0.8,
        start: 0.0,
        end: f32::MAX,
    }
}

fn bubbles_2d() -> SceneSpec {
    let mut s = base(Dimension::Two, v2(-0.8, 0.0), v2(0.8, 1.3), 0.01);
    s.jitter = 0.0;
    s.blocks.push(still_box(v2(-0.8, 0.0), v2(0.8, 1.0)));
    s.air_emitters.push(bubble_column(8.0));
    s
}

fn rain_2d() -> SceneSpec {
    let mut s = base(Dimension::Two, v2(-1.5, 0.0), v2(1.5, 2.0), 0.01);
    s.blocks.push(still_box(v2(-1.5, 0.0), v2(1.5, 0.3)));
    s.emitters.push(Emitter {
        position: v2(0.0, 1.85),
        direction: v2(0.0, -1.0),
        speed: 2.0,
        width: 0.07,
        kind: EmitterKind::Drops {
            rate: 10.0,
            spread: 2.6,
        },
        jitter: 0.0,
        start: 0.0,
        end: f32::MAX,
    });
    s
}

fn splash_2d() -> SceneSpec {
    let mut s = base(Dimension::Two, v2(-1.5, 0.0), v2(1.5, 2.0), 0.01);
    s.blocks.push(still_box(v2(-1.5, 0.0), v2(1.5, 0.4)));
    s.blocks.push(FluidBlock::Box {
        min: v2(-0.25, 1.0),
        max: v2(0.25, 1.4),
        velocity: v2(0.0, -1.0),
    });
    s
}

fn wave_3d() -> SceneSpec {
    let mut s = base(Dimension::Three, Vec3::ZERO, Vec3::new(4.0, 1.6, 0.6), 0.01);
    // A beach from x = 2.8 on the floor up to (4.0, 0.5), across the channel.
    let (a, b) = (Vec3::new(2.8, 0.0, 0.3), Vec3::new(4.0, 0.5, 0.3));
    let along = (b - a).normalize();
    s.walls.push(Wall {
        point: (a + b) * 0.5,
        normal: Vec3::new(-along.y, along.x, 0.0),
        tangent: Vec3::Z,
        half_extent: Vec2::new(0.3, (b - a).length() * 0.5),
        solid_behind: true,
    });
    s.blocks
        .push(still_box(Vec3::ZERO, Vec3::new(1.0, 1.1, 0.6)));
    s.blocks
        .push(still_box(Vec3::ZERO, Vec3::new(4.0, 0.15, 0.6)));
    s
}

fn fountain_3d() -> SceneSpec {
    let mut s = base(
        Dimension::Three,
        Vec3::new(-0.5, 0.0, -0.5),
        Vec3::new(0.5, 1.0, 0.5),
        0.01,
    );
    s.blocks.push(still_box(
        Vec3::new(-0.5, 0.0, -0.5),
        Vec3::new(0.5, 0.06, 0.5),
    ));
    let angle = 60f32.to_radians();
    s.emitters.push(Emitter {
        position: Vec3::new(-0.35, 0.15, 0.0),
        direction: Vec3::new(angle.cos(), angle.sin(), 0.0),
        speed: 3.0,
        width: 0.07,
        kind: EmitterKind::Jet,
        jitter: 0.03,
        start: 0.0,
        end: 2.5,
    });
    s
}

fn bubbles_3d() -> SceneSpec {
    let mut s = base(
        Dimension::Three,
        Vec3::new(-0.4, 0.0, -0.4),
        Vec3::new(0.4, 0.8, 0.4),
        0.01,
    );
    s.jitter = 0.0;
    s.blocks.push(still_box(
        Vec3::new(-0.4, 0.0, -0.4),
        Vec3::new(0.4, 0.6, 0.4),
    ));
    s.air_emitters.push(bubble_column(10.0));
    s
}

fn droplets_3d() -> SceneSpec {
    let mut s = base(
        Dimension::Three,
        Vec3::new(-0.5, 0.0, -0.5),
        Vec3::new(0.5, 1.0, 0.5),
        0.01,
    );
    s.blocks.push(still_box(
        Vec3::new(-0.5, 0.0, -0.5),
        Vec3::new(0.5, 0.08, 0.5),
    ));
    for (center, radius, velocity) in [
        (Vec3::new(-0.2, 0.45, -0.1), 0.1, Vec3::new(0.3, 0.0, 0.0)),
        (Vec3::new(0.2, 0.7, 0.15), 0.08, Vec3::new(-0.5, 0.0, 0.0)),
        (Vec3::new(0.0, 0.88, -0.2), 0.07, Vec3::new(0.0, 0.0, 0.4)),
    ] {
        s.blocks.push(FluidBlock::Ball {
            center,
            radius,
            velocity,
        });
    }
    s.emitters.push(Emitter {
        position: Vec3::new(0.0, 0.94, 0.0),
        direction: Vec3::new(0.0, -1.0, 0.0),
        speed: 1.0,
        width: 0.06,
        kind: EmitterKind::Drops {
            rate: 3.0,
            spread: 0.8,
        },
        jitter: 0.0,
        start: 0.3,
        end: f32::MAX,
    });
    s
}
