//! One home for each fact the docs restate: the diagnostic codes (one table in
//! `nhpid_spec::codes`, listed exactly by the docs' code tables, never written as literals
//! elsewhere) and the documents the sources cite (each must exist in the repository).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// Whether `s` is a diagnostic code: `E` or `W` and four digits.
fn is_code(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() == 5 && (b[0] == b'E' || b[0] == b'W') && b[1..].iter().all(u8::is_ascii_digit)
}

/// The codes in the first column of a Markdown table (`| E0001 | … |` rows).
fn table_codes(doc: &str) -> BTreeSet<String> {
    doc.lines()
        .filter_map(|l| l.strip_prefix("| ")?.split(" |").next())
        .filter(|c| is_code(c))
        .map(str::to_string)
        .collect()
}

/// Every `.rs` file of the workspace's sources, tests and examples (not `target/`).
fn rust_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name();
            if p.is_dir() {
                if name != "target" && name != ".git" {
                    walk(&p, out);
                }
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    for dir in ["src", "codegen", "runtime", "tests", "examples"] {
        walk(&root().join(dir), &mut out);
    }
    assert!(out.len() > 50, "found only {} Rust files", out.len());
    out
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root()).unwrap_or(p).display().to_string()
}

#[test]
fn the_code_table_is_every_code_and_the_docs_list_exactly_it() {
    let all: BTreeSet<String> = nhpid_spec::codes::ALL
        .iter()
        .map(|c| c.to_string())
        .collect();
    assert_eq!(
        all.len(),
        nhpid_spec::codes::ALL.len(),
        "a code twice in ALL"
    );
    // Every code constant of the module is in ALL.
    let consts: BTreeSet<String> = read("codegen/spec/src/codes.rs")
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub const ")?.split('"').nth(1))
        .filter(|c| is_code(c))
        .map(str::to_string)
        .collect();
    assert_eq!(consts, all, "codes.rs constants vs codes::ALL");
    assert_eq!(
        table_codes(&read("docs/spec-language.md")),
        all,
        "docs/spec-language.md's code table vs codes::ALL"
    );
    let geometry: BTreeSet<String> = all.iter().filter(|c| &c[1..3] == "09").cloned().collect();
    assert_eq!(
        table_codes(&read("docs/model.md")),
        geometry,
        "docs/model.md's code table vs the E09xx/W09xx codes of codes::ALL"
    );
}

#[test]
fn no_code_is_written_as_a_literal_outside_the_table() {
    // Product code only: tests and doc examples may spell a code to assert on it.
    let mut found = Vec::new();
    for path in rust_files() {
        let r = rel(&path);
        if r.ends_with("codes.rs") || r.starts_with("tests/") || r.contains("/tests/") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let mut in_tests = false;
        for (i, line) in text.lines().enumerate() {
            let t = line.trim_start();
            if t.starts_with("#[cfg(test)]") {
                in_tests = true; // unit tests sit at the end of a file
            }
            if in_tests || t.starts_with("//") {
                continue;
            }
            for piece in line.split('"').skip(1).step_by(2) {
                if is_code(piece) {
                    found.push(format!("{r}:{}: \"{piece}\"", i + 1));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "diagnostic codes as string literals (use a nhpid_spec::codes constant):\n{}",
        found.join("\n")
    );
}

#[test]
fn every_document_a_comment_cites_exists() {
    let mut missing = Vec::new();
    let mut cited = 0;
    for path in rust_files() {
        let text = std::fs::read_to_string(&path).unwrap();
        for (i, line) in text.lines().enumerate() {
            let Some(comment) = line.trim_start().strip_prefix("//") else {
                continue;
            };
            for word in comment.split(|c: char| !(c.is_alphanumeric() || "._/-".contains(c))) {
                let Some(doc) = word.strip_suffix(".md") else {
                    continue;
                };
                cited += 1;
                let doc = format!("{}.md", doc.trim_start_matches("./"));
                // Repository-relative, or relative to the citing file.
                let here = path.parent().unwrap().join(&doc);
                if !root().join(&doc).is_file() && !here.is_file() {
                    missing.push(format!("{}:{}: {doc}", rel(&path), i + 1));
                }
            }
        }
    }
    assert!(
        cited >= 3,
        "found only {cited} citations: is the scan broken?"
    );
    assert!(
        missing.is_empty(),
        "comments cite documents that are not in the repository:\n{}",
        missing.join("\n")
    );
}

/// The Markdown documents: the README and everything under `docs/` (the benchmark pages too).
fn markdown_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut out);
    out
}

/// The targets of the inline links `[text](target)` of a Markdown text.
fn link_targets(doc: &str) -> Vec<String> {
    doc.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .map(|t| t.split_whitespace().next().unwrap_or("").to_string())
        .collect()
}

#[test]
fn every_relative_link_in_the_docs_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for doc in markdown_files() {
        let text = std::fs::read_to_string(&doc).unwrap();
        for target in link_targets(&text) {
            if target.is_empty() || target.starts_with('#') || target.contains("://") {
                continue;
            }
            let file = target.split('#').next().unwrap();
            checked += 1;
            if !doc.parent().unwrap().join(file).exists() {
                broken.push(format!("{}: {target}", rel(&doc)));
            }
        }
    }
    assert!(checked > 20, "found only {checked} links");
    assert!(
        broken.is_empty(),
        "links to missing files:\n{}",
        broken.join("\n")
    );
}

#[test]
fn link_targets_are_read_from_inline_links() {
    assert_eq!(
        link_targets("see [a](docs/a.md) and ![p](img/p.svg \"t\"), [b](#x)."),
        ["docs/a.md", "img/p.svg", "#x"]
    );
}
