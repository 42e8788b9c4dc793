//! Houdini classic BGEO version 5, the format partio writes and
//! SPlisHSPlasH exports (`ParticleData_Fluid_<k>.bgeo`, always gzip).
//!
//! Layout (all big-endian): `"Bgeo"`, `'V'`, then nine i32: version (5),
//! points, primitives, point groups, primitive groups, point attributes,
//! vertex attributes, primitive attributes, detail attributes. Each point
//! attribute: u16 name length, name, u16 component count, i32 type (0 float,
//! 1 int, 5 vector, 4 indexed string), then for types 0/1/5 `count` i32
//! defaults, for type 4 an i32 string count and that many u16-length strings.
//! Point records are interleaved: f32 x, y, z, w, then each attribute's
//! `count` 32-bit values. Primitives, detail attributes and the trailer
//! `00 ff` follow.

use std::io::{Read, Write};

use glam::Vec3;

use super::byte_reader::ByteReader;
use super::error::{FormatError, ReadErrorKind};
use super::{Attribute, AttributeData, Format, RawFrame};

const MAGIC: &[u8; 4] = b"Bgeo";
/// Magic of Houdini's newer binary JSON geometry (`.bgeo` since Houdini 12).
const NEW_BGEO_MAGIC: [u8; 4] = [0x7f, 0x4e, 0x53, 0x4a];
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];
const TRAILER: [u8; 2] = [0x00, 0xff];

const TYPE_FLOAT: i32 = 0;
const TYPE_INT: i32 = 1;
const TYPE_INDEXED_STRING: i32 = 4;
const TYPE_VECTOR: i32 = 5;

/// True if the bytes start like a gzip stream.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&GZIP_MAGIC)
}

/// True if the (decompressed) bytes start like classic or newer BGEO.
pub fn has_bgeo_magic(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC) || bytes.starts_with(&NEW_BGEO_MAGIC)
}

/// Most bytes a gzip particle file may inflate to. A 1M-particle frame
/// with a dozen float attributes is about 50 MB; beyond 4 GiB the file is
/// a gzip bomb or not a particle file, and is refused before it exhausts
/// memory.
pub const GUNZIP_LIMIT: u64 = 4 << 30;

/// Decompresses gzip data, naming the offset where the stream broke.
pub fn gunzip(bytes: &[u8]) -> Result<Vec<u8>, FormatError> {
    gunzip_limited(bytes, GUNZIP_LIMIT)
}

/// [`gunzip`] with a limit on the inflated size.
pub fn gunzip_limited(bytes: &[u8], limit: u64) -> Result<Vec<u8>, FormatError> {
    let mut out = Vec::with_capacity(bytes.len().saturating_mul(4).min(limit as usize));
    let mut input = bytes;
    let mut decoder = flate2::bufread::MultiGzDecoder::new(&mut input).take(limit + 1);
    let result = decoder.read_to_end(&mut out);
    drop(decoder);
    // Where in the compressed file the decoder stopped reading.
    let offset = bytes.len() - input.len();
    result.map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            FormatError::at_byte(
                offset,
                ReadErrorKind::Truncated {
                    what: format!("the gzip stream (after {} bytes inflated)", out.len()),
                    needed: 1,
                },
            )
        } else {
            FormatError::at_byte(
                offset,
                ReadErrorKind::Malformed(format!("corrupt gzip stream: {e}")),
            )
        }
    })?;
    if out.len() as u64 > limit {
        let most = if limit >= 1 << 20 {
            format!("{} MiB", limit >> 20)
        } else {
            format!("{limit} bytes")
        };
        return Err(FormatError::new(ReadErrorKind::Malformed(format!(
            "the gzip stream inflates to more than {most}, the most a particle file may; \
             refused (a gzip bomb, or not a particle file)"
        ))));
    }
    Ok(out)
}

enum Column {
    Float {
        name: String,
        components: usize,
    },
    Int {
        name: String,
        components: usize,
    },
    /// Indexed strings are per-particle indices into a table; kanagawa has
    /// no use for them, so they are skipped.
    Skipped {
        components: usize,
    },
}

