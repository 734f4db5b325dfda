//! Sticker presets (`profiles/presets.toml`): a messenger's format, canvas,
//! frame-rate and length caps and byte budget, and the search that fits a
//! clip into the budget at the best quality (docs/stickers.md).
//!
//! Fitting renders the clip's frames once per frame rate tried and encodes
//! them in memory: the best setting (WebP quality, APNG/GIF palette size)
//! whose file is within the budget, then a lower frame rate. Nothing over
//! the budget is ever written.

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
    /// Fewest and most frames a sticker may have (LINE: 5–20).
    #[serde(default)]
    pub frames_min: Option<u32>,
    #[serde(default)]
    pub frames_max: Option<u32>,
    /// Most times a sticker may play (absent: it loops forever; LINE: 1–4),
    /// and the longest all its plays may last together (LINE: 4 s).
    #[serde(default)]
    pub plays_max: Option<u16>,
    #[serde(default)]
    pub playback_max: Option<f64>,
    /// The numbers of stickers a set may have (LINE: 8, 16 or 24).
    #[serde(default)]
    pub set_sizes: Option<Vec<usize>>,
    /// The pack's main and tab images, width × height (LINE: 240 × 240 and
    /// 96 × 74), PNGs of the smiling face.
    #[serde(default)]
    pub main_image: Option<[u32; 2]>,
    #[serde(default)]
    pub tab_image: Option<[u32; 2]>,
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

    /// The file extension its stickers get (APNG stickers are `.png`, as
    /// the platforms' upload tools expect).
    pub fn extension(&self) -> &str {
        match self.format.as_str() {
            "apng" => "png",
            f => f,
        }
    }

    /// Refuses what mien cannot fit yet, before any work.
    pub fn check_supported(&self) -> Result<()> {
        match self.format.as_str() {
            "webp" | "apng" | "gif" => Ok(()),
            "webm" => crate::encode::webm::available(Place::new(format!("--preset {}", self.name), "")),
            other => Err(Error::Unsupported {
                place: Place::new(format!("--preset {}", self.name), ""),
                what: format!("mien does not write {other} stickers"),
                hint: "a preset's format is webp, webm, apng or gif (profiles/presets.toml)".into(),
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
                format!(
                    "shorten the timeline (e.g. `duration = {max}`), or let mien play it faster or cut it: \
                     --fit-duration speed|cut"
                ),
            )),
            _ => Ok(()),
        }
    }

    /// The unit the format writes frame delays in, where it is a fixed one:
    /// GIF's hundredths, WebP's and WebM's milliseconds. APNG writes each
    /// delay as a fraction, exact at any rate.
    pub fn delay_unit(&self) -> Option<f64> {
        match self.format.as_str() {
            "gif" => Some(0.01),
            "webp" | "webm" => Some(0.001),
            _ => None,
        }
    }

    /// Whether every frame at `fps` lasts a whole number of the format's
    /// delay units (so all delays are the same: 24 fps in milliseconds
    /// alternates 41 and 42, which validators read as another rate).
    pub fn exact_rate(&self, fps: f64) -> bool {
        self.delay_unit().is_none_or(|u| {
            let units = 1.0 / (fps * u);
            (units - units.round()).abs() < 1e-9
        })
    }

    /// How many times a sticker of `duration` seconds plays, where the
    /// platform counts (None: it loops forever): as often as fits in
    /// `playback_max`, from 1 to `plays_max`.
    pub fn plays(&self, duration: f64) -> Option<u16> {
        let most = self.plays_max?;
        let fit = self
            .playback_max
            .map_or(f64::from(most), |p| (p / duration + 1e-9).floor());
        Some((fit.min(f64::from(most)) as u16).max(1))
    }

    /// The frame rates to try for a clip of `duration` seconds, best
    /// first: the clip's (capped), or the highest below it that the
    /// format's delay unit divides, then lower such rates down to 10 fps;
    /// none shows a frame for less than `min_frame_ms`, none gives more
    /// frames than `frames_max` or fewer than `frames_min`.
    pub fn frame_rates(&self, clip_fps: f64, duration: f64) -> Vec<f64> {
        const LADDER: [f64; 13] = [
            60.0, 50.0, 40.0, 30.0, 25.0, 24.0, 20.0, 15.0, 12.0, 10.0, 8.0, 6.0, 5.0,
        ];
        let mut cap = clip_fps.min(self.fps_max);
        if let Some(ms) = self.min_frame_ms {
            cap = cap.min(1000.0 / ms as f64);
        }
        // Held to a frame count, the rate is a round one under it (a 2 s
        // loop in 20 frames: 10 fps; 3 s: 6 fps).
        let counted = self.frames_max.is_some_and(|n| f64::from(n) / duration < cap);
        if let Some(n) = self.frames_max {
            cap = cap.min(f64::from(n) / duration);
        }
        let enough = |f: f64| self.frames_min.is_none_or(|n| (f * duration).round() >= f64::from(n));
        let first = if self.exact_rate(cap) && !counted {
            cap
        } else {
            LADDER
                .into_iter()
                .find(|&f| f <= cap + 1e-9 && self.exact_rate(f))
                .unwrap_or(cap)
        };
        let floor = first.min(10.0);
        let mut out = vec![first];
        out.extend(
            LADDER
                .into_iter()
                .filter(|&f| f < first && f >= floor && self.exact_rate(f) && enough(f)),
        );
        out
    }
}

