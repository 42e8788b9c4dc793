//! A simulation: a sequence of frames (files on disk or frames in memory)
//! with its frame rate, dimension, particle radius and rest density, read
//! lazily through a bounded cache.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::Vec3;

use super::discover::{FrameFile, discover};
use super::frame_cache::FrameCache;
use super::particle_frame::ParticleFrame;
use super::scene_json::find_scene_settings;
use super::{Dimension, Provenance};
use crate::formats::{self, Format, RawFrame, ReadError, ReadErrorKind};
use crate::spatial::grid::nearest_neighbour_distances;

pub const DEFAULT_FPS: f32 = 25.0;
pub const DEFAULT_REST_DENSITY: f32 = 1000.0;
pub const DEFAULT_CACHE_BYTES: usize = 1 << 30;

/// What the user says about a simulation; anything left `None` comes from a
/// SPlisHSPlasH `scene.json` beside the frames, or is estimated, or defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    pub fps: Option<f32>,
    pub dimension: Option<Dimension>,
    pub radius: Option<f32>,
    pub rest_density: Option<f32>,
    /// Byte budget of the decoded-frame cache.
    pub cache_bytes: usize,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            fps: None,
            dimension: None,
            radius: None,
            rest_density: None,
            cache_bytes: DEFAULT_CACHE_BYTES,
        }
    }
}

/// Name, component count and value type of an attribute.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct AttributeSummary {
    pub name: String,
    pub components: usize,
    pub kind: &'static str,
}

impl std::fmt::Display for AttributeSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.components == 1 {
            write!(f, "{} ({})", self.name, self.kind)
        } else {
            write!(f, "{} ({}×{})", self.name, self.kind, self.components)
        }
    }
}

/// Facts about a simulation known after opening it.
#[derive(Debug, Clone)]
pub struct SimulationInfo {
    /// The input as the user named it (pattern, folder or scene name).
    pub source: String,
    /// Format of the frame files (`None` for frames made in memory).
    pub format: Option<Format>,
    pub frame_numbers: Vec<i64>,
    pub fps: f32,
    pub fps_from: Provenance,
    pub dimension: Dimension,
    pub dimension_from: Provenance,
    pub radius: f32,
    pub radius_from: Provenance,
    pub rest_density: f32,
    pub rest_density_from: Provenance,
    /// Attributes of the first frame, position first.
    pub attributes: Vec<AttributeSummary>,
    /// False when the first frame had no ids (particles matched by index).
    pub ids_from_file: bool,
    /// What the reader set aside or guessed (shown to the user).
    pub warnings: Vec<String>,
    /// The scene.json the settings were read from, if any.
    pub settings_file: Option<PathBuf>,
    /// Air emitters the scene defines (`kanagawa simulate` writes them into
    /// its scene.json); presets without emitters use these.
    pub air_emitters: Vec<super::AirEmitter>,
}

enum Source {
    Files(Vec<FrameFile>),
    Memory {
        name: String,
        frames: Vec<Arc<RawFrame>>,
    },
}

/// A particle simulation, read frame by frame on demand.
pub struct Simulation {
    info: SimulationInfo,
    source: Source,
    /// Key: (frame index, velocities resolved).
    cache: Mutex<FrameCache<(usize, bool), ParticleFrame>>,
}

impl Simulation {
    /// Opens a folder, a pattern (`ParticleData_Fluid_{}.bgeo`,
    /// `frame_####.vtk`) or a single file. Reads the first frame to learn the
    /// dimension, radius and attributes; other frames are read when asked for.
    pub fn open(input: &Path, options: SimulationOptions) -> Result<Self, ReadError> {
        let found = discover(input)?;
        let first = &found.files[0];
        let raw = formats::read_file(&first.path).map_err(|e| e.with_frame(first.number))?;
        let frames_dir = first.path.parent().unwrap_or(Path::new("."));
        let mut warnings = found.warnings.clone();
        let scene = match find_scene_settings(frames_dir) {
            Some(Ok(s)) => Some(s),
            Some(Err(message)) => {
                warnings.push(format!("ignoring scene settings: {message}"));
                None
            }
            None => None,
        };
        let numbers: Vec<i64> = found.files.iter().map(|f| f.number).collect();
        let mut info = settle_info(
            found.pattern.clone(),
            Some(raw.format),
            numbers,
            &raw,
            options,
            scene.as_ref(),
        )
        .map_err(|kind| ReadError::new(&first.path, kind).with_frame(first.number))?;
        info.warnings.splice(0..0, warnings);
        Ok(Self {
            info,
            source: Source::Files(found.files),
            cache: Mutex::new(FrameCache::new(options.cache_bytes)),
        })
    }

