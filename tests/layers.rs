//! The stages import only downwards (docs/architecture.md, "Folders"): each folder of `src/`
//! may use the folders listed before it in [`LAYERS`] and the crate root (`Error`,
//! `Result`, `MODEL_VERSION`, `fault`), never one listed after it, so there is no import
//! cycle between folders. The binary's `cli/` sits above them all.
//!
//! Read from the source text: every `crate::name` outside comments, including the names
//! of a grouped `use crate::{a::…, b::…}`.

use regex::Regex;
use std::fs;
use std::path::Path;

/// The folders of `src/` from the lowest to the highest.
const LAYERS: [&str; 16] = [
    "io",
    "cache",
    "spectral",
    "study",
    "store",
    "track",
    "green",
    "geometry",
    "wheel",
    "contact",
    "trajectory",
    "interaction",
    "noise",
    "pipeline",
    "plot",
    "engine",
];

/// Folders outside the order: the command-line binary, which may use every stage.
const ABOVE_ALL: [&str; 1] = ["cli"];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a line without its comment (a `//` outside a string literal ends it).
fn code_of(line: &str) -> &str {
    let mut in_str = false;
    let b = line.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'\\' if in_str => i += 1,
            b'"' => in_str = !in_str,
            b'/' if !in_str && b.get(i + 1) == Some(&b'/') => return &line[..i],
            _ => {}
        }
        i += 1;
    }
    line
}

/// (file, line number, imported folder) for every reference of a folder to another one.
fn references(folder: &str) -> Vec<(String, usize, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&root.join(folder), &mut files);
    files.sort();
    let single = Regex::new(r"\bcrate::([a-z_][a-z0-9_]*)").unwrap();
    let group = Regex::new(r"\bcrate::\{([^}]*)").unwrap();
    let head = Regex::new(r"(?:^|,)\s*([a-z_][a-z0-9_]*)").unwrap();
    let mut out = Vec::new();
    for f in files {
        let text = fs::read_to_string(&f).unwrap();
        let rel = f.strip_prefix(&root).unwrap().display().to_string();
        // A grouped `use crate::{…}` may span lines: join the code first, keeping line
        // numbers by offsets.
        let mut code = String::new();
        let mut starts = Vec::new();
        for line in text.lines() {
            starts.push(code.len());
            code.push_str(code_of(line));
            code.push('\n');
        }
        let line_of = |at: usize| starts.partition_point(|&s| s <= at);
        for m in single.captures_iter(&code) {
            let name = m.get(1).unwrap();
            out.push((
                rel.clone(),
                line_of(name.start()),
                name.as_str().to_string(),
            ));
        }
        for m in group.captures_iter(&code) {
            let inner = m.get(1).unwrap();
            for h in head.captures_iter(inner.as_str()) {
                let name = h.get(1).unwrap();
                let at = inner.start() + name.start();
                out.push((rel.clone(), line_of(at), name.as_str().to_string()));
            }
        }
    }
    out
}

/// The imports of `folder` that go to a folder at or above it.
fn violations(folder: &str) -> Vec<String> {
    let rank = |name: &str| LAYERS.iter().position(|&l| l == name);
    let own = rank(folder).expect("a layered folder");
    references(folder)
        .into_iter()
        .filter(|(_, _, name)| name != folder)
        .filter_map(|(file, line, name)| {
            let r = rank(&name)?;
            (r > own).then(|| format!("src/{file}:{line}: {folder} uses crate::{name}"))
        })
        .collect()
}

#[test]
fn every_folder_of_src_has_a_place_in_the_order() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut unplaced = Vec::new();
    for e in fs::read_dir(&root).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if !LAYERS.contains(&name.as_str()) && !ABOVE_ALL.contains(&name.as_str()) {
                unplaced.push(name);
            }
        }
    }
    assert!(
        unplaced.is_empty(),
        "folders of src/ missing from the layer order of tests/layers.rs and \
         docs/architecture.md: {unplaced:?}"
    );
}

#[test]
fn stages_import_only_downwards() {
    let all: Vec<String> = LAYERS.iter().flat_map(|f| violations(f)).collect();
    assert!(
        all.is_empty(),
        "imports against the layer order (lowest first: {}):\n{}",
        LAYERS.join(" → "),
        all.join("\n")
    );
}

#[test]
fn the_scan_sees_single_and_grouped_imports_and_skips_comments() {
    // The scan itself, on the text forms it must recognise.
    assert_eq!(code_of("use crate::a; // crate::b"), "use crate::a; ");
    assert_eq!(
        code_of(r#"let s = "//"; crate::c"#),
        r#"let s = "//"; crate::c"#
    );
    assert_eq!(code_of("/// [`crate::engine`]"), "");
    // The lowest folder imports nothing of the crate's stages, the highest imports many.
    assert!(references("io")
        .iter()
        .all(|(_, _, n)| !LAYERS.contains(&n.as_str())));
    let engine: Vec<String> = references("engine").into_iter().map(|r| r.2).collect();
    for used in ["study", "store", "pipeline", "cache"] {
        assert!(engine.iter().any(|n| n == used), "engine uses {used}");
    }
}
