//! `lensmold check` as a library: a spec's `[tolerance]` and `[check]` become the evaluation context and
//! plan of [`crate::tolerance::check`]; its result becomes `check.json` ([`CheckReport`]), `check.md`,
//! `check.html` and the plots. No IO.

use std::collections::HashMap;
use std::sync::Arc;

use crate::fabrication::cam::{front::CellFront, machine, CamError};
use crate::geometry::array::mold_cell;
use crate::mechanics::FemOptions;
use crate::optics::psf::{fov_sim, FovOptions, Scene};
use crate::optics::trace::FrontField;
use crate::optics::FrontModel;
use crate::report::check::*;
use crate::report::check_doc;
use crate::run::{OutputFile, Progress, Timings};
use crate::spec::{LensSite, Spec};
use crate::tolerance::check::{run, Check, CheckError, KindRung, MachinedCell, Plan, Site, StripPair, COARSE};
use crate::tolerance::criterion::Criterion;
use crate::tolerance::deviation::{Bounds, FormShape, LensPlace};
use crate::tolerance::evaluate::{Context, LensKind};

/// Scene distances of the scan (mm from the base; `None` = infinity); those within 2T are skipped.
pub const SCAN_DISTANCES: [Option<f64>; 11] = [
    Some(60.0),
    Some(80.0),
    Some(100.0),
    Some(120.0),
    Some(150.0),
    Some(200.0),
    Some(300.0),
    Some(500.0),
    Some(1000.0),
    Some(3000.0),
    None,
];

/// Relative accuracy of the render's PSFs (`FOV_sim` to 1 %, `lensmold render`'s default): there, at
/// 1e-3 no aliasing figure or contrast moves by more than 0.002 (README).
pub const RENDER_REL_TOL: f64 = 1e-2;

/// A finished check: its report (as `check.json` holds it), the files, the timings.
#[derive(Debug)]
pub struct CheckRun {
    pub report: CheckReport,
    pub files: Vec<OutputFile>,
    pub check: Check,
}