impl Column {
    fn components(&self) -> usize {
        match self {
            Column::Float { components, .. }
            | Column::Int { components, .. }
            | Column::Skipped { components } => *components,
        }
    }
}

/// Parses a BGEO file's bytes, gzip-compressed or plain.
pub fn parse(bytes: &[u8]) -> Result<RawFrame, FormatError> {
    if is_gzip(bytes) {
        let plain = gunzip(bytes)?;
        parse_plain(&plain)
    } else {
        parse_plain(bytes)
    }
}

/// Parses classic BGEO (DESIGN.md §2, Input), in phases: the header, the
/// point attributes' headers, the point records (checked against the
/// bytes there before anything is allocated), their decoding, and the end
/// of the file.
fn parse_plain(bytes: &[u8]) -> Result<RawFrame, FormatError> {
    let mut r = ByteReader::new(bytes);
    let header = read_header(&mut r, bytes)?;
    let columns = read_attribute_headers(&mut r, header.point_attributes)?;
    let words_per_point = 4 + columns.iter().map(Column::components).sum::<usize>();
    let record_bytes = 4 * words_per_point;
    let body = point_records(&mut r, header.points, record_bytes)?;
    let (positions, data) = decode_points(body, record_bytes, header.points, &columns);
    check_end(&r, &header, record_bytes)?;
    Ok(RawFrame {
        format: Format::Bgeo,
        positions,
        attributes: attributes(columns, data),
    })
}

/// The counts of the header that the reader uses.
struct Header {
    points: usize,
    primitives: usize,
    point_attributes: usize,
    detail_attributes: usize,
}

/// The magic (classic BGEO, not Houdini's newer format), the version (5)
/// and the nine counts.
fn read_header(r: &mut ByteReader, bytes: &[u8]) -> Result<Header, FormatError> {
    if bytes.starts_with(&NEW_BGEO_MAGIC) {
        return Err(FormatError::at_byte(
            0,
            ReadErrorKind::Unsupported(
                "this is Houdini's newer binary JSON geometry (magic 7f 4e 53 4a); only classic \
                 BGEO version 5 as written by partio and SPlisHSPlasH is read — re-export with \
                 partio or as .vtk/.ply"
                    .into(),
            ),
        ));
    }
    let magic = r.take(4, "the BGEO magic")?;
    if magic != MAGIC {
        return Err(FormatError::at_byte(
            0,
            ReadErrorKind::BadMagic {
                expected: "BGEO",
                found: hex_prefix(bytes),
            },
        ));
    }
    let v = r.take(1, "the version marker")?;
    if v != b"V" {
        return Err(FormatError::malformed_at_byte(
            4,
            "expected the version marker 'V'",
        ));
    }
    let version_at = r.offset();
    let version = r.be_i32("the version")?;
    if version != 5 {
        return Err(FormatError::at_byte(
            version_at,
            ReadErrorKind::Unsupported(format!("BGEO version {version} (only version 5 is read)")),
        ));
    }
    let points = r.be_count("the point count")?;
    let primitives = r.be_count("the primitive count")?;
    let _point_groups = r.be_count("the point group count")?;
    let _primitive_groups = r.be_count("the primitive group count")?;
    let point_attributes = r.be_count("the point attribute count")?;
    let _vertex_attributes = r.be_count("the vertex attribute count")?;
    let _primitive_attributes = r.be_count("the primitive attribute count")?;
    let detail_attributes = r.be_count("the detail attribute count")?;
    Ok(Header {
        points,
        primitives,
        point_attributes,
        detail_attributes,
    })
}

