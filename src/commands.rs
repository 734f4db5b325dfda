//! The commands of the `mien` binary as library calls: each takes plain
//! options (what the command line parsed) and returns what there is to
//! write or print, so `main.rs` only parses arguments, shows progress and
//! prints. A front end other than the command line (the studio) calls the
//! same functions.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use image::RgbaImage;

use crate::Subject;
use crate::error::{Error, Place, Result};
use crate::face::{FdpFile, N_POINTS};
use crate::limits::{Limits, MAX_TILE};
use crate::motion::fap::{Fap, FapVector};
use crate::motion::profile::Profiles;
use crate::motion::timeline::Timeline;
use crate::picture::mesh::Limited;
use crate::render::Summary;

/// A face picture and its landmark file, as a command names them.
#[derive(Debug, Clone)]
pub struct FaceFiles {
    pub face: PathBuf,
    pub landmarks: PathBuf,
    /// The picture is a mirror image (docs/points.md).
    pub mirrored: bool,
    /// A file of regions that must not bend, added to the landmark file's.
    pub rigid: Option<PathBuf>,
}

impl FaceFiles {
    /// Loads and validates them into a [`Subject`]; stops here if a signal
    /// came while they were read.
    pub fn load(&self, limits: &Limits) -> Result<Subject> {
        let (image, mut landmarks) = crate::load_face_files(&self.face, &self.landmarks, limits)?;
        if self.mirrored {
            landmarks.set_mirrored(true);
        }
        if let Some(file) = &self.rigid {
            crate::face::add_rigid_file(&mut landmarks, file, image.dimensions(), limits)?;
        }
        let points = crate::face::finder::points_name(&self.face, &self.landmarks);
        let subject = Subject::new(image, landmarks, &self.face, &points)?;
        crate::cancel::check()?;
        Ok(subject)
    }
}

/// The profiles in `dir`, or the built-in ones.
pub fn load_profiles(dir: Option<&Path>, limits: &Limits) -> Result<Profiles> {
    match dir {
        Some(d) => Profiles::load_dir_within(d, limits),
        None => Profiles::builtin(),
    }
}

/// What a still shows: a profile or a viseme at an amount, then `NAME=VALUE`
/// settings.
#[derive(Debug, Clone, Default)]
pub struct Pose {
    pub profile: Option<String>,
    pub viseme: Option<String>,
    pub amount: f32,
    pub set: Vec<String>,
}

fn finite_amount(flag: &str, amount: f32) -> Result<()> {
    if amount.is_finite() {
        Ok(())
    } else {
        Err(Error::bad(
            Place::new(flag, ""),
            format!("{amount} is not a finite number"),
            "0 = neutral, 1 = the profile, above 1 exaggerates",
        ))
    }
}

impl Pose {
    /// The FAP vector it names.
    pub fn faps(&self, profiles: &Profiles) -> Result<FapVector> {
        finite_amount("--amount", self.amount)?;
        let mut faps = match (&self.profile, &self.viseme) {
            (Some(p), _) => profiles
                .expression(p, Place::new("--profile", ""))?
                .faps
                .scaled(self.amount),
            (None, Some(v)) => profiles.viseme(v, Place::new("--viseme", ""))?.faps.scaled(self.amount),
            (None, None) if !self.set.is_empty() => FapVector::neutral(),
            (None, None) => {
                return Err(Error::bad(
                    Place::new("mien still", ""),
                    "no pose given",
                    "give --profile NAME, --viseme V or --set NAME=VALUE (see `mien profiles`)",
                ));
            }
        };
        for s in &self.set {
            faps.apply_setting(s, Place::new("--set", s.clone()))?;
        }
        Ok(faps)
    }
}

/// `mien still`: the frame for `faps` (from [`Pose::faps`]), and whether
/// the fold guard held it back.
pub fn still(subject: &Subject, profiles: &Profiles, faps: &FapVector) -> Result<(RgbaImage, Limited)> {
    let (img, limited) = subject.render(&profiles.rig, faps);
    crate::cancel::check()?;
    Ok((img, limited))
}

