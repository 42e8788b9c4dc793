//! Legacy VTK (`.vtk`), ASCII and BINARY (big-endian), as SPlisHSPlasH and
//! many other tools write it: `UNSTRUCTURED_GRID` or `POLYDATA` datasets with
//! `float` or `double` points and `POINT_DATA` holding `SCALARS`, `VECTORS`,
//! `NORMALS`, `TEXTURE_COORDINATES`, `TENSORS` and `FIELD` arrays. Cells
//! (`CELLS`, `CELL_TYPES`, `VERTICES`, ..., both the classic and the 5.1
//! `OFFSETS`/`CONNECTIVITY` layout) and `CELL_DATA` are read past.

use glam::Vec3;

use super::byte_reader::{Endian, Scalar, ScalarColumn, ScalarType};
use super::error::{FormatError, Location, ReadErrorKind};
use super::{Attribute, Format, RawFrame};

const MAGIC: &[u8] = b"# vtk DataFile Version";

pub fn has_magic(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Section {
    None,
    Points,
    Cells,
}

struct Parser<'a> {
    data: &'a [u8],
    pos: usize,
    encoding: Encoding,
}

impl<'a> Parser<'a> {
    /// Line number (ASCII) or byte offset (BINARY) of a position.
    fn location(&self, offset: usize) -> Location {
        match self.encoding {
            Encoding::Ascii => Location::Line(line_of(self.data, offset)),
            Encoding::Binary => Location::Byte(offset as u64),
        }
    }
    fn error(&self, offset: usize, kind: ReadErrorKind) -> FormatError {
        FormatError {
            location: Some(self.location(offset)),
            kind,
        }
    }
    fn malformed(&self, offset: usize, message: impl Into<String>) -> FormatError {
        self.error(offset, ReadErrorKind::Malformed(message.into()))
    }
    fn at_end(&mut self) -> bool {
        self.skip_whitespace();
        self.pos >= self.data.len()
    }
    fn skip_whitespace(&mut self) {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }
    /// The next line, without its line break; `None` at the end.
    fn raw_line(&mut self) -> Option<(usize, &'a str)> {
        if self.pos >= self.data.len() {
            return None;
        }
        let start = self.pos;
        let end = self.data[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(self.data.len(), |i| start + i);
        self.pos = (end + 1).min(self.data.len());
        let line = &self.data[start..end];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        Some((start, std::str::from_utf8(line).unwrap_or("\u{fffd}")))
    }
    /// The next non-empty line split into tokens.
    fn header_line(&mut self, what: &str) -> Result<(usize, Vec<&'a str>), FormatError> {
        self.skip_whitespace();
        let at = self.pos;
        match self.raw_line() {
            Some((start, line)) => Ok((start, line.split_ascii_whitespace().collect())),
            None => Err(self.error(
                at,
                ReadErrorKind::Truncated {
                    what: what.into(),
                    needed: 1,
                },
            )),
        }
    }
    fn next_token(&mut self, what: &str) -> Result<(usize, &'a str), FormatError> {
        self.skip_whitespace();
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.error(
                start,
                ReadErrorKind::Truncated {
                    what: what.into(),
                    needed: 1,
                },
            ));
        }
        Ok((
            start,
            std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("\u{fffd}"),
        ))
    }
    /// Reads `count` values of type `ty` in the file's encoding.
    fn values(
        &mut self,
        ty: ScalarType,
        count: usize,
        what: &str,
        mut sink: impl FnMut(Scalar),
    ) -> Result<(), FormatError> {
        match self.encoding {
            Encoding::Binary => {
                let bytes = count.checked_mul(ty.size()).ok_or_else(|| {
                    self.malformed(self.pos, format!("{what}: count {count} is absurd"))
                })?;
                let available = self.data.len() - self.pos;
                if bytes > available {
                    return Err(self.error(
                        self.pos,
                        ReadErrorKind::Truncated {
                            what: what.into(),
                            needed: (bytes - available) as u64,
                        },
                    ));
                }
                for chunk in self.data[self.pos..self.pos + bytes].chunks_exact(ty.size()) {
                    sink(ty.decode(chunk, Endian::Big));
                }
                self.pos += bytes;
                // The binary block is followed by a newline.
                if self.data.get(self.pos) == Some(&b'\n') {
                    self.pos += 1;
                }
                Ok(())
            }
            Encoding::Ascii => {
                for index in 0..count {
                    let (at, token) = self.next_token(what).map_err(|_| {
                        self.error(
                            self.pos,
                            ReadErrorKind::CountMismatch {
                                what: what.into(),
                                declared: count as u64,
                                found: index as u64,
                            },
                        )
                    })?;
                    let value = ty.parse(token).ok_or_else(|| {
                        self.malformed(at, format!("{what}: `{token}` is not a number"))
                    })?;
                    sink(value);
                }
                Ok(())
            }
        }
    }
    /// `a × b`, or an error naming `what` when counts in the file overflow.
    fn product(&self, at: usize, a: usize, b: usize, what: &str) -> Result<usize, FormatError> {
        a.checked_mul(b)
            .ok_or_else(|| self.malformed(at, format!("{what}: count {a} × {b} is absurd")))
    }
    /// Room to reserve for `count` values: counts are the file's word, and
    /// every value takes at least one of the bytes that are left.
    fn capacity(&self, count: usize) -> usize {
        count.min(self.data.len().saturating_sub(self.pos))
    }
    fn skip_values(&mut self, ty: ScalarType, count: usize, what: &str) -> Result<(), FormatError> {
        self.values(ty, count, what, |_| {})
    }
    fn column(
        &mut self,
        ty: ScalarType,
        count: usize,
        what: &str,
    ) -> Result<ScalarColumn, FormatError> {
        let mut column = ScalarColumn::for_type(ty, self.capacity(count));
        self.values(ty, count, what, |v| column.push(v))?;
        Ok(column)
    }
}

