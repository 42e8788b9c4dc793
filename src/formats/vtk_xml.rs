//! VTK XML particle files (`.vtu` UnstructuredGrid, `.vtp` PolyData) with
//! `ascii`, inline `binary` (base64, optionally zlib-compressed) and
//! `appended` (raw or base64) data arrays.
//!
//! The XML used by VTK is simple (tags, attributes, text, and a raw binary
//! tail after `<AppendedData encoding="raw">_`), and a general XML parser
//! chokes on that raw tail, so this module scans the tags itself.

use std::collections::HashMap;
use std::io::Read;

use base64::Engine;
use glam::Vec3;

use super::byte_reader::{Endian, ScalarColumn, ScalarType};
use super::error::{FormatError, ReadErrorKind};
use super::{Attribute, Format, RawFrame};

/// True if the bytes look like a VTK XML file.
pub fn has_magic(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(512)];
    let head = String::from_utf8_lossy(head);
    let trimmed = head.trim_start();
    (trimmed.starts_with("<?xml") || trimmed.starts_with("<VTKFile")) && head.contains("<VTKFile")
}

#[derive(Debug)]
struct Tag<'a> {
    offset: usize,
    name: &'a str,
    attributes: HashMap<&'a str, &'a str>,
    closing: bool,
    self_closing: bool,
}

impl Tag<'_> {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attributes.get(key).copied()
    }
}

struct Scanner<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Scanner<'a> {
    /// The text up to the next tag, and that tag; `None` at the end.
    fn next(&mut self) -> Result<Option<(&'a [u8], Tag<'a>)>, FormatError> {
        loop {
            let Some(rel) = self.data[self.pos..].iter().position(|&b| b == b'<') else {
                return Ok(None);
            };
            let text = &self.data[self.pos..self.pos + rel];
            let start = self.pos + rel;
            let rest = &self.data[start..];
            if rest.starts_with(b"<?") || rest.starts_with(b"<!--") || rest.starts_with(b"<!") {
                let end_marker: &[u8] = if rest.starts_with(b"<!--") {
                    b"-->"
                } else {
                    b">"
                };
                let end = find(rest, end_marker).ok_or_else(|| {
                    FormatError::malformed_at_byte(start, "unterminated XML declaration or comment")
                })?;
                self.pos = start + end + end_marker.len();
                continue;
            }
            let end = rest
                .iter()
                .position(|&b| b == b'>')
                .ok_or_else(|| FormatError::malformed_at_byte(start, "unterminated XML tag"))?;
            let inner = std::str::from_utf8(&rest[1..end])
                .map_err(|_| FormatError::malformed_at_byte(start, "XML tag is not UTF-8"))?;
            self.pos = start + end + 1;
            let closing = inner.starts_with('/');
            let self_closing = inner.ends_with('/');
            let inner = inner.trim_start_matches('/').trim_end_matches('/').trim();
            let name_end = inner
                .find(|c: char| c.is_whitespace())
                .unwrap_or(inner.len());
            let name = &inner[..name_end];
            let attributes = parse_attributes(&inner[name_end..]).ok_or_else(|| {
                FormatError::malformed_at_byte(start, format!("bad attributes in <{name}>"))
            })?;
            return Ok(Some((
                text,
                Tag {
                    offset: start,
                    name,
                    attributes,
                    closing,
                    self_closing,
                },
            )));
        }
    }
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

fn parse_attributes(mut s: &str) -> Option<HashMap<&str, &str>> {
    let mut map = HashMap::new();
    loop {
        s = s.trim_start();
        if s.is_empty() {
            return Some(map);
        }
        let eq = s.find('=')?;
        let key = s[..eq].trim();
        let after = s[eq + 1..].trim_start();
        let quote = after.chars().next()?;
        if quote != '"' && quote != '\'' {
            return None;
        }
        let close = after[1..].find(quote)?;
        map.insert(key, &after[1..1 + close]);
        s = &after[close + 2..];
    }
}

