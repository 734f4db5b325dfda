//! Bad input never crashes mien and never loses a file: every example and
//! fixture cut at many points gives an error or a result, never a panic;
//! limits name themselves and their flag. (Signals: `tests/signals.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use mien::motion::timeline::{self, Overrides};

use common::root;

/// About 60 cut points through `len` bytes (every byte of short files).
fn cuts(text: &str) -> Vec<usize> {
    let step = (text.len() / 60).max(1);
    (0..text.len())
        .step_by(step)
        .filter(|&c| text.is_char_boundary(c))
        .collect()
}

#[test]
fn cut_timelines_landmarks_and_lipsync_files_never_panic() {
    let profiles = common::profiles();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("timelines"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let mut n = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        for cut in cuts(&text) {
            // Cut copies stay beside the original so relative paths resolve.
            let r = std::panic::catch_unwind(|| timeline::parse(&text[..cut], path, &profiles, &Overrides::default()));
            assert!(r.is_ok(), "{} cut at {cut} panicked", path.display());
            n += 1;
        }
    }
    let json = std::fs::read_to_string(root().join("faces/sample.json")).unwrap();
    for cut in cuts(&json) {
        // Every cut is short of the whole file (`cuts` stops before its end).
        assert!(
            mien::face::parse_fdp_json(&json[..cut], Path::new("cut.json")).is_err(),
            "a cut FDP file at {cut} was accepted"
        );
        n += 1;
    }
    let pts = common::pts_text(&common::sample_ibug());
    for cut in cuts(&pts) {
        assert!(
            mien::face::parse_pts(&pts[..cut], Path::new("cut.pts")).is_err(),
            "a cut .pts at {cut} was accepted"
        );
        n += 1;
    }
    for entry in std::fs::read_dir(root().join("tests/data/lipsync")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for cut in cuts(&text) {
            let _ = mien::motion::lipsync::read(&path, &text[..cut], 24.0);
            n += 1;
        }
    }
    assert!(n > 400, "{n} cuts tried");
}

#[test]
fn cut_profile_files_give_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("profiles");
    let src = root().join("profiles");
    let mut files = Vec::new();
    for sub in ["", "expressions", "visemes"] {
        std::fs::create_dir_all(copy.join(sub)).unwrap();
        for e in std::fs::read_dir(src.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                let rel = p.strip_prefix(&src).unwrap().to_path_buf();
                std::fs::copy(&p, copy.join(&rel)).unwrap();
                files.push(rel);
            }
        }
    }
    for rel in &files {
        let text = std::fs::read_to_string(src.join(rel)).unwrap();
        for cut in cuts(&text).into_iter().step_by(6) {
            std::fs::write(copy.join(rel), &text[..cut]).unwrap();
            let r = std::panic::catch_unwind(|| mien::motion::profile::Profiles::load_dir(&copy));
            assert!(r.is_ok(), "{} cut at {cut} panicked", rel.display());
        }
        std::fs::write(copy.join(rel), &text).unwrap();
    }
}

#[test]
fn cut_pictures_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let png = std::fs::read(root().join("faces/sample.png")).unwrap();
    for k in 0..20 {
        let cut = png.len() * k / 20;
        let path = dir.path().join(format!("cut{k}.png"));
        std::fs::write(&path, &png[..cut]).unwrap();
        assert!(
            mien::load_image(&path).is_err(),
            "a PNG cut at {cut} of {} loaded",
            png.len()
        );
    }
}

fn mien(args: &[&str]) -> std::process::Output {
    Command::new(common::bin()).args(args).output().unwrap()
}

