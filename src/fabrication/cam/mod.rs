//! Toolpaths for the mold and the cutting simulation that proves them. One module per operation:
//! [`rough`] (flat end mill: the pocket in step-downs above a stock allowance), [`dimples`] (a smaller
//! flat end mill: each dimple in z-levels above the same allowance), [`raster`] (the ball
//! finishing of the dimple field and the rim pass along the walls, from the exact drop-cutter of
//! [`cavity`]), [`walls`] (the wall contour and the corner reliefs with the relief end mill);
//! [`simulate`] cuts them all into a height field of the stock and compares it with the exact
//! cavity; [`front`] turns one cell of the simulated cavity into a lens front error for the check;
//! the G-code writer is [`gcode`]; `report::setup_md` renders `setup.md` and `report::machining` maps
//! [`Machined`] to `build.json`'s `machining`.
//!
//! Coordinates are the mold frame of `mold.step` (block bottom at `z = 0`, pocket from the origin) and
//! program the tool tip (tool length measured to the tip), so a program can be checked against the
//! STEP directly. No IO here.

pub mod cavity;
pub mod dimples;
pub mod front;
pub mod gcode;
pub mod raster;
pub mod residual_map;
pub mod rough;
pub mod simulate;
pub mod walls;

use glam::DVec3;

use crate::fabrication::{machining, rules, Job};
use crate::geometry::design::Design;
use cavity::Cavity;

/// Flat or ball-end mill.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToolKind {
    Flat,
    Ball,
}

impl ToolKind {
    pub fn name(self) -> &'static str {
        match self {
            ToolKind::Flat => "flat",
            ToolKind::Ball => "ball",
        }
    }
}

/// One tool with its cutting data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tool {
    /// Tool number (`Tn M6`, the tool table's pocket).
    pub number: u32,
    pub kind: ToolKind,
    pub diameter: f64,
    pub flutes: u32,
    pub spindle_rpm: f64,
    /// Cutting feed (mm/min): rpm × flutes × chip load.
    pub feed: f64,
    /// Entry feed (helix, ramp, plunge), a fraction [`ENTRY_FEED_FRACTION`] of the cutting feed.
    pub entry_feed: f64,
}

impl Tool {
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }
}

/// Share of the cutting feed used on entries (helices, ramps, pecks): the tool cuts with its end there.
pub const ENTRY_FEED_FRACTION: f64 = 0.3;

/// The plane of an arc (G17, G18, G19), named by the axis normal to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    Xy,
    Xz,
    Yz,
}

/// One move of the tool tip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// G0.
    Rapid(DVec3),
    /// G1 at `feed` mm/min.
    Line { to: DVec3, feed: f64 },
    /// G2/G3 in `plane` about `centre` (the third coordinate may change: a helix); `ccw` is the sense
    /// about the plane's positive normal axis (Z for XY, Y for XZ, X for YZ).
    Arc { to: DVec3, centre: DVec3, plane: Plane, ccw: bool, feed: f64 },
}

impl Motion {
    pub fn end(&self) -> DVec3 {
        match *self {
            Motion::Rapid(p) | Motion::Line { to: p, .. } | Motion::Arc { to: p, .. } => p,
        }
    }
}

/// The two in-plane coordinates of `p` and the one along the normal, for `plane` (right-handed:
/// XY → (x, y | z), XZ → (z, x | y), YZ → (y, z | x), so the sense about the normal is the usual one).
pub fn plane_coords(plane: Plane, p: DVec3) -> (f64, f64, f64) {
    match plane {
        Plane::Xy => (p.x, p.y, p.z),
        Plane::Xz => (p.z, p.x, p.y),
        Plane::Yz => (p.y, p.z, p.x),
    }
}

/// Swept angle (radians, > 0) of an arc from `from` to `to` about `centre` in `plane`, in its sense.
pub fn arc_sweep(plane: Plane, from: DVec3, to: DVec3, centre: DVec3, ccw: bool) -> f64 {
    let (a0, b0, _) = plane_coords(plane, from - centre);
    let (a1, b1, _) = plane_coords(plane, to - centre);
    let mut t = b1.atan2(a1) - b0.atan2(a0);
    if ccw {
        while t <= 0.0 {
            t += std::f64::consts::TAU;
        }
    } else {
        while t >= 0.0 {
            t -= std::f64::consts::TAU;
        }
    }
    t.abs()
}

