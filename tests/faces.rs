//! Expressions on faces unlike the sample: the cartoons in other styles, a
//! head turned 30°, a short chin, a face with a brightly coloured iris. On
//! each, every named region (mouth corners, lids, brows) gets at least 95 %
//! of the motion its profile asks for (the fold guard holds back only what
//! folds), shut eyes are covered by their lids, and a half-closed eye shows
//! its iris clipped, not squashed.

mod common;

use std::path::Path;

use glam::Vec2;
use image::{Rgba, RgbaImage};
use mien::Subject;
use mien::cartoons::{self, Style};
use mien::face::Landmarks;
use mien::motion::fap::{Fap, FapVector};
use mien::motion::rig;

fn subject(image: RgbaImage, landmarks: Landmarks) -> Subject {
    Subject::new(image, landmarks, Path::new("test.png"), Path::new("test.json")).unwrap()
}

/// A face drawn from reshaped points, its points given as a user's iBUG
/// file would give them (so the cheeks, brow edges and forehead are
/// mien's own estimates, as on a photo).
fn drawn_from_ibug(style: Style, l: &Landmarks) -> Subject {
    let ibug = common::ibug_from(l, 0.0);
    subject(cartoons::draw_points(style, l), mien::face::from_ibug(&ibug))
}

/// The test faces: name, subject.
fn faces() -> Vec<(String, Subject)> {
    let flat = cartoons::landmarks(Style::Flat);
    let sample = mien::sample::landmarks();
    let mut out = vec![("sample".to_string(), common::sample_subject())];
    for style in Style::ALL {
        out.push((style.name().into(), common::cartoon_subject(style)));
    }
    out.push((
        "flat turned 30°".into(),
        drawn_from_ibug(Style::Flat, &cartoons::turned(&flat, 30.0)),
    ));
    out.push((
        "flat turned −30°".into(),
        drawn_from_ibug(Style::Flat, &cartoons::turned(&flat, -30.0)),
    ));
    out.push((
        "line art turned 30°".into(),
        drawn_from_ibug(
            Style::LineArt,
            &cartoons::turned(&cartoons::landmarks(Style::LineArt), 30.0),
        ),
    ));
    out.push((
        "flat, short chin".into(),
        drawn_from_ibug(Style::Flat, &cartoons::short_chin(&flat, 0.45)),
    ));
    out.push((
        "sample, short chin".into(),
        subject(
            cartoons::draw_points(Style::Flat, &cartoons::short_chin(&sample, 0.45)),
            cartoons::short_chin(&sample, 0.45),
        ),
    ));
    out
}

/// The named regions: (name, point IDs).
const REGIONS: [(&str, &[u8]); 8] = [
    ("right mouth corner", &[51, 59]),
    ("left mouth corner", &[55, 63]),
    ("right upper lid", &[28, 29]),
    ("left upper lid", &[34, 35]),
    ("right lower lid", &[31, 32]),
    ("left lower lid", &[37, 38]),
    ("right brow", &[17, 18, 19]),
    ("left brow", &[22, 23, 24]),
];

