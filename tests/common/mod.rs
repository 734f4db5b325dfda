//! Shared test helpers: the synthetic faces the tests pose.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
pub use std::process::{Command, Output};

use glam::Vec2;
use mien::Subject;
use mien::face::{Face, Landmarks};
use mien::motion::profile::Profiles;

pub fn profiles() -> Profiles {
    Profiles::builtin().expect("built-in profiles load")
}

/// The sample face's points, validated on its 512×512 canvas.
pub fn sample_face() -> Face {
    Face::new(mien::sample::landmarks(), 512, 512, Path::new("sample")).unwrap()
}

/// Rotation by `deg` degrees about `c` (counter-clockwise on screen).
pub fn rotate(deg: f32, c: Vec2) -> impl Fn(Vec2) -> Vec2 {
    let (s, co) = deg.to_radians().sin_cos();
    move |p: Vec2| {
        let d = p - c;
        c + Vec2::new(co * d.x + s * d.y, -s * d.x + co * d.y)
    }
}

/// The sample face tilted by `deg` degrees on an 800×800 canvas, with the
/// face's own up and horizontal axes as the test expects them.
pub fn tilted_face(deg: f32) -> (Face, Vec2, Vec2) {
    let r = rotate(deg, Vec2::new(256.0, 256.0));
    let shift = Vec2::splat(144.0);
    let l: Landmarks = mien::sample::landmarks().map(|p| r(p) + shift);
    let face = Face::new(l, 800, 800, Path::new("tilted")).unwrap();
    let up = r(Vec2::new(256.0, 255.0)) - r(Vec2::new(256.0, 256.0));
    let horizontal = r(Vec2::new(257.0, 256.0)) - r(Vec2::new(256.0, 256.0));
    (face, up.normalize(), horizontal.normalize())
}

pub fn sample_subject() -> Subject {
    Subject::new(
        mien::sample::draw(),
        mien::sample::landmarks(),
        Path::new("sample.png"),
        Path::new("sample.json"),
    )
    .unwrap()
}

/// A cartoon in another style (mien::cartoons), with its exact points.
pub fn cartoon_subject(style: mien::cartoons::Style) -> Subject {
    Subject::new(
        mien::cartoons::draw(style),
        mien::cartoons::landmarks(style),
        Path::new("cartoon.png"),
        Path::new("cartoon.json"),
    )
    .unwrap()
}

/// 68 iBUG points laid out from the sample face (0-based iBUG order), for
/// import tests: every point the SPEC maps directly is an FDP point of the
/// sample face, the rest are in-between positions.
pub fn sample_ibug() -> Vec<Vec2> {
    ibug_from(&mien::sample::landmarks(), 3.0)
}

/// 68 iBUG points laid out from a face's exact 66 (as [`sample_ibug`]), the
/// inner lip corners moved `inner_shift` pixels into the mouth.
pub fn ibug_from(l: &Landmarks, inner_shift: f32) -> Vec<Vec2> {
    let p = |id: u8| l.get(id);
    let mid = |a: u8, b: u8| (p(a) + p(b)) * 0.5;
    let mut v = Vec::with_capacity(68);
    // Contour: 17 points along 2..16 (index 8 = chin 9).
    for k in 0..17 {
        let t = k as f32 / 16.0 * 14.0;
        let (i, f) = (t.floor() as u8, t.fract());
        let a = p(2 + i);
        let b = p((3 + i).min(16));
        v.push(a.lerp(b, f));
    }
    // Brows: right outer→inner, left inner→outer (upper edges).
    v.extend([p(17), mid(17, 18), p(18), mid(18, 19), p(19)]);
    v.extend([p(24), mid(24, 23), p(23), mid(23, 22), p(22)]);
    // Nose 27..35.
    v.extend([p(39), mid(39, 40), p(40), p(41), p(42), p(43), p(44), p(45), p(46)]);
    // Eyes 36..47.
    v.extend((27..=32).map(p));
    v.extend((33..=38).map(p));
    // Outer lip 48..59.
    v.extend([
        p(51),
        mid(51, 52),
        p(52),
        p(53),
        p(54),
        mid(54, 55),
        p(55),
        mid(55, 62),
        p(62),
        p(61),
        p(60),
        mid(60, 51),
    ]);
    // Inner lip 60..67.
    v.extend([
        p(51) + Vec2::new(inner_shift, 0.0),
        p(58),
        p(57),
        p(56),
        p(55) - Vec2::new(inner_shift, 0.0),
        p(64),
        p(65),
        p(66),
    ]);
    assert_eq!(v.len(), 68);
    v
}

