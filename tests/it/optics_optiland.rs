//! Cross-check of the tracer with an independent one: optiland (PyPI) traces the flat plano-convex
//! lens (sphere → silicone → plane base → hole medium → detector plane) for a fan of entrance heights;
//! our tracer's detector heights must agree to 1e-9 mm. Runs inside the one test command (`tests/run`
//! installs optiland into `.venv`); a missing venv fails loudly instead of skipping.

use std::path::PathBuf;
use std::process::Command;

use crate::interop::python;

use glam::DVec3;
use lensmold::geometry::cell::LensCell;
use lensmold::optics::{Aperture, Fate, LensSystem, Ray};

fn optiland(cfg: &serde_json::Value) -> serde_json::Value {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/interop/optiland_check.py");
    let out = Command::new(python()).arg(&script).arg(cfg.to_string()).output().expect("running optiland_check.py");
    assert!(out.status.success(), "optiland_check.py failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("optiland_check.py prints one JSON object")
}

#[test]
fn detector_heights_agree_with_optiland() {
    // The prototype lens; a hole wide enough (6 mm) that every ray of the fan reaches the detector,
    // so the comparison is purely geometric. Air- and index-matched holes.
    for fill in [1.0, 1.41] {
        let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
        let sys = LensSystem::flat(cell, 1.41, Aperture::new(2.0, 6.0, fill).unwrap(), 1).unwrap();
        let heights: Vec<f64> = (1..=35).map(|i| 0.1 * i as f64).collect();
        let cfg = serde_json::json!({
            "radius": 7.5, "thickness": 23.0, "index": 1.41, "sheet_thickness": 2.0,
            "fill_index": fill, "heights": heights,
        });
        let got = optiland(&cfg);
        let theirs: Vec<f64> = got["image_y"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(theirs.len(), heights.len());
        let mut worst: f64 = 0.0;
        for (h, y_opt) in heights.iter().zip(&theirs) {
            // Our frame: the fan in the bending plane (x); optiland's meridional plane is y.
            let o = sys.trace(Ray { origin: DVec3::new(*h, 0.0, sys.z_top() + 1.0), dir: DVec3::NEG_Z });
            assert_eq!(o.fate, Fate::Detected, "h {h}");
            worst = worst.max((o.local.x - y_opt).abs());
        }
        eprintln!("optiland agreement (fill {fill}): max |Δ| = {worst:.3e} mm over {} rays", heights.len());
        assert!(worst < 1e-9, "fill {fill}: max deviation {worst} mm");
    }
}
