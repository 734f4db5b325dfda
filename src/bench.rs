//! `mien bench`: how fast a frame of the built-in sample face is posed,
//! warped and painted, on one thread and on all cores (best of three runs
//! per expression). The criterion benchmarks are `benches/warp.rs`.

use std::path::Path;
use std::time::{Duration, Instant};

use crate::error::{Error, Place, Result};
use crate::motion::profile::Profiles;
use crate::{Subject, sample};

/// The expressions timed: an open mouth, a dropped jaw, a wide smile, a
/// frown with a sneer.
pub const EXPRESSIONS: [&str; 5] = ["happiness", "surprise", "laugh", "angry", "kiss"];

/// One thread count's figures: seconds per frame per expression.
#[derive(Debug, Clone)]
pub struct Run {
    pub threads: usize,
    pub seconds: Vec<(&'static str, f64)>,
}

impl Run {
    /// Mean seconds per frame over the expressions.
    pub fn mean(&self) -> f64 {
        self.seconds.iter().map(|(_, s)| s).sum::<f64>() / self.seconds.len() as f64
    }
}

/// The built-in profiles and the sample face.
fn sample_subject() -> Result<(Profiles, Subject)> {
    let subject = Subject::new(
        sample::draw(),
        sample::landmarks(),
        Path::new("<sample>"),
        Path::new("<sample>"),
    )?;
    Ok((Profiles::builtin()?, subject))
}

/// The sample face and its poses for [`EXPRESSIONS`], in order.
fn sample_poses() -> Result<(Subject, Vec<crate::Pose>)> {
    let (profiles, subject) = sample_subject()?;
    let mut poses = Vec::new();
    for n in EXPRESSIONS {
        let p = profiles.expression(n, Place::new("bench", ""))?;
        poses.push(subject.pose(&profiles.rig, &p.faps));
    }
    Ok((subject, poses))
}

/// Times `frames` frames per figure, calling `report` as each thread
/// count finishes. Stops with [`Error::Cancelled`] on a signal.
pub fn warp(frames: usize, mut report: impl FnMut(&Run)) -> Result<Vec<Run>> {
    let frames = frames.max(1);
    let (subject, poses) = sample_poses()?;
    let mut out = image::RgbaImage::new(subject.image().width(), subject.image().height());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut runs = Vec::new();
    for threads in if cores > 1 { vec![1, cores] } else { vec![1] } {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::io("bench", "cannot start the worker threads", std::io::Error::other(e)))?;
        let mut run = Run {
            threads,
            seconds: Vec::new(),
        };
        for (name, pose) in EXPRESSIONS.iter().zip(&poses) {
            let best = (0..3)
                .map(|_| {
                    pool.install(|| {
                        subject.render_pose(pose, &mut out);
                        let t = Instant::now();
                        for _ in 0..frames {
                            crate::cancel::check()?;
                            subject.render_pose(pose, &mut out);
                        }
                        Ok::<_, Error>(t.elapsed().as_secs_f64() / frames as f64)
                    })
                })
                .try_fold(f64::INFINITY, |best, t| t.map(|t| best.min(t)))?;
            run.seconds.push((name, best));
        }
        report(&run);
        runs.push(run);
    }
    Ok(runs)
}

/// A talking face's frames drawn whole and drawn only where they changed
/// ([`redraw`]): seconds per frame each way, and the share of the frame
/// the changed boxes hold.
#[derive(Debug, Clone)]
pub struct Redraw {
    pub whole: f64,
    pub changed: f64,
    pub share: f64,
}

/// The visemes a talking frame cycles through in [`redraw`].
pub const TALKING: [&str; 4] = ["mm", "eh", "ah", "oh"];

/// The expressions [`redraw`] holds: one that moves the lower face only,
/// one that moves the brows and eyes too.
pub const HELD: [&str; 2] = ["smile", "surprise"];

