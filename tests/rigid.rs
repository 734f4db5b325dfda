//! Rigid regions (docs/points.md, "Rigid regions"): Grace Hopper's glasses,
//! outlined in tests/photos/grace_hopper-glasses.json, stay as drawn while
//! her brows and lids move behind them, leave no bent copy of the frames
//! beside them, and change nothing away from the frames; the same regions
//! work from an FDP file and from `--rigid`, and bad ones are refused.

mod common;

use image::RgbaImage;
use mien::Subject;
use mien::motion::fap::FapVector;
use mien::picture::rigid::Rigid;

fn grace(glasses: bool) -> Subject {
    let root = common::root();
    let (image, mut landmarks) = mien::load_face_files(
        &root.join("tests/photos/grace_hopper.jpg"),
        &root.join("tests/photos/grace_hopper.pts"),
        &Default::default(),
    )
    .unwrap();
    if glasses {
        let file = root.join("tests/photos/grace_hopper-glasses.json");
        let regions = mien::face::load_rigid(&file, image.dimensions(), &Default::default()).unwrap();
        landmarks.set_rigid(regions);
    }
    Subject::new(
        image,
        landmarks,
        "grace_hopper.jpg".as_ref(),
        "grace_hopper.pts".as_ref(),
    )
    .unwrap()
}

use common::expression;

fn render(s: &Subject, faps: &FapVector) -> RgbaImage {
    s.render(&common::profiles().rig, faps).0
}

/// The moving expressions around the eyes: lids shut, brows down and up.
const MOVING: [&str; 4] = ["kiss", "surprise", "angry", "blink"];

/// Pixels within `reach` of the region (Chebyshev distance) but not in it.
fn band(r: &Rigid, w: u32, h: u32, reach: u32) -> Vec<(u32, u32)> {
    let (w, h, reach) = (w as usize, h as usize, reach as usize);
    let mask: Vec<bool> = (0..w * h).map(|i| r.contains((i % w) as u32, (i / w) as u32)).collect();
    // Grown along rows, then along columns (a square of side 2 reach + 1).
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            rows[y * w + x] = (x.saturating_sub(reach)..(x + reach + 1).min(w)).any(|xx| mask[y * w + xx]);
        }
    }
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let near = (y.saturating_sub(reach)..(y + reach + 1).min(h)).any(|yy| rows[yy * w + x]);
            if near && !mask[y * w + x] {
                out.push((x as u32, y as u32));
            }
        }
    }
    out
}

fn luma(c: [u8; 4]) -> f32 {
    0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32
}

#[test]
fn glasses_stay_as_drawn_and_neutral_is_still_the_picture() {
    let s = grace(true);
    let r = s.rigid().expect("the glasses cover pixels");
    // The frames: both bars, both rims and the bridge (a ring, not a blob).
    assert!((5_000..12_000).contains(&r.pixels()), "{} rigid pixels", r.pixels());
    assert!(!r.contains(220, 200) && !r.contains(320, 200), "the lenses are holes");
    assert!(r.contains(220, 176) && r.contains(320, 170), "the top bars are rigid");
    assert_eq!(&render(&s, &FapVector::default()), s.image(), "neutral in, neutral out");
    for name in MOVING {
        let out = render(&s, &expression(name));
        let mut moved_inside = 0;
        for (x, y, p) in out.enumerate_pixels() {
            if r.contains(x, y) {
                assert_eq!(p, s.image().get_pixel(x, y), "{name}: rigid pixel ({x}, {y}) changed");
            } else if p != s.image().get_pixel(x, y) {
                moved_inside += usize::from((190..350).contains(&x) && (180..230).contains(&y));
            }
        }
        // The face behind the glasses still moves (the lids inside the lenses).
        assert!(moved_inside > 300, "{name}: only {moved_inside} lens pixels changed");
    }
}

#[test]
fn no_bent_copy_of_the_frames_appears_beside_them() {
    // The frames' top bars are near black; the forehead above them is not.
    // Raised brows pull a bent bar up into the forehead; with the region,
    // the skin that moves there is skin (the filled picture), not frame.
    let (with, without) = (grace(true), grace(false));
    let r = with.rigid().unwrap();
    let (w, h) = with.image().dimensions();
    // Per column, the ten pixels above the region's top.
    let above: Vec<(u32, u32)> = (0..w)
        .filter_map(|x| (0..h).find(|&y| r.contains(x, y)).map(|top| (x, top)))
        .flat_map(|(x, top)| (top.saturating_sub(10)..top).map(move |y| (x, y)))
        .collect();
    let dark = |img: &RgbaImage| {
        above
            .iter()
            .filter(|&&(x, y)| luma(img.get_pixel(x, y).0) < 60.0)
            .count()
    };
    let neutral = dark(with.image());
    for name in ["surprise", "fear"] {
        let kept = dark(&render(&with, &expression(name)));
        let bent = dark(&render(&without, &expression(name)));
        assert!(
            kept <= neutral + 10,
            "{name}: {kept} dark pixels above the glasses (neutral {neutral})"
        );
        // Without the region the bars bend up: the check would catch it.
        assert!(
            bent > neutral + 50,
            "{name}: {bent} dark pixels without the region (neutral {neutral})"
        );
    }
}

