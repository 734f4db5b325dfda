//! Signals and full disks: SIGINT, SIGTERM and SIGHUP stop `render`, `still`,
//! `sheet` and `inspect` at the next frame or tile, exit 128 + the signal,
//! keep the old output byte for byte and leave no temporary; a write past
//! `ulimit -f` (SIGXFSZ) is an error naming the file, with the same
//! guarantees.
//!
//! The signal is sent once mien is demonstrably writing: a descriptor of
//! its (unnamed or hidden) temporary in the output folder is open, seen in
//! `/proc/PID/fd`; for a folder output, its staging folder exists.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{sample, snapshot};

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// Whether `pid` holds a file under `dir` open, or `dir` holds mien's
/// staging folder.
fn writing_into(pid: u32, dir: &Path) -> bool {
    let staging = std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(".mien-") && e.path().is_dir())
        })
        .unwrap_or(false);
    staging
        || std::fs::read_dir(format!("/proc/{pid}/fd"))
            .map(|fds| {
                fds.flatten()
                    .filter_map(|fd| std::fs::read_link(fd.path()).ok())
                    .any(|t| t.starts_with(dir))
            })
            .unwrap_or(false)
}

/// Starts mien, waits until it writes into `dir`, sends `signal`.
fn signal_while_writing(args: &[String], dir: &Path, signal: &str) -> std::process::Output {
    let child: Child = Command::new(common::bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !writing_into(child.id(), dir) {
        assert!(t.elapsed() < Duration::from_secs(60), "{args:?} never started writing");
        std::thread::sleep(Duration::from_millis(2));
    }
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap()
}

/// A face big enough that posing, encoding and tiling take a while: the
/// sample scaled ×5 (2560²), with grain so its PNG encodes slowly.
fn big_face(dir: &Path) -> (PathBuf, PathBuf) {
    let k = 5u32;
    let small = mien::sample::draw();
    let mut img = image::imageops::resize(&small, 512 * k, 512 * k, image::imageops::FilterType::Nearest);
    for (i, p) in img.pixels_mut().enumerate() {
        let n = ((i as u32).wrapping_mul(2_654_435_761) >> 29) as u8;
        p.0[0] = p.0[0].saturating_add(n);
        p.0[3] = 255;
    }
    let face = dir.join("big.png");
    let file = std::fs::File::create(&face).unwrap();
    let enc = image::codecs::png::PngEncoder::new_with_quality(
        file,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::NoFilter,
    );
    img.write_with_encoder(enc).unwrap();
    let l = mien::sample::landmarks().map(|p| p * k as f32);
    let json = serde_json::to_string(&mien::face::FdpFile::from_landmarks(&l, 512 * k, 512 * k)).unwrap();
    let lm = dir.join("big.json");
    std::fs::write(&lm, json).unwrap();
    (face, lm)
}

fn long_timeline(dir: &Path) -> PathBuf {
    let mut text = format!(
        "face = {:?}\nlandmarks = {:?}\nfps = 25\nduration = 120\n",
        sample("sample.png"),
        sample("sample.json")
    );
    for k in 0..60 {
        let name = ["laugh", "surprise", "smile", "angry"][k % 4];
        text += &format!("[[keys]]\nat = {}\nexpression = \"{name}\"\n", k * 2);
    }
    let tl = dir.join("long.toml");
    std::fs::write(&tl, text).unwrap();
    tl
}

#[test]
fn every_command_stops_cleanly_on_each_signal() {
    let inputs = tempfile::tempdir().unwrap();
    let (face, lm) = big_face(inputs.path());
    let tl = long_timeline(inputs.path());
    let out = tempfile::tempdir().unwrap();
    let o = out.path();
    std::fs::write(o.join("old.png"), b"the previous output").unwrap();
    std::fs::write(o.join("old.gif"), b"the previous clip").unwrap();
    std::fs::create_dir(o.join("frames")).unwrap();
    std::fs::write(o.join("frames/frame_0001.png"), b"an old frame").unwrap();
    std::fs::write(o.join("frames/notes.txt"), b"mine").unwrap();
    let face_args = |cmd: &str| -> Vec<String> {
        let mut v = vec![cmd.to_string(), "--face".into(), s(&face), "--landmarks".into(), s(&lm)];
        if cmd == "still" {
            v.extend(["--profile".into(), "laugh".into()]);
        }
        v.extend(["-o".into(), s(&o.join("old.png"))]);
        v
    };
    let before = snapshot(o);
    for (signal, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let mut cases = vec![
            (
                vec!["render".into(), s(&tl), "-o".into(), s(&o.join("old.gif"))],
                o.to_path_buf(),
            ),
            (
                vec![
                    "render".into(),
                    s(&tl),
                    "-o".into(),
                    format!("{}/", s(&o.join("frames"))),
                ],
                o.join("frames"),
            ),
        ];
        for cmd in ["still", "sheet", "inspect"] {
            cases.push((face_args(cmd), o.to_path_buf()));
        }
        for (args, watch) in cases {
            let r = signal_while_writing(&args, &watch, signal);
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(code), "{signal} {args:?}: {err}");
            assert!(
                err.contains("stopped by") && err.contains("nothing was written"),
                "{err}"
            );
            assert_eq!(snapshot(o), before, "SIG{signal} {args:?} changed the output folder");
        }
    }
}

#[test]
fn a_file_size_limit_is_a_clear_error_and_loses_nothing() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path();
    std::fs::write(o.join("still.png"), b"old").unwrap();
    std::fs::write(o.join("clip.gif"), b"old").unwrap();
    let mien = common::bin();
    let mien = mien.display();
    let (face, lm) = (sample("sample.png"), sample("sample.json"));
    let hello = common::root().join("timelines/hello.toml");
    let before = snapshot(o);
    for args in [
        format!(
            "still --face {face} --landmarks {lm} --profile smile -o {}",
            s(&o.join("still.png"))
        ),
        format!("render {} -o {}", s(&hello), s(&o.join("clip.gif"))),
    ] {
        // 16 blocks: a few KiB, less than either output.
        let r = Command::new("sh")
            .args(["-c", &format!("ulimit -f 16; exec {mien} {args}")])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args}: {err}");
        assert!(err.contains("too large") && err.contains(o.to_str().unwrap()), "{err}");
        assert_eq!(snapshot(o), before, "{args}");
    }
}

#[test]
fn bench_stops_at_once_on_ctrl_c() {
    use std::io::BufRead;
    let mut child = Command::new(common::bin())
        .args(["bench", "--frames", "1000000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Its first line is printed just before the timed runs start.
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(line.contains("frames per figure"), "{line}");
    std::thread::sleep(Duration::from_millis(200));
    let sent = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    // A million frames take minutes; stopping takes one frame.
    while child.try_wait().unwrap().is_none() {
        if sent.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            panic!("bench ran on for 5 s after Ctrl-C");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let r = child.wait_with_output().unwrap();
    assert_eq!(r.status.code(), Some(130), "{}", String::from_utf8_lossy(&r.stderr));
}