/// The headers of the `count` point attributes: name, components, type
/// and defaults (or, for indexed strings, the string table, read past).
fn read_attribute_headers(r: &mut ByteReader, count: usize) -> Result<Vec<Column>, FormatError> {
    // Each attribute header takes at least 8 bytes: don't trust the count
    // further than the file can hold.
    let mut columns = Vec::with_capacity(count.min(r.remaining().len() / 8));
    for index in 0..count {
        let what = format!("the header of point attribute {index}");
        let name_len = r.be_u16(&what)? as usize;
        let name = r.string(name_len, &what)?;
        let components = r.be_u16(&what)? as usize;
        let type_at = r.offset();
        let ty = r.be_i32(&what)?;
        match ty {
            TYPE_FLOAT | TYPE_INT | TYPE_VECTOR => {
                r.take(
                    4 * components,
                    &format!("the defaults of attribute `{name}`"),
                )?;
                columns.push(if ty == TYPE_INT {
                    Column::Int { name, components }
                } else {
                    Column::Float { name, components }
                });
            }
            TYPE_INDEXED_STRING => {
                let count = r.be_count(&format!("the string count of attribute `{name}`"))?;
                for _ in 0..count {
                    let len = r.be_u16(&format!("a string of attribute `{name}`"))? as usize;
                    r.take(len, &format!("a string of attribute `{name}`"))?;
                }
                columns.push(Column::Skipped { components });
            }
            other => {
                return Err(FormatError::at_byte(
                    type_at,
                    ReadErrorKind::Unsupported(format!(
                        "attribute `{name}` has BGEO type {other} (known: 0 float, 1 int, \
                         4 indexed string, 5 vector)"
                    )),
                ));
            }
        }
    }
    Ok(columns)
}

/// The bytes of the `points` records of `record_bytes` each, which the
/// file must hold.
fn point_records<'a>(
    r: &mut ByteReader<'a>,
    points: usize,
    record_bytes: usize,
) -> Result<&'a [u8], FormatError> {
    let points_at = r.offset();
    let available = r.remaining().len();
    let needed = points.checked_mul(record_bytes).ok_or_else(|| {
        FormatError::malformed_at_byte(points_at, format!("point count {points} is absurd"))
    })?;
    if needed > available {
        let complete = available / record_bytes;
        return Err(FormatError::at_byte(
            points_at + complete * record_bytes,
            ReadErrorKind::CountMismatch {
                what: "points".into(),
                declared: points as u64,
                found: complete as u64,
            },
        ));
    }
    r.take(needed, "the point records")
}

/// The interleaved point records as positions (x, y, z of the first four
/// words) and one column of data per attribute.
fn decode_points(
    body: &[u8],
    record_bytes: usize,
    points: usize,
    columns: &[Column],
) -> (Vec<Vec3>, Vec<AttributeData>) {
    let mut positions = Vec::with_capacity(points);
    let mut data: Vec<AttributeData> = columns
        .iter()
        .map(|c| match c {
            Column::Float { components, .. } => {
                AttributeData::Float(Vec::with_capacity(points * components))
            }
            Column::Int { components, .. } => {
                AttributeData::Int(Vec::with_capacity(points * components))
            }
            Column::Skipped { .. } => AttributeData::Int(Vec::new()),
        })
        .collect();
    let word = |record: &[u8], w: usize| -> [u8; 4] {
        [
            record[4 * w],
            record[4 * w + 1],
            record[4 * w + 2],
            record[4 * w + 3],
        ]
    };
    for record in body.chunks_exact(record_bytes) {
        positions.push(Vec3::new(
            f32::from_be_bytes(word(record, 0)),
            f32::from_be_bytes(word(record, 1)),
            f32::from_be_bytes(word(record, 2)),
        ));
        let mut w = 4;
        for (column, out) in columns.iter().zip(data.iter_mut()) {
            let k = column.components();
            match (column, out) {
                (Column::Float { .. }, AttributeData::Float(v)) => {
                    for c in 0..k {
                        v.push(f32::from_be_bytes(word(record, w + c)));
                    }
                }
                (Column::Int { .. }, AttributeData::Int(v)) => {
                    for c in 0..k {
                        v.push(i32::from_be_bytes(word(record, w + c)) as i64);
                    }
                }
                _ => {}
            }
            w += k;
        }
    }
    (positions, data)
}

