//! Spec validation: one test per rule. Each asserts the offending key is named, with the fix, and that
//! every problem of a spec is reported at once.

use lensmold::spec::{Spec, SpecError};

const ARRAY: &str = "[array]\nrows = 3\ncols = 4\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

/// The problems of `toml`, as `key: message` lines.
fn problems(toml: &str) -> Vec<String> {
    match Spec::from_toml(toml) {
        Ok(_) => panic!("spec unexpectedly valid:\n{toml}"),
        Err(SpecError::Invalid(ps)) => ps.iter().map(|p| p.to_string()).collect(),
        Err(e) => vec![e.to_string()],
    }
}

fn with(section_line: &str) -> String {
    // Replace or add one `key = value` in the base spec.
    let (sec, kv) = section_line.split_once(':').unwrap();
    let key = kv.split('=').next().unwrap().trim();
    if sec == "array" {
        let mut out = String::new();
        let mut replaced = false;
        for l in ARRAY.lines() {
            if l.split('=').next().unwrap().trim() == key {
                out.push_str(kv);
                replaced = true;
            } else {
                out.push_str(l);
            }
            out.push('\n');
        }
        if !replaced {
            out.push_str(kv);
            out.push('\n');
        }
        out
    } else {
        format!("{ARRAY}[{sec}]\n{kv}\n")
    }
}

fn assert_problem(line: &str, key: &str, needle: &str) {
    let ps = problems(&with(line));
    assert!(
        ps.iter().any(|p| p.starts_with(key) && p.contains(needle)),
        "expected a problem for {key} containing {needle:?}, got {ps:#?}"
    );
}

#[test]
fn valid_base_spec() {
    Spec::from_toml(ARRAY).unwrap();
}

#[test]
fn non_positive_lengths() {
    assert_problem("array:pitch = 0", "array.pitch = 0.0", "finite length > 0");
    assert_problem("array:thickness = -3", "array.thickness", "finite length > 0");
    assert_problem("aperture:sheet_thickness = 0", "aperture.sheet_thickness", "> 0");
    assert_problem("mold:wall = -1", "mold.wall", "> 0");
    assert_problem("mold:floor = 0", "mold.floor", "> 0");
    assert_problem("mold:pour_margin = 0", "mold.pour_margin", "> 0");
    assert_problem("mold:tolerance = 0", "mold.tolerance", "> 0");
    assert_problem("mesh:max_deviation = 0", "mesh.max_deviation", "> 0");
}

#[test]
fn non_finite_lengths() {
    assert_problem("array:lens_radius = inf", "array.lens_radius = inf", "finite");
    assert_problem("array:pitch = nan", "array.pitch = NaN", "finite");
}

#[test]
fn zero_rows_or_cols() {
    assert_problem("array:rows = 0", "array.rows = 0", "at least 1");
    assert_problem("array:cols = 2.5", "array.cols = 2.5", "whole number");
}

#[test]
fn radius_must_cover_the_cell() {
    assert_problem("array:lens_radius = 4.9", "array.lens_radius = 4.9", "half-diagonal 4.9497");
}

#[test]
fn thickness_must_exceed_the_corner_sag() {
    assert_problem("array:thickness = 1.5", "array.thickness = 1.5", "corner sag");
}

#[test]
fn refractive_index_above_one() {
    assert_problem("material:refractive_index = 1.0", "material.refractive_index = 1.0", "(1, 5)");
}

#[test]
fn poisson_ratio_range() {
    assert_problem("material:poisson_ratio = 0.5", "material.poisson_ratio = 0.5", "(-1, 0.5)");
    assert_problem("material:poisson_ratio = -1", "material.poisson_ratio", "(-1, 0.5)");
}

#[test]
fn shore_and_shrinkage_ranges() {
    assert_problem("material:shore_a = 120", "material.shore_a", "[0, 100]");
    assert_problem("material:linear_shrinkage = 0.2", "material.linear_shrinkage", "[0, 0.1)");
}

#[test]
fn hole_smaller_than_pitch() {
    assert_problem("aperture:hole_diameter = 7", "aperture.hole_diameter = 7.0", "smaller than array.pitch");
}

#[test]
fn kerf_below_hole() {
    assert_problem("aperture:kerf = 0.5", "aperture.kerf = 0.5", "smaller than aperture.hole_diameter");
    assert_problem("aperture:kerf = -0.1", "aperture.kerf", ">= 0");
}

