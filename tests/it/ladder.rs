//! The rung chooser (`optics::ladder`) and the surrogate front: a looser budget picks cheaper rungs,
//! and every chosen answer is inside its budget against the finest rung (the exact mapped front,
//! traced by Newton ray by ray, at a finer sampling level than any budget asks for) — a reference the
//! chooser never computes itself.

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::Analytic;
use lensmold::optics::ladder::trace_within;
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
    // chooser compares fronts on; a budget of 0.05° asks for ~level 2), and level 3 beside it for the
    // reference's own uncertainty.
    let exact = system_at(&cfg, &model, kt, FrontModel::Exact).unwrap();
    let (runs, coarse, _) = support(&exact, &cfg.fov).unwrap();
    let r3 = width_at_level(&exact, &cfg.fov, &runs, coarse, 3).unwrap().0.to_degrees();
    let r4 = width_at_level(&exact, &cfg.fov, &runs, coarse, 4).unwrap().0.to_degrees();
    let slack = (r4 - r3).abs();
    let mut last_rays = u64::MAX;
    let mut fronts = Vec::new();
    for budget in [0.05, 0.5] {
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
        assert!(c.sim.rays_total < last_rays, "the looser budget traced more rays");
        last_rays = c.sim.rays_total;
        assert_eq!(c.methods.len(), 2);
        fronts.push(c.front);
    }
    // 0.5°: the fitted sphere's ~0.1° fits half of it; 0.05°: it does not, the surrogate (exact to
    // ~1e-4 rad on this analytic front) does.
    assert_eq!(fronts, [FrontModel::Surrogate, FrontModel::FittedSphere]);
}
