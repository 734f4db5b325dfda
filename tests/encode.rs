//! The encoders, decoded back: a GIF shows the rendered frames within a stated
//! colour tolerance and with the input's transparency; an APNG has the right
//! frames, delays and loop count and is lossless; an animated WebP (decoded by
//! libwebp, its container read by hand) shows each frame at its time,
//! losslessly or within a stated tolerance, with its loop count; a PNG
//! sequence has its frames; thread count changes no byte.

mod common;

use std::path::{Path, PathBuf};

use image::RgbaImage;
use mien::motion::timeline::{self, Overrides, Timeline};
use mien::render::{Silent, frame_faps, load_subject, render};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const CLIP: &str = r#"face = "../faces/sample.png"
landmarks = "../faces/sample.json"
fps = 24
size = 128
loop = 2
blink = { every = 1.0, seed = 5 }
[[keys]]
at = 0.0
expression = "neutral"
[[keys]]
at = 0.5
expression = "surprise"
ease = "quad-out"
[[keys]]
at = 1.0
expression = "laugh"
[[visemes]]
at = 0.3
viseme = "oh"
duration = 0.2
"#;

fn clip(output: &Path) -> Timeline {
    let ov = Overrides {
        output: Some(output.to_string_lossy().into_owned()),
        ..Default::default()
    };
    timeline::parse(CLIP, &root().join("timelines/clip.toml"), &common::profiles(), &ov).unwrap()
}

/// The frames as mien renders them, before encoding.
fn rendered(tl: &Timeline) -> Vec<RgbaImage> {
    let s = load_subject(tl).unwrap();
    let rig = common::profiles().rig;
    frame_faps(tl).iter().map(|v| s.render(&rig, v).0).collect()
}

use common::{decode_gif, psnr};

#[test]
fn gif_decodes_back_to_the_rendered_frames() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip.gif");
    let tl = clip(&out);
    let summary = render(&tl, &common::profiles(), &Silent).unwrap();
    let want = rendered(&tl);
    assert_eq!(summary.frames, want.len());
    let (shown, delays, repeat) = decode_gif(&out);
    assert_eq!(repeat, gif::Repeat::Finite(2));
    // Identical frames are merged into one with their delays added, and a
    // frame may end in a short one that clears pixels turning transparent:
    // expand the decoded frames back to one per rendered frame by time (the
    // one showing when the rendered frame's time starts).
    let expected_delays = mien::encode::gif_delays(want.len(), tl.fps());
    assert_eq!(
        delays.iter().map(|&d| d as u32).sum::<u32>(),
        expected_delays.iter().map(|&d| d as u32).sum::<u32>()
    );
    let mut per_frame = Vec::new();
    let (mut k, mut left) = (0usize, delays[0] as i32);
    for d in &expected_delays {
        while left <= 0 {
            k += 1;
            left += delays[k] as i32;
        }
        per_frame.push(&shown[k]);
        left -= *d as i32;
    }
    // Stated tolerance: every frame at least 38 dB PSNR over its opaque
    // pixels (255 colours + dithering), and transparency exactly where the
    // render is transparent (alpha < 128).
    let mut worst = f64::INFINITY;
    for (i, (w, s)) in want.iter().zip(&per_frame).enumerate() {
        worst = worst.min(psnr(w, s));
        for (p, q) in w.pixels().zip(s.pixels()) {
            assert_eq!(p.0[3] >= 128, q.0[3] == 255, "frame {i}: transparency differs");
        }
    }
    assert!(worst >= 38.0, "worst frame PSNR {worst:.1} dB");
    assert!(
        want.iter().any(|f| f.pixels().any(|p| p.0[3] == 0)),
        "the sample face has a transparent background"
    );
}