/// The `.pts` text of `points`.
pub fn pts_text(points: &[Vec2]) -> String {
    let mut s = format!("version: 1\nn_points: {}\n{{\n", points.len());
    for q in points {
        s += &format!("{} {}\n", q.x, q.y);
    }
    s + "}\n"
}

/// The `mien` binary under test: this build's, or the one `MIEN_BIN` names
/// (to run the command-line tests against another build, e.g. an older one).
pub fn bin() -> PathBuf {
    std::env::var_os("MIEN_BIN").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_mien")), PathBuf::from)
}

/// Runs the `mien` binary.
pub fn mien(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().expect("run mien")
}

/// A photo of tests/photos (`name`.jpg with its dlib points).
pub fn photo(name: &str) -> Subject {
    let root = root();
    Subject::load(
        &root.join(format!("tests/photos/{name}.jpg")),
        &root.join(format!("tests/photos/{name}.pts")),
    )
    .unwrap()
}

/// A built-in viseme's FAPs.
pub fn viseme(name: &str) -> mien::motion::fap::FapVector {
    profiles().viseme(name, mien::error::Place::new("t", "")).unwrap().faps
}

/// The built-in expression profile `name`'s FAP vector.
pub fn expression(name: &str) -> mien::motion::fap::FapVector {
    profiles()
        .expression(name, mien::error::Place::new("t", ""))
        .unwrap()
        .faps
}

/// The repository.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A file of the shipped sample face.
pub fn sample(name: &str) -> String {
    root().join("faces").join(name).to_string_lossy().into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A message for people: no Rust type names (`expected u32`, `struct
/// RawBlink`, `untagged enum`) and no number written out past 12 digits.
pub fn assert_plain(err: &str) {
    // Paths are the user's (a catalogue file may be called `…-f32.toml`).
    let text: Vec<&str> = err.split_whitespace().filter(|w| !w.contains('/')).collect();
    let err = &text.join(" ");
    let words: Vec<&str> = err
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .collect();
    for rust in [
        "u8", "u16", "u32", "u64", "usize", "i32", "i64", "f32", "f64", "struct", "enum", "variant",
    ] {
        assert!(!words.contains(&rust), "the message names a Rust type ({rust}): {err}");
    }
    let longest = err
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest <= 12, "the message writes a {longest}-digit number: {err}");
}

/// Runs a failing command and checks the rules every error must follow.
pub fn fails(args: &[&str], out: &Path, must_mention: &[&str]) {
    let before = std::fs::read(out).ok();
    let o = mien(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?} should exit 1; stderr: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(err.starts_with("mien: error: "), "{err}");
    for m in must_mention {
        assert!(err.contains(m), "{args:?}: message should mention {m:?}: {err}");
    }
    assert_plain(&err);
    assert_eq!(std::fs::read(out).ok(), before, "{args:?} touched the output");
    let parent = out.parent().unwrap();
    if parent.exists() {
        let stray: Vec<_> = std::fs::read_dir(parent)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(stray.is_empty(), "temporary files left behind");
    }
}

/// Every entry under `dir` (recursively): file bytes, or a symlink's target.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.file_type().is_symlink() {
                let t = std::fs::read_link(&p).unwrap();
                out.insert(p, format!("-> {}", t.display()).into_bytes());
            } else if meta.is_dir() {
                out.insert(p.clone(), b"<dir>".to_vec());
                stack.push(p);
            } else if meta.is_file() {
                out.insert(p.clone(), std::fs::read(&p).unwrap());
            } else {
                out.insert(p, b"<special>".to_vec());
            }
        }
    }
    out
}

/// Writes `seconds` of mono 16-bit audio at `rate`, sample values `f(t)`.
pub fn write_wav(path: &Path, rate: u32, seconds: f64, f: impl Fn(f64) -> f64) {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).unwrap();
    for i in 0..(seconds * rate as f64) as u64 {
        let x = f(i as f64 / rate as f64).clamp(-1.0, 1.0);
        w.write_sample((x * 32000.0) as i16).unwrap();
    }
    w.finalize().unwrap();
}

