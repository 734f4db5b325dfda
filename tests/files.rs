//! What mien promises about files (TESTING.md, "Files"): it writes only what
//! it was asked to, never through a link or at a planted name, never over an
//! input; it reads only regular files, within bounds; and it refuses what it
//! cannot do instead of guessing. Each test here failed on the `main` before
//! these promises were made (issue 8).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{copy_dir, mien, root, sample, snapshot, stderr};

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// A scratch folder holding the sample face, its points, a short timeline
/// (`t.toml`) and a lip-sync script, all by relative names.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(sample("sample.png"), d.join("face.png")).unwrap();
    std::fs::copy(sample("sample.json"), d.join("face.json")).unwrap();
    std::fs::write(
        d.join("t.toml"),
        "face = \"face.png\"\nlandmarks = \"face.json\"\nsize = 64\nduration = 0.4\n\
         [[keys]]\nat = 0\nexpression = \"smile\"\n",
    )
    .unwrap();
    std::fs::write(d.join("cues.txt"), "0.0 ah\n0.2 mm\n").unwrap();
    dir
}

/// `mien CMD --face FACE --landmarks LM -o OUT` then `extra`; a still
/// poses `--profile smile` unless `extra` names a pose.
fn face_cmd(cmd: &str, face: &Path, lm: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = vec![cmd.into(), "--face".into(), s(face), "--landmarks".into(), s(lm)];
    v.extend(["-o".into(), s(out)]);
    if cmd == "still" && !extra.iter().any(|a| matches!(*a, "--profile" | "--viseme" | "--set")) {
        v.extend(["--profile".into(), "smile".into()]);
    }
    v.extend(extra.iter().map(|x| x.to_string()));
    v
}

/// [`face_cmd`] on the scratch folder's face.
fn scratch_cmd(cmd: &str, d: &Path, out: &str, extra: &[&str]) -> Vec<String> {
    face_cmd(cmd, &d.join("face.png"), &d.join("face.json"), &d.join(out), extra)
}

fn strs<S: AsRef<str>>(args: &[S]) -> Vec<&str> {
    args.iter().map(AsRef::as_ref).collect()
}