fn scalar_type(name: &str) -> Option<ScalarType> {
    Some(match name {
        "Int8" | "Char" => ScalarType::I8,
        "UInt8" | "UChar" => ScalarType::U8,
        "Int16" => ScalarType::I16,
        "UInt16" => ScalarType::U16,
        "Int32" => ScalarType::I32,
        "UInt32" => ScalarType::U32,
        "Int64" => ScalarType::I64,
        "UInt64" => ScalarType::U64,
        "Float32" => ScalarType::F32,
        "Float64" => ScalarType::F64,
        _ => return None,
    })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Parent {
    Other,
    Points,
    PointData,
}

struct ArraySpec {
    offset: usize,
    name: String,
    ty: ScalarType,
    components: usize,
    parent: Parent,
    payload: Payload,
    /// Points before this piece, to place its values.
    piece: usize,
}

enum Payload {
    Ascii(String),
    Binary(String),
    Appended(usize),
}

struct FileSettings {
    endian: Endian,
    header: ScalarType,
    compressed: bool,
}

/// Decodes base64 that may be several padded encodings back to back (VTK
/// encodes a data array's header and its data separately).
fn decode_base64(text: &[u8], at: usize) -> Result<Vec<u8>, FormatError> {
    let clean: Vec<u8> = text
        .iter()
        .copied()
        .filter(|b| !b.is_ascii_whitespace())
        .collect();
    let engine = base64::engine::general_purpose::STANDARD;
    let mut out = Vec::with_capacity(clean.len() / 4 * 3);
    let mut start = 0;
    let mut i = 0;
    while i < clean.len() {
        // A quartet ending in '=' closes one encoding.
        if clean[i] == b'=' {
            let mut end = i + 1;
            while end < clean.len() && clean[end] == b'=' {
                end += 1;
            }
            let chunk = &clean[start..end];
            engine
                .decode_vec(chunk, &mut out)
                .map_err(|e| FormatError::malformed_at_byte(at, format!("bad base64 data: {e}")))?;
            start = end;
            i = end;
        } else {
            i += 1;
        }
    }
    if start < clean.len() {
        engine
            .decode_vec(&clean[start..], &mut out)
            .map_err(|e| FormatError::malformed_at_byte(at, format!("bad base64 data: {e}")))?;
    }
    Ok(out)
}

/// Turns an encoded binary block (header + data) into the array's bytes.
fn decode_block(
    bytes: &[u8],
    settings: &FileSettings,
    at: usize,
    what: &str,
) -> Result<Vec<u8>, FormatError> {
    let hs = settings.header.size();
    let header_value = |index: usize| -> Result<usize, FormatError> {
        let b = bytes.get(index * hs..(index + 1) * hs).ok_or_else(|| {
            FormatError::at_byte(
                at,
                ReadErrorKind::Truncated {
                    what: format!("the block header of {what}"),
                    needed: hs as u64,
                },
            )
        })?;
        Ok(settings.header.decode(b, settings.endian).as_f64() as usize)
    };
    if !settings.compressed {
        let n = header_value(0)?;
        let data = &bytes[hs..];
        if data.len() < n {
            return Err(FormatError::at_byte(
                at,
                ReadErrorKind::Truncated {
                    what: what.into(),
                    needed: (n - data.len()) as u64,
                },
            ));
        }
        return Ok(data[..n].to_vec());
    }
    let blocks = header_value(0)?;
    let block_size = header_value(1)?;
    let last_size = header_value(2)?;
    let mut offset = blocks.saturating_add(3).saturating_mul(hs);
    // The header is the file's word: reserve no more than zlib can inflate
    // the bytes that are there to (at most 1032 to 1).
    let mut out = Vec::with_capacity(
        blocks
            .saturating_mul(block_size)
            .min(bytes.len().saturating_mul(8)),
    );
    for b in 0..blocks {
        let csize = header_value(3 + b)?;
        let chunk = bytes
            .get(offset..offset.saturating_add(csize))
            .ok_or_else(|| {
                FormatError::at_byte(
                    at,
                    ReadErrorKind::Truncated {
                        what: format!("compressed block {b} of {what}"),
                        needed: csize as u64,
                    },
                )
            })?;
        let expected = if b + 1 == blocks && last_size != 0 {
            last_size
        } else {
            block_size
        };
        // No more than the block's size: a block that inflates beyond it
        // is refused without holding all of it.
        let mut decoder =
            flate2::read::ZlibDecoder::new(chunk).take((expected as u64).saturating_add(1));
        let before = out.len();
        decoder.read_to_end(&mut out).map_err(|e| {
            FormatError::malformed_at_byte(at, format!("{what}: corrupt zlib block {b}: {e}"))
        })?;
        if out.len() - before != expected {
            return Err(FormatError::malformed_at_byte(
                at,
                format!("{what}: zlib block {b} has the wrong size"),
            ));
        }
        offset += csize;
    }
    Ok(out)
}

/// Parses a `.vtu` / `.vtp` file's bytes (DESIGN.md §2, Input), in phases:
/// the XML is cut from its appended data, its tags are read into a
/// [`Layout`] (settings, pieces, array specs), every array is decoded, and
/// the decoded arrays are placed piece by piece into the frame.
pub fn parse(bytes: &[u8]) -> Result<RawFrame, FormatError> {
    let (xml, appended) = split_appended(bytes)?;
    let layout = read_layout(xml)?;
    let pieces = Pieces::new(layout.pieces)?;
    let appended = Appended::new(bytes, appended, layout.appended_base64, &layout.arrays);
    let decoded = decode_arrays(layout.arrays, &pieces, &layout.settings, &appended)?;
    place_arrays(decoded, &pieces)
}

/// Phase 1: cuts off the appended data, raw bytes rather than XML. Returns
/// the XML part (up to the end of the `<AppendedData>` tag) and, when there
/// is one, where its data starts (after the `_`).
fn split_appended(bytes: &[u8]) -> Result<(&[u8], Option<usize>), FormatError> {
    let Some(start) = find(bytes, b"<AppendedData") else {
        return Ok((bytes, None));
    };
    let open_end = bytes[start..]
        .iter()
        .position(|&b| b == b'>')
        .map(|i| start + i + 1)
        .ok_or_else(|| FormatError::malformed_at_byte(start, "unterminated <AppendedData> tag"))?;
    let underscore = bytes[open_end..]
        .iter()
        .position(|&b| b == b'_')
        .map(|i| open_end + i + 1)
        .ok_or_else(|| {
            FormatError::malformed_at_byte(open_end, "<AppendedData> must start with `_`")
        })?;
    Ok((&bytes[..open_end], Some(underscore)))
}

/// What the XML part of a file says: how its binary data is encoded, the
/// point count of every piece, and its data arrays in file order.
struct Layout {
    settings: FileSettings,
    appended_base64: bool,
    pieces: Vec<usize>,
    arrays: Vec<ArraySpec>,
}

/// Phase 2: reads the tags into a [`Layout`]; the file must have a
/// `<VTKFile>` element and at least one `<Piece>`.
fn read_layout(xml: &[u8]) -> Result<Layout, FormatError> {
    let mut scanner = Scanner { data: xml, pos: 0 };
    let mut layout = Layout {
        settings: FileSettings {
            endian: Endian::Little,
            header: ScalarType::U32,
            compressed: false,
        },
        appended_base64: false,
        pieces: Vec::new(),
        arrays: Vec::new(),
    };
    let mut seen_vtkfile = false;
    let mut parent = Parent::Other;
    let mut open_array: Option<ArraySpec> = None;

    while let Some((text, tag)) = scanner.next()? {
        if let Some(spec) = open_array.take() {
            layout.arrays.push(close_array(spec, text, &tag)?);
            continue;
        }
        match (tag.name, tag.closing) {
            ("VTKFile", false) => {
                seen_vtkfile = true;
                read_vtkfile_tag(&tag, &mut layout.settings)?;
            }
            ("Piece", false) => layout.pieces.push(piece_points(&tag)?),
            ("Points", false) if !tag.self_closing => parent = Parent::Points,
            ("PointData", false) if !tag.self_closing => parent = Parent::PointData,
            ("Points", true) | ("PointData", true) => parent = Parent::Other,
            (
                "Cells" | "Verts" | "Lines" | "Polys" | "Strips" | "CellData" | "FieldData",
                false,
            ) if !tag.self_closing => {
                parent = Parent::Other;
            }
            ("DataArray", false) => {
                let spec = array_spec(&tag, parent, layout.pieces.len().saturating_sub(1))?;
                if tag.self_closing {
                    layout.arrays.push(spec);
                } else {
                    open_array = Some(spec);
                }
            }
            ("AppendedData", false) => {
                layout.appended_base64 = tag.attr("encoding") == Some("base64");
            }
            _ => {}
        }
    }
    if !seen_vtkfile {
        return Err(FormatError::at_byte(
            0,
            ReadErrorKind::BadMagic {
                expected: "VTK XML",
                found: "no <VTKFile> element".into(),
            },
        ));
    }
    if layout.pieces.is_empty() {
        return Err(FormatError::malformed_at_byte(0, "no <Piece> element"));
    }
    Ok(layout)
}

/// The `<VTKFile>` tag: the dataset type (particles need UnstructuredGrid
/// or PolyData), the byte order, the block header type and the compressor.
fn read_vtkfile_tag(tag: &Tag, settings: &mut FileSettings) -> Result<(), FormatError> {
    let kind = tag.attr("type").unwrap_or("");
    if kind != "UnstructuredGrid" && kind != "PolyData" {
        return Err(FormatError::at_byte(
            tag.offset,
            ReadErrorKind::Unsupported(format!(
                "VTK XML type `{kind}` (particles need UnstructuredGrid or PolyData)"
            )),
        ));
    }
    settings.endian = match tag.attr("byte_order") {
        Some("BigEndian") => Endian::Big,
        _ => Endian::Little,
    };
    settings.header = match tag.attr("header_type") {
        Some("UInt64") => ScalarType::U64,
        _ => ScalarType::U32,
    };
    match tag.attr("compressor") {
        None | Some("") => {}
        Some("vtkZLibDataCompressor") => settings.compressed = true,
        Some(other) => {
            return Err(FormatError::at_byte(
                tag.offset,
                ReadErrorKind::Unsupported(format!(
                    "compressor `{other}` (only vtkZLibDataCompressor is read)"
                )),
            ));
        }
    }
    Ok(())
}

/// A `<Piece>` tag's `NumberOfPoints` (0 when absent).
fn piece_points(tag: &Tag) -> Result<usize, FormatError> {
    let n = tag.attr("NumberOfPoints").unwrap_or("0");
    n.trim().parse::<usize>().map_err(|_| {
        FormatError::malformed_at_byte(tag.offset, format!("NumberOfPoints `{n}` is not a count"))
    })
}

/// A `<DataArray>` tag as the spec of an array of the current piece
/// (`piece`) under `parent`; its text, if any, is read by [`close_array`].
fn array_spec(tag: &Tag, parent: Parent, piece: usize) -> Result<ArraySpec, FormatError> {
    let name = tag.attr("Name").unwrap_or("").to_string();
    let type_name = tag.attr("type").unwrap_or("");
    let ty = scalar_type(type_name).ok_or_else(|| {
        FormatError::at_byte(
            tag.offset,
            ReadErrorKind::Unsupported(format!("DataArray `{name}` has type `{type_name}`")),
        )
    })?;
    let components = match tag.attr("NumberOfComponents") {
        Some(c) => c.trim().parse::<usize>().map_err(|_| {
            FormatError::malformed_at_byte(
                tag.offset,
                format!("DataArray `{name}`: bad NumberOfComponents `{c}`"),
            )
        })?,
        None => 1,
    };
    let payload = match tag.attr("format").unwrap_or("ascii") {
        "ascii" => Payload::Ascii(String::new()),
        "binary" => Payload::Binary(String::new()),
        "appended" => {
            let off = tag
                .attr("offset")
                .unwrap_or("0")
                .trim()
                .parse::<usize>()
                .map_err(|_| {
                    FormatError::malformed_at_byte(
                        tag.offset,
                        format!("DataArray `{name}`: bad offset"),
                    )
                })?;
            Payload::Appended(off)
        }
        other => {
            return Err(FormatError::at_byte(
                tag.offset,
                ReadErrorKind::Unsupported(format!("DataArray format `{other}`")),
            ));
        }
    };
    Ok(ArraySpec {
        offset: tag.offset,
        name,
        ty,
        components: components.max(1),
        parent,
        payload,
        piece,
    })
}

/// An open `<DataArray>` closed by `tag`, which must be `</DataArray>`: the
/// text before it is the array's inline data.
fn close_array(mut spec: ArraySpec, text: &[u8], tag: &Tag) -> Result<ArraySpec, FormatError> {
    if tag.closing && tag.name == "DataArray" {
        let text = String::from_utf8_lossy(text).into_owned();
        match &mut spec.payload {
            Payload::Ascii(s) | Payload::Binary(s) => *s = text,
            Payload::Appended(_) => {}
        }
        return Ok(spec);
    }
    Err(FormatError::malformed_at_byte(
        tag.offset,
        "expected </DataArray>",
    ))
}

/// The pieces' point counts, where each piece's points start in the frame,
/// and the frame's point count.
struct Pieces {
    counts: Vec<usize>,
    starts: Vec<usize>,
    total: usize,
}

impl Pieces {
    /// Phase 3: lays the pieces end to end (their counts must add up).
    fn new(counts: Vec<usize>) -> Result<Self, FormatError> {
        let total = counts
            .iter()
            .try_fold(0usize, |sum, &n| sum.checked_add(n))
            .ok_or_else(|| {
                FormatError::malformed_at_byte(0, "the pieces' NumberOfPoints are absurd")
            })?;
        let starts: Vec<usize> = counts
            .iter()
            .scan(0, |s, &n| {
                let start = *s;
                *s += n;
                Some(start)
            })
            .collect();
        Ok(Self {
            counts,
            starts,
            total,
        })
    }
}

/// The file's appended data: each array's offset runs to the next offset
/// (or the end).
struct Appended<'a> {
    /// Whether the file has an `<AppendedData>` element.
    present: bool,
    bytes: &'a [u8],
    /// The arrays' offsets into `bytes`, sorted, each once.
    offsets: Vec<usize>,
    base64: bool,
}

