//! A simulation: a sequence of frames (files on disk or frames in memory)
//! with its frame rate, dimension, particle radius and rest density, read
//! lazily through a bounded cache.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};

use glam::Vec3;
use rayon::prelude::*;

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
    /// Frames being read ahead on their own threads ([`Simulation::prefetch`]);
    /// `decoded` is signalled as each one ends.
    in_flight: Mutex<HashSet<usize>>,
    decoded: Condvar,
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
            in_flight: Mutex::new(HashSet::new()),
            decoded: Condvar::new(),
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
            in_flight: Mutex::new(HashSet::new()),
            decoded: Condvar::new(),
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
    /// The number in frame `index`'s file name (what the timeline, `--frames`
    /// and keyframes go by); the index itself past the end.
    pub fn frame_number(&self, index: usize) -> i64 {
        self.info
            .frame_numbers
            .get(index)
            .copied()
            .unwrap_or(index as i64)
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

    /// The frame (or its basic form) if the cache holds it.
    fn cached_basic(&self, index: usize) -> Option<Arc<ParticleFrame>> {
        self.cached((index, true))
            .or_else(|| self.cached((index, false)))
    }

    /// Starts reading frame `index` ahead, on a thread of its own, into the
    /// cache (a no-op when it is there, being read, out of range, or made
    /// in memory): whoever asks for it next finds it decoded, or waits for
    /// the read already under way instead of starting another. The state
    /// of a sequence is computed frame after frame, so the timeline asks
    /// for the next frame's file while it works on this one: reading a
    /// frame (gzip's inflate, single-threaded) overlaps the parallel work.
    /// An error is not kept: the reader that asks next meets it itself.
    pub fn prefetch(self: &Arc<Self>, index: usize) {
        if index >= self.len() || matches!(self.source, Source::Memory { .. }) {
            return;
        }
        if self.cached_basic(index).is_some() {
            return;
        }
        if !self
            .in_flight
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(index)
        {
            return;
        }
        let sim = Arc::clone(self);
        let spawned = std::thread::Builder::new()
            .name(format!("kanagawa-read-{index}"))
            .spawn(move || {
                let _ = sim.decode(index);
                sim.in_flight
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .remove(&index);
                sim.decoded.notify_all();
            });
        if spawned.is_err() {
            // No thread: the frame is read when asked for.
            self.in_flight
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .remove(&index);
        }
    }

    /// The frame's particles with velocities from the file only (may be empty).
    fn basic_frame(&self, index: usize) -> Result<Arc<ParticleFrame>, ReadError> {
        if let Some(f) = self.cached_basic(index) {
            return Ok(f);
        }
        // A read ahead of it under way: wait for it (on its own thread, it
        // needs nothing this one holds), then take what it stored.
        {
            let mut flying = self.in_flight.lock().unwrap_or_else(|e| e.into_inner());
            while flying.contains(&index) {
                flying = self.decoded.wait(flying).unwrap_or_else(|e| e.into_inner());
            }
        }
        if let Some(f) = self.cached_basic(index) {
            return Ok(f);
        }
        self.decode(index)
    }

    /// Reads and decodes frame `index` into the cache.
    fn decode(&self, index: usize) -> Result<Arc<ParticleFrame>, ReadError> {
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

/// The particle radius of a frame from its number density in the bulk
/// (DESIGN.md §2): R = V^(1/d) / 2 with V the volume per particle, counted
/// within a disc (sphere) of 8 R around the particles in the bulk (the
/// 75th percentile of the counts: surface particles see half a disc).
/// Half the median nearest-neighbour distance, the first guess, is too
/// small on clumped or lined-up data (MPM: 0.00178 for 0.00195, FLIP:
/// 0.00136 for 0.00195), and so are supports sized by it.
pub fn estimate_radius(positions: &[Vec3], dimension: Dimension) -> Option<f32> {
    let mut radius = nearest_neighbour_radius(positions, dimension)?;
    for _ in 0..2 {
        match number_density_radius(positions, dimension, 8.0 * radius) {
            Some(r) => radius = r,
            None => break,
        }
    }
    Some(radius)
}

/// R from the number density within `search` of (a sample of) the particles.
fn number_density_radius(positions: &[Vec3], dimension: Dimension, search: f32) -> Option<f32> {
    const SAMPLE: usize = 20_000;
    if positions.len() < 8 || !(search.is_finite() && search > 0.0) {
        return None;
    }
    let grid = crate::spatial::grid::UniformGrid::for_radius(positions, search, dimension);
    let step = positions.len().div_ceil(SAMPLE);
    let s2 = search * search;
    let mut counts: Vec<u32> = positions
        .par_iter()
        .step_by(step)
        .map(|&p| {
            let mut n = 0u32;
            grid.for_each_candidate(p, |j| {
                n += ((positions[j as usize] - p).length_squared() <= s2) as u32;
            });
            n
        })
        .collect();
    let k = counts.len() * 3 / 4;
    let (_, &mut bulk, _) = counts.select_nth_unstable(k);
    // Too few in the disc to be a bulk: the nearest-neighbour guess stays.
    if bulk < 8 {
        return None;
    }
    let volume = match dimension {
        Dimension::Two => std::f32::consts::PI * s2 / bulk as f32,
        Dimension::Three => 4.0 / 3.0 * std::f32::consts::PI * s2 * search / bulk as f32,
    };
    let r = 0.5 * volume.powf(1.0 / dimension.count() as f32);
    (r.is_finite() && r > 0.0).then_some(r)
}

/// Half the median nearest-neighbour distance.
fn nearest_neighbour_radius(positions: &[Vec3], dimension: Dimension) -> Option<f32> {
    if positions.len() < 2 {
        return None;
    }
    let (lo, hi) = bounding_box(positions);
    let size = hi - lo;
    let d = dimension.count();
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Arc<Simulation> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/samples/falling-block-2d");
        Arc::new(Simulation::open(&dir, SimulationOptions::default()).expect("the sample"))
    }

    #[test]
    fn frames_read_ahead_are_the_frames_read_when_asked() {
        let fresh = sample();
        let ahead = sample();
        // Read ahead every frame at once, then ask for them while those
        // reads are still under way: each read once, none lost, the same
        // frames as reading them one by one.
        for k in 0..ahead.len() {
            ahead.prefetch(k);
        }
        for k in (0..ahead.len()).rev() {
            let (a, b) = (
                ahead.frame(k).expect("read ahead"),
                fresh.frame(k).expect("read"),
            );
            assert_eq!(a.ids, b.ids, "frame {k}");
            assert_eq!(a.positions, b.positions, "frame {k}");
            assert_eq!(a.velocities, b.velocities, "frame {k}");
        }
        assert!(ahead.in_flight.lock().unwrap().is_empty());
        // Out of range, or already there: nothing to do.
        ahead.prefetch(ahead.len() + 3);
        ahead.prefetch(0);
        assert!(ahead.in_flight.lock().unwrap().is_empty());
    }

    /// A block of `n` × `m` clumps of 2 × 2 particles 2R apart, the clumps
    /// 6R apart (the clumping of a falling SPH block): 4 particles per 36 R².
    fn clumped(n: usize, m: usize, r: f32) -> Vec<Vec3> {
        let mut out = Vec::new();
        for i in 0..n {
            for j in 0..m {
                for (a, b) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                    out.push(Vec3::new(
                        (6.0 * i as f32 + 2.0 * a) * r,
                        (6.0 * j as f32 + 2.0 * b) * r,
                        0.0,
                    ));
                }
            }
        }
        out
    }

    #[test]
    fn the_radius_of_a_lattice_is_half_its_spacing() {
        let lattice: Vec<Vec3> = (0..60)
            .flat_map(|i| (0..40).map(move |j| Vec3::new(i as f32 * 0.02, j as f32 * 0.02, 0.0)))
            .collect();
        let r = estimate_radius(&lattice, Dimension::Two).unwrap();
        assert!((r / 0.01 - 1.0).abs() < 0.03, "{r}");
    }

    #[test]
    fn clumped_particles_get_the_radius_of_their_volume() {
        // Volume per particle 9 R² of the clumps' R = 0.01: R_V = 1.5 × 0.01;
        // the nearest neighbour says 0.01.
        let points = clumped(30, 20, 0.01);
        assert!((nearest_neighbour_radius(&points, Dimension::Two).unwrap() - 0.01).abs() < 1e-4);
        let r = estimate_radius(&points, Dimension::Two).unwrap();
        assert!((r / 0.015 - 1.0).abs() < 0.05, "{r}");
    }
}
