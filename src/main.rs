//! The `mien` command: clap arguments → library calls → files, with one clear
//! message and a non-zero exit status on any error.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use mien::encode::write::{Output, StillFormat, write_atomic, write_image};
use mien::error::Place;
use mien::motion::fap::{Fap, FapVector};
use mien::motion::profile::Profiles;
use mien::{Subject, face, inspect, sample, sheet};

/// Prints a line on stdout; a closed pipe (`mien profiles | head`) is not an
/// error worth a panic.
fn say_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{args}");
}

macro_rules! say {
    ($($t:tt)*) => { say_line(format_args!($($t)*)) };
}

#[derive(Parser)]
#[command(
    name = "mien",
    version,
    about = "Make one face picture talk and emote (MPEG-4 FAPs + mesh warp).",
    after_help = "Examples:\n  \
      mien render  timelines/hello.toml                      # → out/hello.gif\n  \
      mien sheet   --face faces/sample.png --landmarks faces/sample.json -o out/sheet.png\n  \
      mien still   --face faces/sample.png --landmarks faces/sample.json --profile smile -o out/smile.png\n  \
      mien still   --face me.jpg --landmarks me.pts --viseme oh --set open_jaw=0.8 -o out/oh.png\n  \
      mien inspect --face me.jpg --landmarks me.pts -o out/me-points.png\n  \
      mien profiles\n  \
      mien bench\n\n\
    Exit status: 0 done, 1 an error in the input or while writing (the message \
    says where and what to do), 2 a command-line usage error, 128+N stopped by \
    signal N (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP) with nothing written."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    limits: LimitArgs,
}

/// Resource limits (defaults far beyond any sticker; `mien::limits`).
#[derive(Args)]
struct LimitArgs {
    /// Largest input picture, in pixels.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.image_pixels)]
    max_image_pixels: u64,
    /// Widest or tallest input picture, in pixels (at most 32767).
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.image_side)]
    max_image_side: u32,
    /// Most frames a clip may have.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.frames)]
    max_frames: u64,
    /// Widest rendered clip, in pixels.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.output_side)]
    max_size: u32,
    /// Largest text input (timeline, landmarks, lip-sync, profile), in bytes.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.text_bytes)]
    max_input_bytes: u64,
    /// Largest picture or WAV file, in bytes.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.media_bytes)]
    max_media_bytes: u64,
    /// Most keys, visemes and lip-sync cues in one timeline.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.events)]
    max_events: u64,
}

const DEFAULT_LIMITS: mien::limits::Limits = mien::limits::Limits::DEFAULT;

