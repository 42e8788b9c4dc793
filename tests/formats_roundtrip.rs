//! Every reader against files built here, byte by byte or with the
//! project's own writers: values must come back exactly.
//!
//! No binary fixture is checked in: each file is built at test time in a
//! temporary folder.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};

use base64::Engine;
use glam::Vec3;
use kanagawa::formats::{
    self, Attribute, AttributeData, Format, RawFrame, ReadErrorKind, bgeo, ply, text, vtk_legacy,
};

// ---------------------------------------------------------------------------
// Helpers

/// A frame of `n` particles with position, int id, float×3 velocity and
/// float density, with values that are not round numbers.
fn sample_frame(format: Format, n: usize) -> RawFrame {
    let mut rng = common::Rng::new(42);
    let positions: Vec<Vec3> = (0..n)
        .map(|i| {
            Vec3::new(
                0.05 * (i % 5) as f32 + rng.range(-0.01, 0.01),
                0.05 * (i / 5 % 5) as f32 + rng.range(-0.01, 0.01),
                0.05 * (i / 25) as f32 - 1.5 + rng.range(-0.01, 0.01),
            )
        })
        .collect();
    let ids: Vec<i64> = (0..n as i64).map(|i| 1000 + 7 * i - 3 * (i % 2)).collect();
    let velocity: Vec<f32> = (0..3 * n).map(|_| rng.range(-3.0, 3.0)).collect();
    let density: Vec<f32> = (0..n).map(|_| rng.range(950.0, 1050.0)).collect();
    RawFrame {
        format,
        positions,
        attributes: vec![
            Attribute::int("id", 1, ids),
            Attribute::float("velocity", 3, velocity),
            Attribute::float("density", 1, density),
        ],
    }
}

fn attr<'a>(frame: &'a RawFrame, name: &str) -> &'a Attribute {
    frame.attribute(&[name]).unwrap_or_else(|| {
        panic!(
            "no attribute `{name}`; have {:?}",
            frame.attributes.iter().map(|a| &a.name).collect::<Vec<_>>()
        )
    })
}

fn floats(frame: &RawFrame, name: &str) -> Vec<f32> {
    match &attr(frame, name).data {
        AttributeData::Float(v) => v.clone(),
        AttributeData::Int(v) => panic!("`{name}` is int: {v:?}"),
    }
}

fn ints(frame: &RawFrame, name: &str) -> Vec<i64> {
    match &attr(frame, name).data {
        AttributeData::Int(v) => v.clone(),
        AttributeData::Float(v) => panic!("`{name}` is float: {v:?}"),
    }
}

/// Same particles and the same attributes (by name), whatever their order.
fn assert_same_particles(read: &RawFrame, expected: &RawFrame) {
    assert_eq!(read.positions, expected.positions, "positions");
    assert_eq!(
        read.attributes.len(),
        expected.attributes.len(),
        "attributes: {:?}",
        read.attributes.iter().map(|a| &a.name).collect::<Vec<_>>()
    );
    for a in &expected.attributes {
        let b = attr(read, &a.name);
        assert_eq!(b, a, "attribute `{}`", a.name);
    }
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn be_i32(b: &mut Vec<u8>, v: i32) {
    b.extend_from_slice(&v.to_be_bytes());
}
fn be_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_be_bytes());
}
fn be_f32(b: &mut Vec<u8>, v: f32) {
    b.extend_from_slice(&v.to_be_bytes());
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(bytes).unwrap();
    gz.finish().unwrap()
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn zlib(bytes: &[u8]) -> Vec<u8> {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(bytes).unwrap();
    z.finish().unwrap()
}

// ---------------------------------------------------------------------------
// BGEO

#[test]
fn bgeo_gzip_and_plain_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let frame = sample_frame(Format::Bgeo, 37);

    let mut gz = Vec::new();
    bgeo::write(&mut gz, &frame).unwrap();
    assert!(bgeo::is_gzip(&gz), "bgeo::write compresses");
    let path = write_file(dir.path(), "ParticleData_Fluid_1.bgeo", &gz);
    assert_eq!(formats::read_file(&path).unwrap(), frame);

    let plain = bgeo::encode_plain(&frame);
    assert!(plain.starts_with(b"BgeoV"));
    assert_eq!(
        formats::parse_bytes(Path::new("plain.bgeo"), &plain).unwrap(),
        frame
    );
    let path = write_file(dir.path(), "plain.bgeo", &plain);
    assert_eq!(formats::read_file(&path).unwrap(), frame);
    // Decompressing the writer's output gives exactly the plain encoding.
    assert_eq!(bgeo::gunzip(&gz).unwrap(), plain);
}

