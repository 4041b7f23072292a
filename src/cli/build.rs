//! `lensmold build [SPEC] [-o DIR]`: the main job. Spec → exact B-reps → STEP, STL, glB and a
//! `build.json` manifest, all written atomically into one folder ([`super::atomic`]).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use serde::Serialize;
use sha2::{Digest, Sha256};

use super::atomic::Staged;
use super::fabricate::{self, SheetReport};
use super::progress::Stages;
use super::{CliError, SpecInput};
use crate::export::gltf::{write_glb, GlbOptions};
use crate::export::step::{write_step, StepMeta};
use crate::export::stl::write_stl;
use crate::geometry::array::{self, MoldLevels, Reliefs};
use crate::geometry::brep::Solid;
use crate::geometry::tessellate::{self, Tessellation};
use crate::spec::Spec;

#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    #[command(flatten)]
    pub input: SpecInput,
    /// Output folder [default: output/<spec name>]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// One written file, as listed in `build.json`.
#[derive(Debug, Serialize)]
pub struct FileEntry {
    pub name: String,
    pub bytes: u64,
    pub sha256: String,
}

/// Per-part figures in `build.json`.
#[derive(Debug, Serialize)]
pub struct PartReport {
    /// Analytic volume (closed form + Gauss–Legendre), independent of the mesh.
    pub volume_mm3: f64,
    pub faces: usize,
    pub spherical_faces: usize,
    pub edges: usize,
    pub triangles: usize,
    /// Grid divisions per cell side chosen to meet `mesh.max_deviation`.
    pub mesh_divisions_per_cell: u32,
    /// Measured largest distance of any triangle point from the exact surface (f32 coordinates).
    pub measured_max_deviation_mm: f64,
    /// Volume enclosed by the mesh (always below the exact lens volume: chords cut inside).
    pub mesh_volume_mm3: f64,
    pub bounds_min: [f64; 3],
    pub bounds_max: [f64; 3],
}

/// The mold's levels and corner reliefs (mold frame, mm), for the machinist.
#[derive(Debug, Serialize)]
struct LevelsReport {
    cavity_scale: f64,
    dimple_bottom_z: f64,
    fill_z: f64,
    top_z: f64,
    pocket: [f64; 2],
    block: [f64; 3],
    corner_relief_radius: f64,
    corner_relief_overlap: f64,
    corner_relief_centres: [[f64; 2]; 4],
    corner_relief_bottom_z: f64,
}

impl LevelsReport {
    fn new(lv: &MoldLevels, rel: &Reliefs) -> Self {
        Self {
            cavity_scale: lv.cavity_scale,
            dimple_bottom_z: lv.dimple_bottom_z,
            fill_z: lv.fill_z,
            top_z: lv.top_z,
            pocket: lv.pocket,
            block: lv.block,
            corner_relief_radius: rel.radius,
            corner_relief_overlap: rel.overlap,
            corner_relief_centres: rel.centres,
            corner_relief_bottom_z: rel.bottom_z,
        }
    }
}

#[derive(Debug, Serialize)]
struct Manifest<'a> {
    lensmold_version: &'static str,
    spec: &'a Spec,
    files: Vec<FileEntry>,
    lens_array: PartReport,
    mold: PartReport,
    mold_levels: LevelsReport,
    aperture_sheet: SheetReport,
    /// Machining aids, shrinkage registration and design-for-manufacture warnings (fabrication.md).
    fabrication: &'a crate::report::fabrication::Fabrication,
    tessellator: &'static str,
    /// Wall-clock per stage (ms): the only run-dependent content of any output.
    timings_ms: Vec<(String, f64)>,
}

fn part_report(solid: &Solid, volume: f64, t: &Tessellation) -> PartReport {
    let (lo, hi) = t.mesh.bounds().unwrap_or_default();
    PartReport {
        volume_mm3: volume,
        faces: solid.faces.len(),
        spherical_faces: solid.sphere_faces(),
        edges: solid.edges.len(),
        triangles: t.mesh.triangles.len(),
        mesh_divisions_per_cell: t.divisions,
        measured_max_deviation_mm: t.measured_deviation,
        mesh_volume_mm3: t.mesh.volume(),
        bounds_min: lo.to_array(),
        bounds_max: hi.to_array(),
    }
}

/// STEP header time stamp: `SOURCE_DATE_EPOCH` if set (reproducible-builds convention), else the epoch,
/// so the same spec always gives the same bytes.
fn timestamp() -> String {
    let secs: i64 = std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0);
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", rem / 3600, rem % 3600 / 60, rem % 60)
}

fn encode<E: std::error::Error + Send + Sync + 'static>(
    f: impl FnOnce(&mut Vec<u8>) -> Result<(), E>,
) -> anyhow::Result<Vec<u8>> {
    let mut buf = Vec::new();
    f(&mut buf)?;
    Ok(buf)
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

pub fn run(args: &BuildArgs, quiet: bool) -> Result<(), CliError> {
    let spec = args.input.load()?;
    let dir = args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()));
    let mut st = Stages::new(quiet);
    let result = build(&spec, &dir, &mut st);
    st.finish();
    let summary = result?;
    println!("{summary}");
    Ok(())
}

