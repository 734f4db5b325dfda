//! Lip-sync files in each tool's documented layout: cue times and shapes read
//! exactly, the mouth measurably open in the middle of an open cue and closed
//! in a closed one, offsets kept exactly, bad files named by line, and audio
//! loudness opening the jaw.

mod common;

use std::path::{Path, PathBuf};

use mien::motion::lipsync::{self, Kind, ShapeSet};
use mien::motion::sequence::Sequence;
use mien::motion::timeline::{self, Overrides, Timeline};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/lipsync")
        .join(name)
}

fn read(name: &str) -> (Kind, Vec<(f64, f64, String)>) {
    let path = data(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let (kind, cues) = lipsync::read(&path, &text, lipsync::DAT_FPS).unwrap();
    (kind, cues.into_iter().map(|c| (c.at, c.end, c.shape)).collect())
}

fn c(at: f64, end: f64, s: &str) -> (f64, f64, String) {
    (at, end, s.to_string())
}

#[test]
fn rhubarb_tsv_json_and_xml_read_exactly() {
    let hi = vec![
        c(0.0, 0.05, "X"),
        c(0.05, 0.27, "D"),
        c(0.27, 0.31, "C"),
        c(0.31, 0.43, "B"),
        c(0.43, 0.47, "X"),
    ];
    let (kind, tsv) = read("rhubarb.tsv");
    assert_eq!(kind, Kind::RhubarbTsv);
    // TSV: each line holds to the next; the closing line is a last X.
    assert_eq!(&tsv[..5], &hi[..]);
    assert_eq!(tsv[5].2, "X");
    let (kind, json) = read("rhubarb.json");
    assert_eq!(kind, Kind::RhubarbJson);
    assert_eq!(json, hi);
    let (kind, xml) = read("rhubarb.xml");
    assert_eq!(kind, Kind::RhubarbXml);
    assert_eq!(
        xml,
        vec![
            c(0.0, 0.1, "X"),
            c(0.1, 0.3, "G"),
            c(0.3, 0.55, "E"),
            c(0.55, 0.8, "H"),
            c(0.8, 1.0, "F"),
            c(1.0, 1.2, "A")
        ]
    );
}

#[test]
fn moho_switch_files_from_rhubarb_and_papagayo() {
    let (kind, dat) = read("rhubarb.dat");
    assert_eq!(kind, Kind::Moho);
    // 1-based frames at 24 fps: frame 2 starts at 1/24 s.
    let f = |n: f64| (n - 1.0) / 24.0;
    assert_eq!(
        &dat[..4],
        &[
            c(f(1.0), f(2.0), "X"),
            c(f(2.0), f(8.0), "D"),
            c(f(8.0), f(9.0), "C"),
            c(f(9.0), f(12.0), "B")
        ]
    );
    let path = data("rhubarb.dat");
    let raw = lipsync::read(&path, &std::fs::read_to_string(&path).unwrap(), 24.0)
        .unwrap()
        .1;
    assert_eq!(lipsync::shape_set(Kind::Moho, &raw), ShapeSet::Rhubarb);
    let (_, pg) = read("papagayo.dat");
    let names: Vec<&str> = pg.iter().map(|c| c.2.as_str()).collect();
    assert_eq!(
        names,
        ["rest", "MBP", "AI", "E", "WQ", "O", "etc", "rest", "rest", "rest"]
    );
    assert_eq!(pg[2].0, f(7.0));
    // Papagayo-NG's trailing rest lines are gaps, not cues.
    let profiles = common::profiles();
    let path = data("papagayo.dat");
    let cues = lipsync::load(&path, &profiles, 0.0, 24.0, &Default::default()).unwrap();
    assert_eq!(cues.len(), 6, "MBP, AI, E, WQ, O, etc");
    // Another frame rate moves every cue.
    let at30 = lipsync::read(&path, &std::fs::read_to_string(&path).unwrap(), 30.0)
        .unwrap()
        .1;
    assert_eq!(at30[2].at, 6.0 / 30.0);
}

#[test]
fn hand_written_scripts_take_comments_and_minutes() {
    let (kind, s) = read("script.txt");
    assert_eq!(kind, Kind::Script);
    assert_eq!(s[0], c(0.2, 0.5, "oh"));
    assert_eq!(s[2], c(0.7, 0.85, "eh"));
    assert_eq!(s.len(), 6);
    let path = data("script.txt");
    let raw = lipsync::read(&path, &std::fs::read_to_string(&path).unwrap(), 24.0)
        .unwrap()
        .1;
    assert_eq!(lipsync::shape_set(Kind::Script, &raw), ShapeSet::Mien);
}

/// A timeline of the sample face driven by `file` with `offset`.
fn driven(file: &Path, offset: f64) -> Timeline {
    let text = format!(
        "face = \"../faces/sample.png\"\nlandmarks = \"../faces/sample.json\"\nlipsync = {{ file = {:?}, offset = {offset} }}\n",
        file.to_string_lossy()
    );
    let tl_path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("timelines/t.toml");
    timeline::parse(&text, &tl_path, &common::profiles(), &Overrides::default()).unwrap()
}

/// The inner-lip opening (px beyond the drawn gap) at time `t`.
fn opening(tl: &Timeline, t: f64) -> f32 {
    let face = common::sample_face();
    let v = Sequence::new(tl).at(t);
    let points = mien::motion::rig::pose(&face, &common::profiles().rig, &v);
    mien::picture::mouth::opening(&face, &points)
}

#[test]
fn the_mouth_opens_in_open_cues_and_closes_in_closed_ones() {
    for file in ["rhubarb.tsv", "rhubarb.json", "rhubarb.dat"] {
        let tl = driven(&data(file), 0.0);
        // D (wide open) from 0.05 (frame 2) to 0.27 or so: its middle.
        let open = opening(&tl, 0.17);
        assert!(open > 20.0, "{file}: D opens the mouth only {open} px");
        // X after the speech: closed.
        assert!(opening(&tl, 0.6) < 1.0, "{file}: closed after the last cue");
    }
    let tl = driven(&data("papagayo.dat"), 0.0);
    let f = |n: f64| (n - 1.0) / 24.0;
    assert!(opening(&tl, (f(7.0) + f(13.0)) / 2.0) > 20.0, "AI is open");
    assert!(
        opening(&tl, (f(4.0) + f(7.0)) / 2.0) < 2.5,
        "MBP is closed (ramping in to AI at its end)"
    );
    let tl = driven(&data("rhubarb.xml"), 0.0);
    assert!(opening(&tl, 1.1) < 1.0, "A is closed");
    assert!(opening(&tl, 0.67) > 12.0, "H (tongue up, between C and D) is open");
    let g = opening(&tl, 0.2);
    assert!(g < 8.0, "G (F/V) is nearly closed: {g} px");
}

#[test]
fn offsets_and_the_clip_length_follow_the_cues() {
    let tl = driven(&data("rhubarb.json"), 0.25);
    // The D cue starts at 0.05 + 0.25 exactly.
    assert!(tl.visemes().iter().any(|v| v.at == 0.05 + 0.25 && v.end == 0.27 + 0.25));
    assert!(tl.duration() >= 0.43 + 0.25, "the clip lasts to the last cue");
    // A shorter `duration` does not cut a lip-sync track short.
    let text = format!(
        "face = \"../faces/sample.png\"\nlandmarks = \"../faces/sample.json\"\nduration = 0.1\nlipsync = {{ file = {:?} }}\n",
        data("rhubarb.xml").to_string_lossy()
    );
    let tl = timeline::parse(
        &text,
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("timelines/t.toml"),
        &common::profiles(),
        &Overrides::default(),
    )
    .unwrap();
    assert!(tl.duration() >= 1.2);
}

#[test]
fn truncated_and_malformed_files_name_their_line() {
    let cases: Vec<(&str, String, &str)> = vec![
        ("a.tsv", "0.00\tX\n0.05\tD\nabc\tC\n".into(), "line 3"),
        ("b.tsv", "0.00\tX\n0.30\tD\n0.20\tC\n".into(), "line 3"),
        ("c.tsv", "0.00\tX\n0.05\tQ\n".into(), "line 2"),
        ("d.dat", "MohoSwitch1\n1 rest\n0 AI\n".into(), "line 3"),
        ("e.dat", "MohoSwitch1\n1 rest\n5\n".into(), "line 3"),
        ("f.dat", "Moho\n1 rest\n".into(), "line 1"),
        ("g.txt", "0.2 oh\n1:75 eh\n".into(), "line 2"),
        ("h.txt", "0.2 oh\n0.4 uh\n".into(), "line 2"),
        (
            "i.xml",
            std::fs::read_to_string(data("rhubarb.xml")).unwrap()[..300].into(),
            "cut short",
        ),
        (
            "j.xml",
            "<rhubarbResult><mouthCues>\n<mouthCue start=\"0.1\">D</mouthCue>\n</mouthCues></rhubarbResult>".into(),
            "line 2",
        ),
        (
            "k.json",
            std::fs::read_to_string(data("rhubarb.json")).unwrap()[..200].into(),
            "line",
        ),
        (
            "l.json",
            "{\"mouthCues\": [{\"start\": 1, \"end\": 0.5, \"value\": \"D\"}]}".into(),
            "mouthCues[0]",
        ),
        ("m.tsv", "".into(), "no mouth cues"),
    ];
    let dir = tempfile::tempdir().unwrap();
    let profiles = common::profiles();
    for (name, text, want) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, &text).unwrap();
        let err = lipsync::load(&path, &profiles, 0.0, 24.0, &Default::default())
            .err()
            .unwrap_or_else(|| panic!("{name} should fail"))
            .to_string();
        assert!(
            err.contains(name) && err.contains(want),
            "{name}: {err:?} should mention {want:?}"
        );
    }
    // Cut at every point, no file panics.
    for name in [
        "rhubarb.tsv",
        "rhubarb.json",
        "rhubarb.xml",
        "rhubarb.dat",
        "papagayo.dat",
        "script.txt",
    ] {
        let text = std::fs::read_to_string(data(name)).unwrap();
        for cut in 0..text.len() {
            if text.is_char_boundary(cut) {
                let _ = lipsync::read(&data(name), &text[..cut], 24.0);
            }
        }
    }
}

