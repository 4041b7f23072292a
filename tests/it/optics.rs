//! Optics accuracy tests: the tracer against hand-derived formulas, series limits and conservation
//! laws; FOV_sim against its own converged reference; κT domain errors. Expected values never come
//! from the code under test. (The optiland cross-check is in `optics_optiland`.)

use glam::{DVec2, DVec3};
use proptest::prelude::*;

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::{r_prime_appendix_b, Analytic};
use lensmold::mechanics::DeformationModel;
use lensmold::mechanics::{DeformedCell, FemCell, FemOptions, FemStrip, Neighbours, NeoHookean};
use lensmold::optics::closed;
use lensmold::optics::column::{Column, LaneCells, Light, Probe, Sink, Tally, FILTER_GUARD};
use lensmold::optics::focus::{axis_crossing, flat_focus};
use lensmold::optics::psf::{self, FovOptions, ScanAxis, Scene};
use lensmold::optics::trace::{refract, FieldGrid, FrontField};
use lensmold::optics::{Aperture, Fate, FrontModel, LensSystem, OpticsError, Ray};

const ETA: f64 = 1.41;

fn proto() -> LensCell {
    LensCell::new(7.0, 7.5, 23.0).unwrap()
}
fn air_holes() -> Aperture {
    Aperture::new(2.0, 0.5, 1.0).unwrap()
}
fn flat() -> LensSystem {
    LensSystem::flat(proto(), ETA, air_holes(), 1).unwrap()
}
fn bent(kappa_t: f64, front: FrontModel) -> LensSystem {
    let d = Analytic.deform(&proto(), kappa_t / 23.0).unwrap();
    LensSystem::deformed(proto(), ETA, air_holes(), &d, front, 1).unwrap()
}

/// Hand derivation for a ray parallel to the axis at height h on the sphere R, apex T, index η:
/// incidence α = asin(h/R), refraction β = asin(h/(ηR)), so the ray turns by δ = α − β towards the
/// axis from the hit point at height T − sag(h). Returns (hit z, δ).
fn hand_refraction(h: f64, r: f64, t: f64, eta: f64) -> (f64, f64) {
    let alpha = (h / r).asin();
    let beta = (h / (eta * r)).asin();
    (t - (r - (r * r - h * h).sqrt()), alpha - beta)
}

#[test]
fn paraxial_limit_is_eq3() {
    let sys = flat();
    for h in [1e-3, 1e-4] {
        let f = axis_crossing(&sys, h, 0.0, true).unwrap();
        let eq3 = closed::focal_length(ETA, 7.5);
        // Third-order spherical aberration: the deviation falls like h²; 1e-3 mm → ~1e-8 relative.
        assert!((f - eq3).abs() / eq3 < 2e-7 * (h / 1e-3).powi(2) + 1e-12, "h {h}: {f} vs {eq3}");
    }
}

#[test]
fn exact_single_surface_refraction_matches_hand_formula() {
    let sys = flat();
    for i in 1..=35 {
        let h = 0.1 * i as f64;
        let (zh, delta) = hand_refraction(h, 7.5, 23.0, ETA);
        let crossing_z = zh - h / delta.tan();
        let got = axis_crossing(&sys, h, 0.0, true).unwrap();
        assert!((got - (23.0 - crossing_z)).abs() < 1e-11, "h {h}: {got} vs {}", 23.0 - crossing_z);
    }
}

#[test]
fn flat_focus_figures_match_hand_derivation() {
    let f = flat_focus(&flat()).unwrap();
    // Paraxial: front focus 25.7927 in silicone, 2.7927 of it below the base, shrunk by 1/1.41 in air.
    assert!((f.paraxial_focus_mm - (23.0 + (1.41 * 7.5 / 0.41 - 23.0) / 1.41)).abs() < 1e-12);
    // Marginal ray h = w/2: meets the base at x_b, refracts into air (sin γ = η sin δ), crosses below.
    let (zh, delta) = hand_refraction(3.5, 7.5, 23.0, ETA);
    let xb = 3.5 - zh * delta.tan();
    let gamma = (ETA * delta.sin()).asin();
    let marginal = 23.0 + xb / gamma.tan();
    assert!((f.marginal_focus_mm - marginal).abs() < 1e-11, "{} vs {marginal}", f.marginal_focus_mm);
    assert!((f.marginal_focus_silicone_mm - (23.0 - (zh - 3.5 / delta.tan()))).abs() < 1e-11);
    assert!((f.lsa_mm - (f.paraxial_focus_mm - marginal)).abs() < 1e-12);
    // Corner ray h = w/√2 is meridional: the same hand formula in its own meridian.
    let hc = 7.0 / 2f64.sqrt();
    let (zc, dc) = hand_refraction(hc, 7.5, 23.0, ETA);
    let xc = hc - zc * dc.tan();
    let corner = if xc > 0.0 { 23.0 + xc / (ETA * dc.sin()).asin().tan() } else { 23.0 - (zc - hc / dc.tan()) };
    assert!((f.corner_focus_mm - corner).abs() < 1e-10, "{} vs {corner}", f.corner_focus_mm);
    // The note's claims, checked: focus lands on the diffuser (25 mm) within 0.02 mm with air holes,
    // and the marginal focus is short by about a millimetre.
    assert!((f.paraxial_focus_mm - 25.0).abs() < 0.02);
    assert!(f.lsa_mm > 0.9 && f.lsa_mm < 1.2, "{}", f.lsa_mm);
}

