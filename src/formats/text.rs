//! Plain text particle tables (`.csv`, `.txt`, `.xyz`, `.dat`): a header
//! line names the columns, then one particle per line. Columns are separated
//! by commas, semicolons, tabs or spaces; `#` starts a comment line (a first
//! commented line that names `x` and `y` is taken as the header).
//!
//! Columns `x`, `y` (and `z`) give positions; `vx, vy, vz` (or
//! `velocity_x, ...`, `u, v, w`) velocity; `nx, ny, nz` normals; every other
//! column is a scalar attribute (`id`, `density`, ...).

use glam::Vec3;

use super::byte_reader::{ScalarColumn, ScalarType};
use super::error::{FormatError, ReadErrorKind};
use super::{Attribute, Format, RawFrame};

fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else if line.contains(';') {
        line.split(';').map(str::trim).collect()
    } else {
        line.split_ascii_whitespace().collect()
    }
}

fn normalise(name: &str) -> String {
    name.trim()
        .trim_matches('"')
        .trim_matches('\'')
        .to_ascii_lowercase()
}

/// Vector groups recognised by column names: (attribute name, component names).
const VECTOR_GROUPS: &[(&str, [&str; 3])] = &[
    ("velocity", ["vx", "vy", "vz"]),
    ("velocity", ["velocity_x", "velocity_y", "velocity_z"]),
    ("velocity", ["velocity:0", "velocity:1", "velocity:2"]),
    ("velocity", ["u", "v", "w"]),
    ("normal", ["nx", "ny", "nz"]),
];

/// True if the first bytes look like a text table with named columns.
pub fn looks_like_text(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    let text = match std::str::from_utf8(head) {
        Ok(text) => text,
        // A cut in the middle of a UTF-8 sequence is fine; binary is not.
        Err(e) if e.error_len().is_none() => {
            std::str::from_utf8(&head[..e.valid_up_to()]).unwrap_or_default()
        }
        Err(_) => return false,
    };
    text.lines().take(3).any(|l| {
        let names: Vec<String> = split_fields(l.trim_start_matches('#'))
            .into_iter()
            .map(normalise)
            .collect();
        names.iter().any(|n| n == "x") && names.iter().any(|n| n == "y")
    })
}

/// Parses a text particle table (DESIGN.md §2, Input), in phases: the
/// header line naming the columns, the rows, then the positions and the
/// attributes taken from the columns.
pub fn parse(bytes: &[u8]) -> Result<RawFrame, FormatError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        FormatError::malformed_at_byte(e.valid_up_to(), "the file is not UTF-8 text")
    })?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (header_line, names) = read_header(&mut lines)?;
    check_unique(&names, header_line)?;
    // Rows the file can hold: each takes at least a digit and a separator
    // per column. Reserve no more, however many columns the header names.
    let rows = (bytes.len() / (2 * names.len())).min(1024);
    let mut table = Table::new(names, rows);
    table.read_rows(lines)?;
    let (positions, used) = table.positions()?;
    let attributes = table.attributes(used, positions.len());
    Ok(RawFrame {
        format: Format::Text,
        positions,
        attributes,
    })
}

/// The header: the first non-empty line; a comment line counts if it
/// names x and y. Returns its line number and the normalised column names.
fn read_header<'a>(
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
) -> Result<(usize, Vec<String>), FormatError> {
    loop {
        let Some((line_no, line)) = lines.next() else {
            return Err(FormatError::at_line(
                1,
                ReadErrorKind::Malformed(
                    "no header line naming the columns (e.g. `x,y,z,vx,vy,vz,id`)".into(),
                ),
            ));
        };
        let trimmed = line.trim();
        if trimmed.is_empty() {
            continue;
        }
        let candidate = trimmed.trim_start_matches('#').trim();
        let names: Vec<String> = split_fields(candidate).into_iter().map(normalise).collect();
        let named = names.iter().any(|n| n == "x") && names.iter().any(|n| n == "y");
        if named {
            return Ok((line_no, names));
        }
        if trimmed.starts_with('#') {
            continue;
        }
        return Err(FormatError::malformed_at_line(
            line_no,
            "the first line must name the columns, including x and y (e.g. `x,y,z,vx,vy,vz,id`)",
        ));
    }
}

/// No column may be named twice.
fn check_unique(names: &[String], header_line: usize) -> Result<(), FormatError> {
    let mut seen = std::collections::HashSet::with_capacity(names.len());
    if let Some(dup) = names.iter().find(|n| !seen.insert(n.as_str())) {
        return Err(FormatError::malformed_at_line(
            header_line,
            format!("column `{dup}` appears twice"),
        ));
    }
    Ok(())
}

/// The table's columns by name, as read.
struct Table {
    names: Vec<String>,
    types: Vec<ScalarType>,
    columns: Vec<ScalarColumn>,
}

impl Table {
    /// Empty columns, room for `rows` rows each. Integer columns stay
    /// integers (ids), everything else is float.
    fn new(names: Vec<String>, rows: usize) -> Self {
        let integer = |name: &str| name == "id" || name.ends_with("_id") || name == "index";
        let types: Vec<ScalarType> = names
            .iter()
            .map(|n| {
                if integer(n) {
                    ScalarType::I64
                } else {
                    ScalarType::F64
                }
            })
            .collect();
        let columns: Vec<ScalarColumn> = types
            .iter()
            .map(|&ty| ScalarColumn::for_type(ty, rows))
            .collect();
        Self {
            names,
            types,
            columns,
        }
    }

