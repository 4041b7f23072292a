//! `lensmold bench` as a library: every rung of the method ladder run on the user's spec, each with its
//! accuracy knob, its error against an exact or converged reference *on the same question* and its
//! cost on this machine ([`crate::report::bench`] renders the chart, the JSON and the table). No IO.
//!
//! Families and their references:
//! - tessellation: ours ([`lens_array_mesh`]) at several `mesh.max_deviation`, and truck-meshalgo
//!   beside it on the same array (read back from our STEP, as `benches/build.rs` does), on the spec's
//!   cell in an array of at most 3x3 (truck is ~20x slower; every cell is tessellated alike). The error
//!   is the true largest distance from the exact sphere, measured here from the spec's numbers alone
//!   ([`true_deviation`]), never the mesher's claim.
//! - deformation at the spec's largest κT: appendix B's closed form, the FEM unit cell along its mesh
//!   ladder and the FEM strip, against the finest FEM cell ([`REFERENCE_ELEMENTS`]; not
//!   Richardson-extrapolated: the ladder's errors fall by ≥ 4x per step and its last step is stated in a
//!   note, so the reference's own error is below that); the error is the larger relative error of `R'`
//!   and `T'`, and each rung's `FOV_sim` (surrogate front, one level, common support and rays) against
//!   the reference mesh's.
//! - front: the exact mapped front (Newton per ray: the reference), the fitted sphere, the surrogate
//!   and the exported STL's facets (on the exact front), each `FOV_sim` at one level on the exact
//!   front's support with the same rays (common random numbers); the time is the system's
//!   construction (the surrogate's fit, the STL's tessellation) plus the trace.
//! - sampling: the surrogate front's `FOV_sim` at levels 0.. and adaptive to several `rel_tol`,
//!   against its level two finer than the finest rung; the two-stop model (paraxial and isoplanatic)
//!   as the cheapest rung, against the same converged value.
//! - closed forms: the paraxial focus of the flat lens against a traced near-axis ray, and `FOV_max`
//!   against the converged `FOV_sim` of the sampling family.
//!
//! Timing: `std::time::Instant` around each rung, repeated until the repeats add up to
//! `min_total_s` or `max_repeats` were made; a rung faster than `min_batch_s` runs in batches that long
//! and its time is per call. The median, least and most are reported.

use std::time::Instant;

use glam::DVec3;

use crate::geometry::cell::LensCell;
use crate::geometry::design::ArrayDesign;
use crate::geometry::tessellate::{lens_array_mesh, TessError};
use crate::mechanics::analytic::Analytic;
use crate::mechanics::fem::{FemCell, FemOptions, FemStrip};
use crate::mechanics::{DeformationModel, DeformedCell, MechanicsError};
use crate::optics::closed::{eq1_fov, fov_max, paraxial_focus_from_apex};
use crate::optics::focus::axis_crossing;
use crate::optics::psf::{fov_sim, support, width_at_level, FovOptions, Scene};
use crate::optics::stops::{Rays, StopModel, FOV_SAMPLES};
use crate::optics::sweep::{system_at, system_of, SweepConfig};
use crate::optics::{FrontModel, LensSystem, OpticsError};
use crate::report::bench::{BenchPoint, BenchReport, BoundRow, Timing};
use crate::run::{OutputFile, Progress};
use crate::spec::Spec;

/// Elements across and through the reference FEM unit cell (`FemOptions::for_accuracy`'s finest rung).
pub const REFERENCE_ELEMENTS: usize = 32;