/// A file with nothing after the points must end with the trailer; other
/// bytes there mean the point count in the header is wrong.
fn check_end(r: &ByteReader, header: &Header, record_bytes: usize) -> Result<(), FormatError> {
    let rest = r.remaining();
    let n_points = header.points;
    if header.primitives == 0 && header.detail_attributes == 0 && rest != TRAILER {
        let extra = rest.len().saturating_sub(TRAILER.len());
        if rest.len() > TRAILER.len() && extra.is_multiple_of(record_bytes) {
            return Err(FormatError::at_byte(
                r.offset(),
                ReadErrorKind::CountMismatch {
                    what: "points".into(),
                    declared: n_points as u64,
                    found: (n_points + extra / record_bytes) as u64,
                },
            ));
        }
        if !rest.is_empty() {
            return Err(FormatError::malformed_at_byte(
                r.offset(),
                format!(
                    "expected the end marker 00 ff after {n_points} points, found {} other bytes",
                    rest.len()
                ),
            ));
        }
        // A missing trailer alone is tolerated: some writers omit it.
    }
    Ok(())
}

/// The attributes of the decoded columns (indexed strings are dropped).
fn attributes(columns: Vec<Column>, data: Vec<AttributeData>) -> Vec<Attribute> {
    columns
        .into_iter()
        .zip(data)
        .filter_map(|(column, data)| match column {
            Column::Float { name, components } | Column::Int { name, components } => {
                Some(Attribute {
                    name,
                    components,
                    data,
                })
            }
            Column::Skipped { .. } => None,
        })
        .collect()
}

fn hex_prefix(bytes: &[u8]) -> String {
    let hex: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
    if hex.is_empty() {
        "nothing (empty file)".into()
    } else {
        hex.join(" ")
    }
}

/// Writes particles as classic BGEO v5 in partio's layout, gzip-compressed
/// as SPlisHSPlasH writes it. Attributes keep their order; float attributes
/// with three components are written as vectors (type 5), as partio does.
pub fn write(out: impl Write, frame: &RawFrame) -> std::io::Result<()> {
    let mut gz = flate2::write::GzEncoder::new(out, flate2::Compression::fast());
    gz.write_all(&encode_plain(frame))?;
    gz.finish()?;
    Ok(())
}

/// The uncompressed BGEO bytes of a frame.
pub fn encode_plain(frame: &RawFrame) -> Vec<u8> {
    let n = frame.positions.len();
    let words: usize = 4 + frame.attributes.iter().map(|a| a.components).sum::<usize>();
    let mut b = Vec::with_capacity(64 + n * words * 4);
    b.extend_from_slice(MAGIC);
    b.push(b'V');
    let header = [5, n as i32, 0, 0, 0, frame.attributes.len() as i32, 0, 0, 0];
    for v in header {
        b.extend_from_slice(&i32::to_be_bytes(v));
    }
    for a in &frame.attributes {
        b.extend_from_slice(&(a.name.len() as u16).to_be_bytes());
        b.extend_from_slice(a.name.as_bytes());
        b.extend_from_slice(&(a.components as u16).to_be_bytes());
        let ty = match a.data {
            AttributeData::Int(_) => TYPE_INT,
            AttributeData::Float(_) if a.components == 3 => TYPE_VECTOR,
            AttributeData::Float(_) => TYPE_FLOAT,
        };
        b.extend_from_slice(&ty.to_be_bytes());
        for _ in 0..a.components {
            b.extend_from_slice(&0i32.to_be_bytes());
        }
    }
    for (i, p) in frame.positions.iter().enumerate() {
        for v in [p.x, p.y, p.z, 1.0] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        for a in &frame.attributes {
            let k = a.components;
            match &a.data {
                AttributeData::Float(v) => {
                    for x in &v[i * k..(i + 1) * k] {
                        b.extend_from_slice(&x.to_be_bytes());
                    }
                }
                AttributeData::Int(v) => {
                    for x in &v[i * k..(i + 1) * k] {
                        b.extend_from_slice(&(*x as i32).to_be_bytes());
                    }
                }
            }
        }
    }
    b.extend_from_slice(&TRAILER);
    b
}