    /// The rows after the header (blank and comment lines skipped): a
    /// number per column each.
    fn read_rows<'a>(
        &mut self,
        lines: impl Iterator<Item = (usize, &'a str)>,
    ) -> Result<(), FormatError> {
        let names = &self.names;
        for (line_no, line) in lines {
            let trimmed = line.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let fields = split_fields(trimmed);
            if fields.len() != names.len() {
                return Err(FormatError::at_line(
                    line_no,
                    ReadErrorKind::CountMismatch {
                        what: "columns".into(),
                        declared: names.len() as u64,
                        found: fields.len() as u64,
                    },
                ));
            }
            for ((field, column), (ty, name)) in fields
                .iter()
                .zip(self.columns.iter_mut())
                .zip(self.types.iter().zip(names))
            {
                let value = ty.parse(field).ok_or_else(|| {
                    FormatError::malformed_at_line(
                        line_no,
                        format!("column `{name}`: `{field}` is not a number"),
                    )
                })?;
                column.push(value);
            }
        }
        Ok(())
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Column `i` as floats.
    fn floats(&self, i: usize) -> Vec<f32> {
        match &self.columns[i] {
            ScalarColumn::Float(v) => v.clone(),
            ScalarColumn::Int(v) => v.iter().map(|&x| x as f32).collect(),
        }
    }

    /// The positions from columns `x`, `y` and (z = 0 without it) `z`, and
    /// the columns they used.
    fn positions(&self) -> Result<(Vec<Vec3>, Vec<usize>), FormatError> {
        // The header loop only accepts a line naming x and y; an error, not a
        // panic, should that ever change.
        let (Some(xi), Some(yi)) = (self.index("x"), self.index("y")) else {
            return Err(FormatError::malformed_at_line(1, "no `x` and `y` columns"));
        };
        let zi = self.index("z");
        let xs = self.floats(xi);
        let ys = self.floats(yi);
        let zs = zi.map(|i| self.floats(i));
        let n = xs.len();
        let positions: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(xs[i], ys[i], zs.as_ref().map_or(0.0, |z| z[i])))
            .collect();
        let mut used: Vec<usize> = vec![xi, yi];
        used.extend(zi);
        Ok((positions, used))
    }

    /// The attributes: the [`VECTOR_GROUPS`] the columns name (the first
    /// of each attribute name), then every column not `used` as a scalar;
    /// `n` rows each.
    fn attributes(self, mut used: Vec<usize>, n: usize) -> Vec<Attribute> {
        let mut attributes = Vec::new();
        for (attr_name, parts) in VECTOR_GROUPS {
            if attributes.iter().any(|a: &Attribute| a.name == *attr_name) {
                continue;
            }
            if let (Some(a), Some(b)) = (self.index(parts[0]), self.index(parts[1])) {
                let c = self.index(parts[2]);
                let (va, vb) = (self.floats(a), self.floats(b));
                let vc = c.map(|c| self.floats(c));
                let mut data = Vec::with_capacity(3 * n);
                for i in 0..n {
                    data.extend([va[i], vb[i], vc.as_ref().map_or(0.0, |v| v[i])]);
                }
                attributes.push(Attribute::float(*attr_name, 3, data));
                used.extend([a, b]);
                used.extend(c);
            }
        }
        for (i, (name, column)) in self.names.into_iter().zip(self.columns).enumerate() {
            if !used.contains(&i) {
                attributes.push(Attribute {
                    name,
                    components: 1,
                    data: column.into_data(),
                });
            }
        }
        attributes
    }
}

/// Writes particles as a CSV table with a header line.
pub fn write(out: &mut impl std::io::Write, frame: &RawFrame) -> std::io::Result<()> {
    use super::AttributeData;
    let mut header = vec!["x".to_string(), "y".into(), "z".into()];
    for a in &frame.attributes {
        match (a.name.as_str(), a.components) {
            ("velocity", 3) => header.extend(["vx".into(), "vy".into(), "vz".into()]),
            ("normal", 3) => header.extend(["nx".into(), "ny".into(), "nz".into()]),
            (name, 1) => header.push(name.into()),
            (name, k) => header.extend((0..k).map(|c| format!("{name}_{c}"))),
        }
    }
    writeln!(out, "{}", header.join(","))?;
    for (i, p) in frame.positions.iter().enumerate() {
        let mut fields = vec![p.x.to_string(), p.y.to_string(), p.z.to_string()];
        for a in &frame.attributes {
            let k = a.components;
            match &a.data {
                AttributeData::Float(v) => {
                    fields.extend(v[i * k..(i + 1) * k].iter().map(|x| x.to_string()))
                }
                AttributeData::Int(v) => {
                    fields.extend(v[i * k..(i + 1) * k].iter().map(|x| x.to_string()))
                }
            }
        }
        writeln!(out, "{}", fields.join(","))?;
    }
    Ok(())
}