#[test]
fn fill_index_range() {
    assert_problem("aperture:fill_index = 0.9", "aperture.fill_index", "[1, 5)");
}

#[test]
fn mesh_finer_than_tolerance() {
    assert_problem("mesh:max_deviation = 0.06", "mesh.max_deviation = 0.06", "mold.tolerance");
}

#[test]
fn array_too_large() {
    let ps = problems("[array]\nrows = 1000\ncols = 1000\npitch = 7\nlens_radius = 7.5\nthickness = 23\n");
    assert!(ps.iter().any(|p| p.starts_with("array.rows") && p.contains("too large")), "{ps:#?}");
    // Within the lens limit but too fine a mesh for memory.
    let ps = problems("[array]\nrows = 300\ncols = 300\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[mesh]\nmax_deviation = 0.0001\n");
    assert!(ps.iter().any(|p| p.starts_with("mesh.max_deviation") && p.contains("triangles")), "{ps:#?}");
}

#[test]
fn missing_array_section_and_keys() {
    let ps = problems("name = \"x\"\n");
    assert!(ps.iter().any(|p| p.starts_with("array:") && p.contains("required")), "{ps:#?}");
    let ps = problems("[array]\nrows = 3\ncols = 3\npitch = 7\nthickness = 23\n");
    assert!(ps.iter().any(|p| p.starts_with("array.lens_radius") && p.contains("is required")), "{ps:#?}");
}

#[test]
fn wrong_types() {
    assert_problem("material:refractive_index = \"high\"", "material.refractive_index = \"high\"", "must be a number");
    assert_problem("material:name = 3", "material.name = 3", "string");
}

#[test]
fn unknown_keys_suggest_the_closest() {
    assert_problem("array:lens_radus = 7.5", "array.lens_radus", "did you mean `array.lens_radius`");
    // A known key in the wrong section points to where it belongs.
    assert_problem("array:tolerance = 0.05", "array.tolerance", "did you mean `mold.tolerance`");
    let ps = problems(&format!("{ARRAY}[moldd]\nwall = 3\n"));
    assert!(ps.iter().any(|p| p.starts_with("moldd") && p.contains("[mold]")), "{ps:#?}");
}

#[test]
fn bad_name() {
    let ps = problems(&format!("name = \"../etc\"\n{ARRAY}"));
    assert!(ps.iter().any(|p| p.starts_with("name")), "{ps:#?}");
}

#[test]
fn every_problem_is_reported_at_once() {
    let ps = problems(
        "[array]\nrows = 0\ncols = 3\npitch = 7\nlens_radius = 3\nthickness = 23\n[material]\npoisson_ratio = 0.7\n[aperture]\nhole_diameter = 9\n",
    );
    for key in ["array.rows", "array.lens_radius", "material.poisson_ratio", "aperture.hole_diameter"] {
        assert!(ps.iter().any(|p| p.starts_with(key)), "{key} missing from {ps:#?}");
    }
}

