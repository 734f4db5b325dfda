//! The `mien` command: clap arguments (`cli.rs`) → library calls
//! (`mien::commands`) → files and one line of output, with one clear message
//! and a non-zero exit status on any error.

mod cli;

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;

use cli::{Cli, Command, RenderArgs};
use mien::commands;
use mien::encode::write::{Output, StillFormat};

/// Prints a line on stdout; a closed pipe (`mien profiles | head`) is not an
/// error worth a panic.
fn say_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{args}");
}

macro_rules! say {
    ($($t:tt)*) => { say_line(format_args!($($t)*)) };
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Without handlers a signal kills at once; unnamed temporaries still
    // vanish, named ones (where O_TMPFILE is missing) may stay behind.
    if let Err(e) = mien::cancel::install() {
        eprintln!("mien: note: cannot catch signals ({e}); Ctrl-C will stop at once");
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Only a stop that was the cause is reported as one; any other
            // error keeps its own message even if a signal came after it.
            if let Some(mien::Error::Cancelled { signal }) = e.downcast_ref::<mien::Error>() {
                eprintln!("mien: {e}");
                return ExitCode::from((128 + signal).clamp(1, 255) as u8);
            }
            eprintln!("mien: error: {e}");
            let mut source = e.source();
            while let Some(s) = source {
                // The library's errors already carry their cause in the message.
                if !e.to_string().contains(&s.to_string()) {
                    eprintln!("  caused by: {s}");
                }
                source = s.source();
            }
            ExitCode::FAILURE
        }
    }
}

fn note_held(limited: mien::picture::mesh::Limited) {
    if limited.scale < 1.0 {
        eprintln!(
            "mien: note: this pose would fold the mesh; {} held to {:.0}% of {} displacement",
            held_points(&limited),
            limited.scale * 100.0,
            if limited.ids().len() == 1 { "its" } else { "their" }
        );
    }
}

/// "point 44" or "points 44, 45 and 46".
fn held_points(limited: &mien::picture::mesh::Limited) -> String {
    let ids: Vec<String> = limited.ids().iter().map(|i| i.to_string()).collect();
    match ids.as_slice() {
        [one] => format!("point {one} was"),
        [rest @ .., last] => format!("points {} and {last} were", rest.join(", ")),
        [] => "nothing was".into(),
    }
}