/// One encoding setting the fit can choose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// Exact (WebP lossless, APNG RGBA).
    Lossless,
    /// WebP lossy quality 0–100, or WebM's (VP9 crf = 63 − 0.63 × quality).
    Quality(u8),
    /// APNG or GIF with a clip palette of this many colours.
    Colours(u16),
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Setting::Lossless => write!(f, "lossless"),
            Setting::Quality(q) => write!(f, "lossy quality {q}"),
            Setting::Colours(n) => write!(f, "{n} colours"),
        }
    }
}

/// What the fit chose.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    pub bytes: Vec<u8>,
    pub setting: Setting,
    /// The WebP quality (None: lossless, or not WebP).
    pub quality: Option<u8>,
    pub fps: f64,
    pub side: u32,
    pub frames: usize,
    /// Each encode tried: (fps, setting, bytes).
    pub tried: Vec<(f64, Setting, usize)>,
    /// What the user should know (a loop that jumps).
    pub warnings: Vec<String>,
}

/// Lossy qualities below this are tried only at the lowest frame rate.
pub const QUALITY_FLOOR: u8 = 30;

/// The palette sizes an APNG or GIF fit steps through, best first (below
/// 32 only at the lowest frame rate, as for WebP's quality floor).
pub const PALETTE_STEPS: [u16; 12] = [255, 224, 192, 160, 128, 96, 64, 48, 32, 24, 16, 8];
const PALETTE_FLOOR: u16 = 32;

/// Encodes `frames` with `setting` in the preset's format, in memory (a
/// GIF through a private temporary, as its encoder writes files).
fn encode(format: &str, target: &Path, clip: &ClipInfo, frames: &[RgbaImage], setting: Setting) -> Result<Vec<u8>> {
    crate::cancel::check()?;
    let lossy = ClipInfo {
        quality: match setting {
            Setting::Quality(q) => Some(f32::from(q)),
            _ => None,
        },
        ..clip.clone()
    };
    match (format, setting) {
        ("webm", _) => crate::encode::webm::encode_frames(target, &lossy, frames),
        ("apng", Setting::Colours(n)) => {
            crate::encode::apng::encode_fitted(target, clip, frames, crate::encode::apng::Level::Palette(n))
        }
        ("apng", _) => crate::encode::apng::encode_fitted(target, clip, frames, crate::encode::apng::Level::Lossless),
        (_, s) => {
            use crate::encode::FrameSink;
            let n = match s {
                Setting::Colours(n) => n,
                _ => 255,
            };
            let dir = tempfile::Builder::new()
                .prefix(".mien-fit-")
                .tempdir()
                .map_err(|e| Error::io(std::env::temp_dir(), "cannot make a temporary folder", e))?;
            let file = dir.path().join("fit.gif");
            let samples: Vec<&RgbaImage> = crate::encode::gif::palette_frames(frames.len())
                .into_iter()
                .map(|i| &frames[i])
                .collect();
            let palette = crate::encode::gif::clip_palette_of(&samples, n);
            let has_alpha = frames.iter().any(crate::encode::gif::has_transparency);
            // A platform's frame-rate cap counts stored frames: none may be
            // a short clearing one.
            let mut sink =
                Box::new(crate::encode::gif::GifSink::create(&file, clip, palette, has_alpha)?.frames_as_rendered());
            sink.push(frames.to_vec())?;
            sink.finish()?;
            crate::input::read_bytes(&file, "the fitted GIF", u64::MAX, "")
        }
    }
}

