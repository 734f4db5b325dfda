//! Any text as a timeline (TOML and JSON): an error or a timeline, never a panic.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use mien::motion::profile::Profiles;
use mien::motion::timeline::{Overrides, parse};

fuzz_target!(|data: &[u8]| {
    static PROFILES: OnceLock<Profiles> = OnceLock::new();
    let profiles = PROFILES.get_or_init(|| Profiles::builtin().unwrap());
    if let Ok(text) = std::str::from_utf8(data) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../timelines");
        for name in ["fuzz.toml", "fuzz.json"] {
            if let Ok(tl) = parse(text, &dir.join(name), profiles, &Overrides::default()) {
                // Sampling the resolved timeline must not panic either.
                let seq = mien::motion::sequence::Sequence::new(&tl);
                for i in 0..tl.frame_count().min(200) {
                    let _ = seq.at(tl.frame_time(i));
                }
            }
        }
    }
});
