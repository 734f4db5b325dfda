//! Lip-sync files from real tools → timed mouth cues.
//!
//! Readers, chosen by content first and extension second:
//! - Rhubarb Lip Sync TSV (`seconds<TAB>shape` per line; each shape holds to
//!   the next line, the last line marks the end), JSON (`mouthCues` with
//!   `start`, `end`, `value`) and XML (`<mouthCue start end>shape</mouthCue>`).
//! - Moho switch `.dat` (`MohoSwitch1`, then `<frame> <shape>` with 1-based
//!   frames at a frame rate, default 24): Papagayo, Papagayo-NG, Rhubarb.
//! - A plain script typed by hand: `time shape` per line, `#` comments, times
//!   in seconds (`0.40`) or `mm:ss.cc` (`01:02.50`).
//!
//! Shapes are Rhubarb's letters A–H and X, Preston Blair's names (AI, E, O,
//! U, etc, L, WQ, MBP, FV, rest) or mien's visemes (mm, eh, ah, oh, rest);
//! `profiles/lipsync.toml` maps the first two onto blends of mien's visemes.
//! A file whose shapes are all single letters from A–H and X is read as
//! Rhubarb's; otherwise names are Preston Blair's or mien's.

use std::path::Path;

use crate::clip::Seconds;
use crate::error::{Error, Place, Result};
use crate::motion::cue::{LAST_VISEME, VisemeCue};
use crate::motion::fap::FapVector;
use crate::motion::profile::Profiles;

/// Default frame rate of Moho `.dat` files (Papagayo's and Rhubarb's default).
pub const DAT_FPS: f64 = 24.0;

/// Which tool's file it was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    RhubarbTsv,
    RhubarbJson,
    RhubarbXml,
    Moho,
    Script,
}

/// One cue as written: a shape from `at` to `end` (seconds), and its line.
#[derive(Debug, Clone, PartialEq)]
pub struct RawCue {
    pub at: Seconds,
    pub end: Seconds,
    pub shape: String,
    /// Where it is written: `line 4`, or `mouthCues[2]` in JSON.
    pub place: String,
}

/// The shape vocabulary a file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeSet {
    Rhubarb,
    PrestonBlair,
    Mien,
}

/// The place of line `line` (0: the whole file).
fn at_line(line: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!("line {line}")
    }
}

/// `0.40`, `12`, or `mm:ss.cc` → seconds.
fn parse_time(s: &str) -> Option<Seconds> {
    let t = match s.split_once(':') {
        Some((m, rest)) => {
            m.parse::<u32>().ok()? as f64 * 60.0 + rest.parse::<f64>().ok().filter(|s| (0.0..60.0).contains(s))?
        }
        None => s.parse::<f64>().ok()?,
    };
    (t.is_finite() && t >= 0.0).then_some(t)
}

/// Reads a lip-sync file's cues as written.
pub fn read(file: &Path, text: &str, dat_fps: f64) -> Result<(Kind, Vec<RawCue>)> {
    let head = text.trim_start_matches('\u{feff}').trim_start();
    let ext = file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let kind = if head.starts_with("MohoSwitch1") {
        Kind::Moho
    } else if head.starts_with('<') {
        Kind::RhubarbXml
    } else if head.starts_with('{') {
        Kind::RhubarbJson
    } else {
        match ext.as_deref() {
            Some("dat") => Kind::Moho,
            Some("xml") => Kind::RhubarbXml,
            Some("json") => Kind::RhubarbJson,
            _ if text.lines().any(|l| l.contains('\t')) => Kind::RhubarbTsv,
            _ => Kind::Script,
        }
    };
    let cues = match kind {
        Kind::RhubarbTsv | Kind::Script => read_lines(file, text)?,
        Kind::Moho => read_moho(file, text, dat_fps)?,
        Kind::RhubarbJson => read_json(file, text)?,
        Kind::RhubarbXml => read_xml(file, text)?,
    };
    if cues.is_empty() {
        return Err(Error::bad_at(
            file,
            at_line(0),
            "holds no mouth cues",
            "see the formats in docs/lipsync.md",
        ));
    }
    for w in cues.windows(2) {
        if w[1].at < w[0].at {
            return Err(Error::bad(
                Place::new(file, w[1].place.clone()),
                format!("cue at {} s comes before the one above it ({} s)", w[1].at, w[0].at),
                "cues go in time order",
            ));
        }
    }
    Ok((kind, cues))
}

