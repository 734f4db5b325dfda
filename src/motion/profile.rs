//! `profiles/` files → named FAP vectors: expressions (docs/expressions.md), visemes (§4) and
//! the FCAD named states they are written in, plus the rig constants.
//!
//! The files are TOML, meant to be edited by hand. The copies in the repository
//! are compiled in, so mien works from any folder; `--profiles DIR` reads a
//! folder of the same layout instead. Names are resolved here: later stages get
//! plain [`FapVector`]s.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Place, Result};
use crate::face::Side;
use crate::input::parse_toml;
use crate::motion::fap::{Fap, FapVector, Group, is_mouth};
use crate::motion::rig::RigParams;

/// The expressions in the seed's order (docs/expressions.md); `sheet` and `profiles` list them so.
pub const EXPRESSIONS: [&str; 15] = [
    "neutral",
    "angry",
    "annoyed",
    "smile",
    "sadness",
    "happiness",
    "surprise",
    "wink",
    "blink",
    "kiss",
    "laugh",
    "sleepy",
    "sinister-smile",
    "fear",
    "disgust",
];
pub const VISEMES: [&str; 4] = ["mm", "eh", "ah", "oh"];

macro_rules! builtin {
    ($($path:literal),* $(,)?) => {
        &[$(($path, include_str!(concat!("../../profiles/", $path)))),*]
    };
}

/// The repository's `profiles/`, compiled in.
const BUILTIN: &[(&str, &str)] = builtin!(
    "rig.toml",
    "states.toml",
    "lipsync.toml",
    "visemes/mm.toml",
    "visemes/eh.toml",
    "visemes/ah.toml",
    "visemes/oh.toml",
    "expressions/neutral.toml",
    "expressions/angry.toml",
    "expressions/annoyed.toml",
    "expressions/smile.toml",
    "expressions/sadness.toml",
    "expressions/happiness.toml",
    "expressions/surprise.toml",
    "expressions/wink.toml",
    "expressions/blink.toml",
    "expressions/kiss.toml",
    "expressions/laugh.toml",
    "expressions/sleepy.toml",
    "expressions/sinister-smile.toml",
    "expressions/fear.toml",
    "expressions/disgust.toml",
);

/// A named FAP vector with a one-line description.
#[derive(Debug, Clone)]
pub struct Profile {
    pub name: String,
    pub description: String,
    pub faps: FapVector,
}

/// Everything `profiles/` defines, resolved.
#[derive(Debug, Clone)]
pub struct Profiles {
    pub rig: RigParams,
    pub expressions: Vec<Profile>,
    pub visemes: Vec<Profile>,
    pub lipsync: LipsyncMap,
}