/// Times, on one thread, expression `held` held while the mouth says
/// [`TALKING`] over and over: each frame drawn whole, and each drawn from
/// the frame before only in the box where the two differ (as a render
/// draws it); best of 3 runs of `frames` frames each way.
pub fn redraw(held: &str, frames: usize) -> Result<Redraw> {
    let frames = frames.max(TALKING.len());
    let (profiles, subject) = sample_subject()?;
    let expression = profiles.expression(held, Place::new("bench", ""))?.faps;
    let mut poses = Vec::new();
    for name in TALKING {
        let viseme = profiles.viseme(name, Place::new("bench", ""))?.faps;
        poses.push(subject.pose(&profiles.rig, &expression.under(&viseme)));
    }
    let boxes: Vec<crate::picture::Bounds> = (0..poses.len())
        .map(|k| subject.changed(&poses[(k + poses.len() - 1) % poses.len()], &poses[k]))
        .collect();
    let (w, h) = subject.image().dimensions();
    let share = boxes.iter().map(|b| b.area() as f64).sum::<f64>() / (boxes.len() as f64 * w as f64 * h as f64);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::io("bench", "cannot start the worker threads", std::io::Error::other(e)))?;
    let mut frame = image::RgbaImage::new(w, h);
    let mut before = image::RgbaImage::new(w, h);
    subject.render_pose(&poses[poses.len() - 1], &mut frame);
    let (mut whole, mut changed) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        crate::cancel::check()?;
        pool.install(|| {
            let t = Instant::now();
            for k in 0..frames {
                subject.render_pose(&poses[k % poses.len()], &mut frame);
            }
            whole = whole.min(t.elapsed().as_secs_f64() / frames as f64);
            // Drawn as a render draws: the frame before copied outside the
            // box, then the box drawn (a whole number of cycles, so the
            // first frame follows the last).
            let t = Instant::now();
            for k in 0..frames / poses.len() * poses.len() {
                std::mem::swap(&mut frame, &mut before);
                let i = k % poses.len();
                crate::render::copy_outside(&before, &mut frame, boxes[i]);
                subject.render_pose_within(&poses[i], &mut frame, boxes[i]);
            }
            changed = changed.min(t.elapsed().as_secs_f64() / (frames / poses.len() * poses.len()) as f64);
        });
    }
    Ok(Redraw { whole, changed, share })
}

/// The warp alone with one kernel, on one thread: seconds per frame, the
/// mean over [`EXPRESSIONS`] (best of 3 runs each).
#[derive(Debug, Clone)]
pub struct KernelRun {
    pub kernel: crate::picture::warp::Kernel,
    pub seconds: f64,
}

/// Times the warp alone (no mouth, eyes or creases) with each kernel this
/// CPU runs, the portable one first, on one thread; and returns the mean
/// number of pixels a frame of those expressions repaints (the pixels of
/// the triangles that moved), for a time per moved pixel.
pub fn kernels(frames: usize) -> Result<(Vec<KernelRun>, f64)> {
    use crate::picture::warp::{self, Kernel};
    let frames = frames.max(1);
    let (subject, poses) = sample_poses()?;
    let (w, h) = subject.image().dimensions();
    let moved = poses
        .iter()
        .map(|p| warp::moved_pixels(subject.mesh(), p.vertices(), w as usize, h as usize))
        .sum::<usize>() as f64
        / poses.len() as f64;
    let mut out = image::RgbaImage::new(w, h);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| Error::io("bench", "cannot start the worker threads", std::io::Error::other(e)))?;
    let mut runs = Vec::new();
    for kernel in [Kernel::Portable, Kernel::Avx2].into_iter().filter(|k| k.available()) {
        let mut total = 0.0;
        for pose in &poses {
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                crate::cancel::check()?;
                pool.install(|| {
                    warp::warp_with(kernel, subject.source(), subject.mesh(), pose.vertices(), &mut out);
                    let t = Instant::now();
                    for _ in 0..frames {
                        warp::warp_with(kernel, subject.source(), subject.mesh(), pose.vertices(), &mut out);
                    }
                    best = best.min(t.elapsed().as_secs_f64() / frames as f64);
                });
            }
            total += best;
        }
        runs.push(KernelRun {
            kernel,
            seconds: total / poses.len() as f64,
        });
    }
    Ok((runs, moved))
}

/// Times the landmark finder on the sample face (detection, meshing and
/// refinement; the models loaded first): best of `runs`, in seconds, and
/// the seconds the first call took with loading the models.
pub fn finder(runs: usize) -> Result<(f64, f64)> {
    let img = sample::draw();
    let t = Instant::now();
    crate::face::finder::find_largest_face(&img)?;
    let first = t.elapsed().as_secs_f64();
    let mut best = f64::INFINITY;
    for _ in 0..runs.max(1) {
        crate::cancel::check()?;
        let t = Instant::now();
        crate::face::finder::find_largest_face(&img)?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, first))
}

