//! Landmark import: the iBUG 68-point mapping of SPEC §1, mien's FDP JSON,
//! FAPU measured on a known face, and the committed sample face.

mod common;

use std::path::Path;

use glam::Vec2;
use mien::face::{self, Face, FdpFile, from_ibug, parse_fdp_json, parse_pts};

fn close(a: Vec2, b: Vec2) -> bool {
    a.distance(b) < 1e-3
}

#[test]
fn ibug_points_map_as_spec_says() {
    let ib = common::sample_ibug();
    let text = common::pts_text(&ib);
    let parsed = parse_pts(&text, Path::new("t.pts")).unwrap();
    assert_eq!(parsed.len(), 68);
    let l = from_ibug(&parsed);
    // Direct mappings (iBUG 0-based → FDP).
    let direct = [
        (17, 17),
        (19, 18),
        (21, 19),
        (22, 24),
        (24, 23),
        (26, 22),
        (36, 27),
        (37, 28),
        (38, 29),
        (39, 30),
        (40, 31),
        (41, 32),
        (42, 33),
        (43, 34),
        (44, 35),
        (45, 36),
        (46, 37),
        (47, 38),
        (27, 39),
        (29, 40),
        (30, 41),
        (31, 42),
        (32, 43),
        (33, 44),
        (34, 45),
        (35, 46),
        (48, 51),
        (48, 59),
        (50, 52),
        (51, 53),
        (52, 54),
        (54, 55),
        (54, 63),
        (58, 60),
        (57, 61),
        (56, 62),
        (63, 56),
        (62, 57),
        (61, 58),
        (65, 64),
        (66, 65),
        (67, 66),
    ];
    for (i, id) in direct {
        assert!(
            close(l.get(id), ib[i]),
            "iBUG {i} → FDP {id}: {} vs {}",
            l.get(id),
            ib[i]
        );
        assert!(!l.is_derived(id), "FDP {id} is given, not derived");
    }
    // Contour: ends and chin land exactly; the rest is resampled along it.
    assert!(close(l.get(2), ib[0]));
    assert!(close(l.get(9), ib[8]), "the chin iBUG 8 is FDP 9");
    assert!(close(l.get(16), ib[16]));
    let contour_len = |pts: &[Vec2]| pts.windows(2).map(|w| w[0].distance(w[1])).sum::<f32>();
    let half = contour_len(&ib[0..=8]);
    let steps: Vec<f32> = (2..9u8).map(|id| l.get(id).distance(l.get(id + 1))).collect();
    for s in &steps {
        assert!(
            (s - half / 7.0).abs() < 0.05 * half / 7.0 + 0.5,
            "uneven contour step {s} (half {half})"
        );
    }
    // Derived points are marked, and where SPEC puts them.
    for id in [1, 20, 21, 25, 26, 47, 48, 49, 50] {
        assert!(l.is_derived(id), "FDP {id} should be marked derived");
    }
    assert!(close(l.get(47), l.mean(27..=32)), "right iris = right eye centroid");
    assert!(close(l.get(48), l.mean(33..=38)));
    // Lower brow edge: 0.18 × the brow–eye gap below the upper edge.
    let gap = l.mean([17, 18, 19]).distance((l.get(28) + l.get(29)) * 0.5);
    assert!(close(l.get(20), l.get(19) + Vec2::new(0.0, 0.18 * gap)));
    assert!(close(l.get(21), l.get(18) + Vec2::new(0.0, 0.18 * gap)));
    // Cheeks below the eye centre at the nose wing's height.
    assert!((l.get(49).x - l.get(47).x).abs() < 1e-3 && (l.get(49).y - l.get(42).y).abs() < 1e-3);
    assert!((l.get(50).x - l.get(48).x).abs() < 1e-3 && (l.get(50).y - l.get(46).y).abs() < 1e-3);
    // Forehead: above the brows by 0.6 × the chin–brow distance.
    let brow = (l.mean(17..=21) + l.mean(22..=26)) * 0.5;
    let chin_brow = l.get(9).y - brow.y;
    assert!(
        (brow.y - l.get(1).y - 0.6 * chin_brow).abs() < 0.5,
        "forehead at {}",
        l.get(1)
    );
    // And the result is a valid face.
    Face::new(l, 512, 512, Path::new("t.pts")).unwrap();
}