#[test]
fn every_ray_has_exactly_one_fate() {
    // Rays over the centre cell at several angles: every one is accounted for by an absorber or the
    // detector, none vanishes (no Missed/Escaped/BounceLimit/NoConvergence for light that enters the
    // centre lens), and the fate counts add up to the launched rays.
    for sys in [flat(), bent(0.085, FrontModel::FittedSphere), bent(-0.2, FrontModel::Exact)] {
        let mut counts = std::collections::BTreeMap::new();
        let n = 60;
        for psi_deg in [-3.0f64, 0.0, 0.7, 5.0] {
            let d = psf::plane_wave_dir(psi_deg.to_radians(), 0.2f64.to_radians());
            for a in 0..n {
                for b in 0..n {
                    let x = -3.3 + 6.6 * (a as f64 + 0.5) / n as f64;
                    let y = -3.3 + 6.6 * (b as f64 + 0.5) / n as f64;
                    let o = sys.trace(Ray { origin: DVec3::new(x, y, sys.z_top() + 0.01), dir: d });
                    *counts.entry(o.fate).or_insert(0u64) += 1;
                }
            }
        }
        let total: u64 = counts.values().sum();
        assert_eq!(total, 4 * (n * n) as u64);
        for f in [Fate::Missed, Fate::Escaped, Fate::BounceLimit, Fate::NoConvergence] {
            assert!(!counts.contains_key(&f), "{f:?} in {counts:?}");
        }
        assert!(counts[&Fate::Detected] > 0 && counts[&Fate::AbsorbedSheet] > 0);
    }
}

#[test]
fn fast_path_agrees_with_general_tracer() {
    let mut rng = lensmold::optics::rng::SplitMix64::new(7, 0);
    for sys in [flat(), bent(0.085, FrontModel::FittedSphere), bent(-0.085, FrontModel::FittedSphere)] {
        let mut agree = 0;
        for _ in 0..20_000 {
            let psi = (rng.next_f64() - 0.5) * 0.2;
            let phi = (rng.next_f64() - 0.5) * 0.1;
            let origin = DVec3::new((rng.next_f64() - 0.5) * 21.0, (rng.next_f64() - 0.5) * 21.0, sys.z_top() + 0.01);
            let ray = Ray { origin, dir: psf::plane_wave_dir(psi, phi) };
            let (a, b) = (sys.trace(ray), sys.trace_fast(ray));
            assert_eq!((a.fate, a.cell, a.entry), (b.fate, b.cell, b.entry), "{ray:?}");
            assert!((a.local - b.local).length() < 1e-9, "{:?} vs {:?}", a.local, b.local);
            agree += 1;
        }
        assert_eq!(agree, 20_000);
    }
}

/// One reported ray: stratum, fate, entry cell, end cell.
type RayRecord = (u32, Fate, (i32, i32), (i32, i32));
/// The filter's f32 base and detector positions of one stratum.
/// Base point, detector point, the lane's margin factor.
type ProbeRecord = ([f32; 2], Option<[f32; 2]>, f32);

/// Records every ray a column reports, and the filter's f32 positions.
#[derive(Default)]
struct Record(Vec<RayRecord>, std::collections::HashMap<u32, ProbeRecord>, std::collections::HashSet<u32>);

impl Sink for Record {
    const PROBE: bool = true;
    fn ray(&mut self, b: u32, fate: Fate, entry: (i32, i32), cell: (i32, i32)) {
        self.0.push((b, fate, entry, cell));
    }
    fn settled(&mut self, b0: u32, mut mask: u32, fate: Fate, lanes: &LaneCells) {
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            self.2.insert(b0 + i as u32);
            self.ray(b0 + i as u32, fate, (lanes.entry_k[i], lanes.entry_j[i]), (lanes.end_k[i], lanes.end_j[i]));
            mask &= mask - 1;
        }
    }
    fn probe(&mut self, b0: u32, p: &Probe) {
        for i in 0..16 {
            self.1.insert(b0 + i as u32, ([p.base[0][i], p.base[1][i]], p.det.map(|d| [d[0][i], d[1][i]]), p.scale[i]));
        }
    }
}

/// Columns through the SIMD filter against ray-by-ray `trace_fast`: the same fate, entry and end
/// cell for every stratum, with the filter's margin at its default and cut tenfold. Rays are
/// crowded where decisions are close: launch points over the centre lens at near-normal incidence
/// focus onto the hole (0.25 mm radius) and its edge, and the partial last batches of odd-length
/// columns are covered. A tenth of the margin still agreeing on every ray bounds the f32 error of
/// the filter below FILTER_GUARD / 10.
/// What [`filter_against_f64`] saw.
#[derive(Debug, Default)]
struct Agreement {
    checked: u64,
    settled: u64,
    near_edge: u64,
    crossed: u64,
    /// Settled with a margin widened for a fast-turning element of a mapped front.
    scaled: u64,
    /// Settled by the filter through a patch of another column than the one launched over (the
    /// lanes it traces in the next prism's frame).
    settled_across: u64,
    /// Settled by the filter as leaving the ring without meeting a patch (no entry).
    settled_escaped: u64,
    at_guard: u64,
    max_err: f64,
}