impl<'a> Appended<'a> {
    fn new(bytes: &'a [u8], appended: Option<usize>, base64: bool, arrays: &[ArraySpec]) -> Self {
        let data: &[u8] = match appended {
            Some(start) => {
                let end =
                    find(&bytes[start..], b"</AppendedData>").map_or(bytes.len(), |i| start + i);
                &bytes[start..end]
            }
            None => &[],
        };
        let mut offsets: Vec<usize> = arrays
            .iter()
            .filter_map(|a| {
                if let Payload::Appended(o) = a.payload {
                    Some(o)
                } else {
                    None
                }
            })
            .collect();
        offsets.sort_unstable();
        offsets.dedup();
        Self {
            present: appended.is_some(),
            bytes: data,
            offsets,
            base64,
        }
    }

    /// The encoded block (header + data) of the array at `off`, base64
    /// decoded where the appended data is.
    fn block(&self, off: usize, at: usize, what: &str) -> Result<Vec<u8>, FormatError> {
        if !self.present {
            return Err(FormatError::malformed_at_byte(
                at,
                format!("{what} is appended but the file has no <AppendedData>"),
            ));
        }
        // (Sorted: the first offset past this one, found by halving.)
        let next = self
            .offsets
            .get(self.offsets.partition_point(|&o| o <= off))
            .copied()
            .unwrap_or(self.bytes.len());
        let slice = self
            .bytes
            .get(off..next.min(self.bytes.len()))
            .ok_or_else(|| {
                FormatError::at_byte(
                    at,
                    ReadErrorKind::Truncated {
                        what: what.to_string(),
                        needed: 1,
                    },
                )
            })?;
        if self.base64 {
            decode_base64(slice, at)
        } else {
            Ok(slice.to_vec())
        }
    }
}

