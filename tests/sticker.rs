//! Sticker presets: every preset is well formed; `--preset whatsapp` writes
//! an animated WebP on the platform's canvas, within its frame-rate cap and
//! byte budget, on a flat cartoon and on a detailed photo, every frame
//! shown close to the render at its time with its alpha exact; a clip too long,
//! a budget nothing fits and a format mien cannot fit yet are errors that
//! write nothing.

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use common::{fails, mien, root, stderr};

#[test]
fn every_preset_is_well_formed() {
    let all = mien::sticker::presets().unwrap();
    let names: BTreeSet<&str> = all.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names.len(), all.len(), "names are unique");
    for want in [
        "telegram",
        "telegram-emoji",
        "whatsapp",
        "signal",
        "line",
        "discord",
        "discord-emoji",
        "slack-emoji",
        "kakao",
    ] {
        assert!(names.contains(want), "{want} is missing");
    }
    for p in &all {
        assert!(
            ["webp", "webm", "apng", "gif"].contains(&p.format.as_str()),
            "{}: {}",
            p.name,
            p.format
        );
        assert!(
            p.width >= 16 && p.height >= 16 && p.fps_max > 0.0 && p.bytes_max > 1000,
            "{p:?}"
        );
        assert!(!p.upload.is_empty());
    }
    let wa = mien::sticker::preset("whatsapp").unwrap();
    assert_eq!((wa.side(), wa.bytes_max, wa.seconds_max), (512, 500_000, Some(10.0)));
    // At least 8 ms a frame and at most 30 fps: the rates tried are capped,
    // and whole milliseconds a frame (30 fps would alternate 33 and 34).
    assert_eq!(wa.frame_rates(60.0, 2.0)[0], 25.0);
    assert_eq!(
        wa.frame_rates(25.0, 2.0)[0],
        25.0,
        "the clip's own rate where it is exact"
    );
    assert!(wa.frame_rates(25.0, 2.0).windows(2).all(|w| w[0] > w[1]));
    // LINE: at most 20 frames, at least 5 (a 2 s loop at 10 fps).
    let line = mien::sticker::preset("line").unwrap();
    assert_eq!(line.frame_rates(25.0, 2.0)[0], 10.0);
    assert!(
        line.frame_rates(25.0, 2.0)
            .iter()
            .all(|&r| (5.0..=20.0).contains(&(r * 2.0).round()))
    );
    assert_eq!(
        (line.plays(2.0), line.plays(3.0), line.plays(0.5)),
        (Some(2), Some(1), Some(4))
    );
    assert_eq!(wa.plays(2.0), None, "WhatsApp stickers loop forever");
    // Every rate any preset tries gives every frame the same delay in its
    // format's unit: hundredths for GIF, milliseconds for WebP and WebM.
    for p in mien::sticker::presets().unwrap() {
        for clip in [60.0, 30.0, 25.0, 24.0, 15.0, 12.0] {
            let rates = p.frame_rates(clip, 2.0);
            assert!(rates[0] <= clip.min(p.fps_max), "{}: {rates:?}", p.name);
            for r in rates {
                let units = match p.format.as_str() {
                    "gif" => 100.0 / r,
                    "webp" | "webm" => 1000.0 / r,
                    _ => 1.0,
                };
                assert!(
                    (units - units.round()).abs() < 1e-9,
                    "{} at {clip} fps tries {r} fps",
                    p.name
                );
            }
        }
    }
}

/// Every frame shown for a whole number of frame periods at `fps`, each
/// period a whole number of milliseconds: a constant frame rate, held
/// frames as longer delays.
fn assert_whole_periods(name: &str, shown: &[(i64, i64)], fps: f64) {
    let period = 1000.0 / fps;
    assert!(
        (period - period.round()).abs() < 1e-9,
        "{name}: {fps} fps is not whole milliseconds a frame"
    );
    for &(s, e) in shown {
        let k = (e - s) as f64 / period;
        assert!(
            k >= 1.0 - 1e-9 && (k - k.round()).abs() < 1e-9,
            "{name}: a frame shows {} ms at {fps} fps",
            e - s
        );
    }
}

/// The frame rate a preset render's summary line gives.
fn said_fps(said: &str) -> f64 {
    said.split(" fps")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no frame rate in {said}"))
}