#[test]
fn gif_apng_and_webm_bytes_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let with_webm =
        !common::skip_without_webm("gif_apng_and_webm_bytes_do_not_depend_on_the_thread_count (its WebM part)");
    let formats: &[&str] = if with_webm {
        &["gif", "png", "webm"]
    } else {
        &["gif", "png"]
    };
    for ext in formats {
        let bytes = |threads: usize| {
            let out = dir.path().join(format!("t{threads}.{ext}"));
            let tl = clip(&out);
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| render(&tl, &common::profiles(), &Silent).unwrap());
            std::fs::read(&out).unwrap()
        };
        let one = bytes(1);
        assert!(one == bytes(3), "{ext}: 1 and 3 threads differ");
    }
}

/// A photo: dithering drives its darkest and brightest colours past 0 and
/// 255, where the GIF's shared colour memo must still be filled the same
/// whichever thread gets there first (the sample face's flat colours never
/// leave the range). With the nearest colour searched for the unclamped
/// colour, as a refactor once did, this fails (3 of 3 runs at 512²; at
/// 192² it passed).
#[test]
fn a_photo_gif_does_not_depend_on_the_thread_count() {
    const PHOTO: &str = r#"face = "../tests/photos/astronaut.jpg"
landmarks = "../tests/photos/astronaut.pts"
fps = 25
size = 512
[[keys]]
at = 0.0
expression = "neutral"
[[keys]]
at = 1.2
expression = "laugh"
"#;
    let dir = tempfile::tempdir().unwrap();
    let bytes = |threads: usize| {
        let out = dir.path().join(format!("photo-{threads}.gif"));
        let ov = Overrides {
            output: Some(out.to_string_lossy().into_owned()),
            ..Default::default()
        };
        let tl = timeline::parse(PHOTO, &root().join("timelines/photo.toml"), &common::profiles(), &ov).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&tl, &common::profiles(), &Silent).unwrap());
        std::fs::read(&out).unwrap()
    };
    let one = bytes(1);
    assert!(one == bytes(3), "1 and 3 threads differ");
}

#[test]
fn apng_has_its_frames_delays_and_loops_losslessly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip.png");
    let tl = clip(&out);
    render(&tl, &common::profiles(), &Silent).unwrap();
    let want = rendered(&tl);
    let bytes = std::fs::read(&out).unwrap();
    // Composed as a player composes them, every frame is the rendered one.
    let (shown, plays, _) = common::decode_apng(&bytes);
    assert_eq!(shown.len(), want.len());
    assert_eq!(plays, 3, "loop = 2: plays once and twice more");
    for (i, (w, (_, _, img))) in want.iter().zip(&shown).enumerate() {
        assert!(img == w, "frame {i} is not lossless");
    }
    // After the first, a frame stores only the rectangle that changed.
    let mut dec = png::Decoder::new(std::io::Cursor::new(&bytes)).read_info().unwrap();
    let (fw, fh) = (dec.info().width, dec.info().height);
    let mut buf = vec![0; dec.output_buffer_size().unwrap()];
    let mut stored = Vec::new();
    for _ in 0..want.len() {
        dec.next_frame(&mut buf).unwrap();
        let fc = dec.info().frame_control.unwrap();
        assert_eq!((fc.delay_num, fc.delay_den), (1, 24));
        stored.push(fc.width * fc.height);
    }
    assert_eq!(stored[0], fw * fh, "the first frame is whole");
    let later: u32 = stored[1..].iter().sum();
    assert!(
        later < (want.len() as u32 - 1) * fw * fh / 2,
        "later frames store {later} pixels of {}",
        (want.len() as u32 - 1) * fw * fh
    );
}

#[test]
fn png_sequence_is_a_folder_of_frames() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frames/");
    let tl = clip(&out);
    render(&tl, &common::profiles(), &Silent).unwrap();
    let want = rendered(&tl);
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), want.len());
    assert_eq!(names[0], "frame_0001.png");
    assert_eq!(names.last().unwrap(), &format!("frame_{:04}.png", want.len()));
    let third = image::open(out.join("frame_0003.png")).unwrap().to_rgba8();
    assert!(third == want[2]);
    // Rendering again replaces the folder whole; nothing stray is left beside it.
    render(&tl, &common::profiles(), &Silent).unwrap();
    let beside: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(beside.len(), 1, "{beside:?}");
}

