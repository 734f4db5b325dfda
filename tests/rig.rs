//! Each of the 31 FAPs, stepped a little from neutral, moves exactly its
//! control points (and the points SPEC §3 says follow them), in its
//! direction, by the amount SPEC gives — on the upright sample face and on a
//! tilted copy. The expected displacements are worked out here from SPEC's
//! formulas, not taken from the rig.

mod common;

use glam::Vec2;
use mien::face::{Face, LOWER_LIP, N_POINTS, UPPER_LIP};
use mien::motion::fap::{FAPS, Fap, FapVector};
use mien::motion::rig::{RigParams, pose};

/// Expected displacement of every point for `fap` stepped by `step`.
fn expected(face: &Face, rig: &RigParams, fap: Fap, step: f32, up: Vec2, h: Vec2) -> [Vec2; N_POINTS] {
    let l = &face.landmarks();
    let u = &face.fapu();
    let p = |id: u8| l.get(id);
    let mut d = [Vec2::ZERO; N_POINTS];
    let mut add = |id: u8, v: Vec2| d[id as usize - 1] += v;
    let mid_eyes = (l.mean(27..=32) + l.mean(33..=38)) * 0.5;
    let mouth_c = (p(57) + p(65)) * 0.5;
    let across = |q: Vec2| (q - mouth_c).dot(h);
    // Perpendicular offset of q from the line a–b (the lid rule's p − f).
    let off_line = |q: Vec2, a: u8, b: u8| {
        let dir = (p(b) - p(a)).normalize();
        let f = p(a) + dir * (q - p(a)).dot(dir);
        q - f
    };
    let n = fap.number();
    match n {
        31..=36 => {
            let (ids, side): (&[u8], usize) = match n {
                31 => (&[24, 25], 0),
                32 => (&[19, 20], 1),
                33 => (&[23, 26], 0),
                34 => (&[18, 21], 1),
                35 => (&[22], 0),
                _ => (&[17], 1),
            };
            for &id in ids {
                add(id, up * step * rig.k_brow * u.brh[side]);
            }
        }
        37 | 38 => {
            let (tip, lower) = if n == 37 { (24, 25) } else { (19, 20) };
            let shift = h * step * (p(tip) - mid_eyes).dot(h);
            add(tip, shift);
            add(lower, shift);
        }
        19..=22 => {
            let (ids, corners, iris): ([u8; 2], (u8, u8), u8) = match n {
                19 => ([34, 35], (33, 36), 48),
                20 => ([28, 29], (27, 30), 47),
                21 => ([37, 38], (33, 36), 48),
                _ => ([31, 32], (27, 30), 47),
            };
            for id in ids {
                add(id, off_line(p(id), corners.0, corners.1) * step);
            }
            if rig.iris_follow_lids && step < 0.0 {
                add(iris, off_line(p(iris), corners.0, corners.1) * step);
            }
        }
        6 | 7 | 53 | 54 => {
            let left = n == 6 || n == 53;
            let (corners, mids) = if left {
                ([55, 63], [54, 56, 62, 64])
            } else {
                ([51, 59], [52, 58, 60, 66])
            };
            for id in corners {
                add(id, h * step * across(p(id)));
            }
            for id in mids {
                add(id, h * step * rig.wide_follow * across(p(id)));
            }
            // 53 and 61 take the mean of their outer neighbours.
            let (m53, m61) = if left { (54, 62) } else { (52, 60) };
            add(53, h * 0.5 * step * rig.wide_follow * across(p(m53)));
            add(61, h * 0.5 * step * rig.wide_follow * across(p(m61)));
        }
        12 | 13 | 59 | 60 => {
            let left = n == 12 || n == 59;
            let lift = up * step * rig.k_smile * u.mh;
            let (corners, mids, cheek) = if left {
                ([55, 63], [54, 56, 62, 64], 50)
            } else {
                ([51, 59], [52, 58, 60, 66], 49)
            };
            for id in corners {
                add(id, lift);
            }
            for id in mids {
                add(id, lift * rig.smile_follow);
            }
            add(cheek, lift * rig.cheek_follow);
            add(53, lift * rig.smile_follow * 0.5);
            add(61, lift * rig.smile_follow * 0.5);
        }
        55..=58 => {
            let (id, upper, k, follower) = match n {
                55 => (54, true, 1, 53),
                56 => (52, true, 0, 53),
                57 => (62, false, 3, 61),
                _ => (60, false, 2, 61),
            };
            let c = if upper { l.mean(UPPER_LIP) } else { l.mean(LOWER_LIP) };
            let move_ = (p(id) - c).normalize() * step * rig.k_sneer * u.sns[k];
            add(id, move_);
            add(follower, move_ * 0.5);
        }
        3 => {
            let drop = -up * step * u.mns;
            for (ids, w) in [
                (&[8u8, 9, 10][..], rig.jaw_chin),
                (&[7, 11][..], rig.jaw_contour_near),
                (&[6, 12][..], rig.jaw_contour_far),
                (&[61, 65][..], rig.jaw_lip_mid),
                (&[60, 62, 64, 66][..], rig.jaw_lip_side),
                (&[59, 63][..], rig.jaw_lip_corner),
            ] {
                for &id in ids {
                    add(id, drop * w);
                }
            }
        }
        4 | 8 | 9 => {
            let id = match n {
                4 => 57,
                8 => 56,
                _ => 58,
            };
            let m = -up * step * rig.k_lip * u.lips;
            add(id, m);
            match id {
                57 => add(53, m), // 53 takes the vertical motion of 57
                56 => {
                    add(54, m * rig.inner_follow);
                    add(53, m * rig.inner_follow * 0.5); // mean of 52 and 54
                }
                _ => {
                    add(52, m * rig.inner_follow);
                    add(53, m * rig.inner_follow * 0.5);
                }
            }
        }
        5 | 10 | 11 => {
            let id = match n {
                5 => 65,
                10 => 64,
                _ => 66,
            };
            let m = up * step * rig.k_lip * u.lips;
            add(id, m);
            match id {
                65 => add(61, m),
                64 => {
                    add(62, m * rig.inner_follow);
                    add(61, m * rig.inner_follow * 0.5);
                }
                _ => {
                    add(60, m * rig.inner_follow);
                    add(61, m * rig.inner_follow * 0.5);
                }
            }
        }
        _ => unreachable!("FAP {n} is not one of the 31"),
    }
    d
}