/// Runs mien and checks it failed cleanly: exit 1, one message mentioning
/// each of `mention`, and every file under `dir` byte-identical.
fn refused<S: AsRef<str>>(dir: &Path, args: &[S], mention: &[&str]) -> String {
    let args = strs(args);
    let before = snapshot(dir);
    let o = mien(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for m in mention {
        assert!(err.contains(m), "{args:?}: should mention {m:?}: {err}");
    }
    assert_eq!(snapshot(dir), before, "{args:?} changed a file");
    err
}

fn ok<S: AsRef<str>>(args: &[S]) -> String {
    let args = strs(args);
    let o = mien(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

// ---------------------------------------------------------------------------
// 1. A folder output replaces only its own frames.

#[test]
fn a_folder_output_replaces_only_its_own_frames() {
    let dir = scratch();
    let d = dir.path();
    let frames = d.join("frames");
    std::fs::create_dir(&frames).unwrap();
    std::fs::create_dir(frames.join("keep-me")).unwrap();
    let others = [
        (".gitkeep", &b""[..]),
        ("notes.txt", b"mine"),
        ("sheet.png", b"not a frame"),
        ("frame_01.png", b"not mien's spelling"),
        ("frame_0001.png.bak", b"a backup"),
        ("keep-me/frame_0001.png", b"in a subfolder"),
    ];
    for (name, bytes) in others {
        std::fs::write(frames.join(name), bytes).unwrap();
    }
    // Frames from an earlier, longer render.
    std::fs::write(frames.join("frame_0003.png"), b"old").unwrap();
    std::fs::write(frames.join("frame_0500.png"), b"old").unwrap();
    let out = ok(&["render", &s(&d.join("t.toml")), "-o", &format!("{}/", s(&frames))]);
    // 0.4 s at 25 fps: ten frames, all new, all decodable.
    for i in 1..=10 {
        let f = frames.join(format!("frame_{i:04}.png"));
        assert_eq!(image::open(&f).unwrap().width(), 64, "{}", f.display());
    }
    assert!(
        !frames.join("frame_0500.png").exists(),
        "the old frame past the new count"
    );
    assert!(out.contains("removed 1 older frame past frame_0010.png"), "{out}");
    for (name, bytes) in others {
        assert_eq!(std::fs::read(frames.join(name)).unwrap(), bytes, "{name}");
    }
    let left: Vec<String> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".mien"))
        .collect();
    assert!(left.is_empty(), "staging left behind: {left:?}");
}

#[test]
fn a_timelines_own_output_stays_in_its_folder() {
    let dir = scratch();
    let d = dir.path();
    std::fs::create_dir(d.join("photos")).unwrap();
    std::fs::write(d.join("photos/holiday.gif"), b"precious").unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    for output in ["../photos/", "../photos/holiday.gif", "/tmp/x.gif"] {
        let tl = d.join("sub/t.toml");
        std::fs::write(
            &tl,
            format!(
                "face = \"../face.png\"\nlandmarks = \"../face.json\"\noutput = {output:?}\n\
                 [[keys]]\nat = 0\nexpression = \"smile\"\n"
            ),
        )
        .unwrap();
        refused(
            d,
            &["render", &s(&tl)],
            &["key `output`", "leaves the timeline's folder", "-o"],
        );
    }
}

// ---------------------------------------------------------------------------
// 2. An output that is any input — by any name — is refused.

#[test]
fn every_input_is_protected_by_identity_not_name() {
    let dir = scratch();
    let d = dir.path();
    let tl = s(&d.join("t.toml"));
    // A WAV named like the output.
    common::write_wav(&d.join("speech.gif"), 16_000, 0.5, |_| 0.2);
    refused(
        d,
        &[
            "render",
            &tl,
            "--audio",
            &s(&d.join("speech.gif")),
            "-o",
            &s(&d.join("speech.gif")),
        ],
        &["is the input"],
    );
    // A lip-sync file reached through a symlink.
    std::os::unix::fs::symlink(d.join("cues.txt"), d.join("cues.gif")).unwrap();
    refused(
        d,
        &[
            "render",
            &tl,
            "--lipsync",
            &s(&d.join("cues.txt")),
            "-o",
            &s(&d.join("cues.gif")),
        ],
        &["is the input"],
    );
    // The timeline itself, through a hard link.
    std::fs::hard_link(d.join("t.toml"), d.join("t.gif")).unwrap();
    refused(d, &["render", &tl, "-o", &s(&d.join("t.gif"))], &["is the input"]);
    // A profile file, through a hard link.
    let prof = d.join("profiles");
    copy_dir(&root().join("profiles"), &prof);
    std::fs::hard_link(prof.join("rig.toml"), d.join("rig.png")).unwrap();
    refused(
        d,
        &["render", &tl, "--profiles", &s(&prof), "-o", &s(&d.join("rig.png"))],
        &["is the input"],
    );
    let args = scratch_cmd("still", d, "rig.png", &["--profiles", prof.to_str().unwrap()]);
    refused(d, &args, &["is the input"]);
    // The face and the points, through a symlink and a hard link.
    std::os::unix::fs::symlink(d.join("face.png"), d.join("link.png")).unwrap();
    std::fs::hard_link(d.join("face.json"), d.join("points.png")).unwrap();
    for out in ["link.png", "points.png"] {
        refused(d, &scratch_cmd("still", d, out, &[]), &["is the input"]);
    }
    // A frame of a folder output that is the face.
    let frames = d.join("frames");
    std::fs::create_dir(&frames).unwrap();
    std::fs::copy(d.join("face.png"), frames.join("frame_0001.png")).unwrap();
    std::fs::write(
        d.join("f.toml"),
        "face = \"frames/frame_0001.png\"\nlandmarks = \"face.json\"\nsize = 64\nduration = 0.2\n\
         [[keys]]\nat = 0\nexpression = \"smile\"\n",
    )
    .unwrap();
    refused(
        d,
        &["render", &s(&d.join("f.toml")), "-o", &format!("{}/", s(&frames))],
        &["is the input"],
    );
}

/// A GIF's width, read by the gif crate (image is built without GIF).
fn gif_width(path: &Path) -> u16 {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    assert!(dec.read_next_frame().unwrap().is_some(), "a frame");
    dec.width()
}

// ---------------------------------------------------------------------------
// 3. Temporaries cannot be planted; a symlinked target is replaced.

#[test]
fn symlinks_planted_at_temporary_names_are_never_followed() {
    let dir = scratch();
    let d = dir.path();
    let victim = d.join("victim.txt");
    std::fs::write(&victim, b"do not touch").unwrap();
    // The names the earlier build used (.NAME.PID.tmp) for the next PIDs,
    // and names shaped like today's.
    let pid = std::process::id();
    for p in pid..pid + 3000 {
        std::os::unix::fs::symlink(&victim, d.join(format!(".clip.gif.{p}.tmp"))).unwrap();
    }
    for k in 0..200 {
        std::os::unix::fs::symlink(&victim, d.join(format!(".mien-{k:06}.tmp"))).unwrap();
    }
    let planted = snapshot(d).len();
    ok(&["render", &s(&d.join("t.toml")), "-o", &s(&d.join("clip.gif"))]);
    assert_eq!(std::fs::read(&victim).unwrap(), b"do not touch");
    assert_eq!(gif_width(&d.join("clip.gif")), 64);
    assert_eq!(snapshot(d).len(), planted + 1, "only clip.gif is new");
}

#[test]
fn a_target_that_is_a_symlink_is_replaced_not_written_through() {
    let dir = scratch();
    let d = dir.path();
    std::fs::write(d.join("elsewhere.gif"), b"the link's target").unwrap();
    std::os::unix::fs::symlink(d.join("elsewhere.gif"), d.join("clip.gif")).unwrap();
    ok(&["render", &s(&d.join("t.toml")), "-o", &s(&d.join("clip.gif"))]);
    assert_eq!(std::fs::read(d.join("elsewhere.gif")).unwrap(), b"the link's target");
    let meta = std::fs::symlink_metadata(d.join("clip.gif")).unwrap();
    assert!(meta.is_file(), "the link was replaced by the new file");
}

#[test]
fn a_target_that_is_a_fifo_or_a_device_is_refused_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch();
    let d = dir.path();
    assert!(
        Command::new("mkfifo")
            .arg(d.join("pipe.png"))
            .status()
            .unwrap()
            .success()
    );
    refused(
        d,
        &scratch_cmd("still", d, "pipe.png", &[]),
        &["pipe.png", "named pipe", "not a file"],
    );
    std::fs::create_dir(d.join("frames")).unwrap();
    assert!(
        Command::new("mkfifo")
            .arg(d.join("frames/frame_0002.png"))
            .status()
            .unwrap()
            .success()
    );
    std::fs::create_dir(d.join("frames/frame_0003.png")).unwrap();
    refused(
        d,
        &[
            "render",
            &s(&d.join("t.toml")),
            "-o",
            &format!("{}/", s(&d.join("frames"))),
        ],
        &["frame_0002.png", "named pipe"],
    );
    std::fs::remove_file(d.join("frames/frame_0002.png")).unwrap();
    refused(
        d,
        &[
            "render",
            &s(&d.join("t.toml")),
            "-o",
            &format!("{}/", s(&d.join("frames"))),
        ],
        &["frame_0003.png", "a folder has a frame's name"],
    );
    assert!(
        std::fs::symlink_metadata(d.join("pipe.png"))
            .unwrap()
            .file_type()
            .is_fifo()
    );
}