fn line_of(data: &[u8], offset: usize) -> usize {
    1 + data[..offset.min(data.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

fn scalar_type(name: &str) -> Option<ScalarType> {
    Some(match name.to_ascii_lowercase().as_str() {
        "bit" => return None,
        "char" | "vtktypeint8" => ScalarType::I8,
        "unsigned_char" | "vtktypeuint8" => ScalarType::U8,
        "short" | "vtktypeint16" => ScalarType::I16,
        "unsigned_short" | "vtktypeuint16" => ScalarType::U16,
        "int" | "vtktypeint32" => ScalarType::I32,
        "unsigned_int" | "vtktypeuint32" => ScalarType::U32,
        "long" | "vtktypeint64" | "vtkidtype" => ScalarType::I64,
        "unsigned_long" | "vtktypeuint64" => ScalarType::U64,
        "float" | "vtktypefloat32" => ScalarType::F32,
        "double" | "vtktypefloat64" => ScalarType::F64,
        _ => return None,
    })
}

fn parse_count(
    p: &Parser,
    at: usize,
    token: Option<&&str>,
    what: &str,
) -> Result<usize, FormatError> {
    let token = token.ok_or_else(|| p.malformed(at, format!("{what} is missing")))?;
    token
        .parse::<usize>()
        .map_err(|_| p.malformed(at, format!("{what} `{token}` is not a count")))
}

fn parse_type(
    p: &Parser,
    at: usize,
    token: Option<&&str>,
    what: &str,
) -> Result<ScalarType, FormatError> {
    let token =
        token.ok_or_else(|| p.malformed(at, format!("the data type of {what} is missing")))?;
    scalar_type(token).ok_or_else(|| {
        p.error(
            at,
            ReadErrorKind::Unsupported(format!("data type `{token}` of {what}")),
        )
    })
}

/// Parses a legacy VTK file's bytes (DESIGN.md §2, Input), in phases: the
/// magic line, the header (title, ASCII or BINARY), then section after
/// section ([`Dataset::read_section`]), and the points and point data
/// gathered from them.
pub fn parse(bytes: &[u8]) -> Result<RawFrame, FormatError> {
    check_magic(bytes)?;
    let mut p = Parser {
        data: bytes,
        pos: 0,
        encoding: Encoding::Ascii,
    };
    p.encoding = read_header(&mut p)?;
    let mut dataset = Dataset {
        positions: None,
        attributes: Vec::new(),
        section: Section::None,
        section_count: 0,
        dataset_seen: false,
    };
    while !p.at_end() {
        let (at, tokens) = p.header_line("a section")?;
        dataset.read_section(&mut p, at, &tokens)?;
    }
    dataset.finish()
}

/// The file must start with `# vtk DataFile Version`.
fn check_magic(bytes: &[u8]) -> Result<(), FormatError> {
    if has_magic(bytes) {
        return Ok(());
    }
    let found: String = String::from_utf8_lossy(&bytes[..bytes.len().min(24)]).into();
    Err(FormatError::at_byte(
        0,
        ReadErrorKind::BadMagic {
            expected: "legacy VTK",
            found: format!("{found:?}"),
        },
    ))
}

/// The three header lines: the version, the title, and the encoding of
/// the rest (ASCII or BINARY), which is returned.
fn read_header(p: &mut Parser) -> Result<Encoding, FormatError> {
    p.raw_line(); // "# vtk DataFile Version x.y"
    p.raw_line().ok_or_else(|| {
        p.error(
            p.pos,
            ReadErrorKind::Truncated {
                what: "the title line".into(),
                needed: 1,
            },
        )
    })?;
    let (at, tokens) = p.header_line("the ASCII/BINARY line")?;
    match tokens.first().map(|t| t.to_ascii_uppercase()).as_deref() {
        Some("ASCII") => Ok(Encoding::Ascii),
        Some("BINARY") => Ok(Encoding::Binary),
        _ => Err(p.malformed(at, "the third line must be ASCII or BINARY")),
    }
}

/// What the sections read so far gave: the points, the point data, and
/// the data section (`POINT_DATA` or `CELL_DATA`) the arrays belong to.
struct Dataset {
    positions: Option<Vec<Vec3>>,
    attributes: Vec<Attribute>,
    section: Section,
    /// Entries of the current data section.
    section_count: usize,
    dataset_seen: bool,
}

impl Dataset {
    /// Reads the section whose header line (at `at`) is `tokens`.
    fn read_section(
        &mut self,
        p: &mut Parser,
        at: usize,
        tokens: &[&str],
    ) -> Result<(), FormatError> {
        let keyword = tokens[0].to_ascii_uppercase();
        match keyword.as_str() {
            "DATASET" => self.dataset(p, at, tokens),
            "POINTS" => self.points(p, at, tokens),
            "CELLS" | "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" => {
                skip_cells(p, at, tokens, &keyword)
            }
            "CELL_TYPES" => {
                let n = parse_count(p, at, tokens.get(1), "the cell type count")?;
                p.skip_values(ScalarType::I32, n, "the cell types")
            }
            "POINT_DATA" | "CELL_DATA" => self.data_section(p, at, tokens, &keyword),
            "SCALARS" => self.scalars(p, at, tokens),
            "VECTORS" | "NORMALS" | "TENSORS" | "TEXTURE_COORDINATES" => {
                self.vectors(p, at, tokens, &keyword)
            }
            "COLOR_SCALARS" => self.color_scalars(p, at, tokens),
            "LOOKUP_TABLE" => skip_lookup_table(p, at, tokens),
            "FIELD" => self.field(p, at, tokens),
            "METADATA" => {
                // Skip the metadata block: it ends at an empty line.
                while let Some((_, line)) = p.raw_line() {
                    if line.trim().is_empty() {
                        break;
                    }
                }
                Ok(())
            }
            "ORIGIN" | "SPACING" | "DIMENSIONS" => Ok(()),
            other => Err(p.malformed(at, format!("unknown section `{other}`"))),
        }
    }

    /// `DATASET kind`: particles need an unstructured grid or poly data
    /// (a structured grid's points are read too).
    fn dataset(&mut self, p: &Parser, at: usize, tokens: &[&str]) -> Result<(), FormatError> {
        let kind = tokens
            .get(1)
            .map(|t| t.to_ascii_uppercase())
            .unwrap_or_default();
        match kind.as_str() {
            "UNSTRUCTURED_GRID" | "POLYDATA" | "STRUCTURED_GRID" => {
                self.dataset_seen = true;
                Ok(())
            }
            _ => Err(p.error(
                at,
                ReadErrorKind::Unsupported(format!(
                    "DATASET {kind} (particles need UNSTRUCTURED_GRID or POLYDATA)"
                )),
            )),
        }
    }

    /// `POINTS n type` and the coordinates.
    fn points(&mut self, p: &mut Parser, at: usize, tokens: &[&str]) -> Result<(), FormatError> {
        let n = parse_count(p, at, tokens.get(1), "the point count")?;
        let ty = parse_type(p, at, tokens.get(2), "POINTS")?;
        let values = p.product(at, n, 3, "the POINTS coordinates")?;
        let mut coords = Vec::with_capacity(p.capacity(values));
        p.values(ty, values, "the POINTS coordinates", |v| {
            coords.push(v.as_f64() as f32)
        })?;
        self.positions = Some(
            coords
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2]))
                .collect(),
        );
        Ok(())
    }

    /// `POINT_DATA n` (which must match the points) or `CELL_DATA n`: the
    /// arrays that follow belong to it.
    fn data_section(
        &mut self,
        p: &Parser,
        at: usize,
        tokens: &[&str],
        keyword: &str,
    ) -> Result<(), FormatError> {
        self.section_count = parse_count(p, at, tokens.get(1), &format!("the {keyword} count"))?;
        self.section = if keyword == "POINT_DATA" {
            Section::Points
        } else {
            Section::Cells
        };
        if self.section == Section::Points {
            let n = self.positions.as_ref().map_or(0, Vec::len);
            if self.section_count != n {
                return Err(p.error(
                    at,
                    ReadErrorKind::CountMismatch {
                        what: "POINT_DATA entries".into(),
                        declared: self.section_count as u64,
                        found: n as u64,
                    },
                ));
            }
        }
        Ok(())
    }

    /// An array of the current data section, kept as an attribute when it
    /// is point data.
    fn keep(&mut self, name: String, components: usize, data: ScalarColumn) {
        if self.section == Section::Points {
            self.attributes.push(Attribute {
                name,
                components,
                data: data.into_data(),
            });
        }
    }

    /// `SCALARS name type [components]`, an optional `LOOKUP_TABLE` line,
    /// and the values.
    fn scalars(&mut self, p: &mut Parser, at: usize, tokens: &[&str]) -> Result<(), FormatError> {
        let name = tokens.get(1).copied().unwrap_or("scalars").to_string();
        let ty = parse_type(p, at, tokens.get(2), &format!("SCALARS {name}"))?;
        let components = match tokens.get(3) {
            Some(t) => t.parse::<usize>().map_err(|_| {
                p.malformed(at, format!("SCALARS {name}: bad component count `{t}`"))
            })?,
            None => 1,
        };
        // LOOKUP_TABLE line (required by the format; tolerated when missing).
        let save = p.pos;
        let (_, next) = p.header_line("LOOKUP_TABLE")?;
        if !next[0].eq_ignore_ascii_case("LOOKUP_TABLE") {
            p.pos = save;
        }
        let what = format!("SCALARS {name}");
        let values = p.product(at, self.section_count, components, &what)?;
        let data = p.column(ty, values, &what)?;
        self.keep(name, components, data);
        Ok(())
    }

    /// `VECTORS`, `NORMALS` (3 components), `TENSORS` (9) or
    /// `TEXTURE_COORDINATES` (as many as it says) and the values.
    fn vectors(
        &mut self,
        p: &mut Parser,
        at: usize,
        tokens: &[&str],
        keyword: &str,
    ) -> Result<(), FormatError> {
        let name = tokens.get(1).copied().unwrap_or("vectors").to_string();
        let (components, type_token) = match keyword {
            "TENSORS" => (9, tokens.get(2)),
            "TEXTURE_COORDINATES" => (
                parse_count(p, at, tokens.get(2), "the texture dimension")?,
                tokens.get(3),
            ),
            _ => (3, tokens.get(2)),
        };
        let ty = parse_type(p, at, type_token, &format!("{keyword} {name}"))?;
        let what = format!("{keyword} {name}");
        let values = p.product(at, self.section_count, components, &what)?;
        let data = p.column(ty, values, &what)?;
        self.keep(name, components, data);
        Ok(())
    }

    /// `COLOR_SCALARS name components`: read past.
    fn color_scalars(&self, p: &mut Parser, at: usize, tokens: &[&str]) -> Result<(), FormatError> {
        let name = tokens.get(1).copied().unwrap_or("colors").to_string();
        let components = parse_count(p, at, tokens.get(2), "the colour component count")?;
        let ty = if p.encoding == Encoding::Binary {
            ScalarType::U8
        } else {
            ScalarType::F32
        };
        let what = format!("COLOR_SCALARS {name}");
        let values = p.product(at, self.section_count, components, &what)?;
        p.skip_values(ty, values, &what)
    }

    /// `FIELD name arrays` and its arrays, each `name components tuples
    /// type` and its values; a point-data array needs a tuple per point.
    fn field(&mut self, p: &mut Parser, at: usize, tokens: &[&str]) -> Result<(), FormatError> {
        let arrays = parse_count(p, at, tokens.get(2), "the FIELD array count")?;
        for _ in 0..arrays {
            let (at, head) = p.header_line("a FIELD array")?;
            let name = head[0].to_string();
            let components = parse_count(
                p,
                at,
                head.get(1),
                &format!("the component count of FIELD array {name}"),
            )?;
            let tuples = parse_count(
                p,
                at,
                head.get(2),
                &format!("the tuple count of FIELD array {name}"),
            )?;
            let ty = parse_type(p, at, head.get(3), &format!("FIELD array {name}"))?;
            let what = format!("FIELD array {name}");
            let values = p.product(at, components, tuples, &what)?;
            let data = p.column(ty, values, &what)?;
            if self.section == Section::Points && tuples != self.section_count {
                return Err(p.error(
                    at,
                    ReadErrorKind::CountMismatch {
                        what: format!("tuples of FIELD array `{name}`"),
                        declared: tuples as u64,
                        found: self.section_count as u64,
                    },
                ));
            }
            self.keep(name, components, data);
        }
        Ok(())
    }

    /// The frame: the file needs a DATASET and a POINTS section.
    fn finish(self) -> Result<RawFrame, FormatError> {
        if !self.dataset_seen {
            return Err(FormatError::new(ReadErrorKind::Malformed(
                "no DATASET section".into(),
            )));
        }
        let positions = self.positions.ok_or_else(|| {
            FormatError::new(ReadErrorKind::Malformed("no POINTS section".into()))
        })?;
        Ok(RawFrame {
            format: Format::VtkLegacy,
            positions,
            attributes: self.attributes,
        })
    }
}

