//! A SPlisHSPlasH scene file (`scene.json`) as a [`SceneSpec`] for the
//! built-in solver: the subset the shared data uses, so a user's existing
//! scene runs without SPlisHSPlasH (`kanagawa simulate --scene FILE.json`).
//!
//! Read: `Configuration` — `particleRadius` (required), `sim2D`, `stopAt`,
//! `dataExportFPS`, `gravitation`; `Materials[0]` — `density0`, the
//! standard viscosity's `viscosity` (taken as the kinematic viscosity);
//! `RigidBodies` — axis-aligned boxes (`UnitBox.obj`, scaled and
//! translated, no rotation) that are walls with `mapInvert`: the liquid's
//! container, the solver's domain; `FluidBlocks` — `start`, `end`,
//! `translation`, `scale` (filled as SPlisHSPlasH fills them; a block
//! within 3R above the floor is moved down to rest on it, see the note at
//! the fill); `Emitters` — box emitters (`type` 0) along the
//! rotated +x axis, `height` (2D) or `width` (3D) particles across,
//! `velocity`, `emitStartTime`, `emitEndTime`. Anything else that changes
//! the motion (other bodies, rotated or dynamic ones, a second container,
//! sphere emitters) is a clear error; the rest (solver method, time step
//! control, export switches, vorticity, colours) is named in warnings:
//! the built-in solver has its own.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde_json::Value;

use super::{EXPORT_FPS, FluidBlock, SceneSpec};
use crate::sequence::Dimension;
use crate::solver::{Aabb, Emitter, EmitterKind};

/// Why a scene file cannot be simulated.
#[derive(Debug, thiserror::Error)]
pub enum SplishSceneError {
    #[error("{path}: {error}")]
    Read {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: not JSON: {error}")]
    Json {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error("{path}: {field}: {what}")]
    Field {
        path: PathBuf,
        field: String,
        what: String,
    },
    #[error(
        "{path}: {what} (the built-in solver supports one inverted box container, fluid blocks and box emitters)"
    )]
    Unsupported { path: PathBuf, what: String },
}

/// The scene and the notes on what was not taken over.
pub struct SplishScene {
    pub spec: SceneSpec,
    pub warnings: Vec<String>,
}

/// Settings the built-in solver ignores on purpose (its own method and
/// time step control), named in a warning when set.
const IGNORED: [&str; 16] = [
    "pause",
    "numberOfStepsPerRenderUpdate",
    "simulationMethod",
    "timeStepSize",
    "cflMethod",
    "cflFactor",
    "cflMaxTimeStepSize",
    "boundaryHandlingMethod",
    "enablePartioExport",
    "enableVTKExport",
    "enableAsyncExport",
    "particleAttributes",
    "DFSPH",
    "WCSPH",
    "PBF",
    "stiffness",
];

/// Most particles a scene file may make (its blocks plus what its emitters
/// release), as for the built-in scenes.
pub const MOST_PARTICLES: usize = 5_000_000;
/// Most particle spacings (2R) the container may span, in area or volume:
/// the solver lays out a grid of cells over it.
pub const MOST_DOMAIN_CELLS: f64 = 2.0e7;

/// `x <= most`, false when `x` is NaN.
fn at_most(x: f64, most: f64) -> bool {
    matches!(
        x.partial_cmp(&most),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

struct Reader<'a> {
    path: &'a Path,
}

impl Reader<'_> {
    fn field(&self, field: &str, what: impl Into<String>) -> SplishSceneError {
        SplishSceneError::Field {
            path: self.path.to_path_buf(),
            field: field.into(),
            what: what.into(),
        }
    }

    fn number(&self, v: &Value, field: &str) -> Result<f32, SplishSceneError> {
        v.as_f64()
            .filter(|x| x.is_finite())
            .map(|x| x as f32)
            .ok_or_else(|| self.field(field, format!("expected a number, found {v}")))
    }

    fn vec3(&self, v: &Value, field: &str) -> Result<Vec3, SplishSceneError> {
        let a = v
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| self.field(field, format!("expected [x, y, z], found {v}")))?;
        Ok(Vec3::new(
            self.number(&a[0], field)?,
            self.number(&a[1], field)?,
            self.number(&a[2], field)?,
        ))
    }

    fn opt_vec3(
        &self,
        o: &Value,
        key: &str,
        field: &str,
        default: Vec3,
    ) -> Result<Vec3, SplishSceneError> {
        match o.get(key) {
            Some(v) => self.vec3(v, &format!("{field}.{key}")),
            None => Ok(default),
        }
    }

    fn unsupported(&self, what: impl Into<String>) -> SplishSceneError {
        SplishSceneError::Unsupported {
            path: self.path.to_path_buf(),
            what: what.into(),
        }
    }
}

