//! The `fabrication` section of `build.json`, which `fabrication.md` and the shop drawing render too:
//! the ball-end mill table, the shrinkage registration and the design-for-manufacture warnings.
//! Serialized data: [`crate::fabrication::machining`] computes the plain [`MachiningAids`], this is
//! its `From` mapping. Field names and order are the JSON's.

use serde::Serialize;

use crate::fabrication::machining::{BallChoice, BallOption, MachiningAids, Registration, Warning};

/// One row of the ball-end mill table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BallRow {
    pub diameter_mm: f64,
    pub radius_mm: f64,
    pub usable: bool,
    /// Why the ball is not usable, when it is not.
    pub limited_by: Option<String>,
    /// Stepover along the surface for the scallop target (approximation); `None` if unusable.
    pub stepover_mm: Option<f64>,
    /// Horizontal stepover of a parallel-planes raster: the surface stepover scaled to the ball
    /// centres' offset sphere, `(R − r)/R`, times the cosine of the steepest slope of the dimple (at
    /// the cell corner), so the scallop target holds everywhere (the cutting simulation checks it).
    pub raster_stepover_mm: Option<f64>,
    /// Exact scallop height at `stepover_mm`.
    pub exact_scallop_mm: Option<f64>,
    /// Raster passes across one cell and the approximate finishing path over the whole pocket (m).
    pub passes_per_cell: Option<u32>,
    pub finishing_path_m: Option<f64>,
    /// Width along the pocket walls that this ball cannot finish (see
    /// [`wall_fillet_band`](crate::fabrication::rules::wall_fillet_band)).
    pub wall_fillet_band_mm: Option<f64>,
    /// Height of the material this ball leaves against a wall, at an outer dimple's middle (see
    /// [`wall_fillet_height`](crate::fabrication::rules::wall_fillet_height)).
    pub wall_fillet_height_mm: Option<f64>,
    /// Depth from the block top to the dimple bottoms over the tool diameter.
    pub reach_to_diameter: f64,
}

/// Ball-end mill choice for finishing the dimples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BallEndMill {
    /// Dimple (cavity) sphere radius, `s·R`.
    pub cavity_radius_mm: f64,
    /// Concave corner radius of the pocket (the corner-relief end mill), when the spec has one.
    pub pocket_corner_radius_mm: Option<f64>,
    /// Largest usable ball radius: `min(s·R, pocket corner radius)` (the same tool is assumed to
    /// finish the pocket walls and their corner reliefs).
    pub max_radius_mm: f64,
    pub scallop_fraction_of_tolerance: f64,
    /// Scallop target: `SCALLOP_FRACTION × mold.tolerance`.
    pub scallop_target_mm: f64,
    /// Steepest dimple slope (at the cell corners), degrees.
    pub max_slope_deg: f64,
    /// Depth the tool must reach: block top to the dimple bottoms.
    pub reach_depth_mm: f64,
    /// Largest usable standard diameter (fewest passes over the inner dimples), `None` if none fits.
    pub recommended_diameter_mm: Option<f64>,
    /// `mold.trim_rings` and their width from the walls to the lenses (mm): the sacrificial dimples
    /// that hold the walls' fillet and are trimmed off the casting.
    pub trim_rings: u32,
    pub trim_ring_width_mm: f64,
    /// The tool for a finishing pass along the pocket walls, when the trim rings do not hold the
    /// recommended ball's fillet: the largest usable standard diameter whose wall fillet band stays
    /// within `MAX_FILLET_BAND_FRACTION` of the pitch. `None` when no pass is needed or no ball fits.
    pub rim_diameter_mm: Option<f64>,
    pub table: Vec<BallRow>,
}