/// Distance from `p` to the segment a–b (the tests' own geometry, not the
/// renderer's).
pub fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let len2 = a.distance_squared(b);
    if len2 == 0.0 {
        return p.distance(a);
    }
    let t = ((p - a).dot(b - a) / len2).clamp(0.0, 1.0);
    p.distance(a.lerp(b, t))
}

/// Whether `p` is inside the closed polygon `poly` (winding number).
pub fn inside(p: Vec2, poly: &[Vec2]) -> bool {
    let mut winding = 0i32;
    for (k, &a) in poly.iter().enumerate() {
        let b = poly[(k + 1) % poly.len()];
        let side = (b - a).perp_dot(p - a);
        if a.y <= p.y && b.y > p.y && side > 0.0 {
            winding += 1;
        } else if a.y > p.y && b.y <= p.y && side < 0.0 {
            winding -= 1;
        }
    }
    winding != 0
}

/// The chunks of a RIFF WebP file: (fourcc, payload).
pub fn riff_chunks(bytes: &[u8]) -> Vec<([u8; 4], &[u8])> {
    assert_eq!(&bytes[0..4], b"RIFF");
    assert_eq!(&bytes[8..12], b"WEBP");
    assert_eq!(
        u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize,
        bytes.len() - 8
    );
    let (mut at, mut out) = (12, Vec::new());
    while at + 8 <= bytes.len() {
        let id: [u8; 4] = bytes[at..at + 4].try_into().unwrap();
        let len = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().unwrap()) as usize;
        out.push((id, &bytes[at + 8..at + 8 + len]));
        at += 8 + len + len % 2;
    }
    assert_eq!(at, bytes.len(), "chunks fill the file");
    out
}

/// Decodes an animated WebP: each stored frame (as shown, composited) with
/// its start and end in ms, and the loop count from the ANIM chunk.
/// A decoded WebP frame: start and end in ms, and the picture shown.
pub type Shown = (i64, i64, image::RgbaImage);

pub fn decode_webp(path: &Path) -> (Vec<Shown>, u16, (u32, u32)) {
    let bytes = std::fs::read(path).unwrap();
    let chunks = riff_chunks(&bytes);
    let anim = chunks.iter().find(|c| &c.0 == b"ANIM").expect("an ANIM chunk").1;
    let loops = u16::from_le_bytes(anim[4..6].try_into().unwrap());
    let durations: Vec<i64> = chunks
        .iter()
        .filter(|c| &c.0 == b"ANMF")
        .map(|c| i64::from(c.1[12]) | i64::from(c.1[13]) << 8 | i64::from(c.1[14]) << 16)
        .collect();
    let dec = webp_animation::Decoder::new(&bytes).unwrap();
    let size = dec.dimensions();
    let mut frames = Vec::new();
    let mut start = 0i64;
    for f in dec.into_iter() {
        let end = f.timestamp() as i64;
        let img = image::RgbaImage::from_raw(size.0, size.1, f.data().to_vec()).unwrap();
        frames.push((start, end, img));
        start = end;
    }
    assert_eq!(frames.len(), durations.len(), "one ANMF chunk a frame");
    for ((s, e, _), d) in frames.iter().zip(&durations) {
        assert_eq!(e - s, *d, "the ANMF duration is the frame's display time");
    }
    (frames, loops, size)
}

/// A running `mien studio`, stopped (SIGTERM, then kill) when dropped.
pub struct StudioProcess {
    pub child: std::process::Child,
    pub url: String,
    pub port: u16,
    pub token: String,
}

impl StudioProcess {
    /// Starts `mien studio ARGS` and reads the address it prints first.
    pub fn start(args: &[&str]) -> StudioProcess {
        use std::io::BufRead;
        let mut child = Command::new(bin())
            .arg("studio")
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("start mien studio");
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let url = line
            .trim()
            .strip_prefix("studio: ")
            .unwrap_or_else(|| panic!("first line should be the address: {line:?}"))
            .to_string();
        let rest = url.strip_prefix("http://127.0.0.1:").expect("listens on 127.0.0.1");
        let (port, token) = rest.split_once("/?token=").expect("the address carries a token");
        StudioProcess {
            port: port.parse().unwrap(),
            token: token.to_string(),
            url,
            child,
        }
    }

