//! The rung chooser (`optics::ladder`) and the surrogate front: a looser budget picks cheaper rungs,
//! and every chosen answer is inside its budget against the finest rung (the exact mapped front,
//! traced by Newton ray by ray, at a finer sampling level than any budget asks for) — a reference the
//! chooser never computes itself.

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::Analytic;
use lensmold::optics::ladder::{trace_within, FRONT_RUNGS};
use lensmold::optics::psf::{support, width_at_level, FovOptions};
use lensmold::optics::sweep::{system_at, SweepConfig};
use lensmold::optics::{Aperture, FrontModel};

fn prototype(kappa_t: f64) -> SweepConfig {
    SweepConfig {
        cell: LensCell::new(7.0, 7.5, 23.0).unwrap(),
        eta: 1.41,
        aperture: Aperture::new(2.0, 0.5, 1.0).unwrap(),
        kappa_t: vec![kappa_t],
        front: FrontModel::Exact,
        fov: FovOptions::default(),
        compare_fronts: false,
        fresnel: false,
        budget_deg: None,
    }
}

#[test]
fn a_looser_budget_picks_cheaper_rungs_and_every_choice_is_inside_its_budget() {
    let kt = 0.085;
    let cfg = prototype(kt);
    let model = Analytic;
    // The finest rung: the exact front at sampling level 4 on its own support (levels 0–1 are what the
    // chooser compares fronts on), and level 3 beside it for the reference's own uncertainty.
    let exact = system_at(&cfg, &model, kt, FrontModel::Exact).unwrap();
    let (runs, coarse, _) = support(&exact, &cfg.fov).unwrap();
    let r3 = width_at_level(&exact, &cfg.fov, &runs, coarse, 3).unwrap().0.to_degrees();
    let r4 = width_at_level(&exact, &cfg.fov, &runs, coarse, 4).unwrap().0.to_degrees();
    let slack = (r4 - r3).abs();
    let (mut last_rays, mut last_rung) = (u64::MAX, usize::MAX);
    let mut fronts = Vec::new();
    for budget in [0.01, 0.5] {
        let c = trace_within(&cfg, &model, kt, budget).unwrap();
        let got = c.sim.angle.to_degrees();
        eprintln!(
            "budget {budget}°: {} front, {} rays, {got:.4}° (stated ±{:.4}°) vs exact {r4:.4}° (level 3: {r3:.4}°)",
            c.front.name(),
            c.sim.rays_total,
            c.error_deg
        );
        assert!(c.error_deg <= budget, "stated {} over budget {budget}", c.error_deg);
        assert!((got - r4).abs() <= budget + slack, "{got} vs {r4} (budget {budget}, slack {slack})");
        // Cheaper: never more rays, and a front rung no costlier (rungs are listed cheapest first).
        let rung = FRONT_RUNGS.iter().position(|&f| f == c.front).unwrap();
        assert!(c.sim.rays_total <= last_rays && rung <= last_rung, "the looser budget did more work");
        (last_rays, last_rung) = (c.sim.rays_total, rung);
        assert_eq!(c.methods.len(), 2);
        fronts.push(c.methods[0].rung.clone());
    }
    // 0.5°: the fitted sphere's ~0.2° fits half of it as it is; 0.01°: it does not (a corrected or a
    // costlier front is taken, and more sampling levels).
    assert_eq!(fronts[1], "fitted-sphere");
    assert_ne!(fronts[0], "fitted-sphere");
}