/// The decoded frame showing at each rendered frame's start.
fn shown_at(decoded: &[common::Shown], frames: usize, fps: mien::clip::Fps) -> Vec<&RgbaImage> {
    (0..frames)
        .map(|i| {
            let t = mien::encode::webp::start_ms(i, fps);
            &decoded
                .iter()
                .find(|(s, e, _)| *s <= t && t < *e)
                .expect("a frame at every time")
                .2
        })
        .collect()
}

#[test]
fn webp_lossless_shows_every_rendered_frame_exactly_at_its_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip.webp");
    let tl = clip(&out);
    render(&tl, &common::profiles(), &Silent).unwrap();
    let want = rendered(&tl);
    let (decoded, loops, size) = common::decode_webp(&out);
    assert_eq!(size, want[0].dimensions());
    assert_eq!(loops, 3, "loop = 2: plays once and twice more");
    assert_eq!(
        decoded.last().unwrap().1,
        mien::encode::webp::start_ms(want.len(), tl.fps()),
        "whole clip's time"
    );
    for (i, (w, s)) in want.iter().zip(shown_at(&decoded, want.len(), tl.fps())).enumerate() {
        for (p, q) in w.pixels().zip(s.pixels()) {
            // Lossless: every visible pixel exact; under alpha 0 the colour
            // is free (libwebp may change it).
            if p.0[3] == 0 {
                assert_eq!(q.0[3], 0, "frame {i}: transparency differs");
            } else {
                assert_eq!(p, q, "frame {i} is not lossless");
            }
        }
    }
    assert!(
        want[0].pixels().any(|p| p.0[3] == 0),
        "the clip has transparency to keep"
    );
}

#[test]
fn webp_lossy_is_close_keeps_alpha_and_is_smaller() {
    let dir = tempfile::tempdir().unwrap();
    let lossless = dir.path().join("a.webp");
    render(&clip(&lossless), &common::profiles(), &Silent).unwrap();
    let out = dir.path().join("b.webp");
    let ov = Overrides {
        output: Some(out.to_string_lossy().into_owned()),
        quality: Some(80.0),
        ..Default::default()
    };
    let tl = timeline::parse(CLIP, &root().join("timelines/clip.toml"), &common::profiles(), &ov).unwrap();
    render(&tl, &common::profiles(), &Silent).unwrap();
    let want = rendered(&tl);
    let (decoded, _, _) = common::decode_webp(&out);
    let mut worst = f64::INFINITY;
    for (i, (w, s)) in want.iter().zip(shown_at(&decoded, want.len(), tl.fps())).enumerate() {
        worst = worst.min(psnr(w, s));
        let flipped = w
            .pixels()
            .zip(s.pixels())
            .filter(|(p, q)| (p.0[3] >= 128) != (q.0[3] >= 128))
            .count();
        assert!(
            flipped * 1000 <= w.pixels().len(),
            "frame {i}: {flipped} pixels changed side of half alpha"
        );
    }
    // Stated tolerance at quality 80 on a 128² cartoon.
    assert!(worst >= 30.0, "worst frame PSNR {worst:.1} dB");
    let (a, b) = (
        std::fs::metadata(&lossless).unwrap().len(),
        std::fs::metadata(&out).unwrap().len(),
    );
    assert!(b < a, "lossy {b} bytes, lossless {a}");
}

