//! The command line: clap's definitions of every command, flag and help
//! text (the commands themselves are `mien::commands`), and the two
//! pictures only the command line makes: the contact sheet (`sheet`) and
//! the inspection overlay (`inspect`).

pub mod inspect;
pub mod sheet;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "mien",
    version,
    about = "Make one face picture talk and emote (MPEG-4 FAPs + mesh warp).",
    after_help = "Examples:\n  \
      mien still   --face me.jpg --landmarks auto --profile smile -o out/smile.png\n  \
      mien landmarks --face me.jpg -o out/me.json            # find the points, to check or edit\n  \
      mien render  timelines/hello.toml                      # → out/hello.gif\n  \
      mien sheet   --face faces/sample.png --landmarks faces/sample.json -o out/sheet.png\n  \
      mien still   --face faces/sample.png --landmarks faces/sample.json --profile smile -o out/smile.png\n  \
      mien still   --face me.jpg --landmarks me.pts --viseme oh --set open_jaw=0.8 -o out/oh.png\n  \
      mien still   --face me.jpg --landmarks me.pts --rigid glasses.json --profile surprise -o out/surprise.png\n  \
      mien inspect --face me.jpg --landmarks me.pts -o out/me-points.png\n  \
      mien profiles\n  \
      mien bench\n\n\
    Exit status: 0 done, 1 an error in the input or while writing (the message \
    says where and what to do), 2 a command-line usage error, 128+N stopped by \
    signal N (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP) with nothing written."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// Resource limits (defaults far beyond any sticker; `mien::limits`).
#[derive(Args)]
pub struct LimitArgs {
    /// Largest input picture, in pixels.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.image_pixels)]
    pub max_image_pixels: u64,
    /// Widest or tallest input picture, in pixels (at most 32767).
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.image_side)]
    pub max_image_side: u32,
    /// Most frames a clip may have.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.frames)]
    pub max_frames: u64,
    /// Widest rendered clip, in pixels.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.output_side)]
    pub max_size: u32,
    /// Largest text input (timeline, landmarks, lip-sync, profile), in bytes.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.text_bytes)]
    pub max_input_bytes: u64,
    /// Largest picture or WAV file, in bytes.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.media_bytes)]
    pub max_media_bytes: u64,
    /// Most keys, visemes and lip-sync cues in one timeline.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_LIMITS.events)]
    pub max_events: u64,
}

pub const DEFAULT_LIMITS: mien::limits::Limits = mien::limits::Limits::DEFAULT;