/// The surrogate's stated geometric error (measured on a 97² grid) holds on a grid twice as dense and
/// on random points, against the exact front itself; and the correction is what closes the gap: the
/// fitted sphere alone is orders of magnitude further off.
#[test]
fn surrogate_bound_holds_between_its_samples() {
    let cfg = prototype(0.085);
    let model = Analytic;
    let exact = system_at(&cfg, &model, 0.085, FrontModel::Exact).unwrap();
    let sys = system_at(&cfg, &model, 0.085, FrontModel::Surrogate).unwrap();
    let s = sys.surrogate().expect("a surrogate front");
    let point = |x: f64, y: f64| exact.front_point(x, y);
    let dense = s.measure(&point, 7.0, 193).unwrap();
    eprintln!("stated {:?}, dense {dense:?}, sphere alone {:?}", s.bound, s.sphere_bound);
    assert!(dense.max_height_error <= 1.5 * s.bound.max_height_error, "{dense:?} vs {:?}", s.bound);
    assert!(dense.max_normal_error <= 1.5 * s.bound.max_normal_error, "{dense:?} vs {:?}", s.bound);
    let mut rng = lensmold::optics::rng::SplitMix64::new(5, 0);
    for _ in 0..2000 {
        let (x, y) = (7.0 * (rng.next_f64() - 0.5), 7.0 * (rng.next_f64() - 0.5));
        let p = point(x, y);
        let (z, n) = s.height_and_normal(p.x, p.y).unwrap();
        let ne = lensmold::optics::surrogate::exact_normal(&point, x, y, 7.0);
        assert!((z - p.z).abs() <= 1.5 * s.bound.max_height_error, "({x}, {y}): {}", z - p.z);
        assert!(n.cross(ne).length().asin() <= 1.5 * s.bound.max_normal_error, "({x}, {y})");
    }
    // On the analytic front the correction takes the sphere's 0.15 mm / 0.08 rad to ~1e-5 mm / 1e-4 rad.
    assert!(s.bound.max_height_error < 1e-3 * s.sphere_bound.max_height_error, "{:?}", s.bound);
    assert!(s.bound.max_normal_error < 1e-2 * s.sphere_bound.max_normal_error, "{:?}", s.bound);
}

/// The surrogate's own f64 intersection lies on its height field, and the exact front is within the
/// stated height error of it along the same ray (seeded random rays over the cell).
#[test]
fn surrogate_hits_lie_on_the_surrogate_and_near_the_exact_front() {
    let cfg = prototype(-0.085);
    let model = Analytic;
    let exact = system_at(&cfg, &model, -0.085, FrontModel::Exact).unwrap();
    let sys = system_at(&cfg, &model, -0.085, FrontModel::Surrogate).unwrap();
    let s = sys.surrogate().unwrap();
    let mut rng = lensmold::optics::rng::SplitMix64::new(9, 0);
    let mut n = 0;
    for _ in 0..500 {
        let (x, y) = (6.0 * (rng.next_f64() - 0.5), 6.0 * (rng.next_f64() - 0.5));
        let d = lensmold::optics::psf::plane_wave_dir(0.4 * (rng.next_f64() - 0.5), 0.4 * (rng.next_f64() - 0.5));
        let origin = glam::DVec3::new(x, y, sys.z_top() + 0.01);
        let Some((t, _)) = s.hit(origin, d, false) else { continue };
        let q = origin + t * d;
        let (z, _) = s.height_and_normal(q.x, q.y).unwrap();
        assert!((z - q.z).abs() < 1e-10, "{}", z - q.z);
        let pe = exact.trace_unclipped(lensmold::optics::Ray { origin, dir: d }).unwrap().front;
        assert!((pe - q).length() <= 5.0 * s.bound.max_height_error.max(1e-9), "{} at ({x}, {y})", (pe - q).length());
        n += 1;
    }
    assert!(n > 400, "{n}");
}

/// A ray budget that cannot reach the target is an error that says so, never a silent answer.
#[test]
fn a_ray_budget_too_small_for_the_target_is_a_clear_error() {
    let cfg = prototype(0.0);
    let sys = system_at(&cfg, &Analytic, 0.0, FrontModel::Exact).unwrap();
    let err = lensmold::optics::psf::fov_sim(&sys, &FovOptions { max_rays: 30_000_000, rel_tol: 1e-4, ..cfg.fov })
        .unwrap_err();
    assert!(err.to_string().contains("exceeds the budget of 30000000 rays"), "{err}");
}
