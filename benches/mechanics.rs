//! Mechanics: accuracy study and timings.
//!
//! Before timing, prints (stderr) the measurements the closing note and `FemOptions::for_accuracy`
//! rest on: the FEM flat slab against the 1-D finite-strain reference and Rivlin, the mesh convergence
//! of `R'` and `T'` of the paper's lens cell at `κT = 0.085` (observed order, Richardson reference,
//! the mesh that reaches 1e-4), appendix B against the converged FEM, and the strip's edge effect.
//! Then criterion times the analytic model, the unit cell at three accuracies and the 33-lens strip.
//!
//! `cargo bench --bench mechanics` (set `LENSMOLD_SKIP_STUDY=1` to time only).

use criterion::{criterion_group, Criterion};
use glam::DVec2;
use std::hint::black_box;
use std::time::Instant;

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::{r_prime_appendix_b, t_prime};
use lensmold::mechanics::fem::{fit_circle, Formulation};
use lensmold::mechanics::slab::solve_slab;
use lensmold::mechanics::{
    Analytic, BendingProblem, DeformationModel, FemOptions, NeoHookean, PlaneMap, RivlinFlexure,
};

const T: f64 = 23.0;
const KT: f64 = 0.085;

fn cell() -> LensCell {
    LensCell::new(7.0, 7.5, T).unwrap()
}

fn silicone(nu: f64) -> NeoHookean {
    NeoHookean::from_shore_a(5.0, nu).unwrap()
}

fn mesh(form: Formulation, n: usize) -> FemOptions {
    FemOptions { formulation: form, elements_x: n, elements_z: n, grading: 2.0, ..FemOptions::default() }
}

/// One unit-cell solve: R' through the apex (the tracer's), R' of the free fit, T', seconds, iterations.
#[derive(Clone, Copy)]
struct Run {
    r_apex: f64,
    r_free: f64,
    t: f64,
    secs: f64,
    its: usize,
}

fn unit(form: Formulation, n: usize, kt: f64) -> Run {
    let c = cell();
    let t0 = Instant::now();
    let s = BendingProblem::unit_cell(&c, silicone(0.49), mesh(form, n)).unwrap().solve(kt / T).unwrap();
    let l = s.lens(&c, 0).unwrap();
    Run {
        r_apex: l.deformed.r_prime,
        r_free: l.fit.radius,
        t: l.deformed.t_prime,
        secs: t0.elapsed().as_secs_f64(),
        its: s.stats.newton_iterations,
    }
}