#[test]
fn bgeo_empty_frame_round_trips() {
    let frame = RawFrame {
        format: Format::Bgeo,
        positions: Vec::new(),
        attributes: vec![
            Attribute::int("id", 1, Vec::new()),
            Attribute::float("velocity", 3, Vec::new()),
        ],
    };
    let mut gz = Vec::new();
    bgeo::write(&mut gz, &frame).unwrap();
    assert_eq!(
        formats::parse_bytes(Path::new("empty.bgeo"), &gz).unwrap(),
        frame
    );
}

/// partio's layout for an indexed string (type 4): i32 string count, that
/// many u16-length strings and no defaults in the header; `count` i32
/// indices per point record.
#[test]
fn bgeo_indexed_string_before_a_float_is_skipped() {
    let positions = [
        Vec3::new(0.5, -1.25, 2.0),
        Vec3::new(3.0, 0.125, -4.5),
        Vec3::new(1e-3, 7.0, 0.0),
    ];
    let density = [998.5f32, 1001.25, 1000.0];
    let velocity = [[0.1f32, 0.2, 0.3], [-1.0, -2.0, -3.0], [4.5, 5.5, 6.5]];
    let ids = [11i32, 7, 42];
    let mut b = Vec::new();
    b.extend_from_slice(b"Bgeo");
    b.push(b'V');
    // version, points, prims, point groups, prim groups, point attributes,
    // vertex attributes, prim attributes, detail attributes
    for v in [5, 3, 0, 0, 0, 4, 0, 0, 0] {
        be_i32(&mut b, v);
    }
    // `material`: indexed string, 1 component, 2 strings.
    be_u16(&mut b, 8);
    b.extend_from_slice(b"material");
    be_u16(&mut b, 1);
    be_i32(&mut b, 4);
    be_i32(&mut b, 2);
    be_u16(&mut b, 5);
    b.extend_from_slice(b"water");
    be_u16(&mut b, 4);
    b.extend_from_slice(b"foam");
    // `density`: float, 1 component, default 0.
    be_u16(&mut b, 7);
    b.extend_from_slice(b"density");
    be_u16(&mut b, 1);
    be_i32(&mut b, 0);
    be_f32(&mut b, 0.0);
    // `velocity`: vector, 3 components.
    be_u16(&mut b, 8);
    b.extend_from_slice(b"velocity");
    be_u16(&mut b, 3);
    be_i32(&mut b, 5);
    for _ in 0..3 {
        be_f32(&mut b, 0.0);
    }
    // `id`: int, 1 component.
    be_u16(&mut b, 2);
    b.extend_from_slice(b"id");
    be_u16(&mut b, 1);
    be_i32(&mut b, 1);
    be_i32(&mut b, -1);
    for i in 0..3 {
        let p = positions[i];
        for v in [p.x, p.y, p.z, 1.0] {
            be_f32(&mut b, v);
        }
        be_i32(&mut b, (i % 2) as i32); // string index
        be_f32(&mut b, density[i]);
        for v in velocity[i] {
            be_f32(&mut b, v);
        }
        be_i32(&mut b, ids[i]);
    }
    b.extend_from_slice(&[0x00, 0xff]);

    for bytes in [b.clone(), gzip(&b)] {
        let frame = formats::parse_bytes(Path::new("strings.bgeo"), &bytes).unwrap();
        assert_eq!(frame.format, Format::Bgeo);
        assert_eq!(frame.positions, positions);
        let names: Vec<&str> = frame.attributes.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(
            names,
            ["density", "velocity", "id"],
            "the string is skipped"
        );
        assert_eq!(floats(&frame, "density"), density);
        assert_eq!(floats(&frame, "velocity"), velocity.concat());
        assert_eq!(ints(&frame, "id"), [11, 7, 42]);
    }
}

#[test]
fn newer_bgeo_magic_is_unsupported() {
    let mut bytes = vec![0x7f, 0x4e, 0x53, 0x4a];
    bytes.extend_from_slice(&[0x01, 0x02, 0x03, 0x04, 0x05, 0x06]);
    let path = Path::new("houdini/new_style.bgeo");
    let err = formats::parse_bytes(path, &bytes).unwrap_err();
    assert!(matches!(err.kind, ReadErrorKind::Unsupported(_)), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("unsupported"), "{message}");
    assert!(message.contains("houdini/new_style.bgeo"), "{message}");
    // Also when gzip-compressed, as Houdini writes `.bgeo.sc`/`.bgeo.gz`.
    let err = formats::parse_bytes(path, &gzip(&bytes)).unwrap_err();
    assert!(err.to_string().contains("unsupported"), "{err}");
}

// ---------------------------------------------------------------------------
// Legacy VTK

#[test]
fn vtk_binary_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let frame = sample_frame(Format::VtkLegacy, 29);
    let mut bytes = Vec::new();
    vtk_legacy::write(&mut bytes, &frame).unwrap();
    let path = write_file(dir.path(), "frame_0001.vtk", &bytes);
    let read = formats::read_file(&path).unwrap();
    assert_eq!(read, frame);
}

