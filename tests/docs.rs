//! The documentation is self-contained: no file of the repository points outside it, every
//! `docs/model.md §N` citation names a section that `docs/model.md` has, every `docs/*.md`
//! page named exists, and comments cite no issue numbers.
//!
//! Scanned: `README.md` and every UTF-8 file under `src/`, `tests/`, `docs/`, `benches/`,
//! `examples/`, `studies/`, `scripts/`, `schemas/` and `.ci/`.

use regex::Regex;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

const ROOTS: [&str; 9] = [
    "src", "tests", "docs", "benches", "examples", "studies", "scripts", "schemas", ".ci",
];

/// Every scanned file (relative to the crate root) with its text.
fn scanned_files() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = vec![root.join("README.md")];
    let mut stack: Vec<PathBuf> = ROOTS.iter().map(|r| root.join(r)).collect();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                paths.push(p);
            }
        }
    }
    paths.sort();
    paths
        .into_iter()
        .filter_map(|p| {
            let text = fs::read_to_string(&p).ok()?; // binary files are skipped
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            Some((rel, text))
        })
        .collect()
}

/// Line number (1-based) of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset].matches('\n').count() + 1
}

/// The section numbers of `docs/model.md`: its `## N. Title` headings.
fn model_sections(model: &str) -> BTreeSet<u32> {
    let heading = Regex::new(r"(?m)^## (\d+)\. ").unwrap();
    heading
        .captures_iter(model)
        .map(|c| c[1].parse().unwrap())
        .collect()
}

/// Every citation of a section of docs/model.md in `text`: (line, section numbers cited).
/// A citation is the page's name (a path ending in it, a relative Markdown link, or either
/// in backticks), then, possibly across a line break and a comment marker, `§N`, `§N–M` or
/// a list `§N, §M`.
fn citations(text: &str) -> Vec<(usize, Vec<u32>)> {
    let cite = Regex::new(
        r"model\.md(?:\]\([^)]*\))?`?[\s]*(?:(?://[/!]?|#)\s*)?(§\d+(?:\s*[–-]\s*\d+)?(?:,\s*§\d+(?:\s*[–-]\s*\d+)?)*)",
    )
    .unwrap();
    let part = Regex::new(r"§(\d+)(?:\s*[–-]\s*(\d+))?").unwrap();
    cite.captures_iter(text)
        .map(|c| {
            let mut sections = Vec::new();
            for p in part.captures_iter(&c[1]) {
                let a: u32 = p[1].parse().unwrap();
                let b: u32 = p.get(2).map_or(a, |m| m.as_str().parse().unwrap());
                sections.extend(a..=b.max(a));
            }
            (line_of(text, c.get(0).unwrap().start()), sections)
        })
        .collect()
}

#[test]
fn no_file_points_outside_the_repository() {
    // Built at run time so that this file does not match itself.
    let outside = format!("{}/{}", "..", "shared");
    let bad: Vec<String> = scanned_files()
        .iter()
        .flat_map(|(path, text)| {
            text.match_indices(&outside)
                .map(|(i, _)| format!("{path}:{}", line_of(text, i)))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(bad.is_empty(), "`{outside}` mentioned at {bad:?}");
}

#[test]
fn every_model_md_citation_names_an_existing_section() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = fs::read_to_string(root.join("docs/model.md")).unwrap();
    let sections = model_sections(&model);
    assert!(
        (0..=10).all(|n| sections.contains(&n)),
        "docs/model.md must keep its sections §0–§10, has {sections:?}"
    );
    let mut count = 0;
    let mut bad = Vec::new();
    for (path, text) in scanned_files() {
        if path == "docs/model.md" {
            continue; // it cites the literature's sections too (Johnson §3.4)
        }
        for (line, cited) in citations(&text) {
            count += 1;
            for n in cited {
                if !sections.contains(&n) {
                    bad.push(format!("{path}:{line}: §{n}"));
                }
            }
        }
    }
    assert!(bad.is_empty(), "citations of missing sections: {bad:?}");
    // The source files cite the model throughout; finding none means the scan is broken.
    assert!(count > 50, "only {count} citations of docs/model.md found");
}

#[test]
fn files_outside_docs_cite_the_docs_by_their_path_in_the_repository() {
    let page = Regex::new(r"(?:[\w./-]*/)?(model|architecture)\.md").unwrap();
    let mut bad = Vec::new();
    for (path, text) in scanned_files() {
        if path.starts_with("docs/") {
            continue; // pages link each other relatively
        }
        for m in page.find_iter(&text) {
            let s = m.as_str();
            if s != "docs/model.md" && s != "docs/architecture.md" {
                bad.push(format!("{path}:{}: {s}", line_of(&text, m.start())));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "cite docs/model.md or docs/architecture.md: {bad:?}"
    );
}

#[test]
fn every_docs_page_named_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let named = Regex::new(r"\bdocs/([\w-]+\.md)").unwrap();
    let mut bad = Vec::new();
    for (path, text) in scanned_files() {
        for c in named.captures_iter(&text) {
            if !root.join("docs").join(&c[1]).is_file() {
                bad.push(format!(
                    "{path}:{}: docs/{}",
                    line_of(&text, c.get(0).unwrap().start()),
                    &c[1]
                ));
            }
        }
    }
    assert!(bad.is_empty(), "pages that do not exist: {bad:?}");
}

#[test]
fn every_source_path_the_docs_name_exists() {
    // The pages and the README point readers at the code by path (`src/wheel/rigid.rs`,
    // `src/trajectory/`): after files move, each must still be there.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let named = Regex::new(r"`(src/[\w/.-]*[\w/])`").unwrap();
    let mut bad = Vec::new();
    for (path, text) in scanned_files() {
        if !(path.ends_with(".md") && (path.starts_with("docs/") || path == "README.md")) {
            continue;
        }
        for c in named.captures_iter(&text) {
            if !root.join(&c[1]).exists() {
                bad.push(format!(
                    "{path}:{}: {}",
                    line_of(&text, c.get(0).unwrap().start()),
                    &c[1]
                ));
            }
        }
    }
    assert!(bad.is_empty(), "source paths that do not exist: {bad:?}");
}

#[test]
fn comments_and_docs_cite_no_issue_numbers() {
    let issue = Regex::new(r"(?i)\bissues?\s+#?\d").unwrap();
    let mut bad = Vec::new();
    for (path, text) in scanned_files() {
        for m in issue.find_iter(&text) {
            bad.push(format!(
                "{path}:{}: {}",
                line_of(&text, m.start()),
                m.as_str()
            ));
        }
    }
    assert!(bad.is_empty(), "issue numbers cited: {bad:?}");
}

#[test]
fn the_citation_scan_reads_ranges_lists_and_line_breaks() {
    // The relative link of a docs page, spelled so that this file does not contain it.
    let link = format!("[{m}]({m})", m = concat!("model", ".md"));
    let text = format!(
        "//! a (docs/model.md §3, §7) b\n/// c docs/model.md\n/// §5 tier 2\n\
         {link} §8–9 and `docs/model.md` §10"
    );
    let text = text.as_str();
    let c = citations(text);
    assert_eq!(
        c,
        vec![
            (1, vec![3, 7]),
            (2, vec![5]),
            (4, vec![8, 9]),
            (4, vec![10])
        ]
    );
    assert!(citations("docs/model.md (the physics)").is_empty());
}