fn study() {
    let c = cell();
    let k = KT / T;
    eprintln!("== flat slab: FEM vs the 1-D finite-strain reference (max |Δ| over top nodes, / T)");
    for nu in [0.49, 0.4999] {
        let m = silicone(nu);
        let reference = solve_slab(&m, T, k, 4000).unwrap();
        eprintln!(
            "ν = {nu}: 1-D t/T = {:.7}, Rivlin (incompressible) {:.7}",
            reference.t_prime() / T,
            t_prime(T, k) / T
        );
        for form in [Formulation::Q9, Formulation::Q9P1] {
            for n in [1, 2, 4] {
                let o = FemOptions {
                    formulation: form,
                    elements_x: n,
                    elements_z: 2 * n,
                    grading: 1.0,
                    ..FemOptions::default()
                };
                let s = BendingProblem::flat_slab(7.0, T, m, o).unwrap().solve(k).unwrap();
                let o_ = DVec2::new(0.0, -1.0 / k);
                let worst = s
                    .mesh()
                    .nodes
                    .iter()
                    .zip(s.positions())
                    .map(|(p0, p)| ((*p - o_).length() - 1.0 / k - reference.height(p0.y)).abs())
                    .fold(0.0f64, f64::max);
                eprintln!("  {:5} {n}x{}: {:.2e}", form.name(), 2 * n, worst / T);
            }
        }
    }

    eprintln!("== lens cell at κT = {KT}: mesh convergence (n×n elements, grading 2)");
    for form in [Formulation::Q9P1, Formulation::Q9] {
        let ns: &[usize] = if form == Formulation::Q9P1 { &[4, 6, 8, 12, 16, 24, 32, 64] } else { &[4, 8, 16, 32, 64] };
        let runs: Vec<_> = ns.iter().map(|&n| (n, unit(form, n, KT))).collect();
        // Richardson from the three finest of the doubling sequence 16, 32, 64; where convergence is
        // not monotone there (the fit through the apex) the finest mesh is the reference instead
        let pick = |n: usize| runs.iter().find(|r| r.0 == n).unwrap().1;
        let extrapolate = |f: fn(&Run) -> f64| {
            let (a, b, c) = (f(&pick(16)), f(&pick(32)), f(&pick(64)));
            let p = ((a - b) / (b - c)).abs().log2();
            (c - (b - c) / (2f64.powf(p) - 1.0), p)
        };
        let (r_ref, p_r) = extrapolate(|r| r.r_free);
        let (t_ref, p_t) = extrapolate(|r| r.t);
        let a_ref = pick(64).r_apex;
        eprintln!(
            "{}: references R'(free fit) = {r_ref:.7} mm (Richardson, order {p_r:.2} over 16-32-64), T' = {t_ref:.7} mm \
             (order {p_t:.2}), R'(fit through apex) = {a_ref:.7} mm (64x64)",
            form.name()
        );
        for (n, run) in &runs {
            eprintln!(
                "  {n:3}x{n:<3} R'apex {:.7} err {:+.2e}  R'free {:.7} err {:+.2e}  T' {:.7} err {:+.2e}  {} its  {:.1} ms",
                run.r_apex,
                run.r_apex / a_ref - 1.0,
                run.r_free,
                run.r_free / r_ref - 1.0,
                run.t,
                run.t / t_ref - 1.0,
                run.its,
                run.secs * 1e3
            );
        }
        if form == Formulation::Q9P1 {
            let ideal = Analytic.deform(&c, k).unwrap();
            // Rivlin's incompressible field applied to the exact profile, fitted like the FEM's
            let flex = RivlinFlexure { kappa: k };
            let pts: Vec<_> = (0..=400)
                .map(|i| {
                    let x = -3.5 + 7.0 * i as f64 / 400.0;
                    (flex.map(DVec2::new(x, c.front_z(x, 0.0))), if i == 0 || i == 400 { 0.5 } else { 1.0 })
                })
                .collect();
            let rivlin_fit = fit_circle(&pts).unwrap().radius;
            let b = r_prime_appendix_b(&c, k);
            eprintln!(
                "== appendix B vs FEM at κT = {KT}: R' appendix B {b:.5}, Rivlin field fitted {rivlin_fit:.5}, FEM {a_ref:.5} \
                 (through apex) / {r_ref:.5} (free) mm: appendix B {:+.2} % / {:+.2} %, R'/R − 1: {:.4} vs {:.4} / {:.4}; \
                 T' eq 7 {:.5} vs FEM {t_ref:.5} ({:+.3} %)",
                100.0 * (b / a_ref - 1.0),
                100.0 * (b / r_ref - 1.0),
                b / c.radius() - 1.0,
                a_ref / c.radius() - 1.0,
                r_ref / c.radius() - 1.0,
                ideal.t_prime,
                100.0 * (ideal.t_prime / t_ref - 1.0)
            );
        }
    }

    eprintln!("== Poisson ratio at κT = {KT} (24x24): the lens cap, not compressibility, is what appendix B misses");
    for nu in [0.45, 0.48, 0.49, 0.499, 0.4999] {
        let o = mesh(Formulation::Q9P1, 24);
        let s = BendingProblem::unit_cell(&c, silicone(nu), o).unwrap().solve(k).unwrap();
        let l = s.lens(&c, 0).unwrap();
        eprintln!(
            "  ν = {nu:<6}: R' {:.5} (fit through the apex), {:.5} (free fit), {:.5} (appendix B's chord circle, measured), T' {:.5} mm",
            l.deformed.r_prime, l.fit.radius, l.r_prime_chord, l.deformed.t_prime
        );
    }

    eprintln!("== R'(κT) and T'(κT): closed form (appendix B, eq 7) vs FEM unit cell (12x12)");
    let cellm = lensmold::mechanics::FemCell::new(silicone(0.49), FemOptions::for_accuracy(1e-4));
    for kt in [-0.085, -0.06, -0.04, -0.02, 0.0, 0.02, 0.04, 0.06, 0.085] {
        let kk = kt / T;
        let (a, f) = (Analytic.deform(&c, kk).unwrap(), cellm.deform(&c, kk).unwrap());
        eprintln!(
            "  κT {kt:+.3}: R' {:.4} vs {:.4} ({:+.2} %)   T' {:.4} vs {:.4} ({:+.3} %)",
            a.r_prime,
            f.r_prime,
            100.0 * (a.r_prime / f.r_prime - 1.0),
            a.t_prime,
            f.t_prime,
            100.0 * (a.t_prime / f.t_prime - 1.0)
        );
    }

    eprintln!("== concave stability limit (Newton reaches an equilibrium whose tangent is indefinite)");
    // Biot: a plane-strain incompressible neo-Hookean surface wrinkles at compressive stretch 0.5437;
    // the flat slab's top hoop stretch is √(1 + 2κT), so κT = (0.5437² − 1)/2 = −0.352
    eprintln!("  Biot's surface-wrinkling threshold for the flat slab: κT = {:.4}", (0.5437f64.powi(2) - 1.0) / 2.0);
    let limit = |bp: BendingProblem| match bp.solve(-0.45 / T) {
        Ok(_) => "none above −0.45".to_string(),
        Err(lensmold::mechanics::MechanicsError::Diverged { reached_kappa_t, .. }) => format!("{reached_kappa_t:.4}"),
        Err(e) => e.to_string(),
    };
    for n in [8, 12, 24] {
        let o = FemOptions { elements_x: n, elements_z: n, ..FemOptions::default() };
        eprintln!(
            "  {n:2}x{n:<2}: flat slab stops at κT = {}, lens cell at κT = {}",
            limit(BendingProblem::flat_slab(7.0, T, silicone(0.49), o).unwrap()),
            limit(BendingProblem::unit_cell(&c, silicone(0.49), o).unwrap())
        );
    }

    eprintln!("== strip of 33 lenses (12x12 per lens): R' and T' from the free edge to the centre");
    let t0 = Instant::now();
    let s = BendingProblem::strip(&c, 33, silicone(0.49), FemOptions::for_accuracy(1e-4)).unwrap().solve(k).unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let line: Vec<String> = (0..=16)
        .map(|i| {
            let l = s.lens(&c, i).unwrap();
            format!("{i}:{:.4}/{:.4}", l.deformed.r_prime, l.deformed.t_prime)
        })
        .collect();
    eprintln!("  {} unknowns, {:.2} s: {}", s.stats.unknowns, secs, line.join(" "));
}