/// A bench run: the report, its table and its files (`speed-accuracy.json`, `.svg`).
#[derive(Debug)]
pub struct Bench {
    pub report: BenchReport,
    pub text: String,
    pub files: Vec<OutputFile>,
}

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("material.shore_a = 100 has no finite modulus (Gent's relation); the bench needs the deformation")]
    Material,
    #[error("deformation failed")]
    Mechanics(#[source] MechanicsError),
    #[error("tracing failed")]
    Optics(#[source] OpticsError),
    #[error("tessellating the lens array")]
    Tessellate(#[source] TessError),
    #[error("writing our STEP for truck-stepio")]
    Step(#[source] std::io::Error),
    #[error("our STEP is not UTF-8")]
    StepText(#[source] std::string::FromUtf8Error),
    /// truck-stepio's own error is a `Box<dyn Error>` that is not `Send`, so it cannot ride as a
    /// source of an error the CLI hands to anyhow: its message is kept instead.
    #[error("truck-stepio could not read our STEP: {0}")]
    StepRead(String),
    #[error("the exported STL of the front family")]
    Stl(#[source] super::check::StlError),
}

impl From<MechanicsError> for BenchError {
    fn from(e: MechanicsError) -> Self {
        BenchError::Mechanics(e)
    }
}

impl From<OpticsError> for BenchError {
    fn from(e: OpticsError) -> Self {
        BenchError::Optics(e)
    }
}

/// The knobs of one run: `--quick` or the full ladder.
#[derive(Debug, Clone)]
struct Ladder {
    timing: Timing,
    mesh_deviations: Vec<f64>,
    truck_tolerances: Vec<f64>,
    fem_elements: Vec<usize>,
    /// Level the front and deformation families trace at.
    level: u32,
    /// Sampling family: levels `0..=max_level`, the reference two levels finer.
    max_level: u32,
    rel_tols: Vec<f64>,
}

impl Ladder {
    fn new(quick: bool) -> Self {
        if quick {
            Ladder {
                timing: Timing { min_total_s: 0.05, max_repeats: 3, min_batch_s: 2e-3 },
                mesh_deviations: vec![0.02, 0.005, 0.001],
                truck_tolerances: vec![0.02, 0.005],
                fem_elements: vec![6, 8, 12],
                level: 0,
                max_level: 2,
                rel_tols: vec![1e-2],
            }
        } else {
            Ladder {
                timing: Timing { min_total_s: 1.0, max_repeats: 7, min_batch_s: 1e-2 },
                mesh_deviations: vec![0.05, 0.02, 0.01, 0.005, 0.002, 0.001],
                truck_tolerances: vec![0.02, 0.01, 0.005, 0.0025],
                fem_elements: vec![4, 6, 8, 12, 16, 24],
                level: 2,
                max_level: 4,
                rel_tols: vec![1e-2, 3e-3, 1e-3],
            }
        }
    }
}

/// Wall times of one rung (s).
#[derive(Debug, Clone, Copy)]
struct Times {
    median: f64,
    min: f64,
    max: f64,
    repeats: u32,
}

/// Run `f` as [`Timing`] says (see the module doc) and return its first result with the times.
fn time<T>(timing: &Timing, mut f: impl FnMut() -> T) -> (T, Times) {
    let t0 = Instant::now();
    let out = f();
    let first = t0.elapsed().as_secs_f64();
    // Calls per repeat: enough for a repeat to last `min_batch_s` (at most 2^20).
    let batch = if first >= timing.min_batch_s {
        1
    } else {
        (timing.min_batch_s / first.max(1e-9)).ceil().min((1 << 20) as f64) as u32
    };
    let mut samples = Vec::new();
    let mut total = 0.0;
    if batch == 1 {
        samples.push(first);
        total = first;
    }
    while samples.is_empty() || (total < timing.min_total_s && (samples.len() as u32) < timing.max_repeats) {
        let t = Instant::now();
        for _ in 0..batch {
            std::hint::black_box(f());
        }
        let e = t.elapsed().as_secs_f64();
        total += e;
        samples.push(e / batch as f64);
    }
    samples.sort_by(f64::total_cmp);
    let n = samples.len();
    let median = if n % 2 == 1 { samples[n / 2] } else { 0.5 * (samples[n / 2 - 1] + samples[n / 2]) };
    (out, Times { median, min: samples[0], max: samples[n - 1], repeats: n as u32 })
}

/// One rung as a report point.
fn point(
    family: &'static str,
    method: &str,
    knob: String,
    error: (f64, &'static str),
    reference: &str,
    t: Times,
) -> BenchPoint {
    BenchPoint {
        family,
        method: method.to_string(),
        knob,
        error: error.0,
        error_unit: error.1,
        reference: reference.to_string(),
        time_s: t.median,
        time_min_s: t.min,
        time_max_s: t.max,
        repeats: t.repeats,
        cost: None,
        fov_error_deg: None,
    }
}

/// Run the ladder on `spec` (`quick`: fewer knobs, levels and repeats). Progress: one stage per family,
/// one step per rung.
pub fn bench(spec: &Spec, quick: bool, progress: &mut dyn Progress) -> Result<Bench, BenchError> {
    let t0 = Instant::now();
    let ladder = Ladder::new(quick);
    let (kind, config) = spec.model().map_err(|_| BenchError::Material)?;
    let cfg = spec.sweep_config(spec.optics());
    let mut notes = Vec::new();
    // The curvature of the question: the spec's largest; a spec with no bent value gets the paper's 0.085.
    let kt = cfg.kappa_t.iter().copied().filter(|&k| k != 0.0).fold(f64::NAN, f64::max);
    let kt = if kt.is_finite() {
        kt
    } else {
        notes.push("optics.kappa_t has no bent value: the bent families are measured at κT 0.085".into());
        0.085
    };
    let mut points = Vec::new();
    notes.push(
        "truck-meshalgo's time is its triangulation of the shell read back from our STEP (reading not included)".into(),
    );

    let design = spec.design();
    let array = ArrayDesign { rows: design.array.rows.min(3), cols: design.array.cols.min(3), cell: design.array.cell };
    points.extend(tessellation(&array, &ladder, progress)?);

    let model = crate::mechanics::build_model(kind, &config)?;
    let (deformation_points, note) = deformation(&cfg, &config, kt, &ladder, progress)?;
    points.extend(deformation_points);
    notes.push(note);

    let (front_points, bound) =
        fronts(&cfg, model.as_ref(), kind.name(), spec.mesh().max_deviation, kt, &ladder, progress)?;
    points.extend(front_points);

    let (sampling_points, converged_deg, support_note) = sampling(&cfg, model.as_ref(), kt, &ladder, progress)?;
    points.extend(sampling_points);
    notes.push(support_note);

    points.extend(closed_forms(&cfg, model.as_ref(), kt, converged_deg, &ladder, progress)?);

    let mut report = BenchReport {
        name: spec.name().to_string(),
        quick,
        kappa_t: kt,
        level: ladder.level,
        timing: ladder.timing,
        wall_s: t0.elapsed().as_secs_f64(),
        surrogate_bound: Some(bound),
        notes,
        points,
        cheapest: Vec::new(),
    };
    report.rank();
    let mut json = serde_json::to_vec_pretty(&report).expect("plain fields serialize");
    json.push(b'\n');
    let mut files = vec![OutputFile::new("speed-accuracy.json", json)];
    let [svg, data] = report.chart_files("speed-accuracy.svg", "speed-accuracy-plot.json");
    files.push(svg);
    files.push(data);
    Ok(Bench { text: report.table(), report, files })
}

/// The tessellation family on `array`.
fn tessellation(
    array: &ArrayDesign,
    ladder: &Ladder,
    progress: &mut dyn Progress,
) -> Result<Vec<BenchPoint>, BenchError> {
    const REFERENCE: &str = "exact spheres of the spec's cells (vertices, facet samples, nearest points)";
    let steps = ladder.mesh_deviations.len() + ladder.truck_tolerances.len();
    progress.stage("tessellation", Some(steps as u64));
    let mut out = Vec::new();
    let label = format!("{}x{} array", array.cols, array.rows);
    for &dev in &ladder.mesh_deviations {
        let (tess, t) = time(&ladder.timing, || lens_array_mesh(array, dev));
        let tess = tess.map_err(BenchError::Tessellate)?;
        // Measured on the coordinates an STL stores (f32).
        let tris: Vec<[DVec3; 3]> = tess
            .mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| tess.mesh.positions[i as usize].as_vec3().as_dvec3()))
            .collect();
        let err = true_deviation(&tris, array);
        let mut p = point(
            "tessellation",
            "lensmold structured grid",
            format!("max_deviation {dev} mm ({label})"),
            (err, "mm"),
            REFERENCE,
            t,
        );
        p.cost = Some(tris.len() as u64);
        progress.step(&format!("lensmold {dev} mm: {err:.2e} mm, {} triangles", tris.len()));
        out.push(p);
    }
    // Our STEP of `array` read back by truck-stepio, as truck's compressed shell.
    let mut buf = Vec::new();
    let meta = crate::export::step::StepMeta { name: "bench", description: "bench", timestamp: "1970-01-01T00:00:00" };
    let solid = crate::geometry::array::lens_array_solid(array);
    crate::export::step::write_step(&solid, &meta, &mut buf).map_err(BenchError::Step)?;
    let text = String::from_utf8(buf).map_err(BenchError::StepText)?;
    let table = truck_stepio::r#in::Table::from_step(&text)
        .ok_or_else(|| BenchError::StepRead("no table of entities".into()))?;
    let step_shell = table.shell.values().next().ok_or_else(|| BenchError::StepRead("no shell".into()))?;
    let shell = table.to_compressed_shell(step_shell).map_err(|e| BenchError::StepRead(e.to_string()))?;
    for &tol in &ladder.truck_tolerances {
        use truck_meshalgo::prelude::*;
        let (poly, t) = time(&ladder.timing, || shell.triangulation(tol).to_polygon());
        let pos = poly.positions();
        let tris: Vec<[DVec3; 3]> = poly
            .faces()
            .triangle_iter()
            .map(|tri| [tri[0].pos, tri[1].pos, tri[2].pos].map(|i| DVec3::new(pos[i].x, pos[i].y, pos[i].z)))
            .collect();
        let err = true_deviation(&tris, array);
        let mut p = point("tessellation", "truck-meshalgo", format!("tol {tol} ({label})"), (err, "mm"), REFERENCE, t);
        p.cost = Some(tris.len() as u64);
        progress.step(&format!("truck {tol}: {err:.2e} mm, {} triangles", tris.len()));
        out.push(p);
    }
    Ok(out)
}

/// Barycentric subdivisions per triangle edge of the dense sampling in [`true_deviation`].
const FACET_SAMPLES: usize = 8;

/// The largest distance of any triangle of the lens caps from its cell's exact sphere (mm), from the
/// spec's numbers alone: spheres of radius `R` centred at `((i+½)w, (j+½)w, T − R)`; triangles with all
/// corners on the base or a side wall (planes, exact) are skipped. `|‖p − o‖ − R|` over a flat triangle
/// is largest at a corner or at the triangle's point nearest `o` (`‖p − o‖` is convex), both taken, plus
/// a barycentric grid.
pub fn true_deviation(triangles: &[[DVec3; 3]], array: &ArrayDesign) -> f64 {
    let c: &LensCell = &array.cell;
    let (w, r) = (c.pitch(), c.radius());
    let (lx, ly) = (array.cols as f64 * w, array.rows as f64 * w);
    const ON: f64 = 2e-5;
    let planar = |t: &[DVec3; 3], f: &dyn Fn(DVec3) -> bool| t.iter().all(|&p| f(p));
    let mut worst = 0.0f64;
    for t in triangles {
        if planar(t, &|p| p.z.abs() < ON)
            || planar(t, &|p| p.x.abs() < ON)
            || planar(t, &|p| (p.x - lx).abs() < ON)
            || planar(t, &|p| p.y.abs() < ON)
            || planar(t, &|p| (p.y - ly).abs() < ON)
        {
            continue;
        }
        let m = (t[0] + t[1] + t[2]) / 3.0;
        let i = ((m.x / w).floor()).clamp(0.0, array.cols as f64 - 1.0);
        let j = ((m.y / w).floor()).clamp(0.0, array.rows as f64 - 1.0);
        let o = DVec3::new((i + 0.5) * w, (j + 0.5) * w, c.thickness() - r);
        let d = |p: DVec3| ((p - o).length() - r).abs();
        let mut e = d(nearest_on_triangle(o, t));
        let n = FACET_SAMPLES;
        for a in 0..=n {
            for b in 0..=n - a {
                let (u, v) = (a as f64 / n as f64, b as f64 / n as f64);
                e = e.max(d(t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v));
            }
        }
        worst = worst.max(e);
    }
    worst
}

/// The point of triangle `t` nearest `p`: the projection on its plane if inside, else the nearest
/// point of its edges. Written here (not the tessellator's) so the deviation check shares no code with
/// the mesher it checks.
fn nearest_on_triangle(p: DVec3, t: &[DVec3; 3]) -> DVec3 {
    let (a, b, c) = (t[0], t[1], t[2]);
    let n = (b - a).cross(c - a);
    let nn = n.length_squared();
    if nn > 0.0 {
        let q = p - n * ((p - a).dot(n) / nn);
        let inside = [(a, b), (b, c), (c, a)].iter().all(|&(u, v)| (v - u).cross(q - u).dot(n) >= 0.0);
        if inside {
            return q;
        }
    }
    let on_segment = |u: DVec3, v: DVec3| {
        let e = v - u;
        let s = if e.length_squared() > 0.0 { ((p - u).dot(e) / e.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
        u + e * s
    };
    [on_segment(a, b), on_segment(b, c), on_segment(c, a)]
        .into_iter()
        .min_by(|x, y| (*x - p).length_squared().total_cmp(&(*y - p).length_squared()))
        .expect("three edges")
}

/// The `FOV_sim` angle (rad, from `o`) of `sys` at `level` on the support `sup`.
fn width(
    sys: &LensSystem,
    fov: &FovOptions,
    sup: &(Vec<(f64, f64)>, f64, u64),
    level: u32,
) -> Result<f64, OpticsError> {
    Ok(angle(fov, sys.kappa(), width_at_level(sys, fov, &sup.0, sup.1, level)?.0))
}

/// A PSF width as the angle from `o`: itself at infinity, eq 1 at a finite scene distance.
fn angle(fov: &FovOptions, kappa: f64, width: f64) -> f64 {
    match fov.scene {
        Scene::Infinite => width,
        Scene::Finite(z) => eq1_fov(width, z, kappa),
    }
}

/// The deformation family at `kt`; also the note on the reference's own convergence.
fn deformation(
    cfg: &SweepConfig,
    config: &crate::mechanics::ModelConfig,
    kt: f64,
    ladder: &Ladder,
    progress: &mut dyn Progress,
) -> Result<(Vec<BenchPoint>, String), BenchError> {
    let kappa = kt / cfg.cell.thickness();
    let mesh = |n: usize| FemOptions { elements_x: n, elements_z: n, ..FemOptions::for_accuracy(1e-5) };
    let strip_options = FemOptions::for_accuracy(config.accuracy);
    let mut rungs: Vec<(String, String, Box<dyn DeformationModel>)> =
        vec![("analytic (appendix B, Rivlin)".into(), "closed form".into(), Box::new(Analytic))];
    for &n in &ladder.fem_elements {
        rungs.push(("fem-cell".into(), format!("{n}x{n} Q9/P1"), Box::new(FemCell::new(config.material, mesh(n)))));
    }
    rungs.push((
        format!("fem-strip ({} lenses, centre)", config.strip_lenses),
        format!("{}x{} Q9/P1 per lens", strip_options.elements_x, strip_options.elements_z),
        Box::new(FemStrip::new(config.material, strip_options, config.strip_lenses.max(1))),
    ));
    progress.stage("deformation", Some(rungs.len() as u64 + 1));
    let n_ref = REFERENCE_ELEMENTS;
    let reference = FemCell::new(config.material, mesh(n_ref));
    let d_ref = reference.deform(&cfg.cell, kappa)?;
    progress.step(&format!("reference {n_ref}x{n_ref}: R' {:.5} mm, T' {:.5} mm", d_ref.r_prime, d_ref.t_prime));
    // FOV_sim of each rung: the surrogate front fitted to its deformation, one level, the reference's support.
    let sys_ref = system_of(cfg, &d_ref, FrontModel::Surrogate)?;
    let sup = support(&sys_ref, &cfg.fov)?;
    let w_ref = width(&sys_ref, &cfg.fov, &sup, ladder.level)?;
    let rel = |d: &DeformedCell| {
        ((d.r_prime - d_ref.r_prime) / d_ref.r_prime).abs().max(((d.t_prime - d_ref.t_prime) / d_ref.t_prime).abs())
    };
    let reference_text = format!("fem-cell {n_ref}x{n_ref} Q9/P1 at κT {kt} (R' and T', the larger relative error)");
    let mut out = Vec::new();
    let mut deformed = Vec::new();
    for (method, knob, model) in &rungs {
        let (d, t) = time(&ladder.timing, || model.deform(&cfg.cell, kappa));
        let d = d?;
        let sys = system_of(cfg, &d, FrontModel::Surrogate)?;
        let fov_err = (width(&sys, &cfg.fov, &sup, ladder.level)? - w_ref).abs().to_degrees();
        let mut p = point("deformation", method, knob.clone(), (rel(&d), "relative"), &reference_text, t);
        p.fov_error_deg = Some(fov_err);
        progress.step(&format!("{method} {knob}: {:.2e} relative, FOV_sim {fov_err:.4}°", p.error));
        out.push(p);
        deformed.push(d);
    }
    // The finest fem-cell rung: the ladder's last, after the analytic rung.
    let finest_cell = ladder.fem_elements.len();
    let note = match (finest_cell > 0).then(|| &deformed[finest_cell]) {
        Some(d) => format!(
            "deformation reference fem-cell {n_ref}x{n_ref}: the finest ladder rung differs from it by {:.2e} relative (R', T'); \
             FOV_sim errors of the rungs: surrogate front, level {}, the reference's support and rays",
            rel(d),
            ladder.level
        ),
        None => format!("deformation reference fem-cell {n_ref}x{n_ref}"),
    };
    Ok((out, note))
}

/// The front family at `kt` with the spec's deformation model; also the surrogate's measured bound.
fn fronts(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    model_name: &str,
    max_deviation: f64,
    kt: f64,
    ladder: &Ladder,
    progress: &mut dyn Progress,
) -> Result<(Vec<BenchPoint>, BoundRow), BenchError> {
    progress.stage("front surface", Some(4));
    let level = ladder.level;
    let exact = system_at(cfg, model, kt, FrontModel::Exact)?;
    // The support from the surrogate, as the rung chooser takes it (its lit region is the exact one's to
    // a fraction of a coarse step, and the search widens every run by two steps): the exact front's
    // search would cost ~20 M Newton rays.
    let sup = support(&exact.surrogate_of()?, &cfg.fov)?;
    let (w_exact, t_exact) = time(&ladder.timing, || width(&exact, &cfg.fov, &sup, level));
    let w_exact = w_exact?;
    let reference = format!("exact front's FOV_sim, level {level}, same support and rays ({model_name} at κT {kt})");
    let knob = |extra: &str| format!("level {level}{extra}");
    let mut out = vec![point("front", "exact mapped front (Newton)", knob(""), (0.0, "deg"), &reference, t_exact)];
    progress.step(&format!("exact: FOV_sim {:.4}°", w_exact.to_degrees()));
    let other = |name: &str,
                 extra: &str,
                 build: &dyn Fn() -> Result<LensSystem, OpticsError>,
                 out: &mut Vec<BenchPoint>,
                 progress: &mut dyn Progress|
     -> Result<LensSystem, BenchError> {
        let (w, t) = time(&ladder.timing, || -> Result<(f64, LensSystem), OpticsError> {
            let sys = build()?;
            Ok((width(&sys, &cfg.fov, &sup, level)?, sys))
        });
        let (w, sys) = w?;
        let err = (w - w_exact).abs().to_degrees();
        out.push(point("front", name, knob(extra), (err, "deg"), &reference, t));
        progress.step(&format!("{name}: {err:.4}° from exact"));
        Ok(sys)
    };
    other("fitted sphere", "", &|| system_at(cfg, model, kt, FrontModel::FittedSphere), &mut out, progress)?;
    let surrogate = other("surrogate", ", degree 10", &|| exact.surrogate_of(), &mut out, progress)?;
    let stl_extra = format!(", STL at max_deviation {max_deviation} mm");
    let tris = super::check::stl_triangles(cfg.cell, max_deviation).map_err(BenchError::Stl)?;
    other(
        "exported STL facets",
        &stl_extra,
        &|| {
            use crate::tolerance::mesh_trace::{field, FacetField};
            let w = cfg.cell.pitch();
            exact.clone().with_front_field(field(FacetField::new(&tris, cfg.cell, 1.5 * w, 1.5 * w)))
        },
        &mut out,
        progress,
    )?;
    let s = surrogate.surrogate().expect("the surrogate system carries its fit");
    let bound = BoundRow {
        max_height_error_mm: s.bound.max_height_error,
        max_normal_error_rad: s.bound.max_normal_error,
        sphere_max_height_error_mm: s.sphere_bound.max_height_error,
        sphere_max_normal_error_rad: s.sphere_bound.max_normal_error,
    };
    Ok((out, bound))
}

/// The sampling family at `kt` on the surrogate front; also its converged `FOV_sim` (deg) and a note
/// on the support search.
fn sampling(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    kt: f64,
    ladder: &Ladder,
    progress: &mut dyn Progress,
) -> Result<(Vec<BenchPoint>, f64, String), BenchError> {
    let rungs = ladder.max_level as usize + 1 + ladder.rel_tols.len() + 2;
    progress.stage("PSF sampling", Some(rungs as u64 + 1));
    let sys = system_at(cfg, model, kt, FrontModel::Surrogate)?;
    let (sup, t_support) = time(&ladder.timing, || support(&sys, &cfg.fov));
    let sup = sup?;
    let ref_level = ladder.max_level + 2;
    let (w_ref, rays_ref) = width_at_level(&sys, &cfg.fov, &sup.0, sup.1, ref_level)?;
    let w_ref = angle(&cfg.fov, sys.kappa(), w_ref);
    let converged = w_ref.to_degrees();
    progress.step(&format!("reference level {ref_level}: FOV_sim {converged:.4}°"));
    let reference = format!("surrogate front's FOV_sim at level {ref_level} ({rays_ref} rays), same support");
    let mut out = Vec::new();
    for l in 0..=ladder.max_level {
        let (r, t) = time(&ladder.timing, || width_at_level(&sys, &cfg.fov, &sup.0, sup.1, l));
        let (w, rays) = r?;
        let w = angle(&cfg.fov, sys.kappa(), w);
        let mut p = point(
            "sampling",
            "fixed level",
            format!("level {l}"),
            ((w - w_ref).abs().to_degrees(), "deg"),
            &reference,
            t,
        );
        p.cost = Some(rays);
        progress.step(&format!("level {l}: {:.4}° off, {rays} rays", p.error));
        out.push(p);
    }
    for &rel_tol in &ladder.rel_tols {
        let opts = FovOptions { rel_tol, ..cfg.fov };
        let (r, t) = time(&ladder.timing, || fov_sim(&sys, &opts));
        let sim = r?;
        let mut p = point(
            "sampling",
            "adaptive FOV_sim (support search included)",
            format!("rel_tol {rel_tol:e}"),
            ((sim.angle - w_ref).abs().to_degrees(), "deg"),
            &reference,
            t,
        );
        p.cost = Some(sim.rays_total);
        progress.step(&format!("rel_tol {rel_tol:e}: {:.4}° off, {} rays", p.error, sim.rays_total));
        out.push(p);
    }
    let d = model.deform(&cfg.cell, kt / cfg.cell.thickness())?;
    for (rays, name) in
        [(Rays::Paraxial, "two-stop model, paraxial"), (Rays::Isoplanatic, "two-stop model, isoplanatic")]
    {
        let (r, t) = time(&ladder.timing, || {
            StopModel::deformed(cfg.cell.pitch(), cfg.eta, &cfg.aperture, &d, rays)?.fov(
                cfg.fov.scene,
                cfg.fov.energy,
                FOV_SAMPLES,
                1e-5,
            )
        });
        let m = r?;
        let p = point(
            "sampling",
            name,
            format!("{FOV_SAMPLES} PSF samples"),
            ((m.angle - w_ref).abs().to_degrees(), "deg"),
            &reference,
            t,
        );
        progress.step(&format!("{name}: {:.4}° off", p.error));
        out.push(p);
    }
    let note = format!(
        "support search (every traced FOV_sim starts with it): {} rays, {:.3} s, runs widened by two {:.4}° steps",
        sup.2,
        t_support.median,
        sup.1.to_degrees()
    );
    Ok((out, converged, note))
}

/// The closed forms against the trace.
fn closed_forms(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    kt: f64,
    converged_deg: f64,
    ladder: &Ladder,
    progress: &mut dyn Progress,
) -> Result<Vec<BenchPoint>, BenchError> {
    progress.stage("closed forms", Some(2));
    let c = cfg.cell;
    let flat = system_at(cfg, model, 0.0, FrontModel::Exact)?;
    // A near-axis ray at 1e-4 of the half-pitch: its focus differs from the paraxial one by ~(h/R)²·f.
    let h = 1e-4 * 0.5 * c.pitch();
    let (traced, t_traced) = time(&ladder.timing, || axis_crossing(&flat, h, 0.0, false));
    let traced = traced.ok_or(OpticsError::BadParameter {
        name: "array.lens_radius",
        value: c.radius(),
        constraint: "a lens whose near-axis ray reaches the axis",
    })?;
    let fill = cfg.aperture.fill_index();
    // The inputs through black_box, so the timed call is not folded into a constant.
    let bb = std::hint::black_box;
    let (closed, t_closed) =
        time(&ladder.timing, || paraxial_focus_from_apex(bb(cfg.eta), bb(c.radius()), bb(c.thickness()), bb(fill)));
    let focus_ref = format!("traced near-axis ray at {h:.1e} mm, flat lens");
    let mut out = vec![
        point(
            "closed-forms",
            "paraxial focus: traced near-axis ray",
            "exact tracer".into(),
            (0.0, "mm"),
            &focus_ref,
            t_traced,
        ),
        point(
            "closed-forms",
            "paraxial focus: closed form (eq 3 + base refraction)",
            "closed form".into(),
            ((closed - traced).abs(), "mm"),
            &focus_ref,
            t_closed,
        ),
    ];
    progress.step(&format!("paraxial focus: {:.2e} mm between closed form and trace", out[1].error));
    let d = model.deform(&c, kt / c.thickness())?;
    let (fm, t_fm) =
        time(&ladder.timing, || fov_max(bb(cfg.eta), bb(c.pitch()), bb(d.kappa), bb(d.t_prime), bb(d.r_prime)));
    out.push(point(
        "closed-forms",
        "FOV_max (limiting ray, the model's T', R')",
        "closed form".into(),
        ((fm.to_degrees() - converged_deg).abs(), "deg"),
        "the converged FOV_sim of the sampling family",
        t_fm,
    ));
    progress.step(&format!("FOV_max: {:.3}° from FOV_sim", out[2].error));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_of_a_triangle_is_its_projection_or_on_an_edge() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(nearest_on_triangle(DVec3::new(0.2, 0.2, 3.0), &t), DVec3::new(0.2, 0.2, 0.0));
        assert_eq!(nearest_on_triangle(DVec3::new(2.0, -1.0, 1.0), &t), DVec3::X);
        assert_eq!(nearest_on_triangle(DVec3::new(0.5, -1.0, 0.0), &t), DVec3::new(0.5, 0.0, 0.0));
    }

    #[test]
    fn a_rung_faster_than_a_batch_is_timed_per_call() {
        let timing = Timing { min_total_s: 0.0, max_repeats: 3, min_batch_s: 1e-3 };
        let (v, t) = time(&timing, || 2 + 2);
        assert_eq!(v, 4);
        assert!(t.repeats >= 1 && t.min <= t.median && t.median <= t.max && t.median < 1e-3, "{t:?}");
    }
}
