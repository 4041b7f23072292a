//! Golden files: the text outputs of `lensmold build tests/fixtures/golden-2x3.toml`, byte for byte
//! against the checked-in copies in `tests/golden/`, so any change to what a CAD program, laser or
//! machinist receives shows up as a diff to review. After an intended change, refresh and review:
//!
//! ```sh
//! UPDATE_EXPECT=1 cargo test --release --test it golden
//! git diff tests/golden/
//! ```
//!
//! The STL and glB files are binary and their bytes follow from the same triangles; what they hold
//! is judged by `mesh_deviation`, `outputs` and `gltf` instead.

use std::path::PathBuf;

use expect_test::expect_file;

use crate::cli_util::Dir;
use crate::interop::{fixture, manifest_dir};

/// The files compared, as `lensmold build` names them.
const FILES: [&str; 7] = [
    "lens-array.step",
    "mold.step",
    "aperture-sheet.step",
    "aperture-sheet.dxf",
    "aperture-sheet.svg",
    "mold-drawing.dxf",
    "mold-drawing.svg",
];

fn golden(name: &str) -> PathBuf {
    manifest_dir().join("tests").join("golden").join(name)
}

#[test]
fn golden_2x3_outputs_are_byte_identical() {
    let dir = Dir::new();
    dir.command().arg("build").arg(fixture("golden-2x3.toml")).args(["-o", "out", "-q"]).run().assert_success();
    let outputs: Vec<(&str, Vec<u8>)> = FILES.iter().map(|&f| (f, dir.read(&format!("out/{f}")))).collect();
    // Name every file that differs before the first diff is shown.
    let differ: Vec<&str> = outputs
        .iter()
        .filter(|(f, bytes)| std::fs::read(golden(f)).ok().as_ref() != Some(bytes))
        .map(|(f, _)| *f)
        .collect();
    if !differ.is_empty() {
        eprintln!("differ from tests/golden/: {differ:?}");
    }
    for (f, bytes) in &outputs {
        let text = std::str::from_utf8(bytes).unwrap_or_else(|e| panic!("{f} is not UTF-8: {e}"));
        expect_file![golden(f)].assert_eq(text);
        // expect-test compares with CRLF folded to LF; the files must match to the byte.
        assert_eq!(std::fs::read(golden(f)).unwrap(), *bytes, "{f}: the bytes differ from tests/golden/{f}");
    }
}
