//! The repository documents its own formats: every `docs/…` page the code,
//! the profiles and the README cite exists, and the labelled picture of the
//! points is what `mien inspect` draws today.

mod common;

use std::path::{Path, PathBuf};

use common::{mien, root, sample};

fn files_under(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files_under(&p, ext, out);
        } else if p.extension().is_some_and(|e| e == ext) {
            out.push(p);
        }
    }
}

/// Every `docs/NAME.md` named in `text`.
fn cited(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("docs/") {
        let tail = &rest[i + 5..];
        let name: String = tail
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_' || *c == '.')
            .collect();
        if let Some(page) = name
            .strip_suffix('.')
            .or(Some(name.as_str()))
            .filter(|n| n.ends_with(".md"))
        {
            out.push(page.to_string());
        }
        rest = &tail[name.len().min(tail.len())..];
    }
    out
}

#[test]
fn every_cited_page_exists_and_the_code_cites_no_outside_document() {
    let mut files = Vec::new();
    files_under(&root().join("src"), "rs", &mut files);
    files_under(&root().join("profiles"), "toml", &mut files);
    files.push(root().join("README.md"));
    let mut n = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            !text.contains("SPEC §"),
            "{} cites SPEC, which a clone does not have",
            f.display()
        );
        for page in cited(&text) {
            assert!(
                root().join("docs").join(&page).is_file(),
                "{} cites docs/{page}, which is missing",
                f.display()
            );
            n += 1;
        }
    }
    assert!(n >= 30, "only {n} citations found");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for page in [
        "points.md",
        "fapu.md",
        "faps.md",
        "expressions.md",
        "timeline.md",
        "lipsync.md",
    ] {
        assert!(
            readme.contains(&format!("docs/{page}")),
            "the README does not link docs/{page}"
        );
    }
}

#[test]
fn the_labelled_points_picture_is_what_inspect_draws() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("points.png");
    let o = mien(&[
        "inspect",
        "--face",
        &sample("sample.png"),
        "--landmarks",
        &sample("sample.json"),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(root().join("docs/points.png")).unwrap(),
        "docs/points.png is stale: regenerate it with the command in docs/points.md"
    );
}