fn timings(cr: &mut Criterion) {
    let c = cell();
    let k = KT / T;
    let mut g = cr.benchmark_group("mechanics");
    g.sample_size(10);
    g.bench_function("analytic", |b| b.iter(|| Analytic.deform(black_box(&c), black_box(k)).unwrap()));
    for rel in [1e-3, 1e-4, 1e-5] {
        let o = FemOptions::for_accuracy(rel);
        g.bench_function(format!("unit cell, R' to {rel:e} ({}x{})", o.elements_x, o.elements_z), |b| {
            b.iter(|| {
                let s = BendingProblem::unit_cell(&c, silicone(0.49), o).unwrap().solve(black_box(k)).unwrap();
                s.lens(&c, 0).unwrap().deformed.r_prime
            })
        });
    }
    let o = FemOptions::for_accuracy(1e-4);
    g.bench_function(format!("strip of 33 lenses ({}x{} per lens)", o.elements_x, o.elements_z), |b| {
        b.iter(|| {
            let s = BendingProblem::strip(&c, 33, silicone(0.49), o).unwrap().solve(black_box(k)).unwrap();
            s.lens(&c, 16).unwrap().deformed.r_prime
        })
    });
    g.finish();
}

criterion_group!(benches, timings);

fn main() {
    if std::env::var_os("LENSMOLD_SKIP_STUDY").is_none() {
        study();
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
