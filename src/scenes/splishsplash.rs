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
//!
//! The file is read into typed structs ([`SceneFile`] and its parts) whose
//! fields are [`Entry`]s: a value of the expected type, absent, or of
//! another type kept as written, so that the phases of
//! [`read_splishsplash_scene`] name the file, the field and the value in
//! their messages.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;
use serde::de::{DeserializeOwned, Deserializer, Error as _};
use serde_json::{Map, Value};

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

/// A value of the file: absent, of the type the reader expects, or of
/// another type, kept as written for the message that names it. Reading
/// one never fails, so the reader's checks, not the deserializer, decide
/// which mistake of a file is reported first.
#[derive(Debug, Default)]
enum Entry<T> {
    #[default]
    Absent,
    Typed(T),
    Other(Value),
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Entry<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(deserializer)?;
        Ok(match T::deserialize(&value) {
            Ok(typed) => Entry::Typed(typed),
            Err(_) => Entry::Other(value),
        })
    }
}

impl<T> Entry<T> {
    fn is_present(&self) -> bool {
        !matches!(self, Entry::Absent)
    }

    /// The value when it has the expected type.
    fn typed(&self) -> Option<&T> {
        match self {
            Entry::Typed(t) => Some(t),
            _ => None,
        }
    }
}

impl Entry<bool> {
    /// A switch: on only when it is `true`.
    fn on(&self) -> bool {
        matches!(self, Entry::Typed(true))
    }
}

impl Entry<i64> {
    /// An integer setting, 0 when absent or not an integer.
    fn or_zero(&self) -> i64 {
        self.typed().copied().unwrap_or(0)
    }
}

impl<T> Entry<Vec<T>> {
    /// A list, empty when absent or not a list.
    fn items(&self) -> &[T] {
        self.typed().map_or(&[], Vec::as_slice)
    }
}

/// An object of the file read as `T`; any other value reads as `T`'s
/// default, as if its keys were all absent.
#[derive(Debug, Default)]
struct Object<T>(T);

impl<'de, T: DeserializeOwned + Default> Deserialize<'de> for Object<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(deserializer)?;
        if value.is_object() {
            T::deserialize(&value).map(Object).map_err(D::Error::custom)
        } else {
            Ok(Object(T::default()))
        }
    }
}

/// `[x, y, z]` as written.
type Triple = [Entry<f64>; 3];

