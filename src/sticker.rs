//! Sticker presets (`profiles/presets.toml`): a messenger's format, canvas,
//! frame-rate and length caps and byte budget, and the search that fits a
//! clip into the budget at the best quality (docs/stickers.md).
//!
//! Fitting renders the clip's frames once per frame rate tried and encodes
//! them in memory: the best quality whose file is within the budget, then a
//! lower frame rate. Nothing over the budget is ever written.

use std::path::Path;

use image::RgbaImage;
use rayon::prelude::*;
use serde::Deserialize;

use crate::encode::ClipInfo;
use crate::error::{Error, Place, Result};
use crate::motion::profile::Profiles;
use crate::motion::timeline::Timeline;

static PRESETS_TOML: &str = include_str!("../profiles/presets.toml");

/// One platform's limits.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    pub name: String,
    /// webp, webm, apng or gif.
    pub format: String,
    pub width: u32,
    pub height: u32,
    pub fps_max: f64,
    pub seconds_max: Option<f64>,
    pub bytes_max: u64,
    pub min_frame_ms: Option<u32>,
    /// The pack's tray icon: its side and byte budget (WhatsApp: 96, 50 kB).
    pub tray_side: Option<u32>,
    pub tray_bytes_max: Option<u64>,
    /// Where and how to upload (for the summary and the docs).
    pub upload: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetFile {
    preset: Vec<Preset>,
}

/// The built-in presets.
pub fn presets() -> Result<Vec<Preset>> {
    let file: PresetFile = crate::input::parse_toml(PRESETS_TOML, Path::new("profiles/presets.toml"))?;
    Ok(file.preset)
}

/// The preset named `name`, or an error listing them.
pub fn preset(name: &str) -> Result<Preset> {
    let all = presets()?;
    let names: Vec<&str> = all.iter().map(|p| p.name.as_str()).collect();
    all.iter().find(|p| p.name == name).cloned().ok_or_else(|| {
        Error::bad(
            Place::new("--preset", ""),
            format!("no preset named {}", crate::error::quote(name)),
            format!("the presets: {}", names.join(", ")),
        )
    })
}

impl Preset {
    /// The square side mien renders at (its canvases are square).
    pub fn side(&self) -> u32 {
        self.width.min(self.height)
    }

    /// Refuses what mien cannot fit yet, before any work.
    pub fn check_supported(&self) -> Result<()> {
        match self.format.as_str() {
            "webp" => Ok(()),
            "webm" => Err(Error::Unsupported {
                place: Place::new(format!("--preset {}", self.name), ""),
                what: "mien does not write WebM (VP9) yet".into(),
                hint: format!(
                    "render a .webp or .gif at --size {} and convert it; --preset whatsapp fits a WebP",
                    self.side()
                ),
            }),
            other => Err(Error::Unsupported {
                place: Place::new(format!("--preset {}", self.name), ""),
                what: format!(
                    "fitting a {} sticker to a byte budget is not built yet (animated WebP is)",
                    other.to_uppercase()
                ),
                hint: format!(
                    "render it with `-o out/NAME.{ext} --size {}` and check its size against {} bytes; \
                     --preset whatsapp fits a WebP",
                    self.side(),
                    self.bytes_max,
                    ext = if other == "apng" { "png" } else { other }
                ),
            }),
        }
    }

    /// Refuses a clip longer than the platform allows.
    pub fn check_length(&self, tl: &Timeline) -> Result<()> {
        match self.seconds_max {
            Some(max) if tl.duration() > max + 1e-9 => Err(Error::bad(
                Place::new(tl.file(), "key `duration`"),
                format!(
                    "the clip is {:.2} s; the {} preset allows {max} s",
                    tl.duration(),
                    self.name
                ),
                format!("shorten the timeline (e.g. `duration = {max}`)"),
            )),
            _ => Ok(()),
        }
    }

    /// The frame rates to try, best first: the clip's (capped), then lower
    /// ones down to 10 fps; none shows a frame for less than `min_frame_ms`.
    pub fn frame_rates(&self, clip_fps: f64) -> Vec<f64> {
        let mut cap = clip_fps.min(self.fps_max);
        if let Some(ms) = self.min_frame_ms {
            cap = cap.min(1000.0 / ms as f64);
        }
        let mut out = vec![cap];
        for f in [24.0, 20.0, 15.0, 12.0, 10.0] {
            if f < cap {
                out.push(f);
            }
        }
        out
    }
}

/// What the fit chose.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    pub bytes: Vec<u8>,
    /// None: lossless.
    pub quality: Option<u8>,
    pub fps: f64,
    pub side: u32,
    pub frames: usize,
    /// Each encode tried: (fps, quality, bytes).
    pub tried: Vec<(f64, Option<u8>, usize)>,
}

/// Lossy qualities below this are tried only at the lowest frame rate.
pub const QUALITY_FLOOR: u8 = 40;

/// The best-quality encoding of `frames` within `budget` bytes: lossless if
/// it fits, else the highest lossy quality in `lo..=100` that does (a
/// binary search: file size grows with quality).
fn best_quality(
    target: &Path,
    clip: &ClipInfo,
    frames: &[RgbaImage],
    budget: u64,
    lo: u8,
    tried: &mut Vec<(f64, Option<u8>, usize)>,
) -> Result<Option<(Vec<u8>, Option<u8>)>> {
    let mut attempt = |q: Option<u8>| -> Result<Vec<u8>> {
        crate::cancel::check()?;
        let c = ClipInfo {
            quality: q.map(f32::from),
            ..clip.clone()
        };
        let (bytes, _) = crate::encode::webp::encode_frames(target, &c, frames)?;
        tried.push((clip.fps.get(), q, bytes.len()));
        Ok(bytes)
    };
    let lossless = attempt(None)?;
    if lossless.len() as u64 <= budget {
        return Ok(Some((lossless, None)));
    }
    let (mut lo, mut hi, mut best) = (lo, 100u8, None);
    while lo <= hi {
        let mid = lo + (hi - lo) / 2;
        let bytes = attempt(Some(mid))?;
        if bytes.len() as u64 <= budget {
            best = Some((bytes, Some(mid)));
            lo = mid + 1;
        } else if mid == 0 {
            break;
        } else {
            hi = mid - 1;
        }
    }
    Ok(best)
}

