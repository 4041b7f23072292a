//! The cutting simulation: every move of every program cut into a height field (one dexel per node,
//! pointing down) of the stock over the pocket, then compared with the exact cavity floor.
//!
//! Each node keeps the lowest point any tool reaches on its vertical line, computed exactly per move
//! (closed forms below: a ball or a flat end mill swept along a segment, a ball along an arc in a
//! vertical plane, a flat end mill along a helix), so the node values carry no error of their own;
//! what the field cannot see is the surface between nodes, bounded by [`field_error`] (the sagitta of
//! the smallest ball between nodes plus what a node row can miss of a scallop cusp); the node spacing
//! is chosen so that bound is half the scallop budget ([`spacing_for`]).
//!
//! [`HeightField`] is the simulated machined cavity itself — the deterministic part of the as-molded
//! deviation a tolerance check adds to its random parts: [`HeightField::machined_z`] at any `(x, y)`
//! of the pocket, [`HeightField::residual`] against the exact floor.

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::cavity::Cavity;
use super::{arc_sweep, plane_coords, Along, CamConfig, Motion, Operation, Plane, Program, ToolKind};

/// One cutting primitive: a tool swept along one move (tool-tip coordinates).
#[derive(Debug, Clone, Copy)]
struct CutterSweep {
    kind: ToolKind,
    radius: f64,
    from: DVec3,
    motion: Motion,
    /// Lowest tip height anywhere on the move: no node is cut below it.
    lowest: f64,
    /// A flat end mill's horizontal arc: its radius, swept angle and start angle ([`Helix`]), which
    /// every node it covers would otherwise compute again.
    helix: Option<Helix>,
}

/// The node-independent parts of a flat end mill's horizontal arc or helix ([`flat_helix`]).
#[derive(Debug, Clone, Copy)]
struct Helix {
    rho: f64,
    sweep: f64,
    start: f64,
}

impl CutterSweep {
    /// [`CutterSweep::cut`] at `u` along and `v` across a raster line running along `along`.
    fn cut_at(&self, along: Along, u: f64, v: f64) -> f64 {
        if along == Along::X {
            self.cut(u, v)
        } else {
            self.cut(v, u)
        }
    }

    /// Lowest tool point on the vertical line through `(x, y)`, or `+∞` if the tool never covers it.
    fn cut(&self, x: f64, y: f64) -> f64 {
        let r = self.radius;
        match (self.kind, self.motion) {
            (ToolKind::Ball, Motion::Arc { to, centre, plane, ccw, .. }) => {
                ball_arc(self.from + DVec3::Z * r, to + DVec3::Z * r, centre + DVec3::Z * r, plane, ccw, r, x, y)
            }
            (ToolKind::Ball, m) => ball_segment(self.from + DVec3::Z * r, m.end() + DVec3::Z * r, r, x, y),
            (ToolKind::Flat, Motion::Arc { to, centre, ccw, .. }) => {
                let h = self.helix.expect("a flat arc's sweep has its helix");
                flat_helix(self.from, to, centre, &h, ccw, r, x, y)
            }
            (ToolKind::Flat, m) => flat_segment(self.from, m.end(), r, x, y),
        }
    }
}

/// Ball centre from `a` to `b`: `min_t z(t) − √(r² − |q(t)|²)`, `q` the horizontal offset to the node.
/// The function is convex in `t`, so the minimum is the stationary point (a quadratic's root) or an
/// end of the interval where the ball covers the node.
fn ball_segment(a: DVec3, b: DVec3, r: f64, x: f64, y: f64) -> f64 {
    let q0 = DVec2::new(a.x - x, a.y - y);
    let dq = DVec2::new(b.x - a.x, b.y - a.y);
    let dz = b.z - a.z;
    // |q(t)|² = A t² + B t + C.
    let (qa, qb, qc) = (dq.dot(dq), 2.0 * q0.dot(dq), q0.dot(q0) - r * r);
    // Interval where |q(t)| ≤ r.
    let (t0, t1) = if qa < 1e-18 {
        if qc > 0.0 {
            return f64::INFINITY;
        }
        (0.0, 1.0)
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return f64::INFINITY;
        }
        let s = disc.sqrt();
        (((-qb - s) / (2.0 * qa)).max(0.0), ((-qb + s) / (2.0 * qa)).min(1.0))
    };
    if t0 > t1 {
        return f64::INFINITY;
    }
    let f = |t: f64| {
        let g = -(qa * t * t + qb * t + qc);
        a.z + dz * t - g.max(0.0).sqrt()
    };
    let mut best = f(t0).min(f(t1));
    if qa > 1e-18 {
        // f'(t) = dz + m/√g = 0 with m = A t + B/2 and g = (m₀² − m²)/A, m₀² = B²/4 − A·C (≥ 0 where
        // the interval exists): m² = dz²·m₀²/(A + dz²), the sign of m opposite to dz's.
        let (h, k) = (qa, 0.5 * qb);
        let m0 = (k * k - h * qc).max(0.0);
        let m = -dz.signum() * (dz * dz * m0 / (h + dz * dz)).sqrt();
        let t = (m - k) / h;
        if t > t0 && t < t1 {
            best = best.min(f(t));
        }
    }
    best
}

/// Ball centre on an arc in a vertical plane (XZ or YZ): in that plane the ball is a disc of radius
/// `r' = √(r² − d²)` (`d` the node's distance from the plane); the swept disc's boundary lies on the
/// end discs and the circles of radius `ρ ± r'` about the arc's centre, so the lowest point over the
/// node is the lowest of those that belong to the swept part.
#[allow(clippy::too_many_arguments)] // the arc's parts and the node, as the hot loop has them
fn ball_arc(a: DVec3, b: DVec3, c: DVec3, plane: Plane, ccw: bool, r: f64, x: f64, y: f64) -> f64 {
    // In-plane horizontal coordinate u, and the node's offset across the plane.
    let (u, across, cu) = match plane {
        Plane::Xz => (x, y - c.y, c.x),
        Plane::Yz => (y, x - c.x, c.y),
        Plane::Xy => unreachable!("ball moves in horizontal arcs are not programmed"),
    };
    let rp2 = r * r - across * across;
    if rp2 < 0.0 {
        return f64::INFINITY;
    }
    let rp = rp2.sqrt();
    let horiz = |p: DVec3| if plane == Plane::Xz { p.x } else { p.y };
    let mut best = f64::INFINITY;
    for e in [a, b] {
        let du = u - horiz(e);
        if du.abs() <= rp {
            best = best.min(e.z - (rp2 - du * du).sqrt());
        }
    }
    let rho = (a - c).length();
    // Is the direction (du, dz) from the centre within the arc? Raster arcs sweep less than half a
    // turn, so that is two cross products with the ends' directions, signed by the sense.
    let (ea, eb) = ((horiz(a) - cu, a.z - c.z), (horiz(b) - cu, b.z - c.z));
    // In plane coordinates (a, b) = (z, x) for XZ and (y, z) for YZ; the sense about the normal.
    let cross = |p: (f64, f64), q: (f64, f64)| {
        if plane == Plane::Xz {
            p.1 * q.0 - p.0 * q.1
        } else {
            p.0 * q.1 - p.1 * q.0
        }
    };
    let sense = if ccw { 1.0 } else { -1.0 };
    let within = |du: f64, dz: f64| sense * cross(ea, (du, dz)) >= 0.0 && sense * cross((du, dz), eb) >= 0.0;
    for (radius, sign) in [(rho + rp, 1.0), ((rho - rp).abs(), if rho >= rp { 1.0 } else { -1.0 })] {
        let du = u - cu;
        if du.abs() > radius || radius == 0.0 {
            continue;
        }
        let h = (radius * radius - du * du).sqrt();
        for dz in [-h, h] {
            // The centre-path point this boundary point belongs to is along ±(du, dz).
            if within(sign * du, sign * dz) {
                best = best.min(c.z + dz);
            }
        }
    }
    best
}