/// docs/faps.md, "A round lower lip", applied to the displacements `d`:
/// where a lower lip line's mid point (61, 65) drops below its corners'
/// line (59–63) by e, each side point at across position s (0 at the mid
/// point, 1 at a corner) drops at least e × √(1 − s²).
fn rounded(face: &Face, mut d: [Vec2; N_POINTS], up: Vec2) -> [Vec2; N_POINTS] {
    let p = |id: u8| face.landmarks().get(id);
    let (a, b) = (p(59), p(63));
    let across = (b - a).normalize();
    let t = |id: u8| (p(id) - a).dot(across) / (b - a).dot(across);
    let down = -up;
    // The lower lip is rounded by as much as its middle dropped more than
    // the upper lip's middle above it.
    for (mid, above, sides) in [(61u8, 53u8, [60u8, 62]), (65, 57, [66, 64])] {
        let below = |id: u8, d: &[Vec2; N_POINTS]| {
            let k = t(id);
            (d[id as usize - 1] - (d[58] + (d[62] - d[58]) * k)).dot(down)
        };
        let e = below(mid, &d) - below(above, &d).max(0.0);
        if e <= 0.0 {
            continue;
        }
        let tm = t(mid);
        for id in sides {
            let k = t(id);
            let s = if k < tm { (tm - k) / tm } else { (k - tm) / (1.0 - tm) };
            let want = e * (1.0 - s * s).max(0.0).sqrt();
            let have = below(id, &d);
            if have < want {
                d[id as usize - 1] += down * (want - have);
            }
        }
    }
    d
}

/// The step that moves each FAP "its way": open, raise, widen, lift, sneer.
fn step_for(fap: Fap) -> f32 {
    match fap.number() {
        19..=22 => -0.1,        // closing
        4 | 5 | 8..=11 => -0.1, // opening the inner lips
        37 | 38 => -0.1,        // squeezing together
        _ => 0.1,
    }
}

fn check_all(face: &Face, rig: &RigParams, up: Vec2, h: Vec2, label: &str) {
    for info in FAPS.iter() {
        let step = step_for(info.fap);
        let mut v = FapVector::neutral();
        v.set(info.fap, info.neutral + step);
        let posed = pose(face, rig, &v);
        let want = rounded(face, expected(face, rig, info.fap, step, up, h), up);
        let mut moved = 0;
        for id in 1..=N_POINTS as u8 {
            let got = posed[id as usize - 1] - face.landmarks().get(id);
            let exp = want[id as usize - 1];
            assert!(
                got.distance(exp) < 1e-3,
                "{label}: {} (F{}) point {id}: moved {got}, SPEC says {exp}",
                info.name,
                info.number
            );
            if exp.length() > 1e-3 {
                moved += 1;
            }
        }
        // The control points the seed names all move.
        for &id in info.points {
            assert!(
                want[id as usize - 1].length() > 0.05,
                "{label}: {} leaves its control point {id} put",
                info.name
            );
        }
        assert!(moved >= info.points.len(), "{label}: {}", info.name);
    }
}

