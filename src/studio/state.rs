//! What the studio holds between requests, and every action the page can
//! ask for, as plain functions over it: a pose rendered as PNG bytes, a
//! profile written as TOML, points checked and taken, the timeline
//! reloaded when its file changes, and exports run on a thread of their
//! own. No HTTP here (`http.rs` maps requests onto these); each action calls
//! the library the way the command line does, so the page's pixels are
//! `mien still`'s and its exports are `mien render`'s.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};

use serde::{Deserialize, Serialize};

use crate::commands::{self, FaceFiles};
use crate::error::{Error, Place, Result};
use crate::face::{FdpFile, N_POINTS};
use crate::limits::Limits;
use crate::motion::fap::{Fap, FapVector};
use crate::motion::profile::Profiles;
use crate::motion::timeline::{self, Timeline};
use crate::render::Progress;
use crate::{Subject, render};

/// What the page sends for a still: `mien still`'s own options
/// (`--profile`/`--viseme`, `--amount`, `--set NAME=VALUE`).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PoseRequest {
    #[serde(default)]
    pub profile: Option<String>,
    #[serde(default)]
    pub viseme: Option<String>,
    #[serde(default = "one")]
    pub amount: f32,
    /// FAP name → value, applied after the profile as `--set` does.
    #[serde(default)]
    pub set: std::collections::BTreeMap<String, f64>,
}

fn one() -> f32 {
    1.0
}

impl PoseRequest {
    /// A file name for the pose: its profile or viseme, then what was
    /// changed on it (`smile+open_jaw0.4`, `laugh+amount0.5`), cut short
    /// past 100 characters.
    pub fn file_stem(&self) -> String {
        let num = crate::error::num;
        let mut stem = self
            .viseme
            .clone()
            .or_else(|| self.profile.clone())
            .unwrap_or_else(|| "pose".into());
        if self.amount != 1.0 {
            stem += &format!("+amount{}", num(f64::from(self.amount)));
        }
        for (name, value) in &self.set {
            stem += &format!("+{name}{}", num(*value));
        }
        let safe: String = stem
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "+-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        match safe.char_indices().nth(100) {
            Some((cut, _)) => format!("{}+more", &safe[..cut]),
            None => safe,
        }
    }

    /// The same pose as `mien still` takes it.
    pub fn pose(&self) -> commands::Pose {
        commands::Pose {
            profile: self.profile.clone().or_else(|| {
                // Neither given: the neutral profile with the settings on it.
                self.viseme.is_none().then(|| "neutral".to_string())
            }),
            viseme: self.viseme.clone(),
            amount: self.amount,
            set: self.set.iter().map(|(k, v)| format!("{k}={v}")).collect(),
        }
    }
}

/// A loaded timeline with the face it renders and every frame's FAPs.
pub struct LoadedTimeline {
    pub timeline: Timeline,
    pub subject: Subject,
    pub faps: Vec<FapVector>,
}

/// The timeline file as last read: what it said, and how to tell it changed.
struct TimelineSlot {
    file: PathBuf,
    /// Modification time, length and contents' digest when last read.
    stamp: Option<(std::time::SystemTime, u64, [u8; 32])>,
    /// Bumped on every reload, so the page can tell.
    version: u64,
    loaded: std::result::Result<Arc<LoadedTimeline>, String>,
}

/// An export running or finished.
pub struct Export {
    pub id: u64,
    pub done_frames: AtomicU64,
    pub total_frames: u64,
    pub cancel: AtomicBool,
    /// The finished file, or what went wrong.
    pub result: Mutex<Option<std::result::Result<Exported, String>>>,
}

/// A finished export.
pub struct Exported {
    /// The name to download it as.
    pub name: String,
    pub bytes: Vec<u8>,
    /// What `mien render` would have printed.
    pub line: String,
}

impl Progress for Export {
    fn advance(&self, frames: u64) -> bool {
        self.done_frames.fetch_add(frames, Ordering::Relaxed);
        !self.cancel.load(Ordering::Relaxed)
    }
}

