//! The module graph in `src/lib.rs` is true: no module imports from a stage
//! above its own (the stages are drawn there).

use std::path::Path;

/// A module's stage and its rank: a module may use modules of lower rank and
/// its own stage.
fn stage_of(module: &str) -> (&'static str, u8) {
    match module {
        "error" | "clip" | "lanes" | "test_rng" => ("ground", 0),
        "limits" | "cancel" => ("ground", 1),
        "input" => ("ground", 2),
        "face" => ("face", 3),
        "motion" => ("motion", 4),
        "picture" => ("picture", 4),
        "encode" => ("encode", 4),
        _ => ("top", 9),
    }
}

fn visit(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            visit(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_module_imports_from_a_stage_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    visit(&src, &mut files);
    let mut checked = 0;
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        if rel == Path::new("main.rs") || rel.starts_with("cli") {
            continue; // the binary uses the library's public API only
        }
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy();
        let module = first.trim_end_matches(".rs");
        let (stage, rank) = stage_of(module);
        let text = std::fs::read_to_string(&f).unwrap();
        for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
            let mut rest = line;
            while let Some(i) = rest.find("crate::") {
                let name: String = rest[i + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                rest = &rest[i + 7..];
                if name.is_empty() {
                    continue;
                }
                // A re-exported item (crate::Subject) belongs to the top.
                let (used_stage, used_rank) = if name.starts_with(char::is_uppercase) {
                    ("top", 9)
                } else {
                    stage_of(&name)
                };
                let ok = used_stage == stage || used_rank < rank;
                assert!(
                    ok,
                    "{} ({stage}) uses crate::{name} ({used_stage}), a stage above or beside it",
                    rel.display()
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked} uses checked");
}
