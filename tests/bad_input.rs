//! Bad input: every error names the file and, where it applies, the frame,
//! the byte offset or line, and the field; nothing panics.

mod common;

use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use glam::Vec3;
use kanagawa::formats::{
    self, Attribute, AttributeData, Format, RawFrame, ReadError, ReadErrorKind, bgeo, ply,
    vtk_legacy,
};
use kanagawa::sequence::{Simulation, SimulationOptions};

// ---------------------------------------------------------------------------
// Helpers

const N: usize = 27;

/// Frame `k` of a small sequence: a 3×3×3 lattice moving along x, with id,
/// velocity and density.
fn good_frame(k: i64) -> RawFrame {
    let positions: Vec<Vec3> = (0..N)
        .map(|i| {
            Vec3::new((i % 3) as f32, (i / 3 % 3) as f32, (i / 9) as f32) * 0.1
                + Vec3::new(0.01 * k as f32, 0.0, 0.0)
        })
        .collect();
    RawFrame {
        format: Format::Bgeo,
        positions,
        attributes: vec![
            Attribute::int("id", 1, (0..N as i64).map(|i| 100 + i).collect()),
            Attribute::float("velocity", 3, [0.25, 0.0, 0.0].repeat(N)),
            Attribute::float("density", 1, vec![1000.0; N]),
        ],
    }
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(bytes).unwrap();
    gz.finish().unwrap()
}

fn gunzip(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(bytes), &mut out).unwrap();
    out
}

fn bgeo_plain(frame: &RawFrame) -> Vec<u8> {
    bgeo::encode_plain(frame)
}

fn bgeo_gzip(frame: &RawFrame) -> Vec<u8> {
    let mut out = Vec::new();
    bgeo::write(&mut out, frame).unwrap();
    out
}

fn vtk_binary(frame: &RawFrame) -> Vec<u8> {
    let mut out = Vec::new();
    vtk_legacy::write(&mut out, frame).unwrap();
    out
}

fn ply_binary(frame: &RawFrame) -> Vec<u8> {
    let mut out = Vec::new();
    ply::write(&mut out, frame).unwrap();
    out
}

fn csv(frame: &RawFrame) -> Vec<u8> {
    let mut out = Vec::new();
    formats::text::write(&mut out, frame).unwrap();
    out
}

fn find(haystack: &[u8], needle: &[u8]) -> usize {
    haystack
        .windows(needle.len())
        .position(|w| w == needle)
        .unwrap_or_else(|| panic!("{:?} not found", String::from_utf8_lossy(needle)))
}

fn replace(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let at = find(bytes, from.as_bytes());
    [&bytes[..at], to.as_bytes(), &bytes[at + from.len()..]].concat()
}

/// A temporary folder with frames 1..=5 named `name_pattern` (`{}` is the
/// frame number), written by `encode`, where frame 3 holds `bad` instead.
struct Sequence {
    dir: tempfile::TempDir,
    bad_path: PathBuf,
}

fn sequence(name_pattern: &str, encode: fn(&RawFrame) -> Vec<u8>, bad: &[u8]) -> Sequence {
    let dir = tempfile::tempdir().unwrap();
    let mut bad_path = PathBuf::new();
    for k in 1..=5 {
        let path = dir.path().join(name_pattern.replace("{}", &k.to_string()));
        if k == 3 {
            std::fs::write(&path, bad).unwrap();
            bad_path = path;
        } else {
            std::fs::write(&path, encode(&good_frame(k))).unwrap();
        }
    }
    Sequence { dir, bad_path }
}

impl Sequence {
    fn open(&self) -> Simulation {
        let sim = Simulation::open(self.dir.path(), SimulationOptions::default())
            .unwrap_or_else(|e| panic!("frames 1 and 2 are good: {e}"));
        assert_eq!(sim.len(), 5);
        assert_eq!(sim.path(2), Some(self.bad_path.as_path()));
        sim
    }
    /// The error reading frame 3 (index 2); frames 2 and 4 still read.
    fn frame_3_error(&self) -> ReadError {
        let sim = self.open();
        sim.frame(1).unwrap();
        sim.frame(3).unwrap();
        let err = sim.frame(2).expect_err("frame 3 is bad");
        assert_eq!(err.frame, Some(3));
        // Asking again gives the same error, not a cached frame.
        assert_eq!(sim.frame(2).unwrap_err().to_string(), err.to_string());
        err
    }
}

/// Asserts that `message` contains every one of `parts`.
#[track_caller]
fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(
            message.contains(part),
            "the message does not mention {part:?}:\n{message}"
        );
    }
}