#[test]
fn away_from_the_frames_nothing_changes() {
    // The region changes what the warp samples only next to it: beyond the
    // farthest a pixel moves, renders with and without it are the same.
    let (with, without) = (grace(true), grace(false));
    let r = with.rigid().unwrap();
    let (w, h) = with.image().dimensions();
    let reach = 20;
    let near: std::collections::HashSet<(u32, u32)> = band(r, w, h, reach).into_iter().collect();
    for name in MOVING {
        let (a, b) = (render(&with, &expression(name)), render(&without, &expression(name)));
        let mut differ = 0;
        for (x, y, p) in a.enumerate_pixels() {
            if !r.contains(x, y) && !near.contains(&(x, y)) && p != b.get_pixel(x, y) {
                differ += 1;
            }
        }
        assert_eq!(
            differ, 0,
            "{name}: {differ} pixels farther than {reach} px from the glasses differ"
        );
    }
}

#[test]
fn the_regions_work_from_a_landmark_file_and_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let root = common::root();
    let face = root.join("tests/photos/grace_hopper.jpg");
    let pts = root.join("tests/photos/grace_hopper.pts");
    let glasses = root.join("tests/photos/grace_hopper-glasses.json");
    // An FDP file with the regions in it: the points as mien reads the
    // .pts, plus the glasses file's `rigid` list.
    let (image, mut l) = mien::load_face_files(&face, &pts, &Default::default()).unwrap();
    l.set_rigid(mien::face::load_rigid(&glasses, image.dimensions(), &Default::default()).unwrap());
    let fdp = mien::face::FdpFile::from_landmarks(&l, image.width(), image.height());
    let json = dir.path().join("grace.json");
    std::fs::write(&json, serde_json::to_string_pretty(&fdp).unwrap()).unwrap();
    let (a, b, c) = (
        dir.path().join("a.png"),
        dir.path().join("b.png"),
        dir.path().join("c.png"),
    );
    let still = |landmarks: &std::path::Path, extra: &[&str], out: &std::path::Path| {
        let mut args = vec![
            "still",
            "--face",
            face.to_str().unwrap(),
            "--landmarks",
            landmarks.to_str().unwrap(),
            "--profile",
            "surprise",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = common::mien(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
    };
    still(&json, &[], &a);
    still(&pts, &["--rigid", glasses.to_str().unwrap()], &b);
    still(&pts, &[], &c);
    let (a, b, c) = (
        std::fs::read(a).unwrap(),
        std::fs::read(b).unwrap(),
        std::fs::read(c).unwrap(),
    );
    assert_eq!(a, b, "the FDP file's regions and --rigid give the same picture");
    assert_ne!(a, c, "the regions change the picture");
    // The FDP file keeps its regions when read back.
    let (back, _) = mien::face::parse_fdp_json(&std::fs::read_to_string(&json).unwrap(), &json).unwrap();
    assert_eq!(back.rigid(), l.rigid());
}

#[test]
fn bad_regions_are_refused_with_where_and_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    std::fs::write(&out, b"old").unwrap();
    let cases: [(&str, &[&str]); 4] = [
        (
            r#"{"rigid": [{"outline": [[1, 1], [5, 5]]}]}"#,
            &["rigid[0].outline", "2 corners", "at least three"],
        ),
        (
            r#"{"rigid": [{"outline": [[1, 1], [50, 5], [9, 40]], "holes": [[[2, 2], [3, 3]]]}]}"#,
            &["rigid[0].holes[0]", "at least three"],
        ),
        (
            r#"{"rigid": [{"outline": [[900, 900], [950, 900], [950, 950]]}]}"#,
            &["rigid[0].outline", "outside the 512×512 image"],
        ),
        (
            r#"{"rigid": [{"outline": [[1, 1], [50, 5], [9, 40]], "colour": 3}]}"#,
            &["line 1", "colour"],
        ),
    ];
    for (text, mention) in cases {
        let bad = dir.path().join("bad.json");
        std::fs::write(&bad, text).unwrap();
        let mut must: Vec<&str> = vec!["bad.json"];
        must.extend_from_slice(mention);
        common::fails(
            &[
                "still",
                "--face",
                &common::sample("sample.png"),
                "--landmarks",
                &common::sample("sample.json"),
                "--rigid",
                bad.to_str().unwrap(),
                "--profile",
                "smile",
                "-o",
                out.to_str().unwrap(),
            ],
            &out,
            &must,
        );
        assert_eq!(std::fs::read(&out).unwrap(), b"old");
    }
}

#[test]
fn a_timeline_names_its_rigid_regions() {
    let dir = tempfile::tempdir().unwrap();
    let root = common::root();
    let tl = dir.path().join("glasses.toml");
    std::fs::write(
        &tl,
        format!(
            "face = {:?}\nlandmarks = {:?}\nrigid = {:?}\nfps = 5\nduration = 0.6\noutput = \"frames/\"\n\
             [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 0.4\nexpression = \"surprise\"\n",
            root.join("tests/photos/grace_hopper.jpg"),
            root.join("tests/photos/grace_hopper.pts"),
            root.join("tests/photos/grace_hopper-glasses.json"),
        ),
    )
    .unwrap();
    let o = common::mien(&["render", tl.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let s = grace(true);
    let r = s.rigid().unwrap();
    let mut frames: Vec<_> = std::fs::read_dir(dir.path().join("frames"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    frames.sort();
    assert_eq!(frames.len(), 3);
    let last = image::open(frames.last().unwrap()).unwrap().to_rgba8();
    assert_ne!(&last, s.image(), "the last frame is surprised");
    for (x, y, p) in last.enumerate_pixels() {
        if r.contains(x, y) {
            assert_eq!(p, s.image().get_pixel(x, y), "rigid pixel ({x}, {y}) changed");
        }
    }
}