#[test]
fn webp_stores_a_still_once_and_bytes_do_not_depend_on_threads() {
    let dir = tempfile::tempdir().unwrap();
    // One neutral key: every frame is the neutral face, one stored frame.
    let still = "face = \"../faces/sample.png\"\nlandmarks = \"../faces/sample.json\"\nfps = 25\nduration = 1.2\nsize = 64\n\
                 [[keys]]\nat = 0.0\nexpression = \"neutral\"\n";
    let out = dir.path().join("still.webp");
    let ov = Overrides {
        output: Some(out.to_string_lossy().into_owned()),
        ..Default::default()
    };
    let tl = timeline::parse(still, &root().join("timelines/still.toml"), &common::profiles(), &ov).unwrap();
    let summary = render(&tl, &common::profiles(), &Silent).unwrap();
    assert_eq!(summary.frames, 30);
    let (decoded, loops, _) = common::decode_webp(&out);
    assert_eq!(loops, 0, "loops forever by default");
    // The picture is stored once; the second half of its time is a
    // one-pixel frame that changes nothing (one whole frame alone would
    // become a still picture).
    assert_eq!(decoded.len(), 2);
    assert_eq!((decoded[0].0, decoded[0].1, decoded[1].1), (0, 600, 1200));
    assert_eq!(decoded[0].2, decoded[1].2);
    let bytes = std::fs::read(&out).unwrap();
    let frames: Vec<&[u8]> = common::riff_chunks(&bytes)
        .into_iter()
        .filter(|c| &c.0 == b"ANMF")
        .map(|c| c.1)
        .collect();
    let side = |f: &[u8], at: usize| 1 + (f[at] as u32 | (f[at + 1] as u32) << 8 | (f[at + 2] as u32) << 16);
    assert_eq!((side(frames[0], 6), side(frames[0], 9)), (64, 64));
    assert_eq!((side(frames[1], 6), side(frames[1], 9)), (1, 1));
    let bytes = |threads: usize| {
        let out = dir.path().join(format!("t{threads}.webp"));
        let tl = clip(&out);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&tl, &common::profiles(), &Silent).unwrap());
        std::fs::read(&out).unwrap()
    };
    assert!(bytes(1) == bytes(3), "1 and 3 threads differ");
}

#[test]
fn quality_is_for_webp_only_and_between_0_and_100() {
    let dir = tempfile::tempdir().unwrap();
    let tl = root().join("timelines/wink.toml");
    let tl = tl.to_str().unwrap();
    let gif = dir.path().join("w.gif");
    common::fails(
        &["render", tl, "-o", gif.to_str().unwrap(), "--quality", "80"],
        &gif,
        &["--quality", ".webp"],
    );
    let webp = dir.path().join("w.webp");
    common::fails(
        &["render", tl, "-o", webp.to_str().unwrap(), "--quality", "120"],
        &webp,
        &["--quality", "between 0 and 100"],
    );
    common::fails(
        &["render", tl, "-o", webp.to_str().unwrap(), "--quality", "-1"],
        &webp,
        &["--quality"],
    );
}

#[test]
fn a_loop_whose_end_does_not_flow_into_its_start_is_warned_of() {
    let keys_to = |end: &str, looping: &str| {
        format!(
            "face = \"../faces/sample.png\"\nlandmarks = \"../faces/sample.json\"\nfps = 10\nduration = 1.2\nsize = 128\n{looping}\
             [[keys]]\nat = 0.0\nexpression = \"neutral\"\n[[keys]]\nat = 0.5\nexpression = \"laugh\"\n\
             [[keys]]\nat = 1.1\nexpression = \"{end}\"\n"
        )
    };
    let warning = |text: &str| {
        let tl = timeline::parse(
            text,
            &root().join("timelines/seam.toml"),
            &common::profiles(),
            &Overrides::default(),
        )
        .unwrap();
        let subject = load_subject(&tl).unwrap();
        mien::render::seam_warning(&tl, &subject, &common::profiles(), &frame_faps(&tl))
    };
    let jump = warning(&keys_to("laugh", "")).expect("ends laughing, starts neutral: a jump");
    assert!(jump.contains("seam.toml") && jump.contains("loop = false"), "{jump}");
    assert_eq!(warning(&keys_to("neutral", "")), None, "back to neutral: seamless");
    assert_eq!(
        warning(&keys_to("laugh", "loop = false\n")),
        None,
        "plays once: no seam"
    );
    // Every shipped timeline that loops, loops seamlessly.
    for t in ["hello", "emoticons", "laugh", "wink", "lipsync"] {
        let path = root().join(format!("timelines/{t}.toml"));
        let tl = timeline::load(&path, &common::profiles(), &Overrides::default()).unwrap();
        let subject = load_subject(&tl).unwrap();
        assert_eq!(
            mien::render::seam_warning(&tl, &subject, &common::profiles(), &frame_faps(&tl)),
            None,
            "{t}"
        );
    }
}