/// The best encoding of `frames` within `budget` bytes: lossless if it
/// fits (WebP, APNG), else the best lossy setting that does — a binary
/// search over palette sizes (APNG, GIF), a predictive one over levels
/// (WebM, WebP: `level_search`), since the file grows with the setting.
/// `lowest`: the last frame rate, where settings below the floors are tried.
fn best_setting(
    format: &str,
    target: &Path,
    clip: &ClipInfo,
    frames: &[RgbaImage],
    budget: u64,
    lowest: bool,
    tried: &mut Vec<(f64, Setting, usize)>,
) -> Result<Option<(Vec<u8>, Setting)>> {
    match format {
        "webm" => return crf_search(target, clip, frames, budget, lowest, tried),
        "webp" => return webp_search(target, clip, frames, budget, lowest, tried),
        _ => {}
    }
    let fps = clip.fps.get();
    // A setting tried at a higher frame rate predicts its size here (a
    // file grows about with its frame count); one predicted well over the
    // budget is not tried again.
    let hopeless = |s: Setting, tried: &[(f64, Setting, usize)]| {
        tried
            .iter()
            .filter(|(f, t, _)| *t == s && *f > fps)
            .any(|(f, _, b)| *b as f64 * fps / f > budget as f64 * 1.25)
    };
    let mut attempt = |s: Setting| -> Result<Option<Vec<u8>>> {
        if hopeless(s, tried) {
            return Ok(None);
        }
        let bytes = encode(format, target, clip, frames, s)?;
        tried.push((fps, s, bytes.len()));
        Ok(Some(bytes))
    };
    let fits = |b: &Option<Vec<u8>>| b.as_ref().is_some_and(|b| b.len() as u64 <= budget);
    // Best first.
    let ladder: Vec<Setting> = PALETTE_STEPS
        .iter()
        .filter(|&&n| lowest || n >= PALETTE_FLOOR)
        .map(|&n| Setting::Colours(n))
        .collect();
    if format == "apng" {
        let lossless = attempt(Setting::Lossless)?;
        if fits(&lossless) {
            return Ok(lossless.map(|b| (b, Setting::Lossless)));
        }
    }
    // The best rung first (a small sticker often fits at once), then the
    // first rung that fits, by binary search over the rest.
    let top = attempt(ladder[0])?;
    if fits(&top) {
        return Ok(top.map(|b| (b, ladder[0])));
    }
    // Then the worst allowed: if even that is over, this frame rate is
    // out, two encodings spent rather than a whole search.
    let last = ladder.len() - 1;
    let floor = attempt(ladder[last])?;
    if !fits(&floor) {
        return Ok(None);
    }
    let (mut lo, mut hi, mut best) = (1usize, last, floor.map(|b| (b, ladder[last])));
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let bytes = attempt(ladder[mid])?;
        if fits(&bytes) {
            best = bytes.map(|b| (b, ladder[mid]));
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    Ok(best)
}

/// A lossy format's levels, 0 the best (largest file) to `worst`: VP9's
/// crf, or 100 − WebP's quality.
struct Levels<'a> {
    worst: i32,
    setting: &'a (dyn Fn(i32) -> Setting + Sync),
    level: &'a dyn Fn(Setting) -> Option<i32>,
    encode: &'a (dyn Fn(i32) -> Result<Trial> + Sync),
}

/// What coding a level gave: its file, or only its size (an estimate).
struct Trial {
    size: usize,
    bytes: Option<Vec<u8>>,
}

impl From<Vec<u8>> for Trial {
    fn from(bytes: Vec<u8>) -> Trial {
        Trial {
            size: bytes.len(),
            bytes: Some(bytes),
        }
    }
}

/// The level at which a file's size meets `goal` (a log size), predicted
/// from known (x, log size) points, x = log(level + 1): a file's size
/// falls with the level about as a power law, so log size is close to a
/// line in x. The points that bracket the goal are used, else the nearest
/// two; one point alone gets a typical slope.
fn predict(points: &[(f64, f64)], goal: f64) -> f64 {
    let x = match points.len() {
        0 => 0.0,
        1 => points[0].0 + (points[0].1 - goal) / 0.9,
        _ => {
            let i = points
                .iter()
                .position(|p| p.1 <= goal)
                .unwrap_or(points.len() - 1)
                .max(1);
            let (a, b) = (points[i - 1], points[i]);
            let slope = ((b.1 - a.1) / (b.0 - a.0)).min(-0.05);
            a.0 + (goal - a.1) / slope
        }
    };
    x.exp() - 1.0
}

