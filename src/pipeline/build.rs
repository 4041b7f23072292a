//! `lensmold build` as a library function: spec → the exact B-reps of the lens array, the mold and the
//! aperture sheet → their meshes, the sheet's cut and drill files, the mold's shop drawing and
//! `fabrication.md` → every file encoded and hashed, with `build.json`'s figures ([`Manifest`]).
//! The fabrication part (plate, drawings, machining aids) lives here too: it shares the stages, the
//! one parallel encoding pass and the manifest with the solids.
//!
//! Nothing is written: the caller gets the files in the order `build.json` lists them and writes them
//! (the CLI atomically, with `build.json` serialized by [`crate::report::build::to_json`] last).

use std::borrow::Cow;
use std::io;

use rayon::prelude::*;
use sha2::{Digest, Sha256};

use crate::export::drawing::Drawing;
use crate::export::dxf::write_dxf;
use crate::export::excellon::write_excellon;
use crate::export::gltf::{write_glb, GlbError, GlbOptions};
use crate::export::step::{write_step, StepMeta};
use crate::export::stl::write_stl;
use crate::export::svg::write_svg;
use crate::fabrication::cam::gcode::{write_gcode, Header};
use crate::fabrication::cam::{self, Toolpaths};
use crate::fabrication::machining;
use crate::fabrication::{sheet, shop, Job};
use crate::geometry::aperture::{self, sheet_layout, PlateMeshError};
use crate::geometry::array::{self, MoldLevels, Reliefs};
use crate::geometry::brep::{BrepError, Solid};
use crate::geometry::tessellate::{self, TessError, Tessellation};
use crate::report::build::{FileEntry, LevelsReport, Manifest, PartReport, SheetReport};
use crate::report::fabrication::Fabrication;
use crate::report::fabrication_md::{write_fabrication_md, PlateMeshFigures};
use crate::report::machining::MachiningReport;
use crate::report::setup_md::write_setup_md;
use crate::run::{OutputFile, Progress, Timings};
use crate::spec::Spec;

/// How a build runs, besides its spec.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BuildOptions {
    /// Time stamp of the STEP headers, seconds since 1970-01-01 UTC. The CLI passes
    /// `SOURCE_DATE_EPOCH` (the reproducible-builds convention); the default, 0, keeps every byte a
    /// function of the spec alone.
    pub timestamp_secs: i64,
}

/// What a build computes before encoding: the exact solids, their meshes and the drawings.
#[derive(Debug, Clone)]
pub struct Parts {
    pub lens: Solid,
    pub mold: Solid,
    pub plate: Solid,
    pub lens_mesh: Tessellation,
    pub mold_mesh: Tessellation,
    pub plate_mesh: Tessellation,
    /// The aperture sheet's cut file (DXF and SVG).
    pub sheet_drawing: Drawing,
    /// The mold's shop drawing (DXF and SVG).
    pub shop_drawing: Drawing,
}

/// A finished build of one spec.
#[derive(Debug, Clone)]
pub struct Build<'s> {
    pub parts: Parts,
    /// `build.json` less its timings; [`Manifest::summary`] is the stdout summary.
    pub manifest: Manifest<'s>,
    /// Every output file but `build.json`, in the order `manifest.files` lists them.
    pub files: Vec<OutputFile>,
    /// Wall-clock per stage; a caller that adds stages of its own (writing the files) records them here.
    pub timings: Timings,
}