impl ArraySpec {
    /// The array as messages name it.
    fn what(&self) -> String {
        if self.parent == Parent::Points {
            "the Points array".to_string()
        } else {
            format!("DataArray `{}`", self.name)
        }
    }
}

/// Phase 4: decodes every array of the points and the point data. The
/// counts in the tags are the file's word, and only decoded data proves
/// them before the frame is allocated. Every piece needs a Points array of
/// 3 components.
fn decode_arrays(
    arrays: Vec<ArraySpec>,
    pieces: &Pieces,
    settings: &FileSettings,
    appended: &Appended,
) -> Result<Vec<(ArraySpec, ScalarColumn)>, FormatError> {
    let mut seen_points = vec![false; pieces.counts.len()];
    let mut decoded: Vec<(ArraySpec, ScalarColumn)> = Vec::new();
    for spec in arrays {
        if spec.parent == Parent::Other {
            continue;
        }
        let column = decode_array(&spec, pieces.counts[spec.piece], settings, appended)?;
        if spec.parent == Parent::Points {
            if spec.components != 3 {
                return Err(FormatError::malformed_at_byte(
                    spec.offset,
                    "the Points array must have 3 components",
                ));
            }
            seen_points[spec.piece] = true;
        }
        decoded.push((spec, column));
    }
    if let Some(missing) = seen_points.iter().position(|s| !s) {
        return Err(FormatError::malformed_at_byte(
            0,
            format!("piece {missing} has no Points array"),
        ));
    }
    Ok(decoded)
}

