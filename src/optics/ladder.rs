//! Model no more than the question needs: the front-rung rule ([`pick_front`], one for `lensmold
//! trace`, which measures `FOV_sim`'s width, and the check, which measures a footprint's two edges)
//! and the rung chooser of `lensmold trace` ([`choose_front`], [`trace_within`]). Given an accuracy budget in degrees of `FOV_sim`, it picks per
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

/// What the rung rule measures of one front at refinement levels 0 and 1 (`[level][quantity]`) on the
/// exact front's support, same coordinates and rays: `N` quantities, `FOV_sim`'s width (`lensmold
/// trace`) or a footprint's two edges (the check).
pub type Levels<const N: usize> = [[f64; N]; 2];

/// The front rung the rule picks: the front, what to add to each quantity (the measured level-1
/// difference `exact − front`, when the rung is the front *corrected*; 0 otherwise), its stated error
/// in the budget's unit and every rung tried, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung<const N: usize> {
    pub front: FrontModel,
    pub correction: [f64; N],
    pub error: f64,
    pub why: Vec<String>,
}

/// The rung rule of the module doc, the one `lensmold trace` and the check share: the cheapest of
/// [`FRONT_RUNGS`] whose stated error `max(|Δ₀|, |Δ₁|) + |Δ₁ − Δ₀|` (worst quantity, in the budget's
/// unit by `to_budget`) is at most `share`, else that front corrected by `Δ₁`, stated `2|Δ₁ − Δ₀|`; the
/// exact front last. `exact` is the exact front's levels; `measure(front)` a cheaper front's (`None`:
/// it lights nothing on the exact front's support, so it is no rung). `unit` follows each figure in
/// `why` (`"°"`, `" of FOV_des"`).
pub fn pick_front<const N: usize, E>(
    exact: &Levels<N>,
    mut measure: impl FnMut(FrontModel) -> Result<Option<Levels<N>>, E>,
    to_budget: impl Fn(f64) -> f64,
    share: f64,
    unit: &str,
) -> Result<Rung<N>, E> {
    let mut why = Vec::new();
    for front in FRONT_RUNGS {
        let name = front.name();
        if front == FrontModel::Exact {
            why.push("exact: the reference (error 0 against itself)".to_string());
            return Ok(Rung { front, correction: [0.0; N], error: 0.0, why });
        }
        let Some(f) = measure(front)? else {
            why.push(format!("{name}: no signal on the exact front's support"));
            continue;
        };
        let d = |l: usize, q: usize| f[l][q] - exact[l][q];
        let worst = |e: &dyn Fn(usize) -> f64| (0..N).map(|q| to_budget(e(q))).fold(0.0, f64::max);
        let err = worst(&|q| d(0, q).abs().max(d(1, q).abs()) + (d(1, q) - d(0, q)).abs());
        if err <= share {
            why.push(format!("{name}: {err:.4}{unit} from exact (levels 0-1, same rays) <= {share:.4}{unit}: chosen"));
            return Ok(Rung { front, correction: [0.0; N], error: err, why });
        }
        why.push(format!("{name}: {err:.4}{unit} > {share:.4}{unit}"));
        // Twice the change between the two levels: first-order convergence leaves about that change
        // after level 1, doubled because two levels are all that is measured.
        let residual = worst(&|q| 2.0 * (d(1, q) - d(0, q)).abs());
        if residual <= share {
            why.push(format!(
                "{name} corrected by the level-1 difference: {residual:.4}{unit} (twice the change from level 0) <= \
                 {share:.4}{unit}: chosen"
            ));
            return Ok(Rung { front, correction: std::array::from_fn(|q| -d(1, q)), error: residual, why });
        }
        why.push(format!("{name} corrected: {residual:.4}{unit} > {share:.4}{unit}"));
    }
    unreachable!("the exact front ends FRONT_RUNGS")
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
}