#[test]
fn a_name_the_file_system_allows_is_not_too_long_for_its_temporary() {
    let dir = scratch();
    let d = dir.path();
    let name = format!("{}.png", "n".repeat(250));
    assert_eq!(name.len(), 254);
    ok(&scratch_cmd("still", d, &name, &[]));
    assert_eq!(image::open(d.join(&name)).unwrap().width(), 512);
}

// ---------------------------------------------------------------------------
// 5. Special files and endless inputs.

/// Runs mien with a deadline: a hang is a failure, not a stuck test.
fn run_with_deadline(args: &[&str], secs: u64) -> std::process::Output {
    let mut child = Command::new(common::bin())
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed().as_secs() >= secs {
            let _ = child.kill();
            panic!("{args:?} hung for {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn fifos_devices_and_folders_are_refused_without_waiting() {
    let dir = scratch();
    let d = dir.path();
    let fifo = d.join("pipe");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let prof = d.join("profiles");
    copy_dir(&root().join("profiles"), &prof);
    let out = d.join("out.png");
    let still = |face: &Path, lm: &Path, extra: &[&str]| face_cmd("still", face, lm, &out, extra);
    for (special, kind) in [(fifo.clone(), "named pipe"), (PathBuf::from("/dev/zero"), "a device")] {
        // Reached by a name with the right extension (a symlink).
        let link = |ext: &str| {
            let p = d.join(format!("special.{ext}"));
            let _ = std::fs::remove_file(&p);
            std::os::unix::fs::symlink(&special, &p).unwrap();
            p
        };
        let cases: Vec<Vec<String>> = vec![
            still(&link("png"), &d.join("face.json"), &[]),
            still(&d.join("face.png"), &link("json"), &[]),
            vec!["render".into(), s(&link("toml"))],
            vec![
                "render".into(),
                s(&d.join("t.toml")),
                "--lipsync".into(),
                s(&link("tsv")),
            ],
            vec!["render".into(), s(&d.join("t.toml")), "--audio".into(), s(&link("wav"))],
        ];
        for args in cases {
            let a = strs(&args);
            let o = run_with_deadline(&a, 20);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{a:?}: {err}");
            assert!(err.contains(kind) && err.contains("not a regular file"), "{a:?}: {err}");
        }
        // A profile file.
        std::fs::remove_file(prof.join("rig.toml")).unwrap();
        std::os::unix::fs::symlink(&special, prof.join("rig.toml")).unwrap();
        let args = still(
            &d.join("face.png"),
            &d.join("face.json"),
            &["--profiles", prof.to_str().unwrap()],
        );
        let o = run_with_deadline(&strs(&args), 20);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("rig.toml") && stderr(&o).contains(kind),
            "{}",
            stderr(&o)
        );
    }
    assert!(!d.join("out.png").exists());
}

#[test]
fn text_inputs_are_read_within_a_bound() {
    let dir = scratch();
    let d = dir.path();
    // A sparse 9 MiB timeline: refused by its size, not read.
    let big = d.join("big.toml");
    std::fs::File::create(&big).unwrap().set_len(9 << 20).unwrap();
    refused(
        d,
        &["render", &s(&big)],
        &["big.toml", "8388608 bytes", "--max-input-bytes"],
    );
    // The flag lowers (and raises) it, for every text input.
    refused(
        d,
        &["render", &s(&d.join("t.toml")), "--max-input-bytes", "50"],
        &["t.toml", "--max-input-bytes"],
    );
    refused(
        d,
        &scratch_cmd("still", d, "o.png", &["--max-input-bytes", "1000"]),
        &["face.json", "--max-input-bytes"],
    );
    refused(
        d,
        &["render", &s(&d.join("t.toml")), "--max-media-bytes", "1000"],
        &["face.png", "--max-media-bytes"],
    );
}

// ---------------------------------------------------------------------------
// 6. Limits before work.

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 };
        }
    }
    !c
}