#[test]
fn loudness_opens_the_jaw() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("speech.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 16000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&wav, spec).unwrap();
    // 0.5 s near-silence (noise), 0.5 s of a loud tone, 0.5 s near-silence.
    for i in 0..24000u32 {
        let t = i as f32 / 16000.0;
        let loud = (0.5..1.0).contains(&t);
        let noise = ((i.wrapping_mul(2654435761) >> 16) as f32 / 65536.0 - 0.5) * 0.002;
        let s = if loud {
            0.5 * (t * 440.0 * std::f32::consts::TAU).sin()
        } else {
            0.0
        } + noise;
        w.write_sample((s * 32767.0) as i16).unwrap();
    }
    w.finalize().unwrap();
    let flap = mien::motion::audio::load_wav(&wav, 0.0, &Default::default()).unwrap();
    assert!(flap.at(0.25) < 0.05, "silence keeps the mouth shut: {}", flap.at(0.25));
    assert!(flap.at(0.75) > 0.9, "speech opens it: {}", flap.at(0.75));
    assert!(flap.at(1.3) < 0.05, "and it closes again: {}", flap.at(1.3));
    let ov = Overrides {
        audio: Some(wav.clone()),
        ..Default::default()
    };
    let text = "face = \"../faces/sample.png\"\nlandmarks = \"../faces/sample.json\"\n";
    let tl = timeline::parse(
        text,
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("timelines/t.toml"),
        &common::profiles(),
        &ov,
    )
    .unwrap();
    assert!(
        tl.duration() >= 1.5,
        "the clip lasts at least as long as the recording: {}",
        tl.duration()
    );
    assert!(opening(&tl, 0.75) > 20.0);
    assert!(opening(&tl, 0.25) < 1.0);
    // Not a WAV: a clear error.
    let fake = dir.path().join("fake.wav");
    std::fs::write(&fake, "RIFF but not really").unwrap();
    let err = mien::motion::audio::load_wav(&fake, 0.0, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("fake.wav") && err.contains("WAV"), "{err}");
}

