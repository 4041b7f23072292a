//! The `machining` section of `build.json`: one entry per G-code program and the cutting simulation's
//! figures, mapped from [`crate::fabrication::cam::Machined`] ([`MachiningReport::new`]); deterministic (no timings:
//! the stage's wall clock is in `timings_ms` with the other stages). Field names and order are the JSON's.

use serde::Serialize;

use crate::fabrication::cam::{Machined, RESIDUAL_IMAGE};

/// A program's tool.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToolReport {
    /// "flat" or "ball".
    pub kind: &'static str,
    pub diameter: f64,
    pub number: u32,
    pub flutes: u32,
    pub spindle_rpm: f64,
    pub feed_mm_min: f64,
}

/// One G-code program.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProgramReport {
    pub file: String,
    /// "rough", "dimples", "walls", "finish" or "rim".
    pub operation: &'static str,
    pub tool: ToolReport,
    /// Lines of the program file.
    pub lines: usize,
    pub path_length_mm: f64,
    /// Estimated from feed, path length and the machine model (setup.md states it).
    pub cycle_time_s: f64,
}

/// The cutting simulation against the exact cavity (mm; positions in the mold frame).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationReport {
    pub resolution_mm: f64,
    pub error_mm: f64,
    pub max_gouge_mm: f64,
    pub max_gouge_at: [f64; 2],
    /// Over the dimple field the finishing ball reaches (at least `field_band_mm` from the walls).
    pub max_residual_mm: f64,
    pub max_residual_at: [f64; 2],
    pub rms_residual_mm: f64,
    /// Over everything the optics sees: every lens's cell, the rectangle `lenses_mm` (`[lo, hi]` in
    /// the mold frame), inside `trim_rings` rings of sacrificial dimples (none: right up to the walls).
    pub max_residual_optical_mm: f64,
    pub max_residual_optical_at: [f64; 2],
    pub lenses_mm: [[f64; 2]; 2],
    pub trim_rings: u32,
    pub field_band_mm: f64,
    pub scallop_budget_mm: f64,
    pub tolerance_mm: f64,
    /// Largest reach of a tool below the block top into a pocket wall (0: none).
    pub max_wall_gouge_mm: f64,
    /// Largest measured chord error of the finishing and rim polylines below the exact path.
    pub max_chord_gouge_mm: f64,
    /// The roughing programs ("rough", "dimples") alone: least material left over the exact floor
    /// anywhere in the pocket (must be at least `stock_allowance_mm − error_mm`), and most over the
    /// dimple field (what the finishing ball removes).
    pub stock_allowance_mm: f64,
    pub rough_min_left_mm: f64,
    pub rough_min_left_at: [f64; 2],
    pub rough_max_left_mm: f64,
    pub rough_max_left_at: [f64; 2],
    pub nodes: [usize; 2],
    pub moves: usize,
    /// The residual height map beside build.json.
    pub image: String,
}

/// `build.json`'s `machining`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MachiningReport {
    pub programs: Vec<ProgramReport>,
    pub simulation: SimulationReport,
    /// The machine model of the cycle times, in words.
    pub cycle_time_model: String,
}

impl MachiningReport {
    /// `m`'s programs and simulation as `build.json` has them, for a mold of `trim_rings` rings and
    /// profile tolerance `tolerance` (mm); `lines[k]` is the line count of program `k` as encoded.
    /// `lines` and `times` (path length mm, cycle time s) per program, in order.
    pub fn new(m: &Machined, trim_rings: u32, tolerance: f64, lines: &[usize], times: &[(f64, f64)]) -> Self {
        let s = &m.simulation;
        let xy = |p: glam::DVec2| [p.x, p.y];
        MachiningReport {
            programs: m
                .programs
                .iter()
                .zip(lines)
                .zip(times)
                .map(|((p, &lines), &(path_length_mm, cycle_time_s))| ProgramReport {
                    file: p.file.to_string(),
                    operation: p.operation.name(),
                    tool: ToolReport {
                        kind: p.tool.kind.name(),
                        diameter: p.tool.diameter,
                        number: p.tool.number,
                        flutes: p.tool.flutes,
                        spindle_rpm: p.tool.spindle_rpm,
                        feed_mm_min: p.tool.feed,
                    },
                    lines,
                    path_length_mm,
                    cycle_time_s,
                })
                .collect(),
            simulation: SimulationReport {
                resolution_mm: s.field.spacing,
                error_mm: s.error,
                max_gouge_mm: s.max_gouge,
                max_gouge_at: xy(s.max_gouge_at),
                max_residual_mm: s.max_residual,
                max_residual_at: xy(s.max_residual_at),
                rms_residual_mm: s.rms_residual,
                max_residual_optical_mm: s.max_residual_optical,
                max_residual_optical_at: xy(s.max_residual_optical_at),
                lenses_mm: m.cavity.lenses.map(xy),
                trim_rings,
                field_band_mm: s.field_band,
                scallop_budget_mm: m.config.scallop,
                tolerance_mm: tolerance,
                max_wall_gouge_mm: s.max_wall_gouge,
                max_chord_gouge_mm: m.chord_gouge,
                stock_allowance_mm: m.config.stock_allowance,
                rough_min_left_mm: s.roughing.min_left,
                rough_min_left_at: xy(s.roughing.min_left_at),
                rough_max_left_mm: s.roughing.max_left,
                rough_max_left_at: xy(s.roughing.max_left_at),
                nodes: [s.field.nx, s.field.ny],
                moves: s.moves,
                image: RESIDUAL_IMAGE.to_string(),
            },
            cycle_time_model: super::setup_md::cycle_time_model(&m.config),
        }
    }
}
