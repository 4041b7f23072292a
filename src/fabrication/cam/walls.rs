//! The pocket walls and the corner reliefs, with the relief end mill (`2·mold.corner_radius`, the
//! tool `fabrication.md` names for the reliefs).
//!
//! Walls: a counter-clockwise contour (material on the tool's right: climb) with the tool tangent to
//! the four walls, from the block top down to the highest floor point in step-downs, each level
//! entered by a ramp along the first wall at the ramp angle, one continuous path; it removes the
//! allowance the roughing left on the walls. Below that height the floor meets the walls in the
//! dimples' arcs, which the rim ball finishes.
//!
//! Reliefs: each is a hole of the tool's own diameter, so it cannot be entered on a helix or a ramp:
//! it is bored in pecks at the entry feed with a centre-cutting end mill (the one plunge in the
//! programs), retracting above the block between pecks to clear chips.
//!
//! What this tool cannot do: along each wall, between where a relief cuts it (`relief_overlap` from
//! the corner) and one tool radius from the corner, it leaves the fillet of its own radius; a square
//! corner there needs a smaller end mill (setup.md says so).

use glam::DVec3;

use super::cavity::Cavity;
use super::{safe_z, CamConfig, Motion, Operation, Program};
use crate::geometry::array::mold_reliefs;
use crate::geometry::design::Design;

pub fn walls(cavity: &Cavity, design: &Design, cfg: &CamConfig) -> Program {
    let tool = cfg.walls;
    let rt = tool.radius();
    let (px, py) = (cavity.pocket.x, cavity.pocket.y);
    let corners = [
        DVec3::new(rt, rt, 0.0),
        DVec3::new(px - rt, rt, 0.0),
        DVec3::new(px - rt, py - rt, 0.0),
        DVec3::new(rt, py - rt, 0.0),
    ];
    let bottom = cavity.floor_top();
    let levels = ((cavity.top_z - bottom) / cfg.rough_stepdown).ceil().max(1.0) as usize;
    let dz = (cavity.top_z - bottom) / levels as f64;
    // The ramp runs along the first wall; it must fit on it.
    let ramp = (dz / cfg.ramp_angle_deg.to_radians().tan()).min(corners[1].x - corners[0].x);
    let at = |c: DVec3, z: f64| DVec3::new(c.x, c.y, z);
    let ramp_end = |z: f64| DVec3::new(rt + ramp, rt, z);
    let safe = safe_z(cavity, cfg);
    let start = at(corners[0], safe);
    let mut m = vec![Motion::Rapid(at(corners[0], cavity.top_z + 1.0))];
    m.push(Motion::Line { to: at(corners[0], cavity.top_z), feed: tool.entry_feed });
    for l in 1..=levels {
        let z = cavity.top_z - dz * l as f64;
        m.push(Motion::Line { to: ramp_end(z), feed: tool.entry_feed });
        for c in [corners[1], corners[2], corners[3], corners[0]] {
            m.push(Motion::Line { to: at(c, z), feed: tool.feed });
        }
    }
    // Clean the last ramp.
    m.push(Motion::Line { to: ramp_end(bottom), feed: tool.feed });
    m.push(Motion::Rapid(at(ramp_end(bottom), safe)));

    let rel = mold_reliefs(design);
    let peck = 0.5 * cfg.rough_stepdown;
    for c in rel.centres {
        let (x, y) = (c[0], c[1]);
        let p = |z: f64| DVec3::new(x, y, z);
        m.push(Motion::Rapid(p(safe)));
        m.push(Motion::Rapid(p(rel.top_z + 1.0)));
        let pecks = ((rel.top_z - rel.bottom_z) / peck).ceil().max(1.0) as usize;
        for k in 1..=pecks {
            let z = rel.top_z - (rel.top_z - rel.bottom_z) * k as f64 / pecks as f64;
            m.push(Motion::Line { to: p(z), feed: tool.entry_feed });
            m.push(Motion::Rapid(p(rel.top_z + 1.0)));
            if k < pecks {
                m.push(Motion::Rapid(p(z + 0.5)));
            }
        }
        m.push(Motion::Rapid(p(safe)));
    }
    let summary = format!(
        "walls and corner reliefs: contour tangent to the walls in {levels} levels of {dz:.3} mm down to z = {bottom:.3} (ramped at {} deg), then the 4 reliefs D{} bored in pecks of {peck} mm to z = {:.3}",
        cfg.ramp_angle_deg, tool.diameter, rel.bottom_z
    );
    Program {
        operation: Operation::Walls,
        tool,
        file: Operation::Walls.file(),
        summary,
        start,
        motions: m,
        strokes: Vec::new(),
    }
}