#[test]
fn vtk_ascii_unstructured_grid_with_double_points_scalars_vectors_and_field() {
    let text = "\
# vtk DataFile Version 3.0
written by hand
ASCII

DATASET UNSTRUCTURED_GRID
POINTS 3 double
0.5 1.25 -2.0
0.1 2.5 3.0e-2
-0.125 0 7.75
CELLS 3 6
1 0
1 1
1 2
CELL_TYPES 3
1
1
1
POINT_DATA 3
SCALARS density float 1
LOOKUP_TABLE default
1000.5 999.25
1001
VECTORS velocity float
0.1 0.2 0.3
-1 -2 -3
4.5 5.5 6.5
FIELD FieldData 2
id 1 3 int
10 11 12
pressure 2 3 double
1.5 2.5
3.5 4.5
5.5 6.5
";
    let frame = formats::parse_bytes(Path::new("grid.vtk"), text.as_bytes()).unwrap();
    assert_eq!(frame.format, Format::VtkLegacy);
    let as_f32 = |v: f64| v as f32;
    assert_eq!(
        frame.positions,
        [
            Vec3::new(0.5, 1.25, -2.0),
            Vec3::new(as_f32(0.1), 2.5, as_f32(3.0e-2)),
            Vec3::new(-0.125, 0.0, 7.75),
        ]
    );
    let names: Vec<(&str, usize)> = frame
        .attributes
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(
        names,
        [("density", 1), ("velocity", 3), ("id", 1), ("pressure", 2)]
    );
    assert_eq!(floats(&frame, "density"), [1000.5, 999.25, 1001.0]);
    assert_eq!(
        floats(&frame, "velocity"),
        [0.1, 0.2, 0.3, -1.0, -2.0, -3.0, 4.5, 5.5, 6.5]
    );
    assert_eq!(ints(&frame, "id"), [10, 11, 12]);
    assert_eq!(floats(&frame, "pressure"), [1.5, 2.5, 3.5, 4.5, 5.5, 6.5]);
}

#[test]
fn vtk_ascii_polydata_with_vertices() {
    let text = "\
# vtk DataFile Version 2.0
points as polydata
ASCII
DATASET POLYDATA
POINTS 4 float
0 0 0  1 0 0
0 1 0  0 0 1.5
VERTICES 4 8
1 0
1 1
1 2
1 3
POINT_DATA 4
SCALARS id int 1
LOOKUP_TABLE default
5 6 7 8
NORMALS n float
0 0 1 0 0 1 0 0 1 0 0 1
";
    let frame = formats::parse_bytes(Path::new("poly.vtk"), text.as_bytes()).unwrap();
    assert_eq!(
        frame.positions,
        [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(0.0, 0.0, 1.5)]
    );
    assert_eq!(ints(&frame, "id"), [5, 6, 7, 8]);
    assert_eq!(floats(&frame, "n"), [0.0, 0.0, 1.0].repeat(4));
}

#[test]
fn vtk_ascii_gzip_is_read() {
    let text = "# vtk DataFile Version 2.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n1 2 3 4 5 6\nVERTICES 1 3\n2 0 1\n";
    let frame = formats::parse_bytes(Path::new("x.vtk.gz"), &gzip(text.as_bytes())).unwrap();
    assert_eq!(frame.format, Format::VtkLegacy);
    assert_eq!(
        frame.positions,
        [Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)]
    );
}

// ---------------------------------------------------------------------------
// VTK XML

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum XmlEncoding {
    Ascii,
    /// Inline base64; `separate`: the header is encoded on its own, as VTK
    /// does for compressed data and some writers do for raw data.
    Binary {
        u64_header: bool,
        separate: bool,
    },
    /// Inline base64 of zlib blocks (vtkZLibDataCompressor).
    Zlib {
        u64_header: bool,
        block_size: usize,
    },
    AppendedRaw,
    AppendedBase64,
}

/// Little- or big-endian bytes of one array's values.
#[derive(Clone)]
enum Values {
    F32(Vec<f32>),
    F64(Vec<f64>),
    I32(Vec<i32>),
    I64(Vec<i64>),
}

impl Values {
    fn type_name(&self) -> &'static str {
        match self {
            Values::F32(_) => "Float32",
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::I64(_) => "Int64",
        }
    }
    fn bytes(&self, big: bool) -> Vec<u8> {
        macro_rules! enc {
            ($v:expr) => {
                $v.iter()
                    .flat_map(|x| {
                        if big {
                            x.to_be_bytes().to_vec()
                        } else {
                            x.to_le_bytes().to_vec()
                        }
                    })
                    .collect()
            };
        }
        match self {
            Values::F32(v) => enc!(v),
            Values::F64(v) => enc!(v),
            Values::I32(v) => enc!(v),
            Values::I64(v) => enc!(v),
        }
    }
    fn ascii(&self) -> String {
        let strings: Vec<String> = match self {
            Values::F32(v) => v.iter().map(|x| x.to_string()).collect(),
            Values::F64(v) => v.iter().map(|x| x.to_string()).collect(),
            Values::I32(v) => v.iter().map(|x| x.to_string()).collect(),
            Values::I64(v) => v.iter().map(|x| x.to_string()).collect(),
        };
        // Several values per line, as VTK writes them.
        strings
            .chunks(6)
            .map(|c| c.join(" "))
            .collect::<Vec<_>>()
            .join("\n          ")
    }
}