#[test]
fn every_fap_moves_its_points_by_spec_on_the_upright_face() {
    let face = common::sample_face();
    for (rig, label) in [
        (RigParams::default(), "SPEC defaults"),
        (common::profiles().rig, "profiles/rig.toml"),
    ] {
        check_all(&face, &rig, Vec2::new(0.0, -1.0), Vec2::X, label);
    }
}

#[test]
fn every_fap_moves_its_points_by_spec_on_a_tilted_face() {
    for deg in [25.0, -40.0] {
        let (face, up, h) = common::tilted_face(deg);
        assert!(
            face.axes().up.distance(up) < 1e-4,
            "face up axis {} vs {up}",
            face.axes().up
        );
        assert!(face.axes().horizontal.distance(h) < 1e-4);
        for (rig, label) in [
            (RigParams::default(), "SPEC defaults"),
            (common::profiles().rig, "profiles/rig.toml"),
        ] {
            check_all(&face, &rig, up, h, &format!("{label}, tilted {deg}°"));
        }
    }
}

#[test]
fn directions_read_as_named() {
    // Upright face, image y grows downward.
    let face = common::sample_face();
    let rig = common::profiles().rig;
    let moved = |fap: Fap, value: f32, id: u8| {
        let mut v = FapVector::neutral();
        v.set(fap, value);
        pose(&face, &rig, &v)[id as usize - 1] - face.landmarks().get(id)
    };
    assert!(moved(Fap::OpenJaw, 0.5, 9).y > 10.0, "jaw opens downward");
    assert!(moved(Fap::RaiseLIEyebrow, 1.0, 24).y < -10.0, "brow raises upward");
    assert!(moved(Fap::RaiseLCornerlip, 1.3, 55).y < -5.0, "smile lifts the corner");
    // Subject's left corner (55) is on the image's right: widening moves it right.
    assert!(moved(Fap::StretchLCornerlip, 1.3, 55).x > 5.0);
    assert!(moved(Fap::StretchRCornerlip, 1.3, 51).x < -5.0);
    // Squeeze pulls the inner brow tips toward the midline.
    assert!(moved(Fap::SqueezeLEyebrow, 0.5, 24).x < -5.0);
    assert!(moved(Fap::SqueezeREyebrow, 0.5, 19).x > 5.0);
    // Closing the top lid moves it down, the bottom lid up.
    assert!(moved(Fap::CloseTREyelid, 0.0, 28).y > 5.0);
    assert!(moved(Fap::CloseBREyelid, 0.0, 31).y < -5.0);
}

#[test]
fn displacement_is_linear_in_the_value() {
    let face = common::sample_face();
    let rig = common::profiles().rig;
    let neutral = face.landmarks().positions();
    for info in FAPS.iter() {
        let step = step_for(info.fap);
        let at = |k: f32| {
            let mut v = FapVector::neutral();
            v.set(info.fap, info.neutral + k * step);
            pose(&face, &rig, &v)
        };
        let (one, two) = (at(1.0), at(2.0));
        for i in 0..N_POINTS {
            let (d1, d2) = (one[i] - neutral[i], two[i] - neutral[i]);
            assert!(
                d2.distance(d1 * 2.0) < 1e-3,
                "{} point {}: {d1} then {d2}",
                info.name,
                i + 1
            );
        }
    }
}

#[test]
fn neutral_moves_nothing() {
    let face = common::sample_face();
    let posed = pose(&face, &common::profiles().rig, &FapVector::neutral());
    assert_eq!(&posed, face.landmarks().positions());
}

#[test]
fn shut_lids_meet_on_the_corner_line() {
    let face = common::sample_face();
    let mut v = FapVector::neutral();
    for f in [Fap::CloseTREyelid, Fap::CloseBREyelid] {
        v.set(f, 0.0);
    }
    let posed = pose(&face, &common::profiles().rig, &v);
    let (a, b) = (face.landmarks().get(27), face.landmarks().get(30));
    let normal = (b - a).normalize().perp();
    for id in [28, 29, 31, 32] {
        let off = (posed[id as usize - 1] - a).dot(normal);
        assert!(off.abs() < 1e-3, "lid point {id} is {off} px off the corner line");
    }
}