impl LimitArgs {
    pub fn limits(&self) -> mien::limits::Limits {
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
pub enum Command {
    /// Render a timeline (expression keys, visemes, blinks) to a GIF, APNG or PNG frames.
    #[command(after_help = "Examples:\n  \
      mien render timelines/hello.toml\n  \
      mien render timelines/emoticons.toml -o out/tour.png --size 256\n  \
      mien render timelines/wink.toml -o out/wink-frames/ --fps 30\n  \
      mien render timelines/hello.toml -o out/hello.webp --size 512 --quality 80\n  \
      mien render timelines/hello.toml --preset whatsapp       # → out/hello.webp, ≤ 500 000 bytes\n  \
      mien render timelines/wink.toml --preset telegram        # → out/wink.webm, VP9 with alpha, ≤ 256 000 bytes\n  \
      mien render timelines/hello.toml --preset telegram --fit-duration speed   # 3.1 s played in 3 s\n  \
      mien render timelines/hello.toml -o out/hello.webm --size 512 --quality 60\n  \
      mien render timelines/hello.toml --check\n  \
      mien render timelines/talk.toml --lipsync speech.tsv    # Rhubarb Lip Sync output\n  \
      mien render timelines/talk.toml --audio speech.wav      # jaw follows loudness")]
    Render(RenderArgs),
    /// Render one expression profile or viseme as a PNG still.
    #[command(after_help = "Examples:\n  \
      mien still --face faces/sample.png --landmarks faces/sample.json --profile smile -o out/smile.png\n  \
      mien still --face me.jpg --profile laugh --amount 0.5 -o out/half-laugh.png   # points found in the picture\n  \
      mien still --face me.jpg --landmarks me.pts --viseme oh --set open_jaw=0.8 -o out/oh.png\n  \
      mien still --face me.jpg --landmarks me.pts --rigid glasses.json --profile surprise -o out/surprise.png\n\n\
      --rigid outlines what must not bend (glasses, a brim) as polygons with holes: docs/points.md.")]
    Still(StillArgs),
    /// Render every profile and viseme on one labelled grid.
    #[command(after_help = "Examples:\n  \
      mien sheet --face faces/sample.png --landmarks faces/sample.json -o out/sheet.png\n  \
      mien sheet --face me.jpg --tile 128 --amount 0.7 -o out/me-sheet.png")]
    Sheet(SheetArgs),
    /// Draw the points, their IDs and the mesh over the face; print the FAPU.
    #[command(after_help = "Examples:\n  \
      mien inspect --face faces/sample.png --landmarks faces/sample.json -o out/points.png\n  \
      mien inspect --face me.jpg --landmarks me.pts -o out/me-points.png")]
    Inspect(InspectArgs),
    /// Find the face in a picture and write its points (mien .json or iBUG .pts).
    #[command(after_help = "Examples:\n  \
      mien landmarks --face me.jpg -o out/me.json\n  \
      mien landmarks --face me.jpg -o out/me.pts                # iBUG 68 points, for other tools\n  \
      mien landmarks --face group.jpg --all -o out/group.json   # out/group.json, out/group-2.json, …\n  \
      mien inspect --face me.jpg --landmarks out/me.json -o out/me-points.png\n\n\
      The finder is MediaPipe's face detector and face mesh (Apache-2.0), built into mien. It finds faces \
      seen from the front or partly turned, tilted or upside down; a drawing it misses gets \
      \"no face found\": place the points by hand (docs/points.md).")]
    Landmarks(LandmarksArgs),
    /// Render a sticker pack for a messenger: one sticker per expression
    /// and per timeline, fitted to the preset, plus what the pack needs.
    #[command(after_help = "Examples:\n  \
      mien pack --face me.jpg --preset whatsapp -o out/pack/                      # all 15 expressions\n  \
      mien pack --face me.jpg --preset whatsapp --expressions smile,laugh,kiss -o out/pack/\n  \
      mien pack --face me.jpg --preset whatsapp --timelines my-stickers/ -o out/pack/\n  \
      mien pack --face me.jpg --preset telegram -o out/tg/                        # .webm stickers\n  \
      mien pack --face me.jpg --landmarks me.pts --rigid glasses.json --preset signal -o out/signal/\n\n\
      Each expression becomes a 2 s loop: neutral, into the expression, held, back. The folder gets \
      one file a sticker (.webp, .webm, .png or .gif, as the preset says), tray.png where the platform \
      wants one (WhatsApp's 96×96 tray icon) and manifest.json (file, emoji, bytes). Run it again and \
      only stickers whose inputs changed are rendered.")]
    Pack(PackArgs),
    /// Edit expressions, points and timelines in the browser (a local page
    /// that re-renders the face as a slider moves).
    #[command(after_help = "Examples:\n  \
      mien studio --face faces/sample.png --landmarks faces/sample.json --open\n  \
      mien studio --face me.jpg                                   # points found in the picture\n  \
      mien studio --timeline timelines/hello.toml                 # play it; edits to the file show at once\n  \
      mien studio --face me.jpg --landmarks me.json --save-landmarks me.json --save-profiles my-profiles/\n\n\
      The first line printed is the page's address, e.g. http://127.0.0.1:41234/?token=…; open it in a \
      browser on this machine (the token keeps other users and other pages out). Ctrl-C stops the studio. \
      \"Save\" buttons download; --save-landmarks FILE and --save-profiles DIR (a copy of profiles/) also \
      write there. See docs/studio.md.")]
    Studio(StudioArgs),
    /// List the profiles, visemes and FAP names.
    #[command(after_help = "Examples:\n  \
      mien profiles\n  \
      mien profiles --profiles my-profiles/   # a copy of profiles/ you edited")]
    Profiles(ProfilesArg),
    /// Measure warp speed (frames per second) on the built-in sample face, the whole-frame copy floor, and each encoder on a 3 s clip (beside ffmpeg on the same frames, when it is installed).
    #[command(after_help = "Examples:\n  \
      mien bench\n  \
      mien bench --frames 1000")]
    Bench(BenchArgs),
    /// Draw the sample cartoon face and its landmarks (faces/sample.*).
    #[command(after_help = "Examples:\n  \
      mien sample-face\n  \
      mien sample-face --dir out/")]
    SampleFace {
        /// Folder to write sample.png and sample.json into.
        #[arg(long, default_value = "faces")]
        dir: PathBuf,
    },
}

#[derive(Args)]
pub struct RenderArgs {
    /// The timeline (.toml or .json); paths in it are relative to it.
    pub timeline: PathBuf,
    /// Output: .gif, .png (APNG), .webp (animated WebP) or a folder ending
    /// in / (PNG frames).
    /// Default: the timeline's `output`, else out/<timeline name>.gif.
    #[arg(short, long)]
    pub output: Option<String>,
    /// Square output of N×N pixels, framed on the face.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub size: Option<u32>,
    /// Frames per second (GIF: at most 50).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub fps: Option<f64>,
    /// Drive the mouth from a lip-sync file: Rhubarb (.tsv/.json/.xml),
    /// Papagayo/Moho (.dat) or a `time viseme` script; replaces the
    /// timeline's `lipsync.file`.
    #[arg(long, value_name = "FILE")]
    pub lipsync: Option<PathBuf>,
    /// Open the jaw by the loudness of a WAV recording (lip-flap).
    #[arg(long, value_name = "WAV")]
    pub audio: Option<PathBuf>,
    /// Lossy quality 0–100 for a .webp (default: lossless) or .webm output (default: 75, VP9 crf 16).
    #[arg(long, value_name = "Q", allow_negative_numbers = true)]
    pub quality: Option<f32>,
    /// Fit a messenger's limits (profiles/presets.toml): its format and
    /// canvas, its frame-rate cap and length limit, and the best quality
    /// within its byte budget. e.g. whatsapp.
    #[arg(long, value_name = "NAME", conflicts_with_all = ["size", "quality"])]
    pub preset: Option<String>,
    /// A clip longer than the preset allows: play it faster (speed) or end
    /// it at the limit (cut). Without it, such a clip is refused.
    #[arg(long, value_name = "HOW", requires = "preset")]
    pub fit_duration: Option<FitDurationArg>,
    /// A byte budget instead of the preset's (e.g. to leave room, or for
    /// a platform that changed its limit).
    #[arg(long, value_name = "BYTES", requires = "preset", value_parser = clap::value_parser!(u64).range(1..))]
    pub budget: Option<u64>,
    /// Check the timeline and its face, render nothing.
    #[arg(long)]
    pub check: bool,
    /// No progress bar and no summary.
    #[arg(short, long)]
    pub quiet: bool,
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    pub profiles: Option<PathBuf>,
}

#[derive(Args)]
pub struct FaceArgs {
    /// The face picture (PNG or JPEG; alpha is kept).
    #[arg(long)]
    pub face: PathBuf,
    /// Its feature points: iBUG 68-point .pts, mien FDP .json, or `auto` to
    /// find them in the picture (`mien landmarks`; a file named auto is ./auto).
    #[arg(long, default_value = "auto")]
    pub landmarks: PathBuf,
    /// The picture is a mirror image (the subject's right eye on the image's
    /// right); without it, such points are refused as left/right swapped.
    #[arg(long)]
    pub mirrored: bool,
    /// Regions that must not bend, such as glasses: a JSON file of
    /// outlines and holes (docs/points.md, "Rigid regions").
    #[arg(long, value_name = "FILE")]
    pub rigid: Option<PathBuf>,
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    pub profiles: Option<PathBuf>,
}

#[derive(Args)]
pub struct ProfilesArg {
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    pub profiles: Option<PathBuf>,
}

#[derive(Args)]
pub struct StillArgs {
    #[command(flatten)]
    pub face: FaceArgs,
    /// Expression profile (see `mien profiles`).
    #[arg(long, conflicts_with = "viseme")]
    pub profile: Option<String>,
    /// 0 = neutral, 1 = the profile, above 1 exaggerates, below 0 inverts.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub amount: f32,
    /// Viseme: mm, eh, ah or oh.
    #[arg(long)]
    pub viseme: Option<String>,
    /// Set a FAP by its seed name or number, e.g. open_jaw=0.5 (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Output picture: .png (keeps transparency) or .jpg.
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct SheetArgs {
    #[command(flatten)]
    pub face: FaceArgs,
    /// Output picture: .png or .jpg.
    #[arg(short, long, default_value = "out/sheet.png")]
    pub output: PathBuf,
    /// Tile width in pixels (16 to 1024).
    #[arg(long, default_value_t = 256)]
    pub tile: u32,
    /// Amount every profile is rendered at.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub amount: f32,
}

#[derive(Args)]
pub struct InspectArgs {
    #[command(flatten)]
    pub face: FaceArgs,
    /// Output picture: .png or .jpg.
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Args)]
pub struct PackArgs {
    /// The face picture (PNG or JPEG).
    #[arg(long)]
    pub face: PathBuf,
    /// Its points: .pts, .json, or auto (found in the picture).
    #[arg(long, default_value = "auto")]
    pub landmarks: PathBuf,
    /// Regions that must not bend, such as glasses (docs/points.md, "Rigid regions").
    #[arg(long, value_name = "FILE")]
    pub rigid: Option<PathBuf>,
    /// The messenger (profiles/presets.toml), e.g. whatsapp.
    #[arg(long)]
    pub preset: String,
    /// Expressions to make stickers of, comma-separated, or all (the
    /// default when no --timelines is given: all fifteen).
    #[arg(long, value_name = "all|LIST")]
    pub expressions: Option<String>,
    /// A folder of timelines: one sticker each.
    #[arg(long, value_name = "DIR")]
    pub timelines: Option<PathBuf>,
    /// The pack's folder.
    #[arg(short, long, default_value = "out/pack")]
    pub output: PathBuf,
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    pub profiles: Option<PathBuf>,
    /// A timeline longer than the preset allows: play it faster (speed)
    /// or end it at the limit (cut). Without it, such a timeline is refused.
    #[arg(long, value_name = "HOW")]
    pub fit_duration: Option<FitDurationArg>,
    /// A byte budget for each sticker instead of the preset's.
    #[arg(long, value_name = "BYTES", value_parser = clap::value_parser!(u64).range(1..))]
    pub budget: Option<u64>,
}

/// `--fit-duration`'s values.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FitDurationArg {
    Speed,
    Cut,
}

impl From<FitDurationArg> for mien::motion::timeline::FitDuration {
    fn from(a: FitDurationArg) -> Self {
        match a {
            FitDurationArg::Speed => Self::Speed,
            FitDurationArg::Cut => Self::Cut,
        }
    }
}

#[derive(Args)]
pub struct StudioArgs {
    /// The face picture (PNG or JPEG); without it, the timeline's face.
    #[arg(long, required_unless_present = "timeline")]
    pub face: Option<PathBuf>,
    /// Its points: .pts, .json, or auto (found in the picture).
    #[arg(long, default_value = "auto")]
    pub landmarks: PathBuf,
    /// The picture is a mirror image (docs/points.md).
    #[arg(long)]
    pub mirrored: bool,
    /// Regions that must not bend, such as glasses (docs/points.md, "Rigid regions").
    #[arg(long, value_name = "FILE")]
    pub rigid: Option<PathBuf>,
    /// A timeline to play, scrub and export; reloaded when the file changes.
    #[arg(long, value_name = "FILE")]
    pub timeline: Option<PathBuf>,
    /// Read profiles from this folder instead of the built-in ones.
    #[arg(long, value_name = "DIR")]
    pub profiles: Option<PathBuf>,
    /// "Save points" also writes the FDP JSON here (atomically).
    #[arg(long, value_name = "FILE")]
    pub save_landmarks: Option<PathBuf>,
    /// "Save as profile" also writes DIR/expressions/NAME.toml (DIR: a copy of profiles/).
    #[arg(long, value_name = "DIR")]
    pub save_profiles: Option<PathBuf>,
    /// Port on 127.0.0.1 (default: one the system chooses).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Open the page in the default browser (xdg-open).
    #[arg(long)]
    pub open: bool,
}

#[derive(Args)]
pub struct LandmarksArgs {
    /// The picture to find the face in (PNG or JPEG).
    #[arg(long)]
    pub face: PathBuf,
    /// Output: .json (mien's 66 points) or .pts (iBUG's 68).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write every face found, largest first: OUTPUT, then NAME-2.EXT, NAME-3.EXT…
    #[arg(long)]
    pub all: bool,
}

#[derive(Args)]
pub struct BenchArgs {
    /// Frames to time per run (1 or more).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub frames: u32,
}

impl FaceArgs {
    /// The face files as the library takes them.
    pub fn files(&self) -> mien::commands::FaceFiles {
        mien::commands::FaceFiles {
            face: self.face.clone(),
            landmarks: self.landmarks.clone(),
            mirrored: self.mirrored,
            rigid: self.rigid.clone(),
        }
    }
}