/// Renders `tl` (already at the preset's size) at each frame rate the
/// preset allows and fits it into the budget.
pub fn fit(
    preset: &Preset,
    tl: &Timeline,
    profiles: &Profiles,
    reload: &dyn Fn(f64) -> Result<Timeline>,
) -> Result<Fitted> {
    let rates = preset.frame_rates(tl.fps().get());
    let mut tried = Vec::new();
    for (k, &fps) in rates.iter().enumerate() {
        let at = if fps == tl.fps().get() {
            None
        } else {
            Some(reload(fps)?)
        };
        let t = at.as_ref().unwrap_or(tl);
        let frames = render_frames(t, profiles)?;
        let (w, h) = frames[0].dimensions();
        let clip = ClipInfo {
            width: w,
            height: h,
            frames: frames.len(),
            fps: t.fps(),
            repeat: t.repeat(),
            quality: None,
        };
        // The lowest rate may go below the quality floor: a blurrier
        // sticker beats none.
        let lo = if k + 1 == rates.len() { 0 } else { QUALITY_FLOOR };
        if let Some((bytes, quality)) = best_quality(t.output(), &clip, &frames, preset.bytes_max, lo, &mut tried)? {
            return Ok(Fitted {
                bytes,
                quality,
                fps: t.fps().get(),
                side: w,
                frames: frames.len(),
                tried,
            });
        }
    }
    let smallest = tried.iter().map(|t| t.2).min().unwrap_or(0);
    Err(Error::bad(
        Place::new(tl.file(), ""),
        format!(
            "no encoding fits the {} preset's {} bytes: tried {} (fps, quality, bytes), the smallest {smallest} bytes",
            preset.name,
            preset.bytes_max,
            tried
                .iter()
                .map(|(f, q, b)| format!("{f} fps q{} {b}", q.map_or("lossless".into(), |q| q.to_string())))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        "shorten the clip, or hold expressions longer (held frames cost nothing)",
    ))
}

/// Every frame of `tl`, rendered in parallel (the fit needs them all).
pub fn render_frames(tl: &Timeline, profiles: &Profiles) -> Result<Vec<RgbaImage>> {
    let subject = crate::render::load_subject(tl)?;
    let faps = crate::render::frame_faps(tl);
    crate::cancel::check()?;
    Ok(faps.par_iter().map(|v| subject.render(&profiles.rig, v).0).collect())
}

/// An emoji for each built-in expression (a pack's listing; WhatsApp asks
/// for one to three a sticker).
pub fn emoji_for(expression: &str) -> &'static str {
    match expression {
        "neutral" => "😐",
        "angry" => "😠",
        "annoyed" => "😒",
        "smile" => "🙂",
        "sadness" => "😢",
        "happiness" => "😄",
        "surprise" => "😮",
        "blink" => "😌",
        "kiss" => "😘",
        "laugh" => "😂",
        "sleepy" => "😴",
        "sinister-smile" => "😏",
        "fear" => "😨",
        "disgust" => "🤢",
        _ => "🙂",
    }
}

/// The timeline of one expression's sticker: neutral, into the expression,
/// held, back to neutral, so the loop's end meets its start.
pub fn expression_timeline(face: &Path, landmarks: &Path, expression: &str) -> String {
    let lm = if crate::face::finder::is_auto(landmarks) {
        crate::face::finder::AUTO.to_string()
    } else {
        landmarks.to_string_lossy().into_owned()
    };
    format!(
        "face = {face:?}\nlandmarks = {lm:?}\nfps = 25\nduration = 2.0\nloop = true\n\
         [[keys]]\nat = 0.0\nexpression = \"neutral\"\n\
         [[keys]]\nat = 0.45\nexpression = {expression:?}\nease = \"cubic-in-out\"\n\
         [[keys]]\nat = 1.45\nexpression = {expression:?}\n\
         [[keys]]\nat = 1.9\nexpression = \"neutral\"\nease = \"cubic-in-out\"\n",
        face = face.to_string_lossy()
    )
}

/// One sticker of a pack, as the listing records it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct PackEntry {
    pub file: String,
    /// The expression or timeline it shows.
    pub source: String,
    pub emoji: String,
    pub bytes: u64,
    pub quality: Option<u8>,
    pub fps: f64,
    /// A digest of everything it was made from (inputs, preset, mien's
    /// version): a re-run skips it when this is unchanged.
    pub key: String,
}

/// A pack's `manifest.json`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct Manifest {
    pub format: String,
    pub preset: String,
    pub upload: String,
    pub tray: Option<PackEntry>,
    pub stickers: Vec<PackEntry>,
}

/// The digest of a sticker's inputs.
pub fn digest(parts: &[&[u8]]) -> String {
    use sha2::Digest;
    let mut h = sha2::Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p);
    }
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.finalize().iter().take(16).map(|b| format!("{b:02x}")).collect()
}

/// A pack's line for one sticker made.
pub fn pack_line(file: &str, f: &Fitted, budget: u64) -> String {
    format!(
        "made {file}: {}, {} fps, {} frames, {} of {budget} bytes",
        f.quality.map_or("lossless".to_string(), |q| format!("quality {q}")),
        f.fps,
        f.frames,
        f.bytes.len()
    )
}
