//! Stability where methods fail: one test per edge of the README's "Stability" table, each provoking
//! its edge and checking what lensmold does there against a closed form or an independent reference.

use glam::DVec3;

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::{Analytic, DeformationModel};
use lensmold::optics::psf::{self, FovOptions, ScanAxis, Scene};
use lensmold::optics::{Aperture, Fate, FrontModel, LensSystem, Ray};

const ETA: f64 = 1.41;

fn proto() -> LensCell {
    LensCell::new(7.0, 7.5, 23.0).unwrap()
}
fn air_holes() -> Aperture {
    Aperture::new(2.0, 0.5, 1.0).unwrap()
}

/// Oblique and grazing plane-wave rays over the centre cell, launched just above the front.
fn oblique_rays(sys: &LensSystem) -> Vec<Ray> {
    let n = 40;
    let mut rays = Vec::new();
    for psi_deg in [30.0f64, 60.0, 80.0, 85.0, 88.0, 89.9] {
        for phi_deg in [0.0f64, 0.3, 20.0] {
            let dir = psf::plane_wave_dir(psi_deg.to_radians(), phi_deg.to_radians());
            for a in 0..n {
                for b in 0..n {
                    let x = -3.3 + 6.6 * (a as f64 + 0.5) / n as f64;
                    let y = -3.3 + 6.6 * (b as f64 + 0.5) / n as f64;
                    rays.push(Ray { origin: DVec3::new(x, y, sys.z_top() + 0.01), dir });
                }
            }
        }
    }
    rays
}

#[test]
fn exact_front_newton_that_fails_is_backed_by_bracketing() {
    // At κT = 0 the analytic map is the identity, so the exact (mapped, Newton) front is the sphere
    // the flat system intersects in closed form. Oblique rays (30°–89.9°) that cross a patch's edge
    // or pass over it make Newton cycle or leave the sphere's footprint (before the bracketing
    // fallback, 20–70 % of these rays ended as NoConvergence); every ray must now end as the closed
    // form says, at the same point.
    let d = Analytic.deform(&proto(), 0.0).unwrap();
    let exact = LensSystem::deformed(proto(), ETA, air_holes(), &d, FrontModel::Exact, 1).unwrap();
    let sphere = LensSystem::flat(proto(), ETA, air_holes(), 1).unwrap();
    let rays = oblique_rays(&sphere);
    let mut worst = 0.0f64;
    for ray in &rays {
        let (a, b) = (exact.trace(*ray), sphere.trace(*ray));
        assert_eq!((a.fate, a.entry, a.cell), (b.fate, b.entry, b.cell), "{ray:?}");
        worst = worst.max((a.local - b.local).length());
    }
    assert!(worst < 1e-7, "worst end-point difference {worst:.3e} mm");
    // and on bent fronts (no closed form there): no ray is left undecided
    for kt in [-0.2, 0.085, 0.3] {
        let d = Analytic.deform(&proto(), kt / 23.0).unwrap();
        let sys = LensSystem::deformed(proto(), ETA, air_holes(), &d, FrontModel::Exact, 1).unwrap();
        let undecided = oblique_rays(&sys).iter().filter(|r| sys.trace(**r).fate == Fate::NoConvergence).count();
        assert_eq!(undecided, 0, "κT {kt}");
    }
}

