//! The visual state of every frame of a sequence, computed once and kept in
//! a file (`kanagawa state`), so any chunk of frames can be rendered on its
//! own — on a render farm, each machine a chunk — with the images of one
//! whole run. The state is sequential (each frame follows from the one
//! before); rendering is not.
//!
//! Layout (little-endian): the magic `KNGWVST\0`, the format version (u32),
//! a checksum of the inputs (u64, [`inputs_checksum`]), the frame count
//! (u32), a table of (offset, length) per frame (u64 each), then per frame
//! a zlib stream of its [`VisualFrame`]: particle count, the states as
//! bytes, the per-particle f32 arrays (air, time in state, foam lifetime,
//! time below surface, μ, body membership, each with its own length), the
//! emitters' carry, the air ledger, the state changes, then the drawn
//! bubbles (count; per bubble its carrier, birth frame and particle id, the
//! offset of its drawn centre and its velocity) and the bubbles that ended (count; birth
//! frame and id, kind, carrier id, drawn centre, air), the pops (count;
//! birth frame and id, particle id, offset, age, air), then the coarse
//! visual particles of an effect radius over 1 (a flag; their radius, a full
//! cluster's count, the next cluster id, the clusters as particles — number,
//! time, ids, positions, velocities — their member counts and each
//! simulation particle's cluster). A coarse frame's history (the clusters
//! of the frames before, for the droplets' trails) is read from those
//! frames of the file. Frames are read
//! on demand: a chunk reads only its own. The file is written to a
//! temporary name and renamed.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use std::sync::Arc;

use super::bubbles::{BubbleEndKind, DrawnBubble, EndedBubble, Pop};
use super::{AirLedger, ParticleState, StateChanges, VisualFrame};
use crate::coarse::{CoarseFrame, HISTORY};
use crate::params::{PARAMS, ParamGroup, Params};
use crate::sequence::ParticleFrame;
use crate::sequence::{AirEmitter, Simulation};

const MAGIC: &[u8; 8] = b"KNGWVST\0";
/// The format version this build writes and reads.
pub const VERSION: u32 = 2;

/// What can go wrong with a state file.
#[derive(Debug, thiserror::Error)]
pub enum StateFileError {
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        // (Not a `source`: the message already says it.)
        error: std::io::Error,
    },
    #[error("{path} is not a kanagawa state file")]
    NotAStateFile { path: PathBuf },
    #[error("{path} is a state file of version {found}; this build reads version {VERSION}")]
    Version { path: PathBuf, found: u32 },
    #[error(
        "{path} was computed from other inputs (a different simulation, state parameters \
         or air emitters): compute it again with `kanagawa state`"
    )]
    OtherInputs { path: PathBuf },
    #[error("{path} holds {held} frames; the simulation has {expected}")]
    FrameCount {
        path: PathBuf,
        held: usize,
        expected: usize,
    },
    #[error("{path}: frame {index}: {what}")]
    Corrupt {
        path: PathBuf,
        index: usize,
        what: String,
    },
    #[error(transparent)]
    Read(#[from] crate::formats::ReadError),
    #[error("{path}: frame {index} holds {held} particles; the simulation's frame has {expected}")]
    Particles {
        path: PathBuf,
        index: usize,
        held: usize,
        expected: usize,
    },
}

/// FNV-1a, 64 bits: a checksum that is the same on every machine and build.
#[derive(Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }

    pub fn finish(self) -> u64 {
        self.0
    }
}

