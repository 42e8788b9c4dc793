//! `kanagawa info` on real and bundled data.

mod common;

use std::process::Command;

fn kanagawa() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kanagawa"))
}

#[test]
#[cfg_attr(no_shared_data, ignore = "needs ../shared/data")]
fn info_json_describes_each_input() {
    let data = require_data!();
    let out = kanagawa()
        .arg("info")
        .arg("--json")
        .arg(data.join("splishsplash/dambreak2d"))
        .arg(data.join("splishsplash/fountain2d/partio/ParticleData_Fluid_{}.bgeo"))
        .arg(data.join("splishsplash/dambreak3d/vtk"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    let inputs = json["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 3);

    let d2 = &inputs[0];
    assert_eq!(d2["format"], "bgeo");
    assert_eq!(d2["frames"], 61);
    assert_eq!(d2["particles_min"], 3713);
    assert_eq!(d2["particles_max"], 3713);
    assert_eq!(d2["dimension"], "2d");
    assert!((d2["radius"].as_f64().unwrap() - 0.0125).abs() < 1e-7);
    let attributes: Vec<&str> = d2["attributes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(attributes, ["position", "id", "velocity", "density"]);
    // The tank is 4 × 4 m around x = 0: the water stays inside it.
    let (lo, hi) = (&d2["bbox_min"], &d2["bbox_max"]);
    assert!(lo[0].as_f64().unwrap() > -2.0 && hi[0].as_f64().unwrap() < 2.0);
    assert!(lo[1].as_f64().unwrap() > 0.0 && hi[1].as_f64().unwrap() < 4.0);

    let fountain = &inputs[1];
    assert_eq!(fountain["frames"], 51);
    assert_eq!(fountain["particles_min"], 1437);
    assert_eq!(fountain["particles_max"], 3231);

    let d3 = &inputs[2];
    assert_eq!(d3["format"], "vtk");
    assert_eq!(d3["frames"], 2);
    assert_eq!(d3["dimension"], "3d");
    assert_eq!(d3["particles_max"], 10032);
}

#[test]
fn info_on_the_bundled_sample_prints_a_summary() {
    let sample =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/samples/falling-block-2d");
    let out = kanagawa().arg("info").arg(&sample).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("frames      5"), "{text}");
    assert!(text.contains("particles   800"), "{text}");
    assert!(text.contains("dimension   2d"), "{text}");
}