fn path_str(path: &Path) -> String {
    path.display().to_string()
}

// ---------------------------------------------------------------------------
// Truncated files

#[test]
fn truncated_plain_bgeo_in_the_point_records() {
    let full = bgeo_plain(&good_frame(3));
    let header_len = full.len() - 2 - N * 4 * 9; // 9 words per point
    let cut = &full[..header_len + 13 * 36 + 10]; // 13 complete points
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_plain, cut);
    let err = seq.frame_3_error();
    let message = err.to_string();
    assert!(
        matches!(err.kind, ReadErrorKind::CountMismatch { .. }),
        "{err:?}"
    );
    assert_mentions(
        &message,
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {}", header_len + 13 * 36),
            "points",
            "27",
            "13",
        ],
    );
}

#[test]
fn truncated_plain_bgeo_in_the_header() {
    let full = bgeo_plain(&good_frame(3));
    // Inside the name of the second attribute (`velocity`).
    let at = find(&full, b"velocity");
    let cut = &full[..at + 3];
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_plain, cut);
    let err = seq.frame_3_error();
    assert!(
        matches!(err.kind, ReadErrorKind::Truncated { .. }),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {at}"),
            "ends early",
            "point attribute 1",
        ],
    );
}

#[test]
fn truncated_gzip_bgeo() {
    let full = bgeo_gzip(&good_frame(3));
    for cut in [full.len() / 2, full.len() - 4, 12] {
        let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &full[..cut]);
        let err = seq.frame_3_error();
        assert_mentions(
            &err.to_string(),
            &[&path_str(&seq.bad_path), "frame 3", "gzip", "at byte"],
        );
    }
}

/// A stream that inflates beyond the limit is refused with a clear error
/// instead of filling memory (the real limit is 4 GiB; a small one here).
#[test]
fn a_gzip_bomb_is_refused() {
    let bomb = gzip(&vec![0u8; 1 << 20]);
    assert!(bomb.len() < 4096, "a megabyte of zeros compresses well");
    let err = bgeo::gunzip_limited(&bomb, 64 << 10)
        .unwrap_err()
        .in_file("bomb.bgeo.gz")
        .to_string();
    assert_mentions(
        &err,
        &["bomb.bgeo.gz", "gzip", "more than 65536 bytes", "refused"],
    );
    // Within the limit the same stream inflates.
    assert_eq!(bgeo::gunzip_limited(&bomb, 2 << 20).unwrap().len(), 1 << 20);
    // Exactly at the limit is allowed.
    assert_eq!(bgeo::gunzip_limited(&bomb, 1 << 20).unwrap().len(), 1 << 20);
}

#[test]
fn truncated_binary_vtk() {
    let full = vtk_binary(&good_frame(3));
    // Inside the POINTS block.
    let points_at = find(&full, b"POINTS 27 float\n") + "POINTS 27 float\n".len();
    let seq = sequence("frame_{}.vtk", vtk_binary, &full[..points_at + 100]);
    let err = seq.frame_3_error();
    assert!(
        matches!(err.kind, ReadErrorKind::Truncated { .. }),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {points_at}"),
            "ends early",
            "POINTS",
        ],
    );
    // Inside the last FIELD array.
    let density_at = find(&full, b"density 1 27 float\n") + "density 1 27 float\n".len();
    let seq = sequence("frame_{}.vtk", vtk_binary, &full[..density_at + 7]);
    let err = seq.frame_3_error();
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {density_at}"),
            "ends early",
            "density",
        ],
    );
}

// ---------------------------------------------------------------------------
// Wrong magic

#[test]
fn bgeo_of_random_bytes_or_text_has_the_wrong_magic() {
    let mut rng = common::Rng::new(3);
    let random: Vec<u8> = (0..300).map(|_| rng.next_u64() as u8).collect();
    for bad in [random, b"hello, this is not geometry\n".to_vec()] {
        let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &bad);
        let err = seq.frame_3_error();
        assert!(
            matches!(err.kind, ReadErrorKind::BadMagic { .. }),
            "{err:?}"
        );
        assert_mentions(
            &err.to_string(),
            &[&path_str(&seq.bad_path), "frame 3", "at byte 0", "BGEO"],
        );
    }
}