/// Trace `columns` random columns per system through the filter (at its margin and at a tenth of it)
/// and every stratum again by `trace_fast`, asserting the same fate, entry and end cell ray by ray.
fn filter_against_f64(systems: &[LensSystem], columns: usize, seed: u64) -> Agreement {
    let mut rng = lensmold::optics::rng::SplitMix64::new(seed, 0);
    let mut a = Agreement::default();
    for sys in systems {
        for guard in [FILTER_GUARD, FILTER_GUARD / 10.0] {
            for _ in 0..columns {
                // Near-normal incidence (rays focus onto the hole and its edge) or up to ±30° (rays
                // cross into neighbouring cells and their holes, or leave the modelled ring).
                let tilt = if rng.next_f64() < 0.5 { 0.06 } else { 1.05 };
                let d = psf::plane_wave_dir((rng.next_f64() - 0.5) * tilt, (rng.next_f64() - 0.5) * tilt * 0.7);
                let z0 = sys.z_top() + 0.01;
                // A third of the columns lit by a point source 50–500 mm above the base instead.
                let light = if rng.next_f64() < 0.33 {
                    let z = 50.0 + 450.0 * rng.next_f64();
                    Light::Point(DVec3::new(-d.x / d.z * z, -d.y / d.z * z, z))
                } else {
                    Light::Parallel(d)
                };
                let plan = sys.column_plan_with_guard(light, z0, guard);
                // Mostly over the centre lens, some over the whole ring.
                let span = if rng.next_f64() < 0.8 { 7.0 } else { 21.0 };
                let m = 1 + (rng.next_u64() % 300) as u32;
                let col = Column {
                    key: rng.next_u64(),
                    a: (rng.next_u64() % 64) as u32,
                    m,
                    x0: (rng.next_f64() - 0.5) * span - 0.02,
                    dx: 6e-4,
                    y0: -0.5 * span,
                    dy: span / m as f64,
                };
                let mut rec = Record::default();
                sys.trace_column(&plan, &col, &mut rec);
                rec.0.sort_by_key(|r| r.0);
                assert_eq!(rec.0.len(), m as usize);
                a.settled += rec.2.len() as u64;
                for (b, fate, entry, cell) in rec.0 {
                    let origin = col.origin(b, z0);
                    let o = sys.trace_fast(Ray { origin, dir: plan.dir(origin) });
                    // The filter's positions against f64 where both describe the same point: the
                    // base point of sheet rays, the detector point of detected rays it settled.
                    if let (true, Some((base, det, scale))) = (rec.2.contains(&b), rec.1.get(&b)) {
                        let err = |p: [f32; 2]| {
                            ((p[0] as f64 - o.local.x).powi(2) + (p[1] as f64 - o.local.y).powi(2)).sqrt()
                        };
                        let e = match (o.fate, det) {
                            (Fate::AbsorbedSheet, _) => err(*base),
                            (Fate::Detected, Some(e)) => err(*e),
                            _ => 0.0,
                        };
                        // Against the lane's own margin: a fast-turning mapped element widens it.
                        a.max_err = a.max_err.max(e / *scale as f64);
                        a.scaled += u64::from(*scale > 1.0);
                    }
                    assert_eq!(
                        (fate, entry, cell),
                        (o.fate, o.entry, o.cell),
                        "κ {} front {:?} guard {guard} column {col:?} stratum {b}",
                        sys.kappa(),
                        sys.front_model()
                    );
                    a.checked += 1;
                    let kappa = sys.kappa();
                    let arc =
                        if kappa == 0.0 { origin.x } else { (kappa * origin.x).atan2(1.0 + kappa * origin.z) / kappa };
                    let k_launch = (arc / 7.0).round() as i32;
                    if rec.2.contains(&b) && entry.0 != k_launch && o.fate != Fate::Missed {
                        a.settled_across += 1;
                    }
                    if rec.2.contains(&b) && entry.0 == i32::MIN {
                        a.settled_escaped += 1;
                    }
                    if o.fate == Fate::Detected || o.fate == Fate::AbsorbedWall {
                        a.near_edge += 1;
                    }
                    if o.cell != o.entry {
                        a.crossed += 1;
                    }
                    // Sheet rays whose base point is within the margin of the hole's edge: the decision
                    // the filter must hand to f64 (or, at a tenth of the margin, still get right).
                    let r_hole = 0.5 * sys.aperture().hole_diameter();
                    if o.fate == Fate::AbsorbedSheet && (o.local.truncate().length() - r_hole).abs() < FILTER_GUARD {
                        a.at_guard += 1;
                    }
                }
                // The tally sink sees the same totals.
                let mut t = Tally::default();
                sys.trace_column(&plan, &col, &mut t);
                assert_eq!(t.fates.iter().sum::<u64>(), m as u64);
            }
        }
    }
    a
}

/// Columns through the SIMD filter against ray-by-ray `trace_fast`: the same fate, entry and end
/// cell for every stratum, with the filter's margin at its default and cut tenfold. Rays are
/// crowded where decisions are close: launch points over the centre lens at near-normal incidence
/// focus onto the hole (0.25 mm radius) and its edge, and the partial last batches of odd-length
/// columns are covered. A tenth of the margin still agreeing on every ray bounds the f32 error of
/// the filter below FILTER_GUARD / 10.
#[test]
fn column_filter_agrees_with_double_precision_ray_by_ray() {
    let big_holes = Aperture::new(1.5, 1.2, 1.33).unwrap();
    let systems = [
        flat(),
        bent(0.085, FrontModel::FittedSphere),
        bent(-0.085, FrontModel::FittedSphere),
        bent(-0.3, FrontModel::FittedSphere),
        LensSystem::flat(proto(), ETA, big_holes, 1).unwrap(),
        // The surrogate front (sphere + height correction, Newton in the filter) against its f64 path.
        bent(0.085, FrontModel::Surrogate),
        bent(-0.085, FrontModel::Surrogate),
    ];
    let a = filter_against_f64(&systems, 500, 11);
    assert!(a.checked > 500_000 && a.near_edge > 50_000 && a.crossed > 50_000 && a.at_guard > 100, "{a:?}");
    assert!(a.settled_across > 5_000 && a.settled_escaped > 500, "{a:?}");
    // The measured f32 error of the decision positions is far inside the margin.
    eprintln!("{a:?}: largest f32 position error of the column filter {:.3e} mm (margin {FILTER_GUARD} mm)", a.max_err);
    assert!(a.max_err > 0.0 && a.max_err < FILTER_GUARD / 10.0, "{}", a.max_err);
}