/// Reads a SPlisHSPlasH scene file.
pub fn read_splishsplash_scene(path: &Path) -> Result<SplishScene, SplishSceneError> {
    let text = std::fs::read_to_string(path).map_err(|error| SplishSceneError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let json: Value = serde_json::from_str(&text).map_err(|error| SplishSceneError::Json {
        path: path.to_path_buf(),
        error,
    })?;
    let r = Reader { path };
    let mut warnings = Vec::new();
    let config = json
        .get("Configuration")
        .ok_or_else(|| r.field("Configuration", "missing"))?;
    let radius = r.number(
        config
            .get("particleRadius")
            .ok_or_else(|| r.field("Configuration.particleRadius", "missing"))?,
        "Configuration.particleRadius",
    )?;
    if radius <= 0.0 {
        return Err(r.field("Configuration.particleRadius", "must be positive"));
    }
    let two = config
        .get("sim2D")
        .and_then(Value::as_bool)
        .unwrap_or(false);
    let dimension = if two {
        Dimension::Two
    } else {
        Dimension::Three
    };
    let seconds = match config.get("stopAt") {
        Some(v) => r.number(v, "Configuration.stopAt")?,
        None => {
            warnings.push("Configuration.stopAt is not set: simulating 3 s".into());
            3.0
        }
    };
    let fps = match config.get("dataExportFPS") {
        Some(v) => r.number(v, "Configuration.dataExportFPS")?,
        None => EXPORT_FPS,
    };
    let gravity = r.opt_vec3(
        config,
        "gravitation",
        "Configuration",
        Vec3::new(0.0, -9.81, 0.0),
    )?;
    let ignored: Vec<&str> = IGNORED
        .iter()
        .copied()
        .filter(|k| config.get(k).is_some())
        .collect();
    if !ignored.is_empty() {
        warnings.push(format!(
            "the built-in solver uses its own method and time steps; not taken over: {}",
            ignored.join(", ")
        ));
    }

    let material = json
        .get("Materials")
        .and_then(Value::as_array)
        .and_then(|m| m.first());
    let rest_density = match material.and_then(|m| m.get("density0")) {
        Some(v) => r.number(v, "Materials[0].density0")?,
        None => 1000.0,
    };
    let viscosity = match material
        .and_then(|m| m.get("Standard viscosity"))
        .and_then(|s| s.get("viscosity"))
    {
        Some(v) => r.number(v, "Materials[0].Standard viscosity.viscosity")?,
        None => 0.01,
    };
    if material.is_some_and(|m| m.get("Bender et al. 2017").is_some()) {
        warnings.push("Materials[0]: vorticity (Bender et al. 2017) is not simulated".into());
    }

    // The container: one inverted, static, unrotated wall box.
    let bodies = json
        .get("RigidBodies")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut domain = None;
    for (i, body) in bodies.iter().enumerate() {
        let field = format!("RigidBodies[{i}]");
        let geometry = body
            .get("geometryFile")
            .and_then(Value::as_str)
            .unwrap_or("");
        if !geometry.ends_with("UnitBox.obj") {
            return Err(r.unsupported(format!("{field}: geometry `{geometry}` (only UnitBox.obj)")));
        }
        let flag = |k: &str| body.get(k).and_then(Value::as_bool).unwrap_or(false);
        if flag("isDynamic") {
            return Err(r.unsupported(format!("{field}: a dynamic body")));
        }
        let angle = body
            .get("rotationAngle")
            .map(|v| r.number(v, &format!("{field}.rotationAngle")))
            .transpose()?
            .unwrap_or(0.0);
        if angle.abs() > 1e-6 {
            return Err(r.unsupported(format!("{field}: a rotated body")));
        }
        if !(flag("isWall") && flag("mapInvert")) {
            return Err(r.unsupported(format!(
                "{field}: a solid box inside the liquid (only a container: isWall and mapInvert)"
            )));
        }
        if domain.is_some() {
            return Err(r.unsupported(format!("{field}: a second container")));
        }
        let t = r.opt_vec3(body, "translation", &field, Vec3::ZERO)?;
        let s = r.opt_vec3(body, "scale", &field, Vec3::ONE)?;
        let (mut lo, mut hi) = (t - 0.5 * s.abs(), t + 0.5 * s.abs());
        if two {
            (lo.z, hi.z) = (0.0, 0.0);
        }
        domain = Some(Aabb::new(lo, hi));
    }
    let domain = domain.ok_or_else(|| {
        r.unsupported("no container: a RigidBodies entry with isWall and mapInvert")
    })?;

    let mut blocks = Vec::new();
    for (i, block) in json
        .get("FluidBlocks")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let field = format!("FluidBlocks[{i}]");
        let start = r.vec3(
            block
                .get("start")
                .ok_or_else(|| r.field(&field, "no start"))?,
            &format!("{field}.start"),
        )?;
        let end = r.vec3(
            block.get("end").ok_or_else(|| r.field(&field, "no end"))?,
            &format!("{field}.end"),
        )?;
        let t = r.opt_vec3(block, "translation", &field, Vec3::ZERO)?;
        let s = r.opt_vec3(block, "scale", &field, Vec3::ONE)?;
        let (a, b) = (start * s + t, end * s + t);
        // SPlisHSPlasH fills a block from one particle diameter inside its
        // corners (dambreak2d's block of 1.2 × 2.0 m at R = 0.0125 holds
        // 47 × 79 particles).
        let inset = Vec3::splat(2.0 * radius);
        let (mut min, mut max) = (a.min(b) + inset, a.max(b) - inset);
        // SPlisHSPlasH's volume-map walls hold its liquid about 2R from
        // their faces (dambreak2d's bottom row rests at y = 2.1R), the
        // built-in solver's particle walls at R: a block filled 3R above
        // the floor nearly touches it there but would fall 2R here first
        // (0.07 s at R = 1.25 cm), so the surge would start late. Such a
        // block starts resting on the floor, moved down as a whole.
        let gap = min.y - (domain.min.y + radius);
        if gravity.y < 0.0 && gap > 0.0 && gap <= 3.0 * radius + 1e-4 * radius {
            min.y -= gap;
            max.y -= gap;
        }
        if two {
            (min.z, max.z) = (0.0, 0.0);
        }
        if block.get("denseMode").and_then(Value::as_i64).unwrap_or(0) != 0 {
            warnings.push(format!(
                "{field}: denseMode is not taken over (a regular lattice)"
            ));
        }
        blocks.push(FluidBlock::Box {
            min,
            max,
            velocity: r.opt_vec3(block, "initialVelocity", &field, Vec3::ZERO)?,
        });
    }

    let mut emitters = Vec::new();
    for (i, e) in json
        .get("Emitters")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let field = format!("Emitters[{i}]");
        if e.get("type").and_then(Value::as_i64).unwrap_or(0) != 0 {
            return Err(r.unsupported(format!(
                "{field}: a sphere emitter (only box emitters, type 0)"
            )));
        }
        let position = r.opt_vec3(e, "translation", &field, Vec3::ZERO)?;
        let axis = r.opt_vec3(e, "rotationAxis", &field, Vec3::Z)?;
        let angle = match e.get("rotationAngle") {
            Some(v) => r.number(v, &format!("{field}.rotationAngle"))?,
            None => 0.0,
        };
        let axis = if two {
            Vec3::Z
        } else {
            axis.normalize_or(Vec3::Z)
        };
        let direction = glam::Quat::from_axis_angle(axis, angle) * Vec3::X;
        let across = match e.get(if two { "height" } else { "width" }) {
            Some(v) => r.number(v, &format!("{field}.width"))?,
            None => 4.0,
        };
        let number = |k: &str, default: f32| -> Result<f32, SplishSceneError> {
            e.get(k)
                .map(|v| r.number(v, &format!("{field}.{k}")))
                .transpose()
                .map(|v| v.unwrap_or(default))
        };
        emitters.push(Emitter {
            position,
            direction,
            speed: number("velocity", 1.0)?,
            width: across * 2.0 * radius,
            kind: EmitterKind::Jet,
            jitter: 0.0,
            start: number("emitStartTime", 0.0)?,
            end: number("emitEndTime", f32::MAX).map(|t| t.min(seconds.max(0.0) + 1.0))?,
        });
    }

    // `dambreak2d/scene.json` is "dambreak2d"; `dambreak2d.json` too.
    let named = |p: Option<&std::ffi::OsStr>| p.map(|n| n.to_string_lossy().into_owned());
    let name = if path.file_name().is_some_and(|n| n == "scene.json") {
        named(path.parent().and_then(|p| p.file_name()))
    } else {
        named(path.file_stem())
    }
    .unwrap_or_else(|| "scene".into());
    let mut spec = SceneSpec {
        name,
        description: format!("from {}", path.display()),
        dimension,
        particles: 0,
        initial_particles: 0,
        seconds,
        seed: 1,
        radius,
        rest_density,
        fps,
        gravity,
        viscosity,
        jitter: 0.0,
        domain,
        walls: Vec::new(),
        blocks,
        emitters,
        air_emitters: Vec::new(),
    };
    // The counts follow from the radius and the sizes, not from the file's
    // length: check them before the lattice is laid out (a radius of 1e-9
    // would otherwise fill a block with 10^18 particles).
    let volume = match dimension {
        Dimension::Two => (2.0 * radius).powi(2),
        Dimension::Three => (2.0 * radius).powi(3),
    };
    let cells = |lo: Vec3, hi: Vec3, margin: f64| -> f64 {
        let axes = if two { 2 } else { 3 };
        (0..axes)
            .map(|a| ((hi[a] - lo[a]) as f64 / (2.0 * radius as f64)).max(0.0) + margin)
            .product()
    };
    let domain_cells = cells(domain.min, domain.max, 8.0);
    if !at_most(domain_cells, MOST_DOMAIN_CELLS) {
        return Err(r.field(
            "RigidBodies",
            format!(
                "the container holds about {domain_cells:.3e} particle spacings at radius \
                 {radius}; the built-in solver takes at most {MOST_DOMAIN_CELLS:.0e}"
            ),
        ));
    }
    let mut lattice = 0.0;
    for (i, block) in spec.blocks.iter().enumerate() {
        let (lo, hi) = block.bounds();
        lattice += cells(lo, hi, 2.0);
        if !at_most(lattice, MOST_PARTICLES as f64) {
            return Err(r.field(
                &format!("FluidBlocks[{i}]"),
                format!(
                    "the fluid blocks hold about {lattice:.3e} particles at radius {radius}; \
                     the built-in solver takes at most {MOST_PARTICLES}"
                ),
            ));
        }
    }
    let emitted = (spec.emitted_volume(seconds) / volume).ceil() as f64;
    if !at_most(lattice + emitted.max(0.0), MOST_PARTICLES as f64) {
        return Err(r.field(
            "Emitters",
            format!(
                "the emitters release about {emitted:.3e} particles in {seconds} s at radius \
                 {radius}; the built-in solver takes at most {MOST_PARTICLES}"
            ),
        ));
    }
    let initial = spec.initial_state().0.len();
    spec.initial_particles = initial;
    spec.particles = initial + emitted.max(0.0) as usize;
    spec.validate()
        .map_err(|e| r.field("scene", e.to_string()))?;
    Ok(SplishScene { spec, warnings })
}