/// Renders `timeline` with `--preset whatsapp` into `out` and checks the
/// file against the preset.
fn check_whatsapp(timeline: &Path, out: &Path) -> String {
    let o = mien(&[
        "render",
        timeline.to_str().unwrap(),
        "--preset",
        "whatsapp",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    let bytes = std::fs::metadata(out).unwrap().len();
    assert!(bytes <= 500_000, "{bytes} bytes over the budget");
    assert!(said.contains(&format!("{bytes} of 500000 bytes")), "{said}");
    let (frames, loops, size) = common::decode_webp(out);
    assert_eq!(size, (512, 512));
    assert_eq!(loops, 0);
    for (s, e, _) in &frames {
        assert!(e - s >= 8, "a frame shows {} ms", e - s);
    }
    // At most 30 fps: no frame shorter than 33 ms (whole-ms rounding).
    assert!(
        frames.iter().all(|(s, e, _)| e - s >= 33),
        "{:?}",
        frames.iter().map(|f| f.1 - f.0).collect::<Vec<_>>()
    );
    let times: Vec<(i64, i64)> = frames.iter().map(|f| (f.0, f.1)).collect();
    assert_whole_periods("whatsapp", &times, said_fps(&said));
    said
}

/// The fitted WebP `webp` decoded against the lossless 512² render of
/// `timeline` at `fps`, frame by frame at each frame's time: the lowest
/// PSNR over opaque pixels, and the largest alpha difference.
fn against_render(webp: &Path, timeline: &Path, fps: f64, dir: &Path) -> (f64, u8) {
    let frames = dir.join(format!("{}-frames", webp.file_stem().unwrap().to_string_lossy()));
    let o = mien(&[
        "render",
        timeline.to_str().unwrap(),
        "--size",
        "512",
        "-o",
        &format!("{}/", frames.display()),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (shown, _, _) = common::decode_webp(webp);
    let (mut worst, mut alpha) = (f64::INFINITY, 0u8);
    for i in 0.. {
        let Ok(want) = image::open(frames.join(format!("frame_{:04}.png", i + 1))) else {
            break;
        };
        let want = want.to_rgba8();
        let t = (i as f64 * 1000.0 / fps).round() as i64;
        let got = &shown
            .iter()
            .find(|(s, e, _)| *s <= t && t < *e)
            .expect("a frame at every time")
            .2;
        worst = worst.min(common::psnr(&want, got));
        for (p, q) in want.pixels().zip(got.pixels()) {
            alpha = alpha.max(p.0[3].abs_diff(q.0[3]));
        }
    }
    (worst, alpha)
}

#[test]
fn whatsapp_fits_a_cartoon_and_a_photo() {
    let dir = tempfile::tempdir().unwrap();
    let hello = root().join("timelines/hello.toml");
    let said = check_whatsapp(&hello, &dir.path().join("hello.webp"));
    assert!(said.contains("whatsapp") && said.contains("upload:"), "{said}");
    // Lossy colour, exact alpha: every frame shown is close to the render
    // at its time (frames drawn over the one before, unchanged pixels
    // kept within the tolerance), and the cartoon's edges keep their alpha.
    let (worst, alpha) = against_render(&dir.path().join("hello.webp"), &hello, 25.0, dir.path());
    assert!(worst > 38.0, "hello: a frame at {worst:.2} dB");
    assert_eq!(alpha, 0, "hello: alpha off");
    // A detailed photo compresses worse than a flat cartoon: it must fit too.
    let photo = dir.path().join("photo.toml");
    std::fs::write(
        &photo,
        format!(
            "face = {:?}\nlandmarks = \"auto\"\nfps = 30\nduration = 3.0\n\
             [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 1.0\nexpression = \"laugh\"\n\
             [[keys]]\nat = 2.0\nexpression = \"surprise\"\n[[keys]]\nat = 2.9\nexpression = \"neutral\"\n",
            root().join("tests/photos/astronaut.jpg")
        ),
    )
    .unwrap();
    let fitted = dir.path().join("photo.webp");
    let said = check_whatsapp(&photo, &fitted);
    let q: u8 = said
        .split("lossy quality ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|q| q.parse().ok())
        .unwrap_or_else(|| panic!("a photo at 512² is over 500 kB lossless: {said}"));
    // The best quality that fits: the file is what a plain render at that
    // quality (and the rate the fit chose: 25 fps for the clip's 30, which
    // is no whole number of milliseconds) writes, and one better is over
    // the budget.
    let fps = said_fps(&said);
    assert_eq!(fps, 25.0, "{said}");
    let at = |q: u8| {
        let out = dir.path().join(format!("q{q}.webp"));
        let o = mien(&[
            "render",
            photo.to_str().unwrap(),
            "--size",
            "512",
            "--fps",
            &fps.to_string(),
            "--quality",
            &q.to_string(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(out).unwrap()
    };
    assert!(
        at(q) == std::fs::read(&fitted).unwrap(),
        "quality {q} rendered plainly differs"
    );
    let better = at(q + 1).len();
    assert!(better > 500_000, "quality {} is {better} bytes and fits", q + 1);
    let (worst, alpha) = against_render(&fitted, &photo, 30.0, dir.path());
    assert!(worst > 36.0, "photo: a frame at {worst:.2} dB");
    assert_eq!(alpha, 0, "photo: alpha off");
}

#[test]
fn fit_duration_plays_a_long_clip_faster_or_cuts_it_to_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let emoticons = root().join("timelines/emoticons.toml");
    let mut frames = Vec::new();
    for (how, said) in [
        ("speed", "(played 2.41× as fast: 12.05 s in 5.00 s)"),
        ("cut", "(cut at 5.00 s of 12.05 s)"),
    ] {
        let out = dir.path().join(format!("{how}.gif"));
        let o = mien(&[
            "render",
            emoticons.to_str().unwrap(),
            "--preset",
            "discord-emoji",
            "--fit-duration",
            how,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let line = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(line.contains(said), "{line}");
        let (f, delays, _) = common::decode_gif(&out);
        let total: u32 = delays.iter().map(|&d| d as u32 * 10).sum();
        assert_eq!(total, 5000, "{how}");
        frames.push(f);
    }
    // Both start on the same pose (each GIF has its own palette: close,
    // not equal); the sped-up clip ends on the last of the whole timeline
    // (neutral, as it began), the cut one mid-way.
    let (fast, cut) = (&frames[0], &frames[1]);
    let db = |a: &image::RgbaImage, b: &image::RgbaImage| common::psnr(a, b);
    assert!(db(&fast[0], &cut[0]) > 30.0, "{:.1} dB", db(&fast[0], &cut[0]));
    let (fast_end, cut_end) = (db(fast.last().unwrap(), &fast[0]), db(cut.last().unwrap(), &cut[0]));
    eprintln!("last frame against the first: sped up {fast_end:.1} dB, cut {cut_end:.1} dB");
    assert!(
        fast_end > 30.0 && cut_end < fast_end - 5.0,
        "{fast_end:.1} dB, {cut_end:.1} dB"
    );
}

#[test]
fn what_cannot_fit_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.webp");
    let o = |t: &str| root().join("timelines").join(t).to_string_lossy().into_owned();
    // Longer than the platform allows.
    fails(
        &[
            "render",
            &o("emoticons.toml"),
            "--preset",
            "whatsapp",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        &["10 s", "duration"],
    );
    // Telegram's 3 s (hello is 3.1 s), and an unknown preset. Without
    // libvpx the preset is refused first, for that.
    let webm = dir.path().join("x.webm");
    let why: &[&str] = if common::webm_missing().is_none() {
        &["telegram preset allows 3 s", "duration"]
    } else {
        &["--preset telegram", "WebM"]
    };
    fails(
        &[
            "render",
            &o("hello.toml"),
            "--preset",
            "telegram",
            "-o",
            webm.to_str().unwrap(),
        ],
        &webm,
        why,
    );
    fails(
        &[
            "render",
            &o("hello.toml"),
            "--preset",
            "myspace",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        &["whatsapp", "telegram"],
    );
    // The wrong kind of output for the preset.
    let gif = dir.path().join("x.gif");
    fails(
        &[
            "render",
            &o("hello.toml"),
            "--preset",
            "whatsapp",
            "-o",
            gif.to_str().unwrap(),
        ],
        &gif,
        &[".webp"],
    );
    // A budget nothing reaches: the error lists what was tried.
    let profiles = common::profiles();
    let mut tiny = mien::sticker::preset("whatsapp").unwrap();
    tiny.bytes_max = 2000;
    let load = |fps: Option<f64>| {
        let ov = mien::motion::timeline::Overrides {
            output: Some(out.to_string_lossy().into_owned()),
            size: Some(128),
            fps,
            ..Default::default()
        };
        mien::motion::timeline::load(&root().join("timelines/hello.toml"), &profiles, &ov)
    };
    let tl = load(None).unwrap();
    let e = mien::commands::render_preset(&tiny, &tl, &profiles, &|f| load(Some(f)), false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no encoding fits") && e.contains("lossy quality 0") && e.contains("10 fps"),
        "{e}"
    );
    assert!(!out.exists(), "nothing over the budget is written");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no temporary left");
}

#[test]
fn a_pack_has_its_stickers_tray_and_listing_and_a_rerun_redoes_only_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pack");
    let timelines = dir.path().join("timelines");
    std::fs::create_dir_all(&timelines).unwrap();
    let (face, points) = (common::sample("sample.png"), common::sample("sample.json"));
    let base = ["pack", "--face", &face, "--landmarks", &points, "--preset", "whatsapp"];
    let pack = |extra: &[&str]| {
        let mut args = base.to_vec();
        args.push("-o");
        args.push(out.to_str().unwrap());
        args.extend(extra);
        let o = mien(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let said = pack(&["--expressions", "smile,kiss"]);
    assert_eq!(said.matches("  made ").count(), 3, "two stickers and the tray: {said}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let stickers = manifest["stickers"].as_array().unwrap();
    assert_eq!(stickers.len(), 2);
    assert_eq!(stickers[1]["emoji"], "😘");
    for s in stickers {
        let file = out.join(s["file"].as_str().unwrap());
        let bytes = std::fs::metadata(&file).unwrap().len();
        assert_eq!(bytes, s["bytes"].as_u64().unwrap());
        assert!(bytes <= 500_000);
        let (frames, _, size) = common::decode_webp(&file);
        assert_eq!(size, (512, 512));
        // The loop starts and ends on its expression: its first and last
        // frames match.
        assert_eq!(
            frames.first().unwrap().2,
            frames.last().unwrap().2,
            "{file:?} loops without a jump"
        );
    }
    let tray = image::open(out.join("tray.png")).unwrap();
    assert_eq!((tray.width(), tray.height()), (96, 96));
    assert!(std::fs::metadata(out.join("tray.png")).unwrap().len() <= 50_000);
    // Again: nothing changed, nothing is rendered, no byte moves.
    let before = common::snapshot(&out);
    let said = pack(&["--expressions", "smile,kiss"]);
    assert_eq!(said.matches("up to date: ").count(), 3, "{said}");
    assert_eq!(common::snapshot(&out), before);
    // A new timeline: only it is made.
    std::fs::copy(root().join("timelines/wink.toml"), timelines.join("wink.toml")).unwrap();
    std::fs::write(
        timelines.join("wink.toml"),
        std::fs::read_to_string(timelines.join("wink.toml"))
            .unwrap()
            .replace("../faces/", &format!("{}/faces/", root().display())),
    )
    .unwrap();
    let said = pack(&[
        "--expressions",
        "smile,kiss",
        "--timelines",
        timelines.to_str().unwrap(),
    ]);
    assert_eq!(said.matches("up to date: ").count(), 3, "{said}");
    assert!(said.contains("made wink.webp"), "{said}");
    // An unknown expression is an error.
    let bad = dir.path().join("bad");
    let mut args = base.to_vec();
    args.extend(["--expressions", "smirk", "-o", bad.to_str().unwrap()]);
    fails(&args, &bad.join("manifest.json"), &["smirk"]);
    assert!(!bad.exists(), "nothing made for a bad pack");
}

/// A 3 s clip of `face` (talking, then an expression), `size` unset (the
/// preset sets it).
fn three_seconds(dir: &Path, name: &str, face: &Path, landmarks: &Path) -> std::path::PathBuf {
    let t = dir.join(format!("{name}.toml"));
    std::fs::write(
        &t,
        format!(
            "face = {face:?}\nlandmarks = {landmarks:?}\nfps = 25\nduration = 3.0\nloop = true\n\
             [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 1.0\nexpression = \"laugh\"\n\
             [[keys]]\nat = 2.0\nexpression = \"surprise\"\n[[keys]]\nat = 2.9\nexpression = \"neutral\"\n\
             [[visemes]]\nat = 0.2\nviseme = \"oh\"\nduration = 0.3\n[[visemes]]\nat = 0.5\nviseme = \"eh\"\nduration = 0.3\n"
        ),
    )
    .unwrap();
    t
}

/// The 3 s clip on the sample cartoon and on the astronaut photo.
fn cartoon_and_photo(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    (
        three_seconds(
            dir,
            "cartoon",
            &root().join("faces/sample.png"),
            &root().join("faces/sample.json"),
        ),
        three_seconds(
            dir,
            "photo",
            &root().join("tests/photos/astronaut.jpg"),
            &root().join("tests/photos/astronaut.pts"),
        ),
    )
}

/// Renders `timeline` with `--preset NAME`, decodes the file and checks it
/// against the preset: its format, canvas, loop, timing and budget, and
/// its pixels against the lossless frames at the frame rate chosen. Returns
/// the summary and the mean PSNR.
fn check_preset(name: &str, timeline: &Path, dir: &Path) -> (String, f64) {
    let preset = mien::sticker::preset(name).unwrap();
    let out = dir.join(format!("{name}.{}", preset.extension()));
    let o = mien(&[
        "render",
        timeline.to_str().unwrap(),
        "--preset",
        name,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    let bytes = std::fs::read(&out).unwrap();
    assert!(
        bytes.len() as u64 <= preset.bytes_max,
        "{name}: {} bytes over the budget",
        bytes.len()
    );
    assert!(
        said.contains(&format!("{} of {} bytes", bytes.len(), preset.bytes_max)),
        "{said}"
    );
    let fps = said_fps(&said);
    assert!(fps <= preset.fps_max);
    let shown: Vec<common::Shown> = match preset.format.as_str() {
        "apng" => {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
            let (frames, plays, size) = common::decode_apng(&bytes);
            assert_eq!(size, (preset.side(), preset.side()), "{name}");
            let want = preset.plays(3.0).map_or(0, u32::from);
            assert_eq!(plays, want, "{name}: plays");
            frames
        }
        "gif" => {
            assert_eq!(&bytes[..6], b"GIF89a");
            let (frames, delays, repeat) = common::decode_gif(&out);
            assert_eq!(repeat, gif::Repeat::Infinite, "{name}");
            assert_eq!(frames[0].dimensions(), (preset.side(), preset.side()), "{name}");
            let mut t = 0i64;
            frames
                .into_iter()
                .zip(delays)
                .map(|(f, d)| {
                    let s = t;
                    t += d as i64 * 10;
                    (s, t, f)
                })
                .collect()
        }
        "webm" => check_webm(name, &bytes, fps, preset.side(), timeline),
        f => panic!("{f}"),
    };
    if preset.format != "apng" {
        let times: Vec<(i64, i64)> = shown.iter().map(|f| (f.0, f.1)).collect();
        assert_whole_periods(name, &times, fps);
    }
    // The whole clip's length, to the GIF's centisecond.
    let end = shown.last().unwrap().1;
    assert!((end - 3000).abs() <= 10, "{name}: plays {end} ms");
    let fastest = 1000.0 / preset.fps_max;
    assert!(
        shown.iter().all(|(s, e, _)| (e - s) as f64 >= fastest - 10.0),
        "{name}: a frame shorter than {fastest} ms"
    );
    // Against the lossless frames at that rate and size.
    let frames_dir = dir.join(format!("{name}-frames"));
    let o = mien(&[
        "render",
        timeline.to_str().unwrap(),
        "--size",
        &preset.side().to_string(),
        "--fps",
        &fps.to_string(),
        "-o",
        &format!("{}/", frames_dir.display()),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut files: Vec<_> = std::fs::read_dir(&frames_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let mut sum = 0.0;
    for (i, f) in files.iter().enumerate() {
        let want = image::open(f).unwrap().to_rgba8();
        let t = (i as f64 * 1000.0 / fps).round() as i64;
        let got = &shown
            .iter()
            .find(|(s, e, _)| *s <= t && t < *e)
            .unwrap_or_else(|| panic!("{name}: nothing shown at {t} ms"))
            .2;
        sum += common::psnr(&want, got).min(60.0);
    }
    (said, sum / files.len() as f64)
}

/// A WebM read by a demuxer that is not mien's: one VP9 video track, no
/// audio, the canvas, AlphaMode 1 exactly when the face has transparency,
/// every frame starting on the frame-rate grid (round(i × 1000 / fps) ms)
/// and the clip 3 s long. Then decoded (libvpx, colour and alpha).
fn check_webm(name: &str, bytes: &[u8], fps: f64, side: u32, timeline: &Path) -> Vec<common::Shown> {
    use matroska_demuxer::{Frame, MatroskaFile, TrackType};
    assert_eq!(&bytes[..4], b"\x1a\x45\xdf\xa3", "{name}: an EBML file");
    let mut mkv = MatroskaFile::open(std::io::Cursor::new(bytes)).unwrap();
    assert_eq!(mkv.ebml_header().doc_type(), "webm", "{name}");
    let tracks = mkv.tracks().to_vec();
    assert_eq!(tracks.len(), 1, "{name}: one track");
    assert_eq!(tracks[0].track_type(), TrackType::Video, "{name}: no audio");
    assert_eq!(tracks[0].codec_id(), "V_VP9", "{name}");
    let video = tracks[0].video().unwrap();
    assert_eq!(
        (video.pixel_width().get(), video.pixel_height().get()),
        (side as u64, side as u64),
        "{name}"
    );
    let toml = std::fs::read_to_string(timeline).unwrap();
    let face = if toml.contains("sample.png") {
        "sample.png"
    } else {
        "astronaut.jpg"
    };
    let transparent = face == "sample.png";
    assert_eq!(video.alpha_mode() == Some(1), transparent, "{name} on {face}: alpha");
    let scale = mkv.info().timestamp_scale().get();
    assert_eq!(scale, 1_000_000, "{name}: ms timestamps");
    let length = mkv.info().duration().unwrap();
    assert!((length - 3000.0).abs() < 1e-6, "{name}: {length} ms");
    let (mut starts, mut ends) = (Vec::new(), Vec::new());
    let mut frame = Frame::default();
    while mkv.next_frame(&mut frame).unwrap() {
        starts.push(frame.timestamp);
        // Every block says how long it shows (BlockDuration).
        let d = frame
            .duration
            .unwrap_or_else(|| panic!("{name}: a block at {} ms without a duration", frame.timestamp));
        ends.push(frame.timestamp + d);
    }
    // Each frame lasts until the next, and the last to the clip's end: a
    // player shows all of the 3 s, and one that fills a constant frame
    // rate from the durations gives duration × fps frames.
    assert_eq!(&ends[..ends.len() - 1], &starts[1..], "{name}: durations");
    assert_eq!(
        *ends.last().unwrap() as f64,
        length,
        "{name}: the last frame lasts to the end"
    );
    let grid: Vec<u64> = (0..(3.0 * fps).round() as usize)
        .map(|i| (i as f64 * 1000.0 / fps).round() as u64)
        .collect();
    assert!(
        starts.iter().all(|s| grid.contains(s)),
        "{name}: {starts:?} off the grid"
    );
    assert!(
        starts.windows(2).all(|w| w[0] < w[1]) && starts[0] == 0,
        "{name}: {starts:?}"
    );
    let decoded = mien::encode::webm::decode(bytes).unwrap();
    assert_eq!(decoded.len(), starts.len(), "{name}");
    decoded
        .into_iter()
        .zip(&starts)
        .map(|(d, &s)| {
            assert_eq!(d.start_ms, s);
            assert_eq!(d.image.dimensions(), (side, side));
            (d.start_ms as i64, d.end_ms as i64, d.image)
        })
        .collect()
}

/// A Telegram pack: WebM stickers within the budget, each with its alpha,
/// listed in the manifest; no tray icon (Telegram asks for none).
#[test]
fn a_telegram_pack_has_webm_stickers_with_alpha_within_the_budget() {
    if common::skip_without_webm("a_telegram_pack_has_webm_stickers_with_alpha_within_the_budget") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tg");
    let o = mien(&[
        "pack",
        "--face",
        root().join("faces/sample.png").to_str().unwrap(),
        "--landmarks",
        root().join("faces/sample.json").to_str().unwrap(),
        "--preset",
        "telegram",
        "--expressions",
        "laugh,blink",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["blink.webm", "laugh.webm", "manifest.json"]);
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    let listed = manifest["stickers"].as_array().unwrap();
    assert_eq!(listed.len(), 2);
    for entry in listed {
        let file = entry["file"].as_str().unwrap();
        let bytes = std::fs::read(out.join(file)).unwrap();
        assert!(bytes.len() <= 256_000, "{file}: {} bytes", bytes.len());
        assert_eq!(entry["bytes"].as_u64().unwrap(), bytes.len() as u64, "{file}");
        let shown = mien::encode::webm::decode(&bytes).unwrap();
        // A 2 s loop at 25 fps, 512², with the background transparent.
        assert_eq!(shown.last().unwrap().end_ms, 2000, "{file}");
        let first = &shown[0].image;
        assert_eq!(first.dimensions(), (512, 512));
        assert!(first.get_pixel(2, 2)[3] < 8, "{file}: the corner is transparent");
        assert!(first.get_pixel(256, 256)[3] > 247, "{file}: the face is opaque");
    }
}

#[test]
fn webm_presets_fit_a_cartoon_and_a_photo_with_alpha_where_the_face_has_it() {
    if common::skip_without_webm("webm_presets_fit_a_cartoon_and_a_photo_with_alpha_where_the_face_has_it") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (cartoon, photo) = cartoon_and_photo(dir.path());
    let mut report = Vec::new();
    for (clip, name, floor) in [
        (&cartoon, "telegram", 38.0),
        (&photo, "telegram", 35.0),
        (&cartoon, "telegram-emoji", 38.0),
        (&photo, "telegram-emoji", 35.0),
    ] {
        let (said, db) = check_preset(name, clip, dir.path());
        report.push(format!("{name:<14} {db:5.1} dB  {}", said.lines().next().unwrap()));
        assert!(
            db >= floor,
            "{name} on {clip:?}: mean PSNR {db:.1} dB < {floor}: {said}"
        );
        if clip == &cartoon {
            // The decoded alpha follows the lossless render's.
            let side = mien::sticker::preset(name).unwrap().side();
            let bytes = std::fs::read(dir.path().join(format!("{name}.webm"))).unwrap();
            let first = &mien::encode::webm::decode(&bytes).unwrap()[0].image;
            let want = image::open(dir.path().join(format!("{name}-frames/frame_0001.png")))
                .unwrap()
                .to_rgba8();
            assert_eq!(first.dimensions(), (side, side));
            let off: f64 = first
                .pixels()
                .zip(want.pixels())
                .map(|(a, b)| (a[3] as f64 - b[3] as f64).abs())
                .sum::<f64>()
                / (side * side) as f64;
            assert!(off < 1.5, "{name}: alpha off by {off:.2} on average");
            assert!(first.pixels().any(|p| p[3] == 0) && first.pixels().any(|p| p[3] == 255));
        }
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn apng_and_gif_presets_fit_a_cartoon_and_a_photo() {
    let dir = tempfile::tempdir().unwrap();
    let (cartoon, photo) = cartoon_and_photo(dir.path());
    let mut report = Vec::new();
    for (clip, presets, floor) in [
        (
            &cartoon,
            &["signal", "line", "discord", "slack-emoji", "kakao"][..],
            30.0,
        ),
        (
            &photo,
            &["signal", "line", "discord", "discord-emoji", "slack-emoji", "kakao"][..],
            25.0,
        ),
    ] {
        for name in presets {
            let (said, db) = check_preset(name, clip, dir.path());
            let line = said.lines().next().unwrap().to_string();
            report.push(format!(
                "{:<14} {:<8} {db:5.1} dB  {line}",
                name,
                clip.file_stem().unwrap().to_string_lossy()
            ));
            assert!(
                db >= floor,
                "{name} on {clip:?}: mean PSNR {db:.1} dB < {floor}: {said}"
            );
        }
    }
    eprintln!("{}", report.join("\n"));
}

/// `mien pack --rigid`: the expression stickers keep the glasses straight
/// (the bytes differ from a pack without them), a rerun with the same
/// regions is up to date, and editing the regions file makes the sticker
/// again.
#[test]
fn a_pack_takes_rigid_regions_and_remakes_a_sticker_when_they_change() {
    let dir = tempfile::tempdir().unwrap();
    let root = common::root();
    let out = dir.path().join("pack");
    let glasses = dir.path().join("glasses.json");
    std::fs::copy(root.join("tests/photos/grace_hopper-glasses.json"), &glasses).unwrap();
    let face = root.join("tests/photos/grace_hopper.jpg");
    let pts = root.join("tests/photos/grace_hopper.pts");
    let run = |rigid: bool| {
        let mut args = vec![
            "pack",
            "--face",
            face.to_str().unwrap(),
            "--landmarks",
            pts.to_str().unwrap(),
            "--preset",
            "slack-emoji",
            "--expressions",
            "surprise",
            "-o",
            out.to_str().unwrap(),
        ];
        if rigid {
            args.extend(["--rigid", glasses.to_str().unwrap()]);
        }
        let o = common::mien(&args);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let said = String::from_utf8_lossy(&o.stdout).into_owned() + &common::stderr(&o);
        (said, std::fs::read(out.join("surprise.gif")).unwrap())
    };
    let (_, plain) = run(false);
    let (said, straight) = run(true);
    assert!(said.contains("made surprise.gif"), "{said}");
    assert_ne!(plain, straight, "the regions change the sticker");
    let (said, again) = run(true);
    assert!(said.contains("up to date: surprise.gif"), "{said}");
    assert_eq!(again, straight);
    // Dropping the lens holes makes the glasses' region whole: a new sticker.
    let text = std::fs::read_to_string(&glasses).unwrap();
    let cut = text.find(",\n      \"holes\"").unwrap();
    let end = text.rfind("\n    }").unwrap();
    std::fs::write(&glasses, format!("{}{}", &text[..cut], &text[end..])).unwrap();
    let (said, whole) = run(true);
    assert!(said.contains("made surprise.gif"), "{said}");
    assert_ne!(whole, straight);
}

/// Without libvpx (MIEN_LIBVPX names a library that is not there), a
/// `.webm` render, a Telegram preset render and a Telegram pack each exit 1
/// with one message naming what to install, and write nothing; other
/// formats still render.
#[test]
fn without_libvpx_webm_is_refused_with_what_to_install_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-libvpx.so");
    let run = |args: &[&str]| {
        common::Command::new(common::bin())
            .args(args)
            .env("MIEN_LIBVPX", &missing)
            .output()
            .unwrap()
    };
    let hello = root().join("timelines/hello.toml");
    let wink = root().join("timelines/wink.toml");
    let (face, points) = (root().join("faces/sample.png"), root().join("faces/sample.json"));
    let webm = dir.path().join("hello.webm");
    std::fs::write(&webm, b"an older file").unwrap();
    let pack = dir.path().join("tg");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let asks: [Vec<String>; 3] = [
        vec!["render".into(), s(&hello), "-o".into(), s(&webm)],
        vec![
            "render".into(),
            s(&wink),
            "--preset".into(),
            "telegram".into(),
            "-o".into(),
            s(&webm),
        ],
        vec![
            "pack".into(),
            "--face".into(),
            s(&face),
            "--landmarks".into(),
            s(&points),
            "--preset".into(),
            "telegram".into(),
            "--expressions".into(),
            "laugh".into(),
            "-o".into(),
            s(&pack),
        ],
    ];
    for args in &asks {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 2, "one message and its hint: {err}");
        if cfg!(feature = "webm") {
            for part in [
                "needs the libvpx library",
                "no-such-libvpx.so",
                "apt install libvpx9",
                "dnf install libvpx",
                "pacman -S libvpx",
                "brew install libvpx",
            ] {
                assert!(err.contains(part), "{args:?}: {part:?} missing from {err}");
            }
        } else {
            assert!(err.contains("built without WebM support"), "{err}");
        }
        assert_eq!(std::fs::read(&webm).unwrap(), b"an older file", "{args:?}");
        assert!(!pack.exists(), "{args:?} made the pack folder");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 1, "{args:?} left {left:?}");
    }
    // Every other format still renders.
    let gif = dir.path().join("hello.gif");
    let o = run(&["render", &s(&hello), "-o", &s(&gif), "--size", "64", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
}

/// A sticker preset loops whatever the timeline says: a clip with
/// `loop = false` that ends far from its first frame is warned about (the
/// sticker is still written), and one that ends where it starts is not.
#[test]
fn a_preset_warns_of_a_loop_that_jumps_even_with_loop_false() {
    let dir = tempfile::tempdir().unwrap();
    let (face, lm) = (root().join("faces/sample.png"), root().join("faces/sample.json"));
    let write = |name: &str, last: &str| {
        let t = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &t,
            format!(
                "face = {:?}\nlandmarks = {:?}\nfps = 25\nloop = false\nduration = 1.0\n\
                 [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 0.4\nexpression = \"laugh\"\n\
                 [[keys]]\nat = 0.9\nexpression = \"{last}\"\n",
                face.to_str().unwrap(),
                lm.to_str().unwrap()
            ),
        )
        .unwrap();
        t
    };
    for (name, last, warned) in [("jumps", "laugh", true), ("returns", "neutral", false)] {
        let t = write(name, last);
        let out = dir.path().join(format!("{name}.webp"));
        let o = mien(&[
            "render",
            t.to_str().unwrap(),
            "--preset",
            "whatsapp",
            "-o",
            out.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert!(o.status.success(), "{err}");
        assert!(out.exists());
        assert_eq!(
            err.contains("the loop jumps") && err.contains("stickers always loop"),
            warned,
            "{name}: {err}"
        );
    }
}

/// Pixels of two frames that differ by more than 8 levels in a channel
/// (lossy coding's noise stays under it).
fn changed(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..4).any(|k| p.0[k].abs_diff(q.0[k]) > 8))
        .count()
}

/// A pack's stickers open on their expression (the still a chat shows):
/// no frame of the smile or surprise sticker is further from the neutral
/// face than its first; the loop still moves (a breath: some frame differs
/// from the first) and ends where it starts; and `neutral` moves too (a
/// blink).
#[test]
fn pack_stickers_open_on_their_expression_and_neutral_blinks() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pack");
    let (face, points) = (common::sample("sample.png"), common::sample("sample.json"));
    let o = mien(&[
        "pack",
        "--face",
        &face,
        "--landmarks",
        &points,
        "--preset",
        "whatsapp",
        "--expressions",
        "neutral,smile,surprise",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let frames = |name: &str| common::decode_webp(&out.join(format!("{name}.webp"))).0;
    let neutral = frames("neutral");
    let still = &neutral[0].2;
    let blink = neutral.iter().map(|f| changed(&f.2, still)).max().unwrap();
    assert!(
        blink > 200,
        "the neutral sticker does not move ({blink} pixels at most)"
    );
    for name in ["smile", "surprise"] {
        let f = frames(name);
        let from_neutral: Vec<usize> = f.iter().map(|x| changed(&x.2, still)).collect();
        let first = from_neutral[0];
        assert!(first > 500, "{name} opens on the neutral face ({first} pixels differ)");
        assert!(
            from_neutral.iter().all(|&d| d <= first + first / 20),
            "{name}: a later frame is further from neutral than the first: {from_neutral:?}"
        );
        let breath = f.iter().map(|x| changed(&x.2, &f[0].2)).max().unwrap();
        assert!(
            breath > 100,
            "{name}: the sticker does not move ({breath} pixels at most)"
        );
        // The loop's end is its start, within the lossy coding (frames are
        // drawn over the one before, small differences kept).
        let seam = common::psnr(&f.last().unwrap().2, &f[0].2);
        assert!(
            seam > 38.0,
            "{name}: the loop jumps ({seam:.1} dB from its last frame to its first)"
        );
        eprintln!(
            "{name}: {first} pixels from neutral at first, breath {breath}, seam {seam:.1} dB; neutral's blink {blink}"
        );
    }
}

/// LINE's animation sticker rules (LINE Creators Market guidelines, as
/// profiles/presets.toml cites them), checked on a decoded pack: APNG
/// within 320 × 270 with a side of 270, 5–20 frames, 1–4 plays within 4 s
/// in all, 300 KB each; a set of 8 (the default), with main.png 240 × 240
/// and tab.png 96 × 74; a set of another size is refused before anything
/// is made.
#[test]
fn a_line_pack_keeps_every_line_rule() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("line");
    let (face, points) = (common::sample("sample.png"), common::sample("sample.json"));
    let base = [
        "pack",
        "--face",
        face.as_str(),
        "--landmarks",
        points.as_str(),
        "--preset",
        "line",
    ];
    let mut args = base.to_vec();
    args.extend(["-o", out.to_str().unwrap()]);
    let o = mien(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let stickers = manifest["stickers"].as_array().unwrap();
    assert_eq!(stickers.len(), 8, "LINE sets are 8, 16 or 24");
    for s in stickers {
        let name = s["file"].as_str().unwrap();
        let bytes = std::fs::read(out.join(name)).unwrap();
        assert!(bytes.len() <= 300_000, "{name}: {} bytes", bytes.len());
        let (frames, plays, (w, h)) = common::decode_apng(&bytes);
        assert!(w <= 320 && h <= 270 && w.max(h) >= 270, "{name}: {w}×{h}");
        assert!((5..=20).contains(&frames.len()), "{name}: {} frames", frames.len());
        assert!((1..=4).contains(&plays), "{name}: plays {plays} times");
        let one = frames.last().unwrap().1;
        assert!(one * i64::from(plays) <= 4000, "{name}: {plays} plays of {one} ms");
        assert!(
            frames.iter().any(|f| f.2 != frames[0].2),
            "{name}: every frame is the same (LINE refuses it)"
        );
    }
    let size = |f: &str| image::open(out.join(f)).unwrap().to_rgba8().dimensions();
    assert_eq!(size("main.png"), (240, 240));
    assert_eq!(size("tab.png"), (96, 74));
    assert_eq!(manifest["main"]["file"], "main.png");
    // Three expressions are no LINE set: refused, nothing written.
    let other = dir.path().join("three");
    let mut args = base.to_vec();
    args.extend(["--expressions", "smile,laugh,kiss", "-o", other.to_str().unwrap()]);
    let o = mien(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("8, 16, 24") && err.contains("make 3"), "{err}");
    assert!(!other.exists(), "a refused pack created its folder");
}