/// Flat end mill from `a` to `b`: the tip is a disc of radius `r`; its lowest point over the node is
/// the tip height at the ends of the interval where the disc covers the node (z is linear in t).
fn flat_segment(a: DVec3, b: DVec3, r: f64, x: f64, y: f64) -> f64 {
    let q0 = DVec2::new(a.x - x, a.y - y);
    let dq = DVec2::new(b.x - a.x, b.y - a.y);
    let (qa, qb, qc) = (dq.dot(dq), 2.0 * q0.dot(dq), q0.dot(q0) - r * r);
    let (t0, t1) = if qa < 1e-18 {
        if qc > 0.0 {
            return f64::INFINITY;
        }
        (0.0, 1.0)
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return f64::INFINITY;
        }
        let s = disc.sqrt();
        (((-qb - s) / (2.0 * qa)).max(0.0), ((-qb + s) / (2.0 * qa)).min(1.0))
    };
    if t0 > t1 {
        return f64::INFINITY;
    }
    (a.z + (b.z - a.z) * t0).min(a.z + (b.z - a.z) * t1)
}

/// Flat end mill along a horizontal arc or helix (XY plane): the disc covers the node at the angles
/// within `acos(κ)` of the node's direction; z is linear in the swept angle, so the lowest covered
/// point is at an end of that set within the sweep.
#[allow(clippy::too_many_arguments)] // the arc's parts and the node, as the hot loop has them
fn flat_helix(a: DVec3, b: DVec3, c: DVec3, h: &Helix, ccw: bool, r: f64, x: f64, y: f64) -> f64 {
    let (rho, sweep) = (h.rho, h.sweep);
    let (nx, ny) = (x - c.x, y - c.y);
    // Far outside the annulus the disc sweeps: decided without the square root (the margin keeps the
    // exact test below the only one near its edge).
    if nx * nx + ny * ny > (rho + r) * (rho + r) * (1.0 + 1e-9) + 1e-12 {
        return f64::INFINITY;
    }
    let d = nx.hypot(ny);
    let z_at = |s: f64| a.z + (b.z - a.z) * s / sweep;
    if d + rho <= r {
        return a.z.min(b.z);
    }
    // Outside the annulus the disc sweeps, or in the hole inside it (a circle wider than the tool).
    if d > rho + r || d < rho - r || d == 0.0 {
        return f64::INFINITY;
    }
    let kappa = ((d * d + rho * rho - r * r) / (2.0 * d * rho)).clamp(-1.0, 1.0);
    let half = kappa.acos();
    // Angle of the node relative to the start, measured in the arc's sense.
    let sense = if ccw { 1.0 } else { -1.0 };
    let phi = (sense * (ny.atan2(nx) - h.start)).rem_euclid(std::f64::consts::TAU);
    let mut best = f64::INFINITY;
    for k in -1..=1 {
        let centre = phi + k as f64 * std::f64::consts::TAU;
        let (lo, hi) = ((centre - half).max(0.0), (centre + half).min(sweep));
        if lo <= hi {
            best = best.min(z_at(lo)).min(z_at(hi));
        }
    }
    best
}

impl Helix {
    fn new(a: DVec3, b: DVec3, c: DVec3, ccw: bool) -> Self {
        let (ax, ay) = (a.x - c.x, a.y - c.y);
        Self { rho: ax.hypot(ay), sweep: arc_sweep(Plane::Xy, a, b, c, ccw), start: ay.atan2(ax) }
    }
}

/// The simulated stock over the pocket: node `(i, j)` at `((i + ½)Δ, (j + ½)Δ)`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    pub spacing: f64,
    pub nx: usize,
    pub ny: usize,
    /// Lowest tool point per node (row-major, `j·nx + i`); the stock top where nothing cut.
    pub z: Vec<f64>,
}

impl HeightField {
    pub fn node(&self, i: usize, j: usize) -> DVec2 {
        DVec2::new((i as f64 + 0.5) * self.spacing, (j as f64 + 0.5) * self.spacing)
    }

    /// The machined floor height at `(x, y)` in the pocket (mold frame): bilinear between the nodes.
    pub fn machined_z(&self, x: f64, y: f64) -> f64 {
        let fx = (x / self.spacing - 0.5).clamp(0.0, (self.nx - 1) as f64);
        let fy = (y / self.spacing - 0.5).clamp(0.0, (self.ny - 1) as f64);
        let (i, j) = ((fx as usize).min(self.nx.saturating_sub(2)), (fy as usize).min(self.ny.saturating_sub(2)));
        let (u, v) = (fx - i as f64, fy - j as f64);
        let z = |i: usize, j: usize| self.z[j * self.nx + i];
        (1.0 - v) * ((1.0 - u) * z(i, j) + u * z(i + 1, j)) + v * ((1.0 - u) * z(i, j + 1) + u * z(i + 1, j + 1))
    }

    /// Machined minus nominal floor at `(x, y)` (> 0: material left, < 0: gouge).
    pub fn residual(&self, cavity: &Cavity, x: f64, y: f64) -> f64 {
        self.machined_z(x, y) - cavity.floor_z(x, y)
    }
}

/// Stated error (mm) of a residual read off a height field of node spacing `delta`: a point of the
/// surface is at most `Δ/√2` from a node, over which a tool surface of radius `r_min` sags by at most
/// `Δ²/(4·r_min)`; and the scallop cusps (residual slope `σ`) run along the raster lines, at most `Δ/2`
/// across from a node row, which can hide `σ·Δ/2` of a cusp's height.
pub fn field_error(delta: f64, r_min: f64, sigma: f64) -> f64 {
    delta * delta / (4.0 * r_min) + sigma * delta / 2.0
}

