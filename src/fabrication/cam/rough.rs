//! Roughing: the pocket cleared with the flat rough end mill in equal step-downs from the block top to
//! `stock_allowance` above the highest floor point (the grid corners), keeping the allowance from the
//! walls too, so no cut comes near the finished surface.
//!
//! Each level is entered on a helix (no plunge) at the level's first corner and cleared by one-way
//! passes along +x stepping towards −y: the uncut material is always on the tool's right, which with
//! a clockwise spindle is climb milling. Between passes the tool returns over the pass just cut,
//! 0.2 mm above it, and steps over sideways at the cut depth, so it never plunges into stock.
//!
//! The dimple field below that level is left to the finishing ball: a flat end mill that fits the
//! pocket cannot enter a 7 mm dimple (its bottom would touch the ridges), and the depth the ball then
//! removes (the dimple depth plus the allowance) is stated in setup.md.

use glam::DVec3;

use super::cavity::Cavity;
use super::{helix, safe_z, CamConfig, Motion, Operation, Program};

/// Height above a cut pass at which the tool returns over it.
const RETURN_LIFT: f64 = 0.2;

/// The roughing program; the spec guarantees the tool fits the pocket with the allowance.
pub fn rough(cavity: &Cavity, cfg: &CamConfig) -> Program {
    let tool = cfg.rough;
    let (rt, allow) = (tool.radius(), cfg.stock_allowance);
    let (lo_x, hi_x) = (rt + allow, cavity.pocket.x - rt - allow);
    let (lo_y, hi_y) = (rt + allow, cavity.pocket.y - rt - allow);
    let bottom = cavity.floor_top() + allow;
    let levels = ((cavity.top_z - bottom) / cfg.rough_stepdown).ceil().max(1.0) as usize;
    let step = tool.diameter * cfg.rough_stepover;
    let passes = ((hi_y - lo_y) / step).ceil().max(1.0) as usize;
    let ys: Vec<f64> = (0..=passes).map(|k| hi_y - (hi_y - lo_y) * k as f64 / passes as f64).collect();
    // Helix radius: half the tool radius, within the level's region.
    let rh = (0.5 * rt).min(0.5 * (hi_x - lo_x)).min(0.5 * (hi_y - lo_y));
    let hc = DVec3::new(lo_x + rh, hi_y - rh, 0.0);
    let safe = safe_z(cavity, cfg);
    let start = DVec3::new(hc.x + rh, hc.y, safe);
    let mut m = vec![Motion::Rapid(DVec3::new(start.x, start.y, cavity.top_z + 1.0))];
    m.push(Motion::Line { to: DVec3::new(start.x, start.y, cavity.top_z), feed: tool.entry_feed });
    let mut z_prev = cavity.top_z;
    for l in 1..=levels {
        let z = cavity.top_z - (cavity.top_z - bottom) * l as f64 / levels as f64;
        helix(&mut m, hc, rh, z_prev, z, cfg.ramp_angle_deg, &tool);
        m.push(Motion::Line { to: DVec3::new(lo_x, hi_y, z), feed: tool.feed });
        for (k, &y) in ys.iter().enumerate() {
            if k > 0 {
                // Step over sideways at the cut depth.
                m.push(Motion::Line { to: DVec3::new(lo_x, y, z), feed: tool.feed });
            }
            m.push(Motion::Line { to: DVec3::new(hi_x, y, z), feed: tool.feed });
            if k + 1 < ys.len() {
                m.push(Motion::Line { to: DVec3::new(hi_x, y, z + RETURN_LIFT), feed: tool.feed });
                m.push(Motion::Rapid(DVec3::new(lo_x, y, z + RETURN_LIFT)));
                m.push(Motion::Line { to: DVec3::new(lo_x, y, z), feed: tool.entry_feed });
            }
        }
        // Back to the helix start over the cleared level.
        m.push(Motion::Line { to: DVec3::new(hi_x, lo_y, z + RETURN_LIFT), feed: tool.feed });
        m.push(Motion::Rapid(DVec3::new(hc.x + rh, hc.y, z + RETURN_LIFT)));
        m.push(Motion::Line { to: DVec3::new(hc.x + rh, hc.y, z), feed: tool.entry_feed });
        z_prev = z;
    }
    let last = m.last().map(|m| m.end()).unwrap_or_default();
    m.push(Motion::Rapid(DVec3::new(last.x, last.y, safe)));
    let summary = format!(
        "rough the pocket: {levels} levels of {:.3} mm down to z = {:.3} ({} mm above the highest floor point), {} passes of stepover {:.3} mm, helical entry at {} deg",
        (cavity.top_z - bottom) / levels as f64,
        bottom,
        allow,
        ys.len(),
        (hi_y - lo_y) / passes as f64,
        cfg.ramp_angle_deg
    );
    Program {
        operation: Operation::Rough,
        tool,
        file: Operation::Rough.file(),
        summary,
        start,
        motions: m,
        strokes: Vec::new(),
    }
}
