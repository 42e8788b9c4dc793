//! PLY (`.ply`), ASCII and binary of either endianness. The `vertex`
//! element gives the particles: `x`, `y`, `z`, and optionally velocity
//! (`vx`, `vy`, `vz`), `density`, `id`; every other scalar vertex property
//! becomes an attribute. Other elements (faces, ...) are read past.

use glam::Vec3;

use super::byte_reader::{Endian, Scalar, ScalarColumn, ScalarType};
use super::error::{FormatError, ReadErrorKind};
use super::{Attribute, AttributeData, Format, RawFrame};

pub fn has_magic(bytes: &[u8]) -> bool {
    bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n")
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary(Endian),
}

enum Property {
    Scalar { name: String, ty: ScalarType },
    List { count: ScalarType, item: ScalarType },
}

struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    line: usize,
}

fn scalar_type(name: &str) -> Option<ScalarType> {
    Some(match name {
        "char" | "int8" => ScalarType::I8,
        "uchar" | "uint8" => ScalarType::U8,
        "short" | "int16" => ScalarType::I16,
        "ushort" | "uint16" => ScalarType::U16,
        "int" | "int32" => ScalarType::I32,
        "uint" | "uint32" => ScalarType::U32,
        "float" | "float32" => ScalarType::F32,
        "double" | "float64" => ScalarType::F64,
        _ => return None,
    })
}

/// Parses a PLY file's bytes (DESIGN.md §2, Input), in phases: the magic,
/// the header (its format line and elements), then the body, read past up
/// to the vertex element, whose vertices are the frame.
pub fn parse(bytes: &[u8]) -> Result<RawFrame, FormatError> {
    check_magic(bytes)?;
    let (header, body_start) = split_header(bytes)?;
    let (encoding, elements) = read_header(header)?;
    let vertex_index = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| FormatError::malformed_at_line(1, "the PLY file has no vertex element"))?;
    let mut body = Body {
        data: bytes,
        pos: body_start,
        encoding,
        // The body starts on the line after `end_header`.
        line: header.lines().count() + 2,
    };
    let mut result = None;
    for (index, element) in elements.iter().enumerate() {
        if index == vertex_index {
            result = Some(read_vertices(&mut body, element)?);
            break; // nothing after the vertices is needed
        }
        body.skip_element(element)?;
    }
    let Some((positions, attributes)) = result else {
        return Err(FormatError::malformed_at_line(
            1,
            "the PLY file has no vertex element",
        ));
    };
    Ok(RawFrame {
        format: Format::Ply,
        positions,
        attributes,
    })
}

/// The file must start with a `ply` line.
fn check_magic(bytes: &[u8]) -> Result<(), FormatError> {
    if has_magic(bytes) {
        return Ok(());
    }
    Err(FormatError::at_byte(
        0,
        ReadErrorKind::BadMagic {
            expected: "PLY",
            found: format!(
                "{:?}",
                String::from_utf8_lossy(&bytes[..bytes.len().min(8)])
            ),
        },
    ))
}

/// The header's text (up to `end_header`) and where the body starts (the
/// line after it).
fn split_header(bytes: &[u8]) -> Result<(&str, usize), FormatError> {
    let header_end = bytes
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| {
            FormatError::at_byte(
                0,
                ReadErrorKind::Truncated {
                    what: "the PLY header (no end_header)".into(),
                    needed: 1,
                },
            )
        })?;
    let body_start = bytes[header_end..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |i| header_end + i + 1);
    let header = std::str::from_utf8(&bytes[..header_end])
        .map_err(|_| FormatError::malformed_at_byte(0, "the PLY header is not text"))?;
    Ok((header, body_start))
}

