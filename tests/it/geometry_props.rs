//! Properties over random valid specs (seeded, so CI runs are reproducible): the exact B-reps pass
//! their self-check, the meshes are closed 2-manifolds wound outward, stay within the requested
//! deviation, and bracket the exact volumes the way chords must (inside the convex lenses, outside
//! the concave dimples).

use std::collections::HashMap;

use lensmold::geometry::array::{lens_array_solid, lens_array_volume, mold_solid, mold_volume};
use lensmold::geometry::mesh::TriMesh;
use lensmold::geometry::tessellate::{lens_array_mesh, mold_mesh};
use lensmold::spec::Spec;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn closed_manifold(m: &TriMesh) -> Result<(), String> {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            *count.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &count {
        if c != 1 || count.get(&(b, a)) != Some(&1) {
            return Err(format!("edge {a}-{b}: {c} uses, opposite {:?}", count.get(&(b, a))));
        }
    }
    Ok(())
}

/// (rows, cols, pitch, R, T, shrinkage, max_deviation) with R > w/√2 and T above the corner sag; the
/// machining tools at their defaults, which follow the pitch and the pocket.
fn specs() -> impl Strategy<Value = String> {
    (1u32..4, 1u32..5, 1.0f64..9.0, 0.0f64..1.0, 0.2f64..3.0, 0.0f64..0.05, 0.002f64..0.04).prop_map(
        |(rows, cols, w, rf, tf, shrink, dev)| {
            let hd = w / std::f64::consts::SQRT_2;
            let r = hd * (1.02 + 3.0 * rf);
            let sag = r - (r * r - hd * hd).sqrt();
            let t = sag + tf * w;
            format!(
                "[array]\nrows = {rows}\ncols = {cols}\npitch = {w}\nlens_radius = {r}\nthickness = {t}\n[material]\nlinear_shrinkage = {shrink}\n[mold]\ntolerance = 0.05\ncorner_radius = {}\n[mesh]\nmax_deviation = {dev}\n",
                0.4 * w
            )
        },
    )
}

#[test]
fn random_specs_give_closed_solids_and_bounded_meshes() {
    let config = Config { cases: 40, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    runner
        .run(&specs(), |toml| {
            let spec = Spec::from_toml(&toml).map_err(|e| TestCaseError::fail(format!("{e}\n{toml}")))?;
            let design = spec.design();
            let tol = 1e-9 * (1.0 + 40.0 * spec.array().pitch);
            lens_array_solid(&design.array).check(tol).map_err(|e| TestCaseError::fail(format!("lens: {e}")))?;
            mold_solid(&design).check(tol).map_err(|e| TestCaseError::fail(format!("mold: {e}")))?;
            let dev = spec.mesh().max_deviation;
            let lens = lens_array_mesh(&design.array, dev).unwrap();
            let mold = mold_mesh(&design, dev).unwrap();
            for (name, t) in [("lens", &lens), ("mold", &mold)] {
                closed_manifold(&t.mesh).map_err(|e| TestCaseError::fail(format!("{name}: {e}\n{toml}")))?;
                prop_assert!(t.measured_deviation <= dev, "{name}: {} > {dev}", t.measured_deviation);
            }
            prop_assert!(lens.mesh.volume() < lens_array_volume(&design.array), "lens mesh must lie inside the caps");
            prop_assert!(mold.mesh.volume() > mold_volume(&design), "mold mesh must enclose more aluminium");
            Ok(())
        })
        .unwrap();
}
