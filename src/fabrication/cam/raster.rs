//! Ball-end rasters over the dimple field: the finishing pass (the ball `fabrication` recommends, over
//! the whole field) and the rim pass (the smaller rim ball, in bands along the four walls where the
//! finishing ball cannot reach the outer dimples).
//!
//! Why a parallel raster and not per-dimple spirals: the dimples meet in sharp ridges, and a spiral per
//! dimple must still finish each ridge from both sides and link 1089 spirals (a retract and entry per
//! dimple), while a raster crosses the ridges in one continuous pass per line; its stepover is set at
//! the steepest point (the fabrication table's raster stepover), so the scallop budget holds
//! everywhere, and on each line the stretch over each dimple is one exact arc.
//!
//! Each line is sampled every `δ = √(8·ε·r)` (ε the chord tolerance: the sagitta of a chord of length
//! δ on a centre path of radius r, the ridge crossing's); the ball centre at every sample is the exact
//! drop-cutter of [`Cavity::ball_centre`]. Where a chord's midpoint is still more than ε off the exact
//! path (near the corners, where the path turns faster), the step is halved, up to three times. A run of samples resting on one
//! dimple face lies on one circle (the offset sphere cut by the line's vertical plane), written as
//! one G18/G19 arc; the ridge crossings in between are polylines through the exact samples.

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::cavity::{Cavity, Contact};
use super::{safe_z, Along, CamConfig, Motion, Operation, Plane, Program, RimPass, Stroke, Tool};

/// `n` evenly spaced offsets from `lo` to `hi` with spacing at most `max_step` (both ends included).
fn offsets(lo: f64, hi: f64, max_step: f64) -> Vec<f64> {
    if hi <= lo {
        return vec![lo];
    }
    let n = ((hi - lo) / max_step).ceil().max(1.0) as usize;
    (0..=n).map(|k| lo + (hi - lo) * k as f64 / n as f64).collect()
}

/// The height the links between lines run at: clear of all stock the roughing left.
fn link_z(cavity: &Cavity, cfg: &CamConfig) -> f64 {
    cavity.floor_top() + cfg.stock_allowance + 1.0
}

/// Appends the tool-tip moves of one raster line from `a` to `b` (same y for [`Along::X`], same x for
/// [`Along::Y`]), from its first point: arcs and lines through the exact samples.
fn push_line(cavity: &Cavity, tool: &Tool, a: DVec2, b: DVec2, along: Along, chord: f64, out: &mut Vec<Motion>) {
    let r = tool.radius();
    let delta = (8.0 * chord * r).sqrt();
    let n = (a.distance(b) / delta).ceil().max(1.0) as usize;
    let samples: Vec<(DVec3, Contact)> = (0..=n)
        .map(|k| {
            let p = a.lerp(b, k as f64 / n as f64);
            let (z, c) = cavity.ball_centre(p.x, p.y, r);
            (DVec3::new(p.x, p.y, z - r), c)
        })
        .collect();
    let plane = match along {
        Along::X => Plane::Xz,
        Along::Y => Plane::Yz,
    };
    let (feed, big_r, f) = (tool.feed, cavity.field.radius, &cavity.field);
    let mut k = 1;
    while k < samples.len() {
        if let Contact::Face(i, j) = samples[k - 1].1 {
            // Extend the run of samples resting on this face.
            let mut e = k;
            while e < samples.len() && samples[e].1 == Contact::Face(i, j) {
                e += 1;
            }
            if e - 1 > k - 1 {
                let (from, to) = (samples[k - 1].0, samples[e - 1].0);
                let c = f.centre(i, j);
                // The ball-centre circle in the line's vertical plane, lowered by r to the tip.
                let centre = match along {
                    Along::X => DVec3::new(c.x, from.y, c.z - r),
                    Along::Y => DVec3::new(from.x, c.y, c.z - r),
                };
                debug_assert!(((from - centre).length() - (to - centre).length()).abs() < 1e-9 * big_r);
                let (a0, b0, _) = super::plane_coords(plane, from - centre);
                let (a1, b1, _) = super::plane_coords(plane, to - centre);
                out.push(Motion::Arc { to, centre, plane, ccw: a0 * b1 - b0 * a1 > 0.0, feed });
                k = e;
                continue;
            }
        }
        refine(cavity, r, samples[k - 1].0, samples[k].0, chord, MAX_REFINE, feed, out);
        k += 1;
    }
}