struct XmlWriter {
    encoding: XmlEncoding,
    big: bool,
    appended: Vec<u8>,
}

impl XmlWriter {
    fn header_bytes(&self, values: &[usize]) -> Vec<u8> {
        let u64_header = matches!(
            self.encoding,
            XmlEncoding::Binary {
                u64_header: true,
                ..
            } | XmlEncoding::Zlib {
                u64_header: true,
                ..
            }
        );
        values
            .iter()
            .flat_map(|&v| match (u64_header, self.big) {
                (true, false) => (v as u64).to_le_bytes().to_vec(),
                (true, true) => (v as u64).to_be_bytes().to_vec(),
                (false, false) => (v as u32).to_le_bytes().to_vec(),
                (false, true) => (v as u32).to_be_bytes().to_vec(),
            })
            .collect()
    }

    fn vtkfile_attributes(&self) -> String {
        let mut s = format!(
            "version=\"1.0\" byte_order=\"{}\"",
            if self.big {
                "BigEndian"
            } else {
                "LittleEndian"
            }
        );
        match self.encoding {
            XmlEncoding::Binary {
                u64_header: true, ..
            }
            | XmlEncoding::Zlib {
                u64_header: true, ..
            } => s.push_str(" header_type=\"UInt64\""),
            XmlEncoding::Binary { .. } | XmlEncoding::Zlib { .. } => {
                s.push_str(" header_type=\"UInt32\"")
            }
            _ => {}
        }
        if matches!(self.encoding, XmlEncoding::Zlib { .. }) {
            s.push_str(" compressor=\"vtkZLibDataCompressor\"");
        }
        s
    }

    /// One `<DataArray>` element holding `values`.
    fn array(&mut self, name: Option<&str>, components: usize, values: &Values) -> String {
        let name = name.map_or(String::new(), |n| format!(" Name=\"{n}\""));
        let head = format!(
            "<DataArray type=\"{}\"{name} NumberOfComponents=\"{components}\"",
            values.type_name()
        );
        let raw = values.bytes(self.big);
        match self.encoding {
            XmlEncoding::Ascii => {
                format!(
                    "{head} format=\"ascii\">\n          {}\n        </DataArray>",
                    values.ascii()
                )
            }
            XmlEncoding::Binary { separate, .. } => {
                let header = self.header_bytes(&[raw.len()]);
                let text = if separate {
                    b64(&header) + &b64(&raw)
                } else {
                    b64(&[header, raw].concat())
                };
                format!("{head} format=\"binary\">\n          {text}\n        </DataArray>")
            }
            XmlEncoding::Zlib { block_size, .. } => {
                let blocks: Vec<Vec<u8>> = raw.chunks(block_size).map(zlib).collect();
                let last = raw.len() % block_size;
                let mut header = vec![blocks.len(), block_size, last];
                header.extend(blocks.iter().map(Vec::len));
                let text = b64(&self.header_bytes(&header)) + &b64(&blocks.concat());
                format!("{head} format=\"binary\">{text}</DataArray>")
            }
            XmlEncoding::AppendedRaw => {
                let offset = self.appended.len();
                let header = self.header_bytes(&[raw.len()]);
                self.appended.extend(header);
                self.appended.extend(raw);
                format!("{head} format=\"appended\" offset=\"{offset}\"/>")
            }
            XmlEncoding::AppendedBase64 => {
                let offset = self.appended.len();
                let header = self.header_bytes(&[raw.len()]);
                self.appended
                    .extend(b64(&[header, raw].concat()).into_bytes());
                format!("{head} format=\"appended\" offset=\"{offset}\"/>")
            }
        }
    }

    fn appended_section(&self) -> Vec<u8> {
        match self.encoding {
            XmlEncoding::AppendedRaw => {
                let mut b = b"  <AppendedData encoding=\"raw\">\n   _".to_vec();
                b.extend_from_slice(&self.appended);
                b.extend_from_slice(b"\n  </AppendedData>\n");
                b
            }
            XmlEncoding::AppendedBase64 => {
                let mut b = b"  <AppendedData encoding=\"base64\">\n   _".to_vec();
                b.extend_from_slice(&self.appended);
                b.extend_from_slice(b"\n  </AppendedData>\n");
                b
            }
            _ => Vec::new(),
        }
    }
}