#[test]
fn pts_header_and_body_errors_name_the_line() {
    let ib = common::sample_ibug();
    let good = common::pts_text(&ib);
    let cases: Vec<(String, &str)> = vec![
        (good.replace("n_points: 68", "n_points: 70"), "n_points says 70"),
        (good.replacen("{\n", "{\n1 2 3\n", 1), "line 4"),
        (good.replace("}\n", ""), "not closed"),
        (good.replace("version: 1\n", "version: x\n"), "line 1"),
        ("hello\n".into(), "line 1"),
        (good.replace("n_points: 68\n", ""), "n_points"),
        (good.replacen("{\n", "{\n1e308 5\n", 1), "line 4: coordinate too large"),
    ];
    for (text, want) in cases {
        let err = parse_pts(&text, Path::new("bad.pts")).unwrap_err().to_string();
        assert!(
            err.contains("bad.pts") && err.contains(want),
            "{err:?} should mention {want:?}"
        );
    }
    let mut short = ib.clone();
    short.truncate(49);
    let err = parse_pts(&common::pts_text(&short), Path::new("p49.pts"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("49 points"), "{err}");
}

#[test]
fn fdp_json_round_trips_and_may_omit_the_forehead() {
    let l = mien::sample::landmarks();
    let json = serde_json::to_string(&FdpFile::from_landmarks(&l, 512, 512)).unwrap();
    let (back, size) = parse_fdp_json(&json, Path::new("f.json")).unwrap();
    assert_eq!(back, l);
    assert_eq!(size, Some((512, 512)));
    // Without point 1 it is estimated and marked derived.
    let mut raw = FdpFile::from_landmarks(&l, 512, 512);
    raw.points.retain(|p| p.id != 1);
    let (est, _) = parse_fdp_json(&serde_json::to_string(&raw).unwrap(), Path::new("f.json")).unwrap();
    assert!(est.is_derived(1));
    assert!(est.get(1).y < l.mean(17..=26).y, "estimated forehead above the brows");
}

#[test]
fn fdp_json_errors_name_the_point() {
    let l = mien::sample::landmarks();
    let mut raw = FdpFile::from_landmarks(&l, 512, 512);
    raw.points.retain(|p| p.id != 30 && p.id != 44);
    let err = parse_fdp_json(&serde_json::to_string(&raw).unwrap(), Path::new("f.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing: 30, 44"), "{err}");
    let mut raw = FdpFile::from_landmarks(&l, 512, 512);
    raw.points[5].id = 7;
    let err = parse_fdp_json(&serde_json::to_string(&raw).unwrap(), Path::new("f.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("points[6] (id 7)") && err.contains("twice"), "{err}");
    let err = parse_fdp_json("{\"format\": \"mien-fdp\",\n \"points\": [}", Path::new("f.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("f.json: line 2"), "{err}");
}

#[test]
fn validation_rejects_bad_geometry_with_the_point_named() {
    let l = mien::sample::landmarks();
    let err = |l: face::Landmarks| Face::new(l, 512, 512, Path::new("l.json")).unwrap_err().to_string();
    // Outside the image.
    let mut out = l.clone();
    out.set(9, Vec2::new(256.0, 600.0));
    assert!(err(out).contains("point 9"));
    // Two points on one spot.
    let mut dup = l.clone();
    dup.set(41, dup.get(40));
    assert!(err(dup).contains("points 40 and 41"));
    // Collapsed eye: the lower lid drawn onto the upper, IRISD ≈ 0.
    let mut flat = l.clone();
    flat.set(31, Vec2::new(208.0, 221.5));
    flat.set(32, Vec2::new(178.0, 221.5));
    let e = err(flat);
    assert!(e.contains("IRISD right"), "{e}");
    // Mirrored mouth corners.
    let mut swapped = l.clone();
    let (a, b) = (swapped.get(51), swapped.get(55));
    for (id, p) in [(51, b), (59, b), (55, a), (63, a)] {
        swapped.set(id, p);
    }
    let e = err(swapped);
    assert!(e.contains("51") && e.contains("55"), "{e}");
    // All points on one line.
    let line = l.map(|p| Vec2::new(p.x, 200.0 + p.x * 0.5));
    assert!(err(line).contains("l.json"));
}

#[test]
fn fapu_of_the_sample_face_matches_its_drawing() {
    let face = common::sample_face();
    let f = face.fapu();
    // From the coordinates in src/sample.rs.
    assert!((f.mw - 92.0).abs() < 1e-4, "MW {}", f.mw);
    assert!((f.mh - 31.0).abs() < 1e-4, "MH {}", f.mh);
    assert!((f.lips - 14.5).abs() < 1e-4, "LIPS {}", f.lips);
    assert!((f.mns - 43.0).abs() < 1e-4, "MNS {}", f.mns);
    assert!((f.brs - 56.0).abs() < 1e-4, "BRS {}", f.brs);
    assert!(
        (f.irisd[1] - 35.0).abs() < 1e-4 && f.irisd == [f.irisd[1]; 2],
        "IRISD {:?}",
        f.irisd
    );
}

#[test]
fn committed_sample_face_matches_the_generator() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (l, size) = face::load_landmarks(&root.join("faces/sample.json"), &Default::default()).unwrap();
    assert_eq!(
        l,
        mien::sample::landmarks(),
        "faces/sample.json is stale: run `mien sample-face`"
    );
    assert_eq!(size, Some((512, 512)));
    let img = mien::load_image(&root.join("faces/sample.png")).unwrap();
    assert_eq!(
        img,
        mien::sample::draw(),
        "faces/sample.png is stale: run `mien sample-face`"
    );
}