/// The best level (lowest) within `budget`. Each round predicts the level
/// that meets the budget from the sizes known so far ([`predict`]; sizes
/// from higher frame rates, scaled by frame count, help the first guess)
/// and encodes it and its better neighbour side by side on two threads,
/// until the best fitting level is pinned (a fitting level whose better
/// neighbour is over, or level 0) or `rounds` have run. 1–3 rounds, where
/// a binary search over 64 levels takes 6 encodings one after another. `b`: what is known
/// already (WebP's first rounds, [`webp_search`]).
fn level_search(
    levels: &Levels,
    budget: u64,
    fps: f64,
    tried: &mut Vec<(f64, Setting, usize)>,
    mut b: Bracket,
    rounds: usize,
) -> Result<Option<(Vec<u8>, Setting)>> {
    let worst = levels.worst;
    let goal = (budget as f64 * 0.97).ln();
    let x = |c: f64| (c + 1.0).ln();
    for _ in 0..rounds {
        if b.pinned() || b.over >= worst {
            break;
        }
        // Predict from the known points at this rate, else from those at
        // higher rates.
        let mut points: Vec<(f64, f64)> = b.sizes.iter().map(|(&c, &b)| (x(c as f64), (b as f64).ln())).collect();
        if points.is_empty() {
            points = tried
                .iter()
                .filter(|(f, _, _)| *f > fps)
                .filter_map(|(f, s, b)| (levels.level)(*s).map(|c| (x(c as f64), (*b as f64 * fps / f).ln())))
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            points.dedup_by(|a, b| a.0 == b.0);
        }
        let round: Vec<i32> = if points.is_empty() {
            // First round: the best level (a small clip often fits at
            // once) and one well apart.
            vec![0, 12.min(worst)]
        } else {
            let guess = predict(&points, goal);
            let c = (guess.ceil().clamp(-1.0, 1000.0) as i32).clamp(b.over + 1, b.fit.min(worst));
            // The predicted level and its better neighbour: if the one
            // fits and the other is over, that is the answer. While the
            // bracket is wide, the neighbour is its middle instead, so
            // that a poor prediction (WebP's curve flattens at low
            // quality) still halves it, unless a known level is near.
            let mid = b.over + (b.fit.min(worst + 1) - b.over) / 2;
            let near = b.sizes.keys().any(|&k| (k - c).abs() <= 2);
            let second = if b.fit.min(worst + 1) - b.over > 4 && mid != c && !near {
                mid
            } else {
                c - 1
            };
            // When the best fitting level is the one predicted, the two
            // better ones (the better neighbour over pins it).
            [c, second, c + 1, c - 1, b.fit - 1, b.fit - 2]
                .into_iter()
                .filter(|&x| x > b.over && x < b.fit && x <= worst && !b.sizes.contains_key(&x))
                .fold(Vec::new(), |mut v, x| {
                    if v.len() < 2 && !v.contains(&x) {
                        v.push(x);
                    }
                    v
                })
        };
        if round.is_empty() {
            break;
        }
        b.run(levels, &round, budget, fps, tried)?;
    }
    if b.over >= worst {
        // Even the worst allowed is over: this frame rate is out.
        return Ok(None);
    }
    Ok(b.best.map(|(c, bytes)| (bytes, (levels.setting)(c))))
}

/// What a search knows: each level's size, the best fitting level so far
/// and its bytes, and the bracket: the answer is in over+1 ..= fit.
struct Bracket {
    sizes: std::collections::BTreeMap<i32, usize>,
    best: Option<(i32, Vec<u8>)>,
    over: i32,
    fit: i32,
}

impl Bracket {
    fn new(worst: i32) -> Bracket {
        Bracket {
            sizes: Default::default(),
            best: None,
            over: -1,
            fit: worst + 1,
        }
    }

    /// The answer is known: a fitting level whose better one is over.
    fn pinned(&self) -> bool {
        self.fit == self.over + 1
    }