/// A PNG whose header declares `w` × `h` grey pixels, followed by a few
/// bytes of data: small on disk, enormous decoded.
fn png_header_only(path: &Path, w: u32, h: u32) {
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        c.extend_from_slice(&body);
        c.extend_from_slice(&crc32(&body).to_be_bytes());
        c
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(b"IDAT", &[0x78, 0x9c, 0x63, 0, 0, 0, 1, 0, 1]));
    png.extend(chunk(b"IEND", &[]));
    std::fs::write(path, png).unwrap();
}

#[test]
fn picture_limits_are_checked_from_the_header_before_decoding() {
    let dir = scratch();
    let d = dir.path();
    let still =
        |face: &str, extra: &[&str]| face_cmd("still", &d.join(face), &d.join("face.json"), &d.join("o.png"), extra);
    // 256 megapixels of grey: small enough for the decoder's own cap, so
    // only a check of the header refuses it before it is decoded.
    png_header_only(&d.join("huge.png"), 16_000, 16_000);
    // The header's size is named: nothing was decoded to learn it.
    refused(d, &still("huge.png", &[]), &["16000×16000", "--max-image-pixels"]);
    png_header_only(&d.join("huger.png"), 22_000, 22_000);
    refused(d, &still("huger.png", &[]), &["22000×22000", "--max-image-side"]);
    png_header_only(&d.join("wide.png"), 20_000, 10);
    refused(
        d,
        &still("wide.png", &[]),
        &["20000×10", "16384 pixels a side", "--max-image-side"],
    );
    // The warp's own bound cannot be raised past.
    png_header_only(&d.join("wider.png"), 40_000, 10);
    refused(
        d,
        &still("wider.png", &["--max-image-side", "50000"]),
        &["32767 pixels a side"],
    );
}