/// A `.vtu` of the sample frame: positions Float32, id Int64, velocity
/// Float32×3, density Float64, and vertex cells.
fn vtu_bytes(frame: &RawFrame, encoding: XmlEncoding, big: bool) -> Vec<u8> {
    let n = frame.len();
    let mut w = XmlWriter {
        encoding,
        big,
        appended: Vec::new(),
    };
    let points: Vec<f32> = frame
        .positions
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .collect();
    let ids = Values::I64(ints(frame, "id"));
    let velocity = Values::F32(floats(frame, "velocity"));
    let density = Values::F64(floats(frame, "density").iter().map(|&d| d as f64).collect());
    let point_data = [
        w.array(Some("id"), 1, &ids),
        w.array(Some("velocity"), 3, &velocity),
        w.array(Some("density"), 1, &density),
    ]
    .join("\n        ");
    let points = w.array(Some("Points"), 3, &Values::F32(points));
    let connectivity = w.array(
        Some("connectivity"),
        1,
        &Values::I32((0..n as i32).collect()),
    );
    let offsets = w.array(Some("offsets"), 1, &Values::I32((1..=n as i32).collect()));
    let types = w.array(Some("types"), 1, &Values::I32(vec![1; n]));
    let xml = format!(
        r#"<?xml version="1.0"?>
<!-- written by hand for kanagawa's tests -->
<VTKFile type="UnstructuredGrid" {}>
  <UnstructuredGrid>
    <FieldData>
      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">0.04</DataArray>
    </FieldData>
    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">
      <PointData Scalars="density" Vectors="velocity">
        {point_data}
      </PointData>
      <CellData>
      </CellData>
      <Points>
        {points}
      </Points>
      <Cells>
        {connectivity}
        {offsets}
        {types}
      </Cells>
    </Piece>
  </UnstructuredGrid>
"#,
        w.vtkfile_attributes()
    );
    let mut bytes = xml.into_bytes();
    bytes.extend(w.appended_section());
    bytes.extend_from_slice(b"</VTKFile>\n");
    bytes
}

#[test]
fn vtu_in_every_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let frame = sample_frame(Format::VtkXml, 23);
    let encodings = [
        (XmlEncoding::Ascii, false),
        (
            XmlEncoding::Binary {
                u64_header: false,
                separate: false,
            },
            false,
        ),
        (
            XmlEncoding::Binary {
                u64_header: false,
                separate: true,
            },
            false,
        ),
        (
            XmlEncoding::Binary {
                u64_header: true,
                separate: false,
            },
            false,
        ),
        (
            XmlEncoding::Binary {
                u64_header: true,
                separate: true,
            },
            false,
        ),
        (
            XmlEncoding::Binary {
                u64_header: false,
                separate: false,
            },
            true,
        ),
        // Block sizes: a partial last block, an exact multiple (last size 0),
        // and one block holding everything.
        (
            XmlEncoding::Zlib {
                u64_header: false,
                block_size: 40,
            },
            false,
        ),
        (
            XmlEncoding::Zlib {
                u64_header: false,
                block_size: 4,
            },
            false,
        ),
        (
            XmlEncoding::Zlib {
                u64_header: true,
                block_size: 1 << 15,
            },
            false,
        ),
        (
            XmlEncoding::Zlib {
                u64_header: false,
                block_size: 64,
            },
            true,
        ),
        (XmlEncoding::AppendedRaw, false),
        (XmlEncoding::AppendedRaw, true),
        (XmlEncoding::AppendedBase64, false),
    ];
    for (i, (encoding, big)) in encodings.into_iter().enumerate() {
        let bytes = vtu_bytes(&frame, encoding, big);
        let path = write_file(dir.path(), &format!("frame_{i}.vtu"), &bytes);
        let read = formats::read_file(&path)
            .unwrap_or_else(|e| panic!("{encoding:?} big-endian {big}: {e}"));
        assert_eq!(read.format, Format::VtkXml);
        assert_eq!(
            read.positions, frame.positions,
            "{encoding:?} big-endian {big}"
        );
        let names: Vec<&str> = read.attributes.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["id", "velocity", "density"], "{encoding:?}");
        assert_same_particles(&read, &frame);
    }
}

/// The header and the data of a zlib block are separate base64 encodings;
/// with three blocks the 24-byte header needs no padding, so the boundary
/// between the two is invisible.
#[test]
fn vtu_zlib_header_without_padding() {
    let frame = sample_frame(Format::VtkXml, 10);
    // 10 points × 12 bytes = 120 bytes in blocks of 48: 3 blocks.
    let bytes = vtu_bytes(
        &frame,
        XmlEncoding::Zlib {
            u64_header: false,
            block_size: 48,
        },
        false,
    );
    let read = formats::parse_bytes(Path::new("three_blocks.vtu"), &bytes).unwrap();
    assert_same_particles(&read, &frame);
}

