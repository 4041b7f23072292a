//! The aperture-sheet and shop-drawing part of `lensmold build`: the plate solid and mesh, the cut
//! files, the drill file, the shop drawing and `fabrication.md`, and their `build.json` sections.
//! Kept apart from `build.rs` so the two grow independently; `build` calls [`prepare`] once and adds
//! [`Fabricated::encode`]'s files to its atomic commit.

use anyhow::Context;
use serde::Serialize;

use crate::export::dxf::write_dxf;
use crate::export::excellon::write_excellon;
use crate::export::step::{write_step, StepMeta};
use crate::export::stl::write_stl;
use crate::export::svg::write_svg;
use crate::fabrication::drawing::Drawing;
use crate::fabrication::machining;
use crate::fabrication::notes::{write_fabrication_md, PlateMeshFigures};
use crate::fabrication::{sheet, shop};
use crate::geometry::aperture::{self, sheet_layout};
use crate::geometry::brep::Solid;
use crate::geometry::tessellate::Tessellation;
use crate::report::fabrication::Fabrication;
use crate::spec::Spec;

/// The aperture sheet in `build.json`.
#[derive(Debug, Serialize)]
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

/// Everything computed for the fabrication outputs, ready to encode.
pub struct Fabricated {
    pub plate: Solid,
    pub plate_mesh: Tessellation,
    pub report: Fabrication,
    pub sheet_drawing: Drawing,
    pub shop_drawing: Drawing,
}

pub fn prepare(spec: &Spec) -> anyhow::Result<Fabricated> {
    let design = spec.design();
    let plate = aperture::plate_solid(&design);
    let tol = design.check_tolerance();
    plate.check(tol).context("aperture sheet B-rep self-check (a lensmold bug: please report it)")?;
    let plate_mesh =
        aperture::plate_mesh(&design, spec.mesh().max_deviation).context("tessellating the aperture sheet")?;
    let report = machining::fabrication(spec);
    let sheet_drawing = sheet::aperture_sheet_drawing(spec);
    let shop_drawing = shop::shop_drawing(spec, &report);
    Ok(Fabricated { plate, plate_mesh, report, sheet_drawing, shop_drawing })
}

fn encode(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut buf = Vec::new();
    f(&mut buf).expect("writing into memory cannot fail");
    buf
}

impl Fabricated {
    /// Encode every fabrication file in memory (in parallel), in a fixed order.
    pub fn encode(&self, spec: &Spec, timestamp: &str) -> Vec<(&'static str, Vec<u8>)> {
        use rayon::prelude::*;
        let description = format!("{} aperture sheet", spec.name());
        let layout = sheet_layout(&spec.design());
        let drill_comment = format!(
            "lensmold {}: {} aperture sheet, {} holes of finished diameter {} mm (mm, lens-array frame)",
            env!("CARGO_PKG_VERSION"),
            spec.name(),
            layout.centres.len(),
            spec.aperture().hole_diameter
        );
        let figures = PlateMeshFigures {
            segments_per_hole: self.plate_mesh.divisions,
            measured_deviation_mm: self.plate_mesh.measured_deviation,
        };
        let jobs: Vec<(&'static str, Box<dyn Fn() -> Vec<u8> + Sync + '_>)> = vec![
            (
                "aperture-sheet.step",
                Box::new(|| {
                    encode(|w| {
                        write_step(
                            &self.plate,
                            &StepMeta { name: "aperture-sheet", description: &description, timestamp },
                            w,
                        )
                    })
                }),
            ),
            ("aperture-sheet.stl", Box::new(|| encode(|w| write_stl(&self.plate_mesh.mesh, w)))),
            ("aperture-sheet.dxf", Box::new(|| encode(|w| write_dxf(&self.sheet_drawing, w)))),
            ("aperture-sheet.svg", Box::new(|| encode(|w| write_svg(&self.sheet_drawing, w)))),
            (
                "aperture-sheet.drl",
                Box::new(|| {
                    encode(|w| {
                        write_excellon(
                            &layout.centres,
                            spec.array().cols as usize,
                            spec.aperture().hole_diameter,
                            &drill_comment,
                            w,
                        )
                    })
                }),
            ),
            ("mold-drawing.dxf", Box::new(|| encode(|w| write_dxf(&self.shop_drawing, w)))),
            ("mold-drawing.svg", Box::new(|| encode(|w| write_svg(&self.shop_drawing, w)))),
            ("fabrication.md", Box::new(|| encode(|w| write_fabrication_md(spec, &self.report, figures, w)))),
        ];
        jobs.par_iter().map(|(n, f)| (*n, f())).collect()
    }

    pub fn sheet_report(&self, spec: &Spec) -> SheetReport {
        let (lo, hi) = self.plate_mesh.mesh.bounds().unwrap_or_default();
        let design = spec.design();
        SheetReport {
            volume_mm3: aperture::plate_volume(&design),
            holes: sheet_layout(&design).centres.len(),
            hole_diameter_mm: spec.aperture().hole_diameter,
            drawn_hole_diameter_mm: sheet::drawn_hole_diameter(spec),
            kerf_mm: spec.aperture().kerf,
            faces: self.plate.faces.len(),
            cylindrical_faces: aperture::cylinder_faces(&self.plate),
            edges: self.plate.edges.len(),
            triangles: self.plate_mesh.mesh.triangles.len(),
            segments_per_hole: self.plate_mesh.divisions,
            measured_max_deviation_mm: self.plate_mesh.measured_deviation,
            mesh_volume_mm3: self.plate_mesh.mesh.volume(),
            bounds_min: lo.to_array(),
            bounds_max: hi.to_array(),
        }
    }

    /// Lines for the stdout summary: the sheet, the recommended tool and every DFM warning.
    pub fn summary(&self, spec: &Spec) -> String {
        let b = &self.report.ball_end_mill;
        let mut s = format!(
            "\n  aperture sheet: {} holes Ø{} mm (cut paths Ø{} mm), {} cylindrical faces, {} triangles (max deviation {:.4} mm)",
            sheet_layout(&spec.design()).centres.len(),
            spec.aperture().hole_diameter,
            shop::fmt_dim(sheet::drawn_hole_diameter(spec)),
            aperture::cylinder_faces(&self.plate),
            self.plate_mesh.mesh.triangles.len(),
            self.plate_mesh.measured_deviation
        );
        if let Some(d) = b.recommended_diameter_mm {
            s.push_str(&format!("\n  machining: Ø{d} mm ball-end mill for the dimples"));
            if let Some(r) = b.rim_diameter_mm.filter(|r| *r != d) {
                s.push_str(&format!(", Ø{r} mm for the rim pass"));
            }
            s.push_str(" (see fabrication.md)");
        }
        for w in &self.report.warnings {
            s.push_str(&format!("\n  DFM warning [{}]: {}", w.code, w.message));
        }
        s
    }
}