/// Checks `mien sheet`'s options before any work.
pub fn check_sheet_options(tile: u32, amount: f32) -> Result<()> {
    if !(16..=MAX_TILE).contains(&tile) {
        return Err(Error::bad(
            Place::new(format!("--tile {tile}"), ""),
            format!("tiles are 16 to {MAX_TILE} pixels wide (the sheet is six tiles a row)"),
            "e.g. --tile 256",
        ));
    }
    finite_amount("--amount", amount)
}

/// `mien inspect`'s report: the FAPU, the derived points and the mesh size.
pub fn inspect_report(subject: &Subject) -> String {
    let mut r = String::new();
    let _ = writeln!(r, "FAPU of {} (pixels):", subject.files().1.display());
    for (name, value, points) in subject.face().fapu().table() {
        let _ = writeln!(r, "  {name:<12} {value:8.2}   {points}");
    }
    let derived: Vec<String> = (1..=N_POINTS as u8)
        .filter(|&id| subject.face().landmarks().is_derived(id))
        .map(|id| id.to_string())
        .collect();
    let derived = if derived.is_empty() {
        "none".into()
    } else {
        derived.join(", ")
    };
    let _ = writeln!(r, "derived points: {derived}");
    let _ = write!(
        r,
        "mesh: {} vertices, {} triangles",
        subject.mesh().vertices().len(),
        subject.mesh().triangles().len()
    );
    r
}

/// `mien profiles`: the expressions, visemes and FAPs.
pub fn profiles_listing(p: &Profiles) -> String {
    let mut r = String::from("Expressions:\n");
    for e in &p.expressions {
        let _ = writeln!(r, "  {:<15} {}", e.name, e.description);
    }
    r += "Visemes:\n";
    for v in &p.visemes {
        let _ = writeln!(r, "  {:<15} {}", v.name, v.description);
    }
    r += "FAPs (name, number, neutral, range):";
    for f in Fap::all() {
        let i = f.info();
        let range = i.range.map_or("-".to_string(), |(a, b)| format!("[{a}, {b}]"));
        let _ = write!(r, "\n  {:<22} F{:<3} {:<5} {range}", i.name, i.number, i.neutral);
    }
    r
}

/// `mien render --check`: loads the face too (validating the picture and its
/// points) and says what the render would make.
pub fn check_report(tl: &Timeline) -> Result<String> {
    let subject = crate::render::load_subject(tl)?;
    let (w, h) = subject.image().dimensions();
    Ok(format!(
        "{}: ok — {} frames at {} fps ({:.2} s), {w}×{h}, {} keys, {} visemes → {}",
        tl.file().display(),
        tl.frame_count(),
        tl.fps(),
        tl.duration(),
        tl.keys().len(),
        tl.visemes().len(),
        tl.output().display()
    ))
}

/// The line that ends a render: what was written and where the time went
/// (loading the face, the GIF's palette, rendering frames, encoding).
pub fn summary_line(tl: &Timeline, s: &Summary) -> String {
    let palette = if s.palette_seconds > 0.0 {
        format!("palette {:.2} s, ", s.palette_seconds)
    } else {
        String::new()
    };
    format!(
        "wrote {}: {} frames, {}×{}, {:.2} s of animation, {:.1} KiB in {:.2} s \
         (load {:.2} s, {palette}frames {:.2} s = {:.0}/s beside encoding {:.2} s = {:.0}/s){}",
        tl.output().display(),
        s.frames,
        s.width,
        s.height,
        tl.duration(),
        s.bytes as f64 / 1024.0,
        s.total_seconds,
        s.load_seconds,
        s.render_seconds,
        s.frames as f64 / s.render_seconds.max(1e-9),
        s.encode_seconds,
        s.frames as f64 / s.encode_seconds.max(1e-9),
        s.note.as_ref().map(|n| format!("; {n}")).unwrap_or_default(),
    )
}