/// `time shape` lines (Rhubarb TSV and hand-written scripts): each shape
/// holds until the next line; the last line ends the previous cue (Rhubarb
/// writes a closing X there) and lasts [`LAST_VISEME`].
fn read_lines(file: &Path, text: &str) -> Result<Vec<RawCue>> {
    let mut marks: Vec<(Seconds, String, usize)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(t), Some(shape), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(Error::bad_at(
                file,
                at_line(i + 1),
                format!("expected `time shape`, found {}", crate::error::quote(line)),
                "e.g. `0.40 oh` or `0.40<TAB>D`",
            ));
        };
        let at = parse_time(t).ok_or_else(|| {
            Error::bad_at(
                file,
                at_line(i + 1),
                format!("{} is not a time", crate::error::quote(t)),
                "write seconds (0.40) or minutes:seconds (01:02.50)",
            )
        })?;
        marks.push((at, shape.to_string(), i + 1));
    }
    Ok(marks_to_cues(marks, LAST_VISEME))
}

/// Switch marks (time, shape, line) → cues that hold to the next mark; the
/// last lasts `last` seconds.
fn marks_to_cues(marks: Vec<(Seconds, String, usize)>, last: Seconds) -> Vec<RawCue> {
    let ends: Vec<Seconds> = (0..marks.len())
        .map(|k| marks.get(k + 1).map_or(marks[k].0 + last, |n| n.0.max(marks[k].0)))
        .collect();
    marks
        .into_iter()
        .zip(ends)
        .map(|((at, shape, line), end)| RawCue {
            at,
            end,
            shape,
            place: format!("line {line}"),
        })
        .collect()
}

/// Moho switch data: 1-based frames at `fps`.
fn read_moho(file: &Path, text: &str, fps: f64) -> Result<Vec<RawCue>> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    match lines.next() {
        Some((_, l)) if l.trim().trim_start_matches('\u{feff}') == "MohoSwitch1" => {}
        Some((i, l)) => {
            return Err(Error::bad_at(
                file,
                at_line(i + 1),
                format!("expected `MohoSwitch1`, found {}", crate::error::quote(l.trim())),
                "a Moho switch file starts with MohoSwitch1",
            ));
        }
        None => return Err(Error::bad_at(file, at_line(0), "is empty", "")),
    }
    let mut marks: Vec<(Seconds, String, usize)> = Vec::new();
    for (i, l) in lines {
        let mut parts = l.split_whitespace();
        let (Some(f), Some(shape), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err(Error::bad_at(
                file,
                at_line(i + 1),
                format!("expected `frame shape`, found {}", crate::error::quote(l.trim())),
                "e.g. `12 AI`",
            ));
        };
        let frame: u64 = f.parse().ok().filter(|&f| f >= 1).ok_or_else(|| {
            Error::bad_at(
                file,
                at_line(i + 1),
                format!("{} is not a frame number (1, 2, 3 …)", crate::error::quote(f)),
                "Moho frames count from 1",
            )
        })?;
        marks.push(((frame - 1) as f64 / fps, shape.to_string(), i + 1));
    }
    Ok(marks_to_cues(marks, 1.0 / fps))
}

#[derive(serde::Deserialize)]
struct RhubarbJson {
    #[serde(rename = "mouthCues")]
    mouth_cues: Vec<JsonCue>,
}