/// Lip-sync shapes → mouth FAP vectors (`None`: rest, no cue).
#[derive(Debug, Clone, Default)]
pub struct LipsyncMap {
    pub rhubarb: BTreeMap<String, Option<FapVector>>,
    pub preston_blair: BTreeMap<String, Option<FapVector>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLipsync {
    rhubarb: BTreeMap<String, RawShape>,
    #[serde(rename = "preston-blair")]
    preston_blair: BTreeMap<String, RawShape>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawShape {
    Rest(String),
    Blend(BTreeMap<String, f32>),
}

fn resolve_shape(name: &str, shape: &RawShape, file: &Path, visemes: &[Profile]) -> Result<Option<FapVector>> {
    let place = || Place::new(file, format!("key `{name}`"));
    match shape {
        RawShape::Rest(r) if r == "rest" => Ok(None),
        RawShape::Rest(r) => Err(Error::bad(
            place(),
            format!("{} is not \"rest\" or a blend", crate::error::quote(r)),
            "write e.g. { eh = 0.5 }",
        )),
        RawShape::Blend(parts) => {
            let mut v = FapVector::neutral();
            for (key, w) in parts {
                if let Some(vis) = visemes.iter().find(|p| &p.name == key) {
                    let w = finite(*w, file, &format!("{name}.{key}"))?;
                    for f in Fap::all().filter(|f| is_mouth(*f)) {
                        v.set(f, v.get(f) + w * vis.faps.delta(f));
                    }
                }
            }
            for (key, x) in parts {
                if visemes.iter().any(|p| &p.name == key) {
                    continue;
                }
                let x = finite(*x, file, &format!("{name}.{key}"))?;
                match key.as_str() {
                    "wide" => set_all(&mut v, &faps(&[Group::Wide], None), x),
                    "jaw" => v.set(Fap::OpenJaw, x),
                    other => {
                        let f = Fap::from_name(other).ok_or_else(|| {
                            let known = visemes.iter().map(|p| p.name.as_str()).chain(["wide", "jaw"]);
                            Error::unknown(place(), "part", other, known)
                        })?;
                        v.set(f, x);
                    }
                }
            }
            Ok(Some(v))
        }
    }
}

// --- raw file shapes -------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BrowState {
    raise: f32,
    squeeze: f32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStates {
    brow: BTreeMap<String, BrowState>,
    lids: BTreeMap<String, f32>,
    wide: BTreeMap<String, f32>,
    smile: BTreeMap<String, f32>,
    sneer: BTreeMap<String, f32>,
}

/// A state's name (`"down"`) or a plain value (`0.8`).
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum StateOr {
    Name(String),
    Value(f32),
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    #[serde(default)]
    description: String,
    /// A viseme whose mouth-and-jaw FAPs this profile takes.
    mouth: Option<String>,
    brow: Option<String>,
    brow_left: Option<String>,
    brow_right: Option<String>,
    brow_raise: Option<f32>,
    brow_squeeze: Option<f32>,
    lids: Option<StateOr>,
    lids_left: Option<StateOr>,
    lids_right: Option<StateOr>,
    lids_upper: Option<StateOr>,
    wide: Option<StateOr>,
    smile: Option<StateOr>,
    smile_left: Option<StateOr>,
    smile_right: Option<StateOr>,
    sneer: Option<StateOr>,
    jaw: Option<f32>,
    upper_inner_lip: Option<f32>,
    lower_inner_lip: Option<f32>,
    #[serde(default)]
    set: BTreeMap<String, f32>,
}

struct States {
    raw: RawStates,
}

/// The FAPs of `groups` on `side` (every side for `None`), from the FAP
/// table (docs/faps.md).
fn faps(groups: &[Group], side: Option<Side>) -> Vec<Fap> {
    Fap::all()
        .filter(|f| groups.contains(&f.group()) && (side.is_none() || f.info().side == side))
        .collect()
}

const LEFT: Option<Side> = Some(Side::Left);
const RIGHT: Option<Side> = Some(Side::Right);

impl States {
    fn value(&self, group: &str, v: &StateOr, file: &Path, key: &str) -> Result<f32> {
        let table = match group {
            "lids" => &self.raw.lids,
            "wide" => &self.raw.wide,
            "smile" => &self.raw.smile,
            _ => &self.raw.sneer,
        };
        match v {
            StateOr::Value(x) => finite(*x, file, key),
            StateOr::Name(n) => table.get(n).copied().ok_or_else(|| {
                Error::unknown(
                    Place::new(file, format!("key `{key}`")),
                    &format!("{group} state"),
                    n,
                    table.keys().map(String::as_str),
                )
            }),
        }
    }
    fn brow(&self, n: &str, file: &Path, key: &str) -> Result<&BrowState> {
        self.raw.brow.get(n).ok_or_else(|| {
            Error::unknown(
                Place::new(file, format!("key `{key}`")),
                "brow state",
                n,
                self.raw.brow.keys().map(String::as_str),
            )
        })
    }
}

fn finite(x: f32, file: &Path, key: &str) -> Result<f32> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::bad(
            Place::new(file, format!("key `{key}`")),
            format!("{x} is not a finite number (or beyond ±3.4e38)"),
            "",
        ))
    }
}

fn set_all(v: &mut FapVector, faps: &[Fap], x: f32) {
    for &f in faps {
        v.set(f, x);
    }
}

/// A profile file's keys → its FAP vector, applied in a fixed order: the
/// viseme it takes its mouth from, the brows, the component states, the
/// plain values, then `set` (docs/expressions.md, "The profile file
/// format").
fn resolve(raw: &RawProfile, file: &Path, states: &States, visemes: &[Profile]) -> Result<FapVector> {
    let mut v = FapVector::neutral();
    take_mouth(raw, file, visemes, &mut v)?;
    set_brows(raw, file, states, &mut v)?;
    set_states(raw, file, states, &mut v)?;
    set_values(raw, file, &mut v)?;
    for (name, x) in &raw.set {
        v.set_named(name, *x as f64, Place::new(file, format!("key `set.{name}`")))?;
    }
    Ok(v)
}

/// `mouth = "ah"`: the viseme's whole mouth-and-jaw group.
fn take_mouth(raw: &RawProfile, file: &Path, visemes: &[Profile], v: &mut FapVector) -> Result<()> {
    if let Some(m) = &raw.mouth {
        let vis = visemes.iter().find(|p| &p.name == m).ok_or_else(|| {
            Error::unknown(
                Place::new(file, "key `mouth`"),
                "viseme",
                m,
                visemes.iter().map(|p| p.name.as_str()),
            )
        })?;
        for f in Fap::all().filter(|f| is_mouth(*f)) {
            v.set(f, vis.faps.get(f));
        }
    }
    Ok(())
}