#[test]
fn vtk_and_ply_of_random_bytes_have_the_wrong_magic() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = common::Rng::new(4);
    let random: Vec<u8> = (0..300).map(|_| rng.next_u64() as u8).collect();
    for (name, expected) in [("x.vtk", "legacy VTK"), ("x.ply", "PLY")] {
        let path = dir.path().join(name);
        std::fs::write(&path, &random).unwrap();
        let err = formats::read_file(&path).unwrap_err();
        assert!(
            matches!(err.kind, ReadErrorKind::BadMagic { .. }),
            "{err:?}"
        );
        assert_mentions(&err.to_string(), &[&path_str(&path), "at byte 0", expected]);
    }
}

#[test]
fn empty_file() {
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, b"");
    let err = seq.frame_3_error();
    assert_mentions(
        &err.to_string(),
        &[&path_str(&seq.bad_path), "frame 3", "empty"],
    );
}

// ---------------------------------------------------------------------------
// Counts that do not match the data

/// The BGEO point count is the second i32 after "BgeoV".
fn with_bgeo_point_count(bytes: &[u8], n: i32) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[9..13].copy_from_slice(&n.to_be_bytes());
    b
}

#[test]
fn bgeo_header_declares_more_points_than_it_holds() {
    let full = bgeo_plain(&good_frame(3));
    let bad = with_bgeo_point_count(&full, N as i32 + 1);
    let points_at = full.len() - 2 - N * 36;
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_plain, &bad);
    let err = seq.frame_3_error();
    assert!(
        matches!(
            err.kind,
            ReadErrorKind::CountMismatch {
                declared: 28,
                found: 27,
                ..
            }
        ),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {}", points_at + N * 36),
            "points",
            "declares 28",
            "holds 27",
        ],
    );
    // The same inside gzip.
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &gzip(&bad));
    assert_mentions(
        &seq.frame_3_error().to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            "declares 28",
            "holds 27",
        ],
    );
}

#[test]
fn bgeo_header_declares_fewer_points_than_it_holds() {
    let full = bgeo_plain(&good_frame(3));
    let bad = with_bgeo_point_count(&full, N as i32 - 2);
    let points_at = full.len() - 2 - N * 36;
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_plain, &bad);
    let err = seq.frame_3_error();
    assert!(
        matches!(
            err.kind,
            ReadErrorKind::CountMismatch {
                declared: 25,
                found: 27,
                ..
            }
        ),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {}", points_at + 25 * 36),
            "points",
            "declares 25",
            "holds 27",
        ],
    );
}

#[test]
fn bgeo_negative_point_count() {
    let bad = with_bgeo_point_count(&bgeo_plain(&good_frame(3)), -5);
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_plain, &bad);
    assert_mentions(
        &seq.frame_3_error().to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            "at byte 9",
            "point count",
            "negative",
        ],
    );
}

#[test]
fn vtk_point_data_count_differs_from_the_points() {
    // ASCII: the error names the line.
    let text = "# vtk DataFile Version 3.0\n\
                three points\n\
                ASCII\n\
                DATASET UNSTRUCTURED_GRID\n\
                POINTS 3 float\n\
                0 0 0 1 0 0 0 1 0\n\
                CELLS 0 0\n\
                CELL_TYPES 0\n\
                POINT_DATA 4\n\
                SCALARS density float 1\n\
                LOOKUP_TABLE default\n\
                1 2 3 4\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ascii.vtk");
    std::fs::write(&path, text).unwrap();
    let err = formats::read_file(&path).unwrap_err();
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&path),
            "at line 9",
            "POINT_DATA",
            "declares 4",
            "holds 3",
        ],
    );

    // BINARY, in a sequence: the error names the frame and the byte.
    let good = vtk_binary(&good_frame(3));
    let bad = replace(&good, "POINT_DATA 27", "POINT_DATA 26");
    let at = find(&bad, b"POINT_DATA 26");
    let seq = sequence("frame_{}.vtk", vtk_binary, &bad);
    let err = seq.frame_3_error();
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {at}"),
            "POINT_DATA",
            "declares 26",
            "holds 27",
        ],
    );
}

#[test]
fn vtk_field_array_tuple_count_differs() {
    let good = vtk_binary(&good_frame(3));
    let bad = replace(&good, "density 1 27 float", "density 1 26 float");
    let at = find(&bad, b"density 1 26 float");
    let seq = sequence("frame_{}.vtk", vtk_binary, &bad);
    assert_mentions(
        &seq.frame_3_error().to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {at}"),
            "density",
        ],
    );
}