#[test]
fn vtp_polydata_with_two_pieces() {
    // Piece 1 in ascii, piece 2 in inline binary (UInt32 headers).
    let mut xml = String::from(
        r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian" header_type="UInt32">
  <PolyData>
    <Piece NumberOfPoints="2" NumberOfVerts="2" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">
      <Points>
        <DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 2 3</DataArray>
      </Points>
      <PointData>
        <DataArray type="Float32" Name="velocity" NumberOfComponents="3" format="ascii">
          0.5 0.5 0.5
          -1 -1 -1
        </DataArray>
        <DataArray type="Int32" Name="id" format="ascii">100 101</DataArray>
      </PointData>
      <Verts>
        <DataArray type="Int32" Name="connectivity" format="ascii">0 1</DataArray>
        <DataArray type="Int32" Name="offsets" format="ascii">1 2</DataArray>
      </Verts>
    </Piece>
"#,
    );
    let binary = |raw: Vec<u8>| {
        let header = (raw.len() as u32).to_le_bytes();
        b64(&[header.to_vec(), raw].concat())
    };
    let points: Vec<u8> = [4.0f32, 5.0, 6.0, 7.0, 8.0, 9.0, -1.5, 2.5, 0.25]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let velocity: Vec<u8> = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let ids: Vec<u8> = [102i32, 103, 104]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    xml.push_str(&format!(
        r#"    <Piece NumberOfPoints="3" NumberOfVerts="3">
      <PointData>
        <DataArray type="Int32" Name="id" format="binary">{}</DataArray>
        <DataArray type="Float32" Name="velocity" NumberOfComponents="3" format="binary">{}</DataArray>
      </PointData>
      <Points>
        <DataArray type="Float32" NumberOfComponents="3" format="binary">{}</DataArray>
      </Points>
      <Verts>
        <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2</DataArray>
        <DataArray type="Int32" Name="offsets" format="ascii">1 2 3</DataArray>
      </Verts>
    </Piece>
  </PolyData>
</VTKFile>
"#,
        binary(ids),
        binary(velocity),
        binary(points)
    ));
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "particles.vtp", xml.as_bytes());
    let frame = formats::read_file(&path).unwrap();
    assert_eq!(frame.format, Format::VtkXml);
    assert_eq!(
        frame.positions,
        [
            Vec3::ZERO,
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(4.0, 5.0, 6.0),
            Vec3::new(7.0, 8.0, 9.0),
            Vec3::new(-1.5, 2.5, 0.25),
        ]
    );
    assert_eq!(ints(&frame, "id"), [100, 101, 102, 103, 104]);
    assert_eq!(
        floats(&frame, "velocity"),
        [
            0.5, 0.5, 0.5, -1.0, -1.0, -1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0
        ]
    );
}

// ---------------------------------------------------------------------------
// PLY

#[test]
fn ply_binary_little_endian_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let frame = sample_frame(Format::Ply, 31);
    let mut bytes = Vec::new();
    ply::write(&mut bytes, &frame).unwrap();
    assert!(bytes.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    let path = write_file(dir.path(), "f_0001.ply", &bytes);
    let read = formats::read_file(&path).unwrap();
    assert_eq!(read.format, Format::Ply);
    assert_same_particles(&read, &frame);
}

