//! Timeline files (docs/timeline.md) → a validated [`Timeline`]: paths resolved against
//! the file's folder, names resolved to FAP vectors, units converted, every
//! value checked. TOML and JSON share one serde schema; errors name the file,
//! the line and column (syntax) or the key and its time (meaning), and what
//! to do.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use crate::clip::{Format, Fps, GIF_MAX_FPS, Repeat, Seconds};
use crate::error::{Error, Place, Result};
use crate::input::{parse_json, parse_toml};
pub use crate::motion::cue::{LAST_VISEME, VisemeCue};
use crate::motion::ease::{self, Ease};
use crate::motion::fap::FapVector;
use crate::motion::profile::Profiles;

/// Time added after the last event when `duration` is not given (s).
pub const TAIL: Seconds = 0.5;

fn auto() -> String {
    crate::face::finder::AUTO.into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTimeline {
    face: String,
    #[serde(default = "auto")]
    landmarks: String,
    #[serde(default)]
    mirrored: bool,
    rigid: Option<String>,
    quality: Option<f32>,
    fps: Option<f64>,
    duration: Option<f64>,
    size: Option<u32>,
    #[serde(rename = "loop")]
    looping: Option<RawLoop>,
    output: Option<String>,
    blink: Option<RawBlink>,
    lipsync: Option<RawLipsync>,
    #[serde(default)]
    keys: Vec<RawKey>,
    #[serde(default)]
    visemes: Vec<RawViseme>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawLoop {
    Forever(bool),
    Count(i64),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBlink {
    every: f64,
    #[serde(default = "default_seed")]
    seed: u64,
}

fn default_seed() -> u64 {
    1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLipsync {
    /// A Rhubarb, Papagayo/Moho or plain viseme script file.
    file: Option<String>,
    /// A WAV recording for loudness lip-flap.
    audio: Option<String>,
    #[serde(default)]
    offset: f64,
    /// Frame rate of a Moho .dat file.
    fps: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawKey {
    at: f64,
    expression: String,
    amount: Option<f64>,
    ease: Option<String>,
    #[serde(default)]
    set: BTreeMap<String, f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawViseme {
    at: f64,
    viseme: String,
    duration: Option<f64>,
}

/// One expression key, resolved.
#[derive(Debug, Clone)]
pub struct Key {
    pub at: Seconds,
    /// The profile scaled by `amount`, with the key's `set` applied.
    pub faps: FapVector,
    /// Shapes the transition that arrives at this key.
    pub ease: Ease,
    /// The key sets a lid FAP itself: automatic blinks keep off it.
    pub sets_lids: bool,
    /// The expression's name as the file wrote it, for showing the track.
    pub label: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blink {
    pub every: Seconds,
    pub seed: u64,
}

/// A validated timeline; rendering it fails only on I/O. Made only by
/// [`load`] and [`parse`], so its keys and cues are in time order, its
/// names resolved and its numbers in range.
#[derive(Debug, Clone)]
pub struct Timeline {
    pub(crate) file: PathBuf,
    pub(crate) face: PathBuf,
    pub(crate) landmarks: PathBuf,
    /// The picture is a mirror image (see `face::Face::new`).
    pub(crate) mirrored: bool,
    /// A file of regions that must not bend (docs/points.md).
    pub(crate) rigid: Option<PathBuf>,
    pub(crate) fps: Fps,
    /// The length played (after `fitted_from`'s speed-up or cut).
    pub(crate) duration: Seconds,
    pub(crate) fitted_from: Option<(Seconds, FitDuration)>,
    pub(crate) size: Option<u32>,
    pub(crate) repeat: Repeat,
    pub(crate) output: PathBuf,
    pub(crate) format: Format,
    /// Lossy quality (WebP), None for lossless.
    pub(crate) quality: Option<f32>,
    pub(crate) blink: Option<Blink>,
    pub(crate) keys: Vec<Key>,
    /// Typed visemes and lip-sync cues, in time order.
    pub(crate) visemes: Vec<VisemeCue>,
    /// Loudness lip-flap from a recording.
    pub(crate) flap: Option<crate::motion::audio::Flap>,
    /// The mouth that full loudness opens to: the "ah" viseme.
    pub(crate) flap_mouth: FapVector,
    pub(crate) limits: crate::limits::Limits,
}

/// Read-only views of a validated timeline.
impl Timeline {
    pub fn file(&self) -> &Path {
        &self.file
    }
    pub fn face(&self) -> &Path {
        &self.face
    }
    pub fn landmarks(&self) -> &Path {
        &self.landmarks
    }
    pub fn mirrored(&self) -> bool {
        self.mirrored
    }
    /// The file of regions that must not bend, if it names one.
    pub fn rigid(&self) -> Option<&Path> {
        self.rigid.as_deref()
    }
    pub fn fps(&self) -> Fps {
        self.fps
    }
    pub fn duration(&self) -> Seconds {
        self.duration
    }
    pub fn size(&self) -> Option<u32> {
        self.size
    }
    pub fn repeat(&self) -> Repeat {
        self.repeat
    }
    pub fn output(&self) -> &Path {
        &self.output
    }
    pub fn format(&self) -> Format {
        self.format
    }
    /// Lossy quality 0–100 (WebP only); None is lossless.
    pub fn quality(&self) -> Option<f32> {
        self.quality
    }
    pub fn blink(&self) -> Option<Blink> {
        self.blink
    }
    pub fn keys(&self) -> &[Key] {
        &self.keys
    }
    pub fn visemes(&self) -> &[VisemeCue] {
        &self.visemes
    }
    pub fn flap(&self) -> Option<&crate::motion::audio::Flap> {
        self.flap.as_ref()
    }
    pub fn flap_mouth(&self) -> FapVector {
        self.flap_mouth
    }
    pub fn limits(&self) -> crate::limits::Limits {
        self.limits
    }
}

/// Command-line values that win over the file's.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub output: Option<String>,
    pub fps: Option<f64>,
    pub size: Option<u32>,
    /// A lip-sync file instead of the timeline's.
    pub lipsync: Option<PathBuf>,
    /// A recording for lip-flap instead of the timeline's.
    pub audio: Option<PathBuf>,
    /// Lossy quality instead of the timeline's.
    pub quality: Option<f32>,
    /// A longest length (a preset's) and how to meet it: a longer clip is
    /// played faster or cut (`--fit-duration`); None leaves it as it is.
    pub fit_duration: Option<(Seconds, FitDuration)>,
    pub limits: crate::limits::Limits,
}

/// How a clip longer than a preset allows is made to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitDuration {
    /// Play it faster: the whole clip in the allowed time.
    Speed,
    /// End it at the allowed time.
    Cut,
}

impl Timeline {
    /// Number of frames: round(duration × fps) (docs/timeline.md), at least one.
    pub fn frame_count(&self) -> usize {
        // In range: resolve checked it against the frame limit.
        (self.fps.frames_in(self.duration) as usize).max(1)
    }
    /// Time shown by frame `i` (in the file's time: faster when the clip
    /// was sped up to fit).
    pub fn frame_time(&self, i: usize) -> Seconds {
        match self.fitted_from {
            Some((length, FitDuration::Speed)) => self.fps.time_of(i) * length / self.duration,
            _ => self.fps.time_of(i),
        }
    }
    /// The file's own length and how it was fitted, if it was longer than
    /// `Overrides::fit_duration` allows.
    pub fn fitted_from(&self) -> Option<(Seconds, FitDuration)> {
        self.fitted_from
    }
}

/// Reads and resolves a timeline file.
pub fn load(file: &Path, profiles: &Profiles, overrides: &Overrides) -> Result<Timeline> {
    let text = crate::input::read_text(file, "the timeline", &overrides.limits)?;
    parse(&text, file, profiles, overrides)
}

/// Parses timeline text (TOML or JSON, by the file's extension) and resolves it.
pub fn parse(text: &str, file: &Path, profiles: &Profiles, overrides: &Overrides) -> Result<Timeline> {
    let ext = file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let raw: RawTimeline = match ext.as_deref() {
        Some("toml") => parse_toml(text, file)?,
        Some("json") => parse_json(text, file)?,
        _ => {
            return Err(Error::Unsupported {
                place: Place::new(file, ""),
                what: "unknown timeline file type".into(),
                hint: "name it .toml or .json".into(),
            });
        }
    };
    resolve(raw, file, profiles, overrides)
}

/// The clip the file asks for stays within the frame limit at `fps`: too
/// long a clip is refused under the key that sets its length (`duration`,
/// or the event that ends last, or `fps` when even a second is too many
/// frames), with the clip's length and frame count.
fn check_times(
    raw: &RawTimeline,
    file: &Path,
    keys: &[Key],
    visemes: &[VisemeCue],
    (fps, fps_place): (Fps, &str),
    ov: &Overrides,
) -> Result<()> {
    let mut last = (String::new(), 0.0f64);
    let mut later = |place: String, t: f64| {
        if t > last.1 {
            last = (place, t);
        }
    };
    for (i, k) in keys.iter().enumerate() {
        later(format!("keys[{i}].at"), k.at);
    }
    for (i, (v, r)) in visemes.iter().zip(&raw.visemes).enumerate() {
        let end = if r.duration.is_some() && v.end > v.at {
            "duration"
        } else {
            "at"
        };
        later(format!("visemes[{i}].{end}"), v.end);
    }
    let (place, length) = match raw.duration.filter(|d| d.is_finite()) {
        Some(d) => ("key `duration`".to_string(), d),
        None => (last.0, last.1 + TAIL),
    };
    let place = if fps.get() > ov.limits.frames as f64 {
        fps_place.to_string()
    } else {
        place
    };
    ov.limits.check_time(file, &place, length, fps.get())
}

fn finite_time(x: f64, file: &Path, at: &str) -> Result<Seconds> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(Error::bad_at(
            file,
            at,
            format!(
                "time {} is not a finite, non-negative number of seconds",
                crate::error::num(x)
            ),
            "",
        ))
    }
}

fn resolve(raw: RawTimeline, file: &Path, profiles: &Profiles, ov: &Overrides) -> Result<Timeline> {
    let dir = file.parent().unwrap_or(Path::new(""));
    let (fps, fps_place) = resolve_fps(&raw, file, ov)?;
    let size = resolve_size(&raw, file, ov)?;
    let repeat = resolve_repeat(&raw, file)?;
    let (output, format) = resolve_output(&raw, file, dir, ov)?;
    if format == Format::Gif && fps.get() > GIF_MAX_FPS {
        return Err(Error::bad_at(
            file,
            fps_place,
            format!("{fps} fps is more than a GIF can show ({GIF_MAX_FPS} at most: its delays are whole 1/100 s)"),
            "lower fps, or write an APNG (.png)",
        ));
    }
    let blink = resolve_blink(&raw, file)?;
    ov.limits
        .check_events(file, "keys and visemes", raw.keys.len() + raw.visemes.len())?;
    let keys = resolve_keys(&raw.keys, file, profiles)?;
    let mut visemes = resolve_visemes(&raw.visemes, file, profiles)?;
    check_times(&raw, file, &keys, &visemes, (fps, fps_place), ov)?;
    let tracks = load_tracks(raw.lipsync.as_ref(), file, dir, profiles, ov, fps, &mut visemes)?;
    if keys.is_empty() && visemes.is_empty() && tracks.flap.is_none() {
        return Err(Error::bad_at(
            file,
            "",
            "no [[keys]] and no [[visemes]]: nothing to animate",
            "add at least one key, e.g. [[keys]] at = 0.0 expression = \"smile\"",
        ));
    }
    let mut duration = resolve_duration(raw.duration, file, &keys, &visemes, &tracks)?;
    let mut fitted_from = None;
    if let Some((max, how)) = ov.fit_duration
        && duration > max + 1e-9
    {
        fitted_from = Some((duration, how));
        duration = max;
    }
    if fps.frames_in(duration) < 1.0 {
        return Err(Error::bad_at(
            file,
            "key `duration`",
            format!("{duration} s at {fps} fps is not one frame"),
            "make the clip longer",
        ));
    }
    // What a lip-sync track or a WAV makes longer than the file's events.
    let length_place = if raw.duration.is_some() {
        "key `duration`"
    } else {
        "the clip's length"
    };
    ov.limits.check_time(file, length_place, duration, fps.get())?;
    Ok(Timeline {
        file: file.to_path_buf(),
        face: dir.join(&raw.face),
        // `landmarks = "auto"` runs the finder on the face.
        landmarks: if raw.landmarks == crate::face::finder::AUTO {
            PathBuf::from(crate::face::finder::AUTO)
        } else {
            dir.join(&raw.landmarks)
        },
        mirrored: raw.mirrored,
        rigid: raw.rigid.as_ref().map(|r| dir.join(r)),
        fps,
        duration,
        fitted_from,
        size,
        repeat,
        output,
        format,
        quality: resolve_quality(&raw, file, ov, format)?,
        blink,
        keys,
        visemes,
        flap: tracks.flap,
        flap_mouth: profiles.viseme("ah", Place::new(file, "lip-flap"))?.faps,
        limits: ov.limits,
    })
}

/// The frame rate (the command line's over the file's) and where it was set.
fn resolve_fps(raw: &RawTimeline, file: &Path, ov: &Overrides) -> Result<(Fps, &'static str)> {
    let fps = ov.fps.or(raw.fps).unwrap_or(25.0);
    let fps_place = if ov.fps.is_some() { "--fps" } else { "key `fps`" };
    let fps = Fps::new(fps).ok_or_else(|| {
        Error::bad_at(
            file,
            fps_place,
            format!("fps {} must be a positive number", crate::error::num(fps)),
            "e.g. fps = 25",
        )
    })?;
    Ok((fps, fps_place))
}

fn resolve_size(raw: &RawTimeline, file: &Path, ov: &Overrides) -> Result<Option<u32>> {
    let size = ov.size.or(raw.size);
    if let Some(s) = size {
        let at = if ov.size.is_some() { "--size" } else { "key `size`" };
        if s < 16 {
            return Err(Error::bad_at(
                file,
                at,
                format!("size {s} is below 16 pixels"),
                "a sticker is usually 512",
            ));
        }
        ov.limits.check_side(file, at, s)?;
    }
    Ok(size)
}

fn resolve_repeat(raw: &RawTimeline, file: &Path) -> Result<Repeat> {
    Ok(match raw.looping {
        None | Some(RawLoop::Forever(true)) => Repeat::Forever,
        Some(RawLoop::Forever(false)) => Repeat::Once,
        Some(RawLoop::Count(n)) if (0..=u16::MAX as i64).contains(&n) => {
            if n == 0 {
                Repeat::Once
            } else {
                Repeat::Times(n as u16)
            }
        }
        Some(RawLoop::Count(n)) => {
            return Err(Error::bad_at(
                file,
                "key `loop`",
                format!("loop {n} is not a repeat count"),
                "write true, false or 0..65535",
            ));
        }
    })
}

/// The output path and its format: `-o` anywhere, a timeline's own
/// `output` only inside its folder, else `out/<name>.gif`.
fn resolve_output(raw: &RawTimeline, file: &Path, dir: &Path, ov: &Overrides) -> Result<(PathBuf, Format)> {
    let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("mien");
    let (output, written) = match (&ov.output, &raw.output) {
        (Some(o), _) => (PathBuf::from(o), o.clone()),
        (None, Some(o)) => {
            // A timeline may come from someone else: its own `output` stays
            // in its folder, so it cannot replace files elsewhere.
            let escapes = Path::new(o)
                .components()
                .any(|c| !matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir));
            if escapes || o.is_empty() {
                return Err(Error::bad_at(
                    file,
                    "key `output`",
                    format!("{} leaves the timeline's folder", crate::error::quote(o)),
                    "a timeline's `output` is a name inside its own folder (no `..`, not absolute); \
                     to write elsewhere, give -o PATH on the command line",
                ));
            }
            (dir.join(o), o.clone())
        }
        (None, None) => (PathBuf::from("out").join(format!("{stem}.gif")), format!("{stem}.gif")),
    };
    let format = Format::of(&output, &written).ok_or_else(|| {
        let at = if ov.output.is_some() { "-o" } else { "key `output`" };
        Error::bad_at(
            file,
            at,
            format!("cannot tell the format of {}", crate::error::quote(&written)),
            "end it in .gif, .png (APNG), .webp or / (a folder of PNG frames)",
        )
    })?;
    Ok((output, format))
}

/// The lossy quality (the command line's over the file's): 0–100, for WebP.
fn resolve_quality(raw: &RawTimeline, file: &Path, ov: &Overrides, format: Format) -> Result<Option<f32>> {
    let Some(q) = ov.quality.or(raw.quality) else {
        return Ok(None);
    };
    let at = if ov.quality.is_some() {
        "--quality"
    } else {
        "key `quality`"
    };
    if format != Format::Webp && format != Format::Webm {
        return Err(Error::bad_at(
            file,
            at,
            "only a .webp or .webm output has a lossy quality (GIF, APNG and PNG frames are lossless or palette-based)",
            "drop it, or render to a .webp or .webm",
        ));
    }
    if !(0.0..=100.0).contains(&q) {
        return Err(Error::bad_at(
            file,
            at,
            format!("quality {q} is not between 0 and 100"),
            "e.g. 80; leave it out for lossless",
        ));
    }
    Ok(Some(q))
}

fn resolve_blink(raw: &RawTimeline, file: &Path) -> Result<Option<Blink>> {
    Ok(match &raw.blink {
        Some(b) if b.every.is_finite() && b.every >= 0.5 => Some(Blink {
            every: b.every,
            seed: b.seed,
        }),
        Some(b) => {
            return Err(Error::bad_at(
                file,
                "key `blink.every`",
                format!("{} s between blinks is too short", b.every),
                "blink every 0.5 s or more (people blink every 2–6 s)",
            ));
        }
        None => None,
    })
}

/// Expression keys, in time order, resolved to FAP vectors.
fn resolve_keys(raw: &[RawKey], file: &Path, profiles: &Profiles) -> Result<Vec<Key>> {
    let mut keys = Vec::with_capacity(raw.len());
    for (i, k) in raw.iter().enumerate() {
        let at_s = format!("keys[{i}]");
        let at = finite_time(k.at, file, &format!("{at_s}.at"))?;
        let place = format!("{at_s} (at {at} s)");
        if let Some(prev) = keys.last().map(|k: &Key| k.at)
            && at < prev
        {
            return Err(Error::bad_at(
                file,
                &place,
                format!("comes before the key above it (at {prev} s)"),
                "list keys in time order",
            ));
        }
        let profile = profiles.expression(&k.expression, Place::new(file, format!("{place}.expression")))?;
        let amount = crate::error::finite_f32(
            k.amount.unwrap_or(1.0),
            Place::new(file, format!("{place}.amount")),
            "0 = neutral, 1 = the profile, above 1 exaggerates",
        )?;
        let ease = match &k.ease {
            None => Ease::Linear,
            Some(name) => Ease::parse(name).ok_or_else(|| {
                let known = ease::names();
                Error::unknown(
                    Place::new(file, format!("{place}.ease")),
                    "easing",
                    name,
                    known.iter().map(String::as_str),
                )
            })?,
        };
        let mut faps = profile.faps.scaled(amount);
        let mut sets_lids = false;
        for (name, value) in &k.set {
            let fap = faps.set_named(name, *value, Place::new(file, format!("{place}.set.{name}")))?;
            sets_lids |= fap.group().is_lid();
        }
        keys.push(Key {
            at,
            faps,
            ease,
            sets_lids,
            label: k.expression.clone(),
        });
    }
    Ok(keys)
}

/// Typed visemes, in time order; each lasts its `duration`, or to the next.
fn resolve_visemes(raw: &[RawViseme], file: &Path, profiles: &Profiles) -> Result<Vec<VisemeCue>> {
    let mut visemes: Vec<VisemeCue> = Vec::with_capacity(raw.len());
    for (i, v) in raw.iter().enumerate() {
        let at = finite_time(v.at, file, &format!("visemes[{i}].at"))?;
        let place = format!("visemes[{i}] (at {at} s)");
        if let Some(prev) = visemes.last()
            && at < prev.at
        {
            return Err(Error::bad_at(
                file,
                &place,
                format!("comes before the viseme above it (at {} s)", prev.at),
                "list visemes in time order",
            ));
        }
        let faps = profiles
            .viseme(&v.viseme, Place::new(file, format!("{place}.viseme")))?
            .faps;
        let end = match v.duration {
            Some(d) if d.is_finite() && d > 0.0 => at + d,
            Some(d) => {
                return Err(Error::bad_at(
                    file,
                    format!("{place}.duration"),
                    format!("duration {} must be a positive number of seconds", crate::error::num(d)),
                    "",
                ));
            }
            None => raw.get(i + 1).map_or(at + LAST_VISEME, |next| next.at.max(at)),
        };
        visemes.push(VisemeCue {
            at,
            end,
            faps,
            label: v.viseme.clone(),
        });
    }
    Ok(visemes)
}

/// What a lip-sync file and a recording added.
struct Tracks {
    /// A lip-sync file or a recording drives the mouth (then the clip is
    /// never cut short of it).
    any: bool,
    flap: Option<crate::motion::audio::Flap>,
}

/// Reads the lip-sync file and the recording (the command line's over the
/// file's): cue times kept exactly, shifted by `offset`; the cues join
/// `visemes` in time order. The only file I/O of a timeline's resolution.
fn load_tracks(
    lip: Option<&RawLipsync>,
    file: &Path,
    dir: &Path,
    profiles: &Profiles,
    ov: &Overrides,
    fps: Fps,
    visemes: &mut Vec<VisemeCue>,
) -> Result<Tracks> {
    let offset = lip.map_or(0.0, |l| l.offset);
    if !offset.is_finite() {
        return Err(Error::bad_at(
            file,
            "key `lipsync.offset`",
            format!("offset {offset} is not a finite number of seconds"),
            "",
        ));
    }
    let dat_fps = lip.and_then(|l| l.fps).unwrap_or(crate::motion::lipsync::DAT_FPS);
    if !(dat_fps.is_finite() && dat_fps > 0.0) {
        return Err(Error::bad_at(
            file,
            "key `lipsync.fps`",
            format!("fps {dat_fps} must be positive"),
            "Moho files are usually 24 fps",
        ));
    }
    let lip_file = ov
        .lipsync
        .clone()
        .or_else(|| lip.and_then(|l| l.file.as_ref()).map(|f| dir.join(f)));
    if let Some(path) = &lip_file {
        let cues = crate::motion::lipsync::load_within(path, profiles, offset, dat_fps, &ov.limits, Some(fps.get()))?;
        ov.limits.check_events(path, "", visemes.len() + cues.len())?;
        visemes.extend(cues);
        visemes.sort_by(|a, b| a.at.total_cmp(&b.at));
    }
    let audio_file = ov
        .audio
        .clone()
        .or_else(|| lip.and_then(|l| l.audio.as_ref()).map(|f| dir.join(f)));
    let flap = match &audio_file {
        Some(path) => Some(crate::motion::audio::load_wav(path, offset, &ov.limits)?),
        None => None,
    };
    Ok(Tracks {
        any: lip_file.is_some() || audio_file.is_some(),
        flap,
    })
}

/// The clip's length: `duration`, never shorter than a lip-sync track, or
/// the last event's end + [`TAIL`].
fn resolve_duration(
    duration: Option<f64>,
    file: &Path,
    keys: &[Key],
    visemes: &[VisemeCue],
    tracks: &Tracks,
) -> Result<Seconds> {
    let flap = &tracks.flap;
    let last_event = keys
        .iter()
        .map(|k| k.at)
        .chain(visemes.iter().map(|v| v.end))
        .chain(flap.as_ref().map(|f| f.end()))
        .fold(0.0, f64::max);
    Ok(match duration {
        // A lip-sync track is never cut short by a shorter `duration`.
        Some(d) if d.is_finite() && d > 0.0 && tracks.any => d
            .max(visemes.last().map_or(0.0, |v| v.end))
            .max(flap.as_ref().map_or(0.0, |f| f.end())),
        Some(d) if d.is_finite() && d > 0.0 => d,
        Some(d) => {
            return Err(Error::bad_at(
                file,
                "key `duration`",
                format!("duration {} must be a positive number of seconds", crate::error::num(d)),
                "or leave it out: the last event's end + 0.5 s",
            ));
        }
        None => last_event + TAIL,
    })
}
