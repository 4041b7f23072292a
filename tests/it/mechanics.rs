//! Mechanics against exact references: Rivlin's flexure, the 1-D finite-strain slab, the patch test,
//! rigid motions, finite differences, modulus invariance, symmetry, mesh convergence and the failure
//! edges. Coarse meshes throughout: every property checked here holds at any mesh (or is measured
//! as a trend); converged meshes and timings live in `benches/mechanics.rs`.

use glam::{DMat2, DVec2};
use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::{r_prime_appendix_b, t_prime, RivlinFlexure};
use lensmold::mechanics::fem::{BentState, NewtonOptions, NodeBc, Predictor, Problem};
use lensmold::mechanics::slab::solve_slab;
use lensmold::mechanics::{
    Analytic, BendingProblem, DeformationModel, FemCell, FemOptions, FemStrip, Formulation, MechanicsError, NeoHookean,
    PlaneMap,
};

const T: f64 = 23.0;

fn paper_cell() -> LensCell {
    LensCell::new(7.0, 7.5, T).unwrap()
}

fn silicone(nu: f64) -> NeoHookean {
    NeoHookean::from_shore_a(5.0, nu).unwrap()
}

fn opts(form: Formulation, nx: usize, nz: usize) -> FemOptions {
    FemOptions { formulation: form, elements_x: nx, elements_z: nz, grading: 1.0, ..FemOptions::default() }
}

/// Deformed height above the bent base of a node, measured radially from the centre of curvature
/// (which is below the base for κ > 0, above it for κ < 0).
fn radial_height(p: DVec2, kappa: f64) -> f64 {
    kappa.signum() * ((p - DVec2::new(0.0, -1.0 / kappa)).length() - 1.0 / kappa.abs())
}

#[test]
fn flat_slab_matches_the_1d_reference_at_nu_049() {
    let m = silicone(0.49);
    for kt in [0.085, -0.085] {
        let k = kt / T;
        let reference = solve_slab(&m, T, k, 2000).unwrap();
        for (form, nx, nz) in [(Formulation::Q9P1, 2, 4), (Formulation::Q9, 2, 4)] {
            let state = BendingProblem::flat_slab(7.0, T, m, opts(form, nx, nz)).unwrap().solve(k).unwrap();
            let mut worst = 0.0f64;
            for (p0, p) in state.mesh().nodes.iter().zip(state.positions()) {
                worst = worst.max((radial_height(*p, k) - reference.height(p0.y)).abs());
                // lines x = const go to radial lines θ = κx
                let theta = p.x.atan2(p.y + 1.0 / k);
                let theta = if k < 0.0 { (-p.x).atan2(-(p.y + 1.0 / k)) } else { theta };
                worst = worst.max((theta - k * p0.x).abs() * T);
            }
            assert!(worst < 1e-4 * T, "{form:?} κT {kt}: worst deviation {worst:.3e} mm");
        }
        // and the reference itself is not Rivlin at ν = 0.49: the difference is resolved
        assert!((reference.t_prime() - t_prime(T, k)).abs() > 1e-3 * T);
    }
}

#[test]
fn nearly_incompressible_slab_is_rivlins_flexure() {
    // t/T = (√(1+2κT) − 1)/(κT) = 0.96077 (κT = 0.085) and 1.04655 (−0.085)
    for (kt, printed) in [(0.085, 0.96077), (-0.085, 1.04655)] {
        let k = kt / T;
        let m = silicone(0.4999);
        let state = BendingProblem::flat_slab(7.0, T, m, opts(Formulation::Q9P1, 2, 4)).unwrap().solve(k).unwrap();
        let top = radial_height(*state.positions().last().unwrap(), k) / T;
        assert!((top - printed).abs() < 1e-4, "κT {kt}: t/T = {top}");
        let reference = solve_slab(&m, T, k, 2000).unwrap().t_prime() / T;
        assert!((top - reference).abs() < 1e-6, "κT {kt}: fem {top} vs 1-D {reference}");
    }
}

/// A 2×2-element Q9 mesh of straight-edged, distorted quadrilaterals (bilinear geometry).
fn distorted_patch() -> (Vec<DVec2>, Vec<[usize; 9]>) {
    let v = |a: usize, b: usize| {
        let p = DVec2::new(a as f64, b as f64);
        if (a, b) == (1, 1) {
            DVec2::new(1.13, 0.82)
        } else if (a, b) == (2, 1) {
            DVec2::new(2.0, 1.2)
        } else {
            p
        }
    };
    let mut nodes = Vec::new();
    for jj in 0..5usize {
        for ii in 0..5usize {
            let (a0, b0) = ((ii / 2).min(1), (jj / 2).min(1));
            let (u, w) = ((ii - 2 * a0) as f64 / 2.0, (jj - 2 * b0) as f64 / 2.0);
            let p = v(a0, b0) * (1.0 - u) * (1.0 - w)
                + v(a0 + 1, b0) * u * (1.0 - w)
                + v(a0, b0 + 1) * (1.0 - u) * w
                + v(a0 + 1, b0 + 1) * u * w;
            nodes.push(p);
        }
    }
    let mut elements = Vec::new();
    for ey in 0..2 {
        for ex in 0..2 {
            elements.push(std::array::from_fn(|k| (2 * ey + k / 3) * 5 + 2 * ex + k % 3));
        }
    }
    (nodes, elements)
}

