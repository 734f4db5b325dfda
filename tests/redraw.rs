//! A frame drawn only where it changed (`Subject::changed`,
//! `Subject::render_pose_within`) is the frame drawn whole, pixel for pixel:
//! on the sample face, both photos and the cartoons in other styles, for
//! expressions, visemes under held expressions, blinks and winks; the box
//! is tight (a talking mouth does not redraw the eyes); and a whole render
//! (PNG frames, where nothing is lost) gives every frame as drawn whole.

mod common;

use image::RgbaImage;
use mien::encode::apng::ApngSink;
use mien::encode::gif::GifSink;
use mien::encode::{ClipInfo, FrameSink};
use mien::motion::fap::{Fap, FapVector};
use mien::motion::timeline::Timeline;
use mien::picture::Bounds;
use mien::render::{Silent, frame_faps, load_subject, render};
use mien::{Pose, Subject};

use common::{photo, viseme};

/// Lids shut: both eyes, or the right one only (a wink).
fn shut(both: bool) -> FapVector {
    let mut v = FapVector::neutral();
    let right = [Fap::CloseTREyelid, Fap::CloseBREyelid];
    let left = [Fap::CloseTLEyelid, Fap::CloseBLEyelid];
    for f in right.into_iter().chain(left.into_iter().filter(|_| both)) {
        v.0[f as usize] = 0.0;
    }
    v
}

fn whole(s: &Subject, pose: &Pose) -> RgbaImage {
    let mut out = RgbaImage::new(s.image().width(), s.image().height());
    s.render_pose(pose, &mut out);
    out
}

/// Poses a clip goes through: expressions, talking and blinking under held
/// expressions, one eye shut, back to neutral.
fn poses() -> Vec<(String, FapVector)> {
    let e = common::expression;
    let smile = e("smile");
    vec![
        ("neutral".into(), FapVector::neutral()),
        ("smile".into(), smile),
        ("smile + mm".into(), smile.under(&viseme("mm"))),
        ("smile + ah".into(), smile.under(&viseme("ah"))),
        ("smile + oh".into(), smile.under(&viseme("oh"))),
        ("smile + blink".into(), smile.under(&shut(true))),
        ("smile + wink".into(), smile.under(&shut(false))),
        ("blink (the profile)".into(), e("blink")),
        ("laugh".into(), e("laugh")),
        ("surprise".into(), e("surprise")),
        ("kiss".into(), e("kiss")),
        ("angry".into(), e("angry")),
        ("angry half".into(), e("angry").scaled(0.5)),
        ("neutral again".into(), FapVector::neutral()),
    ]
}

#[test]
fn a_frame_redrawn_where_it_changed_is_the_frame_drawn_whole() {
    let rig = common::profiles().rig;
    let subjects: Vec<(&str, Subject)> = vec![
        ("sample", common::sample_subject()),
        ("astronaut", photo("astronaut")),
        ("grace_hopper", photo("grace_hopper")),
        ("line-art", common::cartoon_subject(mien::cartoons::Style::LineArt)),
        ("flat", common::cartoon_subject(mien::cartoons::Style::Flat)),
    ];
    let poses = poses();
    for (who, s) in &subjects {
        let posed: Vec<(String, Pose, RgbaImage)> = poses
            .iter()
            .map(|(name, v)| {
                let p = s.pose(&rig, v);
                let f = whole(s, &p);
                (name.clone(), p, f)
            })
            .collect();
        // Every step of the list, and every pose from neutral and back.
        let pairs = (1..posed.len())
            .map(|k| (k - 1, k))
            .chain((1..posed.len()).flat_map(|k| [(0, k), (k, 0)]));
        for (i, j) in pairs {
            let ((na, pa, fa), (nb, pb, fb)) = (&posed[i], &posed[j]);
            let clip = s.changed(pa, pb);
            assert_eq!(
                clip,
                s.changed(pb, pa),
                "{who}: {na} → {nb}: the box is the same both ways"
            );
            let mut redrawn = fa.clone();
            s.render_pose_within(pb, &mut redrawn, clip);
            let wrong = redrawn
                .enumerate_pixels()
                .filter(|&(x, y, p)| p != fb.get_pixel(x, y))
                .count();
            assert_eq!(
                wrong, 0,
                "{who}: {na} → {nb}: {wrong} pixels differ from the frame drawn whole (box {clip:?})"
            );
        }
        for (name, p, _) in &posed {
            assert!(s.changed(p, p).is_empty(), "{who}: {name} changed from itself");
        }
    }
}