impl LimitArgs {
    fn limits(&self) -> mien::limits::Limits {
        mien::limits::Limits {
            image_pixels: self.max_image_pixels,
            image_side: self.max_image_side,
            frames: self.max_frames,
            output_side: self.max_size,
            text_bytes: self.max_input_bytes,
            media_bytes: self.max_media_bytes,
            events: self.max_events,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Render a timeline (expression keys, visemes, blinks) to a GIF, APNG or PNG frames.
    #[command(after_help = "Examples:\n  \
      mien render timelines/hello.toml\n  \
      mien render timelines/emoticons.toml -o out/tour.png --size 256\n  \
      mien render timelines/wink.toml -o out/wink-frames/ --fps 30\n  \
      mien render timelines/hello.toml --check\n  \
      mien render timelines/talk.toml --lipsync speech.tsv    # Rhubarb Lip Sync output\n  \
      mien render timelines/talk.toml --audio speech.wav      # jaw follows loudness")]
    Render(RenderArgs),
    /// Render one expression profile or viseme as a PNG still.
    Still(StillArgs),
    /// Render every profile and viseme on one labelled grid.
    Sheet(SheetArgs),
    /// Draw the points, their IDs and the mesh over the face; print the FAPU.
    Inspect(InspectArgs),
    /// List the profiles, visemes and FAP names.
    Profiles(ProfilesArg),
    /// Measure warp speed (frames per second) on the built-in sample face.
    Bench(BenchArgs),
    /// Draw the sample cartoon face and its landmarks (faces/sample.*).
    SampleFace {
        /// Folder to write sample.png and sample.json into.
        #[arg(long, default_value = "faces")]
        dir: PathBuf,
    },
}

#[derive(Args)]
struct RenderArgs {
    /// The timeline (.toml or .json); paths in it are relative to it.
    timeline: PathBuf,
    /// Output: .gif, .png (APNG) or a folder ending in / (PNG frames).
    /// Default: the timeline's `output`, else out/<timeline name>.gif.
    #[arg(short, long)]
    output: Option<String>,
    /// Square output of N×N pixels, framed on the face.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    size: Option<u32>,
    /// Frames per second (GIF: at most 50).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    fps: Option<f64>,
    /// Drive the mouth from a lip-sync file: Rhubarb (.tsv/.json/.xml),
    /// Papagayo/Moho (.dat) or a `time viseme` script; replaces the
    /// timeline's `lipsync.file`.
    #[arg(long, value_name = "FILE")]
    lipsync: Option<PathBuf>,
    /// Open the jaw by the loudness of a WAV recording (lip-flap).
    #[arg(long, value_name = "WAV")]
    audio: Option<PathBuf>,
    /// Check the timeline and its face, render nothing.
    #[arg(long)]
    check: bool,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    profiles: Option<PathBuf>,
}

#[derive(Args)]
struct FaceArgs {
    /// The face picture (PNG or JPEG; alpha is kept).
    #[arg(long)]
    face: PathBuf,
    /// Its feature points: iBUG 68-point .pts, or mien FDP .json.
    #[arg(long)]
    landmarks: PathBuf,
    /// The picture is a mirror image (the subject's right eye on the image's
    /// right); without it, such points are refused as left/right swapped.
    #[arg(long)]
    mirrored: bool,
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    profiles: Option<PathBuf>,
}

#[derive(Args)]
struct ProfilesArg {
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    profiles: Option<PathBuf>,
}

#[derive(Args)]
struct StillArgs {
    #[command(flatten)]
    face: FaceArgs,
    /// Expression profile (see `mien profiles`).
    #[arg(long, conflicts_with = "viseme")]
    profile: Option<String>,
    /// 0 = neutral, 1 = the profile, above 1 exaggerates, below 0 inverts.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    amount: f32,
    /// Viseme: mm, eh, ah or oh.
    #[arg(long)]
    viseme: Option<String>,
    /// Set a FAP by its seed name or number, e.g. open_jaw=0.5 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// Output picture: .png (keeps transparency) or .jpg.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args)]
struct SheetArgs {
    #[command(flatten)]
    face: FaceArgs,
    /// Output picture: .png or .jpg.
    #[arg(short, long, default_value = "out/sheet.png")]
    output: PathBuf,
    /// Tile width in pixels (16 to 1024).
    #[arg(long, default_value_t = 256)]
    tile: u32,
    /// Amount every profile is rendered at.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    amount: f32,
}

#[derive(Args)]
struct InspectArgs {
    #[command(flatten)]
    face: FaceArgs,
    /// Output picture: .png or .jpg.
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args)]
struct BenchArgs {
    /// Frames to time per run.
    #[arg(long, default_value_t = 200)]
    frames: usize,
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

fn load_profiles(dir: &Option<PathBuf>, limits: &mien::limits::Limits) -> Result<Profiles> {
    Ok(match dir {
        Some(d) => Profiles::load_dir_within(d, limits)?,
        None => Profiles::builtin()?,
    })
}

fn load_subject(a: &FaceArgs, limits: &mien::limits::Limits) -> Result<Subject> {
    let (image, mut landmarks) = mien::load_face_files(&a.face, &a.landmarks, limits)?;
    if a.mirrored {
        landmarks.set_mirrored(true);
    }
    let subject = Subject::new(image, landmarks, &a.face, &a.landmarks)?;
    mien::cancel::check()?;
    Ok(subject)
}

fn run(cli: Cli) -> Result<()> {
    let limits = cli.limits.limits();
    match cli.command {
        Command::Render(a) => render(a, limits),
        Command::Still(a) => still(a, &limits),
        Command::Sheet(a) => {
            StillFormat::of(&a.output)?;
            if !(16..=mien::limits::MAX_TILE).contains(&a.tile) {
                bail!(
                    "--tile {}: tiles are 16 to {} pixels wide (the sheet is six tiles a row)",
                    a.tile,
                    mien::limits::MAX_TILE
                );
            }
            if !a.amount.is_finite() {
                bail!("--amount {}: must be a finite number", a.amount);
            }
            let profiles = load_profiles(&a.face.profiles, &limits)?;
            let subject = load_subject(&a.face, &limits)?;
            // Created before the work, so a signal during it finds the
            // temporary (and removes it).
            let out = Output::create(&a.output)?;
            let (img, held) = sheet::contact_sheet(&subject, &profiles, a.amount, a.tile)?;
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
            let subject = load_subject(&a.face, &limits)?;
            let out = Output::create(&a.output)?;
            say!("FAPU of {} (pixels):", a.face.landmarks.display());
            for (name, value, points) in subject.face().fapu().table() {
                say!("  {name:<12} {value:8.2}   {points}");
            }
            let derived: Vec<String> = (1..=face::N_POINTS as u8)
                .filter(|&id| subject.face().landmarks().is_derived(id))
                .map(|id| id.to_string())
                .collect();
            say!(
                "derived points: {}",
                if derived.is_empty() {
                    "none".into()
                } else {
                    derived.join(", ")
                }
            );
            say!(
                "mesh: {} vertices, {} triangles",
                subject.mesh().vertices().len(),
                subject.mesh().triangles().len()
            );
            let overlay = inspect::overlay(&subject);
            mien::cancel::check()?;
            out.write_image(&overlay)?;
            say!("wrote {}", a.output.display());
            Ok(())
        }
        Command::Profiles(a) => {
            let p = load_profiles(&a.profiles, &limits)?;
            say!("Expressions:");
            for e in &p.expressions {
                say!("  {:<15} {}", e.name, e.description);
            }
            say!("Visemes:");
            for v in &p.visemes {
                say!("  {:<15} {}", v.name, v.description);
            }
            say!("FAPs (name, number, neutral, range):");
            for f in Fap::all() {
                let i = f.info();
                let range = i.range.map_or("-".to_string(), |(a, b)| format!("[{a}, {b}]"));
                say!("  {:<22} F{:<3} {:<5} {range}", i.name, i.number, i.neutral);
            }
            Ok(())
        }
        Command::Bench(a) => bench(a),
        Command::SampleFace { dir } => {
            let img = sample::draw();
            let l = sample::landmarks();
            let json = serde_json::to_string_pretty(&face::FdpFile::from_landmarks(&l, sample::SIZE, sample::SIZE))?;
            write_image(&dir.join("sample.png"), &img)?;
            write_atomic(&dir.join("sample.json"), (json + "\n").as_bytes())?;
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

fn render(a: RenderArgs, limits: mien::limits::Limits) -> Result<()> {
    use std::io::IsTerminal;
    let profiles = load_profiles(&a.profiles, &limits)?;
    let overrides = mien::motion::timeline::Overrides {
        output: a.output.clone(),
        fps: a.fps,
        size: a.size,
        lipsync: a.lipsync.clone(),
        audio: a.audio.clone(),
        limits,
    };
    let tl = mien::motion::timeline::load(&a.timeline, &profiles, &overrides)?;
    if a.check {
        // Loading the face validates the image and its points too.
        let subject = mien::render::load_subject(&tl)?;
        if !a.quiet {
            let (w, h) = subject.image().dimensions();
            say!(
                "{}: ok — {} frames at {} fps ({:.2} s), {w}×{h}, {} keys, {} visemes → {}",
                a.timeline.display(),
                tl.frame_count(),
                tl.fps(),
                tl.duration(),
                tl.keys().len(),
                tl.visemes().len(),
                tl.output().display()
            );
        }
        return Ok(());
    }
    let bar = if a.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(tl.frame_count() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} frames, {fps} frames/s, eta {eta}",
            )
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
    };
    let summary = mien::render::render(&tl, &profiles, &Bar(bar.clone()))?;
    bar.finish_and_clear();
    if summary.held_back < 1.0 {
        eprintln!(
            "mien: note: some poses would fold the mesh and were held back (to {:.0}% at most)",
            summary.held_back * 100.0
        );
    }
    if !a.quiet {
        say!(
            "wrote {}: {} frames, {}×{}, {:.2} s of animation, {:.1} KiB in {:.2} s \
             (frames {:.0}/s, encoding {:.0}/s){}",
            tl.output().display(),
            summary.frames,
            summary.width,
            summary.height,
            tl.duration(),
            summary.bytes as f64 / 1024.0,
            summary.total_seconds,
            summary.frames as f64 / summary.render_seconds.max(1e-9),
            summary.frames as f64 / summary.encode_seconds.max(1e-9),
            summary.note.as_ref().map(|n| format!("; {n}")).unwrap_or_default(),
        );
    }
    Ok(())
}

/// Parses `--set NAME=VALUE` into `faps`.
fn apply_sets(sets: &[String], faps: &mut FapVector) -> Result<()> {
    for s in sets {
        let place = Place::new("--set", s.clone());
        let Some((name, value)) = s.split_once('=') else {
            return Err(mien::Error::bad(place, "expected NAME=VALUE", "e.g. --set open_jaw=0.5").into());
        };
        let v: f64 = value.trim().parse().map_err(|_| {
            mien::Error::bad(
                place.clone(),
                format!("{value:?} is not a finite number"),
                "e.g. --set open_jaw=0.5",
            )
        })?;
        faps.set_named(name, v, place)?;
    }
    Ok(())
}

fn still(a: StillArgs, limits: &mien::limits::Limits) -> Result<()> {
    StillFormat::of(&a.output)?;
    if !a.amount.is_finite() {
        bail!("--amount {}: must be a finite number", a.amount);
    }
    let profiles = load_profiles(&a.face.profiles, limits)?;
    let mut faps = match (&a.profile, &a.viseme) {
        (Some(p), _) => profiles
            .expression(p, Place::new("--profile", ""))?
            .faps
            .scaled(a.amount),
        (None, Some(v)) => profiles.viseme(v, Place::new("--viseme", ""))?.faps.scaled(a.amount),
        (None, None) if !a.set.is_empty() => FapVector::neutral(),
        (None, None) => bail!("give --profile NAME, --viseme V or --set NAME=VALUE (see `mien profiles`)"),
    };
    apply_sets(&a.set, &mut faps)?;
    let subject = load_subject(&a.face, limits)?;
    let out = Output::create(&a.output)?;
    let (img, limited) = subject.render(&profiles.rig, &faps);
    if limited.scale < 1.0 {
        eprintln!(
            "mien: note: this pose would fold the mesh; it was held to {:.0}% of its displacement",
            limited.scale * 100.0
        );
    }
    mien::cancel::check()?;
    out.write_image(&img)?;
    say!("wrote {}", a.output.display());
    Ok(())
}

fn bench(a: BenchArgs) -> Result<()> {
    let profiles = Profiles::builtin()?;
    let l = sample::landmarks();
    let subject = Subject::new(sample::draw(), l, Path::new("<sample>"), Path::new("<sample>"))
        .context("the built-in sample face")?;
    let names = ["happiness", "surprise", "laugh", "angry"];
    let poses: Vec<_> = names
        .iter()
        .map(|n| {
            let p = profiles
                .expression(n, Place::new("bench", ""))
                .expect("built-in profile");
            subject.pose(&profiles.rig, &p.faps)
        })
        .collect();
    let mut out = image::RgbaImage::new(subject.image().width(), subject.image().height());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    say!(
        "warp + mouth interior of a {}×{} frame of the sample face, {} frames per figure (best of 3 runs):",
        subject.image().width(),
        subject.image().height(),
        a.frames
    );
    let mut thread_counts = vec![1];
    if cores > 1 {
        thread_counts.push(cores);
    }
    for threads in thread_counts {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        let mut line = format!("  {threads} thread{}:", if threads == 1 { " " } else { "s" });
        let mut total = 0.0;
        for (name, pose) in names.iter().zip(&poses) {
            let best = (0..3)
                .map(|_| {
                    pool.install(|| {
                        subject.render_pose(pose, &mut out);
                        let t = Instant::now();
                        for _ in 0..a.frames {
                            mien::cancel::check()?;
                            subject.render_pose(pose, &mut out);
                        }
                        Ok::<_, mien::Error>(t.elapsed().as_secs_f64() / a.frames as f64)
                    })
                })
                .try_fold(f64::INFINITY, |best, t| t.map(|t| best.min(t)))?;
            total += best;
            line += &format!(" {name} {:.3} ms", best * 1000.0);
        }
        let mean = total / names.len() as f64;
        say!("{line}; mean {:.3} ms = {:.0} frames/s", mean * 1000.0, 1.0 / mean);
    }
    Ok(())
}