/// The values of one array of a piece of `count` points, from its payload.
fn decode_array(
    spec: &ArraySpec,
    count: usize,
    settings: &FileSettings,
    appended: &Appended,
) -> Result<ScalarColumn, FormatError> {
    let what = spec.what();
    let values = count.checked_mul(spec.components).ok_or_else(|| {
        FormatError::malformed_at_byte(spec.offset, format!("{what}: the count is absurd"))
    })?;
    let raw = match &spec.payload {
        Payload::Ascii(text) => return ascii_column(text, spec, values, &what),
        Payload::Binary(text) => decode_base64(text.as_bytes(), spec.offset)?,
        Payload::Appended(off) => appended.block(*off, spec.offset, &what)?,
    };
    let data = decode_block(&raw, settings, spec.offset, &what)?;
    binary_column(&data, spec.ty, values, settings.endian, spec.offset, &what)
}

/// `values` numbers of an ASCII array (more in the text are ignored).
fn ascii_column(
    text: &str,
    spec: &ArraySpec,
    values: usize,
    what: &str,
) -> Result<ScalarColumn, FormatError> {
    let mut column = ScalarColumn::for_type(spec.ty, values.min(text.len()));
    let mut n = 0;
    for token in text.split_ascii_whitespace() {
        if n == values {
            break;
        }
        let v = spec.ty.parse(token).ok_or_else(|| {
            FormatError::malformed_at_byte(
                spec.offset,
                format!("{what}: `{token}` is not a number"),
            )
        })?;
        column.push(v);
        n += 1;
    }
    if n != values {
        return Err(FormatError::at_byte(
            spec.offset,
            ReadErrorKind::CountMismatch {
                what: format!("values of {what}"),
                declared: values as u64,
                found: n as u64,
            },
        ));
    }
    Ok(column)
}