/// Length of a move from `from`: straight, or arc length with the helical rise.
pub fn motion_length(from: DVec3, m: &Motion) -> f64 {
    match *m {
        Motion::Rapid(p) | Motion::Line { to: p, .. } => from.distance(p),
        Motion::Arc { to, centre, plane, ccw, .. } => {
            let (a, b, _) = plane_coords(plane, from - centre);
            let (_, _, n0) = plane_coords(plane, from);
            let (_, _, n1) = plane_coords(plane, to);
            (arc_sweep(plane, from, to, centre, ccw) * a.hypot(b)).hypot(n1 - n0)
        }
    }
}

/// Along which axis a raster line runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Along {
    X,
    Y,
}

/// One raster line of a program: its moves `motions` (indices into [`Program::motions`]) run along
/// `along` at the constant other coordinate `offset`, all in that vertical plane. The simulation
/// indexes them by line.
#[derive(Debug, Clone, PartialEq)]
pub struct Stroke {
    pub along: Along,
    pub offset: f64,
    pub motions: std::ops::Range<usize>,
}

/// What a program does (build.json's `operation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Operation {
    Rough,
    Dimples,
    Finish,
    Rim,
    Walls,
}

impl Operation {
    pub fn name(self) -> &'static str {
        match self {
            Operation::Rough => "rough",
            Operation::Dimples => "dimples",
            Operation::Finish => "finish",
            Operation::Rim => "rim",
            Operation::Walls => "walls",
        }
    }

    /// The program's file, numbered in machining order.
    pub fn file(self) -> &'static str {
        match self {
            Operation::Rough => "mold-1-rough.ngc",
            Operation::Dimples => "mold-2-dimples.ngc",
            Operation::Walls => "mold-3-walls.ngc",
            Operation::Finish => "mold-4-finish.ngc",
            Operation::Rim => "mold-5-rim.ngc",
        }
    }
}

/// One program: one tool, its moves from the safe height back to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub operation: Operation,
    pub tool: Tool,
    /// File name ([`Operation::file`]).
    pub file: &'static str,
    /// One line of what the program cuts, for the program header and setup.md.
    pub summary: String,
    /// Start point (above the first cut at the safe height); every move follows from here.
    pub start: DVec3,
    pub motions: Vec<Motion>,
    /// The raster lines among the motions (empty for programs that are not rasters).
    pub strokes: Vec<Stroke>,
}

impl Program {
    /// Feed and rapid path length (mm).
    pub fn path_length(&self) -> f64 {
        self.walk().map(|(from, m)| motion_length(from, m)).sum()
    }

    /// Each move with the point it starts from.
    pub fn walk(&self) -> impl Iterator<Item = (DVec3, &Motion)> {
        let mut at = self.start;
        self.motions.iter().map(move |m| {
            let from = at;
            at = m.end();
            (from, m)
        })
    }

    /// Estimated cycle time (s) under the machine model of [`cycle_time`].
    pub fn cycle_time(&self, machine: &Machine) -> f64 {
        cycle_time(self, machine)
    }
}

/// The machine model of the cycle-time estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Machine {
    /// Path acceleration (mm/s²).
    pub acceleration: f64,
    /// G0 speed (mm/min).
    pub rapid_feed: f64,
    /// Tool change time (s), counted once per program.
    pub tool_change_s: f64,
}