#[test]
fn sizes_tiles_and_event_counts_have_limits() {
    let dir = scratch();
    let d = dir.path();
    refused(
        d,
        &scratch_cmd("sheet", d, "sheet.png", &["--tile", "100000"]),
        &["--tile 100000", "1024"],
    );
    refused(
        d,
        &["render", &s(&d.join("t.toml")), "--size", "4096"],
        &["--size", "2048", "--max-size"],
    );
    let mut text = String::from("face = \"face.png\"\nlandmarks = \"face.json\"\n");
    for k in 0..100_001 {
        text += &format!("[[keys]]\nat = {}\nexpression = \"smile\"\n", k as f64 * 0.01);
    }
    std::fs::write(d.join("many.toml"), text).unwrap();
    refused(
        d,
        &["render", &s(&d.join("many.toml"))],
        &["100001 keys", "--max-events"],
    );
}

// ---------------------------------------------------------------------------
// 7. Sizes at the edges of the fixed-point and GIF ranges.

/// The sample face shrunk to 64 × 64 at the right end of a `w` × 64 picture.
fn wide_subject(w: u32) -> mien::Result<mien::Subject> {
    let small = image::imageops::resize(&mien::sample::draw(), 64, 64, image::imageops::FilterType::Triangle);
    let mut img = image::RgbaImage::from_pixel(w, 64, image::Rgba([200, 180, 160, 255]));
    let x0 = w - 64;
    image::imageops::overlay(&mut img, &small, x0 as i64, 0);
    let k = 64.0 / 512.0;
    let l = mien::sample::landmarks().map(|p| p * k + glam::Vec2::new(x0 as f32, 0.0));
    mien::Subject::new(img, l, Path::new("wide.png"), Path::new("wide.json"))
}

