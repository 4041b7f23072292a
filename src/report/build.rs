//! `build.json`, the manifest of `lensmold build`: the resolved spec, every file with its size and
//! SHA-256, the figures of each part and the machining aids, and the per-stage timings. The stdout
//! summary of a build is rendered from the same figures ([`Manifest::summary`]).

use std::time::Duration;

use serde::Serialize;

use crate::num::fmt_dim;
use crate::report::fabrication::Fabrication;
use crate::report::machining::MachiningReport;
use crate::run::Timings;
use crate::spec::Spec;

/// One written file, as listed in `build.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileEntry {
    pub name: String,
    pub bytes: u64,
    pub sha256: String,
}

/// Per-part figures in `build.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartReport {
    /// Analytic volume (closed form + Gauss–Legendre), independent of the mesh.
    pub volume_mm3: f64,
    pub faces: usize,
    pub spherical_faces: usize,
    pub edges: usize,
    pub triangles: usize,
    /// Grid divisions per cell side chosen to meet `mesh.max_deviation`.
    pub mesh_divisions_per_cell: u32,
    /// Measured largest distance of any triangle point from the exact surface (f32 coordinates).
    pub measured_max_deviation_mm: f64,
    /// Volume enclosed by the mesh (always below the exact lens volume: chords cut inside).
    pub mesh_volume_mm3: f64,
    pub bounds_min: [f64; 3],
    pub bounds_max: [f64; 3],
}

/// The mold's levels and corner reliefs (mold frame, mm), for the machinist.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelsReport {
    pub cavity_scale: f64,
    pub dimple_bottom_z: f64,
    pub fill_z: f64,
    pub top_z: f64,
    pub pocket: [f64; 2],
    pub block: [f64; 3],
    pub corner_relief_radius: f64,
    pub corner_relief_overlap: f64,
    pub corner_relief_centres: [[f64; 2]; 4],
    pub corner_relief_bottom_z: f64,
}

/// The aperture sheet in `build.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SheetReport {
    /// Exact plate volume `(W·H − n·π·r²)·t`.
    pub volume_mm3: f64,
    pub holes: usize,
    pub hole_diameter_mm: f64,
    /// Diameter of the hole paths in the DXF/SVG cut files (`hole_diameter − kerf`).
    pub drawn_hole_diameter_mm: f64,
    pub kerf_mm: f64,
    pub faces: usize,
    pub cylindrical_faces: usize,
    pub edges: usize,
    pub triangles: usize,
    pub segments_per_hole: u32,
    /// Measured largest distance of the STL's hole walls from the exact cylinders (f32 coordinates).
    pub measured_max_deviation_mm: f64,
    pub mesh_volume_mm3: f64,
    pub bounds_min: [f64; 3],
    pub bounds_max: [f64; 3],
}

/// Everything `build.json` says except the timings, which [`to_json`] appends last: they are the one
/// run-dependent content, and the CLI's own stage (writing the files) has to be in them.
#[derive(Debug, Clone, Serialize)]
pub struct Manifest<'a> {
    pub lensmold_version: &'static str,
    pub spec: &'a Spec,
    pub files: Vec<FileEntry>,
    pub lens_array: PartReport,
    pub mold: PartReport,
    pub mold_levels: LevelsReport,
    pub aperture_sheet: SheetReport,
    /// Machining aids, shrinkage registration and design-for-manufacture warnings (fabrication.md).
    pub fabrication: Fabrication,
    /// The G-code programs and the cutting simulation (`null` when no ball-end mill fits the dimples).
    pub machining: Option<MachiningReport>,
    pub tessellator: &'static str,
}

impl Manifest<'_> {
    /// The lines `lensmold build` prints under its `built <name> into <dir>` line: each part, the
    /// recommended tool and every DFM warning.
    pub fn summary(&self) -> String {
        let (lens, mold, lv, sheet) = (&self.lens_array, &self.mold, &self.mold_levels, &self.aperture_sheet);
        let mut s = format!(
            "  lens array: {} spherical faces, volume {:.3} mm³, {} triangles (max deviation {:.4} mm)\n  mold:       block {:.1} x {:.1} x {:.1} mm, cavity scale {:.5}, volume {:.1} mm³, {} triangles (max deviation {:.4} mm)",
            lens.spherical_faces,
            lens.volume_mm3,
            lens.triangles,
            lens.measured_max_deviation_mm,
            lv.block[0],
            lv.block[1],
            lv.block[2],
            lv.cavity_scale,
            mold.volume_mm3,
            mold.triangles,
            mold.measured_max_deviation_mm,
        );
        s.push_str(&format!(
            "\n  aperture sheet: {} holes Ø{} mm (cut paths Ø{} mm), {} cylindrical faces, {} triangles (max deviation {:.4} mm)",
            sheet.holes,
            sheet.hole_diameter_mm,
            fmt_dim(sheet.drawn_hole_diameter_mm),
            sheet.cylindrical_faces,
            sheet.triangles,
            sheet.measured_max_deviation_mm
        ));
        let b = &self.fabrication.ball_end_mill;
        if let Some(d) = b.recommended_diameter_mm {
            s.push_str(&format!("\n  machining: Ø{d} mm ball-end mill for the dimples"));
            if let Some(r) = b.rim_diameter_mm.filter(|r| *r != d) {
                s.push_str(&format!(", Ø{r} mm for the rim pass"));
            }
            s.push_str(" (see fabrication.md)");
        }
        if let Some(m) = &self.machining {
            let s_ = &m.simulation;
            let hours: f64 = m.programs.iter().map(|p| p.cycle_time_s).sum::<f64>() / 3600.0;
            s.push_str(&format!(
                "\n  toolpaths: {} programs, {:.1} m of path, est. {:.1} h; simulated max residual {:.4} mm (dimple field), max gouge {:.4} mm (see setup.md)",
                m.programs.len(),
                m.programs.iter().map(|p| p.path_length_mm).sum::<f64>() / 1000.0,
                hours,
                s_.max_residual_mm,
                s_.max_gouge_mm
            ));
        }
        for w in &self.fabrication.warnings {
            s.push_str(&format!("\n  DFM warning [{}]: {}", w.code, w.message));
        }
        s
    }
}

/// `build.json`'s bytes: `manifest`, then `timings_ms` and `cpu_ms`, every stage of `timings` and
/// their total so far (the process's CPU time for `cpu_ms`).
pub fn to_json(manifest: &Manifest, timings: &Timings) -> serde_json::Result<Vec<u8>> {
    #[derive(Serialize)]
    struct Document<'a> {
        #[serde(flatten)]
        manifest: &'a Manifest<'a>,
        /// Wall-clock per stage (ms) and CPU time (ms, every thread; null where the platform does not
        /// say): the only run-dependent content of any output.
        timings_ms: Vec<(&'a str, f64)>,
        cpu_ms: Vec<(&'a str, Option<f64>)>,
    }
    let mut timings_ms: Vec<(&str, f64)> = timings.stages.iter().map(|s| (s.name.as_str(), ms(s.wall))).collect();
    timings_ms.push(("total", ms(timings.total())));
    let mut cpu_ms: Vec<(&str, Option<f64>)> =
        timings.stages.iter().map(|s| (s.name.as_str(), s.cpu.map(ms))).collect();
    cpu_ms.push(("total", crate::run::cpu_time().map(ms)));
    serde_json::to_vec_pretty(&Document { manifest, timings_ms, cpu_ms })
}

fn ms(d: Duration) -> f64 {
    (d.as_secs_f64() * 1e6).round() / 1e3
}
