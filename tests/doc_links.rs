//! Every relative link of the repository's Markdown (README, CHANGELOG,
//! `docs/` and the rest) names a file that exists and, into a Markdown
//! file, a heading it has: moving a section or renaming a file breaks this
//! test, not a reader's click.

use std::collections::{HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The Markdown files under `dir`, leaving out build output, run output and
/// hidden folders.
fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if !(name.starts_with('.') || name == "target" || name == "out" || name.contains("venv")) {
                markdown_files(&path, out);
            }
        } else if name.ends_with(".md") {
            out.push(path);
        }
    }
}

/// The lines outside fenced code blocks, numbered from 1.
fn prose(text: &str) -> Vec<(usize, &str)> {
    let mut fenced = false;
    let mut lines = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            lines.push((i + 1, line));
        }
    }
    lines
}

/// `line` without its inline code spans.
fn without_code(line: &str) -> String {
    let mut out = String::new();
    for (i, part) in line.split('`').enumerate() {
        if i % 2 == 0 {
            out.push_str(part);
        }
    }
    out
}

/// The links of `s`: the text with each `(target)` after a `]` and every
/// `[` taken out, and the targets.
fn split_links(s: &str) -> (String, Vec<String>) {
    let (mut text, mut targets) = (String::new(), Vec::new());
    let mut rest = s;
    while let Some(i) = rest.find("](") {
        let Some(j) = rest[i + 2..].find(')') else { break };
        text.push_str(&rest[..i]);
        targets.push(rest[i + 2..i + 2 + j].to_string());
        rest = &rest[i + 2 + j + 1..];
    }
    text.push_str(rest);
    (text.replace('[', ""), targets)
}

/// The anchors GitHub gives the headings of a Markdown text: lower case,
/// only letters, digits, `_`, `-` and spaces kept, spaces as `-`, and a
/// repeated anchor suffixed `-1`, `-2`, ...
fn anchors(text: &str) -> HashSet<String> {
    let mut out = HashSet::new();
    for (_, line) in prose(text) {
        let Some(title) = line.strip_prefix('#') else { continue };
        let title = title.trim_start_matches('#');
        if !title.starts_with(' ') {
            continue;
        }
        let title = split_links(&title.trim().replace('`', "")).0.to_lowercase();
        let base: String = title
            .chars()
            .filter(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | ' '))
            .map(|c| if c == ' ' { '-' } else { c })
            .collect();
        let mut anchor = base.clone();
        let mut k = 0;
        while out.contains(&anchor) {
            k += 1;
            anchor = format!("{base}-{k}");
        }
        out.insert(anchor);
    }
    out
}

/// The link targets of a prose line, outside inline code.
fn targets(line: &str) -> Vec<String> {
    split_links(&without_code(line)).1
}

#[test]
fn every_relative_link_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    markdown_files(root, &mut files);
    assert!(
        files.len() > 10,
        "the Markdown files were not found under {}",
        root.display()
    );
    let mut broken = Vec::new();
    // Each Markdown target's anchors, read once.
    let mut headings: HashMap<PathBuf, HashSet<String>> = HashMap::new();
    for file in &files {
        let text = fs::read_to_string(file).unwrap();
        for (n, line) in prose(&text) {
            for t in targets(line) {
                let t = t.split_whitespace().next().unwrap_or("");
                if t.is_empty() || t.contains("://") || t.starts_with("mailto:") {
                    continue;
                }
                let (path, anchor) = t.split_once('#').unwrap_or((t, ""));
                let target = if path.is_empty() {
                    file.clone()
                } else {
                    file.parent().unwrap().join(path)
                };
                let at = format!("{}:{n}: {t}", file.strip_prefix(root).unwrap().display());
                if !target.exists() {
                    broken.push(format!("{at} (no such file)"));
                } else if !anchor.is_empty() && target.extension().is_some_and(|e| e == "md") {
                    let headings = headings
                        .entry(target.clone())
                        .or_insert_with(|| anchors(&fs::read_to_string(&target).unwrap()));
                    if !headings.contains(anchor) {
                        broken.push(format!("{at} (no such heading)"));
                    }
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn anchors_follow_githubs_rule() {
    let a = anchors("# The discount: 0.999\n## Both groups, at 30,000 episodes\n```\n# not a heading\n```\n## `code` and [a link](x.md)\n## Repeat\n## Repeat\n");
    for want in [
        "the-discount-0999",
        "both-groups-at-30000-episodes",
        "code-and-a-link",
        "repeat",
        "repeat-1",
    ] {
        assert!(a.contains(want), "{want} in {a:?}");
    }
    assert!(!a.contains("not-a-heading"));
    assert_eq!(
        targets("see [a](b.md#c) and `[x](y)` and ![p](q.svg)"),
        vec!["b.md#c", "q.svg"]
    );
}