/// Why a build failed. The self-checks guard builders that are exact by construction, so those
/// failures are lensmold bugs, reported with their cause rather than as a panic.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("{part} B-rep self-check (a lensmold bug: please report it)")]
    SelfCheck { part: &'static str, source: BrepError },
    #[error("tessellating the {part}")]
    Tessellation { part: &'static str, source: TessError },
    #[error("tessellating the aperture sheet")]
    PlateMesh(#[source] PlateMeshError),
    #[error("encoding {file}")]
    Encoding { file: &'static str, source: EncodeError },
}

/// Why a writer refused a part. Writing into memory cannot fail, so this is the writer's own refusal
/// (e.g. a mesh glTF cannot hold).
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    #[error(transparent)]
    Io(#[from] io::Error),
    #[error(transparent)]
    Glb(#[from] GlbError),
}

/// Build everything for `spec`: the independent stages run in parallel (the two solids, the two
/// meshes, then every file's encoding and hash).
pub fn build<'s>(spec: &'s Spec, options: &BuildOptions, progress: &mut dyn Progress) -> Result<Build<'s>, BuildError> {
    let mut timings = Timings::default();
    let job = spec.job();
    let design = job.design;
    let (lens, mold) = timings.stage(progress, "building exact B-reps", || {
        rayon::join(|| array::lens_array_solid(&design.array), || array::mold_solid(&design))
    });
    let tol = design.check_tolerance();
    lens.check(tol).map_err(|source| BuildError::SelfCheck { part: "lens array", source })?;
    mold.check(tol).map_err(|source| BuildError::SelfCheck { part: "mold", source })?;

    let dev = spec.mesh().max_deviation;
    let (lens_mesh, mold_mesh) = timings.stage(progress, "tessellating", || {
        rayon::join(|| tessellate::lens_array_mesh(&design.array, dev), || tessellate::mold_mesh(&design, dev))
    });
    let lens_mesh = lens_mesh.map_err(|source| BuildError::Tessellation { part: "lens array", source })?;
    let mold_mesh = mold_mesh.map_err(|source| BuildError::Tessellation { part: "mold", source })?;
    let (plate, plate_mesh, fabrication, sheet_drawing, shop_drawing) =
        timings.stage(progress, "aperture sheet, drawings, machining aids", || {
            let plate = aperture::plate_solid(&design);
            plate.check(tol).map_err(|source| BuildError::SelfCheck { part: "aperture sheet", source })?;
            let plate_mesh = aperture::plate_mesh(&design, dev).map_err(BuildError::PlateMesh)?;
            let aids = machining::aids(&job);
            let sheet_drawing = sheet::aperture_sheet_drawing(&job);
            let shop_drawing = shop::shop_drawing(&job, &aids);
            let fabrication = Fabrication::from(&aids);
            Ok::<_, BuildError>((plate, plate_mesh, fabrication, sheet_drawing, shop_drawing))
        })?;
    // No ball fits: no programs (fabrication.md's `no-ball-fits` warning says why).
    let planned = timings.stage(progress, "toolpaths", || Toolpaths::plan(&job).ok());
    // The programs are encoded here, not in the parallel pass below: setup.md and build.json give
    // their line counts. Their path lengths and cycle times beside them: the finishing program is one
    // job of each, so the two keep both cores busy.
    type Encoded = Vec<(&'static str, Vec<u8>)>;
    let (programs, lines, times): (Encoded, Vec<usize>, Vec<(f64, f64)>) =
        timings.stage(progress, "encoding G-code, path lengths and cycle times", || {
            let Some(planned) = &planned else { return (Vec::new(), Vec::new(), Vec::new()) };
            let title = format!("lensmold {}: {} mold", env!("CARGO_PKG_VERSION"), spec.name());
            let header = Header { title: &title, safe_z: cam::safe_z(&planned.cavity, &planned.config) };
            let (programs, times): (Encoded, _) = rayon::join(
                || {
                    planned
                        .programs
                        .par_iter()
                        .map(|p| {
                            let mut buf = Vec::new();
                            write_gcode(p, &header, &mut buf).expect("writing into memory cannot fail");
                            (p.file, buf)
                        })
                        .collect()
                },
                || {
                    let machine = &planned.config.machine;
                    planned.programs.par_iter().map(|p| (p.path_length(), p.cycle_time(machine))).collect()
                },
            );
            let lines = programs.par_iter().map(|(_, b)| b.iter().filter(|&&c| c == b'\n').count()).collect();
            (programs, lines, times)
        });
    let machined = timings.stage(progress, "cutting simulation", || planned.map(Toolpaths::cut));
    let machining = machined
        .as_ref()
        .map(|m| MachiningReport::new(m, spec.mold().trim_rings, spec.mold().tolerance, &lines, &times));
    // The setup sheet and the residual map are all the files need of the programs' paths and their
    // simulated height field: encoded here, so both are freed before the other files are encoded (the
    // build's memory peak), and kept beside the programs' bytes.
    let mut encoded_before = programs;
    timings.stage(progress, "setup sheet and residual map", || -> Result<(), BuildError> {
        let (Some(m), Some(report)) = (machined, &machining) else { return Ok(()) };
        let (setup, map) = rayon::join(
            || encode(|w| write_setup_md(spec, &m.config, &m.programs, report, w)),
            || encode(|w| m.residual_png(spec.mold().tolerance).map(|png| w.extend_from_slice(&png))),
        );
        for (file, bytes) in [("setup.md", setup), (cam::RESIDUAL_IMAGE, map)] {
            let bytes = bytes.map_err(|source| BuildError::Encoding { file, source })?;
            encoded_before.push((file, bytes.into_owned()));
        }
        Ok(())
    })?;
    let parts = Parts { lens, mold, plate, lens_mesh, mold_mesh, plate_mesh, sheet_drawing, shop_drawing };

    let encoded: Vec<(&'static str, Hashed)> = {
        let jobs = encoders(spec, options, &parts, &fabrication, &encoded_before);
        let encoded = timings
            .steps(progress, "encoding and hashing files", jobs.len() as u64, |progress| encode_all(&jobs, progress));
        // The programs, the setup sheet and the residual map were encoded before (their bytes are only
        // hashed here): they move in below.
        let owned = |bytes: Cow<'_, [u8]>| match bytes {
            Cow::Owned(bytes) => Some(bytes),
            Cow::Borrowed(_) => None,
        };
        encoded.into_iter().map(|(file, r)| (file, r.map(|(sha, bytes)| (sha, owned(bytes))))).collect()
    };
    let mut encoded_before: std::collections::HashMap<&str, Vec<u8>> = encoded_before.into_iter().collect();
    let mut entries = Vec::with_capacity(encoded.len());
    let mut files = Vec::with_capacity(encoded.len());
    for (file, result) in encoded {
        let (sha256, bytes) = result.map_err(|source| BuildError::Encoding { file, source })?;
        let bytes =
            bytes.unwrap_or_else(|| encoded_before.remove(file).expect("a file not encoded here was encoded before"));
        entries.push(FileEntry { name: file.to_string(), bytes: bytes.len() as u64, sha256 });
        files.push(OutputFile::new(file, bytes));
    }

    let manifest = Manifest {
        lensmold_version: env!("CARGO_PKG_VERSION"),
        spec,
        files: entries,
        lens_array: part_report(&parts.lens, array::lens_array_volume(&design.array), &parts.lens_mesh),
        mold: part_report(&parts.mold, array::mold_volume(&design), &parts.mold_mesh),
        mold_levels: levels_report(&array::mold_levels(&design), &array::mold_reliefs(&design)),
        aperture_sheet: sheet_report(&job, &parts.plate, &parts.plate_mesh),
        fabrication,
        machining,
        tessellator: "structured meridian-angle grid per cell, exact per-triangle deviation",
    };
    Ok(Build { parts, manifest, files, timings })
}

/// Encodes one file into memory (or lends the bytes of one encoded before).
type Encoder<'a> = Box<dyn Fn() -> Result<Cow<'a, [u8]>, EncodeError> + Sync + 'a>;

/// A file's hash and its bytes (`None`: a program's, encoded before), or why its writer refused.
type Hashed = Result<(String, Option<Vec<u8>>), EncodeError>;

/// A file's encoding and its hash, or why its writer refused.
type Encoded<'a> = Result<(String, Cow<'a, [u8]>), EncodeError>;

/// Runs every job in parallel while this thread tells `progress` of each file as it is done: the jobs
/// run from a scoped thread and report over a channel, because a [`Progress`] need not be `Sync`.
/// Called from inside a rayon pool (builds run in parallel, e.g. one per Monte Carlo sample) this
/// thread must not block on the channel — every worker waiting so would leave none to run the jobs —
/// so the jobs run here and the files are reported when all are done.
fn encode_all<'a>(
    jobs: &[(&'static str, Encoder<'a>)],
    progress: &mut dyn Progress,
) -> Vec<(&'static str, Encoded<'a>)> {
    let encode = |done: &(dyn Fn(&'static str) + Sync)| {
        jobs.par_iter()
            .map(|(name, job)| {
                let encoded = job().map(|bytes| (sha256_hex(&bytes), bytes));
                done(name);
                (*name, encoded)
            })
            .collect::<Vec<_>>()
    };
    let step = |progress: &mut dyn Progress, name: &str| progress.step(&format!("{name} done"));
    if rayon::current_thread_index().is_some() {
        let encoded = encode(&|_| {});
        for (name, _) in &encoded {
            step(progress, name);
        }
        return encoded;
    }
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::scope(|s| {
        // The receiver below outlives the worker: a send cannot fail.
        let worker = s.spawn(move || {
            encode(&move |name| {
                let _ = done.send(name);
            })
        });
        // Ends when the worker drops `done`: every job finished (or one panicked).
        for name in finished {
            step(progress, name);
        }
        worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })
}

/// Every output file but `build.json`, in the order `build.json` lists them, as jobs to run in parallel.
fn encoders<'a>(
    spec: &'a Spec,
    options: &BuildOptions,
    parts: &'a Parts,
    fabrication: &'a Fabrication,
    encoded_before: &'a [(&'static str, Vec<u8>)],
) -> Vec<(&'static str, Encoder<'a>)> {
    let timestamp = step_timestamp(options.timestamp_secs);
    let name = spec.name();
    let step = move |solid: &'a Solid, file_stem: &'static str, description: String| -> Encoder<'a> {
        let timestamp = timestamp.clone();
        Box::new(move || {
            encode(|w| {
                write_step(solid, &StepMeta { name: file_stem, description: &description, timestamp: &timestamp }, w)
            })
        })
    };
    let layout = sheet_layout(&spec.design());
    let drill_comment = format!(
        "lensmold {}: {name} aperture sheet, {} holes of finished diameter {} mm (mm, lens-array frame)",
        env!("CARGO_PKG_VERSION"),
        layout.centres.len(),
        spec.aperture().hole_diameter
    );
    let figures = PlateMeshFigures {
        segments_per_hole: parts.plate_mesh.divisions,
        measured_deviation_mm: parts.plate_mesh.measured_deviation,
    };
    let glb = GlbOptions { name: format!("{name} mold"), ..GlbOptions::default() };
    let mut jobs: Vec<(&'static str, Encoder<'a>)> = vec![
        ("lens-array.step", step(&parts.lens, "lens-array", format!("{name} lens array"))),
        ("mold.step", step(&parts.mold, "mold", format!("{name} mold"))),
        ("lens-array.stl", Box::new(move || encode(|w| write_stl(&parts.lens_mesh.mesh, w)))),
        ("mold.stl", Box::new(move || encode(|w| write_stl(&parts.mold_mesh.mesh, w)))),
        ("mold.glb", Box::new(move || encode(|w| write_glb(&parts.mold_mesh.mesh, &glb, w)))),
        ("aperture-sheet.step", step(&parts.plate, "aperture-sheet", format!("{name} aperture sheet"))),
        ("aperture-sheet.stl", Box::new(move || encode(|w| write_stl(&parts.plate_mesh.mesh, w)))),
        ("aperture-sheet.dxf", Box::new(move || encode(|w| write_dxf(&parts.sheet_drawing, w)))),
        ("aperture-sheet.svg", Box::new(move || encode(|w| write_svg(&parts.sheet_drawing, w)))),
        (
            "aperture-sheet.drl",
            Box::new(move || {
                encode(|w| {
                    let (cols, diameter) = (spec.array().cols as usize, spec.aperture().hole_diameter);
                    write_excellon(&layout.centres, cols, diameter, &drill_comment, w)
                })
            }),
        ),
        ("mold-drawing.dxf", Box::new(move || encode(|w| write_dxf(&parts.shop_drawing, w)))),
        ("mold-drawing.svg", Box::new(move || encode(|w| write_svg(&parts.shop_drawing, w)))),
        ("fabrication.md", Box::new(move || encode(|w| write_fabrication_md(spec, fabrication, figures, w)))),
    ];
    // The programs, then setup.md and the residual map (encoded with the paths at hand).
    for (file, bytes) in encoded_before {
        jobs.push((file, Box::new(move || Ok(Cow::Borrowed(bytes.as_slice())))));
    }
    jobs
}