#[test]
fn ply_ascii_with_faces_after_the_vertices() {
    let text = "\
ply
format ascii 1.0
comment made by hand
element vertex 3
property float x
property float y
property float z
property float vx
property float vy
property float vz
property float density
property int id
element face 2
property list uchar int vertex_indices
end_header
0.5 1.5 -2 0.1 0.2 0.3 1000.5 7
1 2 3 -1 -2 -3 999 8
-4.25 0 0.125 0 0 0 1001.25 9
3 0 1 2
4 0 1 2 0
";
    let frame = formats::parse_bytes(Path::new("mesh.ply"), text.as_bytes()).unwrap();
    assert_eq!(frame.format, Format::Ply);
    assert_eq!(
        frame.positions,
        [
            Vec3::new(0.5, 1.5, -2.0),
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-4.25, 0.0, 0.125)
        ]
    );
    let names: Vec<(&str, usize)> = frame
        .attributes
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(names, [("velocity", 3), ("density", 1), ("id", 1)]);
    assert_eq!(
        floats(&frame, "velocity"),
        [0.1, 0.2, 0.3, -1.0, -2.0, -3.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(floats(&frame, "density"), [1000.5, 999.0, 1001.25]);
    assert_eq!(ints(&frame, "id"), [7, 8, 9]);
}

#[test]
fn ply_ascii_with_an_element_before_the_vertices() {
    let text = "\
ply
format ascii 1.0
element camera 2
property float view_px
property list uchar float extras
property int flags
element vertex 2
property double x
property double y
property float vx
property float vy
end_header
1.5 2 9 8 3
2.5 0 4
0.25 -0.5 3 4
10 20 -3 -4
";
    let frame = formats::parse_bytes(Path::new("cam.ply"), text.as_bytes()).unwrap();
    // No z: 2D positions with z = 0, and velocity with vz = 0.
    assert_eq!(
        frame.positions,
        [Vec3::new(0.25, -0.5, 0.0), Vec3::new(10.0, 20.0, 0.0)]
    );
    assert_eq!(floats(&frame, "velocity"), [3.0, 4.0, 0.0, -3.0, -4.0, 0.0]);
}

#[test]
fn ply_binary_big_endian_with_elements_before_and_after_the_vertices() {
    let mut b = b"ply\r\nformat binary_big_endian 1.0\r\n\
element material 2\r\n\
property uchar red\r\n\
property list uchar int indices\r\n\
property double shininess\r\n\
element vertex 3\r\n\
property float x\r\nproperty float y\r\nproperty float z\r\n\
property double vx\r\nproperty double vy\r\nproperty double vz\r\n\
property ushort id\r\nproperty float density\r\n\
element face 1\r\nproperty list uchar uint vertex_indices\r\n\
end_header\r\n"
        .to_vec();
    // material 0: red 200, list [1, 2], shininess 0.5
    b.push(200);
    b.push(2);
    b.extend_from_slice(&1i32.to_be_bytes());
    b.extend_from_slice(&2i32.to_be_bytes());
    b.extend_from_slice(&0.5f64.to_be_bytes());
    // material 1: red 10, empty list, shininess 2
    b.push(10);
    b.push(0);
    b.extend_from_slice(&2.0f64.to_be_bytes());
    let positions = [
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(-1.0, 1e-7, 3.5),
        Vec3::new(100.0, -200.0, 0.0),
    ];
    let velocity = [[0.5f64, -0.5, 1.0], [2.0, 3.0, 4.0], [-9.0, 8.0, -7.0]];
    let ids = [65535u16, 0, 12];
    let density = [1000.0f32, 998.0, 1002.5];
    for i in 0..3 {
        for v in positions[i].to_array() {
            b.extend_from_slice(&v.to_be_bytes());
        }
        for v in velocity[i] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        b.extend_from_slice(&ids[i].to_be_bytes());
        b.extend_from_slice(&density[i].to_be_bytes());
    }
    b.push(3);
    for i in 0u32..3 {
        b.extend_from_slice(&i.to_be_bytes());
    }
    let frame = formats::parse_bytes(Path::new("be.ply"), &b).unwrap();
    assert_eq!(frame.positions, positions);
    assert_eq!(
        floats(&frame, "velocity"),
        velocity
            .concat()
            .iter()
            .map(|&v| v as f32)
            .collect::<Vec<_>>()
    );
    assert_eq!(ints(&frame, "id"), [65535, 0, 12]);
    assert_eq!(floats(&frame, "density"), density);
}

// ---------------------------------------------------------------------------
// Text

#[test]
fn csv_with_a_header() {
    let text = "x,y,z,vx,vy,vz,id,density\n\
                0.5,1.5,-2,0.1,0.2,0.3,7,1000.5\n\
                1e-3, 2 , 3,-1,-2,-3,8,999\n\
                \n\
                # a comment in the middle\n\
                -4.25,0,0.125,0,0,0,9,1001.25\n";
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "particles.csv", text.as_bytes());
    let frame = formats::read_file(&path).unwrap();
    assert_eq!(frame.format, Format::Text);
    assert_eq!(
        frame.positions,
        [
            Vec3::new(0.5, 1.5, -2.0),
            Vec3::new(1e-3, 2.0, 3.0),
            Vec3::new(-4.25, 0.0, 0.125)
        ]
    );
    let names: Vec<(&str, usize)> = frame
        .attributes
        .iter()
        .map(|a| (a.name.as_str(), a.components))
        .collect();
    assert_eq!(names, [("velocity", 3), ("id", 1), ("density", 1)]);
    assert_eq!(
        floats(&frame, "velocity"),
        [0.1, 0.2, 0.3, -1.0, -2.0, -3.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(ints(&frame, "id"), [7, 8, 9]);
    assert_eq!(floats(&frame, "density"), [1000.5, 999.0, 1001.25]);
}

#[test]
fn whitespace_txt_with_a_comment_header() {
    let text = "# exported particles\n\
                # x y z mass\n\
                0.5\t1.5  -2  0.01\n\
                \t1 2 3 0.02\n";
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "particles.txt", text.as_bytes());
    let frame = formats::read_file(&path).unwrap();
    assert_eq!(frame.format, Format::Text);
    assert_eq!(
        frame.positions,
        [Vec3::new(0.5, 1.5, -2.0), Vec3::new(1.0, 2.0, 3.0)]
    );
    assert_eq!(floats(&frame, "mass"), [0.01, 0.02]);
}

#[test]
fn text_2d_without_z() {
    let text = "x;y;vx;vy\n1;2;0.5;-0.5\n3;4;1;2\n";
    let frame = formats::parse_bytes(Path::new("flat.csv"), text.as_bytes()).unwrap();
    assert_eq!(
        frame.positions,
        [Vec3::new(1.0, 2.0, 0.0), Vec3::new(3.0, 4.0, 0.0)]
    );
    assert_eq!(floats(&frame, "velocity"), [0.5, -0.5, 0.0, 1.0, 2.0, 0.0]);
}

#[test]
fn text_write_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let frame = sample_frame(Format::Text, 41);
    let mut bytes = Vec::new();
    text::write(&mut bytes, &frame).unwrap();
    assert!(bytes.starts_with(b"x,y,z,id,vx,vy,vz,density\n"));
    let path = write_file(dir.path(), "frame_7.csv", &bytes);
    let read = formats::read_file(&path).unwrap();
    assert_eq!(read.format, Format::Text);
    assert_same_particles(&read, &frame);
}

