//! The fuzz corpora on stable: every file of `fuzz/corpus/<target>/` and
//! `fuzz/regressions/<target>/` goes through its target's checks
//! (`kanagawa::fuzzing::check`: no panic, every error names the file, the
//! peak allocation within a bounded multiple of the input's size), the
//! crashes the fuzzers found stay fixed, and count fields that claim more
//! than a file can hold are refused before anything is allocated.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use kanagawa::fuzzing::{self, PeakAlloc, TARGETS};

#[global_allocator]
static ALLOC: PeakAlloc = PeakAlloc;

/// The allocator counts every thread: one test at a time measures.
static MEASURING: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| entries.filter_map(|e| Some(e.ok()?.path())).collect())
        .unwrap_or_default();
    out.retain(|p| p.is_file());
    out.sort();
    out
}

/// Runs every file under `fuzz/<kind>/<target>/`; returns the failures.
fn replay(kind: &str) -> (usize, Vec<String>) {
    let _one = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    let mut count = 0;
    let mut failures = Vec::new();
    for target in TARGETS {
        for path in files(&fuzz_dir().join(kind).join(target)) {
            let data = std::fs::read(&path).unwrap();
            count += 1;
            if let Err(panic) = catch_unwind(AssertUnwindSafe(|| fuzzing::check(target, &data))) {
                let message = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                failures.push(format!("{target} {}: {message}", path.display()));
            }
        }
    }
    (count, failures)
}