fn encode<'a, E: Into<EncodeError>>(
    f: impl FnOnce(&mut Vec<u8>) -> Result<(), E>,
) -> Result<Cow<'a, [u8]>, EncodeError> {
    let mut buf = Vec::new();
    f(&mut buf).map_err(Into::into)?;
    Ok(Cow::Owned(buf))
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// STEP header time stamp (`YYYY-MM-DDThh:mm:ss`, UTC) of `secs` since 1970-01-01.
fn step_timestamp(secs: i64) -> String {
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

fn levels_report(lv: &MoldLevels, rel: &Reliefs) -> LevelsReport {
    LevelsReport {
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

fn sheet_report(job: &Job, plate: &Solid, mesh: &Tessellation) -> SheetReport {
    let (lo, hi) = mesh.mesh.bounds().unwrap_or_default();
    let design = &job.design;
    SheetReport {
        volume_mm3: aperture::plate_volume(design),
        holes: sheet_layout(design).centres.len(),
        hole_diameter_mm: design.sheet.hole_diameter,
        drawn_hole_diameter_mm: sheet::drawn_hole_diameter(&design.sheet, job.kerf),
        kerf_mm: job.kerf,
        faces: plate.faces.len(),
        cylindrical_faces: aperture::cylinder_faces(plate),
        edges: plate.edges.len(),
        triangles: mesh.mesh.triangles.len(),
        segments_per_hole: mesh.divisions,
        measured_max_deviation_mm: mesh.measured_deviation,
        mesh_volume_mm3: mesh.mesh.volume(),
        bounds_min: lo.to_array(),
        bounds_max: hi.to_array(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Silent;

    #[test]
    fn step_timestamps_are_civil_utc_dates() {
        assert_eq!(step_timestamp(0), "1970-01-01T00:00:00");
        assert_eq!(step_timestamp(-1), "1969-12-31T23:59:59");
        // A leap day in a year divisible by 400, and the day after it.
        assert_eq!(step_timestamp(951_782_400), "2000-02-29T00:00:00");
        assert_eq!(step_timestamp(951_868_799), "2000-02-29T23:59:59");
        assert_eq!(step_timestamp(951_868_800), "2000-03-01T00:00:00");
        // 2100 is not a leap year.
        assert_eq!(step_timestamp(4_107_542_400), "2100-03-01T00:00:00");
    }

    /// The encoding stage is counted: one step per file, each named once, whatever order the
    /// parallel jobs finish in; the stages before it have no count.
    #[test]
    fn encoding_reports_one_step_per_file() {
        let spec = Spec::from_toml(
            "name = \"t\"\n[array]\nrows = 2\ncols = 2\npitch = 7\nlens_radius = 7.5\nthickness = 23\n",
        )
        .unwrap();
        let mut progress = crate::run::Recorded::default();
        let b = build(&spec, &BuildOptions::default(), &mut progress).unwrap();
        let (last, uncounted) = progress.stages.split_last().unwrap();
        assert!(uncounted.iter().all(|(_, steps, done)| steps.is_none() && done.is_empty()), "{uncounted:?}");
        let (name, steps, done) = last;
        assert_eq!((name.as_str(), *steps), ("encoding and hashing files", Some(b.files.len() as u64)));
        let mut done = done.clone();
        done.sort();
        let mut want: Vec<String> = b.files.iter().map(|f| format!("{} done", f.name)).collect();
        want.sort();
        assert_eq!(done, want);

        // From inside a rayon pool (parallel builds) the files are encoded in place: the same bytes,
        // every file still reported.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let mut in_pool = crate::run::Recorded::default();
        let c = pool.install(|| build(&spec, &BuildOptions::default(), &mut in_pool)).unwrap();
        assert_eq!(c.files, b.files);
        let (_, steps, mut done) = in_pool.stages.pop().unwrap();
        done.sort();
        assert_eq!((steps, done), (Some(want.len() as u64), want));
    }

    #[test]
    fn files_match_the_manifest_in_order_and_the_time_stamp_is_the_option() {
        let spec = Spec::from_toml(
            "name = \"t\"\n[array]\nrows = 2\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n",
        )
        .unwrap();
        let options = BuildOptions { timestamp_secs: 1_700_000_000 };
        let b = build(&spec, &options, &mut Silent).unwrap();
        let names: Vec<&str> = b.files.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "lens-array.step",
                "mold.step",
                "lens-array.stl",
                "mold.stl",
                "mold.glb",
                "aperture-sheet.step",
                "aperture-sheet.stl",
                "aperture-sheet.dxf",
                "aperture-sheet.svg",
                "aperture-sheet.drl",
                "mold-drawing.dxf",
                "mold-drawing.svg",
                "fabrication.md",
                "mold-1-rough.ngc",
                "mold-2-dimples.ngc",
                "mold-3-walls.ngc",
                "mold-4-finish.ngc",
                "setup.md",
                "machining-residual.png"
            ]
        );
        assert_eq!(b.manifest.files.len(), b.files.len());
        for (entry, file) in b.manifest.files.iter().zip(&b.files) {
            assert_eq!(entry.name, file.name);
            assert_eq!(entry.bytes, file.bytes.len() as u64, "{}", file.name);
            assert_eq!(entry.sha256, sha256_hex(&file.bytes), "{}", file.name);
        }
        for step in ["lens-array.step", "mold.step", "aperture-sheet.step"] {
            let text = String::from_utf8(b.files.iter().find(|f| f.name == step).unwrap().bytes.clone()).unwrap();
            assert!(text.contains("'2023-11-14T22:13:20'"), "{step}: {}", &text[..400]);
        }
        let stages: Vec<&str> = b.timings.stages.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            stages,
            [
                "building exact B-reps",
                "tessellating",
                "aperture sheet, drawings, machining aids",
                "toolpaths",
                "encoding G-code, path lengths and cycle times",
                "cutting simulation",
                "setup sheet and residual map",
                "encoding and hashing files"
            ]
        );
    }
}