fn run(cli: Cli) -> Result<()> {
    let limits = cli.limits.limits();
    match cli.command {
        Command::Render(a) => render(a, limits),
        Command::Still(a) => {
            StillFormat::of(&a.output)?;
            let pose = commands::Pose {
                profile: a.profile,
                viseme: a.viseme,
                amount: a.amount,
                set: a.set,
            };
            let profiles = commands::load_profiles(a.face.profiles.as_deref(), &limits)?;
            // Resolved before the picture is read: a bad name fails fast.
            let faps = pose.faps(&profiles)?;
            let subject = a.face.files().load(&limits)?;
            // Created before the work, so a signal during it finds the
            // temporary (and removes it).
            let out = Output::create(&a.output)?;
            let (img, limited) = commands::still(&subject, &profiles, &faps)?;
            note_held(limited);
            out.write_image(&img)?;
            say!("wrote {}", a.output.display());
            Ok(())
        }
        Command::Sheet(a) => {
            StillFormat::of(&a.output)?;
            commands::check_sheet_options(a.tile, a.amount)?;
            let profiles = commands::load_profiles(a.face.profiles.as_deref(), &limits)?;
            let subject = a.face.files().load(&limits)?;
            let out = Output::create(&a.output)?;
            let (img, held) = cli::sheet::contact_sheet(&subject, &profiles, a.amount, a.tile)?;
            if !held.is_empty() {
                eprintln!(
                    "mien: note: these poses would fold the mesh and were held back (*): {}",
                    held.join(", ")
                );
            }
            out.write_image(&img)?;
            say!("wrote {} ({}×{})", a.output.display(), img.width(), img.height());
            Ok(())
        }
        Command::Inspect(a) => {
            StillFormat::of(&a.output)?;
            let subject = a.face.files().load(&limits)?;
            let out = Output::create(&a.output)?;
            say!("{}", commands::inspect_report(&subject));
            let overlay = cli::inspect::overlay(&subject);
            mien::cancel::check()?;
            out.write_image(&overlay)?;
            say!("wrote {}", a.output.display());
            Ok(())
        }
        Command::Landmarks(a) => {
            let format = commands::PointsFormat::of(&a.output)?;
            let (found, size) = commands::find_landmarks(&a.face, &limits, a.all)?;
            let count = if a.all { found.len() } else { 1 };
            // Every output is checked (and its temporary made) before any is written.
            let outs = (0..count)
                .map(|i| Output::create(&commands::nth_output(&a.output, i)))
                .collect::<Result<Vec<_>, _>>()?;
            for (face, out) in found.iter().zip(outs) {
                let target = out.target().to_path_buf();
                let (text, check) = commands::landmark_file(face, format, size, &target);
                {
                    use std::io::Write;
                    let mut w = out.writer()?;
                    w.write_all(text.as_bytes())
                        .map_err(|e| mien::Error::write(&target, e))?;
                }
                out.commit()?;
                say!(
                    "wrote {}: a face {:.0} px between the eye corners (mesh score {:.2})",
                    target.display(),
                    face.eye_span(),
                    face.score
                );
                if let Some(problem) = check {
                    eprintln!("mien: warning: these points fail mien's checks; fix them by hand before use: {problem}");
                }
            }
            if !a.all {
                say!("(the largest face; --all looks for every face in the picture)");
            }
            Ok(())
        }
        Command::Pack(a) => {
            let profiles = commands::load_profiles(a.profiles.as_deref(), &limits)?;
            let expressions: Vec<String> = match a.expressions.as_deref() {
                None => Vec::new(),
                Some("all") => profiles.expressions.iter().map(|e| e.name.clone()).collect(),
                Some(list) => list
                    .split(',')
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty())
                    .collect(),
            };
            let job = commands::PackJob {
                face: a.face,
                landmarks: a.landmarks,
                rigid: a.rigid,
                preset: a.preset,
                expressions,
                timelines: a.timelines,
                out: a.output.clone(),
                fit_duration: a.fit_duration.map(Into::into),
                budget: a.budget,
            };
            let t = std::time::Instant::now();
            let m = commands::pack(&job, &profiles, &limits, &mut |line| say!("  {line}"))?;
            let total: u64 = m.stickers.iter().map(|s| s.bytes).sum();
            say!(
                "wrote {}: {} stickers for {} ({:.1} KiB in all), manifest.json{} in {:.1} s\n  upload: {}",
                a.output.display(),
                m.stickers.len(),
                m.preset,
                total as f64 / 1024.0,
                if m.tray.is_some() { ", tray.png" } else { "" },
                t.elapsed().as_secs_f64(),
                m.upload
            );
            Ok(())
        }
        Command::Profiles(a) => {
            let p = commands::load_profiles(a.profiles.as_deref(), &limits)?;
            say!("{}", commands::profiles_listing(&p));
            Ok(())
        }
        Command::Studio(a) => {
            let options = mien::studio::Options {
                face: a.face.map(|face| commands::FaceFiles {
                    face,
                    landmarks: a.landmarks.clone(),
                    mirrored: a.mirrored,
                    rigid: a.rigid.clone(),
                }),
                timeline: a.timeline,
                profiles: a.profiles,
                save_landmarks: a.save_landmarks,
                save_profiles: a.save_profiles,
                port: a.port,
                limits,
            };
            let studio = mien::studio::Studio::bind(&options)?;
            let url = studio.url();
            say!("studio: {url}");
            eprintln!("mien: the studio is running; Ctrl-C stops it");
            if a.open {
                // Best effort: the address is printed either way.
                let _ = std::process::Command::new("xdg-open")
                    .arg(&url)
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn();
            }
            studio.serve()?;
            eprintln!("mien: studio stopped");
            Ok(())
        }
        Command::Bench(a) => {
            let frames = a.frames as usize;
            say!(
                "warp + mouth interior of a {0}×{0} frame of the sample face, {1} frames per figure (best of 3 runs):",
                mien::sample::SIZE,
                frames
            );
            let mut warp_mean = f64::NAN;
            mien::bench::warp(frames, |run| {
                let mut line = format!("  {} thread{}:", run.threads, if run.threads == 1 { " " } else { "s" });
                for (name, s) in &run.seconds {
                    line += &format!(" {name} {:.3} ms", s * 1000.0);
                }
                let mean = run.mean();
                if run.threads == 1 {
                    warp_mean = mean;
                }
                say!("{line}; mean {:.3} ms = {:.0} frames/s", mean * 1000.0, 1.0 / mean);
            })?;
            let floor = mien::bench::copy_floor(frames);
            say!(
                "  floor: copying a whole {0}×{0} frame takes {1:.4} ms ({2:.0}× under 1 thread's mean)",
                mien::sample::SIZE,
                floor * 1000.0,
                warp_mean / floor
            );
            let (kernels, moved) = mien::bench::kernels(frames)?;
            let mut line = "  warp alone, 1 thread, mean of the same expressions:".to_string();
            for k in &kernels {
                line += &format!(
                    " {} {:.3} ms ({:.1} ns per moved pixel)",
                    k.kernel.name(),
                    k.seconds * 1000.0,
                    k.seconds * 1e9 / moved
                );
            }
            if let [portable, fast] = kernels.as_slice() {
                line += &format!(", {:.2}× as fast", portable.seconds / fast.seconds);
            }
            say!(
                "{line}; {moved:.0} of {} pixels moved",
                mien::sample::SIZE * mien::sample::SIZE
            );
            for held in mien::bench::HELD {
                let r = mien::bench::redraw(held, frames)?;
                say!(
                    "  {held} held while the mouth says {}, 1 thread: drawn whole {:.3} ms a frame, drawn where it changed {:.3} ms ({:.2}× as fast; the boxes hold {:.0} % of the frame)",
                    mien::bench::TALKING.join(" "),
                    r.whole * 1000.0,
                    r.changed * 1000.0,
                    r.whole / r.changed,
                    r.share * 100.0
                );
            }
            const CLIP: usize = 75;
            let frames = mien::bench::clip_frames(CLIP)?;
            let dir = tempfile::Builder::new()
                .prefix(".mien-bench-")
                .tempdir()
                .map_err(|e| mien::Error::io(std::env::temp_dir(), "cannot make a temporary folder", e))?;
            say!(
                "encoders on a {CLIP}-frame {0}×{0} clip of the sample face at 25 fps (neutral → laugh → surprise → neutral, rendered first), all cores:",
                mien::sample::SIZE
            );
            let ours = mien::bench::encoders(&frames, dir.path())?;
            let best = |runs: usize| {
                if runs > 1 {
                    format!(" (best of {runs})")
                } else {
                    String::new()
                }
            };
            for e in &ours {
                let stages = e.palette_seconds.map_or(String::new(), |p| {
                    format!(
                        ": palette {p:.3} s, then mapping + LZW {:.3} s = {:.0} frames/s",
                        e.seconds - p,
                        CLIP as f64 / (e.seconds - p)
                    )
                });
                say!(
                    "  {}: {:.3} s = {:.0} frames/s{stages}, {} bytes{}",
                    e.format,
                    e.seconds,
                    CLIP as f64 / e.seconds,
                    e.bytes,
                    best(e.runs)
                );
            }
            match mien::bench::ffmpeg_peers(&frames, dir.path())? {
                None => say!("  (no ffmpeg on the PATH: its figures are left out)"),
                Some(peers) => {
                    say!("ffmpeg on the same frames (from PNG files), in the same run:");
                    for p in peers {
                        let mine = ours.iter().find(|e| e.format == p.format);
                        let ratio = mine.map_or(String::new(), |m| {
                            format!(" (mien {:.1}× as fast)", p.seconds / m.seconds)
                        });
                        say!(
                            "  {}: {:.3} s = {:.0} frames/s, {} bytes{}{ratio}",
                            p.format,
                            p.seconds,
                            CLIP as f64 / p.seconds,
                            p.bytes,
                            best(p.runs)
                        );
                    }
                }
            }
            let (best, first) = mien::bench::finder(5)?;
            say!(
                "landmark finder on the sample face (--landmarks auto): {:.1} ms (best of 5; the first call, loading the models: {:.1} ms)",
                best * 1000.0,
                first * 1000.0
            );
            Ok(())
        }
        Command::SampleFace { dir } => {
            commands::write_sample_face(&dir)?;
            say!("wrote {0}/sample.png and {0}/sample.json", dir.display());
            Ok(())
        }
    }
}