/// The node spacing whose [`field_error`] is half the scallop budget `h`.
pub fn spacing_for(scallop: f64, r_min: f64, sigma: f64) -> f64 {
    // Δ²/(4 r) + σΔ/2 = h/2.
    let (a, b, c) = (1.0 / (4.0 * r_min), 0.5 * sigma, -0.5 * scallop);
    (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
}

/// Largest slope of the residual across the finishing scallops: the two ball surfaces meeting at a
/// cusp are tilted by half the contact spacing over `r` against the nominal, `≈ stepover/(2r)`.
pub fn scallop_slope(cfg: &CamConfig) -> f64 {
    cfg.finish_stepover / (2.0 * cfg.finish.radius())
}

/// The simulation's figures and its height field.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    pub field: HeightField,
    /// Stated error of a residual read off the field (mm), see the module docs.
    pub error: f64,
    /// Deepest cut below the nominal floor anywhere in the pocket (mm, ≥ 0).
    pub max_gouge: f64,
    pub max_gouge_at: DVec2,
    /// Residual over the dimple field the finishing ball reaches (at least its wall band from walls).
    pub max_residual: f64,
    pub max_residual_at: DVec2,
    pub rms_residual: f64,
    /// Residual over everything the optics sees: every lens's cell (the trim outline,
    /// [`Cavity::lenses`]), right up to the walls when there are no trim rings.
    pub max_residual_optical: f64,
    pub max_residual_optical_at: DVec2,
    /// Band from the walls excluded from the field figures (mm): the finishing ball's wall fillet.
    pub field_band: f64,
    /// Largest horizontal reach of any tool below the block top beyond the pocket and its reliefs (mm,
    /// ≥ 0: 0 means no move cuts a wall).
    pub max_wall_gouge: f64,
    /// Cut primitives simulated.
    pub moves: usize,
    /// What the roughing programs alone leave.
    pub roughing: Roughing,
}

/// One raster line's ball-centre path in its vertical plane: `u` along the line (increasing) and `z`
/// up, vertices `(u[k], z[k])` joined by `pieces[k]`.
///
/// A node `d` across from the line sees the ball as a disc of radius `r' = √(r² − d²)` swept along the
/// path, whose lowest point over the node at `u` is `min_p z_p − √(r'² − (u − u_p)²)` over the path
/// points `p`. Where that minimum lies inside a piece, the disc touches the offset curve `r'` below the
/// path along its normal: the node is in the piece's normal band `[u₀ + r'σ₀, u₁ + r'σ₁]` (σ the sine
/// of the path's slope angle at the ends), and the value is a closed form (a segment of slope `s`: the
/// line `r'√(1 + s²)` below it; an arc: the circle of radius `ρ + r'` about its centre; the function
/// is convex along either, so inside its band the piece's minimum is that point). Where it lies at a
/// vertex, the node is between the normals of the two pieces meeting there, which exist only where
/// the path turns upwards (the line's ends take the whole half disc beyond them). So each piece and
/// vertex lowers only the nodes of its band, one closed form each: the cost of a line per node row is
/// its moves plus its nodes, not their product. Any other move is an [`Piece::Exact`] sweep cut over
/// its whole footprint (its ends' vertices then take the whole side towards it, which only adds
/// candidates that are points of the swept ball).
struct Line {
    offset: f64,
    u: Vec<f64>,
    z: Vec<f64>,
    pieces: Vec<Piece>,
    /// Sweeps of the [`Piece::Exact`] moves.
    exact: Vec<CutterSweep>,
    /// A move off the line's plane: every move is then cut as its exact sweep, no vertex is used.
    off_plane: bool,
    /// The pieces in runs of [`CHUNK`], each with what bounds its cut ([`Raster::cut_rows`] skips the
    /// runs that cannot lower a node).
    chunks: Vec<Chunk>,
}

/// Pieces per [`Chunk`]: about half a millimetre of the default finishing raster, short enough that a
/// run's lowest point is close to its every point's (runs of 8 with blocks of 16 nodes took the same time
/// on the default build; `cargo bench --bench cam -- cam/simulate` times the stage).
const CHUNK: usize = 4;

/// A run of a line's pieces `m0..m1` (the line's last run also holds its end vertex), with the
/// extent along the line of its vertices (and of any exact sweep's footprint) and its lowest ball
/// centre: no point of the balls it sweeps lies below `z_min − r'` (`r'` the ball's radius in a node
/// row's plane) or outside `[u_lo − r', u_hi + r']`.
#[derive(Debug, Clone, Copy)]
struct Chunk {
    m0: usize,
    m1: usize,
    u_lo: f64,
    u_hi: f64,
    z_min: f64,
}

/// Nodes per block of a row's maxima ([`Raster::cut_rows`]).
const BLOCK: usize = 8;

#[derive(Debug, Clone, Copy)]
enum Piece {
    /// Slope `s`, `κ = √(1 + s²)`, `σ = s/κ`.
    Segment { s: f64, kappa: f64, sigma: f64 },
    /// The lower part of the circle about `(cu, cz)` of radius `rho`, less than a quarter turn from
    /// its bottom on either side.
    Arc { cu: f64, cz: f64, rho: f64 },
    /// Index into [`Line::exact`].
    Exact(u32),
}

