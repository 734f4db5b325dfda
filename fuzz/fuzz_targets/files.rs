//! Any bytes as a file on disk, read by every loader through mien's bounded
//! reader (with a small bound, so the limit path is taken too): timelines
//! (TOML, JSON), landmark files, lip-sync files, WAV recordings, pictures.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("mien-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let limits = mien::limits::Limits {
        text_bytes: 4096,
        media_bytes: 1 << 20,
        image_pixels: 1 << 20,
        ..Default::default()
    };
    static PROFILES: std::sync::OnceLock<mien::motion::profile::Profiles> = std::sync::OnceLock::new();
    let profiles = PROFILES.get_or_init(|| mien::motion::profile::Profiles::builtin().expect("built-in profiles"));
    let ov = mien::motion::timeline::Overrides {
        limits,
        ..Default::default()
    };
    for name in ["t.toml", "t.json", "l.json", "l.pts", "c.tsv", "c.xml", "c.dat", "a.wav", "f.png", "f.jpg"] {
        let path = dir.join(name);
        if std::fs::write(&path, data).is_err() {
            return;
        }
        let _ = match name {
            "t.toml" | "t.json" => mien::motion::timeline::load(&path, profiles, &ov).map(drop),
            "l.json" | "l.pts" => mien::face::load_landmarks(&path, &limits).map(drop),
            "c.tsv" | "c.xml" | "c.dat" => mien::motion::lipsync::load(&path, profiles, 0.0, 24.0, &limits).map(drop),
            "a.wav" => mien::motion::audio::load_wav(&path, 0.0, &limits).map(drop),
            _ => mien::load_image_within(&path, &limits).map(drop),
        };
    }
});