#[test]
fn toml_syntax_error_is_one_clear_error() {
    match Spec::from_toml("[array\nrows = 3") {
        Err(SpecError::Toml(e)) => assert!(e.to_string().contains("line 1"), "{e}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn corner_relief_must_fit() {
    assert_problem("mold:corner_radius = 0", "mold.corner_radius", "> 0");
    // Reach = offset + r ≈ 1.57 r: 12 mm reliefs do not fit a 15 mm wall.
    assert_problem("mold:corner_radius = 12", "mold.corner_radius = 12.0", "into the wall");
    // Set by hand (unset, it follows the pitch: `spec::tests`).
    let ps =
        problems("[array]\nrows = 3\ncols = 3\npitch = 1\nlens_radius = 1\nthickness = 3\n[mold]\ncorner_radius = 3\n");
    assert!(ps.iter().any(|p| p.starts_with("mold.corner_radius = 3.0") && p.contains("2 x array.pitch")), "{ps:#?}");
}

#[test]
fn optics_kappa_t_must_be_a_list_of_numbers() {
    assert_problem("optics:kappa_t = 0.05", "optics.kappa_t = 0.05", "list of numbers");
    assert_problem("optics:kappa_t = [0, \"flat\"]", "optics.kappa_t[1] = \"flat\"", "must be a number");
}

#[test]
fn optics_kappa_t_must_not_be_empty() {
    assert_problem("optics:kappa_t = []", "optics.kappa_t = []", "at least one curvature");
}

#[test]
fn optics_kappa_t_beyond_the_fold() {
    assert_problem("optics:kappa_t = [0, -0.5]", "optics.kappa_t[1] = -0.5", "> -0.5");
    assert_problem("optics:kappa_t = [nan]", "optics.kappa_t[0] = NaN", "finite");
}

#[test]
fn optics_scene_distance_above_the_lenses() {
    // 2 x array.thickness = 46 mm is the bound; 40 is inside it, 0 and negative are not distances.
    assert_problem("optics:scene_distance = 40", "optics.scene_distance = 40.0", "greater than 46.0");
    assert_problem("optics:scene_distance = -5", "optics.scene_distance = -5.0", "\"infinity\"");
    let s = Spec::from_toml(&with("optics:scene_distance = 200")).unwrap();
    assert_eq!(s.optics().scene_distance, Some(200.0));
    let s = Spec::from_toml(&with("optics:scene_distance = \"infinity\"")).unwrap();
    assert_eq!(s.optics().scene_distance, None);
}

#[test]
fn optics_scene_distance_word_is_infinity() {
    assert_problem(
        "optics:scene_distance = \"far\"",
        "optics.scene_distance = \"far\"",
        "only word accepted is \"infinity\"",
    );
}

#[test]
fn optics_fov_energy_range() {
    assert_problem("optics:fov_energy = 1.2", "optics.fov_energy = 1.2", "must be in (0, 1)");
    assert_problem("optics:fov_energy = 0", "optics.fov_energy = 0.0", "fix: use 0.85");
}

#[test]
fn optics_rel_tol_range() {
    assert_problem("optics:rel_tol = 0", "optics.rel_tol = 0.0", "must be in (0, 1)");
    assert_problem("optics:rel_tol = 1", "optics.rel_tol = 1.0", "fix: use 1e-3");
}

#[test]
fn optics_front_names() {
    assert_problem("optics:front = \"sphere\"", "optics.front = \"sphere\"", "\"exact\"");
}

#[test]
fn optics_seed_is_a_whole_number() {
    assert_problem("optics:seed = -1", "optics.seed = -1", "whole number >= 0");
    assert_problem("optics:seed = 1.5", "optics.seed = 1.5", "whole number");
}

#[test]
fn optics_max_rays_is_positive() {
    assert_problem("optics:max_rays = 0", "optics.max_rays = 0", "whole number >= 1");
}

#[test]
fn optics_fresnel_is_a_boolean() {
    assert_problem("optics:fresnel = \"yes\"", "optics.fresnel = \"yes\"", "true or false");
    assert_problem("optics:fresnel = 1", "optics.fresnel = 1", "true or false");
    assert!(Spec::from_toml(&with("optics:fresnel = true")).unwrap().optics().fresnel);
}

#[test]
fn optics_unknown_key_suggests() {
    assert_problem("optics:rel_tolerance = 1e-3", "optics.rel_tolerance", "did you mean `optics.rel_tol`");
}

#[test]
fn mesh_deviation_below_the_f32_floor() {
    // One lens in a 100 mm wall: the mold's coordinates reach 107 mm, where f32 spacing is 7.6e-6 mm
    // (3.8e-6 in z at 36 mm): a stored vertex moves by up to √(2·3.8² + 1.9²)e-6 = 5.7e-6 mm, floor 1.14e-5.
    let base = crate::mesh_deviation::F32_FLOOR;
    let ps = problems(&crate::cases::Case { max_dev: 1.1e-5, ..base }.toml());
    assert!(
        ps.iter().any(|p| p.starts_with("mesh.max_deviation") && p.contains("f32") && p.contains("1.14e-5")),
        "{ps:#?}"
    );
    assert!(Spec::from_toml(&crate::cases::Case { max_dev: 1.15e-5, ..base }.toml()).is_ok());
}

#[test]
fn radius_at_the_half_diagonal_is_an_error() {
    // 5/√2 = 3.5355339 mm: equal (to the digits given) and just below are errors, a hair above is valid.
    let spec = |r: f64| format!("[array]\nrows = 1\ncols = 1\npitch = 5\nlens_radius = {r}\nthickness = 6\n");
    for r in [3.5355339, 3.5355, 3.0] {
        let ps = problems(&spec(r));
        assert!(ps.iter().any(|p| p.starts_with("array.lens_radius") && p.contains("half-diagonal")), "R {r}: {ps:#?}");
    }
    assert!(Spec::from_toml(&spec(3.5356)).is_ok());
}