#[derive(serde::Deserialize)]
struct JsonCue {
    start: f64,
    end: f64,
    value: String,
}

fn check_span(file: &Path, place: &str, at: f64, end: f64) -> Result<()> {
    if at.is_finite() && end.is_finite() && at >= 0.0 && end >= at {
        Ok(())
    } else {
        Err(Error::bad(
            Place::new(file, place),
            format!("cue from {at} to {end} s is not a time span"),
            "start ≥ 0 and end ≥ start",
        ))
    }
}

fn read_json(file: &Path, text: &str) -> Result<Vec<RawCue>> {
    let raw: RhubarbJson = crate::input::parse_json(text, file)?;
    let mut cues = Vec::new();
    for (k, c) in raw.mouth_cues.into_iter().enumerate() {
        let place = format!("mouthCues[{k}]");
        check_span(file, &place, c.start, c.end)?;
        cues.push(RawCue {
            at: c.start,
            end: c.end,
            shape: c.value,
            place,
        });
    }
    Ok(cues)
}

fn read_xml(file: &Path, text: &str) -> Result<Vec<RawCue>> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    // Positions are bytes, not always on a character boundary (a BOM).
    let line_of = |pos: u64| {
        text.as_bytes()[..(pos as usize).min(text.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    };
    let mut cues = Vec::new();
    let mut open: Option<(f64, f64, usize)> = None;
    loop {
        let pos = reader.buffer_position();
        let ev = reader.read_event().map_err(|e| {
            Error::bad_at(
                file,
                at_line(line_of(reader.error_position())),
                format!("not well-formed XML: {e}"),
                "is the file cut short?",
            )
        })?;
        match ev {
            Event::Start(e) if e.name().as_ref() == "mouthCue" => {
                let line = line_of(pos);
                let attr = |name: &str| -> Result<f64> {
                    let a = e.try_get_attribute(name).ok().flatten().ok_or_else(|| {
                        Error::bad_at(
                            file,
                            at_line(line),
                            format!("mouthCue without `{name}`"),
                            "write start=\"0.00\" end=\"0.05\"",
                        )
                    })?;
                    a.value.trim().parse::<f64>().map_err(|_| {
                        Error::bad_at(
                            file,
                            at_line(line),
                            format!("{name}={} is not a number", crate::error::quote(&a.value)),
                            "",
                        )
                    })
                };
                let (at, end) = (attr("start")?, attr("end")?);
                check_span(file, &format!("line {line}"), at, end)?;
                open = Some((at, end, line));
            }
            Event::Text(t) => {
                if let Some((at, end, line)) = open.take() {
                    let shape = t.as_ref().trim().to_string();
                    cues.push(RawCue {
                        at,
                        end,
                        shape,
                        place: format!("line {line}"),
                    });
                }
            }
            Event::End(e) if e.name().as_ref() == "mouthCue" => {
                if let Some((_, _, line)) = open.take() {
                    return Err(Error::bad_at(
                        file,
                        at_line(line),
                        "mouthCue without a shape",
                        "e.g. <mouthCue start=\"0.05\" end=\"0.27\">D</mouthCue>",
                    ));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !text.contains("</rhubarbResult>") {
        return Err(Error::bad_at(
            file,
            at_line(text.lines().count()),
            "the file ends before </rhubarbResult> (cut short?)",
            "",
        ));
    }
    Ok(cues)
}

/// mien's own shape names in scripts: the visemes, and rest.
fn is_mien(name: &str) -> bool {
    matches!(name, "mm" | "eh" | "ah" | "oh" | "rest" | "neutral")
}

/// Preston Blair's names as Papagayo writes them.
fn is_preston_blair(name: &str) -> bool {
    matches!(
        name,
        "AI" | "E" | "O" | "U" | "etc" | "L" | "WQ" | "MBP" | "FV" | "rest"
    )
}

fn is_rhubarb(name: &str) -> bool {
    matches!(name, "A" | "B" | "C" | "D" | "E" | "F" | "G" | "H" | "X")
}

/// The vocabulary of `cues` (see the module doc): Rhubarb's own formats use
/// its letters; other files use the set that names most of their shapes
/// (Rhubarb's when every shape is one of its letters), so an unknown name is
/// reported against the set the file is written in.
pub fn shape_set(kind: Kind, cues: &[RawCue]) -> ShapeSet {
    if matches!(kind, Kind::RhubarbJson | Kind::RhubarbXml | Kind::RhubarbTsv)
        || cues.iter().all(|c| is_rhubarb(&c.shape))
    {
        return ShapeSet::Rhubarb;
    }
    let count = |f: fn(&str) -> bool| cues.iter().filter(|c| f(&c.shape)).count();
    if count(is_mien) >= count(is_preston_blair) {
        ShapeSet::Mien
    } else {
        ShapeSet::PrestonBlair
    }
}

/// Resolves the cues to mouth shapes, shifted by `offset` seconds. Rest cues
/// (X, rest) become gaps, where the expression's mouth shows.
pub fn resolve(
    file: &Path,
    kind: Kind,
    cues: &[RawCue],
    profiles: &Profiles,
    offset: Seconds,
) -> Result<Vec<VisemeCue>> {
    let set = shape_set(kind, cues);
    let mut out = Vec::new();
    for c in cues {
        let faps: Option<FapVector> = match set {
            ShapeSet::Mien if matches!(c.shape.as_str(), "rest" | "neutral") => None,
            ShapeSet::Mien => Some(profiles.viseme(&c.shape, Place::new(file, c.place.clone()))?.faps),
            ShapeSet::Rhubarb | ShapeSet::PrestonBlair => {
                let table = if set == ShapeSet::Rhubarb {
                    &profiles.lipsync.rhubarb
                } else {
                    &profiles.lipsync.preston_blair
                };
                match table.get(&c.shape) {
                    Some(shape) => *shape,
                    None => {
                        let what = if set == ShapeSet::Rhubarb {
                            "Rhubarb mouth shape"
                        } else {
                            "Preston Blair mouth shape"
                        };
                        return Err(Error::unknown(
                            Place::new(file, c.place.clone()),
                            what,
                            &c.shape,
                            table.keys().map(String::as_str),
                        ));
                    }
                }
            }
        };
        if let Some(faps) = faps {
            let (at, end) = (c.at + offset, c.end + offset);
            if end > 0.0 {
                out.push(VisemeCue {
                    at: at.max(0.0),
                    end,
                    faps,
                    label: c.shape.clone(),
                });
            }
        }
    }
    Ok(out)
}

/// Reads and resolves a lip-sync file.
pub fn load(
    file: &Path,
    profiles: &Profiles,
    offset: Seconds,
    dat_fps: f64,
    limits: &crate::limits::Limits,
) -> Result<Vec<VisemeCue>> {
    load_within(file, profiles, offset, dat_fps, limits, None)
}

/// [`load`] for a clip at `fps` (when given): a cue the clip could not
/// reach within the frame limit is refused at its line.
pub fn load_within(
    file: &Path,
    profiles: &Profiles,
    offset: Seconds,
    dat_fps: f64,
    limits: &crate::limits::Limits,
    fps: Option<f64>,
) -> Result<Vec<VisemeCue>> {
    let text = crate::input::read_text(file, "the lip-sync file", limits)?;
    let (kind, cues) = read(file, &text, dat_fps)?;
    if let Some(fps) = fps {
        // Starts first: a cue far off is blamed, not the one held up to it.
        for c in &cues {
            limits.check_time(file, &c.place, c.at + offset, fps)?;
        }
        for c in &cues {
            limits.check_time(file, &c.place, c.end + offset, fps)?;
        }
    }
    resolve(file, kind, &cues, profiles, offset)
}