/// Writes `seconds` of mono 16-bit audio at `rate`: silence with a loud
/// tone from `on` to `on + 0.5` s.
fn tone_wav(path: &std::path::Path, rate: u32, seconds: f64, on: f64) {
    common::write_wav(path, rate, seconds, |t| {
        if (on..on + 0.5).contains(&t) {
            0.5 * (t * 440.0 * std::f64::consts::TAU).sin()
        } else {
            0.0
        }
    });
}

#[test]
fn loudness_stays_in_step_at_every_common_sample_rate() {
    let dir = tempfile::tempdir().unwrap();
    let hop = mien::motion::audio::HOP;
    let mut onsets = Vec::new();
    for rate in [22_050, 44_100, 48_000] {
        let wav = dir.path().join(format!("r{rate}.wav"));
        tone_wav(&wav, rate, 60.0, 59.0);
        let flap = mien::motion::audio::load_wav(&wav, 0.0, &Default::default()).unwrap();
        // The recording's length, to the hop.
        assert!((flap.end() - 60.0).abs() <= hop, "{rate} Hz ends at {}", flap.end());
        // When the mouth is half open, stepping through time by a tenth of a hop.
        let onset = (0..600_000)
            .map(|k| 58.9 + k as f64 * hop / 10.0)
            .find(|&t| flap.at(t) > 0.5)
            .expect("the tone opens the mouth");
        onsets.push((rate, onset));
    }
    for &(rate, t) in &onsets {
        // Within a hop of the tone (plus the 15 ms attack's lag).
        assert!(
            (59.0 - hop..59.0 + 3.0 * hop).contains(&t),
            "{rate} Hz opens at {t:.3} s"
        );
        assert!(
            (t - onsets[2].1).abs() <= hop,
            "{rate} Hz is out of step with 48 kHz: {onsets:?}"
        );
    }
}

#[test]
fn sample_rates_outside_speech_recordings_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for rate in [1, 7_999, 384_001] {
        let wav = dir.path().join(format!("r{rate}.wav"));
        tone_wav(&wav, rate, 0.01f64.max(2.0 / rate as f64), 0.0);
        let err = mien::motion::audio::load_wav(&wav, 0.0, &Default::default())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!("{rate} Hz")) && err.contains("8000–384000"),
            "{err}"
        );
    }
    for rate in [8_000, 384_000] {
        let wav = dir.path().join(format!("ok{rate}.wav"));
        tone_wav(&wav, rate, 0.2, 0.0);
        assert!(
            mien::motion::audio::load_wav(&wav, 0.0, &Default::default()).is_ok(),
            "{rate} Hz"
        );
    }
}