#[test]
fn csv_line_with_a_missing_column() {
    let good = csv(&good_frame(3));
    let text = String::from_utf8(good).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Line 6 (the fifth particle) loses its last column.
    let (kept, _) = lines[5].rsplit_once(',').unwrap();
    lines[5] = kept.to_string();
    let bad = lines.join("\n") + "\n";
    let seq = sequence("frame_{}.csv", csv, bad.as_bytes());
    let err = seq.frame_3_error();
    assert!(
        matches!(
            err.kind,
            ReadErrorKind::CountMismatch {
                declared: 8,
                found: 7,
                ..
            }
        ),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[&path_str(&seq.bad_path), "frame 3", "at line 6", "columns"],
    );
}

#[test]
fn csv_value_that_is_not_a_number() {
    let text = "x,y,z,id\n1,2,3,1\n4,5,six,2\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.csv");
    std::fs::write(&path, text).unwrap();
    let err = formats::read_file(&path).unwrap_err();
    assert_mentions(
        &err.to_string(),
        &[&path_str(&path), "at line 3", "column `z`", "six"],
    );
}

#[test]
fn ply_with_fewer_vertices_than_declared() {
    // Binary: the header says 28 vertices, the body holds 27.
    let good = ply_binary(&good_frame(3));
    let bad = replace(&good, "element vertex 27", "element vertex 28");
    let seq = sequence("f_{}.ply", ply_binary, &bad);
    let err = seq.frame_3_error();
    assert!(
        matches!(
            err.kind,
            ReadErrorKind::CountMismatch {
                declared: 28,
                found: 27,
                ..
            }
        ),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            &format!("at byte {}", bad.len()),
            "vertices",
        ],
    );

    // ASCII: the error names the line after the last vertex.
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                end_header\n1 2\n3 4\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.ply");
    std::fs::write(&path, text).unwrap();
    let err = formats::read_file(&path).unwrap_err();
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&path),
            "at line 9",
            "vertices",
            "declares 3",
            "holds 2",
        ],
    );
}

#[test]
fn ply_ascii_bad_value_names_its_line() {
    let text = "ply\nformat ascii 1.0\ncomment two lines of header comments\ncomment more\n\
                element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                end_header\n1 2 3\n4 five 6\n7 8 9\n";
    // Line 10 is the first vertex, line 11 the bad one.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_value.ply");
    std::fs::write(&path, text).unwrap();
    let err = formats::read_file(&path).unwrap_err();
    assert_mentions(
        &err.to_string(),
        &[&path_str(&path), "at line 11", "y: `five`"],
    );
}

/// Counts far beyond what the file holds are errors, not attempts to
/// reserve terabytes (which abort the process rather than panic).
#[test]
fn absurd_counts_are_errors_not_crashes() {
    let dir = tempfile::tempdir().unwrap();
    let frame = good_frame(1);
    let mut cases: Vec<(&str, Vec<u8>, String)> = Vec::new();

    // BGEO: 2^31 - 1 point attributes.
    let mut b = bgeo_plain(&frame);
    b[25..29].copy_from_slice(&i32::MAX.to_be_bytes());
    cases.push(("attributes.bgeo", b, "at byte".into()));

    // Legacy VTK, binary and ASCII.
    let vtk = replace(&vtk_binary(&frame), "POINTS 27", "POINTS 99999999999");
    let at = find(&vtk, b"POINTS") + "POINTS 99999999999 float\n".len();
    cases.push(("points.vtk", vtk, format!("at byte {at}")));
    let vtk = replace(
        &vtk_binary(&frame),
        "velocity 3 27",
        "velocity 99999999999 99999999999",
    );
    let at = find(&vtk, b"velocity 9");
    cases.push(("field.vtk", vtk, format!("at byte {at}")));
    let ascii =
        "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 99999999999 float\n0 0 0\n";
    cases.push(("ascii.vtk", ascii.into(), "at line 7".into()));

    // PLY.
    let ply = replace(
        &ply_binary(&frame),
        "element vertex 27",
        "element vertex 99999999999",
    );
    cases.push(("vertices.ply", ply, "at byte".into()));

    // PLY elements without properties hold no bytes, whatever their count.
    let ply = "ply\nformat ascii 1.0\nelement foo 999999999999\nelement vertex 99999999999\n\
               end_header\n";
    cases.push(("no_properties.ply", ply.into(), "at line 4".into()));

    // VTK XML: NumberOfPoints, NumberOfComponents, zlib block headers.
    let xml = |points: &str, components: &str, data: &str| {
        format!(
            "<VTKFile type=\"UnstructuredGrid\" compressor=\"vtkZLibDataCompressor\">\
             <UnstructuredGrid><Piece NumberOfPoints=\"{points}\"><Points>\
             <DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0</DataArray>\
             </Points><PointData><DataArray type=\"Float32\" Name=\"a\" \
             NumberOfComponents=\"{components}\" format=\"binary\">{data}</DataArray>\
             </PointData></Piece></UnstructuredGrid></VTKFile>"
        )
        .into_bytes()
    };
    let huge_blocks = {
        use base64::Engine;
        let header: Vec<u8> = [u32::MAX, u32::MAX, 7, 12]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        base64::engine::general_purpose::STANDARD.encode(header)
    };
    cases.push((
        "points.vtu",
        xml("99999999999999", "1", &huge_blocks),
        "at byte".into(),
    ));
    cases.push((
        "components.vtu",
        xml("1", "99999999999999999", &huge_blocks),
        "at byte".into(),
    ));
    cases.push(("blocks.vtu", xml("1", "1", &huge_blocks), "at byte".into()));

    for (name, bytes, location) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = formats::read_file(&path).unwrap_err();
        assert_mentions(&err.to_string(), &[&path_str(&path), &location]);
    }
    let ply = "ply\nformat ascii 1.0\nelement foo 999999999999\nelement vertex 2\n\
               property float x\nproperty float y\nend_header\n1 2\n3 4\n";
    let frame = formats::parse_bytes(Path::new("empty_elements.ply"), ply.as_bytes()).unwrap();
    assert_eq!(frame.len(), 2);
}

