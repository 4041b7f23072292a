//! The PSF scan's inner loop: a column of jittered strata on the launch plane, traced by a
//! single-precision SIMD filter that settles the rays whose fate is certain and hands every other
//! ray to the double-precision [`LensSystem::trace_fast`].
//!
//! A plane-wave PSF sample traces ~10⁵ parallel rays through one lens cell and its neighbours. Per
//! ray the exact tracer does a sphere hit, a refraction, the bent-base root and, in the hole, a second
//! refraction and the detector root: about 40 `f64` operations with six square roots and three
//! divisions, on one ray at a time. Here the same chain runs in `f32`, 8 rays per AVX2 instruction
//! with FMA. Every decision on the way (the launch point and the sphere hit lie in one cell's prism,
//! so no other patch was met first; the sphere is hit, not grazed; refraction, no total
//! reflection; heading down; the near base root; outside or inside the hole; inside the cell; the
//! detector point inside or outside the hole, which decides detector vs. wall because the hole is
//! convex; which cell's base and hole the ray reaches; whether that cell is outside the modelled
//! ring) is accepted only when it holds with the margin `guard` (default [`FILTER_GUARD`]), far above
//! the measured `f32` error of the chain, so `f64` would take the same branch. Rays within the margin
//! of an edge (about 1 % of them) are traced in `f64`. The fates are therefore exactly those of
//! `trace_fast`, ray for ray (tested at the default margin and at a tenth of it, on rays crowded at
//! the hole edges and tilted up to 30° across cell walls).
//!
//! The kernel is built four times from the same source: for the bent lens and for the flat one
//! (plane base and detector, the κ terms dropped; `const BENT`), each for a plane wave and for a
//! point source (per-lane directions; `const POINT`).
//!
//! Written with `std::arch` intrinsics because no maintained crate offers runtime-dispatched
//! 256-bit `f32` SIMD with FMA on stable Rust (`wide` picks its instruction set at compile time, so a
//! portable build would run it 4 wide without FMA, 3× slower here). On CPUs without AVX2 + FMA the
//! column is traced ray by ray with `trace_fast`: the same fates, slower.

use glam::DVec3;

use super::atanc;
use super::rng::jitter;
use super::surrogate::{FILTER_NEWTON, SURROGATE_DEGREE};
use super::trace::{round_i32, Fate, Frame, Front, LensSystem, Ray};

/// Margin (mm) of every positional decision of the `f32` filter (and its square analogue for the
/// squared radii). The chain has ~70 operations on values below 40 mm with no ill-conditioned step
/// once grazing rays go to `f64` ([`FILTER_DISC`]); the largest error of its base and detector points
/// measured against `f64` is 2.6e-5 mm (test `column_filter_agrees_with_double_precision_ray_by_ray`,
/// which asserts it stays below a tenth of this margin; the margin is 19x it).
pub const FILTER_GUARD: f64 = 5e-4;

/// Smallest `b² − c` (mm²) of the front-sphere quadratic the filter accepts: below it the ray is
/// within 0.5 mm of grazing the sphere, where the root loses precision, and `f64` decides.
const FILTER_DISC: f32 = 0.25;

/// Rays per SIMD batch.
pub const LANES: u32 = 16;

/// One column of jittered strata on the launch plane `Z = z0`: ray `b` (`0 <= b < m`) starts at
/// `(x0 + (a + u)·dx, y0 + (b + v)·dy, z0)` with `(u, v) = jitter(key, a·m + b)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    pub key: u64,
    pub a: u32,
    pub m: u32,
    pub x0: f64,
    pub dx: f64,
    pub y0: f64,
    pub dy: f64,
}

impl Column {
    /// Launch point of stratum `b` (the `f64` formula the SIMD path reproduces bit for bit).
    #[inline]
    pub fn origin(&self, b: u32, z0: f64) -> DVec3 {
        let (u, v) = jitter(self.key, self.a * self.m + b);
        DVec3::new(self.x0 + (self.a as f64 + u) * self.dx, self.y0 + (b as f64 + v) * self.dy, z0)
    }
}

/// The cells of one settled batch, lane by lane: every lane entered through the front patch
/// `(entry_k, entry_j[i])` and ended in cell `(end_k[i], end_j[i])`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneCells {
    pub entry_k: i32,
    pub entry_j: [i32; LANES as usize],
    pub end_k: [i32; LANES as usize],
    pub end_j: [i32; LANES as usize],
    /// Bit `i`: lane `i` entered through the centre lens `(0, 0)`.
    pub entry_centre: u32,
    /// Bit `i`: lane `i` ended in the centre cell `(0, 0)`.
    pub end_centre: u32,
}

/// The filter's `f32` positions of one batch, for measuring its error against `f64` (tests): per
/// lane, the base point and (where the hole stage ran) the detector point, each as `(x, y)` in the
/// frame of the cell the base point lies in (hole axis at the origin), as `Outcome::local` has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    pub base: [[f32; LANES as usize]; 2],
    pub det: Option<[[f32; LANES as usize]; 2]>,
}