/// The studio's options, as `mien studio` parsed them.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The face to edit; without it, the timeline's face.
    pub face: Option<FaceFiles>,
    pub timeline: Option<PathBuf>,
    /// Profiles to read instead of the built-in ones.
    pub profiles: Option<PathBuf>,
    /// Where "Save points" also writes the FDP JSON (atomically).
    pub save_landmarks: Option<PathBuf>,
    /// Where "Save as profile" also writes `expressions/NAME.toml`.
    pub save_profiles: Option<PathBuf>,
    pub port: u16,
    pub limits: Limits,
}

/// Everything the server shares between requests.
pub struct State {
    /// The profiles, with those saved since the start added
    /// ([`State::save_profile`]).
    profiles: RwLock<Arc<Profiles>>,
    pub limits: Limits,
    /// The face being edited; replaced when the point editor's points pass.
    subject: RwLock<Arc<Subject>>,
    face_file: PathBuf,
    mirrored: bool,
    timeline: Option<Mutex<TimelineSlot>>,
    save_landmarks: Option<PathBuf>,
    save_profiles: Option<PathBuf>,
    export: Mutex<Option<Arc<Export>>>,
    next_export: AtomicU64,
    /// A private folder for exports' intermediate files (removed on exit).
    scratch: tempfile::TempDir,
    /// What every request must carry (`?token=`).
    token: String,
}

impl State {
    /// Loads the face, the profiles and the timeline, and checks the save
    /// targets, before anything listens.
    pub fn load(o: &Options) -> Result<State> {
        let mut profiles = commands::load_profiles(o.profiles.as_deref(), &o.limits)?;
        // Profiles saved by an earlier session into a whole profiles
        // folder are the studio's too.
        if let Some(dir) = o.save_profiles.as_ref().filter(|d| d.join("rig.toml").is_file()) {
            let saved = Profiles::load_dir_within(dir, &o.limits)?;
            for p in saved.expressions {
                if !profiles.expressions.iter().any(|q| q.name == p.name) {
                    profiles.expressions.push(p);
                }
            }
        }
        let mut slot = o.timeline.as_ref().map(|t| TimelineSlot {
            file: t.clone(),
            stamp: None,
            version: 0,
            loaded: Err(String::new()),
        });
        if let Some(s) = &mut slot {
            // A timeline that does not load yet is shown on the page; but
            // without --face the studio needs its face, so it must load.
            reload(s, &profiles, &o.limits, true);
        }
        let files = match (&o.face, &slot) {
            (Some(f), _) => f.clone(),
            (None, Some(s)) => match &s.loaded {
                Ok(t) => FaceFiles {
                    face: t.timeline.face().to_path_buf(),
                    landmarks: t.timeline.landmarks().to_path_buf(),
                    mirrored: t.timeline.mirrored(),
                    rigid: t.timeline.rigid().map(Path::to_path_buf),
                },
                Err(e) => {
                    return Err(Error::bad(
                        Place::new(&s.file, ""),
                        format!("the studio takes its face from this timeline, which does not load: {e}"),
                        "fix the timeline, or give --face (and --landmarks)",
                    ));
                }
            },
            (None, None) => {
                return Err(Error::bad(
                    Place::new("mien studio", ""),
                    "no face given",
                    "give --face PICTURE (and --landmarks FILE, or leave it to find the points), or --timeline FILE",
                ));
            }
        };
        let subject = files.load(&o.limits)?;
        for (flag, target) in [
            ("--save-landmarks", &o.save_landmarks),
            ("--save-profiles", &o.save_profiles),
        ] {
            if let Some(t) = target {
                check_target(flag, t, flag == "--save-profiles")?;
            }
        }
        if let Some(t) = &o.save_landmarks {
            crate::encode::write::refuse_input(t)?;
        }
        let scratch = tempfile::Builder::new()
            .prefix("mien-studio-")
            .tempdir()
            .map_err(|e| Error::io(std::env::temp_dir(), "cannot make the studio's scratch folder", e))?;
        Ok(State {
            profiles: RwLock::new(Arc::new(profiles)),
            limits: o.limits,
            subject: RwLock::new(Arc::new(subject)),
            face_file: files.face,
            mirrored: files.mirrored,
            timeline: slot.map(Mutex::new),
            save_landmarks: o.save_landmarks.clone(),
            save_profiles: o.save_profiles.clone(),
            export: Mutex::new(None),
            next_export: AtomicU64::new(1),
            scratch,
            token: token()?,
        })
    }

