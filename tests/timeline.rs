//! Timelines and the sequencer (SPEC §7): frame counts and GIF delays, keys
//! hit exactly, easings, coarticulation, blinks, and every example timeline
//! parsed and rendered.

mod common;

use std::path::{Path, PathBuf};

use mien::clip::Fps;
use mien::encode::gif_delays;
use mien::motion::ease::Ease;
use mien::motion::fap::Fap;
use mien::motion::sequence::{Sequence, blink_closure, blink_times};
use mien::motion::timeline::{self, Overrides, Timeline};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Parses TOML text as if it were `timelines/test.toml`.
fn parse(text: &str) -> mien::Result<Timeline> {
    timeline::parse(
        text,
        &root().join("timelines/test.toml"),
        &common::profiles(),
        &Overrides::default(),
    )
}

const HEAD: &str = "face = \"../faces/sample.png\"\nlandmarks = \"../faces/sample.json\"\n";

#[test]
fn frame_counts_and_gif_delays_keep_exact_time() {
    for (fps, duration) in [(24.0f64, 3.0f64), (25.0, 3.0), (30.0, 2.5), (24.0, 1.1)] {
        let tl = parse(&format!(
            "{HEAD}fps = {fps}\nduration = {duration}\n[[keys]]\nat = 0\nexpression = \"smile\"\n"
        ))
        .unwrap();
        let n = tl.frame_count();
        assert_eq!(n, (duration * fps).round() as usize);
        assert_eq!(tl.frame_time(1), 1.0 / fps);
        let delays = gif_delays(n, Fps::new(fps).unwrap());
        assert_eq!(delays.len(), n);
        let mut total = 0u32;
        for (i, d) in delays.iter().enumerate() {
            total += *d as u32;
            let exact = (i + 1) as f64 * 100.0 / fps;
            assert!(
                (total as f64 - exact).abs() <= 0.5,
                "{fps} fps frame {i}: {total} cs vs {exact}"
            );
            let base = (100.0 / fps).floor() as u16;
            assert!(*d == base || *d == base + 1, "{fps} fps delay {d}");
        }
    }
    let fps = |x| Fps::new(x).unwrap();
    assert_eq!(gif_delays(6, fps(25.0)), vec![4; 6]);
    assert_eq!(gif_delays(6, fps(24.0)), vec![4, 4, 5, 4, 4, 4]);
    assert_eq!(gif_delays(3, fps(30.0)), vec![3, 4, 3]);
    // Not a frame rate: refused when made, so no conversion meets one.
    for bad in [0.0, -25.0, f64::NAN, f64::INFINITY] {
        assert!(Fps::new(bad).is_none(), "{bad}");
    }
}