    /// A simulation from frames held in memory (the built-in solver, tests).
    pub fn from_frames(
        name: impl Into<String>,
        frames: Vec<(i64, RawFrame)>,
        options: SimulationOptions,
    ) -> Result<Self, ReadError> {
        let name = name.into();
        if frames.is_empty() {
            return Err(ReadError::new(
                &name,
                ReadErrorKind::Malformed("a simulation needs at least one frame".into()),
            ));
        }
        let numbers: Vec<i64> = frames.iter().map(|f| f.0).collect();
        if numbers.windows(2).any(|w| w[1] <= w[0]) {
            return Err(ReadError::new(
                &name,
                ReadErrorKind::Malformed("frame numbers must increase".into()),
            ));
        }
        let info = settle_info(
            name.clone(),
            None,
            numbers.clone(),
            &frames[0].1,
            options,
            None,
        )
        .map_err(|kind| ReadError::new(&name, kind).with_frame(numbers[0]))?;
        let frames = frames.into_iter().map(|f| Arc::new(f.1)).collect();
        Ok(Self {
            info,
            source: Source::Memory { name, frames },
            cache: Mutex::new(FrameCache::new(options.cache_bytes)),
        })
    }

    pub fn info(&self) -> &SimulationInfo {
        &self.info
    }
    pub fn len(&self) -> usize {
        self.info.frame_numbers.len()
    }
    pub fn is_empty(&self) -> bool {
        self.info.frame_numbers.is_empty()
    }
    pub fn dimension(&self) -> Dimension {
        self.info.dimension
    }
    pub fn radius(&self) -> f32 {
        self.info.radius
    }
    pub fn fps(&self) -> f32 {
        self.info.fps
    }
    /// Time of frame `index` in seconds since the first frame.
    pub fn time(&self, index: usize) -> f32 {
        (self.info.frame_numbers[index] - self.info.frame_numbers[0]) as f32 / self.info.fps
    }
    /// The file of frame `index`, if the frames are files.
    pub fn path(&self, index: usize) -> Option<&Path> {
        match &self.source {
            Source::Files(files) => Some(&files[index].path),
            Source::Memory { .. } => None,
        }
    }

    fn error(&self, index: usize, kind: ReadErrorKind) -> ReadError {
        let path = match &self.source {
            Source::Files(files) => files[index].path.clone(),
            Source::Memory { name, .. } => name.into(),
        };
        ReadError::new(path, kind).with_frame(self.info.frame_numbers[index])
    }

    /// The frame as its file holds it (not cached).
    pub fn raw_frame(&self, index: usize) -> Result<Arc<RawFrame>, ReadError> {
        if index >= self.len() {
            return Err(self.error(
                self.len() - 1,
                ReadErrorKind::Malformed(format!("there is no frame index {index}")),
            ));
        }
        match &self.source {
            Source::Files(files) => {
                let file = &files[index];
                formats::read_file(&file.path)
                    .map(Arc::new)
                    .map_err(|e| e.with_frame(file.number))
            }
            Source::Memory { frames, .. } => Ok(frames[index].clone()),
        }
    }

    fn cached(&self, key: (usize, bool)) -> Option<Arc<ParticleFrame>> {
        self.cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&key)
    }

    fn store(&self, key: (usize, bool), frame: Arc<ParticleFrame>) {
        let bytes = frame.heap_bytes();
        self.cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, frame, bytes);
    }

    /// The frame's particles with velocities from the file only (may be empty).
    fn basic_frame(&self, index: usize) -> Result<Arc<ParticleFrame>, ReadError> {
        if let Some(f) = self
            .cached((index, true))
            .or_else(|| self.cached((index, false)))
        {
            return Ok(f);
        }
        let raw = self.raw_frame(index)?;
        let frame = ParticleFrame::from_raw(
            &raw,
            self.info.frame_numbers[index],
            self.time(index),
            self.info.dimension,
        )
        .map_err(|e| {
            let mut err = self.error(index, e.kind);
            err.location = e.location;
            err
        })?;
        let frame = Arc::new(frame);
        let resolved = !frame.needs_velocities();
        self.store((index, resolved), frame.clone());
        Ok(frame)
    }

    /// Frame `index` (0-based) with ids, positions, velocities (from the
    /// file, else by differences with the neighbouring frames) and the file's
    /// densities.
    pub fn frame(&self, index: usize) -> Result<Arc<ParticleFrame>, ReadError> {
        if let Some(f) = self.cached((index, true)) {
            return Ok(f);
        }
        let basic = self.basic_frame(index)?;
        if !basic.needs_velocities() {
            return Ok(basic);
        }
        let previous = if index > 0 {
            Some(self.basic_frame(index - 1)?)
        } else {
            None
        };
        let next = if index + 1 < self.len() {
            Some(self.basic_frame(index + 1)?)
        } else {
            None
        };
        let frame = Arc::new(
            (*basic)
                .clone()
                .with_velocities(previous.as_deref(), next.as_deref()),
        );
        self.store((index, true), frame.clone());
        Ok(frame)
    }
}