/// The summary says where the time went: loading, the GIF's palette (only
/// for a GIF), frames and encoding, each part of the whole; loading, the
/// palette and the longer of frames and encoding (which run side by side)
/// together no more than it.
#[test]
fn the_summary_accounts_for_every_stage() {
    let dir = tempfile::tempdir().unwrap();
    for (ext, palette) in [("gif", true), ("png", false)] {
        let out = dir.path().join(format!("clip.{ext}"));
        let tl = clip(&out);
        let s = render(&tl, &common::profiles(), &Silent).unwrap();
        assert_eq!(s.palette_seconds > 0.0, palette, "{ext}: palette {}", s.palette_seconds);
        for (stage, t) in [
            ("load", s.load_seconds),
            ("frames", s.render_seconds),
            ("encoding", s.encode_seconds),
        ] {
            assert!(
                t > 0.0 && t <= s.total_seconds,
                "{ext}: {stage} {t} of {}",
                s.total_seconds
            );
        }
        let parts = s.load_seconds + s.palette_seconds + s.render_seconds.max(s.encode_seconds);
        assert!(
            parts <= s.total_seconds * 1.01,
            "{ext}: {parts} s of parts in {} s",
            s.total_seconds
        );
        let line = mien::commands::summary_line(&tl, &s);
        for word in ["load ", "frames ", "encoding "] {
            assert!(line.contains(word), "{line}");
        }
        assert_eq!(line.contains("palette "), palette, "{line}");
    }
}

/// A small odd-sized clip with a moving soft disc on a transparent
/// ground; frames 2 and 3 equal.
fn disc_clip() -> Vec<RgbaImage> {
    let frame = |shift: f32| {
        RgbaImage::from_fn(65, 49, |x, y| {
            let d = ((x as f32 - 20.0 - shift).powi(2) + (y as f32 - 24.0).powi(2)).sqrt();
            let a = (255.0 * (18.0 - d).clamp(0.0, 1.0)) as u8;
            image::Rgba([200, (x * 3) as u8, (y * 5) as u8, a])
        })
    };
    vec![frame(0.0), frame(6.0), frame(12.0), frame(12.0), frame(18.0)]
}

#[test]
fn webm_frames_decode_back_close_with_their_alpha_and_times() {
    if common::skip_without_webm("webm_frames_decode_back_close_with_their_alpha_and_times") {
        return;
    }
    let frames = disc_clip();
    let info = mien::encode::ClipInfo {
        width: 65,
        height: 49,
        frames: frames.len(),
        fps: mien::clip::Fps::new(24.0).unwrap(),
        repeat: mien::clip::Repeat::Forever,
        quality: Some(90.0),
    };
    let bytes = mien::encode::webm::encode_frames(Path::new("t.webm"), &info, &frames).unwrap();
    // Encoding is deterministic.
    assert_eq!(
        bytes,
        mien::encode::webm::encode_frames(Path::new("t.webm"), &info, &frames).unwrap()
    );
    let shown = mien::encode::webm::decode(&bytes).unwrap();
    // Frame 3 equals frame 2: frame 2 shows for both.
    let starts: Vec<(u64, u64)> = shown.iter().map(|s| (s.start_ms, s.end_ms)).collect();
    assert_eq!(starts, [(0, 42), (42, 83), (83, 167), (167, 208)]);
    for (s, want) in shown.iter().zip([&frames[0], &frames[1], &frames[2], &frames[4]]) {
        let (mut err, mut n, mut alpha_err) = (0.0f64, 0usize, 0.0f64);
        for (p, q) in s.image.pixels().zip(want.pixels()) {
            alpha_err += (p[3] as f64 - q[3] as f64).abs();
            if q[3] == 255 {
                err += (0..3).map(|k| (p[k] as f64 - q[k] as f64).powi(2)).sum::<f64>();
                n += 3;
            }
        }
        let psnr = 10.0 * (255.0f64.powi(2) / (err / n as f64)).log10();
        assert!(psnr > 34.0, "{psnr:.1} dB");
        assert!(
            alpha_err / (65.0 * 49.0) < 2.0,
            "alpha off by {}",
            alpha_err / (65.0 * 49.0)
        );
    }
    // Opaque frames: no alpha stream at all.
    let opaque: Vec<RgbaImage> = frames
        .iter()
        .map(|f| RgbaImage::from_fn(65, 49, |x, y| image::Rgba([f.get_pixel(x, y)[0], 9, 9, 255])))
        .collect();
    let bytes = mien::encode::webm::encode_frames(Path::new("t.webm"), &info, &opaque).unwrap();
    let movie = mien::encode::webm::ebml::read(&bytes).unwrap();
    assert!(!movie.alpha && movie.blocks.iter().all(|b| b.alpha.is_none()));
    assert!(
        mien::encode::webm::decode(&bytes)
            .unwrap()
            .iter()
            .all(|s| s.image.pixels().all(|p| p[3] == 255))
    );
}