/// `mien sample-face`: draws the sample face and writes `sample.png` and
/// `sample.json` into `dir`.
pub fn write_sample_face(dir: &Path) -> Result<()> {
    use crate::sample;
    let l = sample::landmarks();
    let json = serde_json::to_string_pretty(&FdpFile::from_landmarks(&l, sample::SIZE, sample::SIZE))
        .expect("an FDP file serialises");
    crate::encode::write::write_image(&dir.join("sample.png"), &sample::draw())?;
    crate::encode::write::write_atomic(&dir.join("sample.json"), (json + "\n").as_bytes())
}

/// The file formats `mien landmarks` writes, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointsFormat {
    /// mien's FDP JSON (`.json`): the 66 points.
    Fdp,
    /// iBUG 68-point `.pts`.
    Ibug,
}

impl PointsFormat {
    pub fn of(target: &Path) -> Result<PointsFormat> {
        match target
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("json") => Ok(PointsFormat::Fdp),
            Some("pts") => Ok(PointsFormat::Ibug),
            _ => Err(Error::bad(
                Place::new(target, ""),
                "landmark files are .json (mien's 66 points) or .pts (iBUG's 68)",
                "name the output e.g. out/me.json",
            )),
        }
    }
}

/// `mien landmarks`: the faces in the picture (largest first; `all`: every
/// face, else the largest alone, found as `--landmarks auto` finds it, so
/// the file renders what `auto` renders) and the picture's size. No face
/// is an error naming the picture.
pub fn find_landmarks(
    face: &Path,
    limits: &Limits,
    all: bool,
) -> Result<(Vec<crate::face::finder::Found>, (u32, u32))> {
    let image = crate::load_image_within(face, limits)?;
    let found = if all {
        crate::face::finder::find_faces(&image)?
    } else {
        crate::face::finder::find_largest_face(&image)?.into_iter().collect()
    };
    if found.is_empty() {
        return Err(crate::face::finder::no_face(face));
    }
    Ok((found, image.dimensions()))
}

/// A found face as a landmark file's text, and what mien's checks say of
/// its points (None when they pass; the file is still worth writing, to fix
/// by hand).
pub fn landmark_file(
    found: &crate::face::finder::Found,
    format: PointsFormat,
    (w, h): (u32, u32),
    target: &Path,
) -> (String, Option<String>) {
    use crate::face::finder::mapping;
    let fdp = mapping::to_fdp(&found.mesh);
    let check = crate::face::Face::new(fdp.clone(), w, h, target)
        .err()
        .map(|e| e.to_string());
    let text = match format {
        PointsFormat::Fdp => {
            serde_json::to_string_pretty(&FdpFile::from_landmarks(&fdp, w, h)).expect("an FDP file serialises") + "\n"
        }
        PointsFormat::Ibug => crate::face::to_pts(&mapping::to_ibug(&found.mesh)),
    };
    (text, check)
}

/// Where `mien landmarks --all` writes face `index` (0 = the largest):
/// the output itself, then NAME-2.EXT, NAME-3.EXT…
pub fn nth_output(target: &Path, index: usize) -> PathBuf {
    if index == 0 {
        return target.to_path_buf();
    }
    let stem = target
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = target
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    target.with_file_name(format!("{stem}-{}{ext}", index + 1))
}

/// `mien render --preset`: checks the clip against the preset and fits it
/// into the budget, writing the result atomically (`check`: only the
/// checks). None when only checked.
pub fn render_preset(
    preset: &crate::sticker::Preset,
    tl: &Timeline,
    profiles: &Profiles,
    reload: &dyn Fn(f64) -> Result<Timeline>,
    check: bool,
) -> Result<Option<crate::sticker::Fitted>> {
    let wanted = match preset.format.as_str() {
        "apng" => crate::clip::Format::Apng,
        "gif" => crate::clip::Format::Gif,
        "webm" => crate::clip::Format::Webm,
        _ => crate::clip::Format::Webp,
    };
    if tl.format() != wanted {
        return Err(Error::bad(
            Place::new(tl.output(), ""),
            format!("the {} preset writes a .{} file", preset.name, preset.extension()),
            format!("name the output e.g. out/sticker.{}", preset.extension()),
        ));
    }
    preset.check_length(tl)?;
    if check {
        crate::render::load_subject(tl)?;
        return Ok(None);
    }
    let out = crate::encode::write::Output::create(tl.output())?;
    let fitted = crate::sticker::fit(preset, tl, profiles, reload)?;
    {
        use std::io::Write;
        let mut w = out.writer()?;
        w.write_all(&fitted.bytes).map_err(|e| Error::write(tl.output(), e))?;
    }
    out.commit()?;
    Ok(Some(fitted))
}

