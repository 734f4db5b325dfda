//! Any text as an iBUG .pts or a mien FDP JSON file, validated as a face.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use mien::face::{Face, from_ibug, parse_fdp_json, parse_pts};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(points) = parse_pts(text, Path::new("fuzz.pts")) {
            let l = from_ibug(&points);
            if let Ok(face) = Face::new(l, 1024, 1024, Path::new("fuzz.pts")) {
                let _ = mien::picture::mesh::Mesh::build(&face);
            }
        }
        if let Ok((l, _)) = parse_fdp_json(text, Path::new("fuzz.json"))
            && let Ok(face) = Face::new(l, 1024, 1024, Path::new("fuzz.json"))
        {
            let _ = mien::picture::mesh::Mesh::build(&face);
        }
    }
});