#[test]
fn every_corpus_file_replays_cleanly() {
    let (count, failures) = replay("corpus");
    assert!(
        count >= TARGETS.len(),
        "the corpora are missing ({count} files)"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_regression_input_replays_cleanly() {
    let (_, failures) = replay("regressions");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every target has a corpus, and the targets of `fuzz/Cargo.toml` are
/// those of `kanagawa::fuzzing::TARGETS`.
#[test]
fn every_target_has_a_corpus_and_a_fuzz_target() {
    let manifest = std::fs::read_to_string(fuzz_dir().join("Cargo.toml")).unwrap();
    for target in TARGETS {
        assert!(
            !files(&fuzz_dir().join("corpus").join(target)).is_empty(),
            "no corpus for {target}"
        );
        let source = fuzz_dir().join("fuzz_targets").join(format!("{target}.rs"));
        let text = std::fs::read_to_string(&source).unwrap();
        assert!(
            text.contains(&format!("check(\"{target}\"")),
            "{}",
            source.display()
        );
        assert!(
            manifest.contains(&format!("name = \"{target}\"")),
            "{target}"
        );
    }
}

/// Runs one input of `target` (the target's checks pass: the error names
/// the file), returning its error message and the peak bytes allocated.
fn refused(target: &str, data: &[u8]) -> (Option<String>, usize) {
    let _one = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    fuzzing::measure(|| fuzzing::check(target, data))
}

fn pad_to(mut data: Vec<u8>, len: usize) -> Vec<u8> {
    data.resize(len.max(data.len()), b' ');
    data
}

/// A 1 KB file whose count field claims 2^31 points (or values, frames,
/// columns) is refused before the reader allocates for them: the peak
/// stays far below what the count would need, and the error names the
/// file (the target checks that).
#[test]
fn huge_counts_in_small_files_are_refused_before_allocating() {
    let huge = 1u64 << 31;
    let mut cases: Vec<(&str, &str, Vec<u8>)> = Vec::new();

    // BGEO: the point count.
    let mut bgeo = b"BgeoV".to_vec();
    for v in [5, (huge - 1) as i32, 0, 0, 0, 1, 0, 0, 0] {
        bgeo.extend_from_slice(&(v as u32).to_be_bytes());
    }
    bgeo.extend_from_slice(&2u16.to_be_bytes());
    bgeo.extend_from_slice(b"id");
    bgeo.extend_from_slice(&1u16.to_be_bytes());
    bgeo.extend_from_slice(&1i32.to_be_bytes());
    bgeo.extend_from_slice(&0i32.to_be_bytes());
    bgeo.resize(1024, 0);
    cases.push(("reader_bgeo", "point count", bgeo));

    // Legacy VTK: POINTS, POINT_DATA with SCALARS, FIELD tuples, cells.
    for (encoding, point) in [
        ("ASCII", &b"0 0 0\n"[..]),
        ("BINARY", &[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, b'\n'][..]),
    ] {
        for (what, body) in [
            ("POINTS", format!("POINTS {huge} float\n")),
            (
                "SCALARS",
                format!("POINT_DATA 1\nSCALARS d float {huge}\nLOOKUP_TABLE default\n"),
            ),
            (
                "FIELD",
                format!("POINT_DATA 1\nFIELD f 1\nd {huge} 1 float\n"),
            ),
            ("CELLS", format!("CELLS {huge} {huge}\n")),
        ] {
            let mut text = format!(
                "# vtk DataFile Version 4.1\nfuzz\n{encoding}\nDATASET UNSTRUCTURED_GRID\n"
            )
            .into_bytes();
            if what != "POINTS" {
                text.extend_from_slice(b"POINTS 1 float\n");
                text.extend_from_slice(point);
            }
            text.extend_from_slice(body.as_bytes());
            cases.push(("reader_vtk", what, pad_to(text, 1024)));
        }
    }

    // VTK XML: NumberOfPoints, NumberOfComponents, a zlib header's sizes.
    let vtu = |piece: &str, array: &str| {
        format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" compressor=\"vtkZLibDataCompressor\">\
             <UnstructuredGrid><Piece NumberOfPoints=\"{piece}\"><Points>{array}</Points>\
             </Piece></UnstructuredGrid></VTKFile>\n"
        )
    };
    let ascii =
        "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0</DataArray>";
    cases.push((
        "reader_vtu",
        "NumberOfPoints",
        pad_to(vtu(&huge.to_string(), ascii).into_bytes(), 1024),
    ));
    // One zlib block claiming 2^31 bytes once inflated.
    let header: Vec<u8> = [1u32, huge as u32, huge as u32, 8]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD.encode(&header);
    let binary = format!(
        "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\">{b64}</DataArray>"
    );
    cases.push((
        "reader_vtu",
        "a zlib block size",
        pad_to(vtu("1", &binary).into_bytes(), 1024),
    ));
    let two_pieces = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"><PolyData>\
         <Piece NumberOfPoints=\"1\"><Points>{ascii}</Points><PointData>\
         <DataArray type=\"Float32\" Name=\"d\" NumberOfComponents=\"100\" format=\"ascii\">{}</DataArray>\
         </PointData></Piece>\
         <Piece NumberOfPoints=\"100\"><Points>\
         <DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">{}</DataArray>\
         </Points></Piece></PolyData></VTKFile>\n",
        "1 ".repeat(100),
        "0 ".repeat(300)
    );
    cases.push((
        "reader_vtu",
        "components of one piece, points of another",
        two_pieces.into_bytes(),
    ));

    // PLY: the vertex count, in ASCII and binary, with many properties.
    for format in ["ascii", "binary_little_endian"] {
        let mut text = format!("ply\nformat {format} 1.0\nelement vertex {huge}\n");
        for p in ["x", "y", "z", "a", "b", "c", "d", "e", "f", "g"] {
            text += &format!("property double {p}\n");
        }
        text += "end_header\n";
        cases.push((
            "reader_ply",
            "vertex count",
            pad_to(text.into_bytes(), 1024),
        ));
    }

    // Text: no count fields, but a header of many columns must not reserve
    // rows for each of them.
    let mut header = String::from("x,y");
    let mut k = 0;
    while header.len() < 60_000 {
        header += &format!(",c{k}");
        k += 1;
    }
    cases.push(("reader_text", "columns", format!("{header}\n").into_bytes()));

    // State file: the frame count, and a frame claiming 2^31 particles.
    let mut state = b"KNGWVST\0".to_vec();
    state.extend_from_slice(&1u32.to_le_bytes());
    state.extend_from_slice(&0u64.to_le_bytes());
    state.extend_from_slice(&((huge - 1) as u32).to_le_bytes());
    state.resize(1024, 0);
    cases.push(("state_file", "frame count", state));
    let mut frame = Vec::new();
    frame.extend_from_slice(&((huge - 1) as u32).to_le_bytes());
    frame.resize(512, 0);
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut z, &frame).unwrap();
    let blob = z.finish().unwrap();
    let mut state = b"KNGWVST\0".to_vec();
    state.extend_from_slice(&1u32.to_le_bytes());
    state.extend_from_slice(&0u64.to_le_bytes());
    state.extend_from_slice(&1u32.to_le_bytes());
    state.extend_from_slice(&40u64.to_le_bytes());
    state.extend_from_slice(&(blob.len() as u64).to_le_bytes());
    state.extend_from_slice(&blob);
    cases.push(("state_file", "particle count", state));

    // scene.json: a radius that makes 10^12 particles of one block.
    let scene = r#"{"Configuration": {"particleRadius": 0.0000005, "sim2D": true},
        "RigidBodies": [{"geometryFile": "../models/UnitBox.obj", "isWall": true,
            "mapInvert": true, "translation": [0, 0, 0], "scale": [1, 1, 1]}],
        "FluidBlocks": [{"start": [-0.4, -0.4, 0], "end": [0.4, 0.4, 0]}]}"#;
    cases.push((
        "scene_json",
        "particles of the radius",
        scene.as_bytes().to_vec(),
    ));
    let container = r#""RigidBodies": [{"geometryFile": "UnitBox.obj", "isWall": true,
            "mapInvert": true, "scale": [4, 4, 4]}]"#;
    let block = format!(
        r#"{{"Configuration": {{"particleRadius": 0.01}}, {container},
            "FluidBlocks": [{{"start": [-1e6, -1e6, -1e6], "end": [1e6, 1e6, 1e6]}}]}}"#
    );
    cases.push((
        "scene_json",
        "a block of 10^24 particles",
        block.into_bytes(),
    ));
    let emitter = format!(
        r#"{{"Configuration": {{"particleRadius": 0.01, "stopAt": 3600}}, {container},
            "Emitters": [{{"width": 1e6, "velocity": 1e6}}]}}"#
    );
    cases.push((
        "scene_json",
        "an emitter of 10^20 particles",
        emitter.into_bytes(),
    ));

    for (target, what, data) in cases {
        let (error, peak) = refused(target, &data);
        // (A header of many columns and no rows is a valid empty table.)
        if target != "reader_text" {
            let error = error.unwrap_or_else(|| panic!("{target} ({what}): accepted"));
            eprintln!("{target} ({what}): {error}");
        }
        assert!(
            peak < (1 << 20).max(64 * data.len()),
            "{target} ({what}): {} bytes made it allocate {peak} bytes",
            data.len()
        );
    }
}