/// What `--fit-duration` did, for the summary (empty if nothing).
pub fn fitted_note(tl: &Timeline) -> String {
    use crate::motion::timeline::FitDuration;
    match tl.fitted_from() {
        Some((from, FitDuration::Speed)) => format!(
            " (played {:.2}× as fast: {from:.2} s in {:.2} s)",
            from / tl.duration(),
            tl.duration()
        ),
        Some((from, FitDuration::Cut)) => format!(" (cut at {:.2} s of {from:.2} s)", tl.duration()),
        None => String::new(),
    }
}

/// Why a preset render's frame rate is not the clip's (empty if it is).
pub fn rate_note(preset: &crate::sticker::Preset, clip_fps: f64, duration: f64, fps: f64) -> String {
    if fps == clip_fps {
        return String::new();
    }
    let first = preset.frame_rates(clip_fps, duration)[0];
    if fps < first {
        return format!(" (lowered from {first} fps to fit the budget)");
    }
    let cap = clip_fps.min(preset.fps_max);
    if fps == cap {
        return format!(" (the preset's most is {cap} fps)");
    }
    if let Some(n) = preset.frames_max
        && fps >= f64::from(n) / duration - 1e-9
    {
        return format!(" (the preset takes at most {n} frames)");
    }
    let unit = match preset.delay_unit() {
        Some(u) if u >= 0.01 => "hundredths of a second",
        _ => "milliseconds",
    };
    format!(" ({cap} fps is no whole number of {unit} a frame; {fps} fps gives every frame the same)")
}

/// The line that ends a preset render.
pub fn preset_line(preset: &crate::sticker::Preset, tl: &Timeline, fitted: Option<&crate::sticker::Fitted>) -> String {
    let Some(f) = fitted else {
        return format!(
            "{}: ok for the {} preset ({:.2} s)",
            tl.file().display(),
            preset.name,
            tl.duration()
        );
    };
    format!(
        "wrote {} for {}{}: {}, {} fps{}, {}×{}, {} frames, {} of {} bytes ({} encodings tried)\n  upload: {}",
        tl.output().display(),
        preset.name,
        fitted_note(tl),
        f.setting,
        f.fps,
        rate_note(preset, tl.fps().get(), tl.duration(), f.fps),
        f.side,
        f.side,
        f.frames,
        f.bytes.len(),
        preset.bytes_max,
        f.tried.len(),
        preset.upload
    )
}

/// What `mien pack` makes: one sticker per expression and per timeline.
#[derive(Debug, Clone)]
pub struct PackJob {
    pub face: PathBuf,
    pub landmarks: PathBuf,
    /// A file of regions that must not bend (docs/points.md).
    pub rigid: Option<PathBuf>,
    pub preset: String,
    /// Expression names; empty with no timelines means all.
    pub expressions: Vec<String>,
    pub timelines: Option<PathBuf>,
    pub out: PathBuf,
    /// A timeline longer than the preset allows: sped up or cut (None:
    /// refused).
    pub fit_duration: Option<crate::motion::timeline::FitDuration>,
    /// A byte budget instead of the preset's.
    pub budget: Option<u64>,
}

/// A sticker of the pack to make: its name, its timeline's text (or file)
/// and its emoji.
struct PackItem {
    name: String,
    timeline: PathBuf,
    text: String,
    emoji: String,
}