/// A bilinear height field on a regular grid, as the machined cavity's cell is (`CellFront`): the
/// `f64` evaluation written here from `FieldGrid`'s definition, so the filter's grid path is checked
/// against an independent one.
#[derive(Debug)]
struct Bilinear(FieldGrid);

impl Bilinear {
    fn sample(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let g = &self.0;
        let fx = (g.a.x + g.b.x * x).clamp(0.0, (g.nx - 1) as f64);
        let fy = (g.a.y + g.b.y * y).clamp(0.0, (g.ny - 1) as f64);
        let (i, j) = ((fx as usize).min(g.nx - 2), (fy as usize).min(g.ny - 2));
        let (u, v) = (fx - i as f64, fy - j as f64);
        let r = |a: usize, b: usize| g.values[b * g.nx + a];
        let (r00, r10, r01, r11) = (r(i, j), r(i + 1, j), r(i, j + 1), r(i + 1, j + 1));
        let h = (1.0 - v) * ((1.0 - u) * r00 + u * r10) + v * ((1.0 - u) * r01 + u * r11);
        let du = (1.0 - v) * (r10 - r00) + v * (r11 - r01);
        let dv = (1.0 - u) * (r01 - r00) + u * (r11 - r10);
        (h, du * g.b.x, dv * g.b.y)
    }
}

impl FrontField for Bilinear {
    fn height(&self, x: f64, y: f64) -> f64 {
        self.sample(x, y).0
    }
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (_, gx, gy) = self.sample(x, y);
        (gx, gy)
    }
    fn grid(&self) -> Option<FieldGrid> {
        Some(self.0.clone())
    }
}

/// The exact FEM front (the Q9 elements evaluated in the filter, Newton in f32, the rest in f64)
/// against the exact tracer ray by ray: the unit cell bent both ways, the outermost lens of a strip
/// (its walls are not radial planes), and the cell with a 10 µm scallop field on a 0.14 mm grid
/// (the machined cavity's form). The filter must also settle most rays, or it buys nothing.
#[test]
fn mapped_front_filter_agrees_with_the_exact_tracer_ray_by_ray() {
    let material = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
    let cell = proto();
    let fem = |kt: f64| FemCell::new(material, FemOptions::default()).deform(&cell, kt / 23.0).unwrap();
    let sys = |d: &DeformedCell| LensSystem::deformed(cell, ETA, air_holes(), d, FrontModel::Exact, 1).unwrap();
    let strip = FemStrip::new(material, FemOptions::default(), 9).solve(&cell, 0.085 / 23.0).unwrap();
    let edge = strip.lens(&cell, 0).unwrap().deformed;
    let (nx, ny, h) = (60, 60, 0.14);
    let mut rng = lensmold::optics::rng::SplitMix64::new(5, 1);
    let values = (0..nx * ny).map(|_| 0.01 * (rng.next_f64() - 0.5)).collect();
    let grid = FieldGrid { a: DVec2::new(30.0, 30.0), b: DVec2::new(1.0 / h, -1.0 / h), nx, ny, values };
    let scalloped = sys(&fem(0.085)).with_front_field(std::sync::Arc::new(Bilinear(grid))).unwrap();
    // Lens 1 of the strip with a ring of 2: one lens before it (then the free face), two after.
    let inner = strip.lens(&cell, 1).unwrap().deformed;
    let inner = LensSystem::deformed(cell, ETA, air_holes(), &inner, FrontModel::Exact, 2).unwrap();
    let systems = [sys(&fem(0.085)), sys(&fem(-0.085)), sys(&edge), scalloped, inner];
    let a = filter_against_f64(&systems, 120, 17);
    eprintln!("{a:?}: settled by the filter {:.3}", a.settled as f64 / a.checked as f64);
    assert!(a.checked > 100_000 && a.near_edge > 5_000 && a.crossed > 5_000 && a.settled_across > 500, "{a:?}");
    // Hits in the valley's fast-turning elements settled with their widened margins.
    assert!(a.scaled > 100, "{a:?}");
    assert!(a.max_err > 0.0 && a.max_err < FILTER_GUARD / 10.0, "{}", a.max_err);
    assert!(a.settled as f64 > 0.7 * a.checked as f64, "{a:?}");
}

