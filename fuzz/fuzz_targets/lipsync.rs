//! Any text as a lip-sync file of every kind, resolved to cues.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use mien::motion::profile::Profiles;

fuzz_target!(|data: &[u8]| {
    static PROFILES: OnceLock<Profiles> = OnceLock::new();
    let profiles = PROFILES.get_or_init(|| Profiles::builtin().unwrap());
    if let Ok(text) = std::str::from_utf8(data) {
        for name in ["f.tsv", "f.json", "f.xml", "f.dat", "f.txt"] {
            let path = Path::new(name);
            if let Ok((kind, cues)) = mien::motion::lipsync::read(path, text, 24.0) {
                let _ = mien::motion::lipsync::resolve(path, kind, &cues, profiles, 0.0);
            }
        }
    }
});