/// `CELLS n size` (or `VERTICES`, `LINES`, ...): read past, in the classic
/// layout (one block of `size` integers) or VTK 5.1's (`OFFSETS` and
/// `CONNECTIVITY` arrays).
fn skip_cells(
    p: &mut Parser,
    at: usize,
    tokens: &[&str],
    keyword: &str,
) -> Result<(), FormatError> {
    let cells = parse_count(p, at, tokens.get(1), &format!("the {keyword} count"))?;
    let size = parse_count(p, at, tokens.get(2), &format!("the {keyword} size"))?;
    // VTK 5.1 writes OFFSETS and CONNECTIVITY arrays instead of one block.
    let save = p.pos;
    let (at2, next) = p.header_line("cells")?;
    if next[0].eq_ignore_ascii_case("OFFSETS") {
        let ty = parse_type(p, at2, next.get(1), "OFFSETS")?;
        p.skip_values(ty, cells, "the cell offsets")?;
        let (at3, conn) = p.header_line("the cell connectivity")?;
        if !conn[0].eq_ignore_ascii_case("CONNECTIVITY") {
            return Err(p.malformed(at3, "expected CONNECTIVITY after OFFSETS"));
        }
        let ty = parse_type(p, at3, conn.get(1), "CONNECTIVITY")?;
        p.skip_values(ty, size, "the cell connectivity")
    } else {
        p.pos = save;
        p.skip_values(ScalarType::I32, size, &format!("the {keyword} block"))
    }
}

