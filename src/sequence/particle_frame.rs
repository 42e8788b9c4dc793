//! A frame's particles resolved for the pipeline: a stable id per particle,
//! position, velocity and (where the file has it) density, validated.

use glam::Vec3;

use crate::formats::{AttributeData, FormatError, RawFrame, ReadErrorKind};

use super::Dimension;
use super::id_hash::IdMap;

/// Where a frame's velocities come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum VelocitySource {
    File,
    /// Central (or one-sided) differences of positions by id over the
    /// neighbouring frames.
    FiniteDifference,
}

/// Attribute names (case-insensitive) recognised for the standard fields.
pub const ID_NAMES: &[&str] = &["id", "ids", "particle_id", "pid"];
pub const VELOCITY_NAMES: &[&str] = &["velocity", "velocities", "vel", "v"];
pub const DENSITY_NAMES: &[&str] = &["density", "rho"];

/// The particles of one frame.
#[derive(Debug, Clone)]
pub struct ParticleFrame {
    /// Frame number as in the file name.
    pub number: i64,
    /// Time of the frame in seconds from the first frame.
    pub time: f32,
    pub ids: Vec<i64>,
    /// False when the file had no ids and particle indices stand in.
    pub ids_from_file: bool,
    pub positions: Vec<Vec3>,
    pub velocities: Vec<Vec3>,
    pub velocity_source: VelocitySource,
    /// The file's density, where it has one.
    pub densities: Option<Vec<f32>>,
    index_of_id: IdMap<u32>,
}