#[test]
fn a_talking_mouth_redraws_neither_the_eyes_nor_the_brows_and_a_blink_not_the_mouth() {
    let rig = common::profiles().rig;
    let s = common::sample_subject();
    let smile = common::expression("smile");
    let pose = |v: &FapVector| s.pose(&rig, v);
    let (mm, ah) = (pose(&smile.under(&viseme("mm"))), pose(&smile.under(&viseme("ah"))));
    let (held, blink) = (pose(&smile), pose(&smile.under(&shut(true))));
    let (w, h) = s.image().dimensions();
    let all = Bounds::whole(w, h).area();
    let point = |id: u8| s.face().landmarks().get(id);
    let holds = |b: Bounds, id: u8| {
        let p = point(id);
        b.contains(p.x as u32, p.y as u32)
    };
    let talking = s.changed(&mm, &ah);
    assert!(
        talking.area() * 4 < all,
        "a viseme change redraws {} of {all} pixels",
        talking.area()
    );
    // The lip corners and the chin in (docs/points.md); the irises and the
    // brows out.
    for id in [51, 55, 9] {
        assert!(holds(talking, id), "point {id} outside the talking box {talking:?}");
    }
    for id in [47, 48, 18, 19, 23, 24] {
        assert!(!holds(talking, id), "point {id} inside the talking box {talking:?}");
    }
    let blinking = s.changed(&held, &blink);
    assert!(!blinking.is_empty());
    for id in [51, 55, 57, 9] {
        assert!(
            !holds(blinking, id),
            "mouth point {id} inside the blink's box {blinking:?}"
        );
    }
}

/// A talking, blinking clip under eased expressions of `face` (with
/// `points`), written to `output` (in `dir`).
fn talking(dir: &std::path::Path, name: &str, face: &str, points: &str, output: &str) -> Timeline {
    let root = common::root();
    let text = format!(
        "face = {:?}\nlandmarks = {:?}\nfps = 25\nsize = 128\nduration = 2.6\n\
         blink = {{ every = 0.9, seed = 3 }}\n\
         lipsync = {{ file = {:?} }}\noutput = {output:?}\n\
         [[keys]]\nat = 0.0\nexpression = \"smile\"\namount = 0.5\n\
         [[keys]]\nat = 1.2\nexpression = \"surprise\"\namount = 0.6\nease = \"sine-in-out\"\n",
        root.join(face),
        root.join(points),
        root.join("timelines/lipsync/hi-there.tsv"),
    );
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, &text).unwrap();
    mien::motion::timeline::load(&file, &common::profiles(), &Default::default()).unwrap()
}

const FACES: [(&str, &str, &str); 2] = [
    ("sample", "faces/sample.png", "faces/sample.json"),
    ("astronaut", "tests/photos/astronaut.jpg", "tests/photos/astronaut.pts"),
];

#[test]
fn every_frame_of_a_render_is_the_frame_drawn_whole() {
    // PNG frames keep every pixel, so each must be the frame drawn whole,
    // across windows (each drawn from the window before's last frame) and
    // in any thread count.
    let dir = tempfile::tempdir().unwrap();
    let profiles = common::profiles();
    for (name, face, points) in FACES {
        let tl = talking(dir.path(), name, face, points, &format!("{name}/"));
        let s = load_subject(&tl).unwrap();
        let want: Vec<RgbaImage> = frame_faps(&tl).iter().map(|v| s.render(&profiles.rig, v).0).collect();
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| render(&tl, &profiles, &Silent)).unwrap();
            for (k, want) in want.iter().enumerate() {
                let got = image::open(dir.path().join(format!("{name}/frame_{:04}.png", k + 1)))
                    .unwrap()
                    .to_rgba8();
                assert!(
                    got == *want,
                    "{name}, {threads} threads: frame {} is not the frame drawn whole",
                    k + 1
                );
            }
        }
    }
}

#[test]
fn a_file_told_where_its_frames_changed_is_the_file_that_looked_everywhere() {
    // The render tells the encoder where each frame differs from the one
    // before (from the poses), and the GIF and APNG encoders look only
    // there; fed the same frames with no such word, they scan them whole.
    // The files must be the same bytes.
    let dir = tempfile::tempdir().unwrap();
    let profiles = common::profiles();
    for (name, face, points) in FACES {
        for ext in ["gif", "png"] {
            let told = dir.path().join(format!("{name}-told.{ext}"));
            let tl = talking(dir.path(), name, face, points, &format!("{name}-told.{ext}"));
            render(&tl, &profiles, &Silent).unwrap();
            let s = load_subject(&tl).unwrap();
            let frames: Vec<RgbaImage> = frame_faps(&tl).iter().map(|v| s.render(&profiles.rig, v).0).collect();
            let clip = ClipInfo {
                width: 128,
                height: 128,
                frames: frames.len(),
                fps: tl.fps(),
                repeat: tl.repeat(),
                quality: None,
            };
            let scanned = dir.path().join(format!("{name}-scanned.{ext}"));
            let mut sink: Box<dyn FrameSink> = if ext == "gif" {
                let samples: Vec<RgbaImage> = mien::encode::gif::palette_frames(frames.len())
                    .into_iter()
                    .map(|k| frames[k].clone())
                    .collect();
                Box::new(GifSink::for_clip(&scanned, &clip, &samples, s.image()).unwrap())
            } else {
                Box::new(ApngSink::create(&scanned, &clip).unwrap())
            };
            for window in frames.chunks(4) {
                sink.push(window.to_vec()).unwrap();
            }
            sink.finish().unwrap();
            let (a, b) = (std::fs::read(&told).unwrap(), std::fs::read(&scanned).unwrap());
            assert!(
                a == b,
                "{name}.{ext}: {} bytes told, {} scanned, not the same",
                a.len(),
                b.len()
            );
        }
    }
}