#[test]
fn the_widest_picture_the_warp_addresses_renders_and_one_more_is_a_limit_error() {
    let profiles = common::profiles();
    let subject = wide_subject(32_767).unwrap();
    let smile = profiles.expression("smile", mien::error::Place::new("t", "")).unwrap();
    let (frame, _) = subject.render(&profiles.rig, &smile.faps);
    // The face (at the far right) moved; the rest is the input.
    let (w, h) = frame.dimensions();
    assert_eq!((w, h), (32_767, 64));
    let region = |img: &image::RgbaImage| -> Vec<u8> {
        (0..64)
            .flat_map(|y| (w - 64..w).flat_map(move |x| img.get_pixel(x, y).0))
            .collect()
    };
    assert_ne!(region(&frame), region(subject.image()), "the smile moved the face");
    assert_eq!(frame.get_pixel(10, 10), subject.image().get_pixel(10, 10));
    let err = match wide_subject(32_768) {
        Ok(_) => panic!("a 32768-wide picture was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("32768×64") && err.contains("32767"), "{err}");
}

#[test]
fn the_widest_gif_is_written_and_one_more_is_a_limit_error() {
    use mien::encode::{ClipInfo, FrameSink, gif::GifSink};
    let dir = tempfile::tempdir().unwrap();
    let clip = |width| ClipInfo {
        width,
        height: 1,
        frames: 1,
        fps: mien::clip::Fps::new(25.0).unwrap(),
        repeat: mien::motion::timeline::Repeat::Forever,
        quality: None,
    };
    let out = dir.path().join("wide.gif");
    let mut sink = Box::new(GifSink::create(&out, &clip(65_535), vec![[0, 0, 0], [255, 255, 255]], false).unwrap());
    sink.push(vec![image::RgbaImage::from_fn(65_535, 1, |x, _| {
        image::Rgba(if x % 2 == 0 {
            [0, 0, 0, 255]
        } else {
            [255, 255, 255, 255]
        })
    })])
    .unwrap();
    sink.finish().unwrap();
    assert_eq!(gif_width(&out), 65_535);
    let err = GifSink::create(&dir.path().join("w.gif"), &clip(65_536), vec![[0, 0, 0]], false)
        .err()
        .expect("65536 is too wide")
        .to_string();
    assert!(err.contains("65536×1") && err.contains("65535"), "{err}");
    assert!(!dir.path().join("w.gif").exists());
}

// ---------------------------------------------------------------------------
// 8. EXIF orientation.

/// A little-endian TIFF block holding one Orientation tag.
fn exif_orientation(o: u16) -> Vec<u8> {
    let mut v = b"II*\0".to_vec();
    v.extend_from_slice(&8u32.to_le_bytes());
    v.extend_from_slice(&1u16.to_le_bytes());
    v.extend_from_slice(&0x0112u16.to_le_bytes());
    v.extend_from_slice(&3u16.to_le_bytes());
    v.extend_from_slice(&1u32.to_le_bytes());
    v.extend_from_slice(&o.to_le_bytes());
    v.extend_from_slice(&[0, 0]);
    v.extend_from_slice(&0u32.to_le_bytes());
    v
}

#[test]
fn exif_orientation_turns_every_phone_picture_upright() {
    use image::ImageEncoder;
    use image::metadata::Orientation;
    let dir = tempfile::tempdir().unwrap();
    // Not square, so a turn changes the size too.
    let mut upright = image::RgbImage::from_pixel(512, 640, image::Rgb([90, 120, 150]));
    let face = image::DynamicImage::ImageRgba8(mien::sample::draw()).to_rgb8();
    image::imageops::overlay(&mut upright, &face, 0, 64);
    // Stored = upright turned by the inverse of what the tag says to do.
    let inverse = |o: u16| match o {
        6 => 8,
        8 => 6,
        o => o,
    };
    for o in 1..=8u16 {
        let mut stored = image::DynamicImage::ImageRgb8(upright.clone());
        stored.apply_orientation(Orientation::from_exif(inverse(o) as u8).unwrap());
        let path = dir.path().join(format!("o{o}.jpg"));
        let mut bytes = Vec::new();
        let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 95);
        enc.set_exif_metadata(exif_orientation(o)).unwrap();
        enc.write_image(
            stored.as_bytes(),
            stored.width(),
            stored.height(),
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
        std::fs::write(&path, bytes).unwrap();
        let loaded = mien::load_image(&path).unwrap();
        assert_eq!(loaded.dimensions(), (512, 640), "orientation {o}");
        let diff: f64 = loaded
            .pixels()
            .zip(upright.pixels())
            .map(|(a, b)| (0..3).map(|k| (a.0[k] as f64 - b.0[k] as f64).abs()).sum::<f64>())
            .sum::<f64>()
            / (512.0 * 640.0 * 3.0);
        assert!(diff < 3.0, "orientation {o}: mean difference {diff:.2}");
    }
}

// ---------------------------------------------------------------------------
// 9. Mirrored points.

#[test]
fn mirrored_points_are_refused_unless_the_picture_is_declared_mirrored() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let img = mien::sample::draw();
    let flipped = image::imageops::flip_horizontal(&img);
    flipped.save(d.join("flip.png")).unwrap();
    let l = mien::sample::landmarks().map(|p| glam::Vec2::new(512.0 - p.x, p.y));
    let json = serde_json::to_string(&mien::face::FdpFile::from_landmarks(&l, 512, 512)).unwrap();
    std::fs::write(d.join("flip.json"), &json).unwrap();
    let base = |out: &str, extra: &[&str]| {
        let mut extra = extra.to_vec();
        extra.extend(["--profile", "blink"]);
        face_cmd("still", &d.join("flip.png"), &d.join("flip.json"), &d.join(out), &extra)
    };
    refused(d, &base("x.png", &[]), &["flip.json", "mirrored", "--mirrored"]);
    // Declared, the wink shuts the subject's right eye — now on the
    // image's right: the render is the mirror image of the unmirrored one.
    ok(&base("m.png", &["--mirrored"]));
    let (face, lm) = (
        PathBuf::from(sample("sample.png")),
        PathBuf::from(sample("sample.json")),
    );
    ok(&face_cmd(
        "still",
        &face,
        &lm,
        &d.join("plain.png"),
        &["--profile", "blink"],
    ));
    let m = image::open(d.join("m.png")).unwrap().to_rgba8();
    let plain = image::imageops::flip_horizontal(&image::open(d.join("plain.png")).unwrap().to_rgba8());
    let differ = m
        .pixels()
        .zip(plain.pixels())
        .filter(|(a, b)| (0..3).any(|k| (a.0[k] as i32 - b.0[k] as i32).abs() > 24));
    let n = differ.count();
    assert!(n < 512 * 512 / 200, "{n} pixels differ from the mirrored wink");
    // The same declared in the FDP file.
    let mut raw: serde_json::Value = serde_json::from_str(&json).unwrap();
    raw["mirrored"] = serde_json::Value::Bool(true);
    std::fs::write(d.join("flip.json"), raw.to_string()).unwrap();
    ok(&base("f.png", &[]));
    assert_eq!(
        std::fs::read(d.join("f.png")).unwrap(),
        std::fs::read(d.join("m.png")).unwrap()
    );
    // Declared on an unmirrored face: a contradiction, refused.
    let o = mien(&strs(&face_cmd(
        "still",
        &face,
        &lm,
        Path::new("/nonexistent/x.png"),
        &["--mirrored"],
    )));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("declared mirrored"), "{}", stderr(&o));
}