/// Build everything for `spec` into `dir`; returns the stdout summary.
pub fn build(spec: &Spec, dir: &Path, st: &mut Stages) -> anyhow::Result<String> {
    let design = spec.design();
    let (lens, mold) = st.stage("building exact B-reps", || {
        rayon::join(|| array::lens_array_solid(&design.array), || array::mold_solid(&design))
    });
    // The builders are exact by construction; a failed self-check is a bug, reported, not a panic.
    let tol = design.check_tolerance();
    lens.check(tol).context("lens array B-rep self-check (a lensmold bug: please report it)")?;
    mold.check(tol).context("mold B-rep self-check (a lensmold bug: please report it)")?;

    let dev = spec.mesh().max_deviation;
    let (lens_mesh, mold_mesh) = st.stage("tessellating", || {
        rayon::join(|| tessellate::lens_array_mesh(&design.array, dev), || tessellate::mold_mesh(&design, dev))
    });
    let (lens_mesh, mold_mesh) =
        (lens_mesh.context("tessellating the lens array")?, mold_mesh.context("tessellating the mold")?);
    let fab = st.stage("aperture sheet, drawings, machining aids", || fabricate::prepare(spec))?;

    let ts = timestamp();
    let name = spec.name();
    let lens_name = format!("{name} lens array");
    let mold_name = format!("{name} mold");
    // Each job encodes one file and hashes it, all in parallel.
    let encoded: Vec<(&str, anyhow::Result<(String, Vec<u8>)>)> = st.stage("encoding and hashing files", || {
        let jobs: Vec<(&str, Box<dyn Fn() -> anyhow::Result<Vec<u8>> + Sync>)> = vec![
            (
                "lens-array.step",
                Box::new(|| {
                    encode(|w| {
                        write_step(&lens, &StepMeta { name: "lens-array", description: &lens_name, timestamp: &ts }, w)
                    })
                }),
            ),
            (
                "mold.step",
                Box::new(|| {
                    encode(|w| {
                        write_step(&mold, &StepMeta { name: "mold", description: &mold_name, timestamp: &ts }, w)
                    })
                }),
            ),
            ("lens-array.stl", Box::new(|| encode(|w| write_stl(&lens_mesh.mesh, w)))),
            ("mold.stl", Box::new(|| encode(|w| write_stl(&mold_mesh.mesh, w)))),
            (
                "mold.glb",
                Box::new(|| {
                    let opts = GlbOptions { name: mold_name.clone(), ..GlbOptions::default() };
                    encode(|w| write_glb(&mold_mesh.mesh, &opts, w))
                }),
            ),
        ];
        use rayon::prelude::*;
        let (mut encoded, fab_files): (Vec<_>, Vec<_>) = rayon::join(
            || jobs.par_iter().map(|(n, f)| (*n, f().map(|b| (sha256_hex(&b), b)))).collect(),
            || fab.encode(spec, &ts),
        );
        encoded.par_extend(fab_files.into_par_iter().map(|(n, b)| (n, Ok((sha256_hex(&b), b)))));
        encoded
    });
    let mut files = Vec::with_capacity(encoded.len());
    let mut blobs = Vec::with_capacity(encoded.len());
    for (n, r) in encoded {
        let (sha256, bytes) = r.with_context(|| format!("encoding {n}"))?;
        files.push(FileEntry { name: n.to_string(), bytes: bytes.len() as u64, sha256 });
        blobs.push((n, bytes));
    }

    let lens_report = part_report(&lens, array::lens_array_volume(&design.array), &lens_mesh);
    let mold_report = part_report(&mold, array::mold_volume(&design), &mold_mesh);
    let summary = format!(
        "built {name} into {}\n  lens array: {} spherical faces, volume {:.3} mm³, {} triangles (max deviation {:.4} mm)\n  mold:       block {:.1} x {:.1} x {:.1} mm, cavity scale {:.5}, volume {:.1} mm³, {} triangles (max deviation {:.4} mm)",
        dir.display(),
        lens_report.spherical_faces,
        lens_report.volume_mm3,
        lens_report.triangles,
        lens_report.measured_max_deviation_mm,
        array::mold_levels(&design).block[0],
        array::mold_levels(&design).block[1],
        array::mold_levels(&design).block[2],
        array::mold_levels(&design).cavity_scale,
        mold_report.volume_mm3,
        mold_report.triangles,
        mold_report.measured_max_deviation_mm,
    ) + &fab.summary(spec);
    let mut timings: Vec<(String, f64)> = st.timings.iter().map(|(n, d)| (n.clone(), ms(*d))).collect();
    // Stage (write + sync) every file, then the manifest with the staging time, then rename them all.
    let t_write = std::time::Instant::now();
    std::fs::create_dir_all(dir).with_context(|| format!("creating output folder {}", dir.display()))?;
    let mut staged = Staged::default();
    for (n, bytes) in &blobs {
        staged.stage(&dir.join(n), |w| w.write_all(bytes))?;
    }
    timings.push(("writing files".into(), ms(t_write.elapsed())));
    timings.push(("total".into(), ms(st.total())));
    let manifest = Manifest {
        lensmold_version: env!("CARGO_PKG_VERSION"),
        spec,
        files,
        lens_array: lens_report,
        mold: mold_report,
        mold_levels: LevelsReport::new(&array::mold_levels(&design), &array::mold_reliefs(&design)),
        aperture_sheet: fab.sheet_report(spec),
        fabrication: &fab.report,
        tessellator: "structured meridian-angle grid per cell, exact per-triangle deviation",
        timings_ms: timings,
    };
    let json = serde_json::to_vec_pretty(&manifest).context("serialising build.json")?;
    staged.stage(&dir.join("build.json"), |w| w.write_all(&json))?;
    staged.commit()?;
    Ok(summary)
}

fn ms(d: Duration) -> f64 {
    (d.as_secs_f64() * 1e6).round() / 1e3
}