fn regression(target: &str, name: &str) -> Option<String> {
    let path = fuzz_dir().join("regressions").join(target).join(name);
    let data = std::fs::read(&path).unwrap();
    let _one = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    fuzzing::check(target, &data)
}

/// Found by `discover` (a harness bug): the input `/tmp/…` opened a file
/// outside the scratch folder, whose error rightly named that file.
#[test]
fn fuzz_regression_discovery_of_an_absolute_path_stays_in_its_folder() {
    assert_eq!(regression("discover", "absolute-input-path"), None);
}

/// Found by `scene_json` (a harness bug): SPlisHSPlasH's dambreak3d scene,
/// barely mutated, lays out its 10K particles and their container, more than 64 times
/// its 1 KB; a scene file's budget is the scene limits.
#[test]
fn fuzz_regression_a_real_3d_scene_is_within_its_budget() {
    let error = regression("scene_json", "dambreak3d-budget");
    assert!(error.is_none(), "{error:?}");
}

/// Found by `scene_json` (a timeout on a loaded machine): a 3D scene of
/// 3.5M particles in two overlapping blocks ("sim2D" mistyped). Its
/// layout removed the overlap with a hash set of every lattice key (4.6 s
/// and 313 MB in the fuzz build); it now asks the earlier blocks whether
/// they hold a point (1.6 s, 280 MB). A legal scene: it reads.
#[test]
fn fuzz_regression_a_3d_scene_of_3_5m_particles_reads() {
    let error = regression("scene_json", "a-3d-scene-of-3.5m-particles");
    assert!(error.is_none(), "{error:?}");
}