#[test]
fn patch_test_reproduces_a_homogeneous_finite_strain() {
    let (nodes, elements) = distorted_patch();
    let a = DMat2::from_cols(DVec2::new(1.2, -0.1), DVec2::new(0.3, 0.9));
    let c = DVec2::new(0.5, -0.2);
    let bc: Vec<NodeBc> = (0..25)
        .map(|n| {
            let (i, j) = (n % 5, n / 5);
            if i == 0 || j == 0 || i == 4 || j == 4 {
                NodeBc::Fixed(a * nodes[n] + c)
            } else {
                NodeBc::Free
            }
        })
        .collect();
    for form in [Formulation::Q9, Formulation::Q9P1] {
        let m = silicone(0.49);
        let p = Problem::new(nodes.clone(), elements.clone(), &bc, m, form).unwrap();
        // start from a perturbed guess: interior nodes off the answer, boundary on it
        let mut x: Vec<DVec2> = nodes
            .iter()
            .enumerate()
            .map(|(n, p)| a * *p + c + 0.05 * DVec2::new((n as f64).sin(), (n as f64).cos()))
            .collect();
        let newton = NewtonOptions { tolerance: 1e-12, length: 1.0, max_iterations: 30, max_line_search: 30 };
        p.solve(&bc, &mut x, &newton).unwrap();
        for (x0, xi) in nodes.iter().zip(&x) {
            assert!((*xi - (a * *x0 + c)).length() < 1e-11, "{form:?}: node {x0} at {xi}");
        }
        // energy is W(A) times the area
        let area: f64 = (0..4).map(|e| p.geometry(e).area()).sum();
        let w = m.energy(&[a.x_axis.x, a.y_axis.x, a.x_axis.y, a.y_axis.y]).unwrap();
        assert!((p.energy(&x).unwrap() - w * area).abs() < 1e-12 * w * area, "{form:?}");
    }
}

#[test]
fn rigid_motion_is_stress_free() {
    let cell = paper_cell();
    let bp = BendingProblem::unit_cell(&cell, silicone(0.49), opts(Formulation::Q9P1, 3, 4)).unwrap();
    let nodes = &bp.mesh().nodes;
    let free = vec![NodeBc::Free; nodes.len()];
    for form in [Formulation::Q9, Formulation::Q9P1] {
        let p = Problem::new(nodes.clone(), bp.mesh().elements.clone(), &free, silicone(0.49), form).unwrap();
        let q = DMat2::from_angle(0.7);
        let rigid: Vec<DVec2> = nodes.iter().map(|x| q * *x + DVec2::new(3.0, -40.0)).collect();
        let stretched: Vec<DVec2> = nodes.iter().map(|x| DVec2::new(1.01 * x.x, x.y)).collect();
        let norm = |r: Vec<f64>| r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let r_rigid = norm(p.residual(&free, &rigid).unwrap());
        let r_scale = norm(p.residual(&free, &stretched).unwrap());
        assert!(r_rigid < 1e-12 * r_scale, "{form:?}: {r_rigid:.3e} vs {r_scale:.3e}");
        assert!(p.energy(&rigid).unwrap().abs() < 1e-13 * p.energy(&stretched).unwrap());
    }
}

#[test]
fn global_residual_and_tangent_match_finite_differences() {
    let cell = paper_cell();
    let k = 0.085 / T;
    for form in [Formulation::Q9, Formulation::Q9P1] {
        let bp = BendingProblem::unit_cell(&cell, silicone(0.49), opts(form, 2, 2)).unwrap();
        let p = bp.problem();
        let bc = bp.boundary_conditions(k);
        let flex = lensmold::mechanics::RivlinFlexure { kappa: k };
        let start: Vec<DVec2> = bp
            .mesh()
            .nodes
            .iter()
            .enumerate()
            .map(|(n, x)| flex.map(*x) + 0.01 * DVec2::new((n as f64).sin(), (1.7 * n as f64).cos()))
            .collect();
        let q0 = p.unknowns_of(&bc, &start);
        let mut x = start.clone();
        let energy = |q: &[f64], x: &mut Vec<DVec2>| {
            p.positions(&bc, q, x);
            p.energy(x).unwrap()
        };
        let residual = |q: &[f64], x: &mut Vec<DVec2>| {
            p.positions(&bc, q, x);
            p.residual(&bc, x).unwrap()
        };
        let r0 = residual(&q0, &mut x);
        p.positions(&bc, &q0, &mut x);
        let k0 = p.dense_tangent(&bc, &x).unwrap();
        let h = 1e-6;
        let rmax = r0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let kmax = k0.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..q0.len() {
            let (mut qp, mut qm) = (q0.clone(), q0.clone());
            qp[i] += h;
            qm[i] -= h;
            let fd = (energy(&qp, &mut x) - energy(&qm, &mut x)) / (2.0 * h);
            assert!((fd - r0[i]).abs() < 1e-6 * rmax, "{form:?} r[{i}]: {fd} vs {}", r0[i]);
            let (rp, rm) = (residual(&qp, &mut x), residual(&qm, &mut x));
            for j in 0..q0.len() {
                let fd = (rp[j] - rm[j]) / (2.0 * h);
                assert!((fd - k0[j][i]).abs() < 1e-6 * kmax, "{form:?} K[{j}][{i}]: {fd} vs {}", k0[j][i]);
            }
        }
    }
}