#[test]
fn every_region_gets_its_motion_on_the_cartoons_and_turned_faces() {
    let profiles = common::profiles();
    let all: Vec<_> = profiles.expressions.iter().chain(&profiles.visemes).collect();
    let mut failures = Vec::new();
    for (name, s) in faces() {
        let neutral = s.face().landmarks().positions();
        for p in &all {
            let asked = rig::pose(s.face(), &profiles.rig, &p.faps);
            let got = s.pose(&profiles.rig, &p.faps);
            for (region, ids) in REGIONS {
                let mean = |q: &[Vec2; 66]| {
                    ids.iter()
                        .map(|&id| q[id as usize - 1] - neutral[id as usize - 1])
                        .sum::<Vec2>()
                        / ids.len() as f32
                };
                let (want, have) = (mean(&asked), mean(got.points()));
                if want.length() < 0.5 {
                    continue;
                }
                let share = have.dot(want) / want.length_squared();
                if share < 0.95 {
                    failures.push(format!(
                        "{name}, {}: {region} moves {:.0} % of {:.1} px",
                        p.name,
                        share * 100.0,
                        want.length()
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} regions held back:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The flat cartoon with a bright green iris (recoloured from its brown).
fn green_eyed() -> (Subject, [u8; 4]) {
    let green = [40, 220, 90, 255];
    let mut img = cartoons::draw(Style::Flat);
    for px in img.pixels_mut() {
        if px.0 == [60, 36, 24, 255] {
            *px = Rgba(green);
        }
    }
    (subject(img, cartoons::landmarks(Style::Flat)), green)
}

fn lids(v: f32, which: &[&str]) -> FapVector {
    let mut faps = FapVector::neutral();
    for side in ["l", "r"] {
        for lid in which {
            faps.set(Fap::from_name(&format!("close_{lid}_{side}_eyelid")).unwrap(), v);
        }
    }
    faps
}

fn near(a: [u8; 4], b: [u8; 4], tol: u8) -> bool {
    (0..3).all(|k| a[k].abs_diff(b[k]) <= tol)
}

/// The pixels of each eye (neutral outline grown by `grow` px): their
/// positions, per eye.
fn eye_pixels(s: &Subject, grow: f32) -> Vec<Vec<(u32, u32)>> {
    let v = s.mesh().vertices();
    s.mesh()
        .eyes()
        .iter()
        .map(|(upper, lower)| {
            let outline: Vec<Vec2> = upper
                .iter()
                .chain(&lower[1..lower.len() - 1])
                .map(|&i| v[i as usize])
                .collect();
            let mut out = Vec::new();
            for y in 0..s.image().height() {
                for x in 0..s.image().width() {
                    if mien::picture::draw::signed_distance(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &outline) < grow
                    {
                        out.push((x, y));
                    }
                }
            }
            out
        })
        .collect()
}

#[test]
fn a_shut_eye_shows_no_iris_or_sclera() {
    let (green, iris) = green_eyed();
    let sample = common::sample_subject();
    // (face, iris colour, sclera colour)
    let cases = [(&green, iris, [250, 250, 250, 255]), (&sample, [0; 4], [0; 4])];
    let rig = common::profiles().rig;
    for (k, (s, iris, sclera)) in cases.into_iter().enumerate() {
        // The iris anywhere near the eye; the sclera inside the eye's
        // opening and up to 2 px beyond it (a round eye white reaching past
        // the lid curves at the corners).
        let (near_eye, opening) = (eye_pixels(s, 3.0), eye_pixels(s, 2.0));
        // The sample: its own iris and sclera colours, read off the picture.
        let (iris, sclera) = if k == 1 {
            let l = s.face().landmarks();
            let c = l.get(47);
            (
                s.image().get_pixel(c.x as u32 + 10, c.y as u32).0,
                s.image().get_pixel(l.get(27).x as u32 + 8, l.get(27).y as u32).0,
            )
        } else {
            (iris, sclera)
        };
        let count = |img: &RgbaImage, colour: [u8; 4], eyes: &[Vec<(u32, u32)>]| -> Vec<usize> {
            eyes.iter()
                .map(|e| {
                    e.iter()
                        .filter(|&&(x, y)| near(img.get_pixel(x, y).0, colour, 30))
                        .count()
                })
                .collect()
        };
        let before = (count(s.image(), iris, &near_eye), count(s.image(), sclera, &opening));
        assert!(
            before.0.iter().all(|&n| n > 100) && before.1.iter().all(|&n| n > 100),
            "case {k}: {before:?} iris and sclera pixels as drawn"
        );
        for v in [0.0, -0.2] {
            let (out, _) = s.render(&rig, &lids(v, &["t", "b"]));
            let after = (count(&out, iris, &near_eye), count(&out, sclera, &opening));
            assert!(
                after.0.iter().chain(&after.1).all(|&n| n <= 3),
                "case {k}, lids at {v}: iris and sclera pixels still showing per eye {after:?}"
            );
        }
    }
}

#[test]
fn a_half_closed_eye_shows_half_its_iris_at_full_width() {
    let (s, iris) = green_eyed();
    let rig = common::profiles().rig;
    let extent = |img: &RgbaImage, pixels: &[(u32, u32)]| {
        let green: Vec<&(u32, u32)> = pixels
            .iter()
            .filter(|&&(x, y)| near(img.get_pixel(x, y).0, iris, 40))
            .collect();
        let (x0, x1) = (
            green.iter().map(|p| p.0).min().unwrap(),
            green.iter().map(|p| p.0).max().unwrap(),
        );
        let (y0, y1) = (
            green.iter().map(|p| p.1).min().unwrap(),
            green.iter().map(|p| p.1).max().unwrap(),
        );
        ((x1 - x0 + 1) as f32, (y1 - y0 + 1) as f32)
    };
    // Upper lids lowered until their middle reaches the iris's centre: each
    // lid point goes to f + v (p − f), f on the corner line (docs/faps.md).
    let l = s.face().landmarks();
    let mut faps = FapVector::neutral();
    for (fap, (a, b), lid, iris) in [
        ("close_t_r_eyelid", (27, 30), [28, 29], 47),
        ("close_t_l_eyelid", (33, 36), [34, 35], 48),
    ] {
        let (a, b) = (l.get(a), l.get(b));
        let normal = (b - a).normalize().perp();
        let off = |p: Vec2| (p - a).dot(normal).abs();
        let lid_off = (off(l.get(lid[0])) + off(l.get(lid[1]))) * 0.5;
        faps.set(Fap::from_name(fap).unwrap(), off(l.get(iris)) / lid_off);
    }
    let (out, _) = s.render(&rig, &faps);
    for pixels in eye_pixels(&s, 1.0) {
        let (w0, h0) = extent(s.image(), &pixels);
        let (w1, h1) = extent(&out, &pixels);
        assert!(
            (0.35..=0.65).contains(&(h1 / h0)),
            "the iris shows {h1} of {h0} px high"
        );
        assert!(w1 >= w0 - 2.0, "the iris shows {w1} of {w0} px wide (squashed)");
    }
}

#[test]
fn closing_lids_stay_ordered_and_fold_nothing() {
    let rig = common::profiles().rig;
    for (name, s) in faces() {
        let up = s.face().axes().up;
        let across = s.face().axes().horizontal;
        for v in [1.0, 0.75, 0.5, 0.25, 0.1, 0.0] {
            for which in [&["t", "b"][..], &["t"][..]] {
                let pose = s.pose(&rig, &lids(v, which));
                let p = pose.vertices();
                assert_eq!(s.mesh().folds(p), 0, "{name}: lids {which:?} at {v} fold the mesh");
                for (upper, lower) in s.mesh().eyes() {
                    let line: Vec<Vec2> = lower
                        .iter()
                        .map(|&i| Vec2::new(p[i as usize].dot(across), p[i as usize].dot(up)))
                        .collect();
                    for &i in &upper[1..upper.len() - 1] {
                        let q = Vec2::new(p[i as usize].dot(across), p[i as usize].dot(up));
                        // The lower lid's height below q.
                        let below = line.windows(2).find_map(|w| {
                            let (a, b) = if w[0].x <= w[1].x { (w[0], w[1]) } else { (w[1], w[0]) };
                            (a.x <= q.x && q.x <= b.x && b.x > a.x)
                                .then(|| a.y + (b.y - a.y) * (q.x - a.x) / (b.x - a.x))
                        });
                        if let Some(h) = below {
                            assert!(
                                q.y >= h - 0.01,
                                "{name}: lids {which:?} at {v}: upper lid vertex {i} is {:.2} px below the lower lid",
                                h - q.y
                            );
                        }
                    }
                }
            }
        }
    }
}

/// On a short chin, no pose brings the lower lip's middle (61) closer to
/// the chin tip (9) than a quarter of their drawn distance
/// (rig::CHIN_GAP_KEPT): the lip never crosses the chin.
#[test]
fn the_lower_lip_never_crosses_a_short_chin() {
    let profiles = common::profiles();
    let l = cartoons::short_chin(&mien::sample::landmarks(), 0.45);
    let s = subject(cartoons::draw_points(Style::Flat, &l), l);
    let up = s.face().axes().up;
    let gap = |p: &[Vec2; 66]| (p[60] - p[8]).dot(up);
    let drawn = gap(s.face().landmarks().positions());
    let mut closest = f32::INFINITY;
    for p in profiles.expressions.iter().chain(&profiles.visemes) {
        for amount in [1.0, 1.5] {
            let posed = rig::pose(s.face(), &profiles.rig, &p.faps.scaled(amount));
            closest = closest.min(gap(&posed) / drawn);
        }
    }
    assert!(
        closest >= rig::CHIN_GAP_KEPT - 1e-3,
        "the lip came within {closest:.3} of its drawn distance to the chin"
    );
    assert!(
        closest < 0.3,
        "no pose came near the chin ({closest:.3}): the test tests nothing"
    );
}

/// An eye drawn without lashes or an outline (the flat cartoon's) still
/// shuts to a line: along the shut lid, a stroke well darker than the lid
/// skin, where before the fallback the lid was plain skin. Eyes drawn with
/// lashes keep their own colour for it.
#[test]
fn an_eye_drawn_without_lashes_shuts_to_a_line() {
    let rig = common::profiles().rig;
    let luma = |c: [u8; 4]| 0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32;
    for (style, darker_than) in [(Style::Flat, 0.6), (Style::LineArt, 0.3)] {
        let s = common::cartoon_subject(style);
        let shut = lids(0.0, &["t", "b"]);
        let (out, _) = s.render(&rig, &shut);
        let pose = s.pose(&rig, &shut);
        for (upper, _) in s.mesh().eyes() {
            // The skin just outside the eye, and the darkest pixel within
            // 1.5 px of the middle third of the shut lid.
            let lid: Vec<Vec2> = upper.iter().map(|&i| pose.vertices()[i as usize]).collect();
            let (a, b) = (lid[0], lid[lid.len() - 1]);
            let skin = luma(
                out.get_pixel(((a.x + b.x) * 0.5) as u32, (a.y.max(b.y) + 0.45 * a.distance(b)) as u32)
                    .0,
            );
            let third = &lid[lid.len() / 3..=2 * lid.len() / 3];
            let darkest = third
                .iter()
                .flat_map(|p| (-1..=1).map(move |d| (p.x as u32, (p.y + d as f32 * 1.5) as u32)))
                .map(|(x, y)| luma(out.get_pixel(x, y).0))
                .fold(f32::MAX, f32::min);
            assert!(
                darkest < darker_than * skin,
                "{}: darkest along the shut lid {darkest:.0}, skin {skin:.0}",
                style.name()
            );
        }
    }
}
