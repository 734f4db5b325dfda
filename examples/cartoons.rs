//! Writes the test cartoons (mien::cartoons) as PNG + FDP JSON files into a
//! folder, so `mien sheet` and `mien still` can be run on them by hand:
//!
//! ```text
//! cargo run --example cartoons -- out/cartoons
//! mien sheet --face out/cartoons/flat.png --landmarks out/cartoons/flat.json -o out/flat-sheet.png
//! ```

use std::path::PathBuf;

use mien::cartoons::{self, Style};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "out/cartoons".into()));
    std::fs::create_dir_all(&dir)?;
    let flat = cartoons::landmarks(Style::Flat);
    let mut faces = vec![];
    for style in Style::ALL {
        faces.push((style.name().to_string(), style, cartoons::landmarks(style)));
    }
    faces.push(("flat-turned".into(), Style::Flat, cartoons::turned(&flat, 30.0)));
    faces.push(("flat-short-chin".into(), Style::Flat, cartoons::short_chin(&flat, 0.45)));
    for (name, style, points) in faces {
        let image = cartoons::draw_points(style, &points);
        image.save(dir.join(format!("{name}.png")))?;
        let json = serde_json::to_string_pretty(&mien::face::FdpFile::from_landmarks(
            &points,
            image.width(),
            image.height(),
        ))? + "\n";
        std::fs::write(dir.join(format!("{name}.json")), json)?;
        println!("{}", dir.join(format!("{name}.png")).display());
    }
    Ok(())
}