fn solve_cell(m: NeoHookean, o: FemOptions, kappa: f64) -> BentState {
    BendingProblem::unit_cell(&paper_cell(), m, o).unwrap().solve(kappa).unwrap()
}

#[test]
fn shape_does_not_depend_on_the_modulus() {
    let o = opts(Formulation::Q9P1, 4, 4);
    let k = 0.085 / T;
    let a = solve_cell(silicone(0.49), o, k);
    let b = solve_cell(silicone(0.49).scaled(10.0).unwrap(), o, k);
    for (p, q) in a.positions().iter().zip(b.positions()) {
        assert!((*p - *q).length() < 1e-11 * T, "{p} vs {q}");
    }
}

#[test]
fn mirror_symmetry_and_first_order_antisymmetry_in_kappa() {
    let o = opts(Formulation::Q9P1, 4, 4);
    let cell = paper_cell();
    let bp = BendingProblem::unit_cell(&cell, silicone(0.49), o).unwrap();
    let nodes = &bp.mesh().nodes;
    let (ncol, _) = bp.mesh().grid();
    let mut ratios = Vec::new();
    for kt in [0.02, 0.01] {
        let plus = bp.solve(kt / T).unwrap();
        let minus = bp.solve(-kt / T).unwrap();
        for s in [&plus, &minus] {
            // x → −x mirror: node (i, j) and (ncol−1−i, j)
            for (n, p) in s.positions().iter().enumerate() {
                let m = (n / ncol) * ncol + (ncol - 1 - n % ncol);
                let q = s.positions()[m];
                assert!((p.x + q.x).abs() < 1e-10 && (p.y - q.y).abs() < 1e-10, "mirror broken at node {n}");
            }
            assert!(s.lens(&cell, 0).unwrap().deformed.apex.x.abs() < 1e-12);
        }
        // u(κ) + u(−κ) is second order in κ, u(κ) − u(−κ) first order
        let (mut sym, mut anti) = (0.0f64, 0.0f64);
        for ((p, q), x0) in plus.positions().iter().zip(minus.positions()).zip(nodes) {
            sym = sym.max((*p + *q - 2.0 * *x0).length());
            anti = anti.max((*p - *q).length());
        }
        ratios.push(sym / anti);
    }
    let order = ratios[0] / ratios[1];
    assert!((order - 2.0).abs() < 0.1, "symmetric/antisymmetric ratio scales by {order}, not 2");
}

#[test]
fn strip_is_mirror_symmetric_and_tends_to_the_unit_cell_inside() {
    let cell = paper_cell();
    let o = opts(Formulation::Q9P1, 4, 4);
    let k = 0.085 / T;
    let unit = solve_cell(silicone(0.49), o, k).lens(&cell, 0).unwrap();
    let mut gaps = Vec::new();
    for n in [7, 15] {
        let strip = BendingProblem::strip(&cell, n, silicone(0.49), o).unwrap().solve(k).unwrap();
        let lens = |i| strip.lens(&cell, i).unwrap();
        for i in 0..n / 2 {
            let (a, b) = (lens(i), lens(n - 1 - i));
            assert!((a.deformed.r_prime - b.deformed.r_prime).abs() < 1e-9, "lens {i}");
            assert!(
                (a.deformed.apex.x + b.deformed.apex.x).abs() < 1e-9
                    && (a.deformed.t_prime - b.deformed.t_prime).abs() < 1e-9
            );
        }
        let centre = lens(n / 2);
        assert!(centre.deformed.apex.x.abs() < 1e-9);
        // the free lateral faces disturb a boundary layer about a thickness deep: the edge lens is
        // far from the interior one, and the centre lens approaches the unit cell as the strip grows
        assert!(centre.deformed.r_prime - lens(0).deformed.r_prime > 0.1);
        gaps.push((centre.deformed.r_prime - unit.deformed.r_prime).abs());
    }
    assert!(gaps[1] < 0.5 * gaps[0], "centre-lens gap to the unit cell {gaps:?}");
}

#[test]
fn mesh_convergence_of_r_prime_is_better_than_second_order() {
    let cell = paper_cell();
    let k = 0.085 / T;
    let r: Vec<f64> = [3, 6, 12]
        .iter()
        .map(|&n| {
            let o = FemOptions { elements_x: n, elements_z: n, grading: 2.0, ..FemOptions::default() };
            solve_cell(silicone(0.49), o, k).lens(&cell, 0).unwrap().deformed.r_prime
        })
        .collect();
    let order = ((r[0] - r[1]) / (r[1] - r[2])).abs().log2();
    assert!(order > 2.0, "observed order {order} from {r:?}");
}

