//! The `lensmold render` report (`render.json`) and its table.
//!
//! JSON fields (the unit `u` of scene coordinates along the bend is `deg` for a scene at infinity, `mm`
//! of arc on the concentric scene surface at a finite distance; frequencies are cycles per `u`):
//! - `spec_name`, `model` (deformation model), `front` (`exact` or `fitted-sphere`), `rel_tol` (target
//!   relative accuracy of each traced PSF's `FOV_sim`), `scene_distance_mm` (`null` = infinity), `unit`.
//! - `scene`: `kind` (`two-sinusoids` or `image`), `file` (the user PNG, or null), `width`, `height`,
//!   `channels` (1 grey, 3 RGB), `field` (`[left, right]` along the bend, in `u`: what the sheet covers
//!   at the widest κT, where `scene.png` and every reconstruction are drawn), `png` (`scene.png`).
//! - `frequencies`: `[low, high]` of the built-in scene (cycles per `u`), or null for an image.
//! - `size`: `[width, height]` of every reconstruction; `lenses`: `[cols, rows]` of the array.
//! - `curvatures[]`, one per κT: `kappa_t`, `step` (principal-ray spacing along the bend, in `u`),
//!   `nyquist` (`1/(2 step)`, null when every lens looks the same way), `fov` (the sheet's field along
//!   the bend, in `u`), and `adaptive`, `rigid`, each with `aliasing` (share of the captured signal
//!   energy at frequencies the scene does not have, in [0, 1]), `contrast[]` (per scene frequency:
//!   `frequency`, `kept` (modulation the lens keeps, |PSF transform|), `appears_at` (where it lands on
//!   the samples: itself below Nyquist, its alias above; null at zero step)), `png` (reconstruction),
//!   `lenses_png` (one pixel per lens) and `rays` (rays traced for its PSFs; the rigid array's are the
//!   flat lens's, traced once).
//!   `regions[]`: the runs of columns at one local curvature along the bend profile (a uniform bend is
//!   one run; a sharp bend flat, bent, flat): `kind` (`flat` or `bent`), `columns` `[first, last]`,
//!   `kappa_t` (its local κT), `step` and `nyquist` (its local sampling interval and Nyquist frequency,
//!   as above), and `adaptive`, `rigid`, each with `aliasing` (the figure over that run's lenses) and
//!   `contrast[]` (as above, for that run's lens). A curvature row's own `kappa_t` is the profile's
//!   peak, its `step` the widest local step and its `nyquist` the lowest local Nyquist frequency.
//! - `bend`: the profile, `profile` (`uniform` or `sharp`) and `width` (the share of the sheet's length
//!   that is bent; 1 for uniform).
//! - `render_png`: the Fig-11 sheet.

use serde::Serialize;

use crate::optics::FrontModel;

#[derive(Debug, Clone, Serialize)]
pub struct SceneRow {
    pub kind: String,
    pub file: Option<String>,
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub field: [f64; 2],
    pub png: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct ContrastRow {
    pub frequency: f64,
    pub kept: f64,
    pub appears_at: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ArrayRow {
    pub aliasing: f64,
    pub contrast: Vec<ContrastRow>,
    pub png: String,
    pub lenses_png: String,
    pub rays: u64,
}

#[derive(Debug, Clone, Serialize)]
pub struct RegionArray {
    pub aliasing: f64,
    pub contrast: Vec<ContrastRow>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RegionRow {
    pub kind: String,
    pub columns: [usize; 2],
    pub kappa_t: f64,
    pub step: f64,
    pub nyquist: Option<f64>,
    pub adaptive: RegionArray,
    pub rigid: RegionArray,
}

#[derive(Debug, Clone, Serialize)]
pub struct BendRow {
    pub profile: String,
    pub width: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct CurvatureRow {
    pub kappa_t: f64,
    pub step: f64,
    pub nyquist: Option<f64>,
    pub fov: f64,
    pub adaptive: ArrayRow,
    pub rigid: ArrayRow,
    pub regions: Vec<RegionRow>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RenderReport {
    pub spec_name: String,
    pub model: String,
    #[serde(serialize_with = "super::front_name")]
    pub front: FrontModel,
    pub rel_tol: f64,
    pub scene_distance_mm: Option<f64>,
    pub unit: String,
    pub scene: SceneRow,
    pub frequencies: Option<[f64; 2]>,
    pub size: [usize; 2],
    pub lenses: [usize; 2],
    pub bend: BendRow,
    pub curvatures: Vec<CurvatureRow>,
    pub render_png: String,
}

impl RenderReport {
    /// Rigid over adaptive aliasing (the paper's point in one number); `None` when the adaptive is 0.
    pub fn ratio(c: &CurvatureRow) -> Option<f64> {
        (c.adaptive.aliasing > 0.0).then(|| c.rigid.aliasing / c.adaptive.aliasing)
    }

    /// The table `lensmold render` prints: per κT, the sampling and each array's aliasing and contrast.
    pub fn table(&self) -> String {
        let u = &self.unit;
        let mut s = format!(
            "lensmold render: {} (model {}, {} front, PSF target {:.0e}, scene {})\n",
            self.spec_name,
            self.model,
            self.front.name(),
            self.rel_tol,
            match self.scene_distance_mm {
                None => "at infinity".to_string(),
                Some(z) => format!("{z} mm away"),
            }
        );
        if self.bend.profile != "uniform" {
            s.push_str(&format!(
                "bend: {} (the middle {:.3} of the sheet bent at each row's κT, flat outside)\n",
                self.bend.profile, self.bend.width
            ));
        }
        match self.frequencies {
            Some([lo, hi]) => s.push_str(&format!("scene: two sinusoids, {lo:.4} and {hi:.4} cycles/{u}\n")),
            None => s.push_str(&format!(
                "scene: {} ({}x{}) over {:.4}..{:.4} {u}\n",
                self.scene.file.as_deref().unwrap_or("image"),
                self.scene.width,
                self.scene.height,
                self.scene.field[0],
                self.scene.field[1]
            )),
        }
        s.push_str(&format!(
            "    κT   step/{u:<3} Nyquist   aliasing adaptive  rigid   ratio   contrast kept adaptive | rigid\n"
        ));
        for c in &self.curvatures {
            let kept = |a: &ArrayRow| match a.contrast.as_slice() {
                [] => "-".to_string(),
                c => c.iter().map(|k| format!("{:.3}", k.kept)).collect::<Vec<_>>().join(" "),
            };
            s.push_str(&format!(
                "{:>6.4}  {:>8.4}  {:>7}  {:>17.4}  {:>6.4}  {:>6}  {} | {}\n",
                c.kappa_t,
                c.step,
                c.nyquist.map_or("-".to_string(), |n| format!("{n:.4}")),
                c.adaptive.aliasing,
                c.rigid.aliasing,
                Self::ratio(c).map_or("-".to_string(), |r| format!("{r:.1}")),
                kept(&c.adaptive),
                kept(&c.rigid),
            ));
            if c.regions.len() > 1 {
                for r in &c.regions {
                    s.push_str(&format!(
                        "        {:<5} lenses {:>2}-{:<2} κT {:.4}, Nyquist {:>7}: aliasing {:.4} adaptive, {:.4} rigid\n",
                        r.kind,
                        r.columns[0],
                        r.columns[1],
                        r.kappa_t,
                        r.nyquist.map_or("-".to_string(), |n| format!("{n:.4}")),
                        r.adaptive.aliasing,
                        r.rigid.aliasing
                    ));
                }
            }
        }
        s
    }
}