/// `mien pack`: renders every sticker whose inputs changed since the last
/// run (the others are kept), the tray icon where the platform needs one,
/// and `manifest.json`. `report` hears one line a sticker.
pub fn pack(
    job: &PackJob,
    profiles: &Profiles,
    limits: &Limits,
    report: &mut dyn FnMut(String),
) -> Result<crate::sticker::Manifest> {
    use crate::sticker::{self, Manifest, PackEntry};
    let mut preset = sticker::preset(&job.preset)?;
    preset.check_supported()?;
    if let Some(b) = job.budget {
        preset.bytes_max = b;
    }
    if job.out.exists() && !job.out.is_dir() {
        return Err(Error::bad(
            Place::new(&job.out, ""),
            "the pack's output is a file",
            "give a folder, e.g. -o out/pack/",
        ));
    }
    let face = std::path::absolute(&job.face).map_err(|e| Error::io(&job.face, "cannot find", e))?;
    let landmarks = if crate::face::finder::is_auto(&job.landmarks) {
        job.landmarks.clone()
    } else {
        std::path::absolute(&job.landmarks).map_err(|e| Error::io(&job.landmarks, "cannot find", e))?
    };
    // What every sticker is made from, for the digests.
    let mut face_bytes = Vec::new();
    {
        use std::io::Read;
        crate::input::open_media(&face, "the face picture", limits)?
            .take(limits.media_bytes)
            .read_to_end(&mut face_bytes)
            .map_err(|e| Error::io(&face, "cannot read", e))?;
    }
    let mut landmark_bytes = if crate::face::finder::is_auto(&landmarks) {
        b"auto".to_vec()
    } else {
        crate::input::read_text(&landmarks, "the landmark file", limits)?.into_bytes()
    };
    // The rigid regions are part of the points: a sticker is made again
    // when they change.
    let rigid = match &job.rigid {
        Some(r) => {
            let r = std::path::absolute(r).map_err(|e| Error::io(r, "cannot find", e))?;
            landmark_bytes.extend(b"\nrigid:\n");
            landmark_bytes.extend(crate::input::read_text(&r, "the rigid regions file", limits)?.into_bytes());
            Some(r)
        }
        None => None,
    };
    let preset_text = format!("{preset:?}");
    let mut items = Vec::new();
    let every = job.expressions.is_empty() && job.timelines.is_none();
    let names: Vec<String> = match &preset.set_sizes {
        // A platform that takes sets of fixed sizes gets the largest that
        // the built-in expressions fill, in the order people send them.
        Some(sizes) if every => {
            let n = sizes
                .iter()
                .copied()
                .filter(|&n| n <= profiles.expressions.len())
                .max()
                .unwrap_or(0);
            let known: Vec<&str> = profiles.expressions.iter().map(|p| p.name.as_str()).collect();
            let mut order: Vec<&str> = crate::sticker::SET_ORDER
                .into_iter()
                .filter(|e| known.contains(e))
                .collect();
            order.extend(known.iter().filter(|e| !crate::sticker::SET_ORDER.contains(e)));
            order.into_iter().take(n).map(String::from).collect()
        }
        _ if every => profiles.expressions.iter().map(|e| e.name.clone()).collect(),
        _ => job.expressions.clone(),
    };
    for name in names {
        profiles.expression(&name, Place::new("--expressions", name.clone()))?;
        items.push(PackItem {
            timeline: PathBuf::from(format!("{name} (a mien pack sticker).toml")),
            text: sticker::expression_timeline(&face, &landmarks, rigid.as_deref(), &name),
            emoji: sticker::emoji_for(&name).into(),
            name,
        });
    }
    if let Some(dir) = &job.timelines {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, "cannot read the timelines folder", e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml" || x == "json"))
            .collect();
        files.sort();
        for f in files {
            let name = f
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            items.push(PackItem {
                text: crate::input::read_text(&f, "the timeline", limits)?,
                timeline: f,
                emoji: "🙂".into(),
                name,
            });
        }
    }
    if let Some(sizes) = &preset.set_sizes
        && !sizes.contains(&items.len())
    {
        let sizes: Vec<String> = sizes.iter().map(|n| n.to_string()).collect();
        return Err(Error::bad(
            Place::new("--expressions", ""),
            format!(
                "the {} preset takes sets of {} stickers; these expressions and timelines make {}",
                preset.name,
                sizes.join(", "),
                items.len()
            ),
            "name that many expressions (--expressions smile,laugh,…) and timelines in all, or leave both out for a set of the built-in expressions",
        ));
    }
    // Every name checked before anything is made.
    std::fs::create_dir_all(&job.out).map_err(|e| Error::io(&job.out, "cannot create the pack's folder", e))?;
    let manifest_path = job.out.join("manifest.json");
    // The old listing, read (bounded) but not as an input: it is rewritten.
    let old: Option<Manifest> = std::fs::File::open(&manifest_path).ok().and_then(|f| {
        use std::io::Read;
        let mut text = String::new();
        f.take(limits.text_bytes).read_to_string(&mut text).ok()?;
        serde_json::from_str(&text).ok()
    });
    let up_to_date = |entry: &PackEntry| {
        let kept = old.as_ref().and_then(|m| {
            m.stickers
                .iter()
                .chain(m.tray.iter())
                .chain(m.main.iter())
                .chain(m.tab.iter())
                .find(|e| e.file == entry.file)
        });
        kept.filter(|k| {
            k.key == entry.key && std::fs::metadata(job.out.join(&k.file)).is_ok_and(|m| m.len() == k.bytes)
        })
        .cloned()
    };
    // The stickers in parallel (each encoder runs on one thread); the
    // listing and the report in the items' order.
    use rayon::prelude::*;
    let made = items
        .par_iter()
        .map(|item| -> Result<(PackEntry, String)> {
            crate::cancel::check()?;
            let file = format!("{}.{}", item.name, preset.extension());
            let target = job.out.join(&file);
            let key = sticker::digest(&[
                &face_bytes,
                &landmark_bytes,
                item.text.as_bytes(),
                preset_text.as_bytes(),
                format!("{:?}", job.fit_duration).as_bytes(),
            ]);
            let probe = PackEntry {
                file: file.clone(),
                source: item.name.clone(),
                emoji: item.emoji.clone(),
                bytes: 0,
                quality: None,
                colours: None,
                fps: 0.0,
                key,
            };
            if let Some(kept) = up_to_date(&probe) {
                return Ok((kept, format!("up to date: {file}")));
            }
            let ov = |fps: Option<f64>| crate::motion::timeline::Overrides {
                output: Some(target.to_string_lossy().into_owned()),
                size: Some(preset.side()),
                fps,
                fit_duration: preset.seconds_max.zip(job.fit_duration),
                limits: *limits,
                ..Default::default()
            };
            let load =
                |fps: Option<f64>| crate::motion::timeline::parse(&item.text, &item.timeline, profiles, &ov(fps));
            let tl = load(None)?;
            let fitted = render_preset(&preset, &tl, profiles, &|f| load(Some(f)), false)?.expect("rendered");
            let mut line = crate::sticker::pack_line(&file, &fitted, preset.bytes_max);
            for w in &fitted.warnings {
                line.push_str(&format!("\n  warning: {w}"));
            }
            Ok((
                PackEntry {
                    bytes: fitted.bytes.len() as u64,
                    quality: fitted.quality,
                    colours: match fitted.setting {
                        crate::sticker::Setting::Colours(n) => Some(n),
                        _ => None,
                    },
                    fps: fitted.fps,
                    ..probe
                },
                line,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut stickers = Vec::new();
    for (entry, line) in made {
        report(line);
        stickers.push(entry);
    }
    let icons = Icons {
        face: &face,
        landmarks: &landmarks,
        rigid: rigid.as_deref(),
        out: &job.out,
        profiles,
        limits,
        face_bytes: &face_bytes,
        landmark_bytes: &landmark_bytes,
    };
    let tray = match (preset.tray_side, preset.tray_bytes_max) {
        (Some(side), Some(max)) => {
            Some(icons.make("tray.png", "tray icon", [side, side], Some(max), &up_to_date, report)?)
        }
        _ => None,
    };
    let main = match preset.main_image {
        Some(size) => Some(icons.make("main.png", "main image", size, None, &up_to_date, report)?),
        None => None,
    };
    let tab = match preset.tab_image {
        Some(size) => Some(icons.make("tab.png", "tab image", size, None, &up_to_date, report)?),
        None => None,
    };
    let manifest = Manifest {
        format: "mien-pack".into(),
        preset: preset.name.clone(),
        upload: preset.upload.clone(),
        tray,
        main,
        tab,
        stickers,
    };
    let json = serde_json::to_string_pretty(&manifest).expect("a manifest serialises") + "\n";
    crate::encode::write::write_atomic(&manifest_path, json.as_bytes())?;
    Ok(manifest)
}

/// What a pack's still images (tray icon, main and tab images) are made from.
struct Icons<'a> {
    face: &'a Path,
    landmarks: &'a Path,
    rigid: Option<&'a Path>,
    out: &'a Path,
    profiles: &'a Profiles,
    limits: &'a Limits,
    face_bytes: &'a [u8],
    landmark_bytes: &'a [u8],
}

impl Icons<'_> {
    /// `file`: the smiling face as a PNG of `size` (width, height; the face
    /// square on the shorter side, centred on a transparent canvas),
    /// within `max` bytes where the platform sets a budget.
    fn make(
        &self,
        file: &str,
        what: &str,
        size: [u32; 2],
        max: Option<u64>,
        up_to_date: &dyn Fn(&crate::sticker::PackEntry) -> Option<crate::sticker::PackEntry>,
        report: &mut dyn FnMut(String),
    ) -> Result<crate::sticker::PackEntry> {
        let [width, height] = size;
        let side = width.min(height);
        let text = format!(
            "{}fps = 25\nduration = 0.04\nsize = {side}\n[[keys]]\nat = 0.0\nexpression = \"smile\"\n",
            crate::sticker::face_lines(self.face, self.landmarks, self.rigid)
        );
        let budget = max.unwrap_or(u64::MAX);
        let entry = crate::sticker::PackEntry {
            file: file.into(),
            source: "smile".into(),
            emoji: String::new(),
            bytes: 0,
            quality: None,
            colours: None,
            fps: 0.0,
            key: crate::sticker::digest(&[
                self.face_bytes,
                self.landmark_bytes,
                text.as_bytes(),
                &budget.to_le_bytes(),
                format!("{width}x{height}").as_bytes(),
            ]),
        };
        if let Some(kept) = up_to_date(&entry) {
            report(format!("up to date: {file}"));
            return Ok(kept);
        }
        let target = self.out.join(file);
        let ov = crate::motion::timeline::Overrides {
            output: Some(self.out.join("icon.gif").to_string_lossy().into_owned()),
            limits: *self.limits,
            ..Default::default()
        };
        let tl = crate::motion::timeline::parse(&text, &self.out.join("icon.toml"), self.profiles, &ov)?;
        let face = crate::sticker::render_frames(&tl, self.profiles)?.remove(0);
        let mut canvas = image::RgbaImage::new(width, height);
        image::imageops::overlay(
            &mut canvas,
            &face,
            i64::from((width - side) / 2),
            i64::from((height - side) / 2),
        );
        let mut png = Vec::new();
        canvas
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| Error::Image {
                file: target.clone(),
                action: "cannot encode",
                source: e,
            })?;
        if png.len() as u64 > budget {
            return Err(Error::bad(
                Place::new(&target, ""),
                format!("the {what} is {} bytes, over its {budget}", png.len()),
                "use a simpler picture",
            ));
        }
        crate::encode::write::write_atomic(&target, &png)?;
        let of = max.map(|m| format!(", {} of {m} bytes", png.len())).unwrap_or_default();
        report(format!("made {file}: {width}×{height}{of}"));
        Ok(crate::sticker::PackEntry {
            bytes: png.len() as u64,
            ..entry
        })
    }
}
