//! Speed of the mold's toolpaths, their G-code and their cutting simulation: one bench per machining
//! stage of `lensmold build` (the stages of `build.json`'s `timings_ms`), the simulation also per node
//! spacing.
//!
//! `cargo bench --bench cam` measures, on the embedded 33x33 spec (35x35 dimples with the trim ring):
//! - `cam/programs`: all four programs as the build plans them (in parallel), and each alone:
//!   `cam/program/rough`, `…/dimples`, `…/walls`, `…/finish` (the finishing raster's exact
//!   drop-cutter);
//! - `cam/gcode`: the four programs encoded (stage "encoding G-code");
//! - `cam/simulate/<Δ>`: the height-field simulation of those programs at node spacing Δ, the default
//!   (half the scallop budget as the stated error) and twice and four times coarser;
//! - `cam/chord_gouge`: the finishing raster's chord check, which runs beside the simulation
//!   (stage "cutting simulation" is `Toolpaths::cut`, both);
//! - `cam/cycle_times`: path lengths and cycle times of the four programs (stage "encoding G-code,
//!   path lengths and cycle times", beside the G-code).
//!
//! Before timing, it prints the accuracy side: per spacing the stated error and the measured max gouge
//! and max/RMS residual (the residuals must converge as Δ falls, the error bound shrinks ~Δ), and per
//! program the path length, G-code lines and cycle time.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lensmold::fabrication::cam::gcode::{write_gcode, Header};
use lensmold::fabrication::cam::{dimples, raster, rough, simulate, walls, Program, Toolpaths};
use lensmold::spec::Spec;

fn encode(progs: &[Program]) -> Vec<Vec<u8>> {
    progs
        .iter()
        .map(|p| {
            let mut buf = Vec::new();
            write_gcode(p, &Header { title: "bench", safe_z: 41.0 }, &mut buf).unwrap();
            buf
        })
        .collect()
}

fn bench_cam(c: &mut Criterion) {
    let spec = Spec::default_spec();
    let job = spec.job();
    let design = job.design;
    let Toolpaths { config: cfg, cavity, programs: progs } = Toolpaths::plan(&job).unwrap();
    for (p, buf) in progs.iter().zip(encode(&progs)) {
        let lines = buf.iter().filter(|&&b| b == b'\n').count();
        println!(
            "{:<18} path {:8.1} m  lines {lines:>7}  cycle {:6.1} min",
            p.file,
            p.path_length() / 1000.0,
            p.cycle_time(&cfg.machine) / 60.0
        );
    }
    let r_min = cfg.smallest_ball_radius();
    let default = simulate::spacing_for(cfg.scallop, r_min, simulate::scallop_slope(&cfg));
    let spacings = [4.0 * default, 2.0 * default, default];
    for &d in &spacings {
        let s = simulate::simulate(&cavity, &cfg, &progs, d);
        println!(
            "spacing {:.4} mm: error {:.5}  max gouge {:.5}  max residual {:.5} at ({:.2}, {:.2})  rms {:.5}",
            s.field.spacing,
            s.error,
            s.max_gouge,
            s.max_residual,
            s.max_residual_at.x,
            s.max_residual_at.y,
            s.rms_residual
        );
    }
    let mut g = c.benchmark_group("cam");
    g.sample_size(10);
    g.bench_function("programs", |b| b.iter(|| Toolpaths::plan(&job).unwrap()));
    g.bench_function("program/rough", |b| b.iter(|| rough::rough(&cavity, &cfg)));
    g.bench_function("program/dimples", |b| b.iter(|| dimples::dimples(&cavity, &cfg)));
    g.bench_function("program/walls", |b| b.iter(|| walls::walls(&cavity, &design, &cfg)));
    g.bench_function("program/finish", |b| b.iter(|| raster::finish(&cavity, &cfg)));
    g.bench_function("gcode", |b| b.iter(|| encode(&progs)));
    for &d in &spacings {
        g.bench_with_input(BenchmarkId::new("simulate", format!("{d:.4}")), &d, |b, &d| {
            b.iter(|| simulate::simulate(&cavity, &cfg, &progs, d))
        });
    }
    let finish = progs.iter().find(|p| p.operation == lensmold::fabrication::cam::Operation::Finish).unwrap();
    g.bench_function("chord_gouge", |b| b.iter(|| raster::max_chord_gouge(&cavity, finish)));
    g.bench_function("cycle_times", |b| {
        b.iter(|| progs.iter().map(|p| p.path_length() + p.cycle_time(&cfg.machine)).sum::<f64>())
    });
    g.finish();
}

criterion_group!(benches, bench_cam);
criterion_main!(benches);