/// Cycle time: every move runs a trapezoidal speed profile at `machine.acceleration` between its
/// junction speeds, capped by its feed (G0: the rapid feed). The junction speed is the smaller feed
/// of the two moves times `max(0, cos θ)`, θ the turn between their directions (a straight
/// continuation keeps full speed, a right angle or reversal stops), and zero at each end of a rapid.
/// Plus one tool change.
pub fn cycle_time(p: &Program, machine: &Machine) -> f64 {
    let a = machine.acceleration;
    // (length mm, speed mm/s, start direction, end direction, is rapid) of one move.
    let figures = |(from, m): (DVec3, &Motion)| {
        let len = motion_length(from, m);
        let (dir0, dir1, feed, rapid) = match *m {
            Motion::Rapid(to) => {
                let d = (to - from).normalize_or_zero();
                (d, d, machine.rapid_feed, true)
            }
            Motion::Line { to, feed } => {
                let d = (to - from).normalize_or_zero();
                (d, d, feed, false)
            }
            Motion::Arc { to, centre, plane, ccw, feed } => {
                let n = match plane {
                    Plane::Xy => DVec3::Z,
                    Plane::Xz => DVec3::Y,
                    Plane::Yz => DVec3::X,
                } * if ccw { 1.0 } else { -1.0 };
                let tangent = |p: DVec3| n.cross(p - centre).normalize_or_zero();
                (tangent(from), tangent(to), feed, false)
            }
        };
        (len, feed / 60.0, dir0, dir1, rapid)
    };
    // The junction speed between two moves (zero at a program's ends and at either end of a rapid).
    type Figures = (f64, f64, DVec3, DVec3, bool);
    let junction = |prev: Option<&Figures>, next: Option<&Figures>| -> f64 {
        match (prev, next) {
            (Some(prev), Some(next)) if !prev.4 && !next.4 => prev.1.min(next.1) * prev.3.dot(next.2).max(0.0),
            _ => 0.0,
        }
    };
    // One pass, each move with its neighbours (no list of a million moves' figures).
    let mut moves = p.walk().map(figures);
    let mut t = machine.tool_change_s;
    let (mut prev, mut cur) = (None, moves.next());
    while let Some(c) = cur {
        let next = moves.next();
        let (len, v) = (c.0, c.1);
        t += trapezoid(len, junction(prev.as_ref(), Some(&c)).min(v), junction(Some(&c), next.as_ref()).min(v), v, a);
        (prev, cur) = (Some(c), next);
    }
    t
}

/// Time to run `len` from speed `v0` to `v1` with cruise speed `v` and acceleration `a`; the end speed
/// is lowered when the move is too short to brake to it.
fn trapezoid(len: f64, v0: f64, v1: f64, v: f64, a: f64) -> f64 {
    if len <= 0.0 {
        return 0.0;
    }
    // Peak speed reachable on this length: v0² + 2a·d1 = vp² = v1² + 2a·d2 with d1 + d2 = len.
    let vp = ((2.0 * a * len + v0 * v0 + v1 * v1) / 2.0).sqrt().min(v);
    let v1 = v1.min((v0 * v0 + 2.0 * a * len).sqrt());
    let d_up = (vp * vp - v0 * v0).max(0.0) / (2.0 * a);
    let d_down = (vp * vp - v1 * v1).max(0.0) / (2.0 * a);
    let cruise = (len - d_up - d_down).max(0.0);
    (vp - v0).max(0.0) / a + (vp - v1).max(0.0) / a + cruise / vp.max(1e-9)
}

/// The toolpaths' tools and cutting data as a spec's `[machining]` gives them (plain type; defaults
/// for 6061-T6 with carbide tools on a 12 000 rpm spindle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CuttingData {
    /// Spindle speed of every tool (rpm).
    pub spindle_speed: f64,
    /// Flat end mill that roughs the pocket (mm).
    pub rough_diameter: f64,
    /// Flutes of the flat end mills (rough, walls and reliefs).
    pub rough_flutes: u32,
    /// Flutes of the ball-end mills.
    pub ball_flutes: u32,
    /// Chip load of the rough end mill (mm per tooth); feed = rpm × flutes × chip load.
    pub rough_chip_load: f64,
    /// Chip load of the finishing tools: balls and the wall/relief end mill (mm per tooth).
    pub finish_chip_load: f64,
    /// Depth of each roughing and wall level (mm).
    pub rough_stepdown: f64,
    /// Roughing stepover as a fraction of the rough diameter.
    pub rough_stepover: f64,
    /// Flat end mill that roughs each dimple below the pocket level (mm).
    pub dimple_diameter: f64,
    /// Depth of each dimple-roughing level (mm).
    pub dimple_stepdown: f64,
    /// Material the roughing leaves above the finished surface and on the walls (mm).
    pub stock_allowance: f64,
    /// Helix and ramp angle of the entries (degrees).
    pub ramp_angle: f64,
    /// Rapid plane above the block top (mm).
    pub safe_clearance: f64,
    /// Largest distance of a programmed polyline from the exact ball-centre path (mm).
    pub chord_tolerance: f64,
    /// Path acceleration of the cycle-time model (mm/s²).
    pub acceleration: f64,
    /// G0 speed of the cycle-time model (mm/min).
    pub rapid_feed: f64,
}