// ---------------------------------------------------------------------------
// 11. The format the extension names, or a refusal.

#[test]
fn a_still_is_written_in_the_format_its_name_says_or_refused() {
    let dir = scratch();
    let d = dir.path();
    for name in ["x.jpg", "x.JPEG", "x.png"] {
        ok(&scratch_cmd("still", d, name, &[]));
        let bytes = std::fs::read(d.join(name)).unwrap();
        let want = if name.ends_with("png") {
            image::ImageFormat::Png
        } else {
            image::ImageFormat::Jpeg
        };
        assert_eq!(image::guess_format(&bytes).unwrap(), want, "{name}");
    }
    // The JPEG is the PNG's picture, flattened on white.
    let mut png = image::RgbaImage::from_pixel(512, 512, image::Rgba([255, 255, 255, 255]));
    image::imageops::overlay(&mut png, &image::open(d.join("x.png")).unwrap().to_rgba8(), 0, 0);
    let jpg = image::open(d.join("x.jpg")).unwrap().to_rgb8();
    let diff: f64 = png
        .pixels()
        .zip(jpg.pixels())
        .map(|(a, b)| (0..3).map(|k| (a.0[k] as f64 - b.0[k] as f64).abs()).sum::<f64>())
        .sum::<f64>()
        / (512.0 * 512.0 * 3.0);
    assert!(diff < 3.0, "{diff}");
    for name in ["x.webp", "x.gif", "x"] {
        refused(d, &scratch_cmd("still", d, name, &[]), &[".png", ".jpg"]);
    }
    for cmd in ["sheet", "inspect"] {
        refused(d, &scratch_cmd(cmd, d, "y.webp", &[]), &["y.webp", ".png"]);
    }
}

// ---------------------------------------------------------------------------
// 12, 13, 15, 16. Byte-order marks, long names, negative values, numbers
// beyond f32.

#[test]
fn a_byte_order_mark_is_accepted_in_every_text_input() {
    let dir = scratch();
    let d = dir.path();
    let bom = |path: &Path| {
        let text = std::fs::read(path).unwrap();
        let mut b = "\u{feff}".as_bytes().to_vec();
        b.extend(text);
        std::fs::write(path, b).unwrap();
    };
    bom(&d.join("face.json"));
    bom(&d.join("cues.txt"));
    std::fs::write(
        d.join("j.json"),
        "\u{feff}{\"face\": \"face.png\", \"landmarks\": \"face.json\", \"size\": 64, \
         \"keys\": [{\"at\": 0, \"expression\": \"smile\"}]}",
    )
    .unwrap();
    let pts = d.join("face.pts");
    std::fs::write(&pts, format!("\u{feff}{}", common::pts_text(&common::sample_ibug()))).unwrap();
    let prof = d.join("profiles");
    copy_dir(&root().join("profiles"), &prof);
    bom(&prof.join("rig.toml"));
    bom(&prof.join("expressions/smile.toml"));
    ok(&[
        "render",
        &s(&d.join("j.json")),
        "-o",
        &s(&d.join("j.gif")),
        "--lipsync",
        &s(&d.join("cues.txt")),
    ]);
    ok(&face_cmd(
        "still",
        &d.join("face.png"),
        &pts,
        &d.join("p.png"),
        &["--profiles", &s(&prof)],
    ));
}