/// Registration of the sheet's holes to the lens axes under a shrinkage error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShrinkageRegistration {
    pub linear_shrinkage: f64,
    /// Scale applied to the cavity, `1/(1 − shrinkage)`.
    pub cavity_scale: f64,
    /// The error band in the shrinkage assumption (absolute, ± fraction).
    pub shrinkage_error: f64,
    /// Distance from the array centre to the outermost lens axis along the longer side, and to
    /// the corner lens axis.
    pub centre_to_edge_lens_mm: f64,
    pub centre_to_corner_lens_mm: f64,
    /// Misregistration `ρ·δ/(1 − shrinkage)` at those lenses for δ = ±`shrinkage_error`, with the
    /// sheet aligned at the array centre (best case; aligned at one corner the far corner sees twice
    /// the corner figure).
    pub edge_misregistration_mm: f64,
    pub corner_misregistration_mm: f64,
    pub hole_radius_mm: f64,
    /// Largest shrinkage error that keeps the corner lenses within a hole radius of their holes.
    pub max_shrinkage_error_for_hole_radius: f64,
}

/// A design-for-manufacture warning: not an error (the files are still written), but something the
/// shop or the designer should look at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DfmWarning {
    pub code: &'static str,
    pub message: String,
}

/// Everything `fabrication.md` and the `fabrication` section of `build.json` say.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fabrication {
    pub ball_end_mill: BallEndMill,
    pub shrinkage: ShrinkageRegistration,
    /// ISO 1101 / ASME Y14.5 surface-profile zone width for the dimples: `2 × mold.tolerance`.
    pub profile_tolerance_zone_mm: f64,
    pub warnings: Vec<DfmWarning>,
}

impl From<&BallOption> for BallRow {
    fn from(b: &BallOption) -> Self {
        BallRow {
            diameter_mm: b.diameter_mm,
            radius_mm: b.radius_mm,
            usable: b.usable,
            limited_by: b.limited_by.clone(),
            stepover_mm: b.stepover_mm,
            raster_stepover_mm: b.raster_stepover_mm,
            exact_scallop_mm: b.exact_scallop_mm,
            passes_per_cell: b.passes_per_cell,
            finishing_path_m: b.finishing_path_m,
            wall_fillet_band_mm: b.wall_fillet_band_mm,
            wall_fillet_height_mm: b.wall_fillet_height_mm,
            reach_to_diameter: b.reach_to_diameter,
        }
    }
}

impl From<&BallChoice> for BallEndMill {
    fn from(b: &BallChoice) -> Self {
        BallEndMill {
            cavity_radius_mm: b.cavity_radius_mm,
            pocket_corner_radius_mm: b.pocket_corner_radius_mm,
            max_radius_mm: b.max_radius_mm,
            scallop_fraction_of_tolerance: b.scallop_fraction_of_tolerance,
            scallop_target_mm: b.scallop_target_mm,
            max_slope_deg: b.max_slope_deg,
            reach_depth_mm: b.reach_depth_mm,
            recommended_diameter_mm: b.recommended_diameter_mm,
            trim_rings: b.trim_rings,
            trim_ring_width_mm: b.trim_ring_width_mm,
            rim_diameter_mm: b.rim_diameter_mm,
            table: b.table.iter().map(BallRow::from).collect(),
        }
    }
}

impl From<&Registration> for ShrinkageRegistration {
    fn from(r: &Registration) -> Self {
        ShrinkageRegistration {
            linear_shrinkage: r.linear_shrinkage,
            cavity_scale: r.cavity_scale,
            shrinkage_error: r.shrinkage_error,
            centre_to_edge_lens_mm: r.centre_to_edge_lens_mm,
            centre_to_corner_lens_mm: r.centre_to_corner_lens_mm,
            edge_misregistration_mm: r.edge_misregistration_mm,
            corner_misregistration_mm: r.corner_misregistration_mm,
            hole_radius_mm: r.hole_radius_mm,
            max_shrinkage_error_for_hole_radius: r.max_shrinkage_error_for_hole_radius,
        }
    }
}

impl From<&Warning> for DfmWarning {
    fn from(w: &Warning) -> Self {
        DfmWarning { code: w.code, message: w.message.clone() }
    }
}

impl From<&MachiningAids> for Fabrication {
    fn from(a: &MachiningAids) -> Self {
        Fabrication {
            ball_end_mill: (&a.ball_end_mill).into(),
            shrinkage: (&a.shrinkage).into(),
            profile_tolerance_zone_mm: a.profile_tolerance_zone_mm,
            warnings: a.warnings.iter().map(DfmWarning::from).collect(),
        }
    }
}