    /// Encodes `round`'s levels side by side and learns their sizes.
    fn run(
        &mut self,
        levels: &Levels,
        round: &[i32],
        budget: u64,
        fps: f64,
        tried: &mut Vec<(f64, Setting, usize)>,
    ) -> Result<()> {
        let encoded: Vec<Result<Trial>> = round.par_iter().map(|&l| (levels.encode)(l)).collect();
        for (&l, trial) in round.iter().zip(encoded) {
            let trial = trial?;
            tried.push((fps, (levels.setting)(l), trial.size));
            self.learn(l, trial.size, trial.bytes, budget);
        }
        Ok(())
    }

    /// Learns level `l`'s size, and its file if it is the best that fits
    /// (an estimate's level becomes the best with no file).
    fn learn(&mut self, l: i32, size: usize, bytes: Option<Vec<u8>>, budget: u64) {
        self.sizes.insert(l, size);
        if size as u64 <= budget {
            if l < self.fit {
                self.fit = l;
                self.best = bytes.map(|b| (l, b));
            }
        } else {
            self.over = self.over.max(l);
        }
    }
}

/// WebM's fit: the lowest VP9 crf within the budget.
fn crf_search(
    target: &Path,
    clip: &ClipInfo,
    frames: &[RgbaImage],
    budget: u64,
    lowest: bool,
    tried: &mut Vec<(f64, Setting, usize)>,
) -> Result<Option<(Vec<u8>, Setting)>> {
    use crate::encode::webm::{crf_of, quality_of};
    let setting = |c: i32| Setting::Quality(quality_of(c as u8));
    let levels = Levels {
        worst: if lowest {
            63
        } else {
            crf_of(f32::from(QUALITY_FLOOR)) as i32
        },
        setting: &setting,
        level: &|s| match s {
            Setting::Quality(q) => Some(crf_of(f32::from(q)) as i32),
            _ => None,
        },
        encode: &|c| Ok(encode("webm", target, clip, frames, setting(c))?.into()),
    };
    level_search(
        &levels,
        budget,
        clip.fps.get(),
        tried,
        Bracket::new(levels.worst),
        FULL_ROUNDS,
    )
}