/// Past a strip's free face there is no lens: the outermost lens's ring holds patches only on its
/// inner side, and no ray enters the array, or reaches a hole, beyond the face. The same lens traced as
/// if the array repeated past it (a copy of itself where the face is) takes light in through that copy:
/// the phantom neighbour the tracer once modelled, whose light made a far lobe of the edge lens's PSF.
#[test]
fn nothing_lies_past_a_strip_s_free_face() {
    let material = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
    let cell = proto();
    let strip = FemStrip::new(material, FemOptions::default(), 9).solve(&cell, 0.085 / 23.0).unwrap();
    let mut edge = strip.lens(&cell, 0).unwrap().deformed;
    let n = &edge.neighbours;
    assert_eq!((n.before, n.after, n.maps.as_ref().map(|m| m.len())), (Some(0), Some(8), Some(9)));
    let sys = LensSystem::deformed(cell, ETA, air_holes(), &edge, FrontModel::Exact, 2).unwrap();
    assert_eq!(sys.neighbours().before, Some(0));
    edge.neighbours = Neighbours::default();
    let repeated = LensSystem::deformed(cell, ETA, air_holes(), &edge, FrontModel::Exact, 2).unwrap();
    // Plane waves at −12°…+12° along the bend over the whole ring's width.
    let (mut before, mut after, mut phantom, mut sheet) = (0, 0, 0, 0);
    for psi_deg in [-12.0f64, -6.0, -2.0, 0.0, 2.0, 6.0, 12.0] {
        let (s, c) = psi_deg.to_radians().sin_cos();
        let dir = DVec3::new(s, 0.0, -c);
        for a in 0..200 {
            for b in 0..10 {
                let origin =
                    DVec3::new(-17.5 + 35.0 * (a as f64 + 0.5) / 200.0, -3.0 + 0.6 * b as f64, sys.z_top() + 0.01);
                let o = sys.trace(Ray { origin, dir });
                if o.entry.0 != i32::MIN {
                    (before, after) = (before + usize::from(o.entry.0 < 0), after + usize::from(o.entry.0 > 0));
                }
                let at_sheet = matches!(o.fate, Fate::Detected | Fate::AbsorbedSheet | Fate::AbsorbedWall);
                assert!(!at_sheet || o.cell.0 >= 0, "{o:?}: the sheet past the free face");
                sheet += usize::from(at_sheet);
                let r = repeated.trace(Ray { origin, dir });
                phantom += usize::from(r.entry.0 != i32::MIN && r.entry.0 < 0);
            }
        }
    }
    assert_eq!(before, 0, "rays entered a lens past the free face");
    assert!(after > 1000 && sheet > 1000, "{after} rays through the inner neighbours, {sheet} at the sheet");
    assert!(phantom > 1000, "{phantom} rays entered the repeated ring's copy past the face");
}

/// A strip's outermost lens's mapped patch leans out of its cell's radial walls (its material walls map
/// near, not onto, them: at κT 0.085 its rim lies at arcs −1.6 and +4.8 mm against walls at ±3.5): the
/// vertical ray through any point of the patch meets it there. The tracer once searched only the cells
/// whose arc range a ray spans, so rays through the part of the patch beyond its cell's wall missed.
#[test]
fn a_strip_lens_s_leaning_patch_is_found_where_it_leans() {
    let material = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
    let cell = proto();
    let strip = FemStrip::new(material, FemOptions::default(), 9).solve(&cell, 0.085 / 23.0).unwrap();
    let edge = strip.lens(&cell, 0).unwrap().deformed;
    let sys = LensSystem::deformed(cell, ETA, air_holes(), &edge, FrontModel::Exact, 2).unwrap();
    let arc = |p: DVec3| (sys.kappa() * p.x).atan2(1.0 + sys.kappa() * p.z) / sys.kappa();
    let lean = (arc(sys.front_point(-3.5, 0.0)) + 3.5).abs().max((arc(sys.front_point(3.5, 0.0)) - 3.5).abs());
    assert!(lean > 1.0, "the outermost lens's patch leans {lean} mm: the case this test is for");
    let (mut wrong, mut beyond) = (Vec::new(), 0);
    for a in 0..=138 {
        for b in 0..=12 {
            let q = sys.front_point(-3.45 + 6.9 * a as f64 / 138.0, -3.0 + 6.0 * b as f64 / 12.0);
            beyond += usize::from(arc(q).abs() > 3.5);
            let o = sys.trace(Ray { origin: DVec3::new(q.x, q.y, sys.z_top() + 0.01), dir: DVec3::NEG_Z });
            if o.entry != (0, 0) {
                wrong.push((q.x, q.y, o.entry));
            }
        }
    }
    assert!(beyond > 100, "{beyond} points beyond the cell's walls");
    assert!(
        wrong.is_empty(),
        "{} of 1807 vertical rays missed the patch point they aim at: {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(5)]
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha, ..ProptestConfig::default() })]

    /// Seeded random rays: the front hit lies on the sphere, and both refractions obey Snell in
    /// vector form, n1 (d × n) = n2 (d' × n), to 1e-12.
    #[test]
    fn snell_holds_at_both_surfaces(x in -3.4f64..3.4, y in -3.4f64..3.4, psi in -0.3f64..0.3, phi in -0.3f64..0.3) {
        let sys = flat();
        let d = psf::plane_wave_dir(psi, phi);
        let origin = DVec3::new(x, y, sys.z_top() + 0.01) - d * 0.0;
        if let Some(p) = sys.trace_unclipped(Ray { origin, dir: d }) {
            // The sphere of whichever cell the ray entered (flat: centres on the 7 mm grid).
            let c = DVec3::new(7.0 * (p.front.x / 7.0).round(), 7.0 * (p.front.y / 7.0).round(), 23.0 - 7.5);
            prop_assert!(((p.front - c).length() - 7.5).abs() < 1e-12);
            let n = (p.front - c) / 7.5;
            prop_assert!((d.cross(n) - ETA * p.in_lens.cross(n)).length() < 1e-12);
            prop_assert!(p.base.z.abs() < 1e-12);
            prop_assert!((ETA * p.in_lens.cross(DVec3::Z) - 1.0 * p.in_hole.cross(DVec3::Z)).length() < 1e-12);
            prop_assert!((p.detector.z + 2.0).abs() < 1e-12);
        }
    }

    /// The exact (mapped) front surface: the Newton hit is a point of the Rivlin image of the cast
    /// front, and Snell holds there with the mapped surface's normal.
    #[test]
    fn exact_front_hits_the_mapped_surface(x in -3.0f64..3.0, y in -3.0f64..3.0, psi in -0.1f64..0.1, kt in -0.3f64..0.4) {
        let d = Analytic.deform(&proto(), kt / 23.0).unwrap();
        let sys = LensSystem::deformed(proto(), ETA, air_holes(), &d, FrontModel::Exact, 1).unwrap();
        let dir = psf::plane_wave_dir(psi, 0.0);
        if let Some(p) = sys.trace_unclipped(Ray { origin: DVec3::new(x, y, sys.z_top() + 0.01), dir }) {
            // Rivlin's map keeps radial lines material: invert θ = κx by hand.
            let kappa = kt / 23.0;
            let xm = if kappa == 0.0 { p.front.x } else { (kappa * p.front.x).atan2(1.0 + kappa * p.front.z) / kappa };
            // Only rays that entered the centre cell (material |x|, |y| <= w/2) are checked here.
            prop_assume!(xm.abs() <= 3.5 && p.front.y.abs() <= 3.5);
            let cell = proto();
            let q = d.map.map(DVec2::new(xm, cell.front_z(xm, p.front.y)));
            prop_assert!((q - DVec2::new(p.front.x, p.front.z)).length() < 1e-10);
            // Normal by finite differences of the parametric surface.
            let s = |u: f64, v: f64| { let m = d.map.map(DVec2::new(u, cell.front_z(u, v))); DVec3::new(m.x, v, m.y) };
            let e = 1e-6;
            let su = (s(xm + e, p.front.y) - s(xm - e, p.front.y)) / (2.0 * e);
            let sv = (s(xm, p.front.y + e) - s(xm, p.front.y - e)) / (2.0 * e);
            let n = su.cross(sv).normalize();
            let n = if n.z < 0.0 { -n } else { n };
            // Snell with the FD normal holds to the FD error (~1e-9).
            prop_assert!((dir.cross(n) - ETA * p.in_lens.cross(n)).length() < 1e-8);
        }
    }
}