/// A checksum of what the visual state is computed from: every frame file
/// of the simulation (its bytes; for a simulation held in memory, its
/// particles), the simulation's radius, rest density and frame rate, the
/// state parameters and the air emitters. The look and shape parameters
/// are not part of it: a state file serves any look.
pub fn inputs_checksum(
    sim: &Simulation,
    params: &Params,
    emitters: &[AirEmitter],
) -> Result<u64, crate::formats::ReadError> {
    let mut h = Fnv::default();
    let info = sim.info();
    h.bytes(&info.radius.to_le_bytes());
    h.bytes(&info.rest_density.to_le_bytes());
    h.bytes(&info.fps.to_le_bytes());
    h.bytes(info.dimension.name().as_bytes());
    for &n in &info.frame_numbers {
        h.bytes(&n.to_le_bytes());
    }
    for index in 0..sim.len() {
        match sim.path(index).map(std::fs::read) {
            Some(Ok(bytes)) => h.bytes(&bytes),
            _ => {
                let frame = sim.frame(index)?;
                for p in &frame.positions {
                    for c in p.to_array() {
                        h.bytes(&c.to_le_bytes());
                    }
                }
            }
        }
    }
    for spec in PARAMS.iter().filter(|s| s.group == ParamGroup::State) {
        h.bytes(spec.key.as_bytes());
        h.bytes(format!("{:?}", params.get(spec.key)).as_bytes());
    }
    // The state parameters' keys (params::keys).
    for (key, track) in params.keys.of_group(ParamGroup::State).tracks() {
        h.bytes(key.as_bytes());
        h.bytes(format!("{track:?}").as_bytes());
    }
    h.bytes(format!("{emitters:?}").as_bytes());
    Ok(h.finish())
}