/// Seconds to copy one whole frame of the sample face (RGBA, 512²): the
/// floor no renderer can go under, measured in the same run (best of 3
/// runs of `frames` copies).
pub fn copy_floor(frames: usize) -> f64 {
    let side = sample::SIZE;
    let src = image::RgbaImage::from_fn(side, side, |x, y| image::Rgba([x as u8, y as u8, 7, 255]));
    let mut dst = image::RgbaImage::new(side, side);
    (0..3)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..frames.max(1) {
                dst.copy_from_slice(std::hint::black_box(&src));
                std::hint::black_box(&mut dst);
            }
            t.elapsed().as_secs_f64() / frames.max(1) as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// One encoder's figures: its name, seconds for the clip (from the first
/// frame pushed to the file in place, a GIF's palette included) and bytes.
#[derive(Debug, Clone)]
pub struct Encoding {
    pub format: &'static str,
    pub seconds: f64,
    pub bytes: u64,
    /// Of `seconds`, those spent on the clip's palette (mien's GIF: its
    /// k-means, before any frame is mapped); the rest is mapping and LZW.
    pub palette_seconds: Option<f64>,
    /// Runs timed (the best is kept): 3 for the fast formats, whose single
    /// figures this machine's noise swings by a third.
    pub runs: usize,
}

/// Runs timed for a format: the best of 3 for the fast ones (GIF, APNG),
/// one run for the others (each takes seconds).
fn runs_of(format: &str) -> usize {
    if matches!(format, "GIF" | "APNG") { 3 } else { 1 }
}

/// The clip the encoders are timed on: `frames` frames of the sample face
/// at 25 fps, neutral → laugh → surprise → neutral, rendered beforehand.
pub fn clip_frames(frames: usize) -> Result<Vec<image::RgbaImage>> {
    use rayon::prelude::*;
    let (profiles, subject) = sample_subject()?;
    let key = |n: &str| profiles.expression(n, Place::new("bench", "")).map(|p| p.faps);
    let keys = [key("neutral")?, key("laugh")?, key("surprise")?, key("neutral")?];
    let n = frames.max(2);
    Ok((0..n)
        .into_par_iter()
        .map(|i| {
            let t = i as f32 / (n - 1) as f32 * 3.0;
            let k = (t.floor() as usize).min(2);
            let faps = keys[k].lerp(&keys[k + 1], t - k as f32);
            subject.render(&profiles.rig, &faps).0
        })
        .collect())
}

/// Frames the encoders are pushed at a time, as a render pushes them.
pub const WINDOW: usize = 25;

/// The clip of `frames` as the encoders are timed on it: 25 fps, looping,
/// lossy at `quality` for the formats that take one.
pub fn clip_info(frames: &[image::RgbaImage], quality: Option<f32>) -> crate::encode::ClipInfo {
    let (width, height) = frames.first().map_or((0, 0), |f| f.dimensions());
    crate::encode::ClipInfo {
        width,
        height,
        frames: frames.len(),
        fps: crate::clip::Fps::new(25.0).expect("25 fps is valid"),
        repeat: crate::clip::Repeat::Forever,
        quality,
    }
}

/// A GIF sink's clip palette for `frames`, from the sample frames a render
/// takes it from ([`crate::encode::gif::palette_frames`]), and whether the
/// clip has transparent pixels.
pub fn gif_palette(frames: &[image::RgbaImage]) -> (Vec<[u8; 3]>, bool) {
    let samples: Vec<&image::RgbaImage> = crate::encode::gif::palette_frames(frames.len())
        .into_iter()
        .map(|i| &frames[i])
        .collect();
    let alpha = frames.first().is_some_and(crate::encode::gif::has_transparency);
    (crate::encode::gif::clip_palette(&samples), alpha)
}

/// Times each encoder on `frames` (pushed in windows of 25, as a render
/// does), writing into `dir`: GIF (its palette timed on its own too),
/// APNG, WebP lossless and at quality 75, and WebM at its default quality
/// (when built with it). GIF and APNG: the best of 3 runs.
pub fn encoders(frames: &[image::RgbaImage], dir: &Path) -> Result<Vec<Encoding>> {
    use crate::encode::FrameSink;
    let mut formats: Vec<(&'static str, &str, Option<f32>)> = vec![
        ("GIF", "gif", None),
        ("APNG", "png", None),
        ("WebP lossless", "webp", None),
        ("WebP quality 75", "webp", Some(75.0)),
    ];
    // WebM where libvpx opens here (a missing libvpx leaves it out).
    if crate::encode::webm::available(crate::error::Place::new("", "")).is_ok() {
        formats.push(("WebM quality 75", "webm", Some(75.0)));
    }
    let mut out = Vec::new();
    for (k, (format, ext, quality)) in formats.into_iter().enumerate() {
        let file = dir.join(format!("bench-{k}.{ext}"));
        let c = clip_info(frames, quality);
        let mut best: Option<Encoding> = None;
        for _ in 0..runs_of(format) {
            crate::cancel::check()?;
            let t = Instant::now();
            let mut palette_seconds = None;
            let mut sink: Box<dyn FrameSink> = match ext {
                "gif" => {
                    let (palette, has_alpha) = gif_palette(frames);
                    palette_seconds = Some(t.elapsed().as_secs_f64());
                    Box::new(crate::encode::gif::GifSink::create(&file, &c, palette, has_alpha)?)
                }
                "png" => Box::new(crate::encode::apng::ApngSink::create(&file, &c)?),
                "webp" => Box::new(crate::encode::webp::sink(&file, &c)?),
                _ => Box::new(crate::encode::webm::sink(&file, &c)?),
            };
            // The encoder's time only: the copies of the frames it is given
            // are not counted (a render draws each frame into a buffer the
            // encoder gave back instead).
            let mut copying = Duration::ZERO;
            for window in frames.chunks(WINDOW) {
                crate::cancel::check()?;
                let c = Instant::now();
                let copies = window.to_vec();
                copying += c.elapsed();
                sink.push(copies)?;
                // Freed as a render frees them (it draws into them again):
                // kept, each window's copies would take fresh pages.
                let c = Instant::now();
                drop(sink.spent());
                copying += c.elapsed();
            }
            let bytes = sink.finish()?.bytes;
            let run = Encoding {
                format,
                seconds: (t.elapsed() - copying).as_secs_f64(),
                bytes,
                palette_seconds,
                runs: runs_of(format),
            };
            if best.as_ref().is_none_or(|b| run.seconds < b.seconds) {
                best = Some(run);
            }
        }
        out.extend(best);
    }
    Ok(out)
}

/// ffmpeg, when it is on the PATH, encoding the same frames (read from
/// PNG files written first, not timed) as each of [`encoders`]' formats,
/// the way its users do: GIF by palettegen and paletteuse, `-f apng`,
/// libwebp_anim lossless and at quality 75, libvpx-vp9 at crf 16 with
/// alpha. None when there is no ffmpeg; a format ffmpeg was built without
/// is left out.
pub fn ffmpeg_peers(frames: &[image::RgbaImage], dir: &Path) -> Result<Option<Vec<Encoding>>> {
    let runs = |args: &[&str]| {
        std::process::Command::new("ffmpeg")
            .args(args)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !runs(&["-version"]) {
        return Ok(None);
    }
    let input = dir.join("peer-frames");
    std::fs::create_dir_all(&input).map_err(|e| Error::io(&input, "cannot make a folder", e))?;
    for (i, f) in frames.iter().enumerate() {
        crate::cancel::check()?;
        let file = input.join(format!("frame_{:04}.png", i + 1));
        f.save(&file)
            .map_err(|e| Error::io(&file, "cannot write a frame", std::io::Error::other(e)))?;
    }
    let pattern = input.join("frame_%04d.png").to_string_lossy().into_owned();
    let peers: [(&'static str, &str, &[&str]); 5] = [
        (
            "GIF",
            "gif",
            &["-filter_complex", "[0:v]split[a][b];[a]palettegen[p];[b][p]paletteuse"],
        ),
        ("APNG", "apng", &["-f", "apng", "-plays", "0"]),
        (
            "WebP lossless",
            "webp",
            &["-c:v", "libwebp_anim", "-lossless", "1", "-loop", "0"],
        ),
        (
            "WebP quality 75",
            "webp",
            &["-c:v", "libwebp_anim", "-lossless", "0", "-q:v", "75", "-loop", "0"],
        ),
        (
            "WebM quality 75",
            "webm",
            &["-c:v", "libvpx-vp9", "-crf", "16", "-b:v", "0", "-pix_fmt", "yuva420p"],
        ),
    ];
    let mut out = Vec::new();
    for (k, (format, ext, args)) in peers.into_iter().enumerate() {
        crate::cancel::check()?;
        let file = dir.join(format!("peer-{k}.{ext}"));
        let file_s = file.to_string_lossy().into_owned();
        let mut all = vec!["-v", "error", "-y", "-framerate", "25", "-i", &pattern];
        all.extend_from_slice(args);
        all.push(&file_s);
        let mut seconds = f64::INFINITY;
        for _ in 0..runs_of(format) {
            let t = Instant::now();
            if !runs(&all) {
                break;
            }
            seconds = seconds.min(t.elapsed().as_secs_f64());
        }
        if !seconds.is_finite() {
            continue;
        }
        let bytes = std::fs::metadata(&file).map_or(0, |m| m.len());
        out.push(Encoding {
            format,
            seconds,
            bytes,
            palette_seconds: None,
            runs: runs_of(format),
        });
    }
    Ok(Some(out))
}