/// The frame being assembled from the decoded arrays.
struct Placement {
    positions: Vec<Vec3>,
    attributes: Vec<Attribute>,
    /// Index into `attributes` by attribute name.
    attribute_pieces: HashMap<String, usize>,
    /// Values decoded per named point-data array, over all pieces.
    held: HashMap<String, usize>,
    total: usize,
}

/// Phase 5: places the decoded arrays piece by piece: the points, and each
/// point-data array into its attribute.
fn place_arrays(
    decoded: Vec<(ArraySpec, ScalarColumn)>,
    pieces: &Pieces,
) -> Result<RawFrame, FormatError> {
    // Values decoded per array name: an attribute is allocated for every
    // point of every piece only when its pieces' data covers them, so that
    // one piece's NumberOfComponents cannot size it for the others' points.
    let mut held: HashMap<&str, usize> = HashMap::new();
    for (spec, column) in &decoded {
        if spec.parent == Parent::PointData && !spec.name.is_empty() {
            *held.entry(spec.name.as_str()).or_default() += column.len();
        }
    }
    let held: HashMap<String, usize> = held.into_iter().map(|(k, v)| (k.to_string(), v)).collect();

    let total = pieces.total;
    let mut frame = Placement {
        positions: vec![Vec3::ZERO; total],
        attributes: Vec::new(),
        attribute_pieces: HashMap::new(),
        held,
        total,
    };
    for (spec, column) in decoded {
        let count = pieces.counts[spec.piece];
        let start = pieces.starts[spec.piece];
        if spec.parent != Parent::Points && count == 0 && total > 0 {
            // An empty piece has no values to place, and no data proves its
            // NumberOfComponents, which must not size the attribute.
            continue;
        }
        if spec.parent == Parent::Points {
            frame.place_points(column, start);
        } else {
            frame.place_attribute(&spec, column, count, start)?;
        }
    }
    Ok(RawFrame {
        format: Format::VtkXml,
        positions: frame.positions,
        attributes: frame.attributes,
    })
}