    /// Sends `request` (its text as written, `{token}` and `{port}`
    /// replaced) and returns the status and the body.
    pub fn raw(&self, request: &str, body: &[u8]) -> (u16, Vec<u8>, String) {
        use std::io::{Read, Write};
        let text = request
            .replace("{token}", &self.token)
            .replace("{port}", &self.port.to_string());
        let mut s = std::net::TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.set_read_timeout(Some(std::time::Duration::from_secs(60))).unwrap();
        s.write_all(text.as_bytes()).unwrap();
        s.write_all(body).unwrap();
        let mut all = Vec::new();
        let _ = s.read_to_end(&mut all);
        let split = all
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .map_or(all.len(), |i| i + 4);
        let head = String::from_utf8_lossy(&all[..split]).into_owned();
        let status = head.split_whitespace().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
        let mut body = all[split..].to_vec();
        if head.to_ascii_lowercase().contains("transfer-encoding: chunked") {
            body = unchunk(&body);
        }
        (status, body, head)
    }

    /// GET `path` (with the token) from the right host.
    pub fn get(&self, path: &str) -> (u16, Vec<u8>, String) {
        let sep = if path.contains('?') { '&' } else { '?' };
        self.raw(
            &format!(
                "GET {path}{sep}token={{token}} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nConnection: close\r\n\r\n"
            ),
            b"",
        )
    }

    /// POST JSON to `path` (with the token).
    pub fn post(&self, path: &str, json: &str) -> (u16, Vec<u8>, String) {
        let sep = if path.contains('?') { '&' } else { '?' };
        self.raw(
            &format!(
                "POST {path}{sep}token={{token}} HTTP/1.1\r\nHost: 127.0.0.1:{{port}}\r\nConnection: close\r\n\
                 Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
                json.len()
            ),
            json.as_bytes(),
        )
    }
}

fn unchunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(i) = b.windows(2).position(|w| w == b"\r\n") {
        let n = usize::from_str_radix(std::str::from_utf8(&b[..i]).unwrap().trim(), 16).unwrap_or(0);
        if n == 0 {
            break;
        }
        out.extend_from_slice(&b[i + 2..i + 2 + n]);
        b = &b[i + 2 + n + 2..];
    }
    out
}

impl Drop for StudioProcess {
    fn drop(&mut self) {
        if let Ok(Some(_)) = self.child.try_wait() {
            return;
        }
        let _ = Command::new("kill")
            .arg("-TERM")
            .arg(self.child.id().to_string())
            .stderr(std::process::Stdio::null())
            .status();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
        while std::time::Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Decodes a GIF into displayed frames (composited with their disposal) and
/// their delays, as a browser would show them.
pub fn decode_gif(path: &Path) -> (Vec<image::RgbaImage>, Vec<u16>, gif::Repeat) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let global = d.global_palette().unwrap().to_vec();
    let (w, h) = (d.width() as u32, d.height() as u32);
    let mut canvas = image::RgbaImage::new(w, h);
    let (mut frames, mut delays) = (Vec::new(), Vec::new());
    while let Some(f) = d.read_next_frame().unwrap() {
        let pal = f.palette.clone().unwrap_or_else(|| global.clone());
        for y in 0..f.height as u32 {
            for x in 0..f.width as u32 {
                let i = f.buffer[(y * f.width as u32 + x) as usize];
                if Some(i) == f.transparent {
                    continue;
                }
                let c = &pal[i as usize * 3..i as usize * 3 + 3];
                canvas.put_pixel(
                    f.left as u32 + x,
                    f.top as u32 + y,
                    image::Rgba([c[0], c[1], c[2], 255]),
                );
            }
        }
        frames.push(canvas.clone());
        delays.push(f.delay);
        if f.dispose == gif::DisposalMethod::Background {
            for y in 0..f.height as u32 {
                for x in 0..f.width as u32 {
                    canvas.put_pixel(f.left as u32 + x, f.top as u32 + y, image::Rgba([0, 0, 0, 0]));
                }
            }
        }
    }
    (frames, delays, d.repeat())
}

/// PSNR (dB) over the pixels that are opaque in `a`.
pub fn psnr(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let (mut se, mut n) = (0.0f64, 0usize);
    for (p, q) in a.pixels().zip(b.pixels()) {
        if p.0[3] >= 128 {
            for k in 0..3 {
                let d = p.0[k] as f64 - q.0[k] as f64;
                se += d * d;
            }
            n += 3;
        }
    }
    let mse = se / n.max(1) as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

/// Decodes an APNG into the frames a browser shows (each composited onto
/// the canvas with its blend and dispose ops), their start and end in ms,
/// the play count and the canvas size.
pub fn decode_apng(bytes: &[u8]) -> (Vec<Shown>, u32, (u32, u32)) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::ALPHA | png::Transformations::EXPAND);
    let mut dec = decoder.read_info().unwrap();
    let info = dec.info();
    let (w, h) = (info.width, info.height);
    let actl = info.animation_control.expect("an acTL chunk: an animated PNG");
    let mut canvas = image::RgbaImage::new(w, h);
    let mut buf = vec![0; dec.output_buffer_size().unwrap()];
    let (mut frames, mut t) = (Vec::new(), 0f64);
    for _ in 0..actl.num_frames {
        let out = dec.next_frame(&mut buf).unwrap();
        let fc = dec.info().frame_control.expect("an fcTL a frame");
        assert_eq!(out.color_type, png::ColorType::Rgba, "expanded to RGBA");
        let data = &buf[..out.buffer_size()];
        let before = canvas.clone();
        for y in 0..fc.height {
            for x in 0..fc.width {
                let k = ((y * fc.width + x) * 4) as usize;
                let src = image::Rgba([data[k], data[k + 1], data[k + 2], data[k + 3]]);
                let (cx, cy) = (fc.x_offset + x, fc.y_offset + y);
                let px = match fc.blend_op {
                    png::BlendOp::Source => src,
                    png::BlendOp::Over => {
                        let dst = *canvas.get_pixel(cx, cy);
                        match src[3] {
                            255 => src,
                            0 => dst,
                            a => panic!("a translucent pixel ({a}) drawn over: not expected from mien"),
                        }
                    }
                };
                canvas.put_pixel(cx, cy, px);
            }
        }
        let d = fc.delay_num as f64 / if fc.delay_den == 0 { 100.0 } else { fc.delay_den as f64 };
        let start = (t * 1000.0).round() as i64;
        t += d;
        frames.push((start, (t * 1000.0).round() as i64, canvas.clone()));
        match fc.dispose_op {
            png::DisposeOp::None => {}
            png::DisposeOp::Background => {
                for y in 0..fc.height {
                    for x in 0..fc.width {
                        canvas.put_pixel(fc.x_offset + x, fc.y_offset + y, image::Rgba([0; 4]));
                    }
                }
            }
            png::DisposeOp::Previous => canvas = before,
        }
    }
    (frames, actl.num_plays, (w, h))
}