fn put_f32s(out: &mut Vec<u8>, values: &[f32]) {
    out.extend_from_slice(&(values.len() as u32).to_le_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn encode(frame: &VisualFrame) -> Vec<u8> {
    let mut out = Vec::with_capacity(frame.len() * 25 + 256);
    out.extend_from_slice(&(frame.len() as u32).to_le_bytes());
    out.extend(frame.state.iter().map(|&s| s as u8));
    for values in [
        &frame.air,
        &frame.time_in_state,
        &frame.foam_lifetime,
        &frame.time_below_surface,
        &frame.mu,
        &frame.body,
        &frame.emitter_carry,
    ] {
        put_f32s(&mut out, values);
    }
    let l = &frame.ledger;
    for v in [
        l.absorbed,
        l.emitted,
        l.released_spray,
        l.released_out_of_water,
        l.released_dissolved,
        l.released_burst,
        l.lost,
        l.total,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let c = &frame.changes;
    for row in &c.edges {
        for v in row {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out.extend_from_slice(&c.bubble_moves.to_le_bytes());
    out.extend_from_slice(&c.emitted_bubbles.to_le_bytes());
    out.extend_from_slice(&(frame.bubbles.len() as u32).to_le_bytes());
    for b in &frame.bubbles {
        out.extend_from_slice(&b.carrier.to_le_bytes());
        out.extend_from_slice(&b.born_frame.to_le_bytes());
        out.extend_from_slice(&b.born_id.to_le_bytes());
        for v in b.offset.to_array().into_iter().chain(b.velocity.to_array()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out.extend_from_slice(&(frame.ended_bubbles.len() as u32).to_le_bytes());
    for e in &frame.ended_bubbles {
        out.extend_from_slice(&e.born_frame.to_le_bytes());
        out.extend_from_slice(&e.born_id.to_le_bytes());
        out.push(e.kind as u8);
        out.extend_from_slice(&e.particle.to_le_bytes());
        for v in e.centre.to_array() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&e.air.to_le_bytes());
    }
    out.extend_from_slice(&(frame.pops.len() as u32).to_le_bytes());
    for p in &frame.pops {
        out.extend_from_slice(&p.born_frame.to_le_bytes());
        out.extend_from_slice(&p.born_id.to_le_bytes());
        out.extend_from_slice(&p.particle.to_le_bytes());
        for v in p.offset.to_array() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&p.age.to_le_bytes());
        out.extend_from_slice(&p.air.to_le_bytes());
    }
    match &frame.coarse {
        None => out.push(0),
        Some(c) => {
            out.push(1);
            out.extend_from_slice(&c.radius.to_le_bytes());
            out.extend_from_slice(&c.full_count.to_le_bytes());
            out.extend_from_slice(&c.next_id().to_le_bytes());
            let q = &c.particles;
            out.extend_from_slice(&q.number.to_le_bytes());
            out.extend_from_slice(&q.time.to_le_bytes());
            out.extend_from_slice(&(q.len() as u32).to_le_bytes());
            for id in &q.ids {
                out.extend_from_slice(&id.to_le_bytes());
            }
            for v in q.positions.iter().chain(&q.velocities) {
                for x in v.to_array() {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            }
            for n in &c.counts {
                out.extend_from_slice(&n.to_le_bytes());
            }
            out.extend_from_slice(&(c.of_fine.len() as u32).to_le_bytes());
            for k in &c.of_fine {
                out.extend_from_slice(&k.to_le_bytes());
            }
        }
    }
    out
}

/// Reads the pieces of an encoded frame, failing (not panicking) at its end.
struct Cursor<'a> {
    bytes: &'a [u8],
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if self.bytes.len() < n {
            return Err("it ends early".into());
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }

    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }

    fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }

    fn i64(&mut self) -> Result<i64, String> {
        Ok(i64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }

    fn vec3(&mut self) -> Result<glam::Vec3, String> {
        Ok(glam::Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }

    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }

    /// A length-prefixed f32 array of 0 or `n` values (`what` names it).
    fn f32s(&mut self, n: usize, what: &str) -> Result<Vec<f32>, String> {
        let len = self.u32()? as usize;
        if len != n && len != 0 {
            return Err(format!("{what} has {len} values for {n} particles"));
        }
        Ok(self
            .take(len * 4)?
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")))
            .collect())
    }
}

fn decode(bytes: &[u8]) -> Result<VisualFrame, String> {
    let mut c = Cursor { bytes };
    let n = c.u32()? as usize;
    let state = c
        .take(n)?
        .iter()
        .map(|&b| {
            ParticleState::ALL
                .get(b as usize)
                .copied()
                .ok_or_else(|| format!("a particle state {b}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let air = c.f32s(n, "air")?;
    let time_in_state = c.f32s(n, "time in state")?;
    let foam_lifetime = c.f32s(n, "foam lifetime")?;
    let time_below_surface = c.f32s(n, "time below surface")?;
    let mu = c.f32s(n, "relative density")?;
    let body = c.f32s(n, "body membership")?;
    // The emitters' carry has one value per emitter, not per particle.
    let carry_len = c.u32()? as usize;
    let emitter_carry = c
        .take(carry_len.checked_mul(4).ok_or("an emitter count")?)?
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")))
        .collect();
    for (name, values) in [
        ("air", &air),
        ("time in state", &time_in_state),
        ("foam lifetime", &foam_lifetime),
        ("time below surface", &time_below_surface),
        ("relative density", &mu),
    ] {
        if values.len() != n {
            return Err(format!("{name} is missing"));
        }
    }
    let ledger = AirLedger {
        absorbed: c.f64()?,
        emitted: c.f64()?,
        released_spray: c.f64()?,
        released_out_of_water: c.f64()?,
        released_dissolved: c.f64()?,
        released_burst: c.f64()?,
        lost: c.f64()?,
        total: c.f64()?,
    };
    let mut changes = StateChanges::default();
    for row in &mut changes.edges {
        for v in row {
            *v = c.u32()?;
        }
    }
    changes.bubble_moves = c.u32()?;
    changes.emitted_bubbles = c.u32()?;
    let count = c.u32()? as usize;
    let mut bubbles = Vec::with_capacity(count.min(n));
    for _ in 0..count {
        let b = DrawnBubble {
            carrier: c.u32()?,
            born_frame: c.u32()?,
            born_id: c.i64()?,
            offset: c.vec3()?,
            velocity: c.vec3()?,
        };
        if b.carrier as usize >= n || state[b.carrier as usize] != ParticleState::Bubble {
            return Err(format!(
                "a drawn bubble on particle {}, not a bubble",
                b.carrier
            ));
        }
        bubbles.push(b);
    }
    let count = c.u32()? as usize;
    let mut ended_bubbles = Vec::with_capacity(count.min(n));
    for _ in 0..count {
        let (born_frame, born_id) = (c.u32()?, c.i64()?);
        let kind = c.take(1)?[0];
        ended_bubbles.push(EndedBubble {
            born_frame,
            born_id,
            kind: BubbleEndKind::ALL
                .get(kind as usize)
                .copied()
                .ok_or_else(|| format!("a bubble end {kind}"))?,
            particle: c.i64()?,
            centre: c.vec3()?,
            air: c.f32()?,
        });
    }
    let count = c.u32()? as usize;
    let mut pops = Vec::with_capacity(count.min(n));
    for _ in 0..count {
        pops.push(Pop {
            born_frame: c.u32()?,
            born_id: c.i64()?,
            particle: c.i64()?,
            offset: c.vec3()?,
            age: c.f32()?,
            air: c.f32()?,
        });
    }
    let coarse = match c.take(1)?[0] {
        0 => None,
        1 => Some(Arc::new(decode_coarse(&mut c, n)?)),
        other => return Err(format!("a coarse flag {other}")),
    };
    if !c.bytes.is_empty() {
        return Err("bytes after its end".into());
    }
    Ok(VisualFrame {
        state,
        air,
        time_in_state,
        foam_lifetime,
        time_below_surface,
        mu,
        body,
        emitter_carry,
        ledger,
        changes,
        bubbles,
        ended_bubbles,
        pops,
        coarse,
    })
}

/// The coarse visual particles of a frame of `n` of them, without their
/// history ([`StateFile::frame`] gives it from the frames before).
fn decode_coarse(c: &mut Cursor<'_>, n: usize) -> Result<CoarseFrame, String> {
    let (radius, full_count) = (c.f32()?, c.f32()?);
    let next_id = c.i64()?;
    let (number, time) = (c.i64()?, c.f32()?);
    if c.u32()? as usize != n {
        return Err(format!("coarse particles other than its {n} states"));
    }
    let ids = (0..n).map(|_| c.i64()).collect::<Result<Vec<_>, _>>()?;
    let mut unique = std::collections::HashSet::with_capacity(n);
    if !ids.iter().all(|id| unique.insert(*id)) {
        return Err("a coarse particle id twice".into());
    }
    let positions = (0..n).map(|_| c.vec3()).collect::<Result<Vec<_>, _>>()?;
    let velocities = (0..n).map(|_| c.vec3()).collect::<Result<Vec<_>, _>>()?;
    let counts = (0..n).map(|_| c.u32()).collect::<Result<Vec<_>, _>>()?;
    let fine = c.u32()? as usize;
    let of_fine = (0..fine).map(|_| c.u32()).collect::<Result<Vec<_>, _>>()?;
    if of_fine.iter().any(|&k| k as usize >= n) {
        return Err("a particle of a cluster that is not there".into());
    }
    Ok(CoarseFrame::from_stored(
        Arc::new(ParticleFrame::from_parts(
            number, time, ids, positions, velocities,
        )),
        counts,
        of_fine,
        Vec::new(),
        (radius, full_count),
        next_id,
    ))
}

/// Writes the visual state of every frame (`frames`, in order) with the
/// inputs' `checksum` to `path`, through a temporary file renamed at the end.
pub fn write_state_file(
    path: &Path,
    checksum: u64,
    frames: &[std::sync::Arc<VisualFrame>],
) -> Result<u64, StateFileError> {
    let mut writer = StateFileWriter::create(path, checksum, frames.len())?;
    for frame in frames {
        writer.push(frame)?;
    }
    writer.finish()
}

/// A state file written one frame at a time, so the frames need not all be
/// in memory: each is compressed and appended to a temporary file as it
/// comes, the frame table is filled in at the end, and the file renamed
/// into place by [`finish`](Self::finish). Dropped unfinished, it removes
/// the temporary file.
pub struct StateFileWriter {
    path: PathBuf,
    temporary: PathBuf,
    file: Option<std::io::BufWriter<File>>,
    frames: usize,
    table: Vec<(u64, u64)>,
    offset: u64,
}

impl StateFileWriter {
    /// Starts a state file of `frames` frames.
    pub fn create(path: &Path, checksum: u64, frames: usize) -> Result<Self, StateFileError> {
        let io = |error| StateFileError::Io {
            path: path.to_path_buf(),
            error,
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        let temporary = path.with_file_name(format!(".{name}.partial"));
        let mut file = std::io::BufWriter::new(File::create(&temporary).map_err(io)?);
        let header = 8 + 4 + 8 + 4 + 16 * frames as u64;
        let mut head = Vec::with_capacity(header as usize);
        head.extend_from_slice(MAGIC);
        head.extend_from_slice(&VERSION.to_le_bytes());
        head.extend_from_slice(&checksum.to_le_bytes());
        head.extend_from_slice(&(frames as u32).to_le_bytes());
        // The table, filled in by `finish`.
        head.resize(header as usize, 0);
        let mut writer = Self {
            path: path.to_path_buf(),
            temporary,
            file: None,
            frames,
            table: Vec::with_capacity(frames),
            offset: header,
        };
        file.write_all(&head).map_err(io)?;
        writer.file = Some(file);
        Ok(writer)
    }

    fn io(&self, error: std::io::Error) -> StateFileError {
        StateFileError::Io {
            path: self.path.clone(),
            error,
        }
    }

    /// Appends the next frame.
    pub fn push(&mut self, frame: &VisualFrame) -> Result<(), StateFileError> {
        if self.table.len() >= self.frames {
            return Err(StateFileError::FrameCount {
                path: self.path.clone(),
                held: self.table.len() + 1,
                expected: self.frames,
            });
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        let blob = z
            .write_all(&encode(frame))
            .and_then(|()| z.finish())
            .map_err(|e| self.io(e))?;
        let file = self.file.as_mut().expect("open until finished");
        if let Err(e) = file.write_all(&blob) {
            return Err(self.io(e));
        }
        self.table.push((self.offset, blob.len() as u64));
        self.offset += blob.len() as u64;
        Ok(())
    }

    /// Writes the frame table and renames the file into place; returns its
    /// size in bytes.
    pub fn finish(mut self) -> Result<u64, StateFileError> {
        if self.table.len() != self.frames {
            return Err(StateFileError::FrameCount {
                path: self.path.clone(),
                held: self.table.len(),
                expected: self.frames,
            });
        }
        let mut table = Vec::with_capacity(16 * self.frames);
        for (offset, length) in &self.table {
            table.extend_from_slice(&offset.to_le_bytes());
            table.extend_from_slice(&length.to_le_bytes());
        }
        let file = self.file.take().expect("open until finished");
        let written = file
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|mut f| {
                f.seek(SeekFrom::Start(8 + 4 + 8 + 4))?;
                f.write_all(&table)?;
                f.sync_all()
            });
        if let Err(e) = written {
            return Err(self.io(e));
        }
        if let Err(e) = std::fs::rename(&self.temporary, &self.path) {
            return Err(self.io(e));
        }
        Ok(self.offset)
    }
}

impl Drop for StateFileWriter {
    fn drop(&mut self) {
        // Unfinished (an error or a cancel): no partial file stays behind.
        if let Some(file) = self.file.take() {
            drop(file);
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// An open state file: its checksum and frame table; frames are read on
/// demand.
pub struct StateFile {
    path: PathBuf,
    pub checksum: u64,
    table: Vec<(u64, u64)>,
    file_len: u64,
    /// The coarse particles of the frames decoded lately (`None`: a frame
    /// of the simulation's own), by index: a chunk's frames share most of
    /// their trail history, so each is decoded once, not once per frame
    /// after it.
    recent_coarse: std::sync::Mutex<BTreeMap<usize, Option<Arc<ParticleFrame>>>>,
}

impl StateFile {
    /// Opens a state file and checks its magic, version and table.
    pub fn open(path: &Path) -> Result<Self, StateFileError> {
        let io = |error| StateFileError::Io {
            path: path.to_path_buf(),
            error,
        };
        let mut file = File::open(path).map_err(io)?;
        let file_len = file.metadata().map_err(io)?.len();
        let mut head = [0u8; 24];
        if file.read_exact(&mut head).is_err() || &head[..8] != MAGIC {
            return Err(StateFileError::NotAStateFile {
                path: path.to_path_buf(),
            });
        }
        let found = u32::from_le_bytes(head[8..12].try_into().expect("4 bytes"));
        if found != VERSION {
            return Err(StateFileError::Version {
                path: path.to_path_buf(),
                found,
            });
        }
        let checksum = u64::from_le_bytes(head[12..20].try_into().expect("8 bytes"));
        let count = u32::from_le_bytes(head[20..24].try_into().expect("4 bytes")) as u64;
        // The table must fit in the file before it is allocated.
        if 24 + 16 * count > file_len {
            return Err(StateFileError::NotAStateFile {
                path: path.to_path_buf(),
            });
        }
        let mut raw = vec![0u8; 16 * count as usize];
        file.read_exact(&mut raw).map_err(io)?;
        let table: Vec<(u64, u64)> = raw
            .chunks_exact(16)
            .map(|e| {
                (
                    u64::from_le_bytes(e[..8].try_into().expect("8 bytes")),
                    u64::from_le_bytes(e[8..].try_into().expect("8 bytes")),
                )
            })
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            checksum,
            table,
            file_len,
            recent_coarse: Default::default(),
        })
    }

    /// The coarse particles of frame `index` (`None` for a frame of the
    /// simulation's own particles), from the recent ones or decoded.
    fn coarse_particles(&self, index: usize) -> Result<Option<Arc<ParticleFrame>>, StateFileError> {
        let hit = self
            .recent_coarse
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&index)
            .cloned();
        if let Some(hit) = hit {
            return Ok(hit);
        }
        let particles = self
            .decoded(index, None)?
            .coarse
            .map(|c| c.particles.clone());
        self.remember_coarse(index, particles.clone());
        Ok(particles)
    }

    /// Keeps frame `index`'s coarse particles among the recent ones (the
    /// frames farthest from it go first).
    fn remember_coarse(&self, index: usize, particles: Option<Arc<ParticleFrame>>) {
        let mut cache = self.recent_coarse.lock().unwrap_or_else(|e| e.into_inner());
        cache.insert(index, particles);
        while cache.len() > 2 * HISTORY + 2 {
            let far = *cache
                .keys()
                .max_by_key(|&&k| k.abs_diff(index))
                .expect("entries");
            cache.remove(&far);
        }
    }

    /// Opens a state file made from these inputs (checksum, frame count).
    pub fn open_for(
        path: &Path,
        sim: &Simulation,
        params: &Params,
        emitters: &[AirEmitter],
    ) -> Result<Self, StateFileError> {
        let file = Self::open(path)?;
        if file.checksum != inputs_checksum(sim, params, emitters)? {
            return Err(StateFileError::OtherInputs {
                path: path.to_path_buf(),
            });
        }
        if file.len() != sim.len() {
            return Err(StateFileError::FrameCount {
                path: path.to_path_buf(),
                held: file.len(),
                expected: sim.len(),
            });
        }
        Ok(file)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames held.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The visual state of frame `index`, with `particles` particles (of
    /// the simulation: coarse visual particles are clusters of them, and
    /// their history comes from the frames before).
    pub fn frame(&self, index: usize, particles: usize) -> Result<VisualFrame, StateFileError> {
        let mut frame = self.decoded(index, Some(particles))?;
        let fine = frame
            .coarse
            .as_ref()
            .map_or(frame.len(), |c| c.of_fine.len());
        if fine != particles {
            return Err(StateFileError::Particles {
                path: self.path.clone(),
                index,
                held: fine,
                expected: particles,
            });
        }
        self.remember_coarse(index, frame.coarse.as_ref().map(|c| c.particles.clone()));
        if let Some(c) = frame.coarse.take() {
            let mut history = Vec::with_capacity(HISTORY.min(index));
            for back in 1..=HISTORY.min(index) {
                match self.coarse_particles(index - back)? {
                    Some(before) => history.push(before),
                    // The simulation's own particles before (an effect
                    // radius keyed up from 1): the history starts here, as
                    // it does in one whole run.
                    None => break,
                }
            }
            frame.coarse = Some(Arc::new(CoarseFrame::from_stored(
                c.particles.clone(),
                c.counts.clone(),
                c.of_fine.clone(),
                history,
                (c.radius, c.full_count),
                c.next_id(),
            )));
        }
        Ok(frame)
    }

    /// Frame `index` as stored (coarse particles without their history);
    /// `particles` bounds what it may inflate to.
    fn decoded(
        &self,
        index: usize,
        particles: Option<usize>,
    ) -> Result<VisualFrame, StateFileError> {
        let corrupt = |what: String| StateFileError::Corrupt {
            path: self.path.clone(),
            index,
            what,
        };
        let &(offset, len) = self
            .table
            .get(index)
            .ok_or_else(|| corrupt(format!("the file holds {} frames", self.len())))?;
        if offset
            .checked_add(len)
            .is_none_or(|end| end > self.file_len)
        {
            return Err(corrupt("its data lies beyond the end of the file".into()));
        }
        let io = |error| StateFileError::Io {
            path: self.path.clone(),
            error,
        };
        let mut file = File::open(&self.path).map_err(io)?;
        file.seek(SeekFrom::Start(offset)).map_err(io)?;
        let mut packed = vec![0u8; len as usize];
        file.read_exact(&mut packed).map_err(io)?;
        // A frame decodes to at most 96 bytes a particle and a little more
        // (without the count, to what zlib's deflate can reach).
        let limit = particles.map_or(1032 * len, |n| 96 * n as u64) + 4096;
        let mut bytes = Vec::new();
        flate2::read::ZlibDecoder::new(&packed[..])
            .take(limit + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| corrupt(e.to_string()))?;
        if bytes.len() as u64 > limit {
            return Err(corrupt("it is larger than its particles allow".into()));
        }
        decode(&bytes).map_err(corrupt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, seed: u32) -> VisualFrame {
        let mut f = VisualFrame::settled(
            (0..n).map(|i| ParticleState::ALL[i % 4]).collect(),
            (0..n).map(|i| (i as f32 + seed as f32) * 0.01).collect(),
        );
        f.body = (0..n).map(|i| (i % 3) as f32 / 2.0).collect();
        f.emitter_carry = vec![0.25, 0.5];
        f.ledger.absorbed = 1.5 + seed as f64;
        f.changes.edges[0][1] = 7;
        f.changes.bubble_moves = 3;
        f.bubbles = vec![DrawnBubble {
            carrier: 2,
            born_frame: seed,
            born_id: -4,
            offset: glam::Vec3::new(0.5, -1.0, 0.25),
            velocity: glam::Vec3::new(0.0, 0.2, -0.1),
        }];
        f.ended_bubbles = vec![EndedBubble {
            born_frame: 1,
            born_id: 7,
            kind: BubbleEndKind::Merged,
            particle: 11,
            centre: glam::Vec3::new(1.0, 2.0, 3.0),
            air: 0.75,
        }];
        f.pops = vec![Pop {
            born_frame: 2,
            born_id: 5,
            particle: 12,
            offset: glam::Vec3::new(0.0, -0.01, 0.0),
            age: 0.08,
            air: 0.8,
        }];
        f
    }

    #[test]
    fn frames_round_trip_and_damage_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("wave.state");
        let frames: Vec<_> = (0..3).map(|k| std::sync::Arc::new(sample(50, k))).collect();
        write_state_file(&path, 42, &frames).unwrap();
        let file = StateFile::open(&path).unwrap();
        assert_eq!((file.checksum, file.len()), (42, 3));
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(&file.frame(k, 50).unwrap(), f.as_ref());
        }
        assert!(matches!(
            file.frame(1, 49),
            Err(StateFileError::Particles { index: 1, .. })
        ));
        // Truncated: the last frame's data is beyond the end.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
        let file = StateFile::open(&path).unwrap();
        let e = file.frame(2, 50).unwrap_err().to_string();
        assert!(e.contains("wave.state") && e.contains("frame 2"), "{e}");
        // Not a state file, or a count beyond the file.
        std::fs::write(&path, b"hello").unwrap();
        assert!(matches!(
            StateFile::open(&path),
            Err(StateFileError::NotAStateFile { .. })
        ));
        let mut huge = bytes[..24].to_vec();
        huge[20..24].copy_from_slice(&u32::MAX.to_le_bytes());
        std::fs::write(&path, &huge).unwrap();
        assert!(matches!(
            StateFile::open(&path),
            Err(StateFileError::NotAStateFile { .. })
        ));
        let mut other = bytes.clone();
        other[8] = 9;
        std::fs::write(&path, &other).unwrap();
        assert!(matches!(
            StateFile::open(&path),
            Err(StateFileError::Version { found: 9, .. })
        ));
    }
}