#[test]
fn fem_flattens_less_than_appendix_b_predicts() {
    let cell = paper_cell();
    let k = 0.085 / T;
    let fem = FemCell::new(silicone(0.49), FemOptions::default()).deform(&cell, k).unwrap();
    let b = r_prime_appendix_b(&cell, k);
    assert!(fem.r_prime > cell.radius() && fem.r_prime < b, "fem {} appendix b {b}", fem.r_prime);
    assert!((b / fem.r_prime - 1.0) > 0.01, "appendix b is within 1 % of the fem");
    // compressibility keeps the lens slightly thicker than eq 7
    let ideal = Analytic.deform(&cell, k).unwrap();
    assert!(fem.t_prime > ideal.t_prime && fem.t_prime < ideal.t_prime * 1.005);
}

#[test]
fn fem_field_interpolates_nodes_and_its_gradient_is_the_derivative() {
    let cell = paper_cell();
    let k = 0.085 / T;
    let state = solve_cell(silicone(0.49), opts(Formulation::Q9P1, 3, 4), k);
    let f = state.field(0);
    for (x0, x) in state.mesh().nodes.iter().zip(state.positions()).step_by(7) {
        assert!((f.map(*x0) - *x).length() < 1e-12);
    }
    let p = DVec2::new(1.1, 13.3);
    let g = f.gradient(p);
    let h = 1e-6;
    let dx = (f.map(p + DVec2::X * h) - f.map(p - DVec2::X * h)) / (2.0 * h);
    let dz = (f.map(p + DVec2::Y * h) - f.map(p - DVec2::Y * h)) / (2.0 * h);
    assert!((dx - g.x_axis).length() < 1e-7 && (dz - g.y_axis).length() < 1e-7);
    // close to Rivlin's incompressible field (J ≈ 1)
    assert!((g.determinant() - 1.0).abs() < 0.01);
    let front = f.map(DVec2::new(2.0, cell.front_z(2.0, 0.0)));
    assert!(front.is_finite());
}

#[test]
fn flat_state_is_the_undeformed_cell() {
    let cell = paper_cell();
    let o = FemOptions { elements_x: 6, elements_z: 6, grading: 2.0, ..FemOptions::default() };
    let state = solve_cell(silicone(0.49), o, 0.0);
    for (a, b) in state.mesh().nodes.iter().zip(state.positions()) {
        assert!((*a - *b).length() < 1e-12);
    }
    let lens = state.lens(&cell, 0).unwrap();
    assert!((lens.deformed.t_prime - T).abs() < 1e-12);
    // R' of the flat FEM profile is R up to the quadratic edge interpolation of the sphere
    assert!((lens.fit.radius / cell.radius() - 1.0).abs() < 1e-5, "{}", lens.fit.radius);
    assert!((lens.deformed.r_prime / cell.radius() - 1.0).abs() < 1e-5, "{}", lens.deformed.r_prime);
}

#[test]
fn tiny_curvature_is_linear_not_noise() {
    let o = opts(Formulation::Q9P1, 3, 3);
    let cell = paper_cell();
    let bp = BendingProblem::unit_cell(&cell, silicone(0.49), o).unwrap();
    let slope = |kt: f64| {
        let s = bp.solve(kt / T).unwrap();
        (T - s.lens(&cell, 0).unwrap().deformed.t_prime) / kt
    };
    let (a, b) = (slope(1e-6), slope(1e-10));
    assert!(a.is_finite() && b.is_finite() && a > 0.0);
    assert!((a / b - 1.0).abs() < 1e-3, "thinning per κT: {a} at 1e-6, {b} at 1e-10");
}

#[test]
fn concave_bending_thickens_and_matches_the_slab_trend() {
    let cell = paper_cell();
    let k = -0.085 / T;
    let lens = solve_cell(silicone(0.49), opts(Formulation::Q9P1, 4, 4), k).lens(&cell, 0).unwrap();
    assert!(lens.deformed.t_prime > T && lens.deformed.r_prime < cell.radius());
    let ideal = t_prime(T, k);
    assert!((lens.deformed.t_prime / ideal - 1.0).abs() < 5e-3);
}

#[test]
fn inverting_predictor_is_recovered_by_step_halving() {
    let cell = paper_cell();
    let k = 0.085 / T;
    let naive = FemOptions { predictor: Predictor::BoundaryOnly, ..opts(Formulation::Q9P1, 2, 2) };
    let strip = BendingProblem::strip(&cell, 33, silicone(0.49), naive).unwrap();
    // the first trial moves the base of the outer lenses by up to κx²/2 ≈ 24 mm under an unmoved
    // interior: the base row inverts
    let bc = strip.boundary_conditions(k);
    let p = strip.problem();
    let mut x = strip.mesh().nodes.clone();
    let q = p.unknowns_of(&bc, &x);
    p.positions(&bc, &q, &mut x);
    assert!(p.energy(&x).is_none(), "the naive first trial should invert an element");
    let halved = strip.solve(k).unwrap();
    assert!(halved.stats.halvings > 0, "{:?}", halved.stats);
    let smooth =
        BendingProblem::strip(&cell, 33, silicone(0.49), opts(Formulation::Q9P1, 2, 2)).unwrap().solve(k).unwrap();
    for (a, b) in halved.positions().iter().zip(smooth.positions()) {
        assert!((*a - *b).length() < 1e-8 * T);
    }
}