/// `brow`, `brow_left`, `brow_right` (states) and `brow_raise`,
/// `brow_squeeze` (values).
fn set_brows(raw: &RawProfile, file: &Path, states: &States, v: &mut FapVector) -> Result<()> {
    use Group::*;
    for (key, state, side) in [
        ("brow", &raw.brow, None),
        ("brow_left", &raw.brow_left, LEFT),
        ("brow_right", &raw.brow_right, RIGHT),
    ] {
        if let Some(n) = state {
            let s = states.brow(n, file, key)?;
            set_all(v, &faps(&[BrowRaise], side), s.raise);
            set_all(v, &faps(&[BrowSqueeze], side), s.squeeze);
        }
    }
    if let Some(x) = raw.brow_raise {
        set_all(v, &faps(&[BrowRaise], None), finite(x, file, "brow_raise")?);
    }
    if let Some(x) = raw.brow_squeeze {
        set_all(v, &faps(&[BrowSqueeze], None), finite(x, file, "brow_squeeze")?);
    }
    Ok(())
}

/// The lids, wide, smile and sneer, by state name or value.
fn set_states(raw: &RawProfile, file: &Path, states: &States, v: &mut FapVector) -> Result<()> {
    use Group::*;
    let groups: [(&str, &str, &Option<StateOr>, Vec<Fap>); 9] = [
        ("lids", "lids", &raw.lids, faps(&[UpperLid, LowerLid], None)),
        ("lids", "lids_left", &raw.lids_left, faps(&[UpperLid, LowerLid], LEFT)),
        (
            "lids",
            "lids_right",
            &raw.lids_right,
            faps(&[UpperLid, LowerLid], RIGHT),
        ),
        ("lids", "lids_upper", &raw.lids_upper, faps(&[UpperLid], None)),
        ("wide", "wide", &raw.wide, faps(&[Wide], None)),
        ("smile", "smile", &raw.smile, faps(&[Smile], None)),
        ("smile", "smile_left", &raw.smile_left, faps(&[Smile], LEFT)),
        ("smile", "smile_right", &raw.smile_right, faps(&[Smile], RIGHT)),
        ("sneer", "sneer", &raw.sneer, faps(&[Sneer], None)),
    ];
    for (group, key, state, faps) in groups {
        if let Some(s) = state {
            set_all(v, &faps, states.value(group, s, file, key)?);
        }
    }
    Ok(())
}

/// `jaw`, `upper_inner_lip`, `lower_inner_lip`.
fn set_values(raw: &RawProfile, file: &Path, v: &mut FapVector) -> Result<()> {
    use Group::*;
    let numbers: [(&str, Option<f32>, Vec<Fap>); 3] = [
        ("jaw", raw.jaw, faps(&[Jaw], None)),
        ("upper_inner_lip", raw.upper_inner_lip, faps(&[UpperInnerLip], None)),
        ("lower_inner_lip", raw.lower_inner_lip, faps(&[LowerInnerLip], None)),
    ];
    for (key, x, faps) in numbers {
        if let Some(x) = x {
            set_all(v, &faps, finite(x, file, key)?);
        }
    }
    Ok(())
}

impl Profiles {
    /// The profiles compiled in from the repository's `profiles/`.
    pub fn builtin() -> Result<Profiles> {
        let files: Vec<(PathBuf, String)> = BUILTIN
            .iter()
            .map(|(p, t)| (Path::new("profiles").join(p), t.to_string()))
            .collect();
        Self::from_files(&files)
    }

    /// Reads a folder laid out like the repository's `profiles/`. Extra
    /// expressions in `expressions/` are added after the built-in ones.
    pub fn load_dir(dir: &Path) -> Result<Profiles> {
        Self::load_dir_within(dir, &crate::limits::Limits::default())
    }

    /// [`Profiles::load_dir`], each file read within `limits`.
    pub fn load_dir_within(dir: &Path, limits: &crate::limits::Limits) -> Result<Profiles> {
        let mut files = Vec::new();
        let read = |p: PathBuf| -> Result<(PathBuf, String)> {
            let t = crate::input::read_text(&p, "the profile file", limits)?;
            Ok((p, t))
        };
        files.push(read(dir.join("rig.toml"))?);
        files.push(read(dir.join("states.toml"))?);
        files.push(read(dir.join("lipsync.toml"))?);
        for sub in ["visemes", "expressions"] {
            let folder = dir.join(sub);
            let entries =
                std::fs::read_dir(&folder).map_err(|e| Error::io(&folder, "cannot list the profile folder", e))?;
            let mut paths: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            paths.sort();
            for p in paths {
                files.push(read(p)?);
            }
        }
        Self::from_files(&files)
    }