/// Where a column's ray fates go.
pub trait Sink {
    /// Whether [`Sink::probe`] wants the filter's positions (costs stores; off in production).
    const PROBE: bool = false;
    /// The `f32` positions of the batch starting at stratum `b0` (called only if `PROBE`).
    fn probe(&mut self, _b0: u32, _p: &Probe) {}
    /// Stratum `b` ended with `fate`, having entered through `entry` and ended in `cell`.
    fn ray(&mut self, b: u32, fate: Fate, entry: (i32, i32), cell: (i32, i32));
    /// The strata `b0 + i` for the set bits `i` of `mask` all ended with `fate`, in the cells `lanes`.
    #[inline]
    fn settled(&mut self, b0: u32, mut mask: u32, fate: Fate, lanes: &LaneCells) {
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            self.ray(b0 + i as u32, fate, (lanes.entry_k, lanes.entry_j[i]), (lanes.end_k[i], lanes.end_j[i]));
            mask &= mask - 1;
        }
    }
}

/// Counts by fate (indexed by `fate as usize`), and the rays detected through the centre hole,
/// split by whether they entered through the centre lens.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub fates: [u64; 7],
    /// Detected through the hole of cell (0, 0).
    pub centre: u64,
    /// Of those, entered through a neighbouring lens (cross-talk).
    pub crosstalk: u64,
}

impl Sink for Tally {
    #[inline]
    fn ray(&mut self, _b: u32, fate: Fate, entry: (i32, i32), cell: (i32, i32)) {
        self.fates[fate as usize] += 1;
        if fate == Fate::Detected && cell == (0, 0) {
            self.centre += 1;
            if entry != (0, 0) {
                self.crosstalk += 1;
            }
        }
    }
    #[inline]
    fn settled(&mut self, _b0: u32, mask: u32, fate: Fate, lanes: &LaneCells) {
        self.fates[fate as usize] += mask.count_ones() as u64;
        if fate == Fate::Detected {
            let centre = mask & lanes.end_centre;
            self.centre += centre.count_ones() as u64;
            self.crosstalk += (centre & !lanes.entry_centre).count_ones() as u64;
        }
    }
}

/// Where a column's rays come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A plane wave travelling along this unit direction.
    Parallel(DVec3),
    /// An isotropic point source at this position (above the launch plane).
    Point(DVec3),
}

impl ColumnPlan {
    /// The point source, if the light is one.
    pub fn source(&self) -> Option<DVec3> {
        match self.light {
            Light::Point(src) => Some(src),
            Light::Parallel(_) => None,
        }
    }

    /// Direction of the ray launched at `origin`: the plane wave's, or `(origin − source)/|…|`.
    #[inline]
    pub fn dir(&self, origin: DVec3) -> DVec3 {
        match self.light {
            Light::Parallel(d) => d,
            Light::Point(src) => {
                let v = origin - src;
                v / v.length_squared().sqrt()
            }
        }
    }
}

/// The set-up of [`LensSystem::trace_column`] for one launch plane and light.
#[derive(Debug, Clone)]
pub struct ColumnPlan {
    light: Light,
    z0: f64,
    /// The `f32` filter's constants; `None` when the rays are never the common case (an exact front,
    /// upward rays, a launch plane below the front) or the CPU lacks AVX2 + FMA.
    filter: Option<FilterPlan>,
}

#[derive(Debug, Clone)]
struct FilterPlan {
    inv_den: f64,
    inv_w: f64,
    w: f64,
    frames: Vec<FramePlan>,
    c: FilterConsts,
    /// The surrogate front's height correction: monomial coefficients (`f32`, as
    /// `Surrogate::coeffs`) and `1/scale`; `None` for a sphere front.
    poly: Option<(Vec<f32>, f32)>,
}

/// The filter's scalar constants (broadcast once per column).
#[derive(Debug, Clone, Copy)]
struct FilterConsts {
    cx: f32,
    cz: f32,
    r2: f32,
    inv_r: f32,
    er: f32,
    nf: f32,
    kap: f32,
    sh: f32,
    wc: f32,
    ws: f32,
    wd: f32,
    yh: f32,
    rh2_out: f32,
    rh2_in: f32,
}

/// One cell frame of the ring: the frame, the direction in it (`f32`), and the launch-point
/// offsets `ez·s + cx`, `ez·c − cz` (`ez = z0 − t_z`) of the local transform.
#[derive(Debug, Clone, Copy)]
struct FramePlan {
    f: Frame,
    dl: [f32; 3],
    kx: f64,
    kz: f64,
}