// ---------------------------------------------------------------------------
// Values that are not finite, duplicate ids

fn bad_frame(edit: impl FnOnce(&mut RawFrame)) -> Vec<u8> {
    let mut frame = good_frame(3);
    edit(&mut frame);
    bgeo_gzip(&frame)
}

fn float_attribute<'a>(frame: &'a mut RawFrame, name: &str) -> &'a mut Vec<f32> {
    let a = frame
        .attributes
        .iter_mut()
        .find(|a| a.name == name)
        .unwrap();
    match &mut a.data {
        AttributeData::Float(v) => v,
        AttributeData::Int(_) => unreachable!(),
    }
}

#[test]
fn nan_position() {
    let bad = bad_frame(|f| f.positions[7].y = f32::NAN);
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &bad);
    let err = seq.frame_3_error();
    assert!(
        matches!(err.kind, ReadErrorKind::NonFinite { particle: 7, .. }),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            "field `position`",
            "particle 7",
            "NaN",
        ],
    );
}

#[test]
fn infinite_position() {
    for (value, shown) in [(f32::INFINITY, "inf"), (f32::NEG_INFINITY, "-inf")] {
        let bad = bad_frame(|f| f.positions[26].z = value);
        let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &bad);
        let err = seq.frame_3_error();
        assert_mentions(
            &err.to_string(),
            &[
                &path_str(&seq.bad_path),
                "frame 3",
                "field `position`",
                "particle 26",
                shown,
            ],
        );
    }
}

#[test]
fn non_finite_position_in_the_first_frame() {
    // Opening reads the first frame; its error names frame 1.
    let dir = tempfile::tempdir().unwrap();
    for k in 1..=3 {
        let mut frame = good_frame(k);
        if k == 1 {
            frame.positions[4].x = f32::NAN;
        }
        std::fs::write(
            dir.path().join(format!("ParticleData_Fluid_{k}.bgeo")),
            bgeo_gzip(&frame),
        )
        .unwrap();
    }
    let first = dir.path().join("ParticleData_Fluid_1.bgeo");
    // With the radius estimated from the first frame ...
    let err = Simulation::open(dir.path(), SimulationOptions::default())
        .err()
        .expect("frame 1 is bad");
    assert_mentions(
        &err.to_string(),
        &[&path_str(&first), "frame 1", "`position`", "particle 4"],
    );
    // ... and with the radius given, when frame 1 is read.
    let options = SimulationOptions {
        radius: Some(0.05),
        ..SimulationOptions::default()
    };
    let message = match Simulation::open(dir.path(), options) {
        Ok(sim) => sim.frame(0).unwrap_err().to_string(),
        Err(e) => e.to_string(),
    };
    assert_mentions(
        &message,
        &[&path_str(&first), "frame 1", "`position`", "particle 4"],
    );
}

#[test]
fn nan_velocity() {
    let bad = bad_frame(|f| float_attribute(f, "velocity")[3 * 11 + 2] = f32::NAN);
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &bad);
    let err = seq.frame_3_error();
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            "field `velocity`",
            "particle 11",
            "NaN",
        ],
    );
}