/// Cutting data and tools of a [`Job`], resolved against its design (plain type).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CamConfig {
    pub rough: Tool,
    /// The flat end mill that roughs each dimple ([`dimples`]).
    pub dimples: Tool,
    pub finish: Tool,
    /// The rim pass along the walls, when the trim rings do not hold the finishing ball's fillet
    /// (`fabrication.md`'s rim ball).
    pub rim: Option<RimPass>,
    pub walls: Tool,
    pub stock_allowance: f64,
    pub rough_stepdown: f64,
    /// Roughing stepover as a fraction of the rough tool's diameter.
    pub rough_stepover: f64,
    /// Depth of each dimple-roughing level (mm).
    pub dimple_stepdown: f64,
    /// Helical entry angle (degrees).
    pub ramp_angle_deg: f64,
    /// Rapid plane above the block top (mm).
    pub safe_clearance: f64,
    /// Largest distance of a programmed polyline from the exact ball-centre path (mm).
    pub chord_tolerance: f64,
    /// Scallop budget of the finishing raster (mm): `SCALLOP_FRACTION · mold.tolerance`.
    pub scallop: f64,
    /// Largest raster stepover of the finishing ball for that budget (the fabrication table's
    /// `raster_stepover_mm`).
    pub finish_stepover: f64,
    pub machine: Machine,
}

/// The rim ball and its largest raster stepover for the scallop budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimPass {
    pub tool: Tool,
    pub stepover: f64,
}

impl CamConfig {
    /// The smallest ball of the finishing programs (it sets the simulation's resolution).
    pub fn smallest_ball_radius(&self) -> f64 {
        self.rim.map_or(self.finish.radius(), |rim| rim.tool.radius().min(self.finish.radius()))
    }
}

/// Why no programs could be planned for a job (the spec is valid, but no tool fits).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CamError {
    #[error("no standard ball-end mill fits the dimples (see fabrication.md): no finishing program can be written")]
    NoBall,
    #[error("the D{diameter} mm {role} is wider than the cell pitch {pitch} mm: the exact drop-cutter assumes a ball footprint within the neighbouring cells")]
    BallTooLarge { role: &'static str, diameter: f64, pitch: f64 },
}