impl Line {
    /// The line of stroke `st` of `p` (ball `p.tool`).
    fn new(p: &Program, st: &super::Stroke) -> Self {
        let r = p.tool.radius();
        let x_line = st.along == Along::X;
        let along = |q: DVec3| if x_line { q.x } else { q.y };
        let across = |q: DVec3| if x_line { q.y } else { q.x };
        let from = |k: usize| if k == 0 { p.start } else { p.motions[k - 1].end() };
        let mut off_plane = false;
        let mut pts = vec![from(st.motions.start)];
        pts.extend(p.motions[st.motions.clone()].iter().map(Motion::end));
        for q in &pts {
            off_plane |= (across(*q) - st.offset).abs() > 1e-9;
        }
        let moves: Vec<&Motion> = p.motions[st.motions.clone()].iter().collect();
        let forward = along(pts[0]) <= along(pts[pts.len() - 1]);
        let order: Vec<usize> = if forward { (0..moves.len()).collect() } else { (0..moves.len()).rev().collect() };
        let mut line = Line {
            offset: st.offset,
            u: Vec::with_capacity(pts.len()),
            z: Vec::with_capacity(pts.len()),
            pieces: Vec::with_capacity(moves.len()),
            exact: Vec::new(),
            off_plane,
            chunks: Vec::new(),
        };
        let first = if forward { pts[0] } else { pts[pts.len() - 1] };
        line.u.push(along(first));
        line.z.push(first.z + r);
        for k in order {
            let (a, b) = (pts[k], pts[k + 1]);
            let (a, b) = if forward { (a, b) } else { (b, a) };
            let (u0, z0, u1, z1) = (along(a), a.z + r, along(b), b.z + r);
            let piece = match *moves[k] {
                _ if off_plane || u1 <= u0 => None,
                Motion::Line { .. } | Motion::Rapid(_) => {
                    let s = (z1 - z0) / (u1 - u0);
                    let kappa = (1.0 + s * s).sqrt();
                    Some(Piece::Segment { s, kappa, sigma: s / kappa })
                }
                Motion::Arc { centre, plane, ccw, .. } if plane != Plane::Xy => {
                    let (cu, cz) = (along(centre), centre.z + r);
                    let rho = (a - centre).length();
                    // The short arc between two points below the centre, less than a quarter turn
                    // from its bottom: the sweep equals the angle between the radii.
                    let (e0, e1) = ((a - centre).normalize(), (b - centre).normalize());
                    let short = e0.dot(e1).clamp(-1.0, 1.0).acos();
                    let sweep = arc_sweep(plane, pts[k], pts[k + 1], centre, ccw);
                    let below = z0 < cz && z1 < cz && (u0 - cu).abs() < rho && (u1 - cu).abs() < rho;
                    (below && (sweep - short).abs() < 1e-9).then_some(Piece::Arc { cu, cz, rho })
                }
                _ => None,
            };
            line.pieces.push(piece.unwrap_or_else(|| {
                line.exact.push(sweep(p, pts[k], moves[k]));
                Piece::Exact(line.exact.len() as u32 - 1)
            }));
            line.u.push(u1);
            line.z.push(z1);
        }
        let count = line.pieces.len();
        let along_of = |s: &CutterSweep| {
            let (lo, hi) = footprint(s);
            if x_line {
                (lo.x, hi.x)
            } else {
                (lo.y, hi.y)
            }
        };
        line.chunks = (0..count.max(1))
            .step_by(CHUNK)
            .map(|m0| {
                let m1 = (m0 + CHUNK).min(count);
                let mut c = Chunk { m0, m1, u_lo: f64::INFINITY, u_hi: f64::NEG_INFINITY, z_min: f64::INFINITY };
                for k in m0..=m1.min(line.u.len() - 1) {
                    (c.u_lo, c.u_hi, c.z_min) = (c.u_lo.min(line.u[k]), c.u_hi.max(line.u[k]), c.z_min.min(line.z[k]));
                }
                for piece in &line.pieces[m0..m1] {
                    match *piece {
                        Piece::Segment { .. } => {}
                        // The lowest point of the circle (the arc's own lowest or below it).
                        Piece::Arc { cz, rho, .. } => c.z_min = c.z_min.min(cz - rho),
                        // The footprint holds the tool radius; the lowest tip plus it is the lowest
                        // ball centre.
                        Piece::Exact(e) => {
                            let s = &line.exact[e as usize];
                            let (lo, hi) = along_of(s);
                            (c.u_lo, c.u_hi, c.z_min) = (c.u_lo.min(lo), c.u_hi.max(hi), c.z_min.min(s.lowest + r));
                        }
                    }
                }
                c
            })
            .collect();
        line
    }

    /// The sines of the path's slope angle where piece `m` starts and ends (`±1` for an exact sweep:
    /// its neighbours' vertices take the whole side towards it).
    fn sines(&self, m: usize) -> (f64, f64) {
        match self.pieces[m] {
            Piece::Segment { sigma, .. } => (sigma, sigma),
            Piece::Arc { cu, rho, .. } => ((self.u[m] - cu) / rho, (self.u[m + 1] - cu) / rho),
            Piece::Exact(_) => (1.0, -1.0),
        }
    }

    /// `(row, r', r'²)` of the rows of `rows` the ball of radius `r` reaches (`r'` its radius in the
    /// row's plane).
    fn reach(&self, r: f64, rows: &[(f64, &mut [f64])]) -> Vec<(usize, f64, f64)> {
        rows.iter()
            .enumerate()
            .filter_map(|(i, (v, _))| {
                let dv = self.offset - v;
                let rp2 = r * r - dv * dv;
                (rp2 > 0.0).then(|| (i, rp2.sqrt(), rp2))
            })
            .collect()
    }

    /// Lowers the nodes of the rows `active` ([`Line::reach`]) of `rows` (each `(v, z)`: the node row
    /// `v` across, `z[k]` at `u = (k + ½)·spacing` along) to the lowest point of the ball swept along
    /// the line's pieces `m0..m1` (and its end vertex if `m1` is its last). The rows are taken together
    /// so that each piece is read once for all of them.
    #[allow(clippy::too_many_arguments)] // the rows, the raster's constants and the run of pieces
    fn cut(
        &self,
        along: Along,
        spacing: f64,
        rows: &mut [(f64, &mut [f64])],
        active: &[(usize, f64, f64)],
        m0: usize,
        m1: usize,
    ) {
        let Some(n) = rows.first().map(|row| row.1.len()) else { return };
        let (inv, nf) = (1.0 / spacing, n as f64);
        // The nodes `first..end` with lo ≤ u ≤ hi, from the same expression for the bands that share an
        // end; rounded by hand and without branches (`f64::floor` and `ceil` are library calls on the
        // baseline x86-64, and whether a short piece's band holds a node is a coin toss).
        let nodes = |lo: f64, hi: f64| {
            let (a, b) = ((lo * inv - 0.5).clamp(-1.0, nf), (hi * inv - 0.5).clamp(-1.0, nf));
            let (ta, tb) = (a as i64, b as i64);
            let first = ta + i64::from((ta as f64) < a);
            let end = tb + 1 - i64::from(b < tb as f64);
            (first.max(0) as usize, (end.min(n as i64)).max(0) as usize)
        };
        let at = |k: usize| (k as f64 + 0.5) * spacing;
        let count = self.pieces.len();
        // The out-sine of the piece before the vertex (the line's start takes the half disc before it).
        let mut before = if m0 == 0 { -1.0 } else { self.sines(m0 - 1).1 };
        for m in m0..=m1 {
            if m == m1 && m1 < count {
                break;
            }
            let (s0, s1) = if m < count { self.sines(m) } else { (1.0, 1.0) };
            // Vertex m, where the path turns upwards.
            if !self.off_plane && s0 > before {
                let (um, zm) = (self.u[m], self.z[m]);
                for &(i, rp, rp2) in active {
                    let z = &mut *rows[i].1;
                    let (first, end) = nodes(um + rp * before, um + rp * s0);
                    for (k, zk) in z[first..end].iter_mut().enumerate() {
                        let du = at(first + k) - um;
                        *zk = zk.min(zm - (rp2 - du * du).max(0.0).sqrt());
                    }
                }
            }
            if m == count {
                break;
            }
            let (u0, u1, z0) = (self.u[m], self.u[m + 1], self.z[m]);
            match self.pieces[m] {
                Piece::Segment { s, kappa, sigma } if !self.off_plane => {
                    for &(i, rp, _) in active {
                        let (z, drop) = (&mut *rows[i].1, rp * kappa);
                        let (first, end) = nodes(u0 + rp * sigma, u1 + rp * sigma);
                        // A band holds at most a node or two: the first without a branch.
                        let k = first.min(n - 1);
                        let v = z0 + s * (at(k) - u0) - drop;
                        z[k] = z[k].min(if first < end { v } else { f64::INFINITY });
                        for (k, zk) in z[(first + 1).min(end)..end].iter_mut().enumerate() {
                            *zk = zk.min(z0 + s * (at(first + 1 + k) - u0) - drop);
                        }
                    }
                }
                Piece::Arc { cu, cz, rho } if !self.off_plane => {
                    for &(i, rp, _) in active {
                        let (z, big) = (&mut *rows[i].1, rho + rp);
                        let (first, end) = nodes(cu + big * s0, cu + big * s1);
                        for (k, zk) in z[first..end].iter_mut().enumerate() {
                            let du = at(first + k) - cu;
                            *zk = zk.min(cz - (big * big - du * du).max(0.0).sqrt());
                        }
                    }
                }
                Piece::Exact(e) => {
                    let s = &self.exact[e as usize];
                    let (lo, hi) = footprint(s);
                    let (lo, hi) = if along == Along::X { (lo.x, hi.x) } else { (lo.y, hi.y) };
                    for &(i, _, _) in active {
                        let (v, z) = (rows[i].0, &mut *rows[i].1);
                        let (first, end) = nodes(lo, hi);
                        for (k, zk) in z[first..end].iter_mut().enumerate() {
                            *zk = zk.min(s.cut_at(along, at(first + k), v));
                        }
                    }
                }
                // Off the plane every move is an exact sweep (`Line::new`).
                _ => unreachable!("an off-plane line holds exact sweeps only"),
            }
            before = s1;
        }
    }
}

