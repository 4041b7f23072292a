//! STEP round trip through truck's reader (truck-stepio): our AP214 file parses, its one shell
//! converts to truck topology, is closed, and carries one analytic sphere per lens with the right
//! radius. OpenCASCADE is the stricter judge (tests/it/interop_outputs.rs); this is the second reader.

use lensmold::export::step::{write_step, StepMeta};
use lensmold::geometry::array::{lens_array_solid, mold_solid};
use lensmold::spec::Spec;
use truck_stepio::r#in::{alias::ElementarySurface, alias::Surface, Table};
use truck_topology::shell::ShellCondition;
use truck_topology::Shell;

fn round_trip(solid: &lensmold::geometry::brep::Solid, lenses: usize, radius: f64) {
    let mut buf = Vec::new();
    write_step(solid, &StepMeta { name: "t", description: "t", timestamp: "1970-01-01T00:00:00" }, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let table = Table::from_step(&text).expect("truck parses the file");
    assert_eq!(table.shell.len(), 1);
    let step_shell = table.shell.values().next().unwrap();
    let cshell = table.to_compressed_shell(step_shell).expect("shell converts");
    assert_eq!(cshell.faces.len(), solid.faces.len());
    let spheres: Vec<f64> = cshell
        .faces
        .iter()
        .filter_map(|f| match &f.surface {
            Surface::ElementarySurface(e) => match e.as_ref() {
                ElementarySurface::Sphere(s) => {
                    // Radius from the transformed unit-free sphere: distance of a point from the centre.
                    use truck_geometry::prelude::*;
                    let p = s.subs(0.3, 0.2);
                    let c = s.transform().transform_point(s.entity().0.center());
                    Some(p.distance(c))
                }
                _ => None,
            },
            _ => None,
        })
        .collect();
    assert_eq!(spheres.len(), lenses);
    for r in spheres {
        assert!((r - radius).abs() < 1e-9, "sphere radius {r} vs {radius}");
    }
    let shell: Shell<_, _, _> = Shell::extract(cshell).expect("topology is consistent");
    assert_eq!(shell.shell_condition(), ShellCondition::Closed);
}

#[test]
fn lens_array_and_mold_round_trip_through_truck() {
    let spec = Spec::from_toml(
        "[array]\nrows = 3\ncols = 2\npitch = 5\nlens_radius = 4\nthickness = 9\n[material]\nlinear_shrinkage = 0.02\n",
    )
    .unwrap();
    let design = spec.design();
    round_trip(&lens_array_solid(&design.array), 6, 4.0);
    // The mold's dimples: the 3 x 2 lenses and the default trim ring around them, 5 x 4.
    round_trip(&mold_solid(&design), 20, 4.0 / 0.98);
}