#[test]
fn newton_that_cannot_converge_is_a_clear_error() {
    let o = FemOptions { max_iterations: 1, max_halvings: 4, ..opts(Formulation::Q9P1, 3, 3) };
    let err = BendingProblem::unit_cell(&paper_cell(), silicone(0.49), o).unwrap().solve(0.085 / T).unwrap_err();
    match &err {
        MechanicsError::Diverged { reached_kappa_t, halvings, .. } => {
            assert_eq!(*reached_kappa_t, 0.0);
            assert_eq!(*halvings, 4);
        }
        e => panic!("unexpected {e:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("newton did not converge") && !msg.ends_with('.'), "{msg}");
}

#[test]
fn curvature_outside_the_physical_range_is_an_error() {
    let cell = paper_cell();
    let model = FemCell::new(silicone(0.49), opts(Formulation::Q9P1, 2, 2));
    for kt in [-0.5, -1.0, f64::NAN, f64::INFINITY] {
        assert!(model.deform(&cell, kt / T).is_err(), "κT = {kt}");
    }
    let strip = FemStrip::new(silicone(0.49), opts(Formulation::Q9P1, 2, 2), 0);
    assert!(strip.deform(&cell, 0.01).is_err());
    let bad = FemOptions { elements_x: 0, ..FemOptions::default() };
    assert!(matches!(BendingProblem::unit_cell(&cell, silicone(0.49), bad), Err(MechanicsError::InvalidOptions(_))));
}

#[test]
fn strong_concave_bending_ends_in_an_answer_or_an_error_never_nan() {
    let cell = paper_cell();
    let model = FemCell::new(silicone(0.49), FemOptions { max_halvings: 6, ..opts(Formulation::Q9P1, 3, 3) });
    for kt in [-0.3, -0.45] {
        match model.deform(&cell, kt / T) {
            Ok(d) => assert!(d.t_prime.is_finite() && d.r_prime.is_finite() && d.t_prime > T, "κT {kt}: {d:?}"),
            Err(e) => assert!(matches!(e, MechanicsError::Diverged { .. }), "κT {kt}: {e}"),
        }
    }
    // at this mesh the concave cell loses stability near κT = −0.33 (measured: −0.33, −0.30, −0.27,
    // −0.26 for 4², 8², 12², 24² elements): past it the solve says so instead of returning a state
    let e = FemCell::new(silicone(0.49), FemOptions { max_halvings: 6, ..opts(Formulation::Q9P1, 4, 4) })
        .deform(&cell, -0.45 / T)
        .unwrap_err();
    assert!(e.to_string().contains("lost stability") || e.to_string().contains("did not converge"), "{e}");
}

#[test]
fn concave_valleys_fold_toward_a_crease_and_the_error_says_so() {
    // Concave bending compresses the front; at the valley (the cusp where two caps meet, a re-entrant
    // corner) the strain concentrates: the valley sinks below Rivlin's flexure (the closed form of the
    // notch-free slab), faster than linearly, and the flank of its first element turns from the cast
    // chord's angle to the radial line (the symmetry plane between lenses) toward 0°, where neighbouring
    // flanks meet: a crease. 8² uniform elements; finer meshes fold sooner (12², grading 2 reaches the
    // radial line near κT = −0.095).
    let cell = paper_cell();
    let o = FemOptions { max_halvings: 8, ..opts(Formulation::Q9P1, 8, 8) };
    let problem = BendingProblem::unit_cell(&cell, silicone(0.49), o).unwrap();
    let (ncol, nrow) = problem.mesh().grid();
    let top = |i: usize| problem.mesh().node(i, nrow - 1);
    let x0 = problem.mesh().nodes.clone();
    let flat = (x0[top(2)] - x0[top(0)]).normalize().y.acos().to_degrees();
    let valley = |kt: f64| {
        let k = kt / T;
        let s = problem.solve(k).unwrap();
        let x = s.positions();
        let up = (DVec2::new(0.0, -1.0 / k) - x[top(0)]).normalize();
        let angle = (x[top(2)] - x[top(0)]).normalize().dot(up).acos().to_degrees();
        let sink = (RivlinFlexure { kappa: k }.map(x0[top(0)]) - x[top(0)]).dot(up);
        let apex =
            (x[top(ncol / 2 + 1)] - x[top(ncol / 2)]).length() / (x0[top(ncol / 2 + 1)] - x0[top(ncol / 2)]).length();
        (angle, sink, apex)
    };
    let (a1, s1, _) = valley(-0.12);
    let (a2, s2, apex) = valley(-0.24);
    assert!((flat - 65.85).abs() < 0.01, "{flat}");
    assert!(a1 < flat - 5.0 && a2 < 25.0, "flank to the radial line: {flat:.1}° cast, {a1:.1}°, {a2:.1}°");
    assert!(s2 > 0.6 && s2 / s1 > 3.0, "valley below Rivlin: {s1:.3} mm at κT −0.12, {s2:.3} mm at −0.24");
    // the rest of the front is compressed only moderately (far from Biot's 0.544): the fold is the cusp's
    assert!(apex > 0.9 && apex < 0.95, "apex stretch {apex}");
    // one step further Newton fails (measured: stops at κT −0.244), and the error names the crease and the fix
    let e = problem.solve(-0.25 / T).unwrap_err().to_string();
    assert!(e.contains("crease") && e.contains("mechanics.model = \"analytic\""), "{e}");
}

#[test]
fn models_are_built_by_name_and_agree_on_the_flat_state() {
    use clap::ValueEnum;
    use lensmold::mechanics::{build_model, ModelConfig, ModelKind};
    let cfg = ModelConfig { material: silicone(0.49), accuracy: 1e-3, strip_lenses: 3 };
    let cell = paper_cell();
    for &kind in ModelKind::value_variants() {
        // the stable name is the word `--model` and `mechanics.model` take
        assert_eq!(kind.to_possible_value().unwrap().get_name(), kind.name());
        let parsed = ModelKind::from_str(kind.name(), false).unwrap();
        let model = build_model(parsed, &cfg).unwrap();
        assert_eq!(model.name(), kind.name());
        let flat = model.deform(&cell, 0.0).unwrap();
        assert!(
            (flat.t_prime - T).abs() < 1e-9 && (flat.r_prime / cell.radius() - 1.0).abs() < 1e-4,
            "{}: {flat:?}",
            kind.name()
        );
    }
    assert!(ModelKind::from_str("fem", false).is_err());
    assert!(build_model(ModelKind::FemCell, &ModelConfig { accuracy: 0.0, ..cfg }).is_err());
}

#[test]
fn outline_and_profile_are_the_deformed_boundary() {
    let cell = paper_cell();
    let k = 0.085 / T;
    let s = solve_cell(silicone(0.49), opts(Formulation::Q9P1, 2, 2), k);
    let out = s.outline();
    let (ncol, nrow) = s.mesh().grid();
    assert_eq!(out.len(), 2 * (ncol - 1) + 2 * (nrow - 1) + 1);
    assert_eq!(out[0], out[out.len() - 1], "closed");
    // the base run lies on the arc of curvature κ through the origin
    for p in &out[..ncol] {
        assert!(((*p - DVec2::new(0.0, -1.0 / k)).length() - 1.0 / k).abs() < 1e-9);
    }
    let prof = s.profile(&cell, 0, 10);
    assert!((prof[5] - s.lens(&cell, 0).unwrap().deformed.apex).length() < 1e-12);
    assert!(s.undeformed_outline().iter().all(|p| p.y >= 0.0));
}

mod spec_section {
    //! `[mechanics]` of the spec: defaults, and one test per validation rule.
    use lensmold::mechanics::ModelKind;
    use lensmold::spec::{Spec, SpecError};

    const ARRAY: &str = "[array]\nrows = 3\ncols = 5\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

    fn problems(mechanics: &str) -> Vec<String> {
        match Spec::from_toml(&format!("{ARRAY}[mechanics]\n{mechanics}\n")) {
            Ok(_) => panic!("spec unexpectedly valid: {mechanics}"),
            Err(SpecError::Invalid(ps)) => ps.iter().map(|p| p.to_string()).collect(),
            Err(e) => vec![e.to_string()],
        }
    }

    fn assert_problem(mechanics: &str, key: &str, needle: &str) {
        let ps = problems(mechanics);
        assert!(
            ps.iter().any(|p| p.starts_with(key) && p.contains(needle)),
            "expected {key} / {needle:?}, got {ps:#?}"
        );
    }

    #[test]
    fn defaults_are_the_fem_cell_at_1e_4_and_the_array_width() {
        let s = Spec::from_toml(ARRAY).unwrap();
        assert_eq!(
            (s.mechanics().model, s.mechanics().accuracy, s.mechanics().strip_lenses),
            (ModelKind::FemCell, 1e-4, 5)
        );
        let (kind, cfg) = s.model().unwrap();
        assert_eq!(kind, ModelKind::FemCell);
        assert_eq!((cfg.accuracy, cfg.strip_lenses), (1e-4, 5));
        assert_eq!(Spec::default_spec().mechanics().strip_lenses, 33);
    }

    #[test]
    fn model_must_be_known() {
        assert_problem("model = \"abaqus\"", "mechanics.model", "one of \"analytic\", \"fem-cell\", \"fem-strip\"");
        let s = Spec::from_toml(&format!("{ARRAY}[mechanics]\nmodel = \"fem-strip\"\nstrip_lenses = 3\n")).unwrap();
        assert_eq!(s.model().unwrap().0, ModelKind::FemStrip);
    }

    #[test]
    fn accuracy_range() {
        assert_problem("accuracy = 0", "mechanics.accuracy", "[1e-6, 0.1]");
        assert_problem("accuracy = 0.5", "mechanics.accuracy", "[1e-6, 0.1]");
    }

    #[test]
    fn strip_lenses_whole_and_bounded() {
        assert_problem("strip_lenses = 0", "mechanics.strip_lenses", "whole number of lenses");
        assert_problem("strip_lenses = 2.5", "mechanics.strip_lenses", "whole number of lenses");
        assert_problem("strip_lenses = 5000", "mechanics.strip_lenses", "[1, 1000]");
    }

    #[test]
    fn unknown_mechanics_key_is_rejected() {
        let ps = problems("acuracy = 1e-3");
        assert!(ps.iter().any(|p| p.contains("mechanics.acuracy") && p.contains("accuracy")), "{ps:#?}");
    }
}

#[test]
fn cached_setup_gives_the_fresh_answer_and_follows_the_cell() {
    let (a, b) = (paper_cell(), LensCell::new(5.0, 6.0, 15.0).unwrap());
    let o = opts(Formulation::Q9P1, 3, 3);
    let model = FemCell::new(silicone(0.49), o);
    let k = 0.05 / T;
    let first = model.deform(&a, k).unwrap();
    let other = model.deform(&b, k).unwrap();
    let again = model.deform(&a, k).unwrap();
    let fresh = FemCell::new(silicone(0.49), o).deform(&b, k).unwrap();
    assert_eq!((first.r_prime, first.t_prime), (again.r_prime, again.t_prime));
    assert_eq!((other.r_prime, other.t_prime), (fresh.r_prime, fresh.t_prime));
    assert!((other.t_prime - first.t_prime).abs() > 1.0);
}

#[test]
fn unit_cell_field_extends_periodically_to_the_neighbours() {
    // the unit cell is an interior lens of an infinite array: the cell n pitches away is the same
    // deformation rotated by κnw about the centre of curvature, so the field is continuous across
    // the cell walls and equals the analytic rotation of the cell's own field
    let k = 0.085 / T;
    let f = solve_cell(silicone(0.49), opts(Formulation::Q9P1, 3, 3), k).field(0);
    let wall = DVec2::new(3.5, 10.0);
    let (inside, outside) = (f.map(wall - DVec2::X * 1e-12), f.map(wall + DVec2::X * 1e-12));
    assert!((inside - outside).length() < 1e-9);
    let p = DVec2::new(1.3, 17.0);
    let (q, q2) = (f.map(p), f.map(p + DVec2::X * 14.0));
    let o = DVec2::new(0.0, -1.0 / k);
    let (a, b) = (q - o, q2 - o);
    assert!((a.length() - b.length()).abs() < 1e-9, "same radius");
    assert!((a.angle_to(b) + k * 14.0).abs() < 1e-12, "rotated by κ·2w (clockwise)");
    // Rivlin's map is periodic the same way, exactly
    let r = lensmold::mechanics::RivlinFlexure { kappa: k };
    let (ra, rb) = (r.map(p) - o, r.map(p + DVec2::X * 14.0) - o);
    assert!((ra.angle_to(rb) + k * 14.0).abs() < 1e-12);
}

#[test]
fn memoized_model_returns_the_inner_answer() {
    use lensmold::mechanics::Memoized;
    let cell = paper_cell();
    let m = Memoized::new(Box::new(FemCell::new(silicone(0.49), opts(Formulation::Q9P1, 2, 2))));
    assert_eq!(m.name(), "fem-cell");
    let a = m.deform(&cell, 0.03 / T).unwrap();
    let b = m.deform(&cell, 0.03 / T).unwrap();
    let direct = FemCell::new(silicone(0.49), opts(Formulation::Q9P1, 2, 2)).deform(&cell, 0.03 / T).unwrap();
    assert_eq!((a.r_prime, a.t_prime), (b.r_prime, b.t_prime));
    assert_eq!((a.r_prime, a.t_prime), (direct.r_prime, direct.t_prime));
    assert!(m.deform(&cell, -0.6 / T).is_err());
}

mod trace_cli {
    //! `lensmold trace` with the deformation models: the real executable in a temp dir.
    use super::DeformationModel;
    use crate::cli_util::Dir;

    const SPEC: &str = "name = \"m\"\n[array]\nrows = 1\ncols = 5\npitch = 7\nlens_radius = 7.5\nthickness = 23\n\
                        [mechanics]\nmodel = \"fem-strip\"\nstrip_lenses = 5\n";

    #[test]
    fn trace_uses_the_spec_model_and_writes_the_mechanics_plots() {
        let dir = Dir::new();
        dir.create("m.toml", SPEC);
        let args = [
            "trace",
            "m.toml",
            "-o",
            "t",
            "--kappa-t",
            "0.085",
            "--rel-tol",
            "0.1",
            "--front",
            "fitted-sphere",
            "--json",
        ];
        let out = dir.command().args(args).run().assert_success();
        let trace: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
        assert_eq!(trace["model"], "fem-strip");
        for f in [
            "mechanics.json",
            "section.svg",
            "section.json",
            "profiles.svg",
            "profiles.json",
            "r_prime.svg",
            "r_prime.json",
        ] {
            assert!(dir.exists(&format!("t/{f}")), "{f} missing: {:?}", dir.files());
        }
        let mech: serde_json::Value = serde_json::from_slice(&dir.read("t/mechanics.json")).unwrap();
        assert_eq!((mech["model"].as_str(), mech["strip_lenses"].as_u64()), (Some("fem-strip"), Some(5)));
        let row = &mech["rows"][0];
        let num = |k: &str| row[k].as_f64().unwrap_or_else(|| panic!("{k}: {row}"));
        // Eq 13 by hand: the chord 2a, a = w/2, stretches by √(1 + 2κT) and the sag b at a shrinks by
        // T'/T = 2/(√(1 + 2κT) + 1) (eq 7); R' is the circle through them.
        let (a, r) = (3.5f64, 7.5f64);
        let b = r - (r * r - a * a).sqrt();
        let (a1, b1) = (a * 1.17f64.sqrt(), b * 2.0 / (1.17f64.sqrt() + 1.0));
        assert!((num("r_prime_appendix_b_mm") - (a1 * a1 + b1 * b1) / (2.0 * b1)).abs() < 1e-12);
        // The unit cell at the spec's accuracy (1e-4) against its own mesh limit: from the mesh of
        // that accuracy, two halvings of the element size change R' by d1 and d2; when each halving
        // at least thirds the change, the rest of the sequence moves it at most |d2|/2 past the finest,
        // so the reported value lies within |d1| + 1.5|d2| of the limit.
        let solve = |n: usize| {
            let o = super::FemOptions { elements_x: n, elements_z: n, ..super::FemOptions::for_accuracy(1e-4) };
            let cell = super::paper_cell();
            super::FemCell::new(super::silicone(0.49), o).deform(&cell, 0.085 / super::T).unwrap().r_prime
        };
        let n = super::FemOptions::for_accuracy(1e-4).elements_x;
        let (coarse, fine, finer) = (solve(n), solve(2 * n), solve(4 * n));
        let (d1, d2) = (fine - coarse, finer - fine);
        assert!(d2.abs() <= d1.abs() / 3.0, "R' does not converge: {coarse}, {fine}, {finer}");
        let reported = num("r_prime_fem_cell_mm");
        assert!(
            (reported - coarse).abs() < 1e-9,
            "the report's unit cell {reported} is the model's at its accuracy {coarse}"
        );
        let bound = d1.abs() + 1.5 * d2.abs();
        assert!(bound < 1e-4 * finer, "{coarse} is within {bound} of the mesh limit, more than 1e-4 of it");
        assert_eq!(row["profile_mm"].as_array().unwrap().len(), 33);
        assert!(String::from_utf8(dir.read("t/section.svg")).unwrap().starts_with("<svg"));
    }

    #[test]
    fn unknown_model_is_a_usage_error() {
        let dir = Dir::new();
        let out = dir.command().args(["trace", "--model", "abaqus"]).run().assert_code(2);
        assert!(out.stderr.contains("fem-cell"), "{}", out.stderr);
        assert!(dir.files().is_empty());
    }
}

#[test]
fn fem_cell_valleys_folded_past_the_radial_line_are_an_error_not_an_answer() {
    // At the spec's default accuracy (1e-4) the unit cell's valley flank turns onto the radial line
    // between lenses near κT −0.095 (measured along the load path); past it the neighbours' flanks
    // would overlap, a state without contact forces that is not physical. At the default sweep's −0.085
    // the cell is unfolded: every top node lies between the two radial lines through its sides.
    let cell = paper_cell();
    let model = FemCell::new(silicone(0.49), FemOptions::for_accuracy(1e-4));
    let kt = -0.085;
    let s = model.solve(&cell, kt / T).unwrap();
    let x = s.positions();
    let mesh = s.mesh();
    let (ncol, nrow) = mesh.grid();
    let c = DVec2::new(0.0, -T / kt);
    // radial line through each side's top node; the first interior top node stays on the inner side
    let side = |wall: DVec2, p: DVec2| (wall - c).perp_dot(p - c);
    let (l, r) = (x[mesh.node(0, nrow - 1)], x[mesh.node(ncol - 1, nrow - 1)]);
    let (l1, r1) = (x[mesh.node(1, nrow - 1)], x[mesh.node(ncol - 2, nrow - 1)]);
    let centre = x[mesh.node(ncol / 2, nrow - 1)];
    assert!(side(l, l1) * side(l, centre) > 0.0 && side(r, r1) * side(r, centre) > 0.0, "unfolded at κT {kt}");
    let e = model.solve(&cell, -0.12 / T).unwrap_err().to_string();
    assert!(e.contains("fold") && e.contains("mechanics.model = \"analytic\""), "{e}");
}