/// The lines of one raster program, sorted by offset.
struct Raster {
    along: Along,
    radius: f64,
    lines: Vec<Line>,
}

/// Node rows a raster cuts together ([`Line::cut`]): enough to read each line's pieces once per band
/// of rows rather than once per row, few enough that the band stays in cache.
const BAND: usize = 16;

impl Raster {
    /// Lowers the nodes of `rows` (as [`Line::cut`] takes them) to the lowest point any of the
    /// raster's balls reaches over them.
    ///
    /// The lines nearest the rows go first; before each line, every row's maxima over blocks of
    /// [`BLOCK`] nodes are taken, and a run of the line's pieces ([`Chunk`]) is cut into a row only if
    /// its lowest possible point there lies below the highest node it can reach. Nodes only fall, so a
    /// skipped run could not have lowered any of them: the field is the one every piece would give.
    fn cut_rows(&self, spacing: f64, rows: &mut [(f64, &mut [f64])]) {
        let r = self.radius;
        let (Some(first), Some(last)) = (rows.first().map(|row| row.0), rows.last().map(|row| row.0)) else { return };
        let lo = self.lines.partition_point(|l| l.offset <= first - r);
        let hi = self.lines.partition_point(|l| l.offset < last + r);
        let n = rows[0].1.len();
        if n == 0 {
            return;
        }
        let nb = n.div_ceil(BLOCK);
        let mid = 0.5 * (first + last);
        let mut order: Vec<&Line> = self.lines[lo..hi].iter().collect();
        order.sort_by(|a, b| (a.offset - mid).abs().total_cmp(&(b.offset - mid).abs()));
        let mut maxima = vec![0.0f64; rows.len() * nb];
        let inv = 1.0 / spacing;
        let mut take = Vec::new();
        for line in order {
            let reach = line.reach(r, rows);
            for &(i, _, _) in &reach {
                for (b, block) in rows[i].1.chunks(BLOCK).enumerate() {
                    maxima[i * nb + b] = block.iter().fold(f64::NEG_INFINITY, |m, &v| if v > m { v } else { m });
                }
            }
            for c in &line.chunks {
                take.clear();
                for &(i, rp, rp2) in &reach {
                    // The nodes within r' of the run's extent, a node wider on each side.
                    let (a, b) = ((c.u_lo - rp) * inv - 1.5, (c.u_hi + rp) * inv + 0.5);
                    if b < 0.0 || a > n as f64 {
                        continue;
                    }
                    let (k0, k1) = ((a.max(0.0) as usize).min(n - 1), (b as usize).min(n - 1));
                    let top = maxima[i * nb + k0 / BLOCK..=i * nb + k1 / BLOCK]
                        .iter()
                        .fold(f64::NEG_INFINITY, |m, &v| if v > m { v } else { m });
                    if c.z_min - rp < top {
                        take.push((i, rp, rp2));
                    }
                }
                if !take.is_empty() {
                    line.cut(self.along, spacing, rows, &take, c.m0, c.m1);
                }
            }
        }
    }

    fn moves(&self) -> usize {
        self.lines.iter().map(|l| l.pieces.len()).sum()
    }
}

/// The cutting primitive of move `m` of `p` from `from`.
fn sweep(p: &Program, from: DVec3, m: &Motion) -> CutterSweep {
    let lowest = match *m {
        Motion::Arc { centre, plane: Plane::Xz | Plane::Yz, .. } => centre.z - (from - centre).length(),
        _ => from.z.min(m.end().z),
    };
    let helix = match (p.tool.kind, *m) {
        (ToolKind::Flat, Motion::Arc { to, centre, ccw, .. }) => Some(Helix::new(from, to, centre, ccw)),
        _ => None,
    };
    CutterSweep { kind: p.tool.kind, radius: p.tool.radius(), from, motion: *m, lowest, helix }
}