// ---------------------------------------------------------------------------
// Format detection

#[test]
fn content_wins_over_the_extension() {
    let dir = tempfile::tempdir().unwrap();
    let frame = sample_frame(Format::Bgeo, 8);
    let mut gz = Vec::new();
    bgeo::write(&mut gz, &frame).unwrap();

    // gzip BGEO and plain BGEO named .vtk
    let path = write_file(dir.path(), "really_bgeo.vtk", &gz);
    assert_eq!(formats::read_file(&path).unwrap(), frame);
    let path = write_file(dir.path(), "plain_bgeo.ply", &bgeo::encode_plain(&frame));
    assert_eq!(formats::read_file(&path).unwrap(), frame);

    // binary VTK named .bgeo
    let mut vtk = Vec::new();
    vtk_legacy::write(&mut vtk, &frame).unwrap();
    let path = write_file(dir.path(), "really_vtk.bgeo", &vtk);
    assert_eq!(formats::read_file(&path).unwrap().format, Format::VtkLegacy);

    // PLY named .csv
    let mut plyb = Vec::new();
    ply::write(&mut plyb, &frame).unwrap();
    let path = write_file(dir.path(), "really_ply.csv", &plyb);
    assert_eq!(formats::read_file(&path).unwrap().format, Format::Ply);

    // VTK XML named .txt
    let path = write_file(
        dir.path(),
        "really_vtu.txt",
        &vtu_bytes(&frame, XmlEncoding::AppendedRaw, false),
    );
    assert_eq!(formats::read_file(&path).unwrap().format, Format::VtkXml);

    // CSV named .bgeo, and with no extension at all
    let csv = b"x,y,z\n1,2,3\n";
    let path = write_file(dir.path(), "really_csv.bgeo", csv);
    assert_eq!(formats::read_file(&path).unwrap().format, Format::Text);
    let path = write_file(dir.path(), "particles", csv);
    assert_eq!(formats::read_file(&path).unwrap().format, Format::Text);
    assert_eq!(Format::detect(Path::new("a.bgeo"), csv), Some(Format::Text));

    // Text whose first 4 KiB end in the middle of a UTF-8 character.
    let mut long = b"x,y,z\n#".to_vec();
    long.extend("é".repeat(3000).into_bytes());
    long.extend_from_slice(b"\n1,2,3\n");
    assert_eq!(
        std::str::from_utf8(&long[..4096])
            .unwrap_err()
            .valid_up_to(),
        4095
    );
    let path = write_file(dir.path(), "accented", &long);
    let read = formats::read_file(&path).unwrap();
    assert_eq!(read.format, Format::Text);
    assert_eq!(read.positions, [Vec3::new(1.0, 2.0, 3.0)]);
}

#[test]
fn unknown_content_with_an_unknown_extension_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = common::Rng::new(7);
    let bytes: Vec<u8> = (0..256).map(|_| rng.next_u64() as u8).collect();
    for (name, content) in [
        ("mystery.bin", bytes.clone()),
        ("notes.md", b"just some words\nand more\n".to_vec()),
        // Non-UTF-8 bytes with no control characters are not text either.
        ("latin.bin", vec![0xe9u8; 64]),
    ] {
        let path = write_file(dir.path(), name, &content);
        let err = formats::read_file(&path).unwrap_err();
        assert!(
            matches!(err.kind, ReadErrorKind::UnknownFormat),
            "{name}: {err:?}"
        );
        let message = err.to_string();
        assert!(message.contains(name), "{message}");
        assert!(message.contains("not recognised"), "{message}");
    }
}