#[test]
fn limits_name_themselves_and_their_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.gif");
    let hello = root().join("timelines/hello.toml");
    let o = mien(&[
        "render",
        hello.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--max-frames",
        "10",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err.contains("78 frames") && err.contains("limit of 10 frames") && err.contains("--max-frames"),
        "{err}"
    );
    let o = mien(&[
        "render",
        hello.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--max-size",
        "100",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--max-size"));
    let face = root().join("faces/sample.png");
    let lm = root().join("faces/sample.json");
    let still = dir.path().join("s.png");
    let o = mien(&[
        "still",
        "--face",
        face.to_str().unwrap(),
        "--landmarks",
        lm.to_str().unwrap(),
        "--profile",
        "smile",
        "-o",
        still.to_str().unwrap(),
        "--max-image-pixels",
        "1000",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err.contains("sample.png") && err.contains("--max-image-pixels"),
        "{err}"
    );
    assert!(!out.exists() && !still.exists());
    // Raised, the same render works.
    let o = mien(&[
        "render",
        hello.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64",
        "--max-frames",
        "100",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Inputs the fuzzers found crashing mien, kept so they stay fixed.
#[test]
fn fuzz_findings_stay_fixed() {
    let dir = root().join("tests/data/fuzz");
    let profiles = common::profiles();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        for name in ["f.tsv", "f.json", "f.xml", "f.dat", "f.txt"] {
            let p = Path::new(name);
            if let Ok((kind, cues)) = mien::motion::lipsync::read(p, &text, 24.0) {
                let _ = mien::motion::lipsync::resolve(p, kind, &cues, &profiles, 0.0);
            }
        }
        let _ = timeline::parse(
            &text,
            &root().join("timelines/f.toml"),
            &profiles,
            &Overrides::default(),
        );
        let _ = mien::face::parse_pts(&text, Path::new("f.pts"));
        let _ = mien::face::parse_fdp_json(&text, Path::new("f.json"));
    }
}

/// Every loader that reads a file goes through the bounded reader: cut
/// files, read from disk, give an error or a result; a bound one byte below
/// a file's size is a limit error naming the file and the flag.
#[test]
fn cut_files_read_from_disk_give_errors_or_results() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let profiles = common::profiles();
    let json_tl = format!(
        "{{\"face\": {:?}, \"landmarks\": {:?}, \"keys\": [{{\"at\": 0, \"expression\": \"smile\"}}]}}",
        root().join("faces/sample.png"),
        root().join("faces/sample.json")
    );
    let wav = d.join("src.wav");
    common::write_wav(&wav, 8000, 0.2, |t| ((t * 1000.0).fract() - 0.5) * 0.6);
    let mut jpeg = Vec::new();
    image::DynamicImage::ImageRgba8(mien::sample::draw())
        .to_rgb8()
        .write_to(&mut std::io::Cursor::new(&mut jpeg), image::ImageFormat::Jpeg)
        .unwrap();
    let sources: Vec<(&str, Vec<u8>)> = vec![
        ("t.toml", std::fs::read(root().join("timelines/hello.toml")).unwrap()),
        ("t.json", json_tl.into_bytes()),
        ("l.json", std::fs::read(root().join("faces/sample.json")).unwrap()),
        ("l.pts", common::pts_text(&common::sample_ibug()).into_bytes()),
        (
            "c.tsv",
            std::fs::read(root().join("timelines/lipsync/hi-there.tsv")).unwrap(),
        ),
        ("a.wav", std::fs::read(&wav).unwrap()),
        ("f.jpg", jpeg),
    ];
    let limits = mien::limits::Limits::default();
    let load = |name: &str, path: &Path, limits: &mien::limits::Limits| -> Result<(), mien::Error> {
        let ov = Overrides {
            limits: *limits,
            ..Default::default()
        };
        match name {
            "t.toml" | "t.json" => timeline::load(path, &profiles, &ov).map(drop),
            "l.json" | "l.pts" => mien::face::load_landmarks(path, limits).map(drop),
            "c.tsv" => mien::motion::lipsync::load(path, &profiles, 0.0, 24.0, limits).map(drop),
            "a.wav" => mien::motion::audio::load_wav(path, 0.0, limits).map(drop),
            _ => mien::load_image_within(path, limits).map(drop),
        }
    };
    let mut n = 0;
    for (name, bytes) in &sources {
        let path = d.join(name);
        for k in 0..=40 {
            let cut = bytes.len() * k / 40;
            std::fs::write(&path, &bytes[..cut]).unwrap();
            let r = std::panic::catch_unwind(|| load(name, &path, &limits));
            assert!(r.is_ok(), "{name} cut at {cut} panicked");
            n += 1;
        }
        std::fs::write(&path, bytes).unwrap();
        assert!(load(name, &path, &limits).is_ok(), "{name} whole");
        let tight = mien::limits::Limits {
            text_bytes: bytes.len() as u64 - 1,
            media_bytes: bytes.len() as u64 - 1,
            ..limits
        };
        let err = load(name, &path, &tight).unwrap_err().to_string();
        assert!(
            err.contains(name) && (err.contains("--max-input-bytes") || err.contains("--max-media-bytes")),
            "{name}: {err}"
        );
    }
    assert!(n > 250);
}