/// Simulates `programs` on the stock (block top `cavity.top_z`) over the pocket at node spacing
/// `spacing` and compares the result with the exact floor.
pub fn simulate(cavity: &Cavity, cfg: &CamConfig, programs: &[Program], spacing: f64) -> Simulation {
    // The raster lines by program; every other move goes to the buckets, the roughing programs' apart:
    // they are cut first, so what they alone leave is read off the field before the rest cuts it.
    let mut rasters = Vec::new();
    let (mut rough, mut others) = (Vec::new(), Vec::new());
    for p in programs {
        let mut in_line = vec![false; p.motions.len()];
        // Lines of a program run along one axis or (the rim) two: one raster per axis.
        let mut by_axis: [Vec<Line>; 2] = [Vec::new(), Vec::new()];
        let lines: Vec<Line> = p.strokes.par_iter().map(|st| Line::new(p, st)).collect();
        for (st, line) in p.strokes.iter().zip(lines) {
            by_axis[(st.along == Along::Y) as usize].push(line);
            in_line[st.motions.clone()].iter_mut().for_each(|f| *f = true);
        }
        for (along, mut lines) in [Along::X, Along::Y].into_iter().zip(by_axis) {
            if !lines.is_empty() {
                lines.sort_by(|a, b| a.offset.total_cmp(&b.offset));
                rasters.push(Raster { along, radius: p.tool.radius(), lines });
            }
        }
        let into = if matches!(p.operation, Operation::Rough | Operation::Dimples) { &mut rough } else { &mut others };
        into.extend(
            p.walk()
                .zip(&in_line)
                .filter(|(_, &f)| !f)
                .map(|((from, m), _)| sweep(p, from, m))
                .filter(|s| s.lowest < cavity.top_z),
        );
    }
    // Square cells no larger than asked, fitting the pocket's x side exactly.
    let nx = (cavity.pocket.x / spacing).ceil() as usize;
    let spacing = cavity.pocket.x / nx as f64;
    let ny = ((cavity.pocket.y / spacing).round() as usize).max(1);
    let mut field = HeightField { spacing, nx, ny, z: vec![cavity.top_z; nx * ny] };
    // Every node keeps the lowest point of all the moves over it, in any order: the roughing first
    // (and what it leaves measured), then every other move that is not a raster line, then the rasters
    // along x over the node rows and along y over the node columns (into a transposed buffer), each
    // skipping what cannot go below a node's value so far.
    Buckets::new(&rough, cavity.pocket).cut(&rough, spacing, nx, &mut field.z);
    let roughing = roughing(cavity, cfg, &field);
    Buckets::new(&others, cavity.pocket).cut(&others, spacing, nx, &mut field.z);
    let z = &mut field.z;
    z.par_chunks_mut(nx * BAND).enumerate().for_each(|(b, band)| {
        let mut rows: Vec<(f64, &mut [f64])> =
            band.chunks_mut(nx).enumerate().map(|(k, row)| (((b * BAND + k) as f64 + 0.5) * spacing, row)).collect();
        for r in rasters.iter().filter(|r| r.along == Along::X) {
            r.cut_rows(spacing, &mut rows);
        }
    });
    for r in rasters.iter().filter(|r| r.along == Along::Y) {
        let (lo, hi) = (r.lines[0].offset - r.radius, r.lines[r.lines.len() - 1].offset + r.radius);
        let i_lo = ((lo / spacing - 0.5).floor().max(0.0) as usize).min(nx);
        let i_hi = ((hi / spacing - 0.5).ceil().max(0.0) as usize + 1).min(nx);
        let starts: Vec<usize> = (i_lo..i_hi).step_by(BAND).collect();
        let bands: Vec<(usize, Vec<f64>)> = starts
            .into_par_iter()
            .map(|i0| {
                let i1 = (i0 + BAND).min(i_hi);
                let mut cols: Vec<f64> =
                    (i0..i1).flat_map(|i| (0..ny).map(move |j| (i, j))).map(|(i, j)| z[j * nx + i]).collect();
                let mut rows: Vec<(f64, &mut [f64])> =
                    cols.chunks_mut(ny).enumerate().map(|(k, col)| (((i0 + k) as f64 + 0.5) * spacing, col)).collect();
                r.cut_rows(spacing, &mut rows);
                (i0, cols)
            })
            .collect();
        for (i0, cols) in bands {
            for (k, col) in cols.chunks(ny).enumerate() {
                for (j, v) in col.iter().enumerate() {
                    z[j * nx + i0 + k] = *v;
                }
            }
        }
    }
    let moves = rough.len() + others.len() + rasters.iter().map(Raster::moves).sum::<usize>();
    let wall = wall_gouge(cavity, programs);
    summarize(cavity, cfg, field, moves, wall, roughing)
}

/// The sweeps of a set of moves by square buckets of the node grid, each listing the sweeps whose
/// footprint box meets it, lowest first.
struct Buckets {
    size: f64,
    bx: usize,
    by: usize,
    lists: Vec<Vec<u32>>,
}

impl Buckets {
    fn new(sweeps: &[CutterSweep], pocket: DVec2) -> Self {
        let size = 2.0f64;
        let (bx, by) = ((pocket.x / size).ceil() as usize, (pocket.y / size).ceil() as usize);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bx * by];
        for (k, s) in sweeps.iter().enumerate() {
            let (lo, hi) = footprint(s);
            let i0 = ((lo.x / size).floor().max(0.0) as usize).min(bx);
            let i1 = ((hi.x / size).floor().max(-1.0) as isize).min(bx as isize - 1);
            let j0 = ((lo.y / size).floor().max(0.0) as usize).min(by);
            let j1 = ((hi.y / size).floor().max(-1.0) as isize).min(by as isize - 1);
            for j in j0 as isize..=j1 {
                for i in i0 as isize..=i1 {
                    lists[j as usize * bx + i as usize].push(k as u32);
                }
            }
        }
        lists
            .par_iter_mut()
            .for_each(|b| b.sort_by(|&p, &q| sweeps[p as usize].lowest.total_cmp(&sweeps[q as usize].lowest)));
        Self { size, bx, by, lists }
    }

    /// Lowers every node of `z` (rows of `nx` at `spacing`) to the lowest point of the sweeps over it,
    /// lowest sweep first, until none can go below the node's value.
    fn cut(&self, sweeps: &[CutterSweep], spacing: f64, nx: usize, z: &mut [f64]) {
        z.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
            let y = (j as f64 + 0.5) * spacing;
            let bj = ((y / self.size) as usize).min(self.by - 1);
            for (i, best) in row.iter_mut().enumerate() {
                let x = (i as f64 + 0.5) * spacing;
                for &k in &self.lists[bj * self.bx + ((x / self.size) as usize).min(self.bx - 1)] {
                    let s = &sweeps[k as usize];
                    if s.lowest >= *best {
                        break;
                    }
                    *best = best.min(s.cut(x, y));
                }
            }
        });
    }
}

/// The stock the flat roughing programs ([`Operation::Rough`], [`Operation::Dimples`]) leave, against
/// the exact floor: the least material over it anywhere in the pocket (the allowance they must keep)
/// and the most over the dimple field (what the finishing ball then removes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roughing {
    pub min_left: f64,
    pub min_left_at: DVec2,
    pub max_left: f64,
    pub max_left_at: DVec2,
}

