//! Dimple roughing: below the pocket level (`stock_allowance` above the grid corners, where
//! [`super::rough`] stops) each dimple is cleared with the small flat end mill
//! (`machining.dimple_diameter`) in z-levels that keep the allowance above the exact cavity.
//!
//! Why z-levels of circles per dimple and not a z-level raster: below the cell edges' height the
//! dimples are separate bowls, so a raster line would lift over every ridge (a retract and an entry
//! per dimple and line), while one dimple's levels are concentric circles about its axis joined by
//! short radial steps: one helical entry per level, no lift inside a dimple, one link per dimple,
//! every move an exact `G2`/`G3` arc; both clear the same area at the same stepover, so the circles'
//! path is the shorter by the links.
//!
//! Why it keeps the allowance (exactly, no sampling): at depth `z'` the floor is at or below `z'` on
//! the disc of radius `ρ(z') = √(R² − (c_z − z')²)` about a cell's axis (a point of that disc in a
//! neighbouring cell is nearer that cell's axis, so its own cap is lower still). A flat tool of radius
//! `r` with its tip at `z` and its axis within `ρ(z − allowance) − r` of the cell's axis therefore
//! stands on nothing closer than the allowance. Each level's circles stay within that radius (and, in
//! the outer cells, within `pitch/2 − r − allowance` of the axis, so the allowance holds on the walls).
//!
//! Each level is entered on a helix of radius `D/4` (no plunge; the helix covers the axis) from the
//! level above, counter-clockwise, then cleared by counter-clockwise circles outwards: the uncut
//! material is outside the circle, on the tool's right, which with a clockwise spindle is climb
//! milling. The deepest level is the lowest at which the helix still fits, so what the finishing ball
//! removes is at most one level plus the allowance, or the bowl left under the deepest helix.

use glam::DVec3;

use super::cavity::Cavity;
use super::{circle, helix, safe_z, CamConfig, Motion, Operation, Program};

/// Height above the pocket level at which the tool moves between dimples.
const LINK_LIFT: f64 = 1.0;

/// The tip heights of the dimple levels, from the pocket level down: equal steps of at most
/// `dimple_stepdown` to the lowest level at which the helix (radius `D/4`) still keeps the allowance.
pub fn levels(cavity: &Cavity, cfg: &CamConfig) -> Vec<f64> {
    let f = &cavity.field;
    let (rt, allow) = (cfg.dimples.radius(), cfg.stock_allowance);
    let top = cavity.floor_top() + allow;
    let lowest = f.centre_z - (f.radius * f.radius - (1.5 * rt).powi(2)).sqrt() + allow;
    let n = ((top - lowest) / cfg.dimple_stepdown).ceil().max(1.0) as usize;
    (1..=n).map(|k| top - (top - lowest) * k as f64 / n as f64).collect()
}

/// Largest distance of the tool axis from cell `(i, j)`'s axis at tip height `z`.
pub fn reach(cavity: &Cavity, cfg: &CamConfig, i: u32, j: u32, z: f64) -> f64 {
    let f = &cavity.field;
    let (rt, allow) = (cfg.dimples.radius(), cfg.stock_allowance);
    let depth = f.centre_z - (z - allow);
    let q = (f.radius * f.radius - depth * depth).max(0.0).sqrt() - rt;
    let outer = i == 0 || j == 0 || i + 1 == f.cols || j + 1 == f.rows;
    if outer {
        q.min(0.5 * f.pitch - rt - allow)
    } else {
        q
    }
}

/// The dimple-roughing program, cells in rows along x, alternating direction.
pub fn dimples(cavity: &Cavity, cfg: &CamConfig) -> Program {
    let tool = cfg.dimples;
    let f = &cavity.field;
    let rh = 0.5 * tool.radius();
    let step = tool.diameter * cfg.rough_stepover;
    let top = cavity.floor_top() + cfg.stock_allowance;
    let link = top + LINK_LIFT;
    let zs = levels(cavity, cfg);
    let cells: Vec<(u32, u32)> = (0..f.rows)
        .flat_map(|j| {
            let row: Vec<(u32, u32)> = if j % 2 == 0 {
                (0..f.cols).map(|i| (i, j)).collect()
            } else {
                (0..f.cols).rev().map(|i| (i, j)).collect()
            };
            row
        })
        .collect();
    let safe = safe_z(cavity, cfg);
    let entry = |i: u32, j: u32| {
        let c = f.centre(i, j);
        DVec3::new(c.x + rh, c.y, link)
    };
    let start = DVec3::new(entry(0, 0).x, entry(0, 0).y, safe);
    let mut m = Vec::new();
    for &(i, j) in &cells {
        let e = entry(i, j);
        m.push(Motion::Rapid(e));
        m.push(Motion::Rapid(DVec3::new(e.x, e.y, top + 0.2)));
        m.push(Motion::Line { to: DVec3::new(e.x, e.y, top), feed: tool.entry_feed });
        let c = f.centre(i, j);
        let mut z_prev = top;
        for &z in &zs {
            helix(&mut m, c, rh, z_prev, z, cfg.ramp_angle_deg, &tool);
            let at = DVec3::new(c.x, c.y, z);
            // Circles outwards in equal steps of at most the stepover, to the level's reach.
            let q = reach(cavity, cfg, i, j, z);
            let n = ((q - rh) / step).ceil().max(0.0) as usize;
            for k in 1..=n {
                let r = rh + (q - rh) * k as f64 / n as f64;
                m.push(Motion::Line { to: DVec3::new(c.x + r, c.y, z), feed: tool.feed });
                circle(&mut m, at, r, tool.feed);
            }
            if n > 0 {
                m.push(Motion::Line { to: DVec3::new(c.x + rh, c.y, z), feed: tool.feed });
            }
            z_prev = z;
        }
        m.push(Motion::Rapid(DVec3::new(e.x, e.y, link)));
    }
    let last = m.last().map(|m| m.end()).unwrap_or(start);
    m.push(Motion::Rapid(DVec3::new(last.x, last.y, safe)));
    let summary = format!(
        "rough the {} dimples: {} levels of {:.3} mm from z = {:.3} down to z = {:.3} ({} mm above the exact cavity under the tool), helical entry at {} deg on radius {:.3} mm, climb circles of stepover at most {:.3} mm",
        cells.len(),
        zs.len(),
        (top - zs[zs.len() - 1]) / zs.len() as f64,
        top,
        zs[zs.len() - 1],
        cfg.stock_allowance,
        cfg.ramp_angle_deg,
        rh,
        step
    );
    Program {
        operation: Operation::Dimples,
        tool,
        file: Operation::Dimples.file(),
        summary,
        start,
        motions: m,
        strokes: Vec::new(),
    }
}