    pub fn token(&self) -> &str {
        &self.token
    }

    /// The profiles as they are now.
    pub fn profiles(&self) -> Arc<Profiles> {
        self.profiles.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn subject(&self) -> Arc<Subject> {
        self.subject.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// The pose's FAP vector, as `mien still` resolves it.
    pub fn faps(&self, pose: &PoseRequest) -> Result<FapVector> {
        pose.pose().faps(&self.profiles())
    }

    /// The still for `pose` and the share of the pose the fold guard let
    /// through. `exact`: the PNG bytes `mien still` writes (Save PNG);
    /// otherwise the same pixels, encoded for speed (the live preview).
    pub fn still_png(&self, pose: &PoseRequest, exact: bool) -> Result<(Vec<u8>, f32)> {
        let faps = self.faps(pose)?;
        let subject = self.subject();
        let (img, limited) = commands::still(&subject, &self.profiles(), &faps)?;
        Ok((png_of(&img, exact)?, limited.scale))
    }

    /// What the page needs to draw itself.
    pub fn info(&self) -> Info {
        let subject = self.subject();
        let profiles = self.profiles();
        let (width, height) = subject.image().dimensions();
        let profile = |p: &crate::motion::profile::Profile| ProfileInfo {
            name: p.name.clone(),
            description: p.description.clone(),
            faps: p.faps.0.to_vec(),
        };
        Info {
            width,
            height,
            profiles: profiles.expressions.iter().map(profile).collect(),
            visemes: profiles.visemes.iter().map(profile).collect(),
            faps: Fap::all().map(FapInfo::of).collect(),
            components: super::components::all(),
            points: self.points(),
            timeline: self.timeline.is_some(),
            save_landmarks: self.save_landmarks.as_ref().map(|p| p.display().to_string()),
            save_profiles: self.save_profiles.as_ref().map(|p| p.display().to_string()),
            presets: crate::sticker::presets()
                .unwrap_or_default()
                .into_iter()
                .filter(|p| p.check_supported().is_ok())
                .map(|p| p.name)
                .collect(),
        }
    }

    /// The current points and mesh.
    pub fn points(&self) -> Points {
        let subject = self.subject();
        let l = subject.face().landmarks();
        let mesh = subject.mesh();
        Points {
            points: (1..=N_POINTS as u8)
                .map(|id| {
                    let p = l.get(id);
                    [p.x, p.y]
                })
                .collect(),
            derived: (1..=N_POINTS as u8).map(|id| l.is_derived(id)).collect(),
            vertices: mesh.vertices().iter().map(|v| [v.x, v.y]).collect(),
            triangles: mesh.triangles().to_vec(),
            json: self.points_json(&subject),
        }
    }

    fn points_json(&self, subject: &Subject) -> String {
        let (w, h) = subject.image().dimensions();
        serde_json::to_string_pretty(&FdpFile::from_landmarks(subject.face().landmarks(), w, h))
            .expect("an FDP file serialises")
            + "\n"
    }

    /// Checks `points` (66 `[x, y]`, ids 1…66 in order) as a landmark file
    /// is checked and, if they pass, edits the face with them; with `save`,
    /// also writes them to `--save-landmarks`. Returns the new points.
    pub fn set_points(&self, points: &[[f32; 2]], save: bool) -> Result<(Points, Option<String>)> {
        let place = Place::new("the point editor", "");
        if points.len() != N_POINTS {
            return Err(Error::bad(
                place,
                format!("{} points sent, {N_POINTS} expected", points.len()),
                "reload the page",
            ));
        }
        let old = self.subject();
        let mut landmarks = old.face().landmarks().clone();
        for (i, p) in points.iter().enumerate() {
            if !p[0].is_finite() || !p[1].is_finite() {
                return Err(Error::bad(place, format!("point {} is not a number", i + 1), "undo"));
            }
            landmarks.set(i as u8 + 1, glam::Vec2::new(p[0], p[1]));
        }
        // The same checks a landmark file gets (order, sides, sizes).
        let subject = Subject::new(
            old.image().clone(),
            landmarks,
            &self.face_file,
            Path::new("the point editor"),
        )?;
        let json = self.points_json(&subject);
        let mut saved = None;
        if save && let Some(target) = &self.save_landmarks {
            crate::encode::write::write_atomic(target, json.as_bytes())?;
            saved = Some(target.display().to_string());
        }
        *self.subject.write().unwrap_or_else(|e| e.into_inner()) = Arc::new(subject);
        Ok((self.points(), saved))
    }

    /// The pose as a profile file that `--profiles DIR --profile NAME`
    /// renders to the same pixels; with `--save-profiles DIR` also written
    /// to `DIR/expressions/NAME.toml`.
    pub fn save_profile(
        &self,
        name: &str,
        description: &str,
        pose: &PoseRequest,
        overwrite: bool,
    ) -> Result<(String, Option<String>)> {
        let place = Place::new("profile name", name);
        let valid = !name.is_empty()
            && name.len() <= 64
            && name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_');
        if !valid {
            return Err(Error::bad(
                place,
                "a profile name is 1–64 of a–z, 0–9, - and _",
                "e.g. my-smile",
            ));
        }
        let faps = self.faps(pose)?;
        let text = profile_toml(description, pose, &faps);
        let mut saved = None;
        if let Some(dir) = &self.save_profiles {
            let target = dir.join("expressions").join(format!("{name}.toml"));
            if target.exists() && !overwrite {
                return Err(Error::bad(
                    Place::new(&target, ""),
                    "a profile of that name exists",
                    "choose another name, or confirm to replace it",
                ));
            }
            crate::encode::write::write_atomic(&target, text.as_bytes())?;
            saved = Some(target.display().to_string());
            // The saved profile is one of the studio's from now on: a button
            // on the page, and a name `/api/still` takes.
            let mut profiles = (*self.profiles()).clone();
            let saved_profile = crate::motion::profile::Profile {
                name: name.to_string(),
                description: description.to_string(),
                faps,
            };
            match profiles.expressions.iter_mut().find(|p| p.name == name) {
                Some(p) => *p = saved_profile,
                None => profiles.expressions.push(saved_profile),
            }
            *self.profiles.write().unwrap_or_else(|e| e.into_inner()) = Arc::new(profiles);
        }
        Ok((text, saved))
    }

    /// The timeline, reloaded if its file changed since it was last read.
    pub fn timeline(&self) -> Option<(u64, std::result::Result<Arc<LoadedTimeline>, String>)> {
        let slot = self.timeline.as_ref()?;
        let mut s = slot.lock().unwrap_or_else(|e| e.into_inner());
        reload(&mut s, &self.profiles(), &self.limits, false);
        Some((s.version, s.loaded.clone()))
    }

    /// Frame `index` of the timeline, as PNG (`exact`: as `mien still`
    /// encodes a picture).
    pub fn frame_png(&self, index: usize, exact: bool) -> Result<Vec<u8>> {
        let loaded = match self.timeline() {
            Some((_, Ok(t))) => t,
            Some((_, Err(e))) => return Err(Error::bad(Place::new("the timeline", ""), e, "fix the file")),
            None => {
                return Err(Error::bad(
                    Place::new("the studio", ""),
                    "no timeline",
                    "start it with --timeline FILE",
                ));
            }
        };
        let faps = loaded.faps.get(index).ok_or_else(|| {
            Error::bad(
                Place::new("frame", index.to_string()),
                format!("the clip has {} frames", loaded.faps.len()),
                "",
            )
        })?;
        let (img, _) = loaded.subject.render(&self.profiles().rig, faps);
        png_of(&img, exact)
    }

    /// The export running or last finished.
    pub fn export(&self) -> Option<Arc<Export>> {
        self.export.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Starts an export (the one before it, if still running, is stopped):
    /// the timeline, or a loop into `pose` when `pose` is given, to
    /// `format` (gif, apng, webp) or fitted to `preset`.
    pub fn start_export(self: &Arc<Self>, req: &ExportRequest) -> Result<Arc<Export>> {
        let (tl_file, stem) = match &req.pose {
            Some(pose) => (self.pose_timeline(pose)?, pose.file_stem()),
            None => {
                let Some(slot) = &self.timeline else {
                    return Err(Error::bad(
                        Place::new("export", ""),
                        "no timeline to export",
                        "export the expression, or start the studio with --timeline FILE",
                    ));
                };
                let file = slot.lock().unwrap_or_else(|e| e.into_inner()).file.clone();
                let stem = file
                    .file_stem()
                    .map_or("clip".into(), |s| s.to_string_lossy().into_owned());
                (file, stem)
            }
        };
        let preset = match &req.preset {
            Some(name) => {
                let p = crate::sticker::preset(name)?;
                p.check_supported()?;
                Some(p)
            }
            None => None,
        };
        let ext = match (&preset, req.format.as_str()) {
            (Some(p), _) => p.extension().to_string(),
            (None, f @ ("gif" | "apng" | "webp" | "webm")) => f.to_string(),
            (None, other) => {
                return Err(Error::bad(
                    Place::new("export format", other),
                    "the studio exports gif, apng, webp or webm",
                    "",
                ));
            }
        };
        let fit = match req.fit_duration.as_deref() {
            None | Some("") => None,
            Some("speed") => Some(timeline::FitDuration::Speed),
            Some("cut") => Some(timeline::FitDuration::Cut),
            Some(other) => {
                return Err(Error::bad(
                    Place::new("export", other),
                    "a clip too long for the preset is played faster (speed) or cut (cut)",
                    "choose one of them, or none to be told the clip is too long",
                ));
            }
        };
        let fit = preset.as_ref().and_then(|p| p.seconds_max).zip(fit);
        let id = self.next_export.fetch_add(1, Ordering::Relaxed);
        let out = self.scratch.path().join(format!("export-{id}.{ext}"));
        let side = preset.as_ref().map(|p| p.side());
        let tl = timeline::load(
            &tl_file,
            &self.profiles(),
            &export_overrides(&out, side, self.limits, None, fit),
        )?;
        let export = Arc::new(Export {
            id,
            done_frames: AtomicU64::new(0),
            total_frames: tl.frame_count() as u64,
            cancel: AtomicBool::new(false),
            result: Mutex::new(None),
        });
        if let Some(old) = self
            .export
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .replace(export.clone())
        {
            old.cancel.store(true, Ordering::Relaxed);
        }
        let (state, job) = (self.clone(), export.clone());
        // `hello-telegram.webm`, `smile+open_jaw0.4.gif`: what it shows and
        // what it was fitted for.
        let name = match &preset {
            Some(p) => format!("{stem}-{}.{ext}", p.name),
            None => format!("{stem}.{ext}"),
        };
        std::thread::spawn(move || {
            let run = || -> Result<String> {
                let line = match &preset {
                    Some(p) => {
                        let reload = |fps: f64| {
                            let o = export_overrides(&out, side, state.limits, Some(fps), fit);
                            timeline::load(&tl_file, &state.profiles(), &o)
                        };
                        let fitted = commands::render_preset(p, &tl, &state.profiles(), &reload, false)?;
                        job.done_frames.store(job.total_frames, Ordering::Relaxed);
                        let mut line = commands::preset_line(p, &tl, fitted.as_ref());
                        for w in fitted.iter().flat_map(|f| &f.warnings) {
                            line.push_str(&format!("\nwarning: {w}"));
                        }
                        line
                    }
                    None => {
                        let summary = render::render(&tl, &state.profiles(), job.as_ref())?;
                        commands::summary_line(&tl, &summary)
                    }
                };
                Ok(line)
            };
            let result = run().and_then(|line| {
                let bytes = crate::input::read_bytes(&out, "the export", u64::MAX, "")?;
                let _ = std::fs::remove_file(&out);
                Ok(Exported {
                    name,
                    bytes,
                    line: line.replace(&out.display().to_string(), "the export"),
                })
            });
            *job.result.lock().unwrap_or_else(|e| e.into_inner()) = Some(result.map_err(|e| e.to_string()));
        });
        Ok(export)
    }

    /// A timeline file in the scratch folder: a 2 s loop from neutral into
    /// `pose` and back, on the current points.
    fn pose_timeline(&self, pose: &PoseRequest) -> Result<PathBuf> {
        let faps = self.faps(pose)?;
        let subject = self.subject();
        let id = self.next_export.fetch_add(1, Ordering::Relaxed);
        let points = self.scratch.path().join(format!("points-{id}.json"));
        crate::encode::write::write_atomic(&points, self.points_json(&subject).as_bytes())?;
        let set_of = |k: f32| {
            let v = faps.scaled(k);
            let set: Vec<String> = v.non_neutral().map(|(f, v)| format!("{} = {v}", f.name())).collect();
            format!("{{ {} }}", set.join(", "))
        };
        let head = format!(
            "face = {face:?}\nlandmarks = {points:?}\nmirrored = {mirrored}\n",
            face = std::path::absolute(&self.face_file).unwrap_or_else(|_| self.face_file.clone()),
            mirrored = self.mirrored,
        );
        // The pack's loop on this pose (neutral with its FAPs set), its
        // breath the same FAPs eased toward neutral.
        let text = crate::sticker::loop_timeline(
            &head,
            &format!("expression = \"neutral\"\nset = {}", set_of(1.0)),
            &format!("expression = \"neutral\"\nset = {}", set_of(crate::sticker::BREATH)),
        );
        let file = self.scratch.path().join(format!("expression-{id}.toml"));
        crate::encode::write::write_atomic(&file, text.as_bytes())?;
        Ok(file)
    }
}

fn png_of(img: &image::RgbaImage, exact: bool) -> Result<Vec<u8>> {
    if exact {
        crate::encode::write::png_bytes(img)
    } else {
        crate::encode::write::png_fast_bytes(img)
    }
}

/// 128 random bits from the system, as hex.
fn token() -> Result<String> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| Error::Unsupported {
        place: Place::new("mien studio", ""),
        what: format!("no random numbers from the system for the access token ({e})"),
        hint: String::new(),
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// An export's timeline options: its scratch output, the preset's canvas.
fn export_overrides(
    out: &Path,
    size: Option<u32>,
    limits: Limits,
    fps: Option<f64>,
    fit_duration: Option<(f64, timeline::FitDuration)>,
) -> timeline::Overrides {
    timeline::Overrides {
        output: Some(out.to_string_lossy().into_owned()),
        fps,
        size,
        limits,
        fit_duration,
        ..Default::default()
    }
}

/// A profile file that gives exactly `faps`: every FAP that is not at its
/// neutral value, under `set` (applied last, so nothing else matters).
fn profile_toml(description: &str, pose: &PoseRequest, faps: &FapVector) -> String {
    let from = match (&pose.profile, &pose.viseme) {
        (Some(p), _) => format!("{p} at amount {}", pose.amount),
        (None, Some(v)) => format!("viseme {v} at amount {}", pose.amount),
        (None, None) => "neutral".into(),
    };
    let description = if description.trim().is_empty() {
        format!("made in mien studio from {from}")
    } else {
        description.trim().to_string()
    };
    let mut t = format!(
        "description = {}\n# Made in mien studio from {from}{}.\n[set]\n",
        toml_string(&description),
        if pose.set.is_empty() {
            String::new()
        } else {
            format!(", with {} FAPs set by hand", pose.set.len())
        }
    );
    for (f, v) in faps.non_neutral() {
        // f32's shortest form reads back as the same f32.
        t += &format!("{} = {v:?}\n", f.name());
    }
    t
}

fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out += "\\\"",
            '\\' => out += "\\\\",
            c if c.is_control() => out += &format!("\\u{:04X}", c as u32),
            c => out.push(c),
        }
    }
    out + "\""
}

/// Checks a save target before the studio starts: its folder exists (and
/// for `--save-profiles`, the target is a folder).
fn check_target(flag: &str, target: &Path, folder: bool) -> Result<()> {
    let parent = if folder {
        target.to_path_buf()
    } else {
        match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        }
    };
    if !parent.is_dir() {
        return Err(Error::bad(
            Place::new(flag, target.display().to_string()),
            format!("{} is not a folder", parent.display()),
            if folder {
                "name a profiles folder (a copy of profiles/, with expressions/ in it)"
            } else {
                "make the folder first"
            },
        ));
    }
    if folder && !target.join("expressions").is_dir() {
        return Err(Error::bad(
            Place::new(flag, target.display().to_string()),
            "has no expressions/ folder",
            "name a profiles folder (a copy of profiles/, e.g. `cp -r profiles my-profiles`)",
        ));
    }
    Ok(())
}