impl CamConfig {
    /// The tools `fabrication.md` names (the recommended ball, the rim ball, the corner-relief end mill)
    /// and the rough end mill of `[machining]`, with their cutting data.
    pub fn new(job: &Job) -> Result<Self, CamError> {
        let m = &job.cutting;
        let ball = machining::ball_end_mill(job);
        let finish_d = ball.recommended_diameter_mm.ok_or(CamError::NoBall)?;
        let rim_d = ball.rim_diameter_mm;
        let tool = |number, kind, diameter, flutes: u32, chip_load: f64| {
            let feed = m.spindle_speed * flutes as f64 * chip_load;
            Tool {
                number,
                kind,
                diameter,
                flutes,
                spindle_rpm: m.spindle_speed,
                feed,
                entry_feed: ENTRY_FEED_FRACTION * feed,
            }
        };
        let pitch = crate::geometry::array::mold_field(&job.design).pitch;
        let stepover = |d: f64| {
            ball.table
                .iter()
                .find(|row| row.diameter_mm == d)
                .and_then(|row| row.raster_stepover_mm)
                .ok_or(CamError::NoBall)
        };
        for (role, d) in std::iter::once(("finishing ball", finish_d)).chain(rim_d.map(|d| ("rim ball", d))) {
            if d >= 2.0 * pitch {
                return Err(CamError::BallTooLarge { role, diameter: d, pitch });
            }
        }
        Ok(Self {
            rough: tool(1, ToolKind::Flat, m.rough_diameter, m.rough_flutes, m.rough_chip_load),
            finish: tool(2, ToolKind::Ball, finish_d, m.ball_flutes, m.finish_chip_load),
            rim: match rim_d {
                Some(d) => Some(RimPass {
                    tool: tool(3, ToolKind::Ball, d, m.ball_flutes, m.finish_chip_load),
                    stepover: stepover(d)?,
                }),
                None => None,
            },
            walls: tool(4, ToolKind::Flat, 2.0 * job.design.mold.corner_radius, m.rough_flutes, m.finish_chip_load),
            dimples: tool(5, ToolKind::Flat, m.dimple_diameter, m.rough_flutes, m.rough_chip_load),
            stock_allowance: m.stock_allowance,
            rough_stepdown: m.rough_stepdown,
            rough_stepover: m.rough_stepover,
            dimple_stepdown: m.dimple_stepdown,
            ramp_angle_deg: m.ramp_angle,
            safe_clearance: m.safe_clearance,
            chord_tolerance: m.chord_tolerance,
            scallop: rules::SCALLOP_FRACTION * job.tolerance,
            finish_stepover: stepover(finish_d)?,
            machine: Machine { acceleration: m.acceleration, rapid_feed: m.rapid_feed, tool_change_s: TOOL_CHANGE_S },
        })
    }
}

/// Tool change time of the cycle-time model (s).
pub const TOOL_CHANGE_S: f64 = 10.0;

/// A job's programs with the config and the exact cavity they were planned on (each built once).
#[derive(Debug, Clone)]
pub struct Toolpaths {
    pub config: CamConfig,
    pub cavity: Cavity,
    pub programs: Vec<Program>,
}

impl Toolpaths {
    /// Every program for `job`, in machining order: rough, dimples, walls and reliefs, finish, and the
    /// rim pass when the trim rings do not hold the finishing ball's fillet.
    pub fn plan(job: &Job) -> Result<Self, CamError> {
        let config = CamConfig::new(job)?;
        let cavity = Cavity::new(&job.design);
        let programs = programs(&cavity, &job.design, &config);
        Ok(Self { config, cavity, programs })
    }

    /// Simulates the programs at the resolution [`simulate::spacing_for`] the scallop budget and the
    /// smallest ball, and measures the ball rasters' chord error (the two in parallel).
    pub fn cut(self) -> Machined {
        let Toolpaths { config, cavity, programs } = self;
        let r_min = config.smallest_ball_radius();
        let spacing = simulate::spacing_for(config.scallop, r_min, simulate::scallop_slope(&config));
        let (simulation, chord_gouge) = rayon::join(
            || simulate::simulate(&cavity, &config, &programs, spacing),
            || {
                programs
                    .iter()
                    .filter(|p| p.tool.kind == ToolKind::Ball)
                    .map(|p| raster::max_chord_gouge(&cavity, p))
                    .fold(0.0, f64::max)
            },
        );
        Machined { config, cavity, programs, simulation, chord_gouge }
    }
}

/// The programs on `cavity` of `design` for `cfg`, in machining order. They are independent of each
/// other, so they are planned in parallel.
fn programs(cavity: &Cavity, design: &Design, cfg: &CamConfig) -> Vec<Program> {
    let ((rough, dimples), (walls, (finish, rim))) = rayon::join(
        || rayon::join(|| rough::rough(cavity, cfg), || dimples::dimples(cavity, cfg)),
        || {
            rayon::join(
                || walls::walls(cavity, design, cfg),
                || rayon::join(|| raster::finish(cavity, cfg), || cfg.rim.map(|rim| raster::rim(cavity, cfg, &rim))),
            )
        },
    );
    let mut out = vec![rough, dimples, walls, finish];
    out.extend(rim);
    out
}

/// The programs of a job with their simulation.
#[derive(Debug, Clone)]
pub struct Machined {
    pub config: CamConfig,
    pub cavity: Cavity,
    pub programs: Vec<Program>,
    pub simulation: simulate::Simulation,
    /// Largest measured chord error of the ball rasters below the exact path (mm).
    pub chord_gouge: f64,
}