/// [`Roughing`] of `field` as the roughing programs alone left it; the field band of the figures is
/// the finishing ball's ([`summarize`]).
fn roughing(cavity: &Cavity, cfg: &CamConfig, field: &HeightField) -> Roughing {
    let band = field_band(cavity, cfg);
    let start = Roughing { min_left: f64::INFINITY, min_left_at: DVec2::ZERO, max_left: 0.0, max_left_at: DVec2::ZERO };
    // Rows in parallel, combined in row order: the first extreme in row-major order wins, as in one loop.
    let rows: Vec<Roughing> = (0..field.ny)
        .into_par_iter()
        .map(|j| {
            let mut out = start;
            for i in 0..field.nx {
                let p = field.node(i, j);
                let d = field.z[j * field.nx + i] - cavity.floor_z(p.x, p.y);
                if d < out.min_left {
                    (out.min_left, out.min_left_at) = (d, p);
                }
                let wall = p.x.min(p.y).min(cavity.pocket.x - p.x).min(cavity.pocket.y - p.y);
                if wall >= band && d > out.max_left {
                    (out.max_left, out.max_left_at) = (d, p);
                }
            }
            out
        })
        .collect();
    rows.into_iter().fold(start, |mut out, row| {
        if row.min_left < out.min_left {
            (out.min_left, out.min_left_at) = (row.min_left, row.min_left_at);
        }
        if row.max_left > out.max_left {
            (out.max_left, out.max_left_at) = (row.max_left, row.max_left_at);
        }
        out
    })
}

/// The band along the walls the finishing ball cannot reach (its wall fillet).
fn field_band(cavity: &Cavity, cfg: &CamConfig) -> f64 {
    let (big_r, half) = (cavity.field.radius, 0.5 * cavity.field.pitch);
    crate::fabrication::rules::wall_fillet_band(cfg.finish.radius(), big_r, half).unwrap_or(half).max(0.0)
}

/// Horizontal bounding box of a sweep's footprint.
fn footprint(s: &CutterSweep) -> (DVec2, DVec2) {
    let (a, b) = (s.from.truncate(), s.motion.end().truncate());
    let (mut lo, mut hi) = (a.min(b), a.max(b));
    if let Motion::Arc { centre, plane, .. } = s.motion {
        let rho = (s.from - centre).length();
        let c = centre.truncate();
        let ext = match plane {
            Plane::Xy => {
                DVec2::splat(plane_coords(plane, s.from - centre).0.hypot(plane_coords(plane, s.from - centre).1))
            }
            Plane::Xz => DVec2::new(rho, 0.0),
            Plane::Yz => DVec2::new(0.0, rho),
        };
        lo = lo.min(c - ext);
        hi = hi.max(c + ext);
    }
    (lo - DVec2::splat(s.radius), hi + DVec2::splat(s.radius))
}

fn summarize(
    cavity: &Cavity,
    cfg: &CamConfig,
    field: HeightField,
    moves: usize,
    max_wall_gouge: f64,
    roughing: Roughing,
) -> Simulation {
    let field_band = field_band(cavity, cfg);
    /// One row's extremes and sums (gouge, residual over the field band, under the lenses).
    #[derive(Clone, Copy)]
    struct Row {
        gouge: (f64, DVec2),
        res: (f64, DVec2),
        opt: (f64, DVec2),
        sum2: f64,
        n: usize,
    }
    let start = Row {
        gouge: (0.0, DVec2::ZERO),
        res: (f64::NEG_INFINITY, DVec2::ZERO),
        opt: (f64::NEG_INFINITY, DVec2::ZERO),
        sum2: 0.0,
        n: 0,
    };
    // Rows in parallel, combined in row order: the first extreme in row-major order wins, as in one loop.
    let rows: Vec<Row> = (0..field.ny)
        .into_par_iter()
        .map(|j| {
            let mut row = start;
            for i in 0..field.nx {
                let p = field.node(i, j);
                let d = field.z[j * field.nx + i] - cavity.floor_z(p.x, p.y);
                if -d > row.gouge.0 {
                    row.gouge = (-d, p);
                }
                let wall = p.x.min(p.y).min(cavity.pocket.x - p.x).min(cavity.pocket.y - p.y);
                if cavity.under_lens(p) && d > row.opt.0 {
                    row.opt = (d, p);
                }
                if wall >= field_band {
                    row.sum2 += d * d;
                    row.n += 1;
                    if d > row.res.0 {
                        row.res = (d, p);
                    }
                }
            }
            row
        })
        .collect();
    let all = rows.into_iter().fold(start, |mut all, row| {
        for (a, r) in [(&mut all.gouge, row.gouge), (&mut all.res, row.res), (&mut all.opt, row.opt)] {
            if r.0 > a.0 {
                *a = r;
            }
        }
        all.sum2 += row.sum2;
        all.n += row.n;
        all
    });
    let ((gouge, gouge_at), (res, res_at), (opt, opt_at), (sum2, n)) = (all.gouge, all.res, all.opt, (all.sum2, all.n));
    let r_min = cfg.smallest_ball_radius();
    let error = field_error(field.spacing, r_min, scallop_slope(cfg));
    Simulation {
        error,
        max_gouge: gouge,
        max_gouge_at: gouge_at,
        max_residual: res,
        max_residual_at: res_at,
        rms_residual: (sum2 / n.max(1) as f64).sqrt(),
        max_residual_optical: opt,
        max_residual_optical_at: opt_at,
        field_band,
        max_wall_gouge,
        moves,
        roughing,
        field,
    }
}