#[test]
fn nan_density() {
    let bad = bad_frame(|f| float_attribute(f, "density")[0] = f32::NAN);
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &bad);
    assert_mentions(
        &seq.frame_3_error().to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            "field `density`",
            "particle 0",
        ],
    );
}

#[test]
fn duplicate_ids() {
    let bad = bad_frame(|f| {
        let a = f.attributes.iter_mut().find(|a| a.name == "id").unwrap();
        if let AttributeData::Int(ids) = &mut a.data {
            ids[20] = ids[5]; // id 105
        }
    });
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_gzip, &bad);
    let err = seq.frame_3_error();
    assert!(
        matches!(
            err.kind,
            ReadErrorKind::DuplicateId {
                id: 105,
                first: 5,
                second: 20
            }
        ),
        "{err:?}"
    );
    assert_mentions(
        &err.to_string(),
        &[
            &path_str(&seq.bad_path),
            "frame 3",
            "duplicate",
            "id 105",
            "particles 5 and 20",
        ],
    );
}

#[test]
fn float_ids_that_are_not_integers() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("float_ids.vtk");
    let text = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n\
                0 0 0 1 1 1\nPOINT_DATA 2\nSCALARS id float 1\nLOOKUP_TABLE default\n1 2.5\n";
    std::fs::write(&path, text).unwrap();
    let options = SimulationOptions {
        radius: Some(0.1),
        ..SimulationOptions::default()
    };
    let sim = Simulation::open(&path, options).unwrap();
    assert_mentions(
        &sim.frame(0).unwrap_err().to_string(),
        &[&path_str(&path), "frame 0", "`id`", "particle 1", "2.5"],
    );
}

// ---------------------------------------------------------------------------
// Inputs that are not there

#[test]
fn empty_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("README.md"), "no frames here").unwrap();
    let err = Simulation::open(dir.path(), SimulationOptions::default())
        .err()
        .expect("no frames");
    assert!(matches!(err.kind, ReadErrorKind::EmptyFolder), "{err:?}");
    assert_mentions(
        &err.to_string(),
        &[&path_str(dir.path()), "no particle files"],
    );
}

#[test]
fn pattern_that_matches_nothing() {
    let seq = sequence(
        "ParticleData_Fluid_{}.bgeo",
        bgeo_gzip,
        &bgeo_gzip(&good_frame(3)),
    );
    for pattern in [
        "ParticleData_Boundary_{}.bgeo",
        "ParticleData_Fluid_####.bgeo",
        "frame_%04d.vtk",
    ] {
        let input = seq.dir.path().join(pattern);
        let err = Simulation::open(&input, SimulationOptions::default())
            .err()
            .expect("nothing matches");
        assert!(matches!(err.kind, ReadErrorKind::NoMatch), "{err:?}");
        assert_mentions(&err.to_string(), &[&path_str(&input), "no file matches"]);
    }
    // The pattern that does match opens.
    let input = seq.dir.path().join("ParticleData_Fluid_{}.bgeo");
    assert_eq!(
        Simulation::open(&input, SimulationOptions::default())
            .unwrap()
            .len(),
        5
    );
}

#[test]
fn path_that_does_not_exist() {
    let dir = tempfile::tempdir().unwrap();
    for input in [
        dir.path().join("missing.bgeo"),
        dir.path().join("no_such_folder"),
    ] {
        let err = Simulation::open(&input, SimulationOptions::default())
            .err()
            .expect("missing");
        assert!(matches!(err.kind, ReadErrorKind::Io(_)), "{err:?}");
        assert_mentions(&err.to_string(), &[&path_str(&input)]);
        let err = formats::read_file(&input).unwrap_err();
        assert_mentions(&err.to_string(), &[&path_str(&input), "cannot read"]);
    }
    // A pattern in a folder that does not exist names that folder.
    let input = dir.path().join("nowhere/frame_{}.vtk");
    let err = Simulation::open(&input, SimulationOptions::default())
        .err()
        .expect("missing");
    assert_mentions(&err.to_string(), &[&path_str(&dir.path().join("nowhere"))]);
}

#[test]
fn frame_removed_after_opening() {
    let seq = sequence(
        "ParticleData_Fluid_{}.bgeo",
        bgeo_gzip,
        &bgeo_gzip(&good_frame(3)),
    );
    let sim = seq.open();
    std::fs::remove_file(&seq.bad_path).unwrap();
    let err = sim.frame(2).unwrap_err();
    assert!(matches!(err.kind, ReadErrorKind::Io(_)), "{err:?}");
    assert_mentions(
        &err.to_string(),
        &[&path_str(&seq.bad_path), "frame 3", "cannot read"],
    );
}