/// Re-reads the timeline if its file changed (or `force`).
fn reload(s: &mut TimelineSlot, profiles: &Profiles, limits: &Limits, force: bool) {
    let stamp = std::fs::metadata(&s.file).ok().and_then(|m| {
        let text = crate::input::read_bytes(&s.file, "the timeline", limits.text_bytes, "--max-input-bytes").ok()?;
        use sha2::Digest;
        Some((m.modified().ok()?, m.len(), sha2::Sha256::digest(&text).into()))
    });
    if !force && stamp.is_some() && stamp == s.stamp {
        return;
    }
    if !force && stamp.is_none() && s.stamp.is_none() && s.version > 0 {
        return;
    }
    s.stamp = stamp;
    s.version += 1;
    let load = || -> Result<LoadedTimeline> {
        let overrides = timeline::Overrides {
            limits: *limits,
            ..Default::default()
        };
        let timeline = timeline::load(&s.file, profiles, &overrides)?;
        let subject = render::load_subject(&timeline)?;
        let faps = render::frame_faps(&timeline);
        Ok(LoadedTimeline {
            timeline,
            subject,
            faps,
        })
    };
    s.loaded = load().map(Arc::new).map_err(|e| e.to_string());
}

/// What `/api/info` tells the page.
#[derive(Serialize)]
pub struct Info {
    pub width: u32,
    pub height: u32,
    pub profiles: Vec<ProfileInfo>,
    pub visemes: Vec<ProfileInfo>,
    pub faps: Vec<FapInfo>,
    pub components: Vec<super::components::Component>,
    pub points: Points,
    pub timeline: bool,
    pub save_landmarks: Option<String>,
    pub save_profiles: Option<String>,
    pub presets: Vec<String>,
}