/// Deepest halving of a sample step on the ridges: segments stay at least `δ/2³` long (≈ 20 µm for
/// the default ball), which a controller follows.
const MAX_REFINE: u32 = 3;

/// A line to `b` from `a` (both exact tip positions), halved while its midpoint is more than `chord`
/// off the exact path (the ridge and corner crossings, where the centre path turns fastest).
#[allow(clippy::too_many_arguments)] // the recursion carries the line's fixed parts
fn refine(cavity: &Cavity, r: f64, a: DVec3, b: DVec3, chord: f64, depth: u32, feed: f64, out: &mut Vec<Motion>) {
    let mid = a.lerp(b, 0.5);
    let exact = DVec3::new(mid.x, mid.y, cavity.ball_centre(mid.x, mid.y, r).0 - r);
    if depth > 0 && (exact.z - mid.z).abs() > chord {
        refine(cavity, r, a, exact, chord, depth - 1, feed, out);
        refine(cavity, r, exact, b, chord, depth - 1, feed, out);
    } else {
        out.push(Motion::Line { to: b, feed });
    }
}

/// A zigzag over `lines` (each from its start to its end point), linked above the stock.
fn raster_program(
    cavity: &Cavity,
    cfg: &CamConfig,
    tool: &Tool,
    op: Operation,
    lines: &[(DVec2, DVec2, Along)],
    summary: String,
) -> Program {
    let (safe, link) = (safe_z(cavity, cfg), link_z(cavity, cfg));
    let r = tool.radius();
    let first = lines[0].0;
    // Each line's entry height and cutting moves depend on the line alone: computed in parallel, then
    // linked in order.
    let cut: Vec<(f64, Vec<Motion>)> = lines
        .par_iter()
        .map(|&(a, b, along)| {
            let mut out = Vec::new();
            push_line(cavity, tool, a, b, along, cfg.chord_tolerance, &mut out);
            (cavity.ball_centre(a.x, a.y, r).0 - r, out)
        })
        .collect();
    // Sized once: the finishing program holds a million and a half moves.
    let mut m = Vec::with_capacity(cut.iter().map(|(_, c)| c.len() + 3).sum::<usize>() + 2);
    m.push(Motion::Rapid(DVec3::new(first.x, first.y, link)));
    let mut strokes = Vec::with_capacity(lines.len());
    for (&(a, b, along), (z0, moves)) in lines.iter().zip(cut) {
        let at = m.last().map(|m| m.end()).unwrap_or_default();
        if at.truncate() != a {
            m.push(Motion::Line { to: DVec3::new(a.x, a.y, link), feed: tool.feed });
        }
        m.push(Motion::Line { to: DVec3::new(a.x, a.y, z0), feed: tool.entry_feed });
        let first = m.len();
        m.extend(moves);
        let offset = if along == Along::X { a.y } else { a.x };
        strokes.push(Stroke { along, offset, motions: first..m.len() });
        m.push(Motion::Line { to: DVec3::new(b.x, b.y, link), feed: tool.feed });
    }
    let last = m.last().map(|m| m.end()).unwrap_or_default();
    m.push(Motion::Rapid(DVec3::new(last.x, last.y, safe)));
    Program {
        operation: op,
        tool: *tool,
        file: op.file(),
        summary,
        start: DVec3::new(first.x, first.y, safe),
        motions: m,
        strokes,
    }
}

