//! Imports point down: every `crate::<module>` a source file names (outside its `#[cfg(test)]`
//! module and its comments) is a module below its own in ARCHITECTURE.md's layer list, the line that
//! starts `Layers, top to bottom:`. The list is read from the document, so the two cannot disagree;
//! every top-level module of `src/` must be in it.

use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The layer list of ARCHITECTURE.md, top first.
fn layers() -> Vec<String> {
    let doc = std::fs::read_to_string(Path::new(ROOT).join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let line = doc
        .lines()
        .find(|l| l.starts_with("Layers, top to bottom:"))
        .expect("ARCHITECTURE.md has a line `Layers, top to bottom: ...`");
    line.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

/// The top-level modules of `src/`: its folders and its `.rs` files but `lib.rs` and `main.rs`.
fn modules() -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(Path::new(ROOT).join("src"))
        .expect("src/")
        .map(|e| e.expect("entry").path())
        .filter_map(|p| {
            let name = p.file_stem()?.to_str()?.to_string();
            (p.is_dir() || (p.extension()? == "rs" && name != "lib" && name != "main")).then_some(name)
        })
        .collect();
    out.sort();
    out
}

fn rust_files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let mut entries: Vec<PathBuf> =
            std::fs::read_dir(path).expect("dir").map(|e| e.expect("entry").path()).collect();
        entries.sort();
        for p in entries {
            rust_files(&p, out);
        }
    } else if path.is_file() && path.extension().is_some_and(|e| e == "rs") {
        out.push(path.to_path_buf());
    }
}

/// The crate modules `text` names as `crate::<module>` in code: comment lines are skipped, and so is
/// everything from a `#[cfg(test)]` that opens a `mod` (the test module, last in a file, may build
/// its fixtures from any layer). A grouped `crate::{…}` is reported as `{`, so the test asks for one
/// `use` line per module rather than parse it.
fn named_modules(text: &str) -> Vec<(usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]")
            && lines[i + 1..]
                .iter()
                .map(|l| l.trim_start())
                .find(|l| !l.is_empty() && !l.starts_with("#["))
                .is_some_and(|l| l.starts_with("mod ") || l.starts_with("pub mod ") || l.starts_with("pub(crate) mod "))
        {
            break;
        }
        if t.starts_with("//") {
            continue;
        }
        for (at, _) in line.match_indices("crate::") {
            let rest = &line[at + "crate::".len()..];
            let name: String =
                rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '{').collect();
            let name = if name.starts_with('{') { "{".to_string() } else { name };
            out.push((i + 1, name));
        }
    }
    out
}

/// Every upward (or grouped) import in `src/`, as `file:line: module -> named`.
fn upward_imports(layers: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for (own_rank, own) in layers.iter().enumerate() {
        let dir = Path::new(ROOT).join("src").join(own);
        let mut files = Vec::new();
        rust_files(&dir, &mut files);
        rust_files(&dir.with_extension("rs"), &mut files);
        for file in files {
            let text = std::fs::read_to_string(&file).expect("source file");
            for (line, name) in named_modules(&text) {
                let Some(rank) = layers.iter().position(|l| *l == name) else {
                    if name == "{" {
                        out.push(format!("{}:{line}: {own} -> crate::{{…}} (one use line per module)", rel(&file)));
                    }
                    continue;
                };
                if rank < own_rank {
                    out.push(format!("{}:{line}: {own} -> {name}", rel(&file)));
                }
            }
        }
    }
    out
}

fn rel(p: &Path) -> String {
    p.strip_prefix(ROOT).unwrap_or(p).display().to_string()
}

#[test]
fn every_module_is_in_the_documented_layer_list_once() {
    let layers = layers();
    let mut listed = layers.clone();
    listed.sort();
    listed.dedup();
    assert_eq!(listed.len(), layers.len(), "a module listed twice in {layers:?}");
    assert_eq!(listed, modules(), "ARCHITECTURE.md's layer list and src/'s modules differ");
}

#[test]
fn no_module_imports_a_module_above_it() {
    let up = upward_imports(&layers());
    assert!(up.is_empty(), "upward imports (ARCHITECTURE.md, Layers):\n{}", up.join("\n"));
}

/// The scanner sees what it must: an upward path in code, not in a comment nor in the test module,
/// and a grouped import.
#[test]
fn the_scanner_finds_upward_paths_in_code_only() {
    let text = "//! see [`crate::cli`]\nuse crate::geometry::mesh::TriMesh;\nfn f() { crate::report::x(); }\n\
                use crate::{a, b};\n#[cfg(test)]\n#[allow(unused)]\nmod tests {\n    use crate::spec::Spec;\n}\n";
    let names: Vec<String> = named_modules(text).into_iter().map(|(_, n)| n).collect();
    assert_eq!(names, ["geometry", "report", "{"]);
    let layers: Vec<String> = ["report", "geometry"].map(String::from).to_vec();
    let ranks: Vec<Option<usize>> = names.iter().map(|n| layers.iter().position(|l| l == n)).collect();
    assert_eq!(ranks, [Some(1), Some(0), None], "geometry below report: a geometry file naming report is upward");
}