/// How far any tool below the block top reaches beyond the pocket walls, outside the reliefs: checked
/// at every move end (every move is straight or an arc within the pocket between its ends).
fn wall_gouge(cavity: &Cavity, programs: &[Program]) -> f64 {
    let mut worst = 0.0f64;
    for prog in programs {
        let r = prog.tool.radius();
        for p in std::iter::once(prog.start).chain(prog.motions.iter().map(Motion::end)) {
            if p.z >= cavity.top_z {
                continue;
            }
            let out = (r - p.x).max(r - p.y).max(p.x + r - cavity.pocket.x).max(p.y + r - cavity.pocket.y);
            // A relief bore: the tool at a relief centre is inside its own hole.
            if out > 1e-9 && !(p.x < 0.0 || p.y < 0.0 || p.x > cavity.pocket.x || p.y > cavity.pocket.y) {
                worst = worst.max(out);
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the tool sampled at many points along the move, each a full ball/disc.
    fn brute_ball(a: DVec3, b: DVec3, r: f64, x: f64, y: f64) -> f64 {
        (0..=20000)
            .map(|k| {
                let c = a.lerp(b, k as f64 / 20000.0);
                let d2 = (c.x - x).powi(2) + (c.y - y).powi(2);
                if d2 <= r * r {
                    c.z - (r * r - d2).sqrt()
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn ball_segment_matches_dense_sampling() {
        let r = 3.0;
        for (a, b) in [
            (DVec3::new(0.0, 0.0, 5.0), DVec3::new(4.0, 0.0, 3.0)),
            (DVec3::new(0.0, 1.0, 5.0), DVec3::new(0.0, 1.0, 1.0)),
            (DVec3::new(-1.0, -1.0, 2.0), DVec3::new(2.0, 1.5, 2.0)),
            (DVec3::new(0.5, 0.0, 2.0), DVec3::new(2.0, 0.3, 6.0)),
        ] {
            for k in 0..50 {
                let (x, y) = (-2.0 + 0.13 * k as f64, -1.5 + 0.07 * k as f64);
                let (e, bf) = (ball_segment(a, b, r, x, y), brute_ball(a, b, r, x, y));
                assert!(e <= bf + 1e-9 && (e.is_infinite() == bf.is_infinite()), "{a} {b} ({x},{y}): {e} vs {bf}");
                if e.is_finite() {
                    assert!(bf - e < 1e-5, "{a} {b} ({x},{y}): {e} vs {bf}");
                }
            }
        }
    }

    #[test]
    fn ball_arc_matches_dense_sampling() {
        let r = 3.0;
        // Lower arc about (10, 2, 10) of radius 4.5 in the plane y = 2 (XZ), moving +x (clockwise about +Y).
        let c = DVec3::new(10.0, 2.0, 10.0);
        let at = |t: f64| c + 4.5 * DVec3::new(t.sin(), 0.0, -t.cos());
        let (a, b) = (at(-0.6), at(0.5));
        for k in 0..80 {
            let (x, y) = (5.0 + 0.13 * k as f64, 2.0 + 0.035 * (k % 40) as f64 - 0.7);
            let e = ball_arc(a, b, c, Plane::Xz, false, r, x, y);
            let bf = (0..=20000)
                .map(|s| {
                    let p = at(-0.6 + 1.1 * s as f64 / 20000.0);
                    let d2 = (p.x - x).powi(2) + (p.y - y).powi(2);
                    if d2 <= r * r {
                        p.z - (r * r - d2).sqrt()
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min);
            assert!(e <= bf + 1e-9, "({x},{y}): {e} vs {bf}");
            if bf.is_finite() {
                assert!(bf - e < 1e-5, "({x},{y}): {e} vs {bf}");
            }
        }
    }

    #[test]
    fn flat_helix_matches_dense_sampling() {
        let c = DVec3::new(0.0, 0.0, 0.0);
        let (a, b) = (DVec3::new(2.0, 0.0, 5.0), DVec3::new(-2.0, 0.0, 4.0));
        for k in 0..100 {
            let (x, y) = (-6.0 + 0.12 * k as f64, 3.0 - 0.05 * k as f64);
            let e = flat_helix(a, b, c, &Helix::new(a, b, c, true), true, 3.0, x, y);
            let bf = (0..=20000)
                .map(|s| {
                    let t = std::f64::consts::PI * s as f64 / 20000.0;
                    let p = DVec3::new(2.0 * t.cos(), 2.0 * t.sin(), 5.0 - t / std::f64::consts::PI);
                    if (p.x - x).hypot(p.y - y) <= 3.0 {
                        p.z
                    } else {
                        f64::INFINITY
                    }
                })
                .fold(f64::INFINITY, f64::min);
            assert!(e <= bf + 1e-9 && (bf - e < 1e-3 || bf.is_infinite()), "({x},{y}): {e} vs {bf}");
        }
    }

    /// The raster lines' envelopes (normal bands and vertex cones, [`Line`]) against brute force: at
    /// nodes all over a 3x3 mold without trim rings (the finishing raster along x and the rim pass
    /// along both axes), the simulated height is the lowest of every move's exact sweep, tested one by
    /// one with the closed forms the dense-sampling tests above check.
    #[test]
    fn raster_envelopes_equal_the_lowest_of_every_exact_sweep() {
        let spec = crate::spec::Spec::from_toml(
            "[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[mold]\ntrim_rings = 0\n",
        )
        .unwrap();
        let super::super::Toolpaths { config: cfg, cavity, programs } =
            super::super::Toolpaths::plan(&spec.job()).unwrap();
        let rasters: Vec<Program> =
            programs.into_iter().filter(|p| matches!(p.operation, Operation::Finish | Operation::Rim)).collect();
        assert_eq!(rasters.len(), 2, "a finishing raster and a rim pass");
        let sim = simulate(&cavity, &cfg, &rasters, 0.1);
        let f = &sim.field;
        let sweeps: Vec<CutterSweep> =
            rasters.iter().flat_map(|p| p.walk().map(move |(from, m)| sweep(p, from, m))).collect();
        let boxes: Vec<(DVec2, DVec2)> = sweeps.iter().map(footprint).collect();
        let (mut cut, mut checked) = (0, 0);
        for k in 0..(f.nx * f.ny) {
            // A deterministic scatter of about 450 nodes, walls and ridges included.
            if k % 97 != 0 {
                continue;
            }
            let (i, j) = (k % f.nx, k / f.nx);
            let p = f.node(i, j);
            let brute = sweeps
                .iter()
                .zip(&boxes)
                .filter(|(_, (lo, hi))| p.cmpge(*lo).all() && p.cmple(*hi).all())
                .map(|(s, _)| s.cut(p.x, p.y))
                .fold(cavity.top_z, f64::min);
            let z = f.z[j * f.nx + i];
            assert!((z - brute).abs() < 1e-9, "node ({i}, {j}) at {p}: simulated {z}, brute force {brute}");
            checked += 1;
            cut += usize::from(brute < cavity.top_z);
        }
        assert!(checked > 300 && cut > 200, "{checked} nodes checked, {cut} of them cut");
    }

    /// A half circle wider than the tool (radius 4, tool radius 1.5) leaves a hole inside its annulus:
    /// nodes there are not cut, nodes in the annulus are cut as dense sampling says.
    #[test]
    fn flat_arc_wider_than_the_tool_leaves_its_hole_uncut() {
        let c = DVec3::new(1.0, -2.0, 0.0);
        let (a, b) = (c + DVec3::new(4.0, 0.0, 3.0), c + DVec3::new(-4.0, 0.0, 3.0));
        let (r, rho) = (1.5, 4.0);
        let mut kinds = [0usize; 2];
        for k in 0..800 {
            let (x, y) = (c.x - 6.0 + 0.3 * (k % 40) as f64, c.y + 0.01 + 0.3 * (k / 40) as f64);
            let e = flat_helix(a, b, c, &Helix::new(a, b, c, true), true, r, x, y);
            let d = (x - c.x).hypot(y - c.y);
            if d < rho - r - 1e-6 {
                assert!(e.is_infinite(), "({x},{y}) in the hole ({d} from the centre) is cut at {e}");
                kinds[0] += 1;
            } else if d < rho + r - 1e-3 && y > c.y + 1e-3 {
                // Covered by the half circle above the centre line: cut at its height.
                assert!((e - 3.0).abs() < 1e-12, "({x},{y}): {e}");
                kinds[1] += 1;
            }
        }
        assert!(kinds.iter().all(|&n| n > 20), "both kinds of node exercised: {kinds:?}");
    }
}