    fn from_files(files: &[(PathBuf, String)]) -> Result<Profiles> {
        let find = |name: &str| files.iter().find(|(p, _)| p.ends_with(name));
        let (rig_path, rig_text) = find("rig.toml").expect("rig.toml is read first");
        let rig: RigParams = parse_toml(rig_text, rig_path)?;
        for (name, value) in rig.constants() {
            // A number beyond f32 (1e39) arrives as infinity.
            finite(value, rig_path, name)?;
            if name.starts_with("crease_") && !(0.0..=1.0).contains(&value) {
                return Err(Error::bad(
                    Place::new(rig_path, format!("key `{name}`")),
                    format!("{value} is not a crease strength"),
                    "give a number from 0 (no crease) to 1 (black at its middle)",
                ));
            }
        }
        let (states_path, states_text) = find("states.toml").expect("states.toml is read second");
        let states = States {
            raw: parse_toml(states_text, states_path)?,
        };
        fn in_folder<'a>(
            files: &'a [(PathBuf, String)],
            folder: &'a str,
        ) -> impl Iterator<Item = &'a (PathBuf, String)> {
            files
                .iter()
                .filter(move |(p, _)| p.parent().and_then(|d| d.file_name()).is_some_and(|d| d == folder))
        }
        let stem = |p: &Path| p.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        let mut visemes = Vec::new();
        for (path, text) in in_folder(files, "visemes") {
            let raw: RawProfile = parse_toml(text, path)?;
            if raw.mouth.is_some() {
                return Err(Error::bad(
                    Place::new(path, "key `mouth`"),
                    "a viseme cannot take another viseme's mouth",
                    "",
                ));
            }
            let faps = resolve(&raw, path, &states, &[])?;
            if let Some(f) = Fap::all().find(|f| !is_mouth(*f) && faps.delta(*f) != 0.0) {
                return Err(Error::bad(
                    Place::new(path, format!("FAP {}", f.name())),
                    "a viseme sets only mouth-and-jaw FAPs",
                    "move brows and lids into an expression",
                ));
            }
            visemes.push(Profile {
                name: stem(path),
                description: raw.description,
                faps,
            });
        }
        let mut expressions = Vec::new();
        for (path, text) in in_folder(files, "expressions") {
            let raw: RawProfile = parse_toml(text, path)?;
            let faps = resolve(&raw, path, &states, &visemes)?;
            expressions.push(Profile {
                name: stem(path),
                description: raw.description,
                faps,
            });
        }
        let rank = |known: &[&str], n: &str| known.iter().position(|k| *k == n).unwrap_or(usize::MAX);
        visemes.sort_by(|a, b| (rank(&VISEMES, &a.name), &a.name).cmp(&(rank(&VISEMES, &b.name), &b.name)));
        expressions.sort_by(|a, b| (rank(&EXPRESSIONS, &a.name), &a.name).cmp(&(rank(&EXPRESSIONS, &b.name), &b.name)));
        let (lip_path, lip_text) = find("lipsync.toml").expect("lipsync.toml is read third");
        let raw: RawLipsync = parse_toml(lip_text, lip_path)?;
        let mut lipsync = LipsyncMap::default();
        for (name, shape) in &raw.rhubarb {
            lipsync
                .rhubarb
                .insert(name.clone(), resolve_shape(name, shape, lip_path, &visemes)?);
        }
        for (name, shape) in &raw.preston_blair {
            lipsync
                .preston_blair
                .insert(name.clone(), resolve_shape(name, shape, lip_path, &visemes)?);
        }
        Ok(Profiles {
            rig,
            expressions,
            visemes,
            lipsync,
        })
    }

    /// The expression `name`; `place` names where the name was written.
    pub fn expression(&self, name: &str, place: Place) -> Result<&Profile> {
        find(&self.expressions, name, place, "expression profile")
    }
    pub fn viseme(&self, name: &str, place: Place) -> Result<&Profile> {
        find(&self.visemes, name, place, "viseme")
    }
}

fn find<'a>(list: &'a [Profile], name: &str, place: Place, what: &str) -> Result<&'a Profile> {
    list.iter()
        .find(|p| p.name == name)
        .ok_or_else(|| Error::unknown(place, what, name, list.iter().map(|p| p.name.as_str())))
}