#[test]
fn refract_handles_total_internal_reflection() {
    let n = DVec3::Z;
    // From silicone into air beyond the critical angle asin(1/1.41) = 45.2°: reflected.
    let d = DVec3::new(50f64.to_radians().sin(), 0.0, -50f64.to_radians().cos());
    assert!(refract(d, n, ETA, 1.0).is_none());
    let d = DVec3::new(40f64.to_radians().sin(), 0.0, -40f64.to_radians().cos());
    let t = refract(d, n, ETA, 1.0).unwrap();
    assert!((t.x - ETA * 40f64.to_radians().sin()).abs() < 1e-15 && (t.length() - 1.0).abs() < 1e-15);
}

#[test]
fn eq15_is_appendix_b_under_eq14() {
    // With R = T(η − 1)/η, eq 15 must equal ηR'/((η − 1)T) with eq 13's R' (the mechanics home of eq 13).
    let t = 23.0;
    let r = closed::eq14_radius(ETA, t);
    let cell = LensCell::new(7.0, r, t).unwrap();
    let (a, b) = (3.5, cell.sag(3.5));
    for kt in [-0.4, -0.085, -0.01, 0.001, 0.04, 0.085, 0.3] {
        let rp = r_prime_appendix_b(&cell, kt / t);
        let via13 = closed::focal_length(ETA, rp) / t;
        let eq15 = closed::f_act_over_t_eq15(kt, a, b).unwrap();
        assert!((via13 - eq15).abs() < 1e-13, "κT {kt}: {via13} vs {eq15}");
    }
    // The paper's prototype does not satisfy eq 14: its flat focal length is 25.79, not T = 23.
    assert!((closed::focal_length(ETA, 7.5) / t - 1.0).abs() > 0.1);
}

#[test]
fn kappa_t_beyond_the_fold_is_a_clear_error() {
    assert!(matches!(closed::f_des_over_t(ETA, -0.5), Err(OpticsError::CurvatureOutOfRange { .. })));
    let d = Analytic.deform(&proto(), -0.49 / 23.0).unwrap();
    let mut bad = d.clone();
    bad.kappa = -0.6 / 23.0;
    let e = LensSystem::deformed(proto(), ETA, air_holes(), &bad, FrontModel::FittedSphere, 1).unwrap_err();
    assert!(e.to_string().contains("κT = -0.6"), "{e}");
    assert!(!e.to_string().ends_with('.'));
    assert!(LensSystem::deformed(proto(), ETA, air_holes(), &d, FrontModel::Exact, 1).is_ok());
    assert!(matches!(Aperture::new(2.0, 0.5, 0.5), Err(OpticsError::BadParameter { .. })));
    assert!(matches!(
        LensSystem::flat(proto(), ETA, Aperture::new(2.0, 7.5, 1.0).unwrap(), 1),
        Err(OpticsError::HoleTooLarge { .. })
    ));
}