/// WebP's fit: the highest lossy quality within the budget, or lossless
/// when quality 100 fits and lossless does too (lossless costs about six
/// lossy encodings, and is hardly ever under 0.86 × quality 100's size).
///
/// A file's size is the sum of its frames' ([`crate::encode::webp::Fitting`]),
/// so a clip of [`SAMPLED_FROM`] stored frames or more is first fitted by
/// estimates from every [`SAMPLE_EVERY`]th frame (scaled by a ratio of
/// whole files to estimates, 1 at first); that level and a neighbour are
/// the whole file's first round, which pins the answer unless the ratio was
/// off; then [`level_search`] goes on from the levels known.
fn webp_search(
    target: &Path,
    clip: &ClipInfo,
    frames: &[RgbaImage],
    budget: u64,
    lowest: bool,
    tried: &mut Vec<(f64, Setting, usize)>,
) -> Result<Option<(Vec<u8>, Setting)>> {
    let fps = clip.fps.get();
    let fitting = crate::encode::webp::Fitting::new(target, clip, frames)?;
    let quality = |l: i32| (100 - l) as f32;
    let setting = |l: i32| Setting::Quality((100 - l) as u8);
    let level = |s: Setting| match s {
        Setting::Quality(q) => Some(100 - q as i32),
        _ => None,
    };
    let worst = if lowest { 100 } else { 100 - QUALITY_FLOOR as i32 };
    let levels = Levels {
        worst,
        setting: &setting,
        level: &level,
        encode: &|l| Ok(fitting.encode(Some(quality(l)))?.into()),
    };
    let mut b = Bracket::new(worst);
    if frames.windows(2).filter(|w| w[0] != w[1]).count() + 1 >= SAMPLED_FROM {
        // The estimates fitted into the budget, scaled by `ratio`,
        // starting from those known: log sizes by level.
        let mut curve: std::collections::BTreeMap<i32, f64> = Default::default();
        let sample_search = |ratio: f64, curve: &mut std::collections::BTreeMap<i32, f64>| -> Result<()> {
            let sampled = Levels {
                worst,
                setting: &setting,
                level: &level,
                encode: &|l| {
                    Ok(Trial {
                        size: (fitting.estimate(quality(l), SAMPLE_EVERY)? as f64 * ratio) as usize,
                        bytes: None,
                    })
                },
            };
            let mut known = Bracket::new(worst);
            for (&l, &ln) in curve.iter() {
                known.learn(l, (ln.exp() * ratio) as usize, None, budget);
            }
            let mut sample_tried = Vec::new();
            level_search(&sampled, budget, fps, &mut sample_tried, known, SAMPLE_ROUNDS)?;
            for (_, s, n) in sample_tried {
                if let Some(l) = level(s) {
                    curve.insert(l, (n as f64 / ratio).ln());
                }
            }
            Ok(())
        };
        sample_search(1.0, &mut curve)?;
        let mut ratio = 1.0;
        // Rounds guided by the estimates × the ratio (measured on the
        // levels encoded last; when that is more than 3 % off, the
        // estimates are searched again): the first level predicted to fit,
        // and a neighbour: the next worse one if that level is predicted
        // within 1.5 % of the budget (it may be over), else the better one
        // (which may fit); once the best fitting level is the one
        // predicted, the two better ones.
        for _ in 0..3 {
            if b.pinned() || b.over >= worst {
                break;
            }
            let estimate = |l: i32| (log_interpolate(&curve, l)).exp() * ratio;
            let c = ((b.over + 1)..=b.fit.min(worst))
                .find(|&l| estimate(l) <= budget as f64)
                .unwrap_or(worst);
            let pair = if c >= b.fit {
                [b.fit - 1, b.fit - 2]
            } else if estimate(c) > budget as f64 * 0.985 {
                [c, c + 1]
            } else {
                [c - 1, c]
            };
            let round: Vec<i32> = pair
                .into_iter()
                .filter(|&l| l > b.over && l < b.fit && l <= worst && !b.sizes.contains_key(&l))
                .collect();
            if round.is_empty() {
                break;
            }
            b.run(&levels, &round, budget, fps, tried)?;
            let measured: Vec<f64> = round
                .iter()
                .map(|&l| b.sizes[&l] as f64 / log_interpolate(&curve, l).exp())
                .collect();
            let was = ratio;
            ratio = measured.iter().sum::<f64>() / measured.len() as f64;
            if (ratio / was - 1.0).abs() > 0.03 && !b.pinned() {
                // Far off: the estimates near the budget again.
                sample_search(ratio, &mut curve)?;
            }
        }
    } else {
        b.run(&levels, &[0], budget, fps, tried)?;
    }
    if b.fit == 0 {
        let lossless = fitting.encode(None)?;
        tried.push((fps, Setting::Lossless, lossless.len()));
        if lossless.len() as u64 <= budget {
            return Ok(Some((lossless, Setting::Lossless)));
        }
    }
    level_search(&levels, budget, fps, tried, b, FULL_ROUNDS)
}

/// Rounds of a search that pins the answer.
const FULL_ROUNDS: usize = 6;

/// Rounds of estimates before a WebP's first whole file: enough to bracket
/// the budget between four levels, not to pin it.
const SAMPLE_ROUNDS: usize = 2;

/// Clips that store this many frames or more are fitted by estimates first.
const SAMPLED_FROM: usize = 12;

/// The estimates code the first stored frame and every this many after.
const SAMPLE_EVERY: usize = 4;

/// The log size at `l` from a curve of log sizes by level: interpolated
/// between the nearest known levels, or extrapolated from the two nearest
/// on one side.
fn log_interpolate(curve: &std::collections::BTreeMap<i32, f64>, l: i32) -> f64 {
    let below: Vec<(i32, f64)> = curve.range(..=l).rev().take(2).map(|(&k, &v)| (k, v)).collect();
    let above: Vec<(i32, f64)> = curve.range(l..).take(2).map(|(&k, &v)| (k, v)).collect();
    let line = |(a, va): (i32, f64), (b, vb): (i32, f64)| {
        if a == b {
            va
        } else {
            va + (vb - va) * (l - a) as f64 / (b - a) as f64
        }
    };
    match (below.first(), above.first()) {
        (Some(&a), Some(&b)) => line(a, b),
        (Some(&a), None) => below.get(1).map_or(a.1, |&z| line(z, a)),
        (None, Some(&b)) => above.get(1).map_or(b.1, |&z| line(b, z)),
        (None, None) => f64::INFINITY,
    }
}