#[test]
fn total_internal_reflection_in_the_lens_is_followed_to_its_exit() {
    // A thin flat lens (T = 6 mm) and a ray at 89° from the axis (grazing the valley) entering the left
    // flank of the centre cap: it refracts to ~57° from the axis, meets the base in the hole of the next
    // lens (x = 7), where silicone → air is beyond the critical angle asin(1/1.41) = 45.2°, reflects, and
    // leaves through the front of the lens after. Hand-derived in the meridional plane (angles, Snell in
    // scalar form, circle roots), then compared with the 3-D tracer.
    let (w, r, t, eta) = (7.0, 7.5, 6.0, ETA);
    let cell = LensCell::new(w, r, t).unwrap();
    let sys = LensSystem::flat(cell, eta, air_holes(), 2).unwrap();
    let psi = 89f64.to_radians();
    let cz = t - r;
    // Entry at x_f < 0: the inward normal leans |α| toward +x, incidence ψ − |α|, refracted direction
    // |α| + asin(sin(ψ − |α|)/η) from the −z axis; the base is met at x_f + z_f tan φ₁.
    let path = |xf: f64| {
        let a = (-xf / r).asin();
        let phi1 = a + ((psi - a).sin() / eta).asin();
        let zf = cz + (r * r - xf * xf).sqrt();
        (zf, phi1, xf + zf * phi1.tan())
    };
    let (mut lo, mut hi) = (-2.0, -1.0);
    assert!(path(lo).2 > w && path(hi).2 < w);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if path(mid).2 > w {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let xf = 0.5 * (lo + hi);
    let (zf, phi1, xb) = path(xf);
    assert!(
        (xb - w).abs() < 1e-9 && eta * phi1.sin() > 1.0,
        "the hand path must reach the hole beyond the critical angle"
    );
    // Reflected at (w, 0) upward at φ₁ from +z; leaves through cap k = 2 (centre (2w, cz)): exit root.
    let (p, d) = (glam::DVec2::new(w, 0.0), glam::DVec2::new(phi1.sin(), phi1.cos()));
    let oc = p - glam::DVec2::new(2.0 * w, cz);
    let b = oc.dot(d);
    let s = -b + (b * b - (oc.length_squared() - r * r)).sqrt();
    let exit = p + s * d;
    assert!((exit.x - 2.0 * w).abs() < 0.5 * w, "the hand path must leave through the cap of lens 2");
    let beta = ((exit.x - 2.0 * w) / r).asin();
    let sin_out = eta * (phi1 - beta).sin();
    assert!(sin_out.abs() < 1.0, "the hand path must not reflect again at the front");
    let out = beta + sin_out.asin();

    let hit = DVec3::new(xf, 0.0, zf);
    let dir = DVec3::new(psi.sin(), 0.0, -psi.cos());
    let o = sys.trace(Ray { origin: hit - 1e-3 * dir, dir });
    assert_eq!((o.fate, o.entry, o.cell), (Fate::Escaped, (0, 0), (2, 0)), "{o:?}");
    assert!((o.local - DVec3::new(exit.x - 2.0 * w, 0.0, exit.y)).length() < 1e-9, "{o:?} vs {exit}");
    assert!((o.dir - DVec3::new(out.sin(), 0.0, out.cos())).length() < 1e-9, "{o:?} vs {out}");
}

#[test]
fn support_search_finds_the_crosstalk_lobes() {
    // Wide holes (0.9 and 1.2 mm in a 1.5 mm sheet, filled n = 1.33) open the cross-talk path: light
    // entering a neighbour reaches the centre hole at large scene angles, ghost lobes beside the main
    // one. The support search (241 coarse angles over ±30°, 96² rays per tile) must cover every angle
    // where a dense reference scan (0.05° steps, 48² rays per tile) sees light.
    let mut ghosts_seen = 0;
    for hole in [0.9, 1.2] {
        let big = Aperture::new(1.5, hole, 1.33).unwrap();
        let ring = psf::ring_bound(&LensSystem::flat(proto(), ETA, big, 1).unwrap()).unwrap_or(4);
        let sys = LensSystem::flat(proto(), ETA, big, ring).unwrap();
        let (runs, _, _) = psf::support(&sys, &FovOptions::default()).unwrap();
        let coords: Vec<f64> = (0..=1200).map(|i| (-30.0 + 0.05 * i as f64).to_radians()).collect();
        let dense = psf::scan_with(&sys, Scene::Infinite, ScanAxis::Bending, &coords, 48, 0xD5, 1);
        // Lobes of the dense PSF: maximal runs of lit angles, with their peak power.
        let mut lobes: Vec<(f64, f64, f64)> = Vec::new();
        for (i, (&u, &p)) in coords.iter().zip(&dense.power).enumerate() {
            if p > 0.0 {
                match lobes.last_mut() {
                    Some(l) if i > 0 && dense.power[i - 1] > 0.0 => {
                        l.1 = u;
                        l.2 = l.2.max(p);
                    }
                    _ => lobes.push((u, u, p)),
                }
            }
        }
        let main = lobes.iter().fold(0.0, |m: f64, l| m.max(l.2));
        ghosts_seen += lobes.iter().filter(|l| !(l.0 <= 0.0 && l.1 >= 0.0)).count();
        eprintln!(
            "hole {hole} mm, ring {ring}: lobes {:?} (deg, peak/main), support {:?} deg",
            lobes.iter().map(|l| (l.0.to_degrees(), l.1.to_degrees(), l.2 / main)).collect::<Vec<_>>(),
            runs.iter().map(|r| (r.0.to_degrees(), r.1.to_degrees())).collect::<Vec<_>>()
        );
        for (&u, &p) in coords.iter().zip(&dense.power) {
            if p > 0.0 {
                let inside = runs.iter().any(|r| r.0 <= u && u <= r.1);
                assert!(inside, "hole {hole}: lit angle {}° (power {p:.2e}) outside the support", u.to_degrees());
            }
        }
    }
    assert!(ghosts_seen >= 2, "the cases must have ghost lobes");
}