/// `LOOKUP_TABLE name n`: read past.
fn skip_lookup_table(p: &mut Parser, at: usize, tokens: &[&str]) -> Result<(), FormatError> {
    let n = parse_count(p, at, tokens.get(2), "the lookup table size")?;
    let ty = if p.encoding == Encoding::Binary {
        ScalarType::U8
    } else {
        ScalarType::F32
    };
    let values = p.product(at, n, 4, "the lookup table")?;
    p.skip_values(ty, values, "the lookup table")
}

/// Writes particles as legacy VTK, BINARY big-endian, one vertex cell per
/// particle, the layout SPlisHSPlasH uses.
pub fn write(out: &mut impl std::io::Write, frame: &RawFrame) -> std::io::Result<()> {
    use super::AttributeData;
    let n = frame.positions.len();
    write!(
        out,
        "# vtk DataFile Version 4.1\nkanagawa particle data\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS {n} float\n"
    )?;
    for p in &frame.positions {
        for v in [p.x, p.y, p.z] {
            out.write_all(&v.to_be_bytes())?;
        }
    }
    write!(out, "\nCELLS {n} {}\n", 2 * n)?;
    for i in 0..n {
        out.write_all(&1i32.to_be_bytes())?;
        out.write_all(&(i as i32).to_be_bytes())?;
    }
    write!(out, "\nCELL_TYPES {n}\n")?;
    for _ in 0..n {
        out.write_all(&1i32.to_be_bytes())?;
    }
    write!(
        out,
        "\nPOINT_DATA {n}\nFIELD FieldData {}\n",
        frame.attributes.len()
    )?;
    for a in &frame.attributes {
        match &a.data {
            AttributeData::Float(v) => {
                writeln!(out, "{} {} {n} float", a.name, a.components)?;
                for x in v {
                    out.write_all(&x.to_be_bytes())?;
                }
            }
            AttributeData::Int(v) => {
                writeln!(out, "{} {} {n} int", a.name, a.components)?;
                for x in v {
                    out.write_all(&(*x as i32).to_be_bytes())?;
                }
            }
        }
        out.write_all(b"\n")?;
    }
    Ok(())
}
