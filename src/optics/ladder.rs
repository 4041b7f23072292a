//! Model no more than the question needs: the rung chooser of `lensmold trace` (and, through
//! [`choose_front`], of the check). Given an accuracy budget in degrees of `FOV_sim`, it picks per
//! curvature the cheapest front surface and the loosest ray sampling whose errors add up inside it, and
//! says why ([`MethodChoice`]).
//!
//! Front rungs, cheapest first: the model's fitted sphere (~75 M rays/s on 2 cores), the
//! [`super::surrogate`] front (~30 M rays/s) and the exact mapped front (~2.5 M rays/s, Newton per ray).
//! A cheaper front's error is *measured on the question at hand*: its `FOV_sim` against the exact
//! front's at refinement levels 0 and 1 of the same support, on the same coordinates and the same
//! jittered rays (common random numbers, so the sampling error largely cancels in the difference),
//! stated as `max(|Δ₀|, |Δ₁|) + |Δ₁ − Δ₀|` (the change between levels as its own uncertainty). It is
//! eligible if that is at most half the budget. Between a cheaper front and the exact one sits the same
//! front *corrected*: its `FOV_sim` plus the measured difference `Δ₁` (a control variate: the cheap
//! front carries the fine sampling, the exact front only the coarse difference), stated as `2|Δ₁ − Δ₀|`
//! (first-order convergence leaves about `|Δ₁ − Δ₀|` after level 1; doubled, two levels being all). The exact front is always eligible
//! (error 0 against itself).
//! The sampling then gets what is left: `FOV_sim` refines until its estimated error ([`FovSim`]'s
//! `est_rel_error` times the width) is inside `budget − front error`. The stated error of the result
//! is the sum. The flat lens is its sphere: no front choice to make.

use super::psf::{fov_sim, support, width_at_level, FovOptions, FovSim};
use super::sweep::{system_at, SweepConfig};
use super::{FrontModel, LensSystem, OpticsError};
use crate::mechanics::DeformationModel;

/// The default budget (degrees of `FOV_sim`): what `lensmold trace` answers is whether `FOV_sim`
/// reaches `FOV_des = wκ` and by how much. `FOV_des` is 1.48° at the paper's largest curvature
/// (κT = 0.085) and the traced margin `FOV_sim − FOV_des` is ≥ 0.8° over the default grid, so 0.1°
/// (7 % of `FOV_des` there) resolves the comparison with room to spare; it is below what the mechanics
/// model is known to (fem-cell and the analytic model differ by ~0.6° at κT = 0.085), and with half of
/// it for the front it still refuses the fitted sphere (0.09° off at κT = 0.085) and takes the
/// surrogate (0.04–0.05° stated on the FEM front, 0.000° on the analytic one).
pub const DEFAULT_FOV_BUDGET_DEG: f64 = 0.1;

/// Front rungs in order of cost.
pub const FRONT_RUNGS: [FrontModel; 3] = [FrontModel::FittedSphere, FrontModel::Surrogate, FrontModel::Exact];

/// One choice: the stage (`front` or `sampling`), the rung taken, its stated error and why.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodChoice {
    pub stage: &'static str,
    pub rung: String,
    /// Stated error of this stage (degrees of `FOV_sim`).
    pub error_deg: f64,
    pub why: String,
}

/// The front chosen for one curvature: its system, its stated error and the reasons.
#[derive(Debug, Clone)]
pub struct FrontChoice {
    pub front: FrontModel,
    /// Added to the traced width (rad): the measured `FOV_sim(exact) − FOV_sim(front)` at level 1,
    /// when the rung is the cheaper front *corrected* (0 otherwise).
    pub correction: f64,
    pub sys: LensSystem,
    /// Stated error against the exact front (degrees of `FOV_sim`).
    pub error_deg: f64,
    /// The exact front's `FOV_sim` at level 1 (degrees): the scale the sampling tolerance is set on.
    pub reference_deg: f64,
    pub why: String,
    /// Rays traced to measure the cheaper fronts' errors.
    pub rays: u64,
}