#[test]
fn unreadable_file() {
    use std::os::unix::fs::PermissionsExt;
    let seq = sequence(
        "ParticleData_Fluid_{}.bgeo",
        bgeo_gzip,
        &bgeo_gzip(&good_frame(3)),
    );
    let sim = seq.open();
    std::fs::set_permissions(&seq.bad_path, std::fs::Permissions::from_mode(0o000)).unwrap();
    if std::fs::read(&seq.bad_path).is_ok() {
        // Running as root: permissions do not block reads. A folder in the
        // frame's place cannot be read as a file either.
        std::fs::set_permissions(&seq.bad_path, std::fs::Permissions::from_mode(0o644)).unwrap();
        std::fs::remove_file(&seq.bad_path).unwrap();
        std::fs::create_dir(&seq.bad_path).unwrap();
    }
    let err = sim.frame(2).unwrap_err();
    assert!(matches!(err.kind, ReadErrorKind::Io(_)), "{err:?}");
    assert_mentions(
        &err.to_string(),
        &[&path_str(&seq.bad_path), "frame 3", "cannot read the file"],
    );
    let err = formats::read_file(&seq.bad_path).unwrap_err();
    assert_mentions(&err.to_string(), &[&path_str(&seq.bad_path), "cannot read"]);
    // Let the temporary folder be removed.
    if seq.bad_path.is_file() {
        std::fs::set_permissions(&seq.bad_path, std::fs::Permissions::from_mode(0o644)).unwrap();
    }
}

// ---------------------------------------------------------------------------
// The command line

#[test]
fn info_on_a_bad_file_fails_cleanly() {
    let full = bgeo_plain(&good_frame(3));
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("truncated.bgeo", gzip(&full[..full.len() / 2])),
        ("count.bgeo", with_bgeo_point_count(&full, 1000)),
        ("random.bgeo", b"\x00\x01\x02garbage".to_vec()),
    ];
    for (name, bytes) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_kanagawa"))
            .arg("info")
            .arg(&path)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{name}: {stderr}");
        assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.contains(&path_str(&path)), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
    // A folder whose third frame is bad: the message names it and its frame.
    let seq = sequence("ParticleData_Fluid_{}.bgeo", bgeo_plain, &full[..100]);
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_kanagawa"))
        .arg("info")
        .arg(seq.dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert_mentions(&stderr, &[&path_str(&seq.bad_path), "frame 3"]);
    assert!(!stderr.contains("panicked"), "{stderr}");
}

// ---------------------------------------------------------------------------
// Nothing panics

/// Parses `bytes` under `name`, failing the test if the reader panics.
fn parse_without_panic(name: &str, bytes: &[u8], what: &str) -> bool {
    let result = catch_unwind(AssertUnwindSafe(|| {
        formats::parse_bytes(Path::new(name), bytes)
    }));
    match result {
        Ok(Ok(frame)) => {
            // What is read is consistent.
            for a in &frame.attributes {
                assert_eq!(a.data.len(), a.components * frame.len(), "{what}");
            }
            true
        }
        Ok(Err(e)) => {
            assert!(e.to_string().contains(name), "{what}: {e}");
            false
        }
        Err(_) => panic!("{name}: the reader panicked on {what}"),
    }
}