#[test]
fn fit_duration_plays_a_long_clip_faster_or_ends_it_and_leaves_a_short_one() {
    use mien::motion::timeline::FitDuration;
    let text = format!(
        "{HEAD}fps = 25\nduration = 4.0\n[[keys]]\nat = 0\nexpression = \"neutral\"\n\
         [[keys]]\nat = 3.9\nexpression = \"laugh\"\n"
    );
    let with = |fit: Option<(f64, FitDuration)>| {
        timeline::parse(
            &text,
            &root().join("timelines/test.toml"),
            &common::profiles(),
            &Overrides {
                fit_duration: fit,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let plain = with(None);
    let fast = with(Some((3.0, FitDuration::Speed)));
    let cut = with(Some((3.0, FitDuration::Cut)));
    let roomy = with(Some((5.0, FitDuration::Speed)));
    for t in [&fast, &cut] {
        assert_eq!((t.duration(), t.frame_count()), (3.0, 75));
    }
    assert_eq!(plain.frame_count(), 100);
    assert_eq!(fast.fitted_from(), Some((4.0, FitDuration::Speed)));
    assert_eq!(cut.fitted_from(), Some((4.0, FitDuration::Cut)));
    assert_eq!(roomy.fitted_from(), None);
    // Sped up: the whole clip, 4/3 as fast; the laugh key is reached.
    // Cut: the same times as the plain clip, up to 3 s.
    for i in 0..75 {
        assert!((fast.frame_time(i) - i as f64 / 25.0 * 4.0 / 3.0).abs() < 1e-9);
        assert_eq!(cut.frame_time(i), plain.frame_time(i));
        assert_eq!(roomy.frame_time(i), plain.frame_time(i));
    }
    let (seq_fast, seq_plain) = (Sequence::new(&fast), Sequence::new(&plain));
    assert_eq!(seq_fast.at(fast.frame_time(74)), seq_plain.at(plain.frame_time(98)));
}

#[test]
fn default_duration_and_output() {
    let tl = parse(&format!(
        "{HEAD}[[keys]]\nat = 0\nexpression = \"smile\"\n[[keys]]\nat = 1.0\nexpression = \"laugh\"\n[[visemes]]\nat = 1.2\nviseme = \"oh\"\nduration = 0.3\n"
    ))
    .unwrap();
    assert!(
        (tl.duration() - 2.0).abs() < 1e-9,
        "last event 1.5 s + 0.5 s, got {}",
        tl.duration()
    );
    assert_eq!(tl.output(), Path::new("out/test.gif"));
    assert_eq!(tl.fps().get(), 25.0);
    assert_eq!(tl.face(), root().join("timelines/../faces/sample.png"));
}

#[test]
fn at_a_key_the_faps_are_that_keys_exactly() {
    let tl = parse(&format!(
        "{HEAD}[[keys]]\nat = 0.2\nexpression = \"smile\"\n[[keys]]\nat = 0.9\nexpression = \"angry\"\namount = 0.7\nease = \"cubic-in-out\"\n\
         [[keys]]\nat = 1.5\nexpression = \"surprise\"\nease = \"bezier(0.3, 0.1, 0.2, 1.4)\"\nset = {{ open_jaw = 0.9 }}\n\
         [[keys]]\nat = 2.0\nexpression = \"kiss\"\nease = \"step\"\n"
    ))
    .unwrap();
    let seq = Sequence::new(&tl);
    for k in tl.keys() {
        assert_eq!(seq.at(k.at), k.faps, "key at {}", k.at);
    }
    // Before the first key and after the last, the nearest key holds.
    assert_eq!(seq.at(0.0), tl.keys()[0].faps);
    assert_eq!(seq.at(5.0), tl.keys()[3].faps);
    // Step holds the previous key until the arriving key's time.
    assert_eq!(seq.at(1.99), tl.keys()[2].faps);
    assert_eq!(tl.keys()[2].faps.get(Fap::OpenJaw), 0.9);
    // Halfway along a linear segment is halfway between the keys.
    let tl2 = parse(&format!(
        "{HEAD}[[keys]]\nat = 0\nexpression = \"neutral\"\n[[keys]]\nat = 1\nexpression = \"smile\"\n"
    ))
    .unwrap();
    let mid = Sequence::new(&tl2).at(0.5);
    assert!((mid.get(Fap::RaiseLCornerlip) - 1.15).abs() < 1e-5);
}

#[test]
fn easings_start_at_0_end_at_1_and_climb() {
    let mut names: Vec<String> = mien::motion::ease::names()
        .into_iter()
        .filter(|n| !n.starts_with("bezier"))
        .collect();
    names.push("bezier(0.42, 0, 0.58, 1)".into());
    for name in &names {
        let f = Ease::parse(name).unwrap_or_else(|| panic!("{name} parses")).function();
        assert!(f.y(0.0).abs() < 1e-6, "{name}(0) = {}", f.y(0.0));
        assert!((f.y(1.0) - 1.0).abs() < 1e-3, "{name}(1) = {}", f.y(1.0));
        let mut last = f.y(0.0);
        for k in 1..=200 {
            let y = f.y(k as f64 / 200.0);
            assert!(y >= last - 1e-9, "{name} falls at {}", k as f64 / 200.0);
            last = y;
        }
    }
    for bad in [
        "cubic",
        "cubic-sideways",
        "bezier(2, 0, 0.5, 1)",
        "bezier(0.1, 0.2)",
        "spring",
    ] {
        assert!(Ease::parse(bad).is_none(), "{bad} should not parse");
    }
}

#[test]
fn consecutive_visemes_blend_without_jumps() {
    let tl = timeline::load(
        &root().join("timelines/hello.toml"),
        &common::profiles(),
        &Overrides::default(),
    )
    .unwrap();
    let seq = Sequence::new(&tl);
    let faps: Vec<_> = (0..tl.frame_count()).map(|i| seq.at(tl.frame_time(i))).collect();
    // The same frames with hard cuts (each cue's shape exactly from its start
    // to its end, the expression's mouth elsewhere), for comparison.
    let hard: Vec<_> = (0..tl.frame_count())
        .map(|i| {
            let t = tl.frame_time(i);
            let mut v = seq.expression_at(t);
            if let Some(c) = tl.visemes().iter().rev().find(|c| c.at <= t && t <= c.end) {
                for f in Fap::all().filter(|f| mien::motion::sequence::viseme_owns(*f)) {
                    v.set(f, c.faps.get(f));
                }
            }
            v
        })
        .collect();
    let worst_jump = |frames: &[mien::motion::fap::FapVector]| {
        let mut worst = 0.0f32;
        for w in frames.windows(2) {
            for f in [
                Fap::OpenJaw,
                Fap::RaiseBMidlip,
                Fap::LowerTMidlip,
                Fap::StretchLCornerlip,
            ] {
                worst = worst.max((w[1].get(f) - w[0].get(f)).abs());
            }
        }
        worst
    };
    // Stated bound: at 25 fps, with SPEC's ramps (attack 0.06 s, release
    // 0.08 s), no mouth FAP jumps between frames by more than 80 % of what
    // hard cuts give (2.4 for the inner lip from mm's 2, lips pressed, to
    // "eh"'s −0.4; until mm pressed the lips it was 1.6 and the bound 75 %).
    let (ours, cuts) = (worst_jump(&faps), worst_jump(&hard));
    assert!(cuts >= 1.5, "the clip has hard changes to smooth ({cuts})");
    assert!(ours <= 0.8 * cuts, "largest jump {ours} vs {cuts} with hard cuts");
    // And the mouth really opens in the middle of an open cue and closes in mm.
    let oh = &tl.visemes()[1];
    assert!(seq.at((oh.at + oh.end) / 2.0).get(Fap::OpenJaw) > 0.55);
    let mm = &tl.visemes()[5];
    assert!(
        seq.at((mm.at + mm.end) / 2.0).get(Fap::OpenJaw) < 0.35,
        "mm is closing the jaw"
    );
    // The expression keeps its smile while a viseme holds the mouth.
    let expr = seq.expression_at(1.0);
    assert_eq!(seq.at(1.0).get(Fap::RaiseLCornerlip), expr.get(Fap::RaiseLCornerlip));
}

#[test]
fn blinks_are_deterministic_per_seed_and_close_the_lids() {
    let a = blink_times(3.5, 7, 60.0);
    assert_eq!(a, blink_times(3.5, 7, 60.0));
    assert_ne!(a, blink_times(3.5, 8, 60.0));
    assert!(a[0] >= 0.3 * 3.5 && a[0] <= 3.5);
    for w in a.windows(2) {
        let gap = w[1] - w[0];
        assert!((0.6 * 3.5..=1.4 * 3.5).contains(&gap), "interval {gap}");
    }
    assert!((14..=25).contains(&a.len()), "{} blinks in 60 s", a.len());
    assert_eq!(blink_closure(1.0, 0.99), 0.0);
    assert_eq!(blink_closure(1.0, 1.12), 1.0);
    assert_eq!(blink_closure(1.0, 1.31), 0.0);
    let tl = parse(&format!(
        "{HEAD}duration = 10\nblink = {{ every = 2.0, seed = 3 }}\n[[keys]]\nat = 0\nexpression = \"smile\"\n"
    ))
    .unwrap();
    let seq = Sequence::new(&tl);
    let first = blink_times(2.0, 3, 10.0)[0];
    assert_eq!(seq.at(first + 0.12).get(Fap::CloseTLEyelid), 0.0, "shut mid-blink");
    assert_eq!(seq.at(first - 0.01).get(Fap::CloseTLEyelid), 1.0, "open before");
    // A key that sets the lids itself wins over blinks.
    let tl = parse(&format!(
        "{HEAD}duration = 10\nblink = {{ every = 2.0, seed = 3 }}\n[[keys]]\nat = 0\nexpression = \"smile\"\nset = {{ close_t_l_eyelid = 0.8 }}\n"
    ))
    .unwrap();
    assert_eq!(Sequence::new(&tl).at(first + 0.12).get(Fap::CloseTLEyelid), 0.8);
}

#[test]
fn bad_timelines_name_the_place() {
    let key = "[[keys]]\nat = 0\nexpression = \"smile\"\n";
    let cases: Vec<(String, &str)> = vec![
        (format!("{HEAD}fps = 0\n{key}"), "key `fps`"),
        (format!("{HEAD}fps = 60\n{key}"), "50"),
        (format!("{HEAD}duration = 0\n{key}"), "key `duration`"),
        (
            format!("{HEAD}[[keys]]\nat = 0\nexpression = \"smiel\"\n"),
            "did you mean `smile`",
        ),
        (
            format!("{HEAD}[[keys]]\nat = -1\nexpression = \"smile\"\n"),
            "keys[0].at",
        ),
        (
            format!("{HEAD}[[keys]]\nat = nan\nexpression = \"smile\"\n"),
            "keys[0].at",
        ),
        (
            format!("{HEAD}[[keys]]\nat = 0\nexpression = \"smile\"\namount = inf\n"),
            "amount",
        ),
        (
            format!("{HEAD}[[keys]]\nat = 1\nexpression = \"smile\"\n[[keys]]\nat = 0.5\nexpression = \"laugh\"\n"),
            "keys[1] (at 0.5 s)",
        ),
        (
            format!("{HEAD}[[keys]]\nat = 0\nexpression = \"smile\"\nease = \"wobble\"\n"),
            "unknown easing",
        ),
        (
            format!("{HEAD}[[keys]]\nat = 0\nexpression = \"smile\"\nset = {{ open_jow = 1 }}\n"),
            "did you mean `open_jaw`",
        ),
        (
            format!("{HEAD}[[visemes]]\nat = 0\nviseme = \"uh\"\n"),
            "visemes[0] (at 0 s).viseme",
        ),
        (
            format!("{HEAD}[[visemes]]\nat = 0\nviseme = \"oh\"\nduration = -0.1\n"),
            "duration",
        ),
        (format!("{HEAD}output = \"clip.mp4\"\n{key}"), "key `output`"),
        (format!("{HEAD}loop = -2\n{key}"), "key `loop`"),
        (format!("{HEAD}blink = {{ every = 0 }}\n{key}"), "blink"),
        (
            format!("{HEAD}lipsync = {{ file = \"x.json\", offset = nan }}\n{key}"),
            "lipsync.offset",
        ),
        (HEAD.to_string(), "nothing to animate"),
        (format!("{HEAD}fps = 25\nfps = 30\n{key}"), "line 4"),
        (format!("{HEAD}speed = 2\n{key}"), "line 3"),
        (format!("{HEAD}[[keys]\nat = 0\n"), "line 3"),
    ];
    for (text, want) in cases {
        let err = parse(&text)
            .err()
            .unwrap_or_else(|| panic!("should fail: {text}"))
            .to_string();
        assert!(
            err.contains("test.toml") && err.contains(want),
            "{err:?} should mention {want:?}"
        );
    }
    let json = root().join("timelines/test.json");
    let err = timeline::parse(
        "{\"face\": \"a.png\",\n \"landmarks\": 3}",
        &json,
        &common::profiles(),
        &Overrides::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("test.json: line 2"), "{err}");
}

#[test]
fn toml_and_json_share_one_schema() {
    let toml_text = format!(
        "{HEAD}fps = 20\n[[keys]]\nat = 0.5\nexpression = \"smile\"\namount = 0.5\n[[visemes]]\nat = 0.7\nviseme = \"ah\"\n"
    );
    let json_text = r#"{"face": "../faces/sample.png", "landmarks": "../faces/sample.json", "fps": 20,
        "keys": [{"at": 0.5, "expression": "smile", "amount": 0.5}], "visemes": [{"at": 0.7, "viseme": "ah"}]}"#;
    let a = parse(&toml_text).unwrap();
    let b = timeline::parse(
        json_text,
        &root().join("timelines/test.json"),
        &common::profiles(),
        &Overrides::default(),
    )
    .unwrap();
    assert_eq!(a.frame_count(), b.frame_count());
    assert_eq!(a.keys()[0].faps, b.keys()[0].faps);
    assert_eq!(a.visemes()[0].faps, b.visemes()[0].faps);
}

#[test]
fn every_example_timeline_parses_and_renders() {
    let dir = tempfile::tempdir().unwrap();
    let profiles = common::profiles();
    let mut seen = 0;
    for entry in std::fs::read_dir(root().join("timelines")).unwrap() {
        let path = entry.unwrap().path();
        if !matches!(path.extension().and_then(|e| e.to_str()), Some("toml" | "json")) {
            continue;
        }
        seen += 1;
        let out = dir
            .path()
            .join(format!("{}.gif", path.file_stem().unwrap().to_string_lossy()));
        // Small frames keep the test quick; the timing is the file's own.
        let ov = Overrides {
            output: Some(out.to_string_lossy().into_owned()),
            size: Some(64),
            ..Default::default()
        };
        let tl = timeline::load(&path, &profiles, &ov).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let summary = mien::render::render(&tl, &profiles, &mien::render::Silent).unwrap();
        assert_eq!(summary.frames, tl.frame_count());
        assert_eq!(
            summary.held_back,
            1.0,
            "{}: a pose needed the fold guard",
            path.display()
        );
        assert!(out.metadata().unwrap().len() > 1000);
    }
    assert!(seen >= 4, "the four example timelines");
}

/// A long track of overlapping cues of every length (ends out of order):
/// each frame blends exactly the cues with weight, in cue order, as a sum
/// over all of them does.
#[test]
fn only_cues_with_weight_are_blended_and_the_result_is_exact() {
    use mien::motion::fap::FAPS;
    use mien::motion::sequence::{cue_weight, viseme_owns};
    let mut text = String::from(HEAD);
    let names = ["ah", "oh", "eh", "mm"];
    for i in 0..400 {
        let d = [0.02, 0.5, 0.07, 1.3, 0.2][i % 5];
        text += &format!(
            "[[visemes]]\nat = {}\nviseme = \"{}\"\nduration = {d}\n",
            i as f64 * 0.05,
            names[i % 4]
        );
    }
    text += "[[keys]]\nat = 0\nexpression = \"smile\"\n";
    let tl = parse(&text).unwrap();
    let seq = Sequence::new(&tl);
    for k in 0..2200 {
        let t = k as f64 * 0.01 - 0.5;
        let mut want = seq.expression_at(t);
        let active: Vec<(f64, &mien::motion::timeline::VisemeCue)> = tl
            .visemes()
            .iter()
            .map(|c| (cue_weight(c, t), c))
            .filter(|(w, _)| *w > 0.0)
            .collect();
        let total: f64 = active.iter().map(|(w, _)| w).sum();
        if total > 0.0 {
            let (norm, keep) = (total.max(1.0), (1.0 - total).max(0.0));
            for info in FAPS.iter().filter(|i| viseme_owns(i.fap)) {
                let mouth: f64 = active.iter().map(|(w, c)| w / norm * c.faps.get(info.fap) as f64).sum();
                want.set(info.fap, (mouth + keep * want.get(info.fap) as f64) as f32);
            }
        }
        assert_eq!(seq.at(t), want, "at {t} s");
    }
}