#[derive(Serialize)]
pub struct ProfileInfo {
    pub name: String,
    pub description: String,
    /// In FAP table order.
    pub faps: Vec<f32>,
}

#[derive(Serialize)]
pub struct FapInfo {
    pub name: &'static str,
    pub number: u8,
    pub neutral: f32,
    pub range: Option<(f32, f32)>,
    /// The FAPU its value is in (docs/faps.md).
    pub unit: &'static str,
}

impl FapInfo {
    fn of(f: Fap) -> FapInfo {
        let i = f.info();
        FapInfo {
            name: i.name,
            number: i.number,
            neutral: i.neutral,
            range: i.range,
            unit: super::components::unit(f),
        }
    }
}

/// The points and mesh, for the point editor.
#[derive(Serialize)]
pub struct Points {
    /// Points 1…66, `[x, y]` in picture pixels.
    pub points: Vec<[f32; 2]>,
    pub derived: Vec<bool>,
    pub vertices: Vec<[f32; 2]>,
    pub triangles: Vec<[u32; 3]>,
    /// The points as an FDP JSON file.
    pub json: String,
}

/// What the page asks to export.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportRequest {
    /// gif, apng or webp (ignored with a preset).
    #[serde(default)]
    pub format: String,
    #[serde(default)]
    pub preset: Option<String>,
    /// A loop into this pose; without it, the timeline.
    #[serde(default)]
    pub pose: Option<PoseRequest>,
    /// For a preset, what to do with a clip longer than it allows:
    /// "speed" (play it faster) or "cut" (`--fit-duration`); absent: refuse.
    #[serde(default)]
    pub fit_duration: Option<String>,
}
