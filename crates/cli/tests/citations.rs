//! Everything the code, the docs and the report cite must be findable by a reader of the
//! repository: the thesis (by section, equation or figure), the original projects (by repository,
//! file and commit), or a file in the repository. This test scans every `.rs` and `.md` file for
//! citations of notes that live outside the repository (design notes, issue numbers) and for
//! references to repository files that do not exist, and names each offending file and line.

use std::path::{Path, PathBuf};

/// Citation forms of material that is not in the repository, matched case-insensitively (this
/// file itself is not scanned).
const FORBIDDEN: [&str; 6] = [
    concat!("spec", " §"),
    concat!("spec", "/"),
    concat!("theory", ".md"),
    concat!("shared", "/spec"),
    concat!("the ", "spec's"),
    concat!("/work", "/"),
];

/// Known citations in files that other work owns and has not yet rewritten: (path, text).
/// Each must still occur (so the entry is removed once it is fixed). Empty today.
const PENDING: [(&str, &str); 0] = [];

fn source_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if path.is_dir() {
            // Build outputs, version control, generated reports and virtual environments.
            if name == "target" || name.starts_with('.') || name == "report" || name == "node_modules" {
                continue;
            }
            source_files(&path, out);
        } else if name.ends_with(".rs") || name.ends_with(".md") {
            out.push(path);
        }
    }
}

/// The word "issue" (or "issues") followed by a number or `#` and a number: an entry of a tracker
/// the reader cannot see.
/// Links into a public tracker (`.../issues/210`) are allowed.
fn cites_an_issue_number(lower: &str) -> bool {
    let bytes = lower.as_bytes();
    let mut from = 0;
    while let Some(pos) = lower[from..].find("issue") {
        let start = from + pos;
        let mut i = start + "issue".len();
        let word_start = start == 0 || !bytes[start - 1].is_ascii_alphanumeric();
        if i < bytes.len() && bytes[i] == b's' {
            i += 1;
        }
        if word_start && i < bytes.len() && bytes[i] == b' ' {
            i += 1;
            if i < bytes.len() && bytes[i] == b'#' {
                i += 1;
            }
            if i < bytes.len() && bytes[i].is_ascii_digit() {
                return true;
            }
        }
        from = start + 1;
    }
    false
}

/// `the spec` cited as a document: followed by punctuation or the end of the line ("see the
/// spec)"), not `the spectrum` nor a registry's `the spec of `id``.
fn cites_the_spec(lower: &str) -> bool {
    let needle = concat!("the ", "spec");
    let mut from = 0;
    while let Some(pos) = lower[from..].find(needle) {
        let end = from + pos + needle.len();
        if lower.as_bytes().get(end).is_none_or(|c| matches!(c, b')' | b',' | b'.' | b';' | b':')) {
            return true;
        }
        from = end;
    }
    false
}

/// Every `docs/NAME.md` mentioned in the line.
fn docs_mentions(line: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(pos) = line[from..].find("docs/") {
        let start = from + pos;
        let rest = &line[start + "docs/".len()..];
        let name_len = rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_')).unwrap_or(rest.len());
        if rest[name_len..].starts_with(".md") && name_len > 0 {
            // Only repository-relative mentions: not `foo/docs/x.md` of another project.
            let before = line[..start].chars().last();
            if before.is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '/' || c == '.' || c == '-')) {
                found.push(format!("docs/{}.md", &rest[..name_len]));
            }
        }
        from = start + 1;
    }
    found
}

/// Relative targets of markdown links `[text](target)` in the line.
fn markdown_links(line: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(pos) = line[from..].find("](") {
        let start = from + pos + 2;
        let Some(len) = line[start..].find(')') else { break };
        let target = line[start..start + len].trim();
        let external = target.contains("://") || target.starts_with("mailto:") || target.starts_with('#');
        if !external && !target.is_empty() {
            let path = target.split('#').next().unwrap_or(target);
            found.push(path.to_owned());
        }
        from = start + len;
    }
    found
}

#[test]
fn every_citation_can_be_found_in_the_repository() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = root.canonicalize().unwrap_or(root);
    let mut files = Vec::new();
    source_files(&root, &mut files);
    assert!(files.len() > 50, "found only {} files under {}", files.len(), root.display());
    let mut problems = Vec::new();
    let mut pending_seen = [false; PENDING.len()];
    for file in &files {
        let rel = file.strip_prefix(&root).unwrap_or(file).to_string_lossy().replace('\\', "/");
        if rel == "crates/cli/tests/citations.rs" {
            // This file spells out the forms it looks for.
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap_or_default();
        let is_markdown = rel.ends_with(".md");
        for (line_idx, line) in text.lines().enumerate() {
            let at = format!("{rel}:{}", line_idx + 1);
            let lower = line.to_lowercase();
            let mut cited = Vec::new();
            for pattern in FORBIDDEN {
                if lower.contains(pattern) {
                    cited.push(format!("cites `{pattern}`"));
                }
            }
            if cites_an_issue_number(&lower) {
                cited.push("cites an issue number".to_owned());
            }
            if cites_the_spec(&lower) {
                cited.push(format!("cites `{}`", concat!("the ", "spec")));
            }
            if !cited.is_empty() {
                if let Some(idx) = PENDING.iter().position(|(path, pat)| *path == rel && lower.contains(&pat.to_lowercase())) {
                    pending_seen[idx] = true;
                } else {
                    problems.extend(cited.into_iter().map(|what| format!("{at}: {what}: {}", line.trim())));
                }
            }
            for doc in docs_mentions(line) {
                if !root.join(&doc).is_file() {
                    problems.push(format!("{at}: mentions `{doc}`, which does not exist"));
                }
            }
            if is_markdown {
                for target in markdown_links(line) {
                    let resolved = file.parent().unwrap_or(&root).join(&target);
                    if !resolved.exists() {
                        problems.push(format!("{at}: links `{target}`, which does not exist"));
                    }
                }
            }
        }
    }
    for ((path, pat), seen) in PENDING.iter().zip(pending_seen) {
        if !seen {
            problems.push(format!("{path}: the pending citation `{pat}` is gone; remove it from PENDING"));
        }
    }
    assert!(problems.is_empty(), "{} citation problems:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn the_detectors_tell_citations_from_ordinary_words() {
    assert!(cites_an_issue_number(concat!("as ", "issue", " 3 says")));
    assert!(cites_an_issue_number(concat!("(", "issue", " #7, item 8)")));
    assert!(cites_an_issue_number(concat!("issues", " 2 and 4")));
    assert!(!cites_an_issue_number("https://github.com/chemgymrl/chemgymrl/issues/210"));
    assert!(!cites_an_issue_number("the real issue is jensen"));
    assert!(!cites_an_issue_number("tissue 3"));
    assert!(cites_the_spec(concat!("see the ", "spec")));
    assert!(cites_the_spec(concat!("(an indexing bug, see the ", "spec)")));
    assert!(!cites_the_spec("outside the spectral window"));
    assert!(!cites_the_spec("/// the spec of `id`."));
    assert_eq!(docs_mentions("see `docs/heat.md` and docs/chem-lab.md."), vec!["docs/heat.md", "docs/chem-lab.md"]);
    assert!(docs_mentions("gymnasium/docs/envs.md").is_empty());
    assert_eq!(markdown_links("[chem](chem.md#speed), [web](https://x.org/a.md), [top](#top)"), vec!["chem.md"]);
}