#[test]
fn huge_names_are_quoted_short() {
    let dir = scratch();
    let d = dir.path();
    let long = "x".repeat(1_000_000);
    let key = |field: &str| format!("face = \"face.png\"\nlandmarks = \"face.json\"\n[[keys]]\nat = 0\n{field}\n");
    for (name, text) in [
        ("expr.toml", key(&format!("expression = \"{long}\""))),
        ("ease.toml", key(&format!("expression = \"smile\"\nease = \"{long}\""))),
        ("set.toml", key(&format!("expression = \"smile\"\nset.{long} = 1.0"))),
    ] {
        std::fs::write(d.join(name), text).unwrap();
        let err = refused(d, &["render", &s(&d.join(name))], &[name, "(1000000 characters)"]);
        assert!(err.len() < 4000, "{name}: {} bytes of message", err.len());
    }
    std::fs::write(d.join("shape.txt"), format!("0.0 {long}\n")).unwrap();
    let err = refused(
        d,
        &["render", &s(&d.join("t.toml")), "--lipsync", &s(&d.join("shape.txt"))],
        &["shape.txt"],
    );
    assert!(err.len() < 4000, "{} bytes of message", err.len());
}

#[test]
fn negative_values_after_value_flags_are_values() {
    let dir = scratch();
    let d = dir.path();
    ok(&scratch_cmd(
        "still",
        d,
        "neg.png",
        &["--profile", "smile", "--amount", "-1"],
    ));
    assert!(d.join("neg.png").exists());
    // A real usage error exits 2, as --help says.
    let o = mien(&["still", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2));
    let help = String::from_utf8_lossy(&mien(&["--help"]).stdout).into_owned();
    assert!(help.contains("2 a command-line usage error"), "{help}");
}

#[test]
fn numbers_beyond_f32_are_refused_with_their_place() {
    let dir = scratch();
    let d = dir.path();
    let head = "face = \"face.png\"\nlandmarks = \"face.json\"\n[[keys]]\nat = 0\nexpression = \"smile\"\n";
    for (value, field, place) in [
        ("1e39", "amount", "keys[0] (at 0 s).amount"),
        ("1e308", "amount", "keys[0] (at 0 s).amount"),
        ("1e39", "set.open_jaw", "set.open_jaw"),
        ("-1e308", "set.open_jaw", "set.open_jaw"),
    ] {
        std::fs::write(d.join("n.toml"), format!("{head}{field} = {value}\n")).unwrap();
        refused(d, &["render", &s(&d.join("n.toml"))], &["n.toml", place, "finite"]);
    }
    // In a profile folder: the rig's constants and an expression's values.
    for (file, line) in [
        ("rig.toml", "k_brow = 1e39\n"),
        ("expressions/smile.toml", "jaw = 1e308\n"),
    ] {
        let prof = d.join(format!("p-{}", file.replace('/', "-")));
        copy_dir(&root().join("profiles"), &prof);
        let text = std::fs::read_to_string(prof.join(file)).unwrap();
        // Replace the key if the file has it, else add it at the top.
        let key = line.split(" =").next().unwrap();
        let mut lines: Vec<String> = text
            .lines()
            .filter(|l| !l.starts_with(&format!("{key} =")))
            .map(String::from)
            .collect();
        lines.insert(0, line.trim_end().to_string());
        std::fs::write(prof.join(file), lines.join("\n") + "\n").unwrap();
        refused(
            d,
            &["render", &s(&d.join("t.toml")), "--profiles", &s(&prof)],
            &[file.rsplit('/').next().unwrap(), key, "finite"],
        );
    }
    // Landmark coordinates.
    let mut raw: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("face.json")).unwrap()).unwrap();
    raw["points"][5]["x"] = serde_json::json!(1e39);
    std::fs::write(d.join("bad.json"), raw.to_string()).unwrap();
    let o = mien(&strs(&face_cmd(
        "still",
        &d.join("face.png"),
        &d.join("bad.json"),
        &d.join("b.png"),
        &[],
    )));
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("bad.json: point 6") && stderr(&o).contains("finite"),
        "{}",
        stderr(&o)
    );
}