/// Copies the folder `from` to `to`, recursively.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// `mien still` of the sample face with `extra` options, written to
/// `dir/name`; its bytes.
pub fn sample_still(dir: &Path, name: &str, extra: &[&str]) -> Vec<u8> {
    let out = dir.join(name);
    let (face, lm) = (sample("sample.png"), sample("sample.json"));
    let mut args = vec![
        "still",
        "--face",
        &face,
        "--landmarks",
        &lm,
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = mien(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read(out).unwrap()
}

/// Whether `MIEN_REQUIRE` (a comma-separated list: `webm`, `browser`,
/// `avx2`, or `all`) asks that tests needing `what` run. `.ci/run` sets it
/// to all three, so that CI never skips.
pub fn required(what: &str) -> bool {
    std::env::var("MIEN_REQUIRE")
        .map(|v| v.split(',').map(str::trim).any(|s| s == what || s == "all"))
        .unwrap_or(false)
}

/// For a test that cannot run here because `why`: fails if `MIEN_REQUIRE`
/// asks for `what`; else prints one line saying what was skipped and why,
/// straight to the terminal (past the test harness's capture, so that it
/// shows in `cargo test`'s default output), and returns true.
pub fn skip(what: &str, test: &str, why: &str) -> bool {
    assert!(!required(what), "{test}: {why}, and MIEN_REQUIRE asks for {what}");
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: {why} (MIEN_REQUIRE={what} turns this skip into a failure)"
    );
    true
}

/// Why WebM cannot be written here (this build lacks it, or libvpx does
/// not open), or None when it can.
pub fn webm_missing() -> Option<String> {
    mien::encode::webm::available(mien::error::Place::new("", ""))
        .err()
        .map(|e| {
            // The message without its (empty) place and its hint.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or_default();
            first.trim_start_matches(": unsupported: ").to_string()
        })
}

/// True (after saying so) when a test that needs WebM must skip.
pub fn skip_without_webm(test: &str) -> bool {
    webm_missing().is_some_and(|why| skip("webm", test, &why))
}