/// The ABI table mien drives libvpx by (src/encode/webm/vpx_abi.rs) against
/// the system's libvpx headers, where they are installed: the probe that
/// wrote the table (tools/vpx-abi-probe.c) compiled against them gives the
/// same offsets, sizes and constants as mien's structs, and the ABI number
/// the table gives the library that opens.
#[cfg(feature = "webm")]
#[test]
fn vpx_abi_table_matches_the_installed_headers() {
    use mien::encode::webm::{vpx, vpx_abi};
    let test = "vpx_abi_table_matches_the_installed_headers";
    let include = ["/usr/include", "/usr/local/include", "/opt/homebrew/include"]
        .into_iter()
        .map(PathBuf::from)
        .find(|d| d.join("vpx/vpx_encoder.h").exists());
    let Some(include) = include else {
        common::skip(
            "webm",
            test,
            "no libvpx headers (vpx/vpx_encoder.h) to check the table against; Debian: apt-get install libvpx-dev",
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("probe");
    let cc = std::process::Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .arg("-O1")
        .arg(format!("-I{}", include.display()))
        .arg("-o")
        .arg(&exe)
        .arg(common::root().join("tools/vpx-abi-probe.c"))
        .output()
        .expect("run the C compiler");
    assert!(cc.status.success(), "{}", String::from_utf8_lossy(&cc.stderr));
    let out = std::process::Command::new(&exe).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let headers: std::collections::BTreeMap<&str, i64> = text
        .split_whitespace()
        .map(|kv| {
            let (k, v) = kv.split_once('=').unwrap();
            (k, v.parse().unwrap())
        })
        .collect();
    for (key, ours, _) in vpx_abi::layout() {
        assert_eq!(headers.get(key), Some(&(ours as i64)), "{key}");
    }
    for (key, ours) in vpx_abi::constants() {
        assert_eq!(headers.get(key), Some(&ours), "{key}");
    }
    assert!(headers["sizeof.vpx_codec_ctx_t"] as usize <= vpx_abi::CTX_ROOM);
    assert!(headers["sizeof.vpx_codec_enc_cfg_t"] as usize <= vpx_abi::ENC_CFG_ROOM);
    let abi = headers["encoder_abi"] as i32;
    match vpx::lib() {
        Ok(lib) => {
            let r = lib.release;
            eprintln!("{} is libvpx {:?}, encoder ABI {}", lib.name, r.version, r.encoder_abi);
            assert_eq!(r.encoder_abi, abi, "the headers are not the library's release");
            assert_eq!(r.decoder_abi as i64, headers["decoder_abi"]);
            if cfg!(all(unix, target_pointer_width = "64")) {
                assert_eq!(r.enc_cfg_size as i64, headers["sizeof.vpx_codec_enc_cfg_t"]);
            }
        }
        Err(e) => {
            assert!(
                vpx_abi::RELEASES.iter().any(|r| r.encoder_abi == abi),
                "headers of encoder ABI {abi}, a release not in the table"
            );
            common::skip("webm", test, &format!("(its library part) {}", e.what_and_hint().0));
        }
    }
}