/// The header's `format` line (required) and its elements with their
/// properties, in file order.
fn read_header(header: &str) -> Result<(Encoding, Vec<Element>), FormatError> {
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (index, line) in header.lines().enumerate() {
        let line_no = index + 1;
        let tokens: Vec<&str> = line.split_ascii_whitespace().collect();
        match tokens.first().copied() {
            Some("format") => {
                encoding = Some(match tokens.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Binary(Endian::Little),
                    Some("binary_big_endian") => Encoding::Binary(Endian::Big),
                    other => {
                        return Err(FormatError::at_line(
                            line_no,
                            ReadErrorKind::Unsupported(format!("PLY format {other:?}")),
                        ));
                    }
                });
            }
            Some("element") => {
                let name = tokens.get(1).copied().unwrap_or("").to_string();
                let count = tokens
                    .get(2)
                    .and_then(|t| t.parse::<usize>().ok())
                    .ok_or_else(|| {
                        FormatError::malformed_at_line(
                            line_no,
                            format!("element `{name}` has no valid count"),
                        )
                    })?;
                elements.push(Element {
                    name,
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            Some("property") => {
                let element = elements.last_mut().ok_or_else(|| {
                    FormatError::malformed_at_line(line_no, "property before any element")
                })?;
                element.properties.push(property(&tokens, line, line_no)?);
            }
            _ => {} // ply, comment, obj_info, blank
        }
    }
    let encoding = encoding
        .ok_or_else(|| FormatError::malformed_at_line(2, "the PLY header has no format line"))?;
    Ok((encoding, elements))
}

/// A `property` line (`tokens`, at `line_no`): a scalar or a list.
fn property(tokens: &[&str], line: &str, line_no: usize) -> Result<Property, FormatError> {
    if tokens.get(1) == Some(&"list") {
        let count = tokens.get(2).and_then(|t| scalar_type(t));
        let item = tokens.get(3).and_then(|t| scalar_type(t));
        return match (count, item) {
            (Some(count), Some(item)) => Ok(Property::List { count, item }),
            _ => Err(FormatError::malformed_at_line(
                line_no,
                format!("bad list property `{line}`"),
            )),
        };
    }
    let ty = tokens.get(1).and_then(|t| scalar_type(t)).ok_or_else(|| {
        FormatError::malformed_at_line(line_no, format!("unknown property type in `{line}`"))
    })?;
    let name = tokens
        .get(2)
        .ok_or_else(|| FormatError::malformed_at_line(line_no, "property without a name"))?;
    Ok(Property::Scalar {
        name: name.to_string(),
        ty,
    })
}

struct Body<'a> {
    data: &'a [u8],
    pos: usize,
    encoding: Encoding,
    /// Current line (ASCII bodies), for messages.
    line: usize,
}

impl Body<'_> {
    fn error_here(&self, kind: ReadErrorKind) -> FormatError {
        match self.encoding {
            Encoding::Ascii => FormatError::at_line(self.line, kind),
            Encoding::Binary(_) => FormatError::at_byte(self.pos, kind),
        }
    }
    fn token(&mut self, what: &str) -> Result<&str, FormatError> {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            if self.data[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.error_here(ReadErrorKind::Truncated {
                what: what.into(),
                needed: 1,
            }));
        }
        Ok(std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("\u{fffd}"))
    }
    fn value(&mut self, ty: ScalarType, what: &str) -> Result<Scalar, FormatError> {
        match self.encoding {
            Encoding::Ascii => {
                let token = self.token(what)?.to_string();
                ty.parse(&token).ok_or_else(|| {
                    self.error_here(ReadErrorKind::Malformed(format!(
                        "{what}: `{token}` is not a number"
                    )))
                })
            }
            Encoding::Binary(endian) => {
                let size = ty.size();
                if self.pos + size > self.data.len() {
                    return Err(self.error_here(ReadErrorKind::Truncated {
                        what: what.into(),
                        needed: (self.pos + size - self.data.len()) as u64,
                    }));
                }
                let v = ty.decode(&self.data[self.pos..self.pos + size], endian);
                self.pos += size;
                Ok(v)
            }
        }
    }
    fn skip_element(&mut self, element: &Element) -> Result<(), FormatError> {
        if element.properties.is_empty() {
            // Nothing to read, however large the count.
            return Ok(());
        }
        let what = format!("element `{}`", element.name);
        for _ in 0..element.count {
            for property in &element.properties {
                match property {
                    Property::Scalar { ty, .. } => {
                        self.value(*ty, &what)?;
                    }
                    Property::List { count, item } => {
                        let n = self.value(*count, &what)?.as_f64().max(0.0) as usize;
                        for _ in 0..n {
                            self.value(*item, &what)?;
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

fn read_vertices(
    body: &mut Body,
    element: &Element,
) -> Result<(Vec<Vec3>, Vec<Attribute>), FormatError> {
    let n = element.count;
    // The count is the file's word: reserve no more vertices than the bytes
    // left can hold, at the fewest bytes a vertex takes (its values' sizes;
    // in ASCII one digit and one separator each).
    let vertex_bytes: usize = element
        .properties
        .iter()
        .map(|p| match (p, body.encoding) {
            (Property::Scalar { ty, .. }, Encoding::Binary(_)) => ty.size(),
            _ => 2,
        })
        .sum();
    let left = body.data.len().saturating_sub(body.pos);
    let capacity = n.min(left / vertex_bytes.max(1) + 1);
    let mut columns: Vec<(String, ScalarColumn)> = Vec::new();
    for property in &element.properties {
        match property {
            Property::Scalar { name, ty } => {
                columns.push((name.clone(), ScalarColumn::for_type(*ty, capacity)))
            }
            Property::List { .. } => {
                return Err(FormatError::at_line(
                    element.line,
                    ReadErrorKind::Unsupported("list properties on vertices".into()),
                ));
            }
        }
    }
    // Checked before reading: a vertex element without properties would
    // otherwise loop over its count without consuming a byte.
    let position_of = |name: &str| columns.iter().position(|(n, _)| n == name);
    let (xi, yi) = match (position_of("x"), position_of("y")) {
        (Some(x), Some(y)) => (x, y),
        _ => {
            return Err(FormatError::at_line(
                element.line,
                ReadErrorKind::Malformed("the vertex element needs properties x and y".into()),
            ));
        }
    };
    for particle in 0..n {
        for (property, (name, column)) in element.properties.iter().zip(columns.iter_mut()) {
            let Property::Scalar { ty, .. } = property else {
                unreachable!()
            };
            let value = body.value(*ty, name).map_err(|e| {
                if matches!(e.kind, ReadErrorKind::Truncated { .. }) {
                    let kind = ReadErrorKind::CountMismatch {
                        what: "vertices".into(),
                        declared: n as u64,
                        found: particle as u64,
                    };
                    FormatError {
                        location: e.location,
                        kind,
                    }
                } else {
                    e
                }
            })?;
            column.push(value);
        }
    }

    let find = |name: &str| columns.iter().position(|(n, _)| n == name);
    let zi = find("z");
    let as_f32 = |c: &ScalarColumn| -> Vec<f32> {
        match c {
            ScalarColumn::Float(v) => v.clone(),
            ScalarColumn::Int(v) => v.iter().map(|&x| x as f32).collect(),
        }
    };
    let xs = as_f32(&columns[xi].1);
    let ys = as_f32(&columns[yi].1);
    let zs = zi.map(|z| as_f32(&columns[z].1));
    let positions = (0..n)
        .map(|i| Vec3::new(xs[i], ys[i], zs.as_ref().map_or(0.0, |z| z[i])))
        .collect();

    let mut used = vec![xi, yi];
    used.extend(zi);
    let mut attributes = Vec::new();
    for (prefix, names) in [
        ("velocity", ["vx", "vy", "vz"]),
        ("normal", ["nx", "ny", "nz"]),
    ] {
        if let (Some(a), Some(b)) = (find(names[0]), find(names[1])) {
            let c = find(names[2]);
            let (va, vb) = (as_f32(&columns[a].1), as_f32(&columns[b].1));
            let vc = c.map(|c| as_f32(&columns[c].1));
            let mut data = Vec::with_capacity(3 * n);
            for i in 0..n {
                data.extend([va[i], vb[i], vc.as_ref().map_or(0.0, |v| v[i])]);
            }
            attributes.push(Attribute::float(prefix, 3, data));
            used.extend([a, b]);
            used.extend(c);
        }
    }
    for (index, (name, column)) in columns.into_iter().enumerate() {
        if used.contains(&index) {
            continue;
        }
        let data: AttributeData = column.into_data();
        attributes.push(Attribute {
            name,
            components: 1,
            data,
        });
    }
    Ok((positions, attributes))
}

/// Writes particles as binary little-endian PLY: x, y, z, then each
/// attribute's components (velocity as vx, vy, vz).
pub fn write(out: &mut impl std::io::Write, frame: &RawFrame) -> std::io::Result<()> {
    let n = frame.positions.len();
    writeln!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment written by kanagawa\nelement vertex {n}"
    )?;
    writeln!(out, "property float x\nproperty float y\nproperty float z")?;
    let component_names = |a: &Attribute| -> Vec<String> {
        match (a.name.as_str(), a.components) {
            ("velocity", 3) => vec!["vx".into(), "vy".into(), "vz".into()],
            ("normal", 3) => vec!["nx".into(), "ny".into(), "nz".into()],
            (name, 1) => vec![name.to_string()],
            (name, k) => (0..k).map(|c| format!("{name}_{c}")).collect(),
        }
    };
    for a in &frame.attributes {
        let ty = match a.data {
            AttributeData::Float(_) => "float",
            AttributeData::Int(_) => "int",
        };
        for name in component_names(a) {
            writeln!(out, "property {ty} {name}")?;
        }
    }
    writeln!(out, "end_header")?;
    for (i, p) in frame.positions.iter().enumerate() {
        for v in [p.x, p.y, p.z] {
            out.write_all(&v.to_le_bytes())?;
        }
        for a in &frame.attributes {
            let k = a.components;
            match &a.data {
                AttributeData::Float(v) => v[i * k..(i + 1) * k]
                    .iter()
                    .try_for_each(|x| out.write_all(&x.to_le_bytes()))?,
                AttributeData::Int(v) => v[i * k..(i + 1) * k]
                    .iter()
                    .try_for_each(|x| out.write_all(&(*x as i32).to_le_bytes()))?,
            }
        }
    }
    Ok(())
}
