//! The `mien` binary end to end: the commands write what they say, and every
//! bad input gets a non-zero exit, one message naming the file and the place,
//! no panic, and no output file created or changed.

mod common;

use std::path::{Path, PathBuf};

use common::{fails, mien, root, sample, stderr};

#[test]
fn still_sheet_inspect_and_profiles_write_what_they_say() {
    let dir = tempfile::tempdir().unwrap();
    let still = dir.path().join("smile.png");
    let o = mien(&[
        "still",
        "--face",
        &sample("sample.png"),
        "--landmarks",
        &sample("sample.json"),
        "--profile",
        "smile",
        "-o",
        still.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&still).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (512, 512));
    assert_ne!(img, mien::sample::draw(), "a smile changes the face");

    let sheet = dir.path().join("sheet.png");
    let o = mien(&[
        "sheet",
        "--face",
        &sample("sample.png"),
        "--landmarks",
        &sample("sample.json"),
        "--tile",
        "64",
        "-o",
        sheet.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // 14 expressions + 4 visemes on a 6-wide grid of 64 px tiles.
    assert_eq!(image::open(&sheet).unwrap().width(), 6 * 64);
    // 15 expressions and 4 visemes, six a row.
    assert_eq!(image::open(&sheet).unwrap().height(), 4 * (64 + 28));

    let overlay = dir.path().join("points.png");
    let o = mien(&[
        "inspect",
        "--face",
        &sample("sample.png"),
        "--landmarks",
        &sample("sample.json"),
        "-o",
        overlay.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("MW") && out.contains("92.00"), "FAPU printed: {out}");
    assert!(overlay.exists());

    let o = mien(&["profiles"]);
    let out = String::from_utf8_lossy(&o.stdout);
    for name in mien::motion::profile::EXPRESSIONS
        .iter()
        .chain(&mien::motion::profile::VISEMES)
        .chain(&["open_jaw", "raise_r_cornerlip_o"])
    {
        assert!(out.contains(name), "`mien profiles` lists {name}");
    }
}

#[test]
fn still_takes_set_overrides_and_ibug_landmarks() {
    let dir = tempfile::tempdir().unwrap();
    let pts = dir.path().join("sample.pts");
    std::fs::write(&pts, common::pts_text(&common::sample_ibug())).unwrap();
    let out = dir.path().join("jaw.png");
    let o = mien(&[
        "still",
        "--face",
        &sample("sample.png"),
        "--landmarks",
        pts.to_str().unwrap(),
        "--set",
        "open_jaw=0.5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(image::open(&out).unwrap().to_rgba8(), mien::sample::draw());
}

#[test]
fn bad_inputs_give_one_clear_message_and_touch_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n);
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let out = d("out.png");
    // An existing output must survive a failed run.
    std::fs::write(&out, b"previous").unwrap();
    let face = sample("sample.png");
    let json = sample("sample.json");
    let still = |face: &str, lm: &str, extra: &[&str]| {
        let mut a = vec!["still", "--face", face, "--landmarks", lm];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", out.to_str().unwrap()]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |args: Vec<String>, mention: &[&str]| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        fails(&a, &out, mention);
    };
    // Face image problems.
    run(
        still(&s(&d("missing.png")), &json, &["--profile", "smile"]),
        &["missing.png", "cannot read the face image"],
    );
    std::fs::write(d("text.png"), "this is not a picture").unwrap();
    run(still(&s(&d("text.png")), &json, &["--profile", "smile"]), &["text.png"]);
    let png = std::fs::read(root().join("faces/sample.png")).unwrap();
    std::fs::write(d("cut.png"), &png[..png.len() / 2]).unwrap();
    run(
        still(&s(&d("cut.png")), &json, &["--profile", "smile"]),
        &["cut.png", "decode"],
    );
    // Unreadable inputs (a folder where a file should be).
    let folder_in = d("a-folder");
    std::fs::create_dir(&folder_in).unwrap();
    run(
        still(&s(&folder_in), &json, &["--profile", "smile"]),
        &["a-folder", "cannot read the face image"],
    );
    run(
        still(&face, &s(&folder_in), &["--profile", "smile"]),
        &["a-folder", "cannot read the landmark file"],
    );
    // Landmark problems.
    let l = mien::sample::landmarks();
    let fdp = |edit: &dyn Fn(&mut mien::face::FdpFile)| {
        let mut f = mien::face::FdpFile::from_landmarks(&l, 512, 512);
        edit(&mut f);
        serde_json::to_string_pretty(&f).unwrap()
    };
    std::fs::write(d("few.json"), fdp(&|f| f.points.truncate(40))).unwrap();
    run(
        still(&face, &s(&d("few.json")), &["--profile", "smile"]),
        &["few.json", "missing"],
    );
    std::fs::write(d("dupid.json"), fdp(&|f| f.points[3].id = 5)).unwrap();
    run(
        still(&face, &s(&d("dupid.json")), &["--profile", "smile"]),
        &["dupid.json", "id 5", "twice"],
    );
    std::fs::write(d("outside.json"), fdp(&|f| f.points[8].x = 900.0)).unwrap();
    run(
        still(&face, &s(&d("outside.json")), &["--profile", "smile"]),
        &["outside.json", "point 9", "outside"],
    );
    std::fs::write(
        d("samepos.json"),
        fdp(&|f| {
            f.points[41].x = f.points[40].x;
            f.points[41].y = f.points[40].y;
        }),
    )
    .unwrap();
    run(
        still(&face, &s(&d("samepos.json")), &["--profile", "smile"]),
        &["samepos.json", "points 41 and 42"],
    );
    std::fs::write(
        d("line.json"),
        fdp(&|f| {
            for p in &mut f.points {
                p.y = 100.0 + p.x * 0.25
            }
        }),
    )
    .unwrap();
    run(
        still(&face, &s(&d("line.json")), &["--profile", "smile"]),
        &["line.json"],
    );
    std::fs::write(d("size.json"), fdp(&|f| f.image.as_mut().unwrap().width = 640)).unwrap();
    run(
        still(&face, &s(&d("size.json")), &["--profile", "smile"]),
        &["size.json", "640"],
    );
    std::fs::write(d("syntax.json"), "{\"format\": \"mien-fdp\",\n\"points\": [1, 2,\n").unwrap();
    run(
        still(&face, &s(&d("syntax.json")), &["--profile", "smile"]),
        &["syntax.json", "line"],
    );
    let pts = common::pts_text(&common::sample_ibug());
    std::fs::write(d("lies.pts"), pts.replace("n_points: 68", "n_points: 67")).unwrap();
    run(
        still(&face, &s(&d("lies.pts")), &["--profile", "smile"]),
        &["lies.pts", "n_points says 67"],
    );
    std::fs::write(d("junk.pts"), pts.replacen("{\n", "{\n12 abc\n", 1)).unwrap();
    run(
        still(&face, &s(&d("junk.pts")), &["--profile", "smile"]),
        &["junk.pts", "line 4"],
    );
    std::fs::write(d("cut.pts"), &pts[..pts.len() / 2]).unwrap();
    run(still(&face, &s(&d("cut.pts")), &["--profile", "smile"]), &["cut.pts"]);
    std::fs::write(d("points.txt"), "1 2\n").unwrap();
    run(
        still(&face, &s(&d("points.txt")), &["--profile", "smile"]),
        &["points.txt", ".pts"],
    );
    // Names and values.
    run(
        still(&face, &json, &["--profile", "smiel"]),
        &["--profile", "smiel", "did you mean `smile`"],
    );
    run(still(&face, &json, &["--viseme", "uh"]), &["uh", "mm, eh, ah, oh"]);
    run(
        still(&face, &json, &["--set", "open_jaws=1"]),
        &["--set", "open_jaws", "open_jaw"],
    );
    run(still(&face, &json, &["--set", "open_jaw=NaN"]), &["--set", "finite"]);
    run(still(&face, &json, &["--set", "open_jaw"]), &["NAME=VALUE"]);
    // Outputs that must be refused.
    let folder = d("folder");
    std::fs::create_dir(&folder).unwrap();
    let o = mien(&[
        "still",
        "--face",
        &face,
        "--landmarks",
        &json,
        "--profile",
        "smile",
        "-o",
        folder.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("folder"), "{}", stderr(&o));
    let copy = d("face.png");
    std::fs::write(&copy, &png).unwrap();
    let o = mien(&[
        "still",
        "--face",
        copy.to_str().unwrap(),
        "--landmarks",
        &json,
        "--profile",
        "smile",
        "-o",
        copy.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&copy).unwrap(), png, "the input was overwritten");
}

#[test]
fn bad_profile_folders_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("profiles");
    for sub in ["", "expressions", "visemes"] {
        std::fs::create_dir_all(copy.join(sub)).unwrap();
    }
    for entry in walk(&root().join("profiles")) {
        let rel = entry.strip_prefix(root().join("profiles")).unwrap();
        std::fs::copy(&entry, copy.join(rel)).unwrap();
    }
    let o = mien(&["profiles", "--profiles", copy.to_str().unwrap()]);
    assert!(o.status.success(), "a copy of profiles/ loads: {}", stderr(&o));
    let bad = copy.join("expressions/smile.toml");
    for (text, mention) in [
        ("smile = \"grin\"\n", "unknown smile state \"grin\""),
        ("brow = \"upp\"\n", "did you mean `up`"),
        ("[set]\nopen_jow = 1\n", "set.open_jow"),
        ("smile = \n", "line 1"),
        ("frown = 1\n", "unknown field"),
        ("mouth = \"ahh\"\n", "unknown viseme"),
    ] {
        std::fs::write(&bad, text).unwrap();
        let o = mien(&["profiles", "--profiles", copy.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{text:?}");
        assert!(err.contains("smile.toml") && err.contains(mention), "{text:?}: {err}");
    }
    // A crease strength outside 0..1 names rig.toml and the key.
    std::fs::copy(root().join("profiles/expressions/smile.toml"), &bad).unwrap();
    let rig = copy.join("rig.toml");
    let good = std::fs::read_to_string(&rig).unwrap();
    std::fs::write(&rig, good.replace("crease_forehead = 0.18", "crease_forehead = 1.5")).unwrap();
    let o = mien(&["profiles", "--profiles", copy.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("rig.toml") && err.contains("crease_forehead") && err.contains("from 0"),
        "{err}"
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn render_writes_the_clip_and_check_renders_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let tl = root().join("timelines/wink.toml");
    let out = dir.path().join("wink.gif");
    let o = mien(&["render", tl.to_str().unwrap(), "--check"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("40 frames"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = mien(&[
        "render",
        tl.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "96",
        "--fps",
        "10",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("16 frames") && said.contains("96×96"), "{said}");
    assert!(out.exists());
    let o = mien(&["render", tl.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success() && o.stdout.is_empty() && o.stderr.is_empty());
}

#[test]
fn bad_timelines_exit_1_and_leave_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let face = sample("sample.png");
    let json = sample("sample.json");
    let head = format!("face = {face:?}\nlandmarks = {json:?}\n");
    let key = "[[keys]]\nat = 0\nexpression = \"smile\"\n";
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        ("syntax.toml", format!("{head}[[keys]\n"), vec!["syntax.toml", "line 3"]),
        (
            "name.toml",
            format!("{head}[[keys]]\nat = 0\nexpression = \"smiel\"\n"),
            vec!["keys[0] (at 0 s).expression", "did you mean `smile`"],
        ),
        (
            "order.toml",
            format!("{head}[[keys]]\nat = 1\nexpression = \"smile\"\n[[keys]]\nat = 0.2\nexpression = \"laugh\"\n"),
            vec!["keys[1] (at 0.2 s)", "time order"],
        ),
        ("fps.toml", format!("{head}fps = 60\n{key}"), vec!["fps", "APNG"]),
        (
            "noface.toml",
            format!("face = \"nowhere.png\"\nlandmarks = {json:?}\n{key}"),
            vec!["nowhere.png"],
        ),
        (
            "lips.toml",
            format!("{head}lipsync = {{ file = \"a.tsv\" }}\n{key}"),
            vec!["a.tsv", "cannot read the lip-sync file"],
        ),
        (
            "empty.json",
            "{\"face\": \"a.png\"".to_string(),
            vec!["empty.json", "line 1"],
        ),
    ];
    for (name, text, mention) in cases {
        let tl = dir.path().join(name);
        std::fs::write(&tl, text).unwrap();
        let out = dir.path().join(format!("{name}.gif"));
        fails(
            &["render", tl.to_str().unwrap(), "-o", out.to_str().unwrap()],
            &out,
            &mention,
        );
        assert!(!out.exists());
    }
    // A failed render keeps the previous output.
    let out = dir.path().join("keep.gif");
    std::fs::write(&out, b"previous").unwrap();
    let tl = dir.path().join("name.toml");
    fails(
        &["render", tl.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        &["smiel"],
    );
    // An output that is the face picture itself (an APNG named like it) is
    // refused, and the picture is untouched.
    let face_copy = dir.path().join("face.png");
    std::fs::copy(&face, &face_copy).unwrap();
    let good = dir.path().join("good.toml");
    std::fs::write(
        &good,
        format!("face = \"face.png\"\nlandmarks = {json:?}\noutput = \"face.png\"\n{key}"),
    )
    .unwrap();
    let before = std::fs::read(&face_copy).unwrap();
    let o = mien(&["render", good.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&face_copy).unwrap(), before);
    let o = mien(&["render", good.to_str().unwrap(), "--lipsync", "x.tsv"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("x.tsv"), "{}", stderr(&o));
}

#[test]
fn lipsync_files_drive_render_and_bad_ones_name_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let tl = root().join("timelines/wink.toml");
    let lip = root().join("tests/data/lipsync/papagayo.dat");
    let out = dir.path().join("talk.gif");
    let o = mien(&[
        "render",
        tl.to_str().unwrap(),
        "--lipsync",
        lip.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--size",
        "64",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bad = dir.path().join("bad.dat");
    std::fs::write(&bad, "MohoSwitch1\n1 rest\n12 AI\nthirteen E\n").unwrap();
    let out2 = dir.path().join("bad.gif");
    fails(
        &[
            "render",
            tl.to_str().unwrap(),
            "--lipsync",
            bad.to_str().unwrap(),
            "-o",
            out2.to_str().unwrap(),
        ],
        &out2,
        &["bad.dat", "line 4", "frame number"],
    );
    let wav = dir.path().join("not.wav");
    std::fs::write(&wav, "nope").unwrap();
    fails(
        &[
            "render",
            tl.to_str().unwrap(),
            "--audio",
            wav.to_str().unwrap(),
            "-o",
            out2.to_str().unwrap(),
        ],
        &out2,
        &["not.wav", "WAV"],
    );
}

#[test]
fn the_bad_catalogue() {
    let dir = tempfile::tempdir().unwrap();
    let bad = root().join("tests/bad");
    let mut n = 0;
    for entry in std::fs::read_dir(&bad).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        n += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        let expect: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("# expect: ")).collect();
        assert!(!expect.is_empty(), "{} has no # expect: lines", path.display());
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // The message names the entry itself, unless the fault sits in a
        // file it points at (its expect lines name that file then).
        let mut mention = expect.clone();
        if !expect.iter().any(|e| e.contains('.') && !e.contains(' ')) {
            mention.push(&name);
        }
        // Files that name their own output are checked against it; the rest
        // render into a scratch folder that must stay empty.
        let (out, args): (PathBuf, Vec<String>) = if text.contains("output =") {
            let written = text
                .lines()
                .find_map(|l| l.strip_prefix("output = "))
                .unwrap()
                .trim_matches('"');
            (bad.join(written), vec!["render".into(), path.to_string_lossy().into()])
        } else {
            let out = dir.path().join(format!("{name}.gif"));
            (
                out.clone(),
                vec![
                    "render".into(),
                    path.to_string_lossy().into(),
                    "-o".into(),
                    out.to_string_lossy().into(),
                ],
            )
        };
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        fails(&a, &out, &mention.iter().map(|s| &**s).collect::<Vec<_>>());
    }
    assert!(n >= 20, "{n} catalogue entries");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no output was created"
    );
}

#[test]
fn unwritable_outputs_are_errors() {
    let o = mien(&[
        "still",
        "--face",
        &sample("sample.png"),
        "--landmarks",
        &sample("sample.json"),
        "--profile",
        "smile",
        "-o",
        "/proc/mien-test/out.png",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("/proc/mien-test") && !err.contains("panicked"), "{err}");
    let tl = root().join("timelines/wink.toml");
    let o = mien(&["render", tl.to_str().unwrap(), "-o", "/proc/mien-test.gif"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/proc/mien-test.gif"), "{}", stderr(&o));
}

/// `mien bench --frames 0` is refused at once (it used to time zero-frame
/// runs forever), as a usage error naming the option and its range.
#[test]
fn bench_refuses_zero_frames() {
    let o = mien(&["bench", "--frames", "0"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--frames") && err.contains("1..="), "{err}");
}