#[test]
fn psf_is_symmetric_and_crosstalk_is_blocked() {
    // The flat lens is symmetric: P(ψ) = P(−ψ) up to sampling noise; across the bend likewise.
    let sys = flat();
    let coords: Vec<f64> = [-0.6f64, -0.3, 0.3, 0.6].iter().map(|d| d.to_radians()).collect();
    for axis in [ScanAxis::Bending, ScanAxis::Cross] {
        let p = psf::scan(&sys, Scene::Infinite, axis, &coords, 256, 3);
        for (a, b) in [(0, 3), (1, 2)] {
            let rel = (p.power[a] - p.power[b]).abs() / p.power[a].max(p.power[b]);
            assert!(rel < 0.02, "{axis:?}: {} vs {}", p.power[a], p.power[b]);
        }
        assert_eq!(p.fates.total(), p.rays());
    }
    // Directly at a neighbour's axis direction nothing reaches the centre hole: the sheet blocks it.
    let far = psf::scan(&sys, Scene::Infinite, ScanAxis::Bending, &[10f64.to_radians()], 256, 3);
    assert_eq!(far.power[0], 0.0);
}

#[test]
fn fov_sim_error_estimate_is_honest() {
    // FOV_sim at 1e-2 must lie within 1e-2 of a reference computed at 1e-3 (finer levels, 4× rays per
    // level): the estimator's claim is checked against more rays, not against itself.
    let sys = flat();
    let coarse = psf::fov_sim(&sys, &FovOptions { rel_tol: 1e-2, ..FovOptions::default() }).unwrap();
    let fine = psf::fov_sim(&sys, &FovOptions { rel_tol: 2e-3, seed: 99, ..FovOptions::default() }).unwrap();
    let rel = (coarse.width - fine.width).abs() / fine.width;
    assert!(rel < 1e-2, "coarse {} fine {} rel {rel}", coarse.width, fine.width);
    assert!(coarse.rays_total < fine.rays_total);
    // Flat-state FOV of order one degree from the hole alone (the note's claim, checked).
    let deg = fine.angle.to_degrees();
    assert!(deg > 0.7 && deg < 1.4, "{deg}");
}

