//! Speed and accuracy of the build, parameterized by the mesh deviation bound.
//!
//! `cargo bench --bench build` measures
//! - `build/default`: the whole build of the embedded 33x33 spec at `max_deviation` 0.005 mm, as
//!   `lensmold::pipeline::build` runs it (B-reps, meshes, drawings, every file encoded and hashed); the
//!   CLI's atomic writes to disk are not part of it;
//! - `tessellate/lensmold/<dev>`: our structured tessellator on the full array over a sweep of bounds;
//! - `tessellate/truck/<tol>`: truck-meshalgo on a 3x3 array read back from our STEP, for the
//!   speed/accuracy comparison (its `tol` is not a deviation bound, so the measured one is printed).
//!
//! Before timing, it prints the accuracy side of the chart: requested bound, measured deviation,
//! triangles; and it draws cost against measured deviation for both tessellators into
//! `target/criterion/charts/tessellation.svg` (with the JSON it is drawn from).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lensmold::geometry::array::{lens_array_solid, lens_field};
use lensmold::geometry::tessellate::{lens_array_mesh, triangle_sphere_deviation};
use lensmold::pipeline::build::{build, BuildOptions};
use lensmold::run::Silent;
use lensmold::spec::Spec;

fn bench_build(c: &mut Criterion) {
    let spec = Spec::default_spec();
    let options = BuildOptions::default();
    let mut g = c.benchmark_group("build");
    g.sample_size(10);
    g.bench_function("default", |b| b.iter(|| build(&spec, &options, &mut Silent).unwrap()));
    g.finish();
    let timings = build(&spec, &options, &mut Silent).unwrap().timings;
    println!("stage breakdown of one default build:");
    for s in &timings.stages {
        let cpu = s.cpu.map_or("?".to_string(), |c| format!("{:.1}", c.as_secs_f64() * 1e3));
        println!("  {:<40} {:8.1} ms wall, {cpu:>8} ms CPU", s.name, s.wall.as_secs_f64() * 1e3);
    }
    println!("  {:<24} {:8.1} ms", "total", timings.total().as_secs_f64() * 1e3);
}

fn bench_tessellate(c: &mut Criterion) {
    let array = Spec::default_spec().design().array;
    let mut g = c.benchmark_group("tessellate/lensmold");
    g.sample_size(10);
    println!("lensmold tessellator, 33x33 lens array:\n  bound_mm  measured_mm  divisions  triangles");
    for dev in [0.05, 0.02, 0.01, 0.005, 0.002, 0.001] {
        let t = lens_array_mesh(&array, dev).unwrap();
        println!("  {dev:<8}  {:<11.6}  {:<9}  {}", t.measured_deviation, t.divisions, t.mesh.triangles.len());
        g.bench_with_input(BenchmarkId::from_parameter(dev), &dev, |b, &dev| {
            b.iter(|| lens_array_mesh(&array, dev).unwrap())
        });
    }
    g.finish();
}

/// truck-meshalgo on a 3x3 array: read our STEP back with truck-stepio, triangulate, and measure the
/// real deviation of every triangle from its cell's sphere (planar faces have none).
fn bench_truck(c: &mut Criterion) {
    use truck_meshalgo::prelude::*;
    let spec = "[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";
    let array = Spec::from_toml(spec).unwrap().design().array;
    let mut buf = Vec::new();
    let meta = lensmold::export::step::StepMeta { name: "b", description: "b", timestamp: "1970-01-01T00:00:00" };
    lensmold::export::step::write_step(&lens_array_solid(&array), &meta, &mut buf).unwrap();
    let table = truck_stepio::r#in::Table::from_step(std::str::from_utf8(&buf).unwrap()).unwrap();
    let cshell = table.to_compressed_shell(table.shell.values().next().unwrap()).unwrap();
    let field = lens_field(&array);
    let mut chart = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut g = c.benchmark_group("tessellate/truck");
    g.sample_size(10);
    println!("3x3 lens array: truck-meshalgo vs lensmold\n  tool      param     measured_mm  triangles");
    for tol in [0.02, 0.01, 0.005, 0.0025] {
        let poly = cshell.triangulation(tol).to_polygon();
        let pos = poly.positions();
        let mut worst = 0.0f64;
        let mut tris = 0usize;
        for tri in poly.faces().triangle_iter() {
            tris += 1;
            let [a, b, cc] =
                [tri[0].pos, tri[1].pos, tri[2].pos].map(|i| glam::DVec3::new(pos[i].x, pos[i].y, pos[i].z));
            let m = (a + b + cc) / 3.0;
            // Only triangles of the caps (planar walls and base are exact).
            if m.z < field.corner_z() - 1e-6
                || m.x.abs() < 1e-9
                || m.y.abs() < 1e-9
                || (m.x - 21.0).abs() < 1e-9
                || (m.y - 21.0).abs() < 1e-9
            {
                continue;
            }
            let (i, j) = (((m.x / 7.0) as u32).min(2), ((m.y / 7.0) as u32).min(2));
            worst = worst.max(triangle_sphere_deviation(a, b, cc, field.centre(i, j), 7.5));
        }
        println!("  truck     tol {tol:<6}  {worst:<11.6}  {tris}");
        chart.0.push(worst);
        chart.1.push(median_ms(|| drop(cshell.triangulation(tol))));
        g.bench_with_input(BenchmarkId::from_parameter(tol), &tol, |b, &tol| b.iter(|| cshell.triangulation(tol)));
    }
    for dev in [0.02, 0.01, 0.005, 0.0025] {
        let t = lens_array_mesh(&array, dev).unwrap();
        println!("  lensmold  dev {dev:<6}  {:<11.6}  {}", t.measured_deviation, t.mesh.triangles.len());
        chart.2.push(t.measured_deviation);
        chart.3.push(median_ms(|| drop(lens_array_mesh(&array, dev).unwrap())));
        g.bench_with_input(BenchmarkId::new("lensmold", dev), &dev, |b, &dev| {
            b.iter(|| lens_array_mesh(&array, dev).unwrap())
        });
    }
    g.finish();
    use lensmold::report::plot::{LinePlot, Series, Style};
    let mut plot = LinePlot::new(
        "3x3 lens array: tessellation cost vs measured deviation",
        "measured max deviation (mm)",
        "time per tessellation (ms)",
    )
    .with(Series::new("truck-meshalgo", chart.0, chart.1, Style::LinePoints))
    .with(Series::new("lensmold structured grid", chart.2, chart.3, Style::LinePoints));
    plot.log_y = true;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/criterion/charts");
    std::fs::create_dir_all(&dir).unwrap();
    plot.write_svg(&mut std::fs::File::create(dir.join("tessellation.svg")).unwrap()).unwrap();
    plot.write_json(&mut std::fs::File::create(dir.join("tessellation.json")).unwrap()).unwrap();
    println!("chart: {}", dir.join("tessellation.svg").display());
}

/// Median wall time of 7 runs, in ms (for the chart; criterion's figures are the reference).
fn median_ms(mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..7)
        .map(|_| {
            let t0 = std::time::Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[3]
}

criterion_group!(benches, bench_build, bench_tessellate, bench_truck);
criterion_main!(benches);