/// Bounding box of positions (zero box when empty).
pub fn bounding_box(positions: &[Vec3]) -> (Vec3, Vec3) {
    if positions.is_empty() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// 2D when every |z| is below 1e-6 of the largest extent.
pub fn detect_dimension(positions: &[Vec3]) -> Dimension {
    let (lo, hi) = bounding_box(positions);
    let extent = (hi - lo).max_element();
    let limit = 1.0e-6 * extent;
    if positions.iter().all(|p| p.z.abs() <= limit) {
        Dimension::Two
    } else {
        Dimension::Three
    }
}

/// Half the median nearest-neighbour distance.
pub fn estimate_radius(positions: &[Vec3], dimension: Dimension) -> Option<f32> {
    if positions.len() < 2 {
        return None;
    }
    let (lo, hi) = bounding_box(positions);
    let size = hi - lo;
    let d = match dimension {
        Dimension::Two => 2,
        Dimension::Three => 3,
    };
    let measure: f32 = [size.x, size.y, size.z][..d]
        .iter()
        .map(|s| s.max(1e-12))
        .product();
    let mut search = 2.0 * (measure / positions.len() as f32).powf(1.0 / d as f32);
    if !(search.is_finite() && search > 0.0) {
        search = size.max_element().max(1e-6);
    }
    for _ in 0..12 {
        let distances = nearest_neighbour_distances(positions, search, dimension);
        let mut found: Vec<f32> = distances.into_iter().flatten().collect();
        if found.len() * 2 >= positions.len() {
            let mid = found.len() / 2;
            let (_, median, _) = found.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
            return (*median > 0.0).then_some(*median * 0.5);
        }
        search *= 2.0;
    }
    None
}

fn settle_info(
    source: String,
    format: Option<Format>,
    frame_numbers: Vec<i64>,
    first: &RawFrame,
    options: SimulationOptions,
    scene: Option<&super::scene_json::SceneSettings>,
) -> Result<SimulationInfo, ReadErrorKind> {
    let mut warnings = Vec::new();
    let pick = |given: Option<f32>, from_scene: Option<f32>| match (given, from_scene) {
        (Some(v), _) => Some((v, Provenance::Given)),
        (None, Some(v)) => Some((v, Provenance::SceneFile)),
        _ => None,
    };
    let (fps, fps_from) =
        pick(options.fps, scene.and_then(|s| s.fps)).unwrap_or((DEFAULT_FPS, Provenance::Default));
    if !(fps > 0.0 && fps.is_finite()) {
        return Err(ReadErrorKind::Malformed(format!(
            "the frame rate must be positive (got {fps})"
        )));
    }
    let (dimension, dimension_from) = match (options.dimension, scene.and_then(|s| s.two_d)) {
        (Some(d), _) => (d, Provenance::Given),
        (None, Some(two_d)) => (
            if two_d {
                Dimension::Two
            } else {
                Dimension::Three
            },
            Provenance::SceneFile,
        ),
        _ => (detect_dimension(&first.positions), Provenance::Estimated),
    };
    let (rest_density, rest_density_from) =
        pick(options.rest_density, scene.and_then(|s| s.rest_density))
            .unwrap_or((DEFAULT_REST_DENSITY, Provenance::Default));
    let radius = match pick(options.radius, scene.and_then(|s| s.radius)) {
        Some(r) => r,
        None => {
            let mut positions = first.positions.clone();
            if dimension == Dimension::Two {
                positions.iter_mut().for_each(|p| p.z = 0.0);
            }
            if let Some((particle, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite())
            {
                let value = [p.x, p.y, p.z]
                    .into_iter()
                    .find(|v| !v.is_finite())
                    .unwrap_or(f32::NAN);
                return Err(ReadErrorKind::NonFinite {
                    field: "position".into(),
                    particle,
                    value,
                });
            }
            match estimate_radius(&positions, dimension) {
                Some(r) => (r, Provenance::Estimated),
                None => {
                    return Err(ReadErrorKind::Malformed(
                        "cannot estimate the particle radius from the first frame (too few particles): give it with --radius".into(),
                    ));
                }
            }
        }
    };
    let (radius, radius_from) = radius;
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(ReadErrorKind::Malformed(format!(
            "the particle radius must be positive (got {radius})"
        )));
    }
    let mut attributes = vec![AttributeSummary {
        name: "position".into(),
        components: 3,
        kind: "float",
    }];
    attributes.extend(first.attributes.iter().map(|a| AttributeSummary {
        name: a.name.clone(),
        components: a.components,
        kind: a.data.type_name(),
    }));
    let ids_from_file = first.attribute(super::particle_frame::ID_NAMES).is_some();
    if !ids_from_file {
        warnings.push("the frames have no `id` attribute: particles are followed by index, which is wrong if the simulator reorders them".into());
    }
    Ok(SimulationInfo {
        source,
        format,
        frame_numbers,
        fps,
        fps_from,
        dimension,
        dimension_from,
        radius,
        radius_from,
        rest_density,
        rest_density_from,
        attributes,
        ids_from_file,
        warnings,
        settings_file: scene.map(|s| s.path.clone()),
        air_emitters: scene.map(|s| s.air_emitters.clone()).unwrap_or_default(),
    })
}