#[test]
fn cli_trace_writes_json_and_plots() {
    use crate::cli_util::Dir;
    let dir = Dir::new();
    let out = dir
        .command()
        // the closed forms below are the analytic model's (the spec's default model is fem-cell)
        .args([
            "trace",
            "--model",
            "analytic",
            "--kappa-t",
            "0,0.085",
            "--front",
            "fitted-sphere",
            "--rel-tol",
            "3e-2",
            "--json",
            "-o",
            "tr",
        ])
        .run()
        .assert_success();
    let v: serde_json::Value = serde_json::from_str(&out.stdout).expect("--json prints one JSON document");
    let curves = v["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 2);
    for key in [
        "kappa_t",
        "f_des_over_t",
        "f_act_over_t",
        "fov_des_deg",
        "fov_max_deg",
        "fov_fix_deg",
        "fov_sim_deg",
        "t_prime_over_t",
        "r_prime_mm",
    ] {
        assert!(curves[1][key].is_f64(), "{key}");
    }
    // Closed forms checked by hand: FOV_des = 7·0.085/23 rad, T'/T = 2/(√1.17 + 1) (eq 7).
    assert!((curves[1]["fov_des_deg"].as_f64().unwrap() - (7.0 * 0.085 / 23.0f64).to_degrees()).abs() < 1e-12);
    assert!((curves[1]["t_prime_over_t"].as_f64().unwrap() - 2.0 / (1.17f64.sqrt() + 1.0)).abs() < 1e-12);
    // Paraxial focus from the apex: the front focuses at f = ηR/(η − 1), past the base T, so the rest
    // refracts into the air-filled hole and scales by 1/η: T + (f − T)/η.
    let f = 1.41 * 7.5 / 0.41;
    assert!((v["flat"]["paraxial_focus_mm"].as_f64().unwrap() - (23.0 + (f - 23.0) / 1.41)).abs() < 1e-9);
    assert!(v["flat"]["marginal_focus_mm"].as_f64().unwrap() < 24.0);
    // FOV_sim grows with curvature (the adaptation the paper is about).
    assert!(curves[1]["fov_sim_deg"].as_f64().unwrap() > curves[0]["fov_sim_deg"].as_f64().unwrap());
    let files = dir.files();
    for f in ["tr/trace.json", "tr/fov.svg", "tr/fov.json", "tr/psf.svg", "tr/psf.json"] {
        assert!(files.iter().any(|x| x == f), "{f} missing from {files:?}");
    }
    assert_eq!(dir.read("tr/trace.json"), out.stdout.trim_end().as_bytes());
    // Bad curvature: exit code 2 with the value named.
    let bad = dir.command().args(["trace", "--kappa-t", "-0.6", "-o", "tr2"]).run().assert_code(2);
    assert!(bad.stderr.contains("-0.6") && bad.stderr.contains("κT"), "{}", bad.stderr);
}

/// Unpolarized Fresnel transmittance against the textbook values for air → glass (n = 1.5):
/// R = ((n − 1)/(n + 1))² = 0.04 at normal incidence; at 45°, R_s = 0.0920 and R_p = 0.0085 (Hecht,
/// Optics, §4.6); at Brewster's angle atan(1.5), R_p = 0 and R_s = sin²(θ_i − θ_t) = 0.1479.
#[test]
fn fresnel_transmittance_matches_textbook_values() {
    use lensmold::optics::trace::fresnel_transmittance;
    let t = |theta_i: f64| {
        let (n1, n2) = (1.0, 1.5);
        let st = n1 * theta_i.sin() / n2;
        fresnel_transmittance(n1, n2, theta_i.cos(), (1.0 - st * st).sqrt())
    };
    assert!((t(0.0) - 0.96).abs() < 1e-12);
    assert!((t(45f64.to_radians()) - (1.0 - 0.5 * (0.0920 + 0.0085))).abs() < 1e-4, "{}", t(45f64.to_radians()));
    assert!((t(1.5f64.atan()) - (1.0 - 0.5 * 0.1479)).abs() < 1e-4);
    // Reversibility (Stokes): the same interface crossed the other way transmits the same.
    let (ci, ct) = (30f64.to_radians().cos(), (30f64.to_radians().sin() / 1.5).asin().cos());
    assert!((fresnel_transmittance(1.0, 1.5, ci, ct) - fresnel_transmittance(1.5, 1.0, ct, ci)).abs() < 1e-15);
}

/// The axial ray of the flat lens crosses both surfaces at normal incidence: its transmittance is
/// (1 − ((η − 1)/(η + 1))²)² with air in the holes; and Fresnel weighting moves FOV_sim by less than
/// the default accuracy target 1e-3
/// (the loss varies little across the few degrees of the PSF; the measured change is printed).
#[test]
fn fresnel_losses_on_the_axis_and_their_effect_on_fov_sim() {
    let sys = flat();
    let (o, t) = sys.trace_transmitted(Ray { origin: DVec3::new(0.0, 0.0, sys.z_top() + 0.01), dir: -DVec3::Z });
    assert_eq!(o.fate, Fate::Detected);
    let r = ((ETA - 1.0) / (ETA + 1.0)).powi(2);
    assert!((t - (1.0 - r) * (1.0 - r)).abs() < 1e-12, "{t}");
    let opts = FovOptions { rel_tol: 3e-3, ..FovOptions::default() };
    for sys in [flat(), bent(0.085, FrontModel::FittedSphere)] {
        let plain = psf::fov_sim(&sys, &opts).unwrap();
        let lossy = psf::fov_sim(&sys.clone().with_fresnel(true), &opts).unwrap();
        let rel = lossy.width / plain.width - 1.0;
        let energy = lossy.psf.energy() / plain.psf.energy();
        eprintln!(
            "κ {:.5}: FOV_sim {:.4}° → {:.4}° with Fresnel ({rel:+.2e}); PSF energy × {energy:.4}",
            sys.kappa(),
            plain.angle.to_degrees(),
            lossy.angle.to_degrees()
        );
        assert!(rel.abs() < 1e-3, "{rel}");
        // Two refractions at 0–40° incidence pass 0.90–0.95 of the power.
        assert!(energy > 0.88 && energy < 0.95, "{energy}");
    }
}

#[test]
fn fem_exact_front_at_zero_curvature_is_the_closed_form_sphere() {
    // At κT = 0 the FEM nodes stay where they were and the Q9 interpolant of undeformed nodes is the
    // element map itself (x linear in ξ, z = S(η)·H(ξ) with S linear and H quadratic), so the exact
    // front of an FEM field — the unit cell's and the middle lens of a 5-lens strip (no periodic
    // extension: its ring is its real neighbours, each its own lens's field, and the holes one further) — is the lens sphere
    // the flat system intersects in closed form. Every ray must hit
    // the same cell at the same point with the same refracted direction: the FEM field's evaluation,
    // Newton on it and the arc-range skip of patches a ray cannot meet change nothing measurable.
    use lensmold::mechanics::fem::{FemCell, FemOptions, FemStrip};
    use lensmold::mechanics::NeoHookean;
    let silicone = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
    let unit = FemCell::new(silicone, FemOptions::default()).deform(&proto(), 0.0).unwrap();
    let strip = FemStrip::new(silicone, FemOptions::for_accuracy(1e-3), 5).solve(&proto(), 0.0).unwrap();
    let middle = strip.lens(&proto(), 2).unwrap().deformed;
    let sphere = flat();
    for d in [unit, middle] {
        let exact = LensSystem::deformed(proto(), ETA, air_holes(), &d, FrontModel::Exact, 1).unwrap();
        let (mut worst_hit, mut worst_dir, mut hits) = (0.0f64, 0.0f64, 0);
        for psi_deg in [-20.0f64, -4.0, 0.0, 1.5, 12.0] {
            let dir = psf::plane_wave_dir(psi_deg.to_radians(), (0.4 * psi_deg).to_radians());
            for a in 0..30 {
                for b in 0..30 {
                    let x = -5.2 + 10.4 * (a as f64 + 0.5) / 30.0;
                    let y = -5.2 + 10.4 * (b as f64 + 0.5) / 30.0;
                    let ray = Ray { origin: DVec3::new(x, y, sphere.z_top() + 0.01), dir };
                    let (e, s) = (exact.trace(ray), sphere.trace(ray));
                    assert_eq!((e.fate, e.entry, e.cell), (s.fate, s.entry, s.cell), "{ray:?}");
                    match (exact.trace_unclipped(ray), sphere.trace_unclipped(ray)) {
                        (Some(e), Some(s)) => {
                            worst_hit = worst_hit.max((e.front - s.front).length());
                            worst_dir = worst_dir.max((e.in_lens - s.in_lens).length());
                            hits += 1;
                        }
                        (e, s) => assert_eq!(e.is_some(), s.is_some(), "{ray:?}"),
                    }
                }
            }
        }
        assert!(hits > 3000, "{hits}");
        assert!(worst_hit < 1e-12 && worst_dir < 1e-12, "front hit {worst_hit:.2e} mm, direction {worst_dir:.2e}");
    }
}