fn cpu_has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl LensSystem {
    /// The column set-up for rays launched from the plane `Z = z0` by `light`.
    pub fn column_plan(&self, light: Light, z0: f64) -> ColumnPlan {
        self.column_plan_with_guard(light, z0, FILTER_GUARD)
    }

    /// [`LensSystem::column_plan`] with the filter margin `guard` (mm); the tests shrink it to show
    /// the default's safety factor.
    pub fn column_plan_with_guard(&self, light: Light, z0: f64, guard: f64) -> ColumnPlan {
        let den = 1.0 + self.kappa * z0;
        let (d, downward) = match light {
            Light::Parallel(d) => (d, d.z < 0.0),
            Light::Point(src) => (DVec3::NEG_Z, src.z > z0 && src.is_finite()),
        };
        let sphere = match &self.front {
            Front::Sphere { centre, radius } => Some((*centre, *radius, None)),
            Front::Surrogate(s) => Some((s.centre, s.radius, Some(s))),
            Front::Mapped { .. } => None,
        };
        let filter = match sphere {
            Some((centre, radius, surrogate)) if downward && z0 >= self.z_top && den > 0.0 && cpu_has_avx2_fma() => {
                let w = self.cell().pitch();
                let r_hole = self.r_hole2.sqrt();
                let g = guard;
                let frames = (-self.ring..=self.ring)
                    .map(|k| {
                        let f = self.frame(k);
                        let dl = f.to_local_d(d);
                        let ez = z0 - f.tz;
                        FramePlan {
                            f,
                            dl: [dl.x as f32, dl.y as f32, dl.z as f32],
                            kx: ez * f.s + centre.x,
                            kz: ez * f.c - centre.z,
                        }
                    })
                    .collect();
                let c = FilterConsts {
                    cx: centre.x as f32,
                    cz: centre.z as f32,
                    r2: (radius * radius) as f32,
                    inv_r: (1.0 / radius) as f32,
                    er: (1.0 / self.eta()) as f32,
                    nf: (self.eta() / self.aperture().fill_index()) as f32,
                    kap: self.kappa as f32,
                    sh: self.aperture().sheet_thickness() as f32,
                    wc: self.wedge_c as f32,
                    ws: self.wedge_s as f32,
                    wd: (self.wedge_d - g) as f32,
                    yh: (0.5 * w - g) as f32,
                    rh2_out: ((r_hole + g) * (r_hole + g)) as f32,
                    rh2_in: ((r_hole - g).max(0.0) * (r_hole - g).max(0.0)) as f32,
                };
                let poly = surrogate.map(|s| (s.coeffs.iter().map(|&c| c as f32).collect(), (1.0 / s.scale) as f32));
                Some(FilterPlan { inv_den: 1.0 / den, inv_w: 1.0 / w, w, frames, c, poly })
            }
            _ => None,
        };
        ColumnPlan { light, z0, filter }
    }

    /// Trace every stratum of `col` along the plan's direction and report each fate to `sink`:
    /// exactly the fates of [`LensSystem::trace_fast`] ray by ray (see the module doc), in batches
    /// of [`LANES`] through the `f32` filter where the CPU allows.
    pub fn trace_column<S: Sink>(&self, plan: &ColumnPlan, col: &Column, sink: &mut S) {
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(fp) = &plan.filter {
                // SAFETY: `filter` is set only when the running CPU reports AVX2 and FMA. The flat
                // lens gets its own build with the κ terms dropped (plane base and detector).
                unsafe {
                    match (self.kappa == 0.0, plan.light, fp.poly.is_some()) {
                        (true, Light::Parallel(_), false) => {
                            self.column_avx2::<S, false, false, false>(plan, fp, col, sink)
                        }
                        (true, Light::Point(_), false) => {
                            self.column_avx2::<S, false, true, false>(plan, fp, col, sink)
                        }
                        (false, Light::Parallel(_), false) => {
                            self.column_avx2::<S, true, false, false>(plan, fp, col, sink)
                        }
                        (false, Light::Point(_), false) => {
                            self.column_avx2::<S, true, true, false>(plan, fp, col, sink)
                        }
                        (true, Light::Parallel(_), true) => {
                            self.column_avx2::<S, false, false, true>(plan, fp, col, sink)
                        }
                        (true, Light::Point(_), true) => self.column_avx2::<S, false, true, true>(plan, fp, col, sink),
                        (false, Light::Parallel(_), true) => {
                            self.column_avx2::<S, true, false, true>(plan, fp, col, sink)
                        }
                        (false, Light::Point(_), true) => self.column_avx2::<S, true, true, true>(plan, fp, col, sink),
                    }
                };
                return;
            }
        }
        self.column_exact(plan, col, 0, sink);
    }

    /// Strata `b0..m` one by one in `f64`.
    fn column_exact<S: Sink>(&self, plan: &ColumnPlan, col: &Column, b0: u32, sink: &mut S) {
        for b in b0..col.m {
            let origin = col.origin(b, plan.z0);
            let o = self.trace_fast(Ray { origin, dir: plan.dir(origin) });
            sink.ray(b, o.fate, o.entry, o.cell);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn column_avx2<S: Sink, const BENT: bool, const POINT: bool, const SURR: bool>(
        &self,
        plan: &ColumnPlan,
        fp: &FilterPlan,
        col: &Column,
        sink: &mut S,
    ) {
        use x16::{D, V};
        let c = &fp.c;
        let ring = self.ring;
        let z0 = plan.z0;
        let (k1, k2) = (col.key as u32, (col.key >> 32) as u32);
        let (x0, dx, y0, dy, av) =
            (D::splat(col.x0), D::splat(col.dx), D::splat(col.y0), D::splat(col.dy), D::splat(col.a as f64));
        let s = V::splat;
        let (one, zero, two) = (s(1.0), s(0.0), s(2.0));
        let (wc, ws, wd, yh) = (s(c.wc), s(c.ws), s(c.wd), s(c.yh));
        let (cx, cz, kap) = (s(c.cx), s(c.cz), s(c.kap));
        let (rh2_out, rh2_in) = (s(c.rh2_out), s(c.rh2_in));
        let (wf, inv_wf, theta) = (s(fp.w as f32), s((1.0 / fp.w) as f32), s((self.kappa * fp.w) as f32));
        let (ring_f, ring1_f) = (s(ring as f32), s((ring + 1) as f32));
        let inside = |x: V, y: V, z: V| y.abs().le(yh).and(x.abs().fms(wc, z.mul(ws)).le(wd));
        // Distance-to-axis coordinates of a point p (frame k) in the frame of cell k + dk, rotated
        // about o by φ = dk·κw: x' = p_x cos φ − p_z sin φ − dk·w·sinc φ (exact, no 1/κ), with the
        // even series of cos and sinc (|φ| < 0.65 here: truncation < 1e-7 relative).
        let rot_x = |px: V, pz: V, dk: V| {
            let phi = dk.mul(theta);
            let p2 = phi.mul(phi);
            let cos = one.sub(p2.mul(s(0.5).sub(p2.mul(s(1.0 / 24.0).sub(p2.mul(s(1.0 / 720.0)))))));
            let sinc = one.sub(p2.mul(s(1.0 / 6.0).sub(p2.mul(s(1.0 / 120.0).sub(p2.mul(s(1.0 / 5040.0)))))));
            px.mul(cos).sub(pz.mul(phi.mul(sinc))).sub(dk.mul(wf).mul(sinc))
        };
        // The surrogate's height correction ρ(X, Y) and its gradient (nested Horner, as
        // `Surrogate::correction`), coefficients broadcast once per column.
        const DP: usize = SURROGATE_DEGREE + 1;
        let (coef, inv_scale) = match &fp.poly {
            Some((c, k)) => {
                let mut a = [zero; DP * DP];
                for (v, &x) in a.iter_mut().zip(c) {
                    *v = s(x);
                }
                (a, s(*k))
            }
            None => ([zero; DP * DP], zero),
        };
        let poly = |x: V, y: V| {
            let (u, v) = (x.mul(inv_scale), y.mul(inv_scale));
            let (mut r, mut ru, mut rv) = (zero, zero, zero);
            for i in (0..DP).rev() {
                let (mut row, mut drow) = (zero, zero);
                for j in (0..DP - i).rev() {
                    drow = drow.fma(v, row);
                    row = row.fma(v, coef[i * DP + j]);
                }
                ru = ru.fma(u, r);
                r = r.fma(u, row);
                rv = rv.fma(u, drow);
            }
            (r, ru.mul(inv_scale), rv.mul(inv_scale))
        };
        let mut b = 0u32;
        while b < col.m {
            // Lanes past the column's end (a partial last batch) are computed and discarded.
            let live: u32 = if col.m - b >= LANES { u32::MAX >> (32 - LANES) } else { (1u32 << (col.m - b)) - 1 };
            // Jitter and f64 launch points: the arithmetic of `Column::origin`, lane by lane.
            let base = col.a * col.m + b;
            let (ux, uy) = (x16::jitter24(base, k1), x16::jitter24(base, k2));
            let xs = x0.add(av.add(ux).mul(dx));
            let ys = y0.add(D::iota(b as f64).add(uy).mul(dy));
            // The cell column k of lane 0 (as `cell_index`), the row j of every lane; lanes launched
            // over another column fail `inside`.
            let xa = xs.first();
            let arc = xa * fp.inv_den * atanc(self.kappa * xa * fp.inv_den);
            let k = round_i32(arc * fp.inv_w);
            let mut lanes = LaneCells {
                entry_k: k,
                entry_j: [0; 16],
                end_k: [0; 16],
                end_j: [0; 16],
                entry_centre: 0,
                end_centre: 0,
            };
            let (mut sheet, mut det, mut wall, mut missed) = (0u32, 0u32, 0u32, 0u32);
            if k.abs() <= ring {
                let f = &fp.frames[(k + ring) as usize];
                let jd = ys.mul(D::splat(fp.inv_w)).round();
                let jf = jd.to_f32();
                // Cell frame, relative to the sphere centre, then f32 (|o| < 2R).
                let ex = xs.sub(D::splat(f.f.tx));
                let ox = ex.fms(D::splat(f.f.c), D::splat(f.kx)).to_f32();
                let oz = ex.fma(D::splat(f.f.s), D::splat(f.kz)).to_f32();
                let oy = ys.sub(jd.mul(D::splat(fp.w))).to_f32();
                let (ddx, ddy, ddz) = match plan.light {
                    Light::Point(src) if POINT => {
                        // Per lane: (origin − source)/|…| (as `ColumnPlan::dir`), into the cell frame.
                        let (vx, vy, vz) = (xs.sub(D::splat(src.x)), ys.sub(D::splat(src.y)), D::splat(z0 - src.z));
                        let r = vx.mul(vx).add(vy.mul(vy)).add(vz.mul(vz)).sqrt();
                        let (gx, gy, gz) = (vx.div(r), vy.div(r), vz.div(r));
                        let (fc, fs) = (D::splat(f.f.c), D::splat(f.f.s));
                        (gx.mul(fc).sub(gz.mul(fs)).to_f32(), gy.to_f32(), gx.mul(fs).add(gz.mul(fc)).to_f32())
                    }
                    _ => (s(f.dl[0]), s(f.dl[1]), s(f.dl[2])),
                };
                let (px, pz) = (ox.add(cx), oz.add(cz));
                // Front sphere (|d| = 1): λ = −b − √(b² − c).
                let bq = ox.fma(ddx, oy.fma(ddy, oz.mul(ddz)));
                let cq = ox.fma(ox, oy.fma(oy, oz.fms(oz, s(c.r2))));
                let disc = bq.fms(bq, cq);
                let mut t = zero.sub(bq).sub(disc.max(zero).sqrt());
                let (mut sx, mut sy, mut sz) = (t.fma(ddx, ox), t.fma(ddy, oy), t.fma(ddz, oz));
                let ir = s(c.inv_r);
                let (mut nx, mut ny, mut nz) = (sx.mul(ir), sy.mul(ir), sz.mul(ir));
                // Surrogate: Newton on g(λ) = z − ζ(X, Y) − ρ(X, Y) (relative to the sphere centre,
                // ζ = √(r² − X² − Y²)) from the sphere's root; converged when the last step is tiny
                // and the hit stays well on the cap; the normal ∝ (−Z_x, −Z_y, 1) at the last point.
                let mut surr_ok = one.ge(zero);
                if SURR {
                    let r2v = s(c.r2);
                    let mut step = zero;
                    let (mut zx, mut zy) = (zero, zero);
                    for it in 0..=FILTER_NEWTON {
                        let q = sy.fnma(sy, sx.fnma(sx, r2v));
                        surr_ok = surr_ok.and(q.gt(s(0.25)));
                        let zeta = q.max(s(0.25)).sqrt();
                        let (rho, rx, ry) = poly(sx.add(cx), sy);
                        zx = rx.sub(sx.div(zeta));
                        zy = ry.sub(sy.div(zeta));
                        if it == FILTER_NEWTON {
                            break;
                        }
                        let g = sz.sub(zeta).sub(rho);
                        let gp = ddz.sub(zx.mul(ddx)).sub(zy.mul(ddy));
                        step = g.div(gp);
                        t = t.sub(step);
                        (sx, sy, sz) = (t.fma(ddx, ox), t.fma(ddy, oy), t.fma(ddz, oz));
                    }
                    surr_ok = surr_ok.and(step.abs().lt(s(1e-4)));
                    let inv = one.div(zx.fma(zx, zy.fma(zy, one)).sqrt());
                    (nx, ny, nz) = (zero.sub(zx).mul(inv), zero.sub(zy).mul(inv), inv);
                }
                let (qx, qy, qz) = (sx.add(cx), sy, sz.add(cz));
                // The launch point and the hit lie in this cell's prism (convex), so the ray met no
                // other patch before this one: the front inside the prism is this patch alone.
                let in0 = inside(px, oy, pz).and(inside(qx, qy, qz)).and(jf.abs().le(ring_f));
                // Refraction into the silicone.
                let er = s(c.er);
                let cosi = zero.sub(ddx.fma(nx, ddy.fma(ny, ddz.mul(nz))));
                let kk = er.mul(er).fnma(cosi.fnma(cosi, one), one);
                let gg = er.fms(cosi, kk.max(zero).sqrt());
                let (ux, uy, uz) = (er.fma(ddx, gg.mul(nx)), er.fma(ddy, gg.mul(ny)), er.fma(ddz, gg.mul(nz)));
                // Bent base κ(X² + Z²) + 2Z = 0 from q along u: the near root c/q of the stable
                // pair, certain when the ray clearly heads down and the far root q/a is beyond it.
                // Flat (compiled separately): the plane Z = 0, λ = −Z/u_z.
                let (tb, base_ok) = if BENT {
                    let down = kap.mul(qx).fma(ux, kap.fma(qz, one).mul(uz));
                    let a2 = kap.mul(ux.fma(ux, uz.mul(uz)));
                    let bb = kap.fma(qx.fma(ux, qz.mul(uz)), uz);
                    let cc = kap.fma(qx.fma(qx, qz.mul(qz)), two.mul(qz));
                    let disc2 = bb.fms(bb, a2.mul(cc));
                    let qq = disc2.max(zero).sqrt().sub(bb);
                    let tb = cc.div(qq);
                    let ok =
                        down.lt(s(-1e-2)).and(bb.lt(s(-1e-2))).and(disc2.gt(s(1e-4))).and(two.mul(a2).mul(tb).lt(qq));
                    (tb, ok)
                } else {
                    (zero.sub(qz).div(uz), uz.lt(s(-1e-2)))
                };
                let (bx, by, bz) = (tb.fma(ux, qx), tb.fma(uy, qy), tb.fma(uz, qz));
                // The cell the base point lies in: arc of its radial line atan(κX/(1 + κZ))/κ (odd
                // series, |u| ≤ 0.1: truncation < 1e-9) and row, each at least g from a cell edge.
                // 1/(1 + e), e = κZ = O(u²) on the base: the series to e³ (|e| < 0.005: error < 1e-9).
                let (arc, arc_ok) = if BENT {
                    let e = kap.mul(bz);
                    let xb = bx.mul(one.sub(e.mul(one.sub(e.mul(one.sub(e))))));
                    let u = kap.mul(xb);
                    let u2 = u.mul(u);
                    (
                        xb.mul(one.sub(u2.mul(s(1.0 / 3.0).sub(u2.mul(s(0.2).sub(u2.mul(s(1.0 / 7.0)))))))),
                        u.abs().le(s(0.1)),
                    )
                } else {
                    (bx, one.ge(zero))
                };
                let dk = arc.mul(inv_wf).round();
                let dj = by.mul(inv_wf).round();
                let cell_ok = arc.sub(dk.mul(wf)).abs().le(yh).and(by.sub(dj.mul(wf)).abs().le(yh)).and(arc_ok);
                let (kb, jb) = (dk.add(s(k as f32)), dj.add(jf));
                let ok = in0
                    .and(surr_ok)
                    .and(disc.gt(s(FILTER_DISC)))
                    .and(t.gt(s(1e-3)))
                    .and(kk.gt(s(1e-2)))
                    .and(base_ok)
                    .and(tb.gt(s(1e-2)))
                    .and(cell_ok);
                let beyond = kb.abs().gt(ring1_f).or(jb.abs().gt(ring1_f));
                missed = ok.and(beyond).mask() & live;
                let ok = ok.andnot(beyond);
                // Distance to the axis of that cell's hole (in the lens's own cell, the frame is this one).
                let shifted = dk.ne(zero).mask() & live != 0;
                let hx0 = match (shifted, BENT) {
                    (true, true) => rot_x(bx, bz, dk),
                    (true, false) => bx.sub(dk.mul(wf)),
                    (false, _) => bx,
                };
                let hy0 = by.sub(dj.mul(wf));
                let r2 = hx0.fma(hx0, hy0.mul(hy0));
                sheet = ok.and(r2.ge(rh2_out)).mask() & live;
                let hole = ok.and(r2.le(rh2_in));
                let mut probe =
                    if S::PROBE { Some(Probe { base: [hx0.to_array(), hy0.to_array()], det: None }) } else { None };
                if hole.mask() & live != 0 {
                    // Into the fill medium at the base normal ∝ (κX, 0, 1 + κZ), then the detector
                    // κ(X² + Z² − s²) + 2(Z + s) = 0 (near root). The hole is convex and the ray starts
                    // inside it: detected iff its detector point is inside (else the wall took it).
                    let nf = s(c.nf);
                    // |(κX, 1 + κZ)|² = 1 + κ(κ(X² + Z²) + 2Z) = 1 on the base: already unit.
                    let (mx, mz) = if BENT { (kap.mul(bx), kap.fma(bz, one)) } else { (zero, one) };
                    let cosh = zero.sub(ux.fma(mx, uz.mul(mz)));
                    let kh = nf.mul(nf).fnma(cosh.fnma(cosh, one), one);
                    let gh = nf.fms(cosh, kh.max(zero).sqrt());
                    let (hx, hy, hz) = (nf.fma(ux, gh.mul(mx)), nf.mul(uy), nf.fma(uz, gh.mul(mz)));
                    let sh = s(c.sh);
                    let (td, det_ok) = if BENT {
                        let a3 = kap.mul(hx.fma(hx, hz.mul(hz)));
                        let b3 = kap.fma(bx.fma(hx, bz.mul(hz)), hz);
                        let c3 = kap.fma(bx.fma(bx, bz.fms(bz, sh.mul(sh))), two.mul(bz.add(sh)));
                        let disc3 = b3.fms(b3, a3.mul(c3));
                        let q3 = disc3.max(zero).sqrt().sub(b3);
                        let td = c3.div(q3);
                        (td, b3.lt(s(-1e-2)).and(disc3.gt(s(1e-4))).and(two.mul(a3).mul(td).lt(q3)))
                    } else {
                        (zero.sub(bz.add(sh)).div(hz), hz.lt(s(-1e-2)))
                    };
                    let (ex, ey, ez) = (td.fma(hx, bx), td.fma(hy, by), td.fma(hz, bz));
                    let ex = match (shifted, BENT) {
                        (true, true) => rot_x(ex, ez, dk),
                        (true, false) => ex.sub(dk.mul(wf)),
                        (false, _) => ex,
                    };
                    let ey = ey.sub(dj.mul(wf));
                    let re2 = ex.fma(ex, ey.mul(ey));
                    let h = hole.and(kh.gt(s(1e-2))).and(det_ok).and(td.gt(zero));
                    det = h.and(re2.le(rh2_in)).mask() & live;
                    wall = h.and(re2.ge(rh2_out)).mask() & live;
                    if let Some(p) = probe.as_mut() {
                        p.det = Some([ex.to_array(), ey.to_array()]);
                    }
                }
                if let Some(p) = probe {
                    sink.probe(b, &p);
                }
                lanes.entry_j = jf.to_i32();
                lanes.end_k = kb.to_i32();
                lanes.end_j = jb.to_i32();
                let centre_j = jf.abs().lt(s(0.5)).mask();
                lanes.entry_centre = if k == 0 { centre_j } else { 0 };
                lanes.end_centre = kb.abs().lt(s(0.5)).and(jb.abs().lt(s(0.5))).mask();
            }
            sink.settled(b, sheet, Fate::AbsorbedSheet, &lanes);
            sink.settled(b, det, Fate::Detected, &lanes);
            sink.settled(b, wall, Fate::AbsorbedWall, &lanes);
            sink.settled(b, missed, Fate::Missed, &lanes);
            let mut rest = !(sheet | det | wall | missed) & live;
            while rest != 0 {
                let i = rest.trailing_zeros();
                let origin = col.origin(b + i, z0);
                let o = self.trace_fast(Ray { origin, dir: plan.dir(origin) });
                sink.ray(b + i, o.fate, o.entry, o.cell);
                rest &= rest - 1;
            }
            b += LANES;
        }
    }
}

/// 16-lane vectors for the AVX2 + FMA filter: every operation is issued on two (f32) or four (f64)
/// registers back to back, so independent dependency chains overlap (one 8-lane chain alone is
/// bound by the latency of its square roots and divisions).
#[cfg(target_arch = "x86_64")]
mod x16 {
    use std::arch::x86_64::*;

    /// 16 `f32` lanes; comparisons return all-ones lanes as masks.
    #[derive(Clone, Copy)]
    pub(super) struct V([__m256; 2]);

    /// 16 `f64` lanes.
    #[derive(Clone, Copy)]
    pub(super) struct D([__m256d; 4]);

    macro_rules! v2 {
        ($f:ident, $a:expr, $b:expr) => {
            V([$f($a.0[0], $b.0[0]), $f($a.0[1], $b.0[1])])
        };
    }
    macro_rules! v3 {
        ($f:ident, $a:expr, $b:expr, $c:expr) => {
            V([$f($a.0[0], $b.0[0], $c.0[0]), $f($a.0[1], $b.0[1], $c.0[1])])
        };
    }
    macro_rules! d2 {
        ($f:ident, $a:expr, $b:expr) => {
            D([$f($a.0[0], $b.0[0]), $f($a.0[1], $b.0[1]), $f($a.0[2], $b.0[2]), $f($a.0[3], $b.0[3])])
        };
    }
    macro_rules! d3 {
        ($f:ident, $a:expr, $b:expr, $c:expr) => {
            D([
                $f($a.0[0], $b.0[0], $c.0[0]),
                $f($a.0[1], $b.0[1], $c.0[1]),
                $f($a.0[2], $b.0[2], $c.0[2]),
                $f($a.0[3], $b.0[3], $c.0[3]),
            ])
        };
    }

    impl V {
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn splat(x: f32) -> V {
            V([_mm256_set1_ps(x); 2])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn add(self, o: V) -> V {
            v2!(_mm256_add_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sub(self, o: V) -> V {
            v2!(_mm256_sub_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn mul(self, o: V) -> V {
            v2!(_mm256_mul_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn div(self, o: V) -> V {
            v2!(_mm256_div_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn max(self, o: V) -> V {
            v2!(_mm256_max_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn and(self, o: V) -> V {
            v2!(_mm256_and_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn or(self, o: V) -> V {
            v2!(_mm256_or_ps, self, o)
        }
        /// `self & !o` (masks).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn andnot(self, o: V) -> V {
            v2!(_mm256_andnot_ps, o, self)
        }
        /// Round to the nearest integer (ties to even).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn round(self) -> V {
            const R: i32 = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
            V([_mm256_round_ps::<R>(self.0[0]), _mm256_round_ps::<R>(self.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn to_array(self) -> [f32; 16] {
            let mut out = [0f32; 16];
            let (lo, hi) = out.split_at_mut(8);
            // SAFETY: each half holds exactly 8 f32, unaligned stores.
            unsafe {
                _mm256_storeu_ps(lo.as_mut_ptr(), self.0[0]);
                _mm256_storeu_ps(hi.as_mut_ptr(), self.0[1]);
            }
            out
        }
        /// The lanes (integers) as `i32`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn to_i32(self) -> [i32; 16] {
            let mut out = [0i32; 16];
            let (lo, hi) = out.split_at_mut(8);
            // SAFETY: each half holds exactly 8 i32, unaligned stores.
            unsafe {
                _mm256_storeu_si256(lo.as_mut_ptr() as *mut __m256i, _mm256_cvtps_epi32(self.0[0]));
                _mm256_storeu_si256(hi.as_mut_ptr() as *mut __m256i, _mm256_cvtps_epi32(self.0[1]));
            }
            out
        }
        /// `self·b + c`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fma(self, b: V, c: V) -> V {
            v3!(_mm256_fmadd_ps, self, b, c)
        }
        /// `self·b − c`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fms(self, b: V, c: V) -> V {
            v3!(_mm256_fmsub_ps, self, b, c)
        }
        /// `c − self·b`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fnma(self, b: V, c: V) -> V {
            v3!(_mm256_fnmadd_ps, self, b, c)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sqrt(self) -> V {
            V([_mm256_sqrt_ps(self.0[0]), _mm256_sqrt_ps(self.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn abs(self) -> V {
            self.and(V([_mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff)); 2]))
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn lt(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_LT_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_LT_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn le(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_LE_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_LE_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn ne(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_NEQ_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_NEQ_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn gt(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_GT_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_GT_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn ge(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_GE_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_GE_OQ>(self.0[1], o.0[1])])
        }
        /// Bit `i` set iff lane `i` is set (a comparison result).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn mask(self) -> u32 {
            (_mm256_movemask_ps(self.0[0]) as u32) | ((_mm256_movemask_ps(self.0[1]) as u32) << 8)
        }
    }

    impl D {
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn splat(x: f64) -> D {
            D([_mm256_set1_pd(x); 4])
        }
        /// `(b, b + 1, …, b + 15)`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn iota(b: f64) -> D {
            let l = |i: f64| _mm256_setr_pd(b + i, b + i + 1.0, b + i + 2.0, b + i + 3.0);
            D([l(0.0), l(4.0), l(8.0), l(12.0)])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn add(self, o: D) -> D {
            d2!(_mm256_add_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sub(self, o: D) -> D {
            d2!(_mm256_sub_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn mul(self, o: D) -> D {
            d2!(_mm256_mul_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn div(self, o: D) -> D {
            d2!(_mm256_div_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sqrt(self) -> D {
            D([
                _mm256_sqrt_pd(self.0[0]),
                _mm256_sqrt_pd(self.0[1]),
                _mm256_sqrt_pd(self.0[2]),
                _mm256_sqrt_pd(self.0[3]),
            ])
        }
        /// `self·b + c` (fused: this feeds only the f32 filter, never an f64 result).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fma(self, b: D, c: D) -> D {
            d3!(_mm256_fmadd_pd, self, b, c)
        }
        /// `self·b − c` (fused, as `fma`).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fms(self, b: D, c: D) -> D {
            d3!(_mm256_fmsub_pd, self, b, c)
        }
        /// Round to the nearest integer (ties to even).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn round(self) -> D {
            const R: i32 = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
            D([
                _mm256_round_pd::<R>(self.0[0]),
                _mm256_round_pd::<R>(self.0[1]),
                _mm256_round_pd::<R>(self.0[2]),
                _mm256_round_pd::<R>(self.0[3]),
            ])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn first(self) -> f64 {
            _mm256_cvtsd_f64(self.0[0])
        }
        /// Rounded to f32, lane order kept.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn to_f32(self) -> V {
            let j = |l: __m256d, h: __m256d| _mm256_set_m128(_mm256_cvtpd_ps(h), _mm256_cvtpd_ps(l));
            V([j(self.0[0], self.0[1]), j(self.0[2], self.0[3])])
        }
    }

    /// lowbias32 (`rng::lowbias32`) of 8 lanes.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn hash8(x: __m256i) -> __m256i {
        let x = _mm256_xor_si256(x, _mm256_srli_epi32::<16>(x));
        let x = _mm256_mullo_epi32(x, _mm256_set1_epi32(0x7feb_352d));
        let x = _mm256_xor_si256(x, _mm256_srli_epi32::<15>(x));
        let x = _mm256_mullo_epi32(x, _mm256_set1_epi32(0x846c_a68bu32 as i32));
        _mm256_xor_si256(x, _mm256_srli_epi32::<16>(x))
    }

    /// `(lowbias32((base + i) ^ key) >> 8) · 2⁻²⁴` for lanes `i = 0..16`: one coordinate of
    /// `rng::jitter`, bit for bit.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub fn jitter24(base: u32, key: u32) -> D {
        let k = _mm256_set1_epi32(key as i32);
        let b = _mm256_set1_epi32(base as i32);
        let lo = _mm256_add_epi32(b, _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        let hi = _mm256_add_epi32(b, _mm256_setr_epi32(8, 9, 10, 11, 12, 13, 14, 15));
        let hl = _mm256_srli_epi32::<8>(hash8(_mm256_xor_si256(lo, k)));
        let hh = _mm256_srli_epi32::<8>(hash8(_mm256_xor_si256(hi, k)));
        let scale = _mm256_set1_pd(1.0 / (1u32 << 24) as f64);
        let cv = |v: __m128i| _mm256_mul_pd(_mm256_cvtepi32_pd(v), scale);
        D([
            cv(_mm256_castsi256_si128(hl)),
            cv(_mm256_extracti128_si256::<1>(hl)),
            cv(_mm256_castsi256_si128(hh)),
            cv(_mm256_extracti128_si256::<1>(hh)),
        ])
    }
}