/// Plans every program and simulates them ([`Toolpaths::cut`]).
pub fn machine(job: &Job) -> Result<Machined, CamError> {
    Ok(Toolpaths::plan(job)?.cut())
}

/// File name of the residual height map.
pub const RESIDUAL_IMAGE: &str = "machining-residual.png";

/// Rapid height: `safe_clearance` above the block top (every program's, and its final retract).
pub fn safe_z(cavity: &Cavity, cfg: &CamConfig) -> f64 {
    cavity.top_z + cfg.safe_clearance
}

/// A full counter-clockwise circle of radius `r` about `c` (at its height), from and back to
/// `c + (r, 0, 0)`, as two half arcs: an arc's end point never equals its start, which in RS-274
/// would make it a full circle and after rounding could make it a sliver.
fn circle(m: &mut Vec<Motion>, c: DVec3, r: f64, feed: f64) {
    for side in [-1.0, 1.0] {
        m.push(Motion::Arc { to: DVec3::new(c.x + side * r, c.y, c.z), centre: c, plane: Plane::Xy, ccw: true, feed });
    }
}

/// The helical entry of a flat end mill (no plunge) about the vertical axis through `(c.x, c.y)`:
/// from `(c.x + r, c.y, z_from)`, where the tool stands, counter-clockwise (climb inside the circle)
/// down to `z_to` in whole turns of at most `ramp_angle_deg`, each as two half arcs, at the tool's
/// entry feed; then one flat turn at `z_to` at its cutting feed to clean the helix bottom. It ends
/// where it started, at `(c.x + r, c.y, z_to)`. The roughing of the pocket and of each dimple enter
/// with it.
fn helix(m: &mut Vec<Motion>, c: DVec3, r: f64, z_from: f64, z_to: f64, ramp_angle_deg: f64, tool: &Tool) {
    let per_turn = std::f64::consts::TAU * r * ramp_angle_deg.to_radians().tan();
    let turns = ((z_from - z_to) / per_turn).ceil().max(1.0) as usize;
    for t in 1..=turns {
        for (half, side) in [(2 * t - 1, -1.0), (2 * t, 1.0)] {
            let z = z_from - (z_from - z_to) * half as f64 / (2 * turns) as f64;
            m.push(Motion::Arc {
                to: DVec3::new(c.x + side * r, c.y, z),
                centre: DVec3::new(c.x, c.y, z),
                plane: Plane::Xy,
                ccw: true,
                feed: tool.entry_feed,
            });
        }
    }
    circle(m, DVec3::new(c.x, c.y, z_to), r, tool.feed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_matches_closed_forms() {
        // Long move from rest to rest: 2·v/a + (len − v²/a)/v.
        let (len, v, a) = (100.0, 10.0, 50.0);
        assert!((trapezoid(len, 0.0, 0.0, v, a) - (2.0 * v / a + (len - v * v / a) / v)).abs() < 1e-12);
        // Too short to reach v: triangle, 2·√(len/a).
        assert!((trapezoid(0.5, 0.0, 0.0, v, a) - 2.0 * (0.5f64 / a).sqrt()).abs() < 1e-12);
        // At cruise speed throughout: len/v.
        assert!((trapezoid(len, v, v, v, a) - len / v).abs() < 1e-12);
    }

    #[test]
    fn arc_length_of_a_helix_and_a_half_circle() {
        let from = DVec3::new(1.0, 0.0, 0.0);
        let half = Motion::Arc {
            to: DVec3::new(-1.0, 0.0, -2.0),
            centre: DVec3::ZERO,
            plane: Plane::Xy,
            ccw: true,
            feed: 1.0,
        };
        assert!((motion_length(from, &half) - std::f64::consts::PI.hypot(2.0)).abs() < 1e-12);
        // XZ plane, sense about +Y: from +Z (a = z) a positive quarter turn reaches +X.
        let q = DVec3::new(0.0, 0.0, 1.0);
        assert!((arc_sweep(Plane::Xz, q, DVec3::X, DVec3::ZERO, true) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