/// The progress bar: drawn on a terminal, hidden otherwise.
struct Bar(indicatif::ProgressBar);

impl mien::render::Progress for Bar {
    fn advance(&self, frames: u64) -> bool {
        self.0.inc(frames);
        mien::cancel::requested().is_none()
    }
}

fn progress_bar(frames: usize, hidden: bool) -> indicatif::ProgressBar {
    if hidden {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(frames as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} frames, {fps} frames/s, eta {eta}")
            .expect("a valid template")
            .with_key(
                "fps",
                |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.0}", state.per_sec());
                },
            )
            .progress_chars("=> "),
    );
    b.set_prefix("rendering");
    b
}

fn render(a: RenderArgs, limits: mien::limits::Limits) -> Result<()> {
    use std::io::IsTerminal;
    let profiles = commands::load_profiles(a.profiles.as_deref(), &limits)?;
    if let Some(name) = &a.preset {
        let mut preset = mien::sticker::preset(name)?;
        preset.check_supported()?;
        if let Some(b) = a.budget {
            preset.bytes_max = b;
        }
        let stem = a
            .timeline
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let overrides = |fps: Option<f64>| mien::motion::timeline::Overrides {
            output: Some(
                a.output
                    .clone()
                    .unwrap_or_else(|| format!("out/{stem}.{}", preset.extension())),
            ),
            fps: fps.or(a.fps),
            size: Some(preset.side()),
            lipsync: a.lipsync.clone(),
            audio: a.audio.clone(),
            quality: None,
            fit_duration: preset.seconds_max.zip(a.fit_duration.map(Into::into)),
            limits,
        };
        let load = |fps: Option<f64>| mien::motion::timeline::load(&a.timeline, &profiles, &overrides(fps));
        let tl = load(None)?;
        let fitted = commands::render_preset(&preset, &tl, &profiles, &|fps| load(Some(fps)), a.check)?;
        if !a.quiet {
            say!("{}", commands::preset_line(&preset, &tl, fitted.as_ref()));
        }
        for w in fitted.iter().flat_map(|f| &f.warnings) {
            eprintln!("mien: warning: {w}");
        }
        return Ok(());
    }
    let overrides = mien::motion::timeline::Overrides {
        output: a.output,
        fps: a.fps,
        size: a.size,
        lipsync: a.lipsync,
        audio: a.audio,
        quality: a.quality,
        fit_duration: None,
        limits,
    };
    let tl = mien::motion::timeline::load(&a.timeline, &profiles, &overrides)?;
    if a.check {
        let report = commands::check_report(&tl)?;
        if !a.quiet {
            say!("{report}");
        }
        return Ok(());
    }
    let bar = progress_bar(tl.frame_count(), a.quiet || !std::io::stderr().is_terminal());
    let summary = mien::render::render(&tl, &profiles, &Bar(bar.clone()))?;
    bar.finish_and_clear();
    if let Some((frame, limited)) = summary.held_at {
        eprintln!(
            "mien: note: {} poses would fold the mesh and were held back; the most at frame {frame} ({:.2} s): {} held to {:.0}% of {} displacement",
            summary.frames_held,
            frame as f64 / tl.fps().get(),
            held_points(&limited),
            limited.scale * 100.0,
            if limited.ids().len() == 1 { "its" } else { "their" }
        );
    }
    for w in &summary.warnings {
        eprintln!("mien: warning: {w}");
    }
    if !a.quiet {
        say!("{}", commands::summary_line(&tl, &summary));
    }
    Ok(())
}