impl ParticleFrame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
    /// The index of the particle with this id in this frame.
    pub fn index_of(&self, id: i64) -> Option<usize> {
        self.index_of_id.get(&id).map(|&i| i as usize)
    }
    /// Approximate heap size in bytes, for cache budgeting.
    pub fn heap_bytes(&self) -> usize {
        self.len() * (8 + 12 + 12 + 4 + 16)
    }

    /// A frame of these particles (ids unique, velocities one a particle),
    /// such as the coarse visual particles of [`crate::coarse`].
    pub fn from_parts(
        number: i64,
        time: f32,
        ids: Vec<i64>,
        positions: Vec<Vec3>,
        velocities: Vec<Vec3>,
    ) -> Self {
        assert_eq!(ids.len(), positions.len(), "an id a particle");
        assert_eq!(velocities.len(), positions.len(), "a velocity a particle");
        let mut index_of_id = IdMap::with_capacity_and_hasher(ids.len(), Default::default());
        for (i, &id) in ids.iter().enumerate() {
            let first = index_of_id.insert(id, i as u32);
            assert!(first.is_none(), "id {id} twice");
        }
        Self {
            number,
            time,
            ids,
            ids_from_file: true,
            positions,
            velocities,
            velocity_source: VelocitySource::File,
            densities: None,
            index_of_id,
        }
    }

    /// Resolves a raw frame: ids, positions and the file's velocities and
    /// densities, all checked for sanity. Velocities are left empty (and
    /// `velocity_source` says `FiniteDifference`) when the file has none;
    /// [`with_velocities`](Self::with_velocities) fills them.
    pub fn from_raw(
        raw: &RawFrame,
        number: i64,
        time: f32,
        dimension: Dimension,
    ) -> Result<Self, FormatError> {
        let n = raw.len();
        let mut positions = raw.positions.clone();
        for (i, p) in positions.iter().enumerate() {
            if let Some(value) = [p.x, p.y, p.z].into_iter().find(|v| !v.is_finite()) {
                return Err(FormatError::new(ReadErrorKind::NonFinite {
                    field: "position".into(),
                    particle: i,
                    value,
                }));
            }
        }
        let (ids, ids_from_file) = match raw.attribute(ID_NAMES) {
            Some(a) if a.components == 1 => {
                let ids: Vec<i64> = match &a.data {
                    AttributeData::Int(v) => v.clone(),
                    AttributeData::Float(v) => {
                        let mut ids = Vec::with_capacity(n);
                        for (i, &f) in v.iter().enumerate() {
                            if !f.is_finite() || f.fract() != 0.0 {
                                return Err(FormatError::new(ReadErrorKind::Malformed(format!(
                                    "field `{}` of particle {i} is not an integer id ({f})",
                                    a.name
                                ))));
                            }
                            ids.push(f as i64);
                        }
                        ids
                    }
                };
                (ids, true)
            }
            _ => ((0..n as i64).collect(), false),
        };
        let mut index_of_id = IdMap::with_capacity_and_hasher(n, Default::default());
        for (i, &id) in ids.iter().enumerate() {
            if let Some(first) = index_of_id.insert(id, i as u32) {
                return Err(FormatError::new(ReadErrorKind::DuplicateId {
                    id,
                    first: first as usize,
                    second: i,
                }));
            }
        }
        let velocities = match raw.attribute(VELOCITY_NAMES) {
            Some(a) if a.components == 3 || a.components == 2 => {
                let k = a.components;
                let mut out = Vec::with_capacity(n);
                for i in 0..n {
                    let c = |j: usize| {
                        if j < k {
                            a.data.get_f32(i * k + j)
                        } else {
                            0.0
                        }
                    };
                    let v = Vec3::new(c(0), c(1), c(2));
                    if let Some(value) = [v.x, v.y, v.z].into_iter().find(|x| !x.is_finite()) {
                        return Err(FormatError::new(ReadErrorKind::NonFinite {
                            field: a.name.clone(),
                            particle: i,
                            value,
                        }));
                    }
                    out.push(v);
                }
                Some(out)
            }
            _ => None,
        };
        let densities = match raw.attribute(DENSITY_NAMES) {
            Some(a) if a.components == 1 => {
                let mut out = Vec::with_capacity(n);
                for i in 0..n {
                    let d = a.data.get_f32(i);
                    if !d.is_finite() {
                        return Err(FormatError::new(ReadErrorKind::NonFinite {
                            field: a.name.clone(),
                            particle: i,
                            value: d,
                        }));
                    }
                    out.push(d);
                }
                Some(out)
            }
            _ => None,
        };
        let velocity_source = if velocities.is_some() {
            VelocitySource::File
        } else {
            VelocitySource::FiniteDifference
        };
        let mut velocities = velocities.unwrap_or_default();
        if dimension == Dimension::Two {
            positions.iter_mut().for_each(|p| p.z = 0.0);
            velocities.iter_mut().for_each(|v| v.z = 0.0);
        }
        Ok(Self {
            number,
            time,
            ids,
            ids_from_file,
            positions,
            velocities,
            velocity_source,
            densities,
            index_of_id,
        })
    }

    /// True when velocities still have to be derived from neighbouring frames.
    pub fn needs_velocities(&self) -> bool {
        self.velocities.len() != self.positions.len()
    }

    /// Fills velocities by differences of positions by id with the previous
    /// and next frame (central where both have the particle, one-sided where
    /// one has it, zero where neither has).
    pub fn with_velocities(
        mut self,
        previous: Option<&ParticleFrame>,
        next: Option<&ParticleFrame>,
    ) -> Self {
        let mut velocities = Vec::with_capacity(self.len());
        for (i, &id) in self.ids.iter().enumerate() {
            let before = previous.and_then(|f| f.index_of(id).map(|j| (f.positions[j], f.time)));
            let after = next.and_then(|f| f.index_of(id).map(|j| (f.positions[j], f.time)));
            let here = (self.positions[i], self.time);
            let (a, b) = match (before, after) {
                (Some(a), Some(b)) => (a, b),
                (Some(a), None) => (a, here),
                (None, Some(b)) => (here, b),
                (None, None) => (here, here),
            };
            let dt = b.1 - a.1;
            velocities.push(if dt > 0.0 {
                (b.0 - a.0) / dt
            } else {
                Vec3::ZERO
            });
        }
        self.velocities = velocities;
        self.velocity_source = VelocitySource::FiniteDifference;
        self
    }
}