/// The parts of a scene file the reader looks at.
#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct SceneFile {
    #[serde(rename = "Configuration")]
    configuration: Entry<Object<Configuration>>,
    #[serde(rename = "Materials")]
    materials: Entry<Vec<Object<Material>>>,
    #[serde(rename = "RigidBodies")]
    rigid_bodies: Entry<Vec<Object<RigidBody>>>,
    #[serde(rename = "FluidBlocks")]
    fluid_blocks: Entry<Vec<Object<FluidBlockEntry>>>,
    #[serde(rename = "Emitters")]
    emitters: Entry<Vec<Object<EmitterEntry>>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct Configuration {
    #[serde(rename = "particleRadius")]
    particle_radius: Entry<f64>,
    #[serde(rename = "sim2D")]
    sim_2d: Entry<bool>,
    #[serde(rename = "stopAt")]
    stop_at: Entry<f64>,
    #[serde(rename = "dataExportFPS")]
    data_export_fps: Entry<f64>,
    gravitation: Entry<Triple>,
    /// Every other setting, by name (for [`IGNORED`]).
    #[serde(flatten)]
    other: Map<String, Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct Material {
    density0: Entry<f64>,
    #[serde(rename = "Standard viscosity")]
    standard_viscosity: Object<StandardViscosity>,
    #[serde(rename = "Bender et al. 2017")]
    vorticity: Entry<Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct StandardViscosity {
    viscosity: Entry<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct RigidBody {
    #[serde(rename = "geometryFile")]
    geometry_file: Entry<String>,
    #[serde(rename = "isDynamic")]
    is_dynamic: Entry<bool>,
    #[serde(rename = "isWall")]
    is_wall: Entry<bool>,
    #[serde(rename = "mapInvert")]
    map_invert: Entry<bool>,
    #[serde(rename = "rotationAngle")]
    rotation_angle: Entry<f64>,
    translation: Entry<Triple>,
    scale: Entry<Triple>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct FluidBlockEntry {
    start: Entry<Triple>,
    end: Entry<Triple>,
    translation: Entry<Triple>,
    scale: Entry<Triple>,
    #[serde(rename = "denseMode")]
    dense_mode: Entry<i64>,
    #[serde(rename = "initialVelocity")]
    initial_velocity: Entry<Triple>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
struct EmitterEntry {
    #[serde(rename = "type")]
    kind: Entry<i64>,
    translation: Entry<Triple>,
    #[serde(rename = "rotationAxis")]
    rotation_axis: Entry<Triple>,
    #[serde(rename = "rotationAngle")]
    rotation_angle: Entry<f64>,
    /// Particles across, in 2D.
    height: Entry<f64>,
    /// Particles across, in 3D.
    width: Entry<f64>,
    velocity: Entry<f64>,
    #[serde(rename = "emitStartTime")]
    emit_start_time: Entry<f64>,
    #[serde(rename = "emitEndTime")]
    emit_end_time: Entry<f64>,
}

/// The `Configuration` as the scene takes it over.
struct Settings {
    radius: f32,
    dimension: Dimension,
    /// `sim2D`.
    two: bool,
    seconds: f32,
    fps: f32,
    gravity: Vec3,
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

    fn unsupported(&self, what: impl Into<String>) -> SplishSceneError {
        SplishSceneError::Unsupported {
            path: self.path.to_path_buf(),
            what: what.into(),
        }
    }

    /// A finite number, `None` when absent.
    fn number(&self, e: &Entry<f64>, field: &str) -> Result<Option<f32>, SplishSceneError> {
        match e {
            Entry::Absent => Ok(None),
            Entry::Typed(x) if x.is_finite() => Ok(Some(*x as f32)),
            Entry::Typed(x) => Err(self.field(field, format!("expected a number, found {x}"))),
            Entry::Other(v) => Err(self.field(field, format!("expected a number, found {v}"))),
        }
    }

    /// A number, `default` when absent.
    fn number_or(
        &self,
        e: &Entry<f64>,
        field: &str,
        default: f32,
    ) -> Result<f32, SplishSceneError> {
        Ok(self.number(e, field)?.unwrap_or(default))
    }

    /// `[x, y, z]` of finite numbers, `None` when absent.
    fn vec3(&self, e: &Entry<Triple>, field: &str) -> Result<Option<Vec3>, SplishSceneError> {
        match e {
            Entry::Absent => Ok(None),
            Entry::Typed([x, y, z]) => {
                // (An element of an array is never absent.)
                let number = |c| self.number(c, field).map(Option::unwrap_or_default);
                Ok(Some(Vec3::new(number(x)?, number(y)?, number(z)?)))
            }
            Entry::Other(v) => Err(self.field(field, format!("expected [x, y, z], found {v}"))),
        }
    }

    /// The optional `[x, y, z]` `key` of the object `field`.
    fn opt_vec3(
        &self,
        e: &Entry<Triple>,
        key: &str,
        field: &str,
        default: Vec3,
    ) -> Result<Vec3, SplishSceneError> {
        Ok(self.vec3(e, &format!("{field}.{key}"))?.unwrap_or(default))
    }
}

/// Reads a SPlisHSPlasH scene file, in phases: the file into its typed
/// structs, then the configuration, the material, the container, the
/// fluid blocks, the emitters, and the sizes the solver can take.
pub fn read_splishsplash_scene(path: &Path) -> Result<SplishScene, SplishSceneError> {
    let file = read_scene_file(path)?;
    let r = Reader { path };
    let mut warnings = Vec::new();
    let settings = r.configuration(&file, &mut warnings)?;
    let (rest_density, viscosity) = r.material(&file, &mut warnings)?;
    let domain = r.container(&file, settings.two)?;
    let blocks = r.fluid_blocks(&file, &settings, &domain, &mut warnings)?;
    let emitters = r.emitters(&file, &settings)?;
    let mut spec = SceneSpec {
        name: scene_name(path),
        description: format!("from {}", path.display()),
        dimension: settings.dimension,
        particles: 0,
        initial_particles: 0,
        seconds: settings.seconds,
        seed: 1,
        radius: settings.radius,
        rest_density,
        fps: settings.fps,
        gravity: settings.gravity,
        viscosity,
        jitter: 0.0,
        domain,
        walls: Vec::new(),
        blocks,
        emitters,
        air_emitters: Vec::new(),
    };
    let emitted = r.check_sizes(&spec, settings.two)?;
    let initial = spec.initial_state().0.len();
    spec.initial_particles = initial;
    spec.particles = initial + emitted.max(0.0) as usize;
    spec.validate()
        .map_err(|e| r.field("scene", e.to_string()))?;
    Ok(SplishScene { spec, warnings })
}

/// The file's text as JSON, then as a [`SceneFile`].
fn read_scene_file(path: &Path) -> Result<SceneFile, SplishSceneError> {
    let text = std::fs::read_to_string(path).map_err(|error| SplishSceneError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let json: Value = serde_json::from_str(&text).map_err(|error| SplishSceneError::Json {
        path: path.to_path_buf(),
        error,
    })?;
    // (Reading the typed structs from a JSON value does not fail.)
    Object::<SceneFile>::deserialize(&json)
        .map(|file| file.0)
        .map_err(|error| SplishSceneError::Json {
            path: path.to_path_buf(),
            error,
        })
}

/// The scene's name: `dambreak2d/scene.json` is "dambreak2d";
/// `dambreak2d.json` too.
fn scene_name(path: &Path) -> String {
    let named = |p: Option<&std::ffi::OsStr>| p.map(|n| n.to_string_lossy().into_owned());
    if path.file_name().is_some_and(|n| n == "scene.json") {
        named(path.parent().and_then(|p| p.file_name()))
    } else {
        named(path.file_stem())
    }
    .unwrap_or_else(|| "scene".into())
}

impl Reader<'_> {
    /// `Configuration` (required): the radius (required, positive), the
    /// dimension, the duration, the frame rate and gravity; settings the
    /// built-in solver does not take over are named in a warning.
    fn configuration(
        &self,
        file: &SceneFile,
        warnings: &mut Vec<String>,
    ) -> Result<Settings, SplishSceneError> {
        let Entry::Typed(Object(config)) = &file.configuration else {
            return Err(self.field("Configuration", "missing"));
        };
        let radius = self
            .number(&config.particle_radius, "Configuration.particleRadius")?
            .ok_or_else(|| self.field("Configuration.particleRadius", "missing"))?;
        if radius <= 0.0 {
            return Err(self.field("Configuration.particleRadius", "must be positive"));
        }
        let two = config.sim_2d.on();
        let dimension = if two {
            Dimension::Two
        } else {
            Dimension::Three
        };
        let seconds = match self.number(&config.stop_at, "Configuration.stopAt")? {
            Some(seconds) => seconds,
            None => {
                warnings.push("Configuration.stopAt is not set: simulating 3 s".into());
                3.0
            }
        };
        let fps = self.number_or(
            &config.data_export_fps,
            "Configuration.dataExportFPS",
            EXPORT_FPS,
        )?;
        let gravity = self.opt_vec3(
            &config.gravitation,
            "gravitation",
            "Configuration",
            Vec3::new(0.0, -9.81, 0.0),
        )?;
        let ignored: Vec<&str> = IGNORED
            .iter()
            .copied()
            .filter(|k| config.other.contains_key(*k))
            .collect();
        if !ignored.is_empty() {
            warnings.push(format!(
                "the built-in solver uses its own method and time steps; not taken over: {}",
                ignored.join(", ")
            ));
        }
        Ok(Settings {
            radius,
            dimension,
            two,
            seconds,
            fps,
            gravity,
        })
    }

    /// `Materials[0]`: the rest density and the (kinematic) viscosity;
    /// vorticity is named in a warning.
    fn material(
        &self,
        file: &SceneFile,
        warnings: &mut Vec<String>,
    ) -> Result<(f32, f32), SplishSceneError> {
        let material = file.materials.items().first().map(|m| &m.0);
        let rest_density = match material {
            Some(m) => self.number_or(&m.density0, "Materials[0].density0", 1000.0)?,
            None => 1000.0,
        };
        let viscosity = match material {
            Some(m) => self.number_or(
                &m.standard_viscosity.0.viscosity,
                "Materials[0].Standard viscosity.viscosity",
                0.01,
            )?,
            None => 0.01,
        };
        if material.is_some_and(|m| m.vorticity.is_present()) {
            warnings.push("Materials[0]: vorticity (Bender et al. 2017) is not simulated".into());
        }
        Ok((rest_density, viscosity))
    }

    /// `RigidBodies`: the container, the one inverted, static, unrotated
    /// wall box; every other body is an error.
    fn container(&self, file: &SceneFile, two: bool) -> Result<Aabb, SplishSceneError> {
        let mut domain = None;
        for (i, Object(body)) in file.rigid_bodies.items().iter().enumerate() {
            let field = format!("RigidBodies[{i}]");
            let geometry = body.geometry_file.typed().map_or("", String::as_str);
            if !geometry.ends_with("UnitBox.obj") {
                return Err(
                    self.unsupported(format!("{field}: geometry `{geometry}` (only UnitBox.obj)"))
                );
            }
            if body.is_dynamic.on() {
                return Err(self.unsupported(format!("{field}: a dynamic body")));
            }
            let angle =
                self.number_or(&body.rotation_angle, &format!("{field}.rotationAngle"), 0.0)?;
            if angle.abs() > 1e-6 {
                return Err(self.unsupported(format!("{field}: a rotated body")));
            }
            if !(body.is_wall.on() && body.map_invert.on()) {
                return Err(self.unsupported(format!(
                    "{field}: a solid box inside the liquid (only a container: isWall and mapInvert)"
                )));
            }
            if domain.is_some() {
                return Err(self.unsupported(format!("{field}: a second container")));
            }
            let t = self.opt_vec3(&body.translation, "translation", &field, Vec3::ZERO)?;
            let s = self.opt_vec3(&body.scale, "scale", &field, Vec3::ONE)?;
            let (mut lo, mut hi) = (t - 0.5 * s.abs(), t + 0.5 * s.abs());
            if two {
                (lo.z, hi.z) = (0.0, 0.0);
            }
            domain = Some(Aabb::new(lo, hi));
        }
        domain.ok_or_else(|| {
            self.unsupported("no container: a RigidBodies entry with isWall and mapInvert")
        })
    }

    /// `FluidBlocks`: boxes filled as SPlisHSPlasH fills them.
    fn fluid_blocks(
        &self,
        file: &SceneFile,
        settings: &Settings,
        domain: &Aabb,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<FluidBlock>, SplishSceneError> {
        let radius = settings.radius;
        let mut blocks = Vec::new();
        for (i, Object(block)) in file.fluid_blocks.items().iter().enumerate() {
            let field = format!("FluidBlocks[{i}]");
            let start = self
                .vec3(&block.start, &format!("{field}.start"))?
                .ok_or_else(|| self.field(&field, "no start"))?;
            let end = self
                .vec3(&block.end, &format!("{field}.end"))?
                .ok_or_else(|| self.field(&field, "no end"))?;
            let t = self.opt_vec3(&block.translation, "translation", &field, Vec3::ZERO)?;
            let s = self.opt_vec3(&block.scale, "scale", &field, Vec3::ONE)?;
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
            if settings.gravity.y < 0.0 && gap > 0.0 && gap <= 3.0 * radius + 1e-4 * radius {
                min.y -= gap;
                max.y -= gap;
            }
            if settings.two {
                (min.z, max.z) = (0.0, 0.0);
            }
            if block.dense_mode.or_zero() != 0 {
                warnings.push(format!(
                    "{field}: denseMode is not taken over (a regular lattice)"
                ));
            }
            blocks.push(FluidBlock::Box {
                min,
                max,
                velocity: self.opt_vec3(
                    &block.initial_velocity,
                    "initialVelocity",
                    &field,
                    Vec3::ZERO,
                )?,
            });
        }
        Ok(blocks)
    }

    /// `Emitters`: box emitters (`type` 0) along their rotated +x axis.
    fn emitters(
        &self,
        file: &SceneFile,
        settings: &Settings,
    ) -> Result<Vec<Emitter>, SplishSceneError> {
        let (two, radius) = (settings.two, settings.radius);
        let mut emitters = Vec::new();
        for (i, Object(e)) in file.emitters.items().iter().enumerate() {
            let field = format!("Emitters[{i}]");
            if e.kind.or_zero() != 0 {
                return Err(self.unsupported(format!(
                    "{field}: a sphere emitter (only box emitters, type 0)"
                )));
            }
            let position = self.opt_vec3(&e.translation, "translation", &field, Vec3::ZERO)?;
            let axis = self.opt_vec3(&e.rotation_axis, "rotationAxis", &field, Vec3::Z)?;
            let angle =
                self.number_or(&e.rotation_angle, &format!("{field}.rotationAngle"), 0.0)?;
            let axis = if two {
                Vec3::Z
            } else {
                axis.normalize_or(Vec3::Z)
            };
            let direction = glam::Quat::from_axis_angle(axis, angle) * Vec3::X;
            let across = if two { &e.height } else { &e.width };
            let across = self.number_or(across, &format!("{field}.width"), 4.0)?;
            let number = |value: &Entry<f64>, key: &str, default: f32| {
                self.number_or(value, &format!("{field}.{key}"), default)
            };
            emitters.push(Emitter {
                position,
                direction,
                speed: number(&e.velocity, "velocity", 1.0)?,
                width: across * 2.0 * radius,
                kind: EmitterKind::Jet,
                jitter: 0.0,
                start: number(&e.emit_start_time, "emitStartTime", 0.0)?,
                end: number(&e.emit_end_time, "emitEndTime", f32::MAX)
                    .map(|t| t.min(settings.seconds.max(0.0) + 1.0))?,
            });
        }
        Ok(emitters)
    }

    /// The counts follow from the radius and the sizes, not from the file's
    /// length: they are checked before the lattice is laid out (a radius of
    /// 1e-9 would otherwise fill a block with 10^18 particles). Returns
    /// about how many particles the emitters release.
    fn check_sizes(&self, spec: &SceneSpec, two: bool) -> Result<f64, SplishSceneError> {
        let (radius, seconds, domain) = (spec.radius, spec.seconds, spec.domain);
        let volume = match spec.dimension {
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
            return Err(self.field(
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
                return Err(self.field(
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
            return Err(self.field(
                "Emitters",
                format!(
                    "the emitters release about {emitted:.3e} particles in {seconds} s at radius \
                     {radius}; the built-in solver takes at most {MOST_PARTICLES}"
                ),
            ));
        }
        Ok(emitted)
    }
}
