//! `fabrication.md`: the machining aids, the sheet's cut parameters, the shrinkage registration and
//! the design-for-manufacture warnings, for the people who make the parts. Rendered from the same
//! [`Fabrication`] that `build.json` carries, so the two never disagree.

use std::io::{self, Write};

use super::fabrication::Fabrication;
use crate::fabrication::rules::{MAX_FILLET_BAND_FRACTION, SCALLOP_FRACTION};
use crate::fabrication::sheet::{drawn_hole_diameter, fiducial_arm, fiducial_points};
use crate::geometry::aperture::sheet_layout;
use crate::geometry::array::mold_levels;
use crate::num::fmt_dim;
use crate::spec::Spec;

/// Figures of the aperture plate's mesh, measured by the build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateMeshFigures {
    pub segments_per_hole: u32,
    pub measured_deviation_mm: f64,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

pub fn write_fabrication_md(
    spec: &Spec,
    fab: &Fabrication,
    plate: PlateMeshFigures,
    w: &mut impl Write,
) -> io::Result<()> {
    let (a, p, m) = (spec.array(), spec.aperture(), spec.mold());
    let design = spec.design();
    let l = sheet_layout(&design);
    let lv = &mold_levels(&design);
    let ball = &fab.ball_end_mill;
    let sh = &fab.shrinkage;
    let s = lv.cavity_scale;
    writeln!(w, "# {}: fabrication notes\n", spec.name())?;
    writeln!(
        w,
        "Written by lensmold {} with the files next to it; the resolved spec is in `build.json`. Lengths in mm.\n",
        env!("CARGO_PKG_VERSION")
    )?;

    writeln!(w, "## Files\n")?;
    writeln!(w, "| file | what | for |\n|---|---|---|")?;
    for (f, what, who) in [
        ("mold.step", "the mold block with its dimpled pocket, exact spheres (AP214)", "CAM programming"),
        (
            "mold-drawing.dxf / .svg",
            "shop drawing: top view, section A-A with exact arcs, detail B, dimensions, profile tolerance",
            "the machinist, inspection",
        ),
        (
            "aperture-sheet.dxf / .svg",
            "cut file: HOLES, OUTLINE, FIDUCIALS, LABEL layers, kerf compensated",
            "laser cutter",
        ),
        (
            "aperture-sheet.drl",
            "Excellon drill file, one tool at the finished hole diameter",
            "PCB-style drilling machines",
        ),
        (
            "aperture-sheet.step / .stl",
            "the sheet as a plate with exact cylindrical through-holes",
            "CNC drilling, 3-D printing",
        ),
        ("lens-array.step / .stl", "the cured part, for checking the cast", "inspection"),
    ] {
        writeln!(w, "| `{f}` | {what} | {who} |")?;
    }

    writeln!(w, "\n## Aperture sheet\n")?;
    writeln!(
        w,
        "- {} x {} holes, finished diameter {} on a {} pitch, in a {} x {} sheet {} thick.",
        a.cols, a.rows, p.hole_diameter, a.pitch, l.size.x, l.size.y, p.sheet_thickness
    )?;
    writeln!(w, "- Frame: the lens-array frame of `lens-array.step` (the sheet is glued under the base plane `z = 0`); hole (i, j) at ((i + 1/2)·{w}, (j + 1/2)·{w}), under the lens axes of the cured array.", w = a.pitch)?;
    if p.kerf > 0.0 {
        writeln!(w, "- Kerf: `aperture.kerf` = {k}. The DXF/SVG hole paths are drawn at {d} = {h} − {k} and the outline {o} outside the sheet, so the laser (which removes kerf/2 each side of its path) leaves the finished sizes. The Excellon file and the STEP/STL use the finished diameter.", k = fmt_dim(p.kerf), d = fmt_dim(drawn_hole_diameter(&design.sheet, p.kerf)), h = fmt_dim(p.hole_diameter), o = fmt_dim(0.5 * p.kerf))?;
    } else {
        writeln!(w, "- Kerf: `aperture.kerf` = 0, so the cut paths are the finished edges; set it to your laser's kerf to compensate.")?;
    }
    let fids = fiducial_points(&design.array);
    if fids.is_empty() {
        writeln!(w, "- Fiducials: none (the array has no interior cell corner); register the sheet by its outline.")?;
    } else {
        let list: Vec<String> = fids.iter().map(|f| format!("({}, {})", fmt_dim(f.x), fmt_dim(f.y))).collect();
        writeln!(w, "- Fiducials (layer FIDUCIALS, engrave only): crosses of arm ±{} on the cell corners {}. On the cast part these points are where four lens faces meet (visible through the clear base); on the mold, the peaks between four dimples. Align each cross under its cusp.", fmt_dim(fiducial_arm(&design.array)), list.join(", "))?;
    }
    writeln!(w, "- Plate mesh: {} segments per hole; measured largest distance of the hole walls from the exact cylinders {:.5} (bound `mesh.max_deviation` = {}).", plate.segments_per_hole, plate.measured_deviation_mm, spec.mesh().max_deviation)?;

    writeln!(w, "\n## Mold machining\n")?;
    writeln!(w, "- Cavity scale {s:.6} = 1/(1 − {}) applied to the whole cavity: dimple sphere SR {:.4}, pitch {:.4}, pocket {:.4} x {:.4}.", spec.material().linear_shrinkage, ball.cavity_radius_mm, s * a.pitch, lv.pocket[0], lv.pocket[1])?;
    writeln!(w, "- Levels (mold frame, block bottom z = 0): dimple bottoms {:.4}, fill line {:.4}, block top {:.4}; the tool reaches {:.4} below the top.", lv.dimple_bottom_z, lv.fill_z, lv.top_z, ball.reach_depth_mm)?;
    writeln!(w, "- Profile tolerance: ±{} form deviation = ISO 1101 / ASME Y14.5 surface-profile zone of width **{}** about each nominal sphere (on the drawing's feature control frame).", m.tolerance, fab.profile_tolerance_zone_mm)?;
    match ball.pocket_corner_radius_mm {
        Some(c) => writeln!(w, "- Largest usable ball radius: min(dimple SR {:.4}, pocket corner radius {c}) = **{:.4}** (the same tool is assumed to finish the pocket walls and corners).", ball.cavity_radius_mm, ball.max_radius_mm)?,
        None => writeln!(w, "- Largest usable ball radius: the dimple SR, **{:.4}** (the spec gives the pocket no corner radius).", ball.max_radius_mm)?,
    }
    writeln!(
        w,
        "- Stepover from the concave-surface cusp relation h ≈ (s²/8)(1/r_tool − 1/R) for a scallop target h = {SCALLOP_FRACTION} x tolerance = {:.4}; a parallel-planes raster spaces the ball centres, which run on the offset sphere R − r, so it needs the horizontal stepover s·(R − r)/R·cos({:.2}°) for the target to hold at the steepest point (the cell corners). The exact scallop at that stepover is listed to show the relation's error.",
        ball.scallop_target_mm, ball.max_slope_deg
    )?;
    writeln!(w, "- Wall band and fillet: no ball finishes the crease where a pocket wall meets the outer dimples. The ball first touches them a + R(r − a)/(R − r) from the wall (a = half the pitch) and leaves a fillet √(R² − a²) − √((R − r)² − (a − r)²) high at the wall (mid-dimple): even the smallest ball leaves far more than the tolerance there.")?;
    match ball.trim_rings {
        0 => writeln!(w, "- **No trim rings** (`mold.trim_rings = 0`): the walls meet the outer lenses' dimples, so every outer lens gets that fillet as a rounded edge, cast into its optics (see the warnings; `lensmold check` traces it).\n")?,
        n => writeln!(w, "- **Trim rings**: the pocket holds {n} ring{} of sacrificial dimples around the {} x {} lenses ({:.4} mm from each wall to the lenses), so the fillet lies in the ring{} and every lens's dimple is finished to its ridges. **Cast, cure, then trim the casting to the array's outline** ({} x {} mm cured: the valleys between the last lenses and the ring, the phantom line of the shop drawing) with a long blade guided square to the base; the cut faces are the array's sides, which carry no optics.\n", if n == 1 { "" } else { "s" }, a.cols, a.rows, ball.trim_ring_width_mm, if n == 1 { "" } else { "s" }, fmt_dim(a.cols as f64 * a.pitch), fmt_dim(a.rows as f64 * a.pitch))?,
    }
    writeln!(w, "| ball Ø | usable | stepover | raster stepover | exact scallop | passes per cell | finishing path (m) | wall band | wall fillet height | reach / Ø |")?;
    writeln!(w, "|---:|:---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for r in &ball.table {
        let band = match r.wall_fillet_band_mm {
            Some(b) if b >= s * a.pitch => "whole outer cell".to_string(),
            b => opt(b, 3),
        };
        writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
            r.diameter_mm,
            if r.usable { "yes".to_string() } else { format!("no: {}", r.limited_by.clone().unwrap_or_default()) },
            opt(r.stepover_mm, 4),
            opt(r.raster_stepover_mm, 4),
            opt(r.exact_scallop_mm, 5),
            r.passes_per_cell.map_or("–".to_string(), |n| n.to_string()),
            opt(r.finishing_path_m, 1),
            band,
            opt(r.wall_fillet_height_mm, 3),
            r.reach_to_diameter
        )?;
    }
    writeln!(w)?;
    match ball.recommended_diameter_mm {
        Some(d) if ball.rim_diameter_mm.is_none() && ball.trim_rings > 0 => writeln!(w, "Recommended: **Ø{d}** for the dimples (largest usable, fewest passes); no rim pass: the trim rings hold its wall band.")?,
        Some(d) => writeln!(w, "Recommended: **Ø{d}** for the dimples (largest usable, fewest passes){}.", ball.rim_diameter_mm.filter(|r| *r != d).map_or(String::new(), |r| format!(", and **Ø{r}** for a rim pass along the walls (the largest whose wall band stays within {:.0} % of the pitch)", 100.0 * MAX_FILLET_BAND_FRACTION)))?,
        None => writeln!(w, "No standard ball fits: see the warnings.")?,
    }

    writeln!(w, "\n## Shrinkage and registration\n")?;
    writeln!(
        w,
        "- Applied: linear shrinkage {} → cavity scale {:.6}. The sheet is cut to the cured (spec) pitch {}.",
        sh.linear_shrinkage, sh.cavity_scale, a.pitch
    )?;
    writeln!(
        w,
        "- If the real shrinkage differs by ±{:.1} % (absolute), the cured pitch is off by that over (1 − shrinkage), and a lens axis at distance ρ from the array centre moves ρ·δ/(1 − shrinkage) from its hole (sheet aligned at the centre; aligned at one corner, the far corner sees twice the corner figure):\n",
        100.0 * sh.shrinkage_error
    )?;
    writeln!(
        w,
        "| lens | distance from centre | misregistration at ±{:.1} % | hole radius |\n|---|---:|---:|---:|",
        100.0 * sh.shrinkage_error
    )?;
    writeln!(
        w,
        "| outermost along the long side | {:.3} | ±{:.4} | {} |",
        sh.centre_to_edge_lens_mm, sh.edge_misregistration_mm, sh.hole_radius_mm
    )?;
    writeln!(
        w,
        "| corner | {:.3} | ±{:.4} | {} |",
        sh.centre_to_corner_lens_mm, sh.corner_misregistration_mm, sh.hole_radius_mm
    )?;
    writeln!(
        w,
        "\nThe corner lenses stay within a hole radius of their holes only if the shrinkage is known to ±{:.4} %.",
        100.0 * sh.max_shrinkage_error_for_hole_radius
    )?;

    writeln!(w, "\n## Design-for-manufacture warnings\n")?;
    if fab.warnings.is_empty() {
        writeln!(w, "None.")?;
    }
    for warn in &fab.warnings {
        writeln!(w, "- **{}**: {}", warn.code, warn.message)?;
    }
    Ok(())
}