/// The cheapest front at `kappa_t` whose measured error on `FOV_sim`'s width is at most `share_deg`
/// ([`pick_front`] on the width).
pub fn choose_front(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    kappa_t: f64,
    share_deg: f64,
) -> Result<FrontChoice, OpticsError> {
    let exact = system_at(cfg, model, kappa_t, FrontModel::Exact)?;
    if kappa_t == 0.0 {
        return Ok(FrontChoice {
            front: FrontModel::Exact,
            correction: 0.0,
            sys: exact,
            error_deg: 0.0,
            reference_deg: f64::NAN,
            why: "flat lens: its front is the undeformed sphere, traced in the filter".into(),
        });
    }
    // Support from the surrogate (its lit region is the exact one's to a fraction of a coarse step;
    // the search widens every run by two steps).
    let surrogate = system_at(cfg, model, kappa_t, FrontModel::Surrogate)?;
    let (runs, coarse, _) = support(&surrogate, &cfg.fov)?;
    let widths = |sys: &LensSystem| -> Result<Levels<1>, OpticsError> {
        let at = |l: u32| width_at_level(sys, &cfg.fov, &runs, coarse, l).map(|w| [w.0]);
        Ok([at(0)?, at(1)?])
    };
    let we = widths(&exact)?;
    let mut built: Vec<(FrontModel, LensSystem)> = Vec::new();
    let rung = pick_front(
        &we,
        |front| {
            let sys =
                if front == FrontModel::Surrogate { surrogate.clone() } else { system_at(cfg, model, kappa_t, front)? };
            let levels = match widths(&sys) {
                Ok(w) => Some(w),
                Err(OpticsError::NoSignal { .. }) => None,
                Err(e) => return Err(e),
            };
            built.push((front, sys));
            Ok(levels)
        },
        f64::to_degrees,
        share_deg,
        "°",
    )?;
    let sys = match built.into_iter().find(|b| b.0 == rung.front) {
        Some((_, sys)) => sys,
        None => exact,
    };
    let mut why = rung.why;
    if rung.correction[0] != 0.0 {
        why.push(format!(
            "correction {:+.4}° (exact − {} at level 1)",
            rung.correction[0].to_degrees(),
            rung.front.name()
        ));
    }
    Ok(FrontChoice {
        front: rung.front,
        correction: rung.correction[0],
        sys,
        error_deg: rung.error,
        reference_deg: we[1][0].to_degrees(),
        why: why.join("; "),
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Levels of a front `d0` and `d1` off the exact front's `[[1.0], [1.1]]`.
    fn off(d0: f64, d1: f64) -> Levels<1> {
        [[1.0 + d0], [1.1 + d1]]
    }

    fn pick(sphere: Option<Levels<1>>, surrogate: Option<Levels<1>>, share: f64) -> Rung<1> {
        let measured = |front| match front {
            FrontModel::FittedSphere => Ok::<_, ()>(sphere),
            FrontModel::Surrogate => Ok(surrogate),
            FrontModel::Exact => unreachable!("the exact front is not measured against itself"),
        };
        pick_front(&off(0.0, 0.0), measured, |x| x, share, "°").unwrap()
    }

    /// The rule by hand: error max(|Δ₀|, |Δ₁|) + |Δ₁ − Δ₀|, corrected 2|Δ₁ − Δ₀|, cheapest first.
    #[test]
    fn the_rung_rule_takes_the_cheapest_front_within_the_share() {
        // The sphere: 0.04 + 0.02 = 0.06 <= 0.1.
        let r = pick(Some(off(0.02, 0.04)), Some(off(0.0, 0.0)), 0.1);
        assert_eq!((r.front, r.correction, r.why.len()), (FrontModel::FittedSphere, [0.0], 1));
        assert!((r.error - 0.06).abs() < 1e-12, "{r:?}");
        // The sphere 0.2 off at both levels (error 0.2, corrected 0): taken corrected by −Δ₁ = −0.2.
        let r = pick(Some(off(0.2, 0.2)), Some(off(0.0, 0.0)), 0.1);
        assert_eq!(r.front, FrontModel::FittedSphere);
        assert!((r.correction[0] + 0.2).abs() < 1e-12 && r.error.abs() < 1e-12, "{r:?}");
        assert!(r.why[1].contains("corrected by the level-1 difference"), "{:?}", r.why);
        // The sphere converging (0.2, 0.3: error 0.4, corrected 0.2): the surrogate (0.05, 0.06: 0.07).
        let r = pick(Some(off(0.2, 0.3)), Some(off(0.05, 0.06)), 0.1);
        assert_eq!((r.front, r.why.len()), (FrontModel::Surrogate, 3));
        assert!((r.error - 0.07).abs() < 1e-12, "{r:?}");
        // Neither within the share, or lighting nothing: the exact front, error 0.
        let r = pick(Some(off(0.2, 0.3)), None, 0.1);
        assert_eq!((r.front, r.error, r.correction), (FrontModel::Exact, 0.0, [0.0]));
        assert_eq!(r.why[2], "surrogate: no signal on the exact front's support");
        // The share is inclusive: an error exactly at it is taken.
        assert_eq!(pick(Some(off(0.0, 0.0625)), None, 0.125).front, FrontModel::FittedSphere);
    }

    /// The check's form: two quantities (a footprint's edges), the worse one decides, each corrected by
    /// its own level-1 difference.
    #[test]
    fn the_worst_quantity_decides_and_each_is_corrected_by_its_own_difference() {
        let exact: Levels<2> = [[-1.0, 1.0], [-1.1, 1.1]];
        let sphere: Levels<2> = [[-1.0 + 0.3, 1.0 - 0.01], [-1.1 + 0.3, 1.1 - 0.01]];
        let measured = |front| Ok::<_, ()>((front == FrontModel::FittedSphere).then_some(sphere));
        let r = pick_front(&exact, measured, |x| x, 0.1, " of FOV_des").unwrap();
        assert_eq!(r.front, FrontModel::FittedSphere);
        assert!((r.correction[0] + 0.3).abs() < 1e-12 && (r.correction[1] - 0.01).abs() < 1e-12, "{r:?}");
        assert_eq!(r.why[0], "fitted-sphere: 0.3000 of FOV_des > 0.1000 of FOV_des");
    }
}