/// Renders `tl` (already at the preset's size) at each frame rate the
/// preset allows and fits it into the budget.
pub fn fit(
    preset: &Preset,
    tl: &Timeline,
    profiles: &Profiles,
    reload: &dyn Fn(f64) -> Result<Timeline>,
) -> Result<Fitted> {
    let rates = preset.frame_rates(tl.fps().get(), tl.duration());
    let mut tried = Vec::new();
    // One face for every rate: the size is the preset's throughout.
    let subject = crate::render::load_subject(tl)?;
    let warnings: Vec<String> = crate::render::jump_warning(
        tl,
        &subject,
        profiles,
        &crate::render::frame_faps(tl),
        "stickers always loop: end on the expression the clip starts with",
    )
    .into_iter()
    .collect();
    for (k, &fps) in rates.iter().enumerate() {
        let at = if fps == tl.fps().get() {
            None
        } else {
            Some(reload(fps)?)
        };
        let t = at.as_ref().unwrap_or(tl);
        let frames = frames_of(&subject, t, profiles)?;
        let (w, h) = frames[0].dimensions();
        let clip = ClipInfo {
            width: w,
            height: h,
            frames: frames.len(),
            fps: t.fps(),
            repeat: match preset.plays(t.duration()) {
                None => t.repeat(),
                Some(1) => crate::clip::Repeat::Once,
                Some(n) => crate::clip::Repeat::Times(n - 1),
            },
            quality: None,
        };
        // The lowest rate may go below the floors: a blurrier sticker
        // beats none.
        let lowest = k + 1 == rates.len();
        let found = best_setting(
            &preset.format,
            t.output(),
            &clip,
            &frames,
            preset.bytes_max,
            lowest,
            &mut tried,
        )?;
        if let Some((bytes, setting)) = found {
            return Ok(Fitted {
                bytes,
                setting,
                quality: match setting {
                    Setting::Quality(q) => Some(q),
                    _ => None,
                },
                fps: t.fps().get(),
                side: w,
                frames: frames.len(),
                tried,
                warnings,
            });
        }
    }
    let smallest = tried.iter().map(|t| t.2).min().unwrap_or(0);
    Err(Error::bad(
        Place::new(tl.file(), ""),
        format!(
            "no encoding fits the {} preset's {} bytes: tried {} (fps, setting, bytes), the smallest {smallest} bytes",
            preset.name,
            preset.bytes_max,
            tried
                .iter()
                .map(|(f, s, b)| format!("{f} fps {s} {b}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        "shorten the clip, or hold expressions longer (held frames cost nothing)",
    ))
}

/// Every frame of `tl`, rendered in parallel (the fit needs them all).
pub fn render_frames(tl: &Timeline, profiles: &Profiles) -> Result<Vec<RgbaImage>> {
    frames_of(&crate::render::load_subject(tl)?, tl, profiles)
}

/// Every frame of `tl` drawn from `subject` (loaded for `tl`'s size).
fn frames_of(subject: &crate::Subject, tl: &Timeline, profiles: &Profiles) -> Result<Vec<RgbaImage>> {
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
        "wink" => "😉",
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

/// A generated timeline's first lines: its face, its points and (if any)
/// its rigid regions.
pub fn face_lines(face: &Path, landmarks: &Path, rigid: Option<&Path>) -> String {
    let lm = if crate::face::finder::is_auto(landmarks) {
        crate::face::finder::AUTO.to_string()
    } else {
        landmarks.to_string_lossy().into_owned()
    };
    let mut head = format!("face = {:?}\nlandmarks = {lm:?}\n", face.to_string_lossy());
    if let Some(r) = rigid {
        head += &format!("rigid = {:?}\n", r.to_string_lossy());
    }
    head
}

/// The order in which a pack fills a set of fixed size (LINE's 8, 16 or
/// 24) from the built-in expressions: the ones people send most first.
pub const SET_ORDER: [&str; 15] = [
    "smile",
    "laugh",
    "wink",
    "kiss",
    "surprise",
    "sadness",
    "angry",
    "happiness",
    "blink",
    "sleepy",
    "annoyed",
    "fear",
    "disgust",
    "sinister-smile",
    "neutral",
];

/// How far a sticker's loop eases its expression back at its softest
/// (the "breath" between two peaks).
pub const BREATH: f32 = 0.8;

/// The timeline of one expression's sticker: it opens on the expression
/// (the still a chat shows), breathes (eases back to [`BREATH`] of it and
/// returns), and ends on it again, so the loop's end meets its start.
/// `neutral` blinks instead.
pub fn expression_timeline(face: &Path, landmarks: &Path, rigid: Option<&Path>, expression: &str) -> String {
    let head = face_lines(face, landmarks, rigid);
    if expression == "neutral" {
        return format!(
            "{head}fps = 25\nduration = 2.0\nloop = true\n\
             [[keys]]\nat = 0.0\nexpression = \"neutral\"\n\
             [[keys]]\nat = 0.9\nexpression = \"neutral\"\n\
             [[keys]]\nat = 1.02\nexpression = \"blink\"\nease = \"quad-in\"\n\
             [[keys]]\nat = 1.22\nexpression = \"neutral\"\nease = \"quad-out\"\n"
        );
    }
    let peak = format!("expression = {expression:?}");
    loop_timeline(&head, &peak, &format!("{peak}\namount = {BREATH}"))
}

/// A sticker's 2 s loop as timeline text: `head` (its face and points),
/// then the pose that `peak` writes (a key's lines after `at`), held, eased
/// to `breath` and back, and held to the end: the first frame and the last
/// show the peak.
pub fn loop_timeline(head: &str, peak: &str, breath: &str) -> String {
    format!(
        "{head}fps = 25\nduration = 2.0\nloop = true\n\
         [[keys]]\nat = 0.0\n{peak}\n\
         [[keys]]\nat = 0.5\n{peak}\n\
         [[keys]]\nat = 1.1\n{breath}\nease = \"sine-in-out\"\n\
         [[keys]]\nat = 1.7\n{peak}\nease = \"sine-in-out\"\n"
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
    /// APNG and GIF: the palette's size (None: lossless or WebP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colours: Option<u16>,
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
    /// LINE's main and tab images.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub main: Option<PackEntry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tab: Option<PackEntry>,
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
        f.setting,
        f.fps,
        f.frames,
        f.bytes.len()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A size curve like libwebp's: flat at the top, a step, then a power
    /// law with a wobble.
    fn size_at(l: i32) -> usize {
        let base = 1.0e6 * ((l as f64) + 1.0).powf(-0.45);
        let step = if l >= 4 { 0.86 } else { 1.0 - 0.01 * l as f64 };
        (base * step * (1.0 + 0.003 * (l as f64 * 1.7).sin())) as usize
    }

    #[test]
    fn the_level_search_finds_the_best_fitting_level_for_any_budget() {
        let setting = |l: i32| Setting::Quality((100 - l) as u8);
        let level = |s: Setting| match s {
            Setting::Quality(q) => Some(100 - q as i32),
            _ => None,
        };
        let levels = Levels {
            worst: 60,
            setting: &setting,
            level: &level,
            encode: &|l| Ok(vec![0; size_at(l)].into()),
        };
        assert!(
            (0..60).all(|l| size_at(l + 1) < size_at(l)),
            "sizes fall with the level"
        );
        let mut rounds = Vec::new();
        for budget in (150_000..1_100_000).step_by(7_919) {
            let mut tried = Vec::new();
            let found = level_search(&levels, budget, 25.0, &mut tried, Bracket::new(60), FULL_ROUNDS).unwrap();
            let truth = (0..=60).find(|&l| size_at(l) as u64 <= budget);
            assert_eq!(found.as_ref().and_then(|f| level(f.1)), truth, "budget {budget}");
            if let Some((bytes, _)) = found {
                assert_eq!(bytes.len(), size_at(truth.unwrap()));
            }
            rounds.push(tried.len());
        }
        let mean = rounds.iter().sum::<usize>() as f64 / rounds.len() as f64;
        assert!(mean <= 6.0, "{mean} encodings on average");
    }

    #[test]
    fn a_curve_between_known_levels_is_interpolated_and_beyond_them_extrapolated() {
        let curve: std::collections::BTreeMap<i32, f64> = [(0, 10.0), (4, 8.0), (6, 7.0)].into_iter().collect();
        assert_eq!(log_interpolate(&curve, 2), 9.0);
        assert_eq!(log_interpolate(&curve, 4), 8.0);
        assert_eq!(log_interpolate(&curve, 8), 6.0);
        assert_eq!(log_interpolate(&curve, -2), 11.0);
        assert_eq!(log_interpolate(&Default::default(), 3), f64::INFINITY);
    }
}