/// Random truncations, byte flips, overwritten header words and edited
/// ASCII digits of `original`.
fn mutate(original: &[u8], rng: &mut common::Rng, round: usize) -> (Vec<u8>, String) {
    let len = original.len();
    let pick = |rng: &mut common::Rng, n: usize| (rng.next_u64() % n as u64) as usize;
    let mut b = original.to_vec();
    let what = match round % 5 {
        0 => {
            let cut = pick(rng, len);
            b.truncate(cut);
            format!("truncation to {cut} bytes")
        }
        1 => {
            let flips = 1 + pick(rng, 4);
            for _ in 0..flips {
                let at = pick(rng, len);
                b[at] ^= 1 << pick(rng, 8);
            }
            format!("{flips} bit flips")
        }
        2 => {
            // Header region: counts, sizes, types.
            let at = pick(rng, len.min(400));
            let v = rng.next_u64() as u8;
            b[at] = v;
            format!("byte {at} set to {v:#04x}")
        }
        3 => {
            let at = pick(rng, len.min(400).saturating_sub(4));
            let word = [0x7fffffffu32, 0xffffffff, 0x80000000, 0x40000000, 0][pick(rng, 5)];
            b[at..at + 4].copy_from_slice(&word.to_be_bytes());
            format!("word at {at} set to {word:#x}")
        }
        _ => {
            // A digit in the text (counts in VTK headers) made huge.
            let digits: Vec<usize> = b
                .iter()
                .enumerate()
                .take(4096)
                .filter(|(_, c)| c.is_ascii_digit())
                .map(|(i, _)| i)
                .collect();
            if digits.is_empty() {
                let at = pick(rng, len);
                b[at] = !b[at];
                format!("byte {at} inverted")
            } else {
                let at = digits[pick(rng, digits.len())];
                b.splice(at..at + 1, b"99999999999".iter().copied());
                format!("digit at {at} made 99999999999")
            }
        }
    };
    (b, what)
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn random_damage_to_real_frames_never_panics() {
    let data = require_data!();
    let dir = data.join("splishsplash/dambreak2d");
    let bgeo_gz = std::fs::read(dir.join("partio/ParticleData_Fluid_1.bgeo")).unwrap();
    let bgeo = gunzip(&bgeo_gz);
    let vtk = std::fs::read(dir.join("vtk/ParticleData_Fluid_1.vtk")).unwrap();
    // The undamaged frames read.
    assert!(parse_without_panic("f.bgeo", &bgeo, "the original"));
    assert!(parse_without_panic("f.vtk", &vtk, "the original"));
    let mut rng = common::Rng::new(2024);
    for (name, original) in [("frame.bgeo", &bgeo), ("frame.vtk", &vtk)] {
        let mut failures = 0;
        for round in 0..200 {
            let (damaged, what) = mutate(original, &mut rng, round);
            if !parse_without_panic(name, &damaged, &what) {
                failures += 1;
            }
        }
        // Most damage is caught (flips inside float values are not errors).
        assert!(failures > 40, "{name}: only {failures} of 200 rejected");
    }
    // Damaged gzip streams too.
    for round in 0..50 {
        let (damaged, what) = mutate(&bgeo_gz, &mut rng, round);
        parse_without_panic("frame.bgeo", &damaged, &what);
    }
}

/// A small `.vtu` with a zlib-compressed inline array and an appended raw one.
fn small_vtu() -> Vec<u8> {
    use base64::Engine;
    let b64 = |b: &[u8]| base64::engine::general_purpose::STANDARD.encode(b);
    let points: Vec<u8> = [0.0f32, 0.1, 0.2, 1.0, 1.1, 1.2]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(&points).unwrap();
    let compressed = z.finish().unwrap();
    let header: Vec<u8> = [1u32, 32768, points.len() as u32, compressed.len() as u32]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let mut b = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" byte_order=\"LittleEndian\" \
         header_type=\"UInt32\" compressor=\"vtkZLibDataCompressor\">\n<UnstructuredGrid>\
         <Piece NumberOfPoints=\"2\">\n<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" \
         format=\"binary\">{}{}</DataArray></Points>\n<PointData><DataArray type=\"Int32\" \
         Name=\"id\" format=\"appended\" offset=\"0\"/></PointData>\n</Piece></UnstructuredGrid>\n\
         <AppendedData encoding=\"raw\">_",
        b64(&header),
        b64(&compressed)
    )
    .into_bytes();
    // Appended arrays are compressed too: one block of 8 bytes.
    let ids: Vec<u8> = [1i32, 2].iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(&ids).unwrap();
    let compressed = z.finish().unwrap();
    for v in [1u32, 32768, 8, compressed.len() as u32] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&compressed);
    b.extend_from_slice(b"</AppendedData></VTKFile>\n");
    b
}

/// The same for files of the other formats, made by the writers here.
#[test]
fn random_damage_to_written_frames_never_panics() {
    let frame = good_frame(1);
    let mut rng = common::Rng::new(99);
    let vtu = small_vtu();
    let cases = [
        ("f.ply", ply_binary(&frame)),
        ("f.csv", csv(&frame)),
        ("f.vtu", vtu),
        ("f.bgeo", bgeo_plain(&frame)),
        ("f.vtk", vtk_binary(&frame)),
    ];
    for (name, original) in cases {
        assert!(
            parse_without_panic(name, &original, "the original"),
            "{name}"
        );
        for round in 0..200 {
            let (damaged, what) = mutate(&original, &mut rng, round);
            parse_without_panic(name, &damaged, &what);
        }
    }
}
