//! Speed of the mold's toolpaths and cutting simulation, parameterized by the simulation resolution.
//!
//! `cargo bench --bench cam` measures
//! - `cam/programs`: the four programs of the embedded 33x33 spec (exact drop-cutter rasters included);
//! - `cam/simulate/<Δ>`: the height-field simulation of those programs at node spacing Δ, the default
//!   (half the scallop budget as the stated error) and twice and four times coarser.
//!
//! Before timing, it prints the accuracy side: per spacing the stated error and the measured max gouge
//! and max/RMS residual (the residuals must converge as Δ falls, the error bound shrinks ~Δ), and per
//! program the path length, G-code lines and cycle time.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lensmold::export::gcode::{write_gcode, Header};
use lensmold::fabrication::cam::cavity::Cavity;
use lensmold::fabrication::cam::{programs, simulate, CamConfig};
use lensmold::spec::Spec;

fn bench_cam(c: &mut Criterion) {
    let spec = Spec::default_spec();
    let cfg = CamConfig::from_spec(&spec).unwrap();
    let cavity = Cavity::new(&spec.design());
    let progs = programs(&spec).unwrap();
    for p in &progs {
        let mut buf = Vec::new();
        write_gcode(p, &Header { title: "bench", safe_z: 41.0 }, &mut buf).unwrap();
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
    g.bench_function("programs", |b| b.iter(|| programs(&spec).unwrap()));
    for &d in &spacings {
        g.bench_with_input(BenchmarkId::new("simulate", format!("{d:.4}")), &d, |b, &d| {
            b.iter(|| simulate::simulate(&cavity, &cfg, &progs, d))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_cam);
criterion_main!(benches);