/// The cheapest front at `kappa_t` whose measured error is at most `share_deg` (see the module doc).
pub fn choose_front(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    kappa_t: f64,
    share_deg: f64,
) -> Result<FrontChoice, OpticsError> {
    let deg = f64::to_degrees;
    let exact = system_at(cfg, model, kappa_t, FrontModel::Exact)?;
    if kappa_t == 0.0 {
        return Ok(FrontChoice {
            front: FrontModel::Exact,
            correction: 0.0,
            sys: exact,
            error_deg: 0.0,
            reference_deg: f64::NAN,
            why: "flat lens: its front is the undeformed sphere, traced in the filter".into(),
            rays: 0,
        });
    }
    // Support from the surrogate (its lit region is the exact one's to a fraction of a coarse step;
    // the search widens every run by two steps).
    let surrogate = system_at(cfg, model, kappa_t, FrontModel::Surrogate)?;
    let (runs, coarse, mut rays) = support(&surrogate, &cfg.fov)?;
    let widths = |sys: &LensSystem, rays: &mut u64| -> Result<[f64; 2], OpticsError> {
        let mut w = [0.0; 2];
        for (l, v) in w.iter_mut().enumerate() {
            let (width, r) = width_at_level(sys, &cfg.fov, &runs, coarse, l as u32)?;
            *v = width;
            *rays += r;
        }
        Ok(w)
    };
    let we = widths(&exact, &mut rays)?;
    let mut why = Vec::new();
    let reference_deg = deg(we[1]);
    let choice = |front, correction, sys, error_deg, why: &[String], rays| FrontChoice {
        front,
        correction,
        sys,
        error_deg,
        reference_deg,
        why: why.join("; "),
        rays,
    };
    for front in FRONT_RUNGS {
        if front == FrontModel::Exact {
            why.push("exact: the reference (error 0 against itself)".to_string());
            return Ok(choice(front, 0.0, exact, 0.0, &why, rays));
        }
        let sys =
            if front == FrontModel::Surrogate { surrogate.clone() } else { system_at(cfg, model, kappa_t, front)? };
        let wf = widths(&sys, &mut rays)?;
        let (d0, d1) = (wf[0] - we[0], wf[1] - we[1]);
        let err = deg(d0.abs().max(d1.abs()) + (d1 - d0).abs());
        let name = front.name();
        if err <= share_deg {
            why.push(format!("{name}: {err:.4}° from exact (levels 0-1, same rays) <= {share_deg:.4}°: chosen"));
            return Ok(choice(front, 0.0, sys, err, &why, rays));
        }
        why.push(format!("{name}: {err:.4}° from exact > {share_deg:.4}°"));
        // Twice the change between the two levels: first-order convergence leaves about that change
        // after level 1, doubled because two levels are all that is measured.
        let residual = deg(2.0 * (d1 - d0).abs());
        if residual <= share_deg {
            why.push(format!(
                "{name} corrected by {:+.4}° (exact - it at level 1): {residual:.4}° (twice the change from level 0) <= \
                 {share_deg:.4}°: chosen",
                deg(-d1)
            ));
            return Ok(choice(front, -d1, sys, residual, &why, rays));
        }
        why.push(format!("{name} corrected: {residual:.4}° > {share_deg:.4}°"));
    }
    unreachable!("the exact front ends FRONT_RUNGS")
}

/// The traced answer at one curvature within `budget_deg`: the chosen system, its `FOV_sim`, the
/// stated total error (degrees) and the choices made.
#[derive(Debug, Clone)]
pub struct Chosen {
    pub sys: LensSystem,
    pub sim: FovSim,
    pub front: FrontModel,
    pub error_deg: f64,
    pub methods: Vec<MethodChoice>,
}

/// Choose the front ([`choose_front`], half the budget) and the sampling (the rest), then trace.
pub fn trace_within(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    kappa_t: f64,
    budget_deg: f64,
) -> Result<Chosen, OpticsError> {
    let fc = choose_front(cfg, model, kappa_t, 0.5 * budget_deg)?;
    let left = budget_deg - fc.error_deg;
    // The width is not known before tracing; the flat lens's reference is its own first level.
    let scale = if fc.reference_deg.is_finite() {
        fc.reference_deg
    } else {
        let (runs, coarse, _) = support(&fc.sys, &cfg.fov)?;
        width_at_level(&fc.sys, &cfg.fov, &runs, coarse, 1)?.0.to_degrees()
    };
    let rel_tol = (left / scale).clamp(1e-4, 0.05);
    let opts = FovOptions { rel_tol, ..cfg.fov };
    let mut sim = fov_sim(&fc.sys, &opts)?;
    let sampling_deg = (sim.est_rel_error * sim.width).to_degrees();
    if fc.correction != 0.0 {
        // The control variate applies to the width; at infinity the angle is the width.
        sim.width += fc.correction;
        sim.lo -= 0.5 * fc.correction;
        sim.hi += 0.5 * fc.correction;
        sim.angle = match cfg.fov.scene {
            super::psf::Scene::Infinite => sim.width,
            super::psf::Scene::Finite(z) => super::closed::eq1_fov(sim.width, z, fc.sys.kappa()),
        };
    }
    let rung =
        if fc.correction != 0.0 { format!("{} corrected", fc.front.name()) } else { fc.front.name().to_string() };
    let methods = vec![
        MethodChoice { stage: "front", rung, error_deg: fc.error_deg, why: fc.why.clone() },
        MethodChoice {
            stage: "sampling",
            rung: format!("level {} ({} rays, {} per axis)", sim.level, sim.rays_total, sim.rays_per_axis),
            error_deg: sampling_deg,
            why: format!(
                "rel_tol {rel_tol:.2e} = ({budget_deg}° budget - {:.4}° front) / {scale:.3}°; estimated {sampling_deg:.4}°",
                fc.error_deg
            ),
        },
    ];
    Ok(Chosen { error_deg: fc.error_deg + sampling_deg, sys: fc.sys, sim, front: fc.front, methods })
}