/// Why a check could not run.
#[derive(Debug, thiserror::Error)]
pub enum CheckRunError {
    #[error("material.shore_a = 100 has no finite modulus (Gent's relation); the check needs the deformation")]
    Material,
    #[error("the check failed")]
    Check(#[from] CheckError),
    #[error("rendering what the sheet captures")]
    Render(#[source] crate::imaging::ImagingError),
    #[error("the toolpaths whose cavity the check traces")]
    Cam(#[source] CamError),
    #[error("the exported STL for the mesh trace")]
    Mesh(#[source] StlError),
}

/// Why the exported `lens-array.stl` could not be made and read back.
#[derive(Debug, thiserror::Error)]
pub enum StlError {
    #[error("tessellating the lens array")]
    Tessellate(#[source] crate::geometry::tessellate::TessError),
    #[error("writing or reading back the STL")]
    Io(#[source] std::io::Error),
}

/// The evaluation context and plan of `spec`.
pub fn plan(spec: &Spec) -> Result<(Context, Plan), CheckRunError> {
    let (_, mc) = spec.model().map_err(|_| CheckRunError::Material)?;
    let (a, o, t, c) = (spec.array(), spec.optics(), spec.tolerance(), spec.check());
    let sweep = spec.sweep_config(o);
    let cell = sweep.cell;
    let w = cell.pitch();
    let scene = c.scene_distance.map_or(Scene::Infinite, Scene::Finite);
    let fov = FovOptions {
        energy: o.fov_energy,
        // The flat lens's footprint (the rigid array's curve); every traced deformed lens gets the
        // accuracy its front rung leaves (`Context::choose_front`).
        rel_tol: 0.25 * c.accuracy,
        seed: o.seed,
        max_rays: o.max_rays,
        ..FovOptions::default()
    };
    // The deterministic part of the as-molded front: `lensmold build`'s toolpaths cut in its simulation,
    // each checked lens kind's cell of the machined cavity (scallops included) as a front field; the
    // random form error gets the zone its largest residual under the lenses leaves. A spec whose
    // dimples no standard ball fits has no programs (`fabrication.md` says why): the report says so; any
    // other reason the programs cannot be made fails the check, as it fails the build.
    let mut machined_cells = Vec::new();
    let mut fields: HashMap<LensKind, Arc<dyn FrontField>> = HashMap::new();
    let mut machined_max = 0.0;
    if t.scallop {
        let machined = match machine(&spec.job()) {
            Err(CamError::NoBall) => None,
            m => Some(m.map_err(CheckRunError::Cam)?),
        };
        if let Some(m) = machined {
            machined_max = m.simulation.max_residual_optical.max(0.0) / spec.cavity_scale();
            for site in &c.lenses {
                let kinds: &[(LensKind, u32)] = match site {
                    LensSite::Centre => &[(LensKind::Interior, a.cols / 2)],
                    LensSite::Edge => &[(LensKind::EdgeOuter, 0), (LensKind::EdgeInner, 1)],
                };
                for &(kind, i) in kinds {
                    if fields.contains_key(&kind) || i >= a.cols {
                        continue;
                    }
                    // Lens 0 of the strip is the outermost along the bend at −x: array column 0.
                    let cell = [i, a.rows / 2];
                    let (di, dj) = mold_cell(&spec.design(), cell[0], cell[1]);
                    let front = CellFront::new(&m, spec.cavity_scale(), di, dj);
                    machined_cells.push(MachinedCell {
                        kind,
                        cell,
                        dimple: [di, dj],
                        max_residual: front.max_residual,
                        rms_residual: front.rms_residual,
                        max_slope: front.max_slope,
                    });
                    fields.insert(kind, front.field());
                }
            }
        }
    }
    let shape = FormShape::new(w, cell.radius(), t.form_correlation);
    let ctx = Context::new(
        cell,
        sweep.eta,
        sweep.aperture,
        spec.material().shore_a,
        spec.material().poisson_ratio,
        FemOptions::for_accuracy(mc.accuracy),
        mc.strip_lenses,
        scene,
        fov,
        shape,
        fields,
        c.accuracy,
    );
    let half_cols = 0.5 * (a.cols as f64 - 1.0) * w;
    let mut sites = Vec::new();
    for site in &c.lenses {
        sites.push(match site {
            LensSite::Centre => Site {
                name: "centre",
                kinds: [LensKind::Interior, LensKind::Interior],
                places: [LensPlace { along: 0.0, across: 0.0 }, LensPlace { along: w, across: 0.0 }],
            },
            // The spec admits "edge" only with 2 lenses along the bend, in the array and in the strip.
            LensSite::Edge => Site {
                name: "edge",
                kinds: [LensKind::EdgeOuter, LensKind::EdgeInner],
                places: [
                    LensPlace { along: -half_cols, across: 0.0 },
                    LensPlace { along: -half_cols + w, across: 0.0 },
                ],
            },
        });
    }
    // The fiducials sit one pitch in from the array's corners (fabrication::sheet).
    let half_span = (0.5 * a.cols as f64 - 1.0).max(0.5) * w;
    let bounds = Bounds {
        // Zero when the machined cavity alone exceeds the tolerance; the report then fails the
        // tolerance verdict for that reason (`machined_exceeds_tolerance`), not silently.
        zone: (spec.mold().tolerance - machined_max).max(0.0),
        machined: machined_max,
        position: t.position,
        shrinkage: t.shrinkage,
        refractive_index: t.refractive_index,
        poisson: t.poisson_ratio,
        hole_diameter: t.hole_diameter,
        sheet_thickness: t.sheet_thickness,
        registration: t.registration,
        rotation: t.registration_rotation.to_radians(),
        form_correlation: t.form_correlation,
        measured_shrinkage: t.measured_shrinkage,
        fiducial_registration: t.fiducial_registration,
        half_span,
    };
    let min_scene = 2.0 * cell.thickness();
    let plan = Plan {
        sites,
        kappa_t: c.kappa_t.clone(),
        criterion: Criterion { gap: c.gap, overlap: c.overlap },
        bounds,
        nominal_shrinkage: spec.material().linear_shrinkage,
        min_yield: c.min_yield,
        seed: c.seed,
        batch: c.samples as usize,
        max_samples: c.max_samples as usize,
        scan: SCAN_DISTANCES.iter().copied().filter(|z| z.is_none_or(|z| z > min_scene)).collect(),
        machined: machined_cells,
    };
    Ok((ctx, plan))
}

/// Run the check of `spec`.
pub fn check(spec: &Spec, progress: &mut dyn Progress) -> Result<CheckRun, CheckRunError> {
    let mut timings = Timings::default();
    let (ctx, plan) = timings.stage(progress, "setup and machined cavity", || plan(spec))?;
    let check = run(&ctx, &plan, &mut timings, progress)?;
    let mesh = timings.steps(progress, "mesh trace", 1, |progress| {
        let mesh = mesh_trace(spec, &ctx, &plan)?;
        progress.step(&format!("FOV_sim {:.4}° vs {:.4}°", mesh.fov_sim_mesh_deg, mesh.fov_sim_exact_deg));
        Ok::<_, CheckRunError>(mesh)
    })?;
    let (render, render_png) = timings.steps(progress, "render", capture_psfs(spec, &plan), |progress| {
        captures(spec, &ctx, &plan, &check, progress)
    })?;
    let mut report = report(spec, &ctx, &plan, &check, &timings);
    report.mesh_trace = Some(mesh);
    report.render = Some(render);
    let mut files = vec![
        OutputFile::new("check.json", report.to_json()),
        OutputFile::new("check.md", check_doc::markdown(&report).into_bytes()),
        OutputFile::new("check.html", check_doc::html(&report, Some(&render_png.bytes)).into_bytes()),
    ];
    files.extend(check_doc::plots(&report));
    files.push(render_png);
    Ok(CheckRun { report, files, check })
}

/// The exported `lens-array.stl` (as `lensmold build` writes it, for a 3x3 array of the spec's cell:
/// every cell is tessellated alike) read back and its centre cell's facets traced at the largest check
/// κT, against the exact front on the same rays.
pub fn mesh_trace(spec: &Spec, ctx: &Context, plan: &Plan) -> Result<MeshTraceRow, CheckRunError> {
    use crate::tolerance::mesh_trace::{facet_direction_bound, field, FacetField};
    let cell = ctx.cell;
    let tris = stl_triangles(cell, spec.mesh().max_deviation).map_err(CheckRunError::Mesh)?;
    let w = cell.pitch();
    let facets = FacetField::new(&tris, cell, 1.5 * w, 1.5 * w);
    let kt = plan.kappa_t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (exact, mesh) = ctx
        .field_effect(LensKind::Interior, kt, field(facets), 0.0, false)
        .map_err(|e| CheckRunError::Check(CheckError::Eval(e)))?;
    let psi = facet_direction_bound(spec.mesh().max_deviation, cell.radius(), ctx.eta);
    let edge = match ctx.scene {
        Scene::Infinite => psi,
        Scene::Finite(z) => ctx.angle_at(psi * (z + cell.thickness()), kt),
    };
    Ok(MeshTraceRow {
        kappa_t: kt,
        fov_sim_exact_deg: (exact.hi - exact.lo).to_degrees(),
        fov_sim_mesh_deg: (mesh.hi - mesh.lo).to_degrees(),
        bound_deg: (2.0 * edge).to_degrees(),
    })
}

/// The triangles of `lens-array.stl` as `lensmold build` writes it for a 3x3 array of `cell` at
/// `max_deviation`, read back from the file's bytes (so the f32 coordinates are the file's).
pub fn stl_triangles(
    cell: crate::geometry::cell::LensCell,
    max_deviation: f64,
) -> Result<Vec<[glam::DVec3; 3]>, StlError> {
    use crate::geometry::design::ArrayDesign;
    use crate::geometry::tessellate::lens_array_mesh;
    let array = ArrayDesign { rows: 3, cols: 3, cell };
    let tess = lens_array_mesh(&array, max_deviation).map_err(StlError::Tessellate)?;
    let mut bytes = Vec::new();
    crate::export::stl::write_stl(&tess.mesh, &mut bytes).map_err(StlError::Io)?;
    let back = stl_io::read_stl(&mut std::io::Cursor::new(&bytes)).map_err(StlError::Io)?;
    Ok(back.faces.iter().map(|f| f.vertices.map(|i| glam::DVec3::from(back.vertices[i].0.map(|c| c as f64)))).collect())
}

/// What the sheet captures at the check's scene distance and its highest κT (uniform bend, the built-in
/// two sinusoids at their default frequencies), for the nominal design and for the worst Monte Carlo
/// sample (the lowest margin), through the check's deviated-lens system (the front rung the check chose
/// for each lens at that κT, its seed and cached deformations). The adaptive (bent) array's columns take
/// the PSFs of the lenses the check traces ([`column_kinds`]: the strip's two outermost lenses at each
/// end where it checks the edge pair, so the lenses that limit the design are drawn as they are); the
/// rigid (flat) array's every column the flat interior lens's. The nominal bent lenses are the check's
/// own traces; the worst sample's (each kind its own site's draw) are traced as the check traces a
/// deviated lens, its coarse pass on the nominal's support; the flat lens at [`RENDER_REL_TOL`]. The
/// across-the-bend PSF is left out (a delta): the scene does not vary across the bend, so it cannot
/// change a capture. Returns the report row and `render.png`.
pub fn captures(
    spec: &Spec,
    ctx: &Context,
    plan: &Plan,
    c: &Check,
    progress: &mut dyn Progress,
) -> Result<(CheckRenderRow, OutputFile), CheckRunError> {
    use crate::imaging::raster::{across_half, reconstruct, scene_panel, sheet, SheetRow};
    use crate::imaging::scene::{SceneTexture, Sinusoids};
    use crate::imaging::{
        apparent_frequency, capture_with_aliasing, default_frequencies, ArrayPsfs, Bend, Captured, ImagingConfig,
        ImagingError, LineSpread, Sampling,
    };
    use crate::pipeline::render::unit_scale;
    use crate::report::check::{CaptureRow, RenderedDesign, WorstSampleRender};
    use crate::report::render::ContrastRow;
    use crate::tolerance::deviation::{LensDeviation, Sample};
    use rayon::prelude::*;
    let kt = plan.kappa_t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let a = spec.array();
    let (cols, rows) = (a.cols as usize, a.rows as usize);
    let mut optics = spec.optics().clone();
    optics.kappa_t = vec![kt];
    optics.scene_distance = match ctx.scene {
        Scene::Infinite => None,
        Scene::Finite(z) => Some(z),
    };
    let imaging = ImagingConfig { sweep: spec.sweep_config(&optics), cols, rows, bend: Bend::Uniform };
    let (lo, hi) = default_frequencies(&imaging).map_err(CheckRunError::Render)?;
    let scene = SceneTexture::Sinusoids(Sinusoids::two(lo, hi));
    let (w, t) = (ctx.cell.pitch(), ctx.cell.thickness());
    let sampling = Sampling::uniform(cols, rows, w, kt / t, ctx.scene);
    let (scale, unit) = unit_scale(ctx.scene);
    // The worst Monte Carlo sample: its draw index is its place in `margins` (draw order).
    let worst = c.margins.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1)).map_or(0, |(i, _)| i);
    let sample = Sample::draw(plan.seed, worst as u64, plan.sites.len(), &plan.bounds, &ctx.shape);
    let columns = column_kinds(plan, cols);
    let kinds = kinds_of(&columns);
    // Each kind's worst-sample deviation: its own site's draws where the check has that lens (the
    // interior lens without a centre site: the first site's lens A drawn at the array's centre).
    let worst_dev = |kind: LensKind| {
        let at = plan
            .sites
            .iter()
            .enumerate()
            .find_map(|(i, site)| (0..2).find(|&j| site.kinds[j] == kind).map(|j| (i, j, site.places[j])));
        let (i, j, place) = at.unwrap_or((0, 0, crate::tolerance::deviation::LensPlace { along: 0.0, across: 0.0 }));
        sample.lens(i, j, place, plan.nominal_shrinkage, false)
    };
    let nominal = LensDeviation::nominal(ctx.poisson);
    // Every PSF the sheet needs: per design, each kind's bent lens and the interior lens flat (a flat
    // array has no edge: its lenses are alike). The nominal bent lenses are the check's own traces; the
    // worst sample's are traced as the check traces a deviated lens (its coarse pass on the nominal's
    // support); the flat lenses at RENDER_REL_TOL. Traced in parallel, reported in this order.
    let mut jobs: Vec<(usize, LensKind, f64, LensDeviation)> = Vec::new();
    for design in 0..2 {
        for &kind in &kinds {
            jobs.push((design, kind, kt, if design == 0 { nominal } else { worst_dev(kind) }));
        }
        jobs.push((design, LensKind::Interior, 0.0, if design == 0 { nominal } else { worst_dev(LensKind::Interior) }));
    }
    let eval = |e| CheckRunError::Check(CheckError::Eval(e));
    let no_light = |k: f64| CheckRunError::Render(ImagingError::NoLight { kappa_t: k, axis: "bend" });
    let traced: Vec<(LineSpread, u64)> = jobs
        .par_iter()
        .map(|(design, kind, k, d)| -> Result<(LineSpread, u64), CheckRunError> {
            if *k == 0.0 {
                // The flat lens's front is its sphere.
                let sys = ctx.system_with(*kind, d, 0.0, FrontModel::FittedSphere).map_err(eval)?;
                let sim =
                    fov_sim(&sys, &FovOptions { rel_tol: RENDER_REL_TOL, ..ctx.fov }).map_err(|e| eval(e.into()))?;
                return Ok((LineSpread::from_psf(&sim.psf).ok_or(no_light(0.0))?, sim.rays_total));
            }
            let sim = match c.top.iter().find(|t| t.kind == *kind) {
                Some(top) if *design == 0 => return Ok((LineSpread::from_psf(&top.psf).ok_or(no_light(*k))?, 0)),
                Some(top) => ctx.traced_loose(*kind, d, *k, top.max_offset, COARSE).map_err(eval)?.1,
                // The interior lens of a check without the centre pair: traced here, on its own rung.
                None => {
                    let front = ctx.choose_front(*kind, *k, 0.0).map_err(eval)?.front;
                    let sys = ctx.system_with(*kind, d, *k, front).map_err(eval)?;
                    fov_sim(&sys, &FovOptions { rel_tol: RENDER_REL_TOL, ..ctx.fov }).map_err(|e| eval(e.into()))?
                }
            };
            Ok((LineSpread::from_psf(&sim.psf).ok_or(no_light(*k))?, sim.rays_total))
        })
        .collect::<Result<_, _>>()?;
    let rays = traced.iter().map(|t| t.1).sum();
    for ((design, kind, k, _), (_, n)) in jobs.iter().zip(&traced) {
        let what = ["nominal", "worst sample"][*design];
        let source = if *n == 0 { "the check's nominal trace".to_string() } else { format!("PSF of {n} rays") };
        progress.step(&format!("{what} {} lens at κT {k}: {source}", kind.name()));
    }
    let spread_of = |design: usize, kind: LensKind, k: f64| {
        let at = jobs.iter().position(|j| j.0 == design && j.1 == kind && j.2 == k).expect("traced above");
        traced[at].0.clone()
    };
    let mut captures: Vec<(Captured, Captured, LineSpread, LineSpread)> = Vec::new();
    for design in 0..2 {
        // Column i takes its kind's PSF, an edge lens's mirrored (u -> -u) at the far end of the strip.
        let mut along: Vec<LineSpread> = Vec::new();
        let mut psf_of_column = Vec::with_capacity(cols);
        let mut used: Vec<(LensKind, bool)> = Vec::new();
        for &(kind, mirrored) in &columns {
            let at = used.iter().position(|&u| u == (kind, mirrored)).unwrap_or_else(|| {
                let spread = spread_of(design, kind, kt);
                along.push(if mirrored { spread.mirrored() } else { spread });
                used.push((kind, mirrored));
                used.len() - 1
            });
            psf_of_column.push(at);
        }
        let adaptive = ArrayPsfs { along, psf_of_column, across: LineSpread::delta() };
        let flat = spread_of(design, LensKind::Interior, 0.0);
        captures.push((
            capture_with_aliasing(&scene, &sampling, &adaptive),
            capture_with_aliasing(&scene, &sampling, &ArrayPsfs::uniform(cols, flat.clone(), LineSpread::delta())),
            spread_of(design, columns[cols / 2].0, kt),
            flat,
        ));
    }
    let row = |cap: &Captured, psf: &LineSpread| CaptureRow {
        aliasing: cap.aliasing,
        contrast: [lo, hi]
            .iter()
            .map(|&f| ContrastRow {
                frequency: f / scale,
                kept: psf.mtf(f),
                appears_at: apparent_frequency(f, sampling.step()).map(|a| a / scale),
            })
            .collect(),
    };
    let field = sampling.field();
    let size = 176;
    let half = across_half(ctx.scene, rows, w, field, 1.0);
    let panel = scene_panel(&scene, field, (half, -half), size, size);
    let recon: Vec<_> = captures
        .iter()
        .map(|(ad, ri, _, _)| {
            (
                reconstruct(&ad.capture, &sampling, field, size, size),
                reconstruct(&ri.capture, &sampling, field, size, size),
            )
        })
        .collect();
    let rows_png: Vec<SheetRow> = recon
        .iter()
        .zip(&captures)
        .zip(["nominal", "worst sample"])
        .map(|(((ra, rr), (ad, ri, _, _)), label)| {
            SheetRow::captured(label.into(), (ra, ad.aliasing), (rr, ri.aliasing))
        })
        .collect();
    let caption = format!("κT {kt}: two sinusoids {:.3} and {:.3} cycles/{unit}", lo / scale, hi / scale);
    let png = OutputFile::new(
        check_doc::RENDER_PNG,
        sheet(&panel, &caption, &rows_png).expect("a sheet of its own panels is drawn"),
    );
    let design = |k: usize| RenderedDesign {
        adaptive: row(&captures[k].0, &captures[k].2),
        rigid: row(&captures[k].1, &captures[k].3),
    };
    let (nominal, worst_design) = (design(0), design(1));
    Ok((
        CheckRenderRow {
            kappa_t: kt,
            scene_distance_mm: optics.scene_distance,
            unit: unit.into(),
            frequencies: [lo / scale, hi / scale],
            nyquist: sampling.nyquist() / scale,
            nominal,
            worst_sample: WorstSampleRender {
                index: worst,
                margin: c.margins.get(worst).copied().unwrap_or(f64::NAN),
                adaptive: worst_design.adaptive,
                rigid: worst_design.rigid,
            },
            rays,
            column_lens: columns.iter().map(|c| c.0.name().to_string()).collect(),
            png: check_doc::RENDER_PNG.into(),
        },
        png,
    ))
}

/// The traced lens whose PSF each column of the check's render takes, and whether mirrored (`u → −u`):
/// the strip's outermost and next lenses where the check traces them (`LensKind::EdgeOuter` is lens 0
/// of the strip, mirrored for the far end, as `imaging::study` takes it), the interior lens elsewhere.
fn column_kinds(plan: &Plan, cols: usize) -> Vec<(LensKind, bool)> {
    let traced = |kind: LensKind| plan.sites.iter().any(|s| s.kinds.contains(&kind));
    (0..cols)
        .map(|i| {
            let kind = match i.min(cols - 1 - i) {
                0 if traced(LensKind::EdgeOuter) => LensKind::EdgeOuter,
                1 if traced(LensKind::EdgeInner) => LensKind::EdgeInner,
                _ => LensKind::Interior,
            };
            // The interior lens is symmetric: only the edge lenses turn around on the far side.
            (kind, kind != LensKind::Interior && i > cols - 1 - i)
        })
        .collect()
}

/// The distinct lens kinds of [`column_kinds`], in column order.
fn kinds_of(columns: &[(LensKind, bool)]) -> Vec<LensKind> {
    let mut kinds: Vec<LensKind> = Vec::new();
    for &(kind, _) in columns {
        if !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    kinds
}

/// The PSFs [`captures`] traces or takes for `plan` (its progress steps): per design (nominal and the
/// worst sample), each lens kind of [`column_kinds`] bent and the interior lens flat.
fn capture_psfs(spec: &Spec, plan: &Plan) -> u64 {
    2 * (kinds_of(&column_kinds(plan, spec.array().cols as usize)).len() as u64 + 1)
}

/// Each checked lens kind's cell of the simulated machined cavity and what it does to the nominal
/// lens at the largest check κT: its footprint traced on the exact front with and without it (the
/// front-rung measurement, [`crate::tolerance::evaluate::MachinedEffect`], whose shift every traced lens
/// of the kind carries). The bound is `mesh_trace`'s with the residual's largest slope `σ` for the
/// facets' tilt: an object-side direction error of at most `(η − 1)·σ` per footprint edge. Empty when
/// no programs can be planned (no ball fits) or `tolerance.scallop = false`.
pub fn machined_rows(ctx: &Context, plan: &Plan, c: &Check) -> Vec<MachinedRow> {
    let kt = plan.kappa_t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut rows = Vec::new();
    for m in &plan.machined {
        let Some(effect) =
            c.fronts.iter().find(|f| f.kind == m.kind && f.kappa_t == kt).and_then(|f| f.rung.machined.as_ref())
        else {
            continue;
        };
        let psi = (ctx.eta - 1.0) * m.max_slope;
        let edge = match ctx.scene {
            Scene::Infinite => psi,
            Scene::Finite(z) => ctx.angle_at(psi * (z + ctx.cell.thickness()), kt),
        };
        let width = |e: [f64; 2]| ctx.angle_at(e[1] - e[0], kt).to_degrees();
        rows.push(MachinedRow {
            lens: m.kind.name().into(),
            cell: m.cell,
            dimple: m.dimple,
            kappa_t: kt,
            source: "cutting simulation".into(),
            max_residual_mm: m.max_residual,
            rms_residual_mm: m.rms_residual,
            max_slope_rad: m.max_slope,
            fov_sim_ideal_deg: width(effect.ideal),
            fov_sim_machined_deg: width(effect.machined),
            shift_deg: effect.shift.map(|v| ctx.angle_at(v, kt).to_degrees()),
            shift_error: effect.error,
            bound_deg: (2.0 * edge).to_degrees(),
        });
    }
    rows
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.to_degrees()).collect()
}

/// The tolerance verdict of a yield against `min_yield`: its 95 % interval above it, below it, or
/// straddling it.
fn status(y: &crate::tolerance::check::Yield, min_yield: f64) -> Verdict {
    if y.ci95[0] >= min_yield {
        Verdict::Pass
    } else if y.ci95[1] < min_yield {
        Verdict::Fail
    } else {
        Verdict::Inconclusive
    }
}

fn report(spec: &Spec, ctx: &Context, plan: &Plan, c: &Check, timings: &Timings) -> CheckReport {
    let design_pass = c.design_pass();
    // The machined cavity alone beyond mold.tolerance leaves no zone for the random form error: no
    // mold made by these programs is inside the tolerance, whatever the samples say.
    let machined_over = plan.bounds.machined > spec.mold().tolerance;
    let tol_status = if machined_over { Verdict::Fail } else { status(&c.raw, plan.min_yield) };
    let verdict = Verdict::of(design_pass).max(tol_status);
    let limiting = c.lenses.iter().min_by(|a, b| a.worst_margin.total_cmp(&b.worst_margin));
    let scan = c
        .scan
        .iter()
        .map(|p| {
            let of = |name: &str| plan.sites.iter().position(|s| s.name == name).map(|i| p.margins[i]);
            SceneRow {
                distance_mm: p.distance,
                margin_centre: of("centre"),
                margin_edge: of("edge"),
                pass: p.margins.iter().all(|&m| m >= 0.0),
            }
        })
        .collect::<Vec<_>>();
    let mut adapts: Vec<[f64; 2]> = Vec::new();
    let mut open: Option<f64> = None;
    for (i, row) in scan.iter().enumerate() {
        let z = row.distance_mm.unwrap_or(f64::INFINITY);
        match (row.pass, open) {
            (true, None) => open = Some(z),
            (false, Some(a)) => {
                adapts.push([a, scan[i - 1].distance_mm.unwrap_or(f64::INFINITY)]);
                open = None;
            }
            _ => {}
        }
    }
    if let (Some(a), Some(last)) = (open, scan.last()) {
        adapts.push([a, last.distance_mm.unwrap_or(f64::MAX)]);
    }
    let sensitivity: Vec<SensitivityRow> = c
        .sensitivity
        .iter()
        .map(|s| SensitivityRow {
            parameter: s.parameter.name().into(),
            unit: s.parameter.unit().into(),
            bound: s.bound,
            delta_margin_low: s.low,
            delta_margin_high: s.high,
            distribution: s.parameter.distribution().into(),
        })
        .collect();
    let cpass = c.compensated.passed;
    CheckReport {
        spec_name: spec.name().into(),
        verdict,
        seed: plan.seed,
        criterion: CriterionRow {
            scene_distance_mm: match ctx.scene {
                Scene::Infinite => None,
                Scene::Finite(z) => Some(z),
            },
            kappa_t: plan.kappa_t.clone(),
            gap: plan.criterion.gap,
            overlap: plan.criterion.overlap,
            min_yield: plan.min_yield,
            fov_energy: ctx.fov.energy,
            lenses: plan.sites.iter().map(|s| s.name.to_string()).collect(),
            accuracy: ctx.accuracy,
        },
        design: DesignRow {
            pass: design_pass,
            kappa_t: c.kappa_t.clone(),
            fov_des_deg: deg(&c.fov_des),
            fov_fix_deg: c.fov_fix.last().copied().unwrap_or(0.0).to_degrees(),
            lenses: c
                .lenses
                .iter()
                .map(|l| LensRow {
                    lens: l.site.into(),
                    fov_sim_deg: deg(&l.fov_sim),
                    ratio_low: l.ratio.clone(),
                    ratio_high: l.ratio.clone(),
                    margin: l.margin.clone(),
                    worst_margin: l.worst_margin,
                    limiting_kappa_t: l.limiting_kappa_t,
                    pass: l.worst_margin >= 0.0,
                    margin_error: l.margin_error.clone(),
                    refined: l.refined.clone(),
                })
                .collect(),
            limiting_lens: limiting.map_or("", |l| l.site).into(),
            scene_scan: scan,
            adapts_mm: adapts,
            pairs: c
                .pairs
                .iter()
                .map(|p| PairRow {
                    columns: [p.lens + 1, p.lens + 2],
                    kappa_t: p.kappa_t,
                    ratio: p.ratio,
                    margin: p.margin,
                    margin_error: p.margin_error,
                    refined: p.refined,
                    traced: p.traced,
                })
                .collect(),
            adapting: adapting(&c.pairs, c.strip_lenses, &c.kappa_t),
        },
        tolerance: ToleranceRow {
            pass: tol_status == Verdict::Pass,
            status: tol_status,
            samples: c.raw.samples,
            passed: c.raw.passed,
            yield_: c.raw.value(),
            yield_ci95: c.raw.ci95,
            min_yield: plan.min_yield,
            machined_max_mm: plan.bounds.machined,
            form_zone_mm: plan.bounds.zone,
            machined_exceeds_tolerance: machined_over,
            margins: c.margins.clone(),
            worst_case: WorstCaseRow {
                margin_predicted: c.worst_predicted,
                margin_traced: c.worst_traced,
                deviations: c
                    .worst_case
                    .iter()
                    .map(|(p, v)| DeviationValue { parameter: p.name().into(), value: *v })
                    .collect(),
            },
            compensated: CompensatedRow {
                samples: c.compensated.samples,
                passed: cpass,
                yield_: c.compensated.value(),
                yield_ci95: c.compensated.ci95,
                compensators: vec![
                    "aperture sheet cut to the shrinkage measured on the cast (tolerance.measured_shrinkage)".into(),
                    "sheet registered on the fiducials (tolerance.fiducial_registration)".into(),
                ],
            },
            band: plan
                .sites
                .iter()
                .zip(&c.band)
                .map(|(s, (lo, hi))| BandRow {
                    lens: s.name.into(),
                    kappa_t: c.kappa_t.clone(),
                    fov_lo_deg: deg(lo),
                    fov_hi_deg: deg(hi),
                })
                .collect(),
        },
        top_deviations: sensitivity.iter().take(3).map(|s| s.parameter.clone()).collect(),
        sensitivity,
        mesh_trace: None,
        machined: machined_rows(ctx, plan, c),
        shortcuts: c
            .shortcuts
            .iter()
            .map(|s| ShortcutRow {
                name: s.name.into(),
                replaces: s.replaces.into(),
                error: s.error,
                unit: s.unit.into(),
                measured_on: s.measured_on,
                redone: s.redone,
            })
            .collect(),
        methods: c
            .fronts
            .iter()
            .map(|KindRung { kind, kappa_t: kt, rung: r }| MethodRow {
                lens: kind.name().into(),
                kappa_t: *kt,
                front: r.front,
                corrected: r.correction != [0.0; 2],
                correction_deg: r.correction.map(|v| ctx.angle_at(v, *kt).to_degrees()),
                front_error: r.error,
                machined_error: r.machined.as_ref().map_or(0.0, |m| m.error),
                rel_tol: r.rel_tol,
                why: r.why.clone(),
            })
            .collect(),
        render: None,
        psf: PsfCompareRow {
            site: c.psf.site.into(),
            lens: c.psf.lens.name().into(),
            kappa_t: c.psf.kappa_t,
            angle_deg: deg(&c.psf.angle),
            nominal: c.psf.nominal.clone(),
            worst: c.psf.worst.clone(),
        },
        timings_ms: timings.stages.iter().map(|s| (s.name.clone(), s.wall.as_millis() as u64)).collect(),
        cpu_ms: timings.stages.iter().map(|s| (s.name.clone(), s.cpu.map(|c| c.as_millis() as u64))).collect(),
    }
}

/// The columns along the bend that adapt, from the strip's boundaries (the half from the free face to
/// the middle, mirrored): a column adapts when the boundaries on both its sides pass (the outermost
/// ones have one). At each κT, then at every κT.
pub fn adapting(pairs: &[StripPair], lenses: usize, kappa_t: &[f64]) -> AdaptingRow {
    if pairs.is_empty() || lenses < 2 {
        return AdaptingRow { lenses: 0, per_kappa_t: Vec::new(), columns: Vec::new(), fraction: 0.0 };
    }
    let passes = |kt: f64| -> Vec<bool> {
        // Boundary j (between columns j and j + 1, 0-based) mirrors boundary n − 2 − j.
        let pass_at = |j: usize| {
            let i = j.min(lenses - 2 - j);
            pairs.iter().any(|p| p.lens == i && p.kappa_t == kt && p.margin >= 0.0)
        };
        (0..lenses).map(|c| (c == 0 || pass_at(c - 1)) && (c + 1 == lenses || pass_at(c))).collect()
    };
    let runs = |ok: &[bool]| {
        let mut out: Vec<[usize; 2]> = Vec::new();
        for (c, &a) in ok.iter().enumerate() {
            match out.last_mut() {
                Some(r) if a && r[1] == c => r[1] = c + 1,
                _ if a => out.push([c + 1, c + 1]),
                _ => {}
            }
        }
        out
    };
    let share = |ok: &[bool]| ok.iter().filter(|&&a| a).count() as f64 / lenses as f64;
    let each: Vec<Vec<bool>> = kappa_t.iter().map(|&kt| passes(kt)).collect();
    let all: Vec<bool> = (0..lenses).map(|c| each.iter().all(|ok| ok[c])).collect();
    AdaptingRow {
        lenses,
        per_kappa_t: kappa_t
            .iter()
            .zip(&each)
            .map(|(&kt, ok)| AdaptingAt { kappa_t: kt, columns: runs(ok), fraction: share(ok) })
            .collect(),
        columns: runs(&all),
        fraction: share(&all),
    }
}

#[cfg(test)]
mod adapting_tests {
    use super::*;

    fn pair(lens: usize, kappa_t: f64, margin: f64) -> StripPair {
        StripPair { lens, kappa_t, ratio: 1.0, margin, margin_error: 0.0, refined: false, traced: true }
    }

    /// Seven lenses (boundaries 0–2 from the free face, 3–5 their mirror images): at κT 0.1 boundary 0
    /// fails (a margin of exactly 0 passes), which takes both its lenses, columns 1–2 and 6–7, leaving
    /// 3–5; at 0.2 boundaries 0 and 1 fail, leaving column 4 alone. Over both, column 4: 1 of 7.
    #[test]
    fn a_column_adapts_when_both_its_boundaries_pass_mirrored_about_the_middle() {
        let pairs = [
            pair(0, 0.1, -0.1),
            pair(1, 0.1, 0.0),
            pair(2, 0.1, 0.2),
            pair(0, 0.2, -0.3),
            pair(1, 0.2, -0.01),
            pair(2, 0.2, 0.1),
        ];
        let a = adapting(&pairs, 7, &[0.1, 0.2]);
        assert_eq!(a.per_kappa_t[0].columns, vec![[3, 5]]);
        assert_eq!(a.per_kappa_t[1].columns, vec![[4, 4]]);
        assert_eq!(a.columns, vec![[4, 4]]);
        assert!((a.fraction - 1.0 / 7.0).abs() < 1e-15 && (a.per_kappa_t[0].fraction - 3.0 / 7.0).abs() < 1e-15);
        // A failing middle boundary (between columns 3 and 4 of 6) splits the run in two.
        let pairs = [pair(0, 0.1, 0.1), pair(1, 0.1, 0.1), pair(2, 0.1, -0.1)];
        assert_eq!(adapting(&pairs, 6, &[0.1]).columns, vec![[1, 2], [5, 6]]);
        assert_eq!(adapting(&[], 6, &[0.1]).lenses, 0);
    }
}