/// The finishing raster: lines along x, `r` from the walls, zigzag.
pub fn finish(cavity: &Cavity, cfg: &CamConfig) -> Program {
    let tool = cfg.finish;
    let r = tool.radius();
    let (px, py) = (cavity.pocket.x, cavity.pocket.y);
    let ys = offsets(r, py - r, cfg.finish_stepover);
    let lines: Vec<(DVec2, DVec2, Along)> = ys
        .iter()
        .enumerate()
        .map(|(k, &y)| {
            let (a, b) = (DVec2::new(r, y), DVec2::new(px - r, y));
            if k % 2 == 0 {
                (a, b, Along::X)
            } else {
                (b, a, Along::X)
            }
        })
        .collect();
    let summary = format!(
        "finish the dimple field: {} raster lines along x, stepover {:.4} mm (at most the fabrication table's {:.4} mm for the scallop budget {} mm)",
        ys.len(),
        (py - 2.0 * r) / (ys.len() - 1).max(1) as f64,
        cfg.finish_stepover,
        cfg.scallop
    );
    raster_program(cavity, cfg, &tool, Operation::Finish, &lines, summary)
}

/// The rim pass: in a band along each wall, lines parallel to it from the rim ball touching the wall
/// (`r_rim` off it) to where the finishing ball's first line runs (`r_finish` off it).
pub fn rim(cavity: &Cavity, cfg: &CamConfig, rim: &RimPass) -> Program {
    let tool = rim.tool;
    let (r, rf) = (tool.radius(), cfg.finish.radius());
    let (px, py) = (cavity.pocket.x, cavity.pocket.y);
    let band = offsets(r, rf.max(r), rim.stepover);
    let mut lines = Vec::new();
    // South, east, north, west; each band walked in a zigzag.
    for (k, &o) in band.iter().enumerate() {
        let (a, b) = (DVec2::new(r, o), DVec2::new(px - r, o));
        lines.push(if k % 2 == 0 { (a, b, Along::X) } else { (b, a, Along::X) });
    }
    for (k, &o) in band.iter().enumerate() {
        let (a, b) = (DVec2::new(px - o, r), DVec2::new(px - o, py - r));
        lines.push(if k % 2 == 0 { (a, b, Along::Y) } else { (b, a, Along::Y) });
    }
    for (k, &o) in band.iter().enumerate() {
        let (a, b) = (DVec2::new(px - r, py - o), DVec2::new(r, py - o));
        lines.push(if k % 2 == 0 { (a, b, Along::X) } else { (b, a, Along::X) });
    }
    for (k, &o) in band.iter().enumerate() {
        let (a, b) = (DVec2::new(o, py - r), DVec2::new(o, r));
        lines.push(if k % 2 == 0 { (a, b, Along::Y) } else { (b, a, Along::Y) });
    }
    let summary = format!(
        "rim pass: {} lines along each wall, {:.3} to {:.3} mm off it, where the D{} mm ball cannot reach",
        band.len(),
        r,
        rf.max(r),
        cfg.finish.diameter
    );
    raster_program(cavity, cfg, &tool, Operation::Rim, &lines, summary)
}

/// Largest amount (mm) by which a programmed line segment of a raster runs below the exact ball-tip
/// path (the chord error on convex stretches), measured at the midpoint and quarter points of every
/// feed segment on the floor.
pub fn max_chord_gouge(cavity: &Cavity, p: &Program) -> f64 {
    let r = p.tool.radius();
    let floor_top = cavity.floor_top();
    let moves: Vec<(DVec3, &Motion)> = p.walk().collect();
    moves
        .par_iter()
        .map(|&(from, m)| {
            let Motion::Line { to, .. } = *m else { return 0.0 };
            if from.truncate() == to.truncate() || from.z > floor_top || to.z > floor_top {
                return 0.0;
            }
            [0.25, 0.5, 0.75]
                .into_iter()
                .map(|t| {
                    let q = from.lerp(to, t);
                    cavity.ball_centre(q.x, q.y, r).0 - r - q.z
                })
                .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_cover_the_range_within_the_step() {
        let o = offsets(3.0, 10.0, 0.5);
        assert_eq!((o[0], *o.last().unwrap()), (3.0, 10.0));
        assert!(o.windows(2).all(|w| w[1] - w[0] <= 0.5 + 1e-12));
        assert_eq!(o.len(), 15);
    }
}
