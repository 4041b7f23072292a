//! `setup.md`, the machinist's setup sheet for the G-code programs: stock, datum, tools and feeds,
//! each program with its path length and estimated cycle time under the stated machine model, and the
//! cutting simulation's verdict. Rendered from the same figures as `build.json`'s `machining`.

use std::io::{self, Write};

use super::machining::MachiningReport;
use crate::fabrication::cam::{CamConfig, Program, ToolKind, ENTRY_FEED_FRACTION};
use crate::geometry::array::{mold_field, mold_levels};
use crate::spec::Spec;

/// The machine model in words (setup.md and build.json).
pub fn cycle_time_model(cfg: &CamConfig) -> String {
    format!(
        "trapezoidal speed profile per move at {} mm/s² between junction speeds (the smaller feed times max(0, cos θ) of the turn θ between moves; 0 at the ends of rapids), rapids at {} mm/min, {} s per tool change",
        cfg.machine.acceleration, cfg.machine.rapid_feed, cfg.machine.tool_change_s
    )
}

fn minutes(s: f64) -> String {
    format!("{:.0} min {:02.0} s", (s / 60.0).floor(), s % 60.0)
}

pub fn write_setup_md(
    spec: &Spec,
    cfg: &CamConfig,
    programs: &[Program],
    report: &MachiningReport,
    w: &mut impl Write,
) -> io::Result<()> {
    let design = spec.design();
    let lv = mold_levels(&design);
    writeln!(w, "# {}: mold setup sheet\n", spec.name())?;
    writeln!(w, "Written by lensmold {} with the programs next to it (`build.json` has the same figures). Lengths in mm, mold frame of `mold.step`.\n", env!("CARGO_PKG_VERSION"))?;
    writeln!(w, "## Stock and datum\n")?;
    writeln!(
        w,
        "- Stock: 6061 block {:.3} x {:.3} x {:.3} (faced to size, square).",
        lv.block[0], lv.block[1], lv.block[2]
    )?;
    writeln!(w, "- Work offset G54 at the datum of `mold.step`: X0 Y0 at the pocket corner ({} in from the block's lower-left corner in x and y), Z0 at the block bottom (the block top is Z{:.3}).", spec.mold().wall, lv.top_z)?;
    writeln!(w, "- Fixture: clamp on the block sides or bottom; every move stays inside the pocket and its reliefs and above Z{:.3} (the dimple bottoms); rapids run at Z{:.3}.", lv.dimple_bottom_z, lv.top_z + cfg.safe_clearance)?;
    writeln!(w, "- Tool lengths measured to the tip: the programs give tip positions, for the ball mills too.")?;
    let (a, rings) = (spec.array(), spec.mold().trim_rings);
    let f = mold_field(&design);
    match rings {
        0 => writeln!(w, "- The pocket holds the {} x {} dimples of the lenses only: the walls meet the outer lenses (no trim rings; see fabrication.md's warnings).\n", a.cols, a.rows)?,
        n => writeln!(w, "- The pocket holds {} x {} dimples: the {} x {} lenses' and {n} sacrificial ring{} around them (`mold.trim_rings`), which take the walls' fillet and are trimmed off the casting (fabrication.md).\n", f.cols, f.rows, a.cols, a.rows, if n == 1 { "" } else { "s" })?,
    }
    writeln!(w, "## Tools and programs (run in this order)\n")?;
    writeln!(w, "| program | operation | tool | flutes | rpm | feed (mm/min) | entry feed | path (m) | lines | est. cycle time |")?;
    writeln!(w, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|")?;
    for (p, r) in programs.iter().zip(&report.programs) {
        let t = &p.tool;
        let kind = match t.kind {
            ToolKind::Flat => "flat end mill",
            ToolKind::Ball => "ball-end mill",
        };
        writeln!(
            w,
            "| `{}` | {} | T{} Ø{} {kind} | {} | {:.0} | {:.0} | {:.0} | {:.1} | {} | {} |",
            p.file,
            p.operation.name(),
            t.number,
            t.diameter,
            t.flutes,
            t.spindle_rpm,
            t.feed,
            t.entry_feed,
            r.path_length_mm / 1000.0,
            r.lines,
            minutes(r.cycle_time_s)
        )?;
    }
    let total: f64 = report.programs.iter().map(|r| r.cycle_time_s).sum();
    writeln!(
        w,
        "\nTotal estimated cycle time {} ({:.1} h). Machine model: {}.\n",
        minutes(total),
        total / 3600.0,
        report.cycle_time_model
    )?;
    for p in programs {
        writeln!(w, "- `{}`: {}.", p.file, p.summary)?;
    }
    let m = spec.machining();
    let s = &report.simulation;
    writeln!(w, "\nCutting data (`[machining]`): feed = rpm × flutes × chip load ({} mm/tooth roughing, {} mm/tooth finishing), entries at {:.0} % of the feed; roughing step-down {} (pocket) and {} (dimples), stepover {} x D, stock allowance {}; the finishing ball removes in one pass at most {:.3} of material over the dimple field (simulated after the two roughing programs, at ({:.2}, {:.2}); without the dimple roughing it would be the dimple depth plus the allowance, {:.3}).", m.rough_chip_load, m.finish_chip_load, 100.0 * ENTRY_FEED_FRACTION, m.rough_stepdown, m.dimple_stepdown, m.rough_stepover, m.stock_allowance, s.rough_max_left_mm, s.rough_max_left_at[0], s.rough_max_left_at[1], mold_field(&design).corner_z() + m.stock_allowance - lv.dimple_bottom_z)?;
    writeln!(w, "The relief end mill leaves its own radius along each wall between the relief and one tool radius from the corner; a square corner there needs a smaller end mill.\n")?;
    writeln!(w, "## Cutting simulation\n")?;
    writeln!(w, "All {} programs cut into a height field of the stock, one node every {:.4} ({} x {} nodes, {} moves), each node exact for the programmed moves; a residual read off it is within ±{:.5} of the true one (the sagitta of the smallest ball between nodes plus the scallop slope term).\n", programs.len(), s.resolution_mm, s.nodes[0], s.nodes[1], s.moves, s.error_mm)?;
    let verdict = |ok: bool| if ok { "**pass**" } else { "**FAIL**" };
    writeln!(w, "| figure | value | limit | |")?;
    writeln!(w, "|---|---:|---:|---|")?;
    writeln!(
        w,
        "| deepest cut below the nominal floor | {:.5} at ({:.2}, {:.2}) | {:.5} (simulation error) | {} |",
        s.max_gouge_mm,
        s.max_gouge_at[0],
        s.max_gouge_at[1],
        s.error_mm,
        verdict(s.max_gouge_mm <= s.error_mm)
    )?;
    writeln!(w, "| max residual, dimple field (≥ {:.3} from the walls) | {:.5} at ({:.2}, {:.2}) | {:.4} (scallop budget) | {} |", s.field_band_mm, s.max_residual_mm, s.max_residual_at[0], s.max_residual_at[1], s.scallop_budget_mm, verdict(s.max_residual_mm <= s.scallop_budget_mm + s.error_mm))?;
    writeln!(w, "| RMS residual, dimple field | {:.5} | | |", s.rms_residual_mm)?;
    let [lo, hi] = s.lenses_mm;
    let seen = match s.trim_rings {
        0 => "up to the walls: no trim rings".to_string(),
        n => format!(
            "({:.2}, {:.2}) to ({:.2}, {:.2}), inside {n} trim ring{}",
            lo[0],
            lo[1],
            hi[0],
            hi[1],
            if n == 1 { "" } else { "s" }
        ),
    };
    writeln!(
        w,
        "| max residual, every lens's cell ({seen}) | {:.5} at ({:.2}, {:.2}) | {} (mold.tolerance) | {} |",
        s.max_residual_optical_mm,
        s.max_residual_optical_at[0],
        s.max_residual_optical_at[1],
        s.tolerance_mm,
        verdict(s.max_residual_optical_mm <= s.tolerance_mm)
    )?;
    writeln!(
        w,
        "| least material the roughing leaves over the floor | {:.5} at ({:.2}, {:.2}) | ≥ {} − {:.5} (allowance − simulation error) | {} |",
        s.rough_min_left_mm,
        s.rough_min_left_at[0],
        s.rough_min_left_at[1],
        s.stock_allowance_mm,
        s.error_mm,
        verdict(s.rough_min_left_mm >= s.stock_allowance_mm - s.error_mm)
    )?;
    writeln!(
        w,
        "| tool reach into a wall below the top | {:.5} | 0 | {} |",
        s.max_wall_gouge_mm,
        verdict(s.max_wall_gouge_mm <= 0.0)
    )?;
    writeln!(
        w,
        "| polyline below the exact ball path (chord) | {:.6} | {} (machining.chord_tolerance) | {} |",
        s.max_chord_gouge_mm,
        m.chord_tolerance,
        verdict(s.max_chord_gouge_mm <= m.chord_tolerance)
    )?;
    writeln!(w, "\nResidual height map: `{}` (white: on the nominal; darker blue up to mold.tolerance of material left; orange: more; red: a gouge beyond the simulation error).", s.image)?;
    Ok(())
}
