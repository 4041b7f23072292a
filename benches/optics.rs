//! Optics speed: ray-lens-aperture traces per second (one ray through a front patch, the base, the
//! aperture sheet or hole and the detector, neighbours included) on the PSF workload, for the flat
//! lens, the bent lens with its fitted sphere (the SIMD column filter) and with the exact mapped front
//! (Newton), and the exact front of the FEM fields the check traces (the unit cell and the strip's
//! outermost lens, whose lean leaves gaps between its patches), through the filter and with it off
//! (`-f64`); the same flat workload traced ray by ray in f64 (`trace_fast`, the reference the filter
//! agrees with ray for ray), and the cost of `FOV_sim` per accuracy target.
//!
//! `cargo bench --bench optics` (criterion prints elements/s = rays/s; both cores via rayon).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::Analytic;
use lensmold::mechanics::fem::{FemCell, FemOptions, FemStrip};
use lensmold::mechanics::{DeformationModel, NeoHookean};
use lensmold::optics::column::{Column, Light, Tally};
use lensmold::optics::psf::{self, FovOptions, ScanAxis, Scene};
use lensmold::optics::{Aperture, Fate, FrontModel, LensSystem, Ray};

fn systems() -> Vec<(&'static str, LensSystem)> {
    let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
    let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
    let d = Analytic.deform(&cell, 0.085 / 23.0).unwrap();
    vec![
        ("flat", LensSystem::flat(cell, 1.41, ap, 1).unwrap()),
        ("bent-0.085-fitted", LensSystem::deformed(cell, 1.41, ap, &d, FrontModel::FittedSphere, 1).unwrap()),
        ("bent-0.085-exact", LensSystem::deformed(cell, 1.41, ap, &d, FrontModel::Exact, 1).unwrap()),
    ]
}

fn fem_exact_systems() -> Vec<(&'static str, LensSystem)> {
    let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
    let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
    let silicone = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
    let kappa = 0.085 / 23.0;
    let opts = FemOptions::for_accuracy(1e-4);
    let unit = FemCell::new(silicone, opts).deform(&cell, kappa).unwrap();
    let edge = FemStrip::new(silicone, opts, 33).solve(&cell, kappa).unwrap().lens(&cell, 0).unwrap().deformed;
    let unit = LensSystem::deformed(cell, 1.41, ap, &unit, FrontModel::Exact, 1).unwrap();
    let edge = LensSystem::deformed(cell, 1.41, ap, &edge, FrontModel::Exact, 1).unwrap();
    // `-f64`: the same fronts with the filter off, every ray through the f64 tracer (the fates the
    // filter reproduces ray for ray): the speed-up the exact front's f32 filter buys.
    vec![
        ("fem-unit-0.085-exact", unit.clone()),
        ("fem-unit-0.085-exact-f64", unit.with_filter(false)),
        ("fem-edge-0.085-exact", edge.clone()),
        ("fem-edge-0.085-exact-f64", edge.with_filter(false)),
    ]
}

fn rays_per_second(c: &mut Criterion) {
    let mut g = c.benchmark_group("trace");
    g.sample_size(10);
    // The PSF workload: 16 scene angles across the main lobe, 256² rays in the centre tile each.
    let coords: Vec<f64> = (0..16).map(|i| (-0.8 + 0.1 * i as f64).to_radians()).collect();
    for (name, sys) in systems() {
        let n = if name.ends_with("exact") { 128 } else { 256 };
        let rays = coords.len() as u64 * psf::rays_per_coord(&sys, n);
        g.throughput(Throughput::Elements(rays));
        g.bench_function(BenchmarkId::new("psf-scan", name), |b| {
            b.iter(|| psf::scan(&sys, Scene::Infinite, ScanAxis::Bending, &coords, n, 1))
        });
    }
    // The FEM exact fronts of the default check at κT 0.085 (paper silicone, mesh of accuracy 1e-4, a
    // 33-lens strip), on the PSF workload of the finite scene the check uses (120 mm).
    for (name, sys) in fem_exact_systems() {
        let arcs: Vec<f64> = (0..16).map(|i| -6.0 + 0.8 * i as f64).collect();
        let arcs: Vec<f64> = if name.contains("edge") { arcs.iter().map(|a| a + 10.0).collect() } else { arcs };
        g.throughput(Throughput::Elements(arcs.len() as u64 * psf::rays_per_coord(&sys, 64)));
        g.bench_function(BenchmarkId::new("psf-scan", name), |b| {
            b.iter(|| psf::scan(&sys, Scene::Finite(120.0), ScanAxis::Bending, &arcs, 64, 1))
        });
    }
    // A finite scene (point sources 122 mm above the base, the distance at which FOV_sim tracks
    // FOV_des): the PSF coordinate is the scene arc, 16 arcs across the main lobe.
    let (_, bent) = systems().remove(1);
    let arcs: Vec<f64> = (0..16).map(|i| -1.6 + 0.2 * i as f64).collect();
    g.throughput(Throughput::Elements(arcs.len() as u64 * psf::rays_per_coord(&bent, 256)));
    g.bench_function(BenchmarkId::new("psf-scan", "bent-0.085-fitted-z122"), |b| {
        b.iter(|| psf::scan(&bent, Scene::Finite(122.0), ScanAxis::Bending, &arcs, 256, 1))
    });
    // The reference: the same strata of the flat lens, one `trace_fast` call per ray.
    let (_, flat) = systems().remove(0);
    let z0 = flat.z_top() + 0.01;
    let d = psf::plane_wave_dir(0.2f64.to_radians(), 0.0);
    let m = 256u32;
    g.throughput(Throughput::Elements(m as u64 * m as u64));
    g.bench_function(BenchmarkId::new("f64-per-ray", "flat"), |b| {
        b.iter(|| {
            let mut detected = 0u64;
            for a in 0..m {
                let col = Column { key: 9, a, m, x0: -3.5, dx: 7.0 / m as f64, y0: -3.5, dy: 7.0 / m as f64 };
                for s in 0..m {
                    detected +=
                        (flat.trace_fast(Ray { origin: col.origin(s, z0), dir: d }).fate == Fate::Detected) as u64;
                }
            }
            detected
        })
    });
    g.bench_function(BenchmarkId::new("column-filter", "flat"), |b| {
        let plan = flat.column_plan(Light::Parallel(d), z0);
        b.iter(|| {
            let mut t = Tally::default();
            for a in 0..m {
                flat.trace_column(
                    &plan,
                    &Column { key: 9, a, m, x0: -3.5, dx: 7.0 / m as f64, y0: -3.5, dy: 7.0 / m as f64 },
                    &mut t,
                );
            }
            t.centre
        })
    });
    g.finish();
}

fn fov_sim_cost(c: &mut Criterion) {
    let mut g = c.benchmark_group("fov_sim");
    g.sample_size(10);
    let (_, flat) = systems().remove(0);
    for tol in [1e-2, 3e-3, 1e-3] {
        g.bench_function(BenchmarkId::new("flat", format!("{tol:.0e}")), |b| {
            b.iter(|| psf::fov_sim(&flat, &FovOptions { rel_tol: tol, ..FovOptions::default() }).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, rays_per_second, fov_sim_cost);
criterion_main!(benches);