impl Placement {
    /// A piece's Points array (3 components), from point `start` on.
    fn place_points(&mut self, column: ScalarColumn, start: usize) {
        let ScalarColumn::Float(v) = to_float(column) else {
            unreachable!()
        };
        for (i, c) in v.chunks_exact(3).enumerate() {
            self.positions[start + i] = Vec3::new(c[0], c[1], c[2]);
        }
    }

    /// A piece's point-data array of `count` points, from point `start` on,
    /// into its attribute (allocated at its first piece).
    fn place_attribute(
        &mut self,
        spec: &ArraySpec,
        column: ScalarColumn,
        count: usize,
        start: usize,
    ) -> Result<(), FormatError> {
        let what = spec.what();
        let name = if spec.name.is_empty() {
            format!("array{}", self.attributes.len())
        } else {
            spec.name.clone()
        };
        let index = match self.attribute_pieces.get(&name) {
            Some(&i) => i,
            None => self.new_attribute(spec, &column, count, name, &what)?,
        };
        let attr = &mut self.attributes[index];
        if attr.components != spec.components {
            return Err(FormatError::malformed_at_byte(
                spec.offset,
                format!("{what} changes its component count between pieces"),
            ));
        }
        let k = spec.components;
        match (&mut attr.data, column) {
            (super::AttributeData::Float(dst), ScalarColumn::Float(src)) => {
                dst[start * k..(start + count) * k].copy_from_slice(&src)
            }
            (super::AttributeData::Int(dst), ScalarColumn::Int(src)) => {
                dst[start * k..(start + count) * k].copy_from_slice(&src)
            }
            _ => {
                return Err(FormatError::malformed_at_byte(
                    spec.offset,
                    format!("{what} changes its type between pieces"),
                ));
            }
        }
        Ok(())
    }

    /// Allocates the attribute `name` for every point of every piece, once
    /// the values decoded under its name (every piece's) cover them.
    fn new_attribute(
        &mut self,
        spec: &ArraySpec,
        column: &ScalarColumn,
        count: usize,
        name: String,
        what: &str,
    ) -> Result<usize, FormatError> {
        let total = self.total;
        let values = if spec.name.is_empty() {
            count * spec.components
        } else {
            self.held.get(&spec.name).copied().unwrap_or(0)
        };
        if total
            .checked_mul(spec.components)
            .is_none_or(|needed| needed > values)
        {
            return Err(FormatError::at_byte(
                spec.offset,
                ReadErrorKind::CountMismatch {
                    what: format!(
                        "values of {what} (every piece must hold it, \
                         {} per point)",
                        spec.components
                    ),
                    declared: (total as u64).saturating_mul(spec.components as u64),
                    found: values as u64,
                },
            ));
        }
        let data = match column {
            ScalarColumn::Float(_) => {
                super::AttributeData::Float(vec![0.0; total * spec.components])
            }
            ScalarColumn::Int(_) => super::AttributeData::Int(vec![0; total * spec.components]),
        };
        self.attributes.push(Attribute {
            name: name.clone(),
            components: spec.components,
            data,
        });
        self.attribute_pieces
            .insert(name, self.attributes.len() - 1);
        Ok(self.attributes.len() - 1)
    }
}

fn to_float(column: ScalarColumn) -> ScalarColumn {
    match column {
        ScalarColumn::Int(v) => ScalarColumn::Float(v.into_iter().map(|x| x as f32).collect()),
        f => f,
    }
}

fn binary_column(
    data: &[u8],
    ty: ScalarType,
    values: usize,
    endian: Endian,
    at: usize,
    what: &str,
) -> Result<ScalarColumn, FormatError> {
    let needed = values.saturating_mul(ty.size());
    if data.len() < needed {
        return Err(FormatError::at_byte(
            at,
            ReadErrorKind::CountMismatch {
                what: format!("values of {what}"),
                declared: values as u64,
                found: (data.len() / ty.size()) as u64,
            },
        ));
    }
    let mut column = ScalarColumn::for_type(ty, values);
    for chunk in data[..needed].chunks_exact(ty.size()) {
        column.push(ty.decode(chunk, endian));
    }
    Ok(column)
}
