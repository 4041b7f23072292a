//! The one place a validated [`Spec`] becomes the plain parameter types geometry, fabrication,
//! mechanics and optics take ([`Design`], fabrication's [`Job`], the deformation model's
//! [`ModelConfig`], the tracer's [`SweepConfig`]).
//! Downstream code never sees a `Spec`.

use super::{OpticsSpec, Spec};
use crate::fabrication::cam::CuttingData;
use crate::fabrication::Job;
use crate::geometry::design::{ArrayDesign, Design, MoldDesign, SheetDesign};
use crate::mechanics::material::MaterialError;
use crate::mechanics::{ModelConfig, ModelKind, NeoHookean};
use crate::optics::psf::{FovOptions, Scene};
use crate::optics::sweep::SweepConfig;
use crate::optics::Aperture;

impl Spec {
    /// The part, mold and aperture sheet as geometry takes them.
    pub fn design(&self) -> Design {
        let (a, m, p) = (self.array(), self.mold(), self.aperture());
        Design {
            array: ArrayDesign { rows: a.rows, cols: a.cols, cell: self.cell() },
            mold: MoldDesign {
                cavity_scale: self.cavity_scale(),
                wall: m.wall,
                floor: m.floor,
                pour_margin: m.pour_margin,
                corner_radius: m.corner_radius,
                trim_rings: m.trim_rings,
            },
            sheet: SheetDesign { thickness: p.sheet_thickness, hole_diameter: p.hole_diameter },
        }
    }

    /// The design with what the shop adds to it, as fabrication takes it.
    pub fn job(&self) -> Job {
        let m = self.machining();
        Job {
            name: self.name().to_string(),
            design: self.design(),
            linear_shrinkage: self.material().linear_shrinkage,
            tolerance: self.mold().tolerance,
            kerf: self.aperture().kerf,
            cutting: CuttingData {
                spindle_speed: m.spindle_speed,
                rough_diameter: m.rough_diameter,
                rough_flutes: m.rough_flutes,
                ball_flutes: m.ball_flutes,
                rough_chip_load: m.rough_chip_load,
                finish_chip_load: m.finish_chip_load,
                rough_stepdown: m.rough_stepdown,
                rough_stepover: m.rough_stepover,
                dimple_diameter: m.dimple_diameter,
                dimple_stepdown: m.dimple_stepdown,
                stock_allowance: m.stock_allowance,
                ramp_angle: m.ramp_angle,
                safe_clearance: m.safe_clearance,
                chord_tolerance: m.chord_tolerance,
                acceleration: m.acceleration,
                rapid_feed: m.rapid_feed,
            },
        }
    }
}

impl Spec {
    /// The deformation model `[mechanics]` asks for, with its `[material]`: μ from Shore A (Gent), `ν`.
    /// `Err` only for `material.shore_a = 100`, which the spec accepts (a build needs no modulus) but
    /// where Gent's relation is infinite.
    pub fn model(&self) -> Result<(ModelKind, ModelConfig), MaterialError> {
        let (m, c) = (self.material(), self.mechanics());
        let config = ModelConfig {
            material: NeoHookean::from_shore_a(m.shore_a, m.poisson_ratio)?,
            accuracy: c.accuracy,
            strip_lenses: c.strip_lenses as usize,
        };
        Ok((c.model, config))
    }

    /// The κT sweep of `optics` — this spec's `[optics]`, or it with `lensmold trace`'s flags applied —
    /// on this spec's lens, material and aperture sheet (no second front traced).
    pub fn sweep_config(&self, optics: &OpticsSpec) -> SweepConfig {
        let a = self.aperture();
        SweepConfig {
            cell: self.cell(),
            eta: self.material().refractive_index,
            aperture: Aperture::new(a.sheet_thickness, a.hole_diameter, a.fill_index)
                .expect("[aperture] was validated in from_toml"),
            kappa_t: optics.kappa_t.clone(),
            front: optics.front,
            fov: FovOptions {
                energy: optics.fov_energy,
                rel_tol: optics.rel_tol,
                scene: optics.scene_distance.map_or(Scene::Infinite, Scene::Finite),
                seed: optics.seed,
                max_rays: optics.max_rays,
                ..FovOptions::default()
            },
            compare_fronts: false,
            fresnel: optics.fresnel,
            budget_deg: optics.fov_budget,
        }
    }
}
